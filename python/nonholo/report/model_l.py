"""The report section of the Model L study (:func:`nonholo.studies.paper_laws_on_model_l`):
which reruns went singular, as a table (:func:`singularity_table`), a one-line count
(:func:`singularity_summary`) and the whole section (:func:`model_l_markdown`).

The study's results are the ones named with
:data:`~nonholo.model_l_cases.PAPER_LAW_PREFIX`; :mod:`nonholo.studies` re-exports the table and
the summary.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from .._trajectory import folded
from ..model_l_cases import is_paper_law_result
from .table import Table, render_markdown

__all__ = ["MODEL_L_HEADING", "model_l_markdown", "singularity_summary", "singularity_table"]

#: The heading of :func:`model_l_markdown`'s section.
MODEL_L_HEADING = "Model L under the paper's laws"


def _halt_time(result: Any, controller: str, robot: int) -> float | None:
    traj = result.trajectories.get(controller)
    for env, step, *_rest in getattr(traj, "halts", None) or []:
        if int(env) == robot:
            return float(traj.t[0]) + int(step) * float(traj.dt)
    return None


def singularity_table(results: Iterable[Any]) -> Table:
    """Per rerun scenario, controller and robot: singular (at which time) or completed, and the
    lowest clearance. Only results named with :data:`~nonholo.model_l_cases.PAPER_LAW_PREFIX`
    (the study's) are used."""
    rows: list[list[Any]] = []
    for res in map(folded, results):
        if not is_paper_law_result(res):
            continue
        for run in res.runs:
            t = _halt_time(res, str(run.controller), int(run.robot))
            outcome = "completes" if t is None else f"singular at {t:.1f} s"
            rows.append(
                [
                    str(res.name),
                    str(getattr(res, "control", "held")),
                    str(run.controller),
                    int(run.robot),
                    outcome,
                    run.metrics.get("min_clearance"),
                ]
            )
    return Table(
        ["scenario", "control", "controller", "robot", "outcome", "min clearance [m]"],
        rows,
        caption="Model L under the paper's centre-tracking laws (|cos φ| ≤ 0.05 halts the run)",
        align=["l", "l", "l", "r", "l", "r"],
    )


def singularity_summary(results: Iterable[Any]) -> str:
    """Per control application: ``"held: k of n runs went singular, m of the 8 runs the spec
    counts (its two starts per case, robots 0 and 1; the spec reports 5 of 8)"``, joined by
    ``"; "``."""
    rows = singularity_table(results).rows
    parts = []
    for control in dict.fromkeys(str(r[1]) for r in rows):
        mine = [r for r in rows if r[1] == control]
        singular = [r for r in mine if str(r[4]).startswith("singular")]
        spec_rows = [r for r in mine if r[3] in (0, 1)]
        spec_singular = [r for r in spec_rows if str(r[4]).startswith("singular")]
        parts.append(
            f"{control}: {len(singular)} of {len(mine)} runs went singular, {len(spec_singular)} of "
            f"the {len(spec_rows)} runs the spec counts (its two starts per case; the spec reports 5 of 8)"
        )
    return "; ".join(parts)


def model_l_markdown(studies: Sequence[Any], images: Mapping[str, Mapping[str, str]] | None = None) -> str:
    """The report section of :func:`nonholo.studies.paper_laws_on_model_l`: the count of singular
    runs (computed), the per-run outcomes and the paths."""
    images = images or {}
    parts = [
        f"## {MODEL_L_HEADING}",
        "",
        "The `spherical-lean-*-static` scenarios rerun with the shell's centre as the tracked point "
        "(the paper's position-only laws) instead of the lean-aware point they ship with "
        "(`docs/spherical.md`). The lean is an internal dynamics of these laws (spec spherical.md "
        "§2.1.7); a run whose lean reaches |cos φ| ≤ 0.05 is halted by the simulator. Each case "
        'runs twice: with the control held over each step (`control = "held"`, the built-ins\' '
        'zero-order hold) and evaluated at every RK stage (`control = "every_stage"`, the '
        "continuous-time law); the `control` column says which. "
        f"Measured: {singularity_summary(studies)}.",
        "",
        render_markdown(singularity_table(studies)),
    ]
    for res in studies:
        files = images.get(res.name, {})
        if "paths" in files:
            parts += [f"![{res.name}: paths]({files['paths']})", ""]
        if "lean" in files:
            parts += [f"![{res.name}: lean angle]({files['lean']})", ""]
    return "\n".join(parts)
