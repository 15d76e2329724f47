"""Derived experiments run by ``nonholo demo`` besides the built-in scenarios.

:func:`paper_laws_on_model_l` reproduces the finding of spec ``spherical.md`` §10.3: on the
physically faithful Model L, the paper's position-only laws (the shell's centre tracks the
reference) drive the lean to the singularity ``|cos φ| ≤ 0.05`` in most obstacle runs. It reruns
the built-in ``spherical-lean-*-static`` scenarios with the centre as tracked point instead of the
lean-aware point they ship with (``docs/spherical.md``); the simulator reports each singular run
as halted (never a NaN). :func:`singularity_table` lays the outcome out for the report.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

__all__ = [
    "EXPLICIT_SLICES",
    "PAPER_LAW_CASES",
    "PAPER_LAW_PREFIX",
    "explicit_partition_markdown",
    "paper_law_source",
    "paper_laws_on_model_l",
    "singularity_summary",
    "singularity_table",
]

#: The built-in Model L scenarios rerun with the paper's laws (spec §10.3: diamond and spiral
#: with static obstacles).
PAPER_LAW_CASES: tuple[str, ...] = ("spherical-lean-diamond-static", "spherical-lean-spiral-static")

#: Name prefix of the rerun scenarios (``spherical-lean-diamond-static`` →
#: ``spherical-lean-paper-diamond-static``).
PAPER_LAW_PREFIX = "spherical-lean-paper-"

_TRACKING_POINT = re.compile(r"^tracking_point\s*=.*$", re.MULTILINE)


def paper_law_source(name: str, source: str) -> str:
    """The TOML of built-in ``name`` (text ``source``) with every controller's ``tracking_point``
    set to the shell's centre (the paper's laws) and the scenario renamed."""
    if not _TRACKING_POINT.search(source):
        raise ValueError(f"{name}: no `tracking_point` line to replace")
    out = _TRACKING_POINT.sub('tracking_point = { kind = "centre" }   # the paper\'s laws', source)
    new_name = PAPER_LAW_PREFIX + name.removeprefix("spherical-lean-")
    out = out.replace(f'name = "{name}"', f'name = "{new_name}"', 1)
    return re.sub(
        r'^description = ".*"$',
        f"description = \"Model L with the paper's centre-tracking laws ({name} otherwise): "
        'reproduces the lean singularity of spec spherical.md §10.3"',
        out,
        count=1,
        flags=re.MULTILINE,
    )


def paper_laws_on_model_l(names: Sequence[str] = PAPER_LAW_CASES) -> list[Any]:
    """Runs each built-in of ``names`` with the paper's centre-tracking laws; returns the
    ``ScenarioResult`` of each (singular runs are halted robots, ``halted = 1``)."""
    from ._native import Scenario, builtin_source

    return [Scenario.from_toml(paper_law_source(n, builtin_source(n))).run() for n in names]


def _halt_time(result: Any, controller: str, robot: int) -> float | None:
    traj = result.trajectories.get(controller)
    for env, step, _reason in getattr(traj, "halts", None) or []:
        if int(env) == robot:
            return float(traj.t[0]) + step * float(traj.dt)
    return None


def singularity_table(results: Iterable[Any]) -> Any:
    """Per rerun scenario, controller and robot: singular (at which time) or completed, and the
    lowest clearance. Only results named with :data:`PAPER_LAW_PREFIX` are used."""
    from .report import Table

    rows: list[list[Any]] = []
    for res in results:
        if not str(res.name).startswith(PAPER_LAW_PREFIX):
            continue
        for run in res.runs:
            t = _halt_time(res, str(run.controller), int(run.robot))
            outcome = "completes" if t is None else f"singular at {t:.1f} s"
            rows.append(
                [
                    str(res.name),
                    str(run.controller),
                    int(run.robot),
                    outcome,
                    run.metrics.get("min_clearance"),
                ]
            )
    return Table(
        ["scenario", "controller", "robot", "outcome", "min clearance [m]"],
        rows,
        caption="Model L under the paper's centre-tracking laws (|cos φ| ≤ 0.05 halts the run)",
        align=["l", "l", "r", "l", "r"],
    )


def singularity_summary(results: Iterable[Any]) -> str:
    """``"k of n runs went singular (…)"`` over the reruns, and over the spec's eight runs (robots
    0 and 1, the spec's two starts of each case)."""
    table = singularity_table(results)
    rows = table.rows
    singular = [r for r in rows if str(r[3]).startswith("singular")]
    spec_rows = [r for r in rows if int(r[2]) in (0, 1)]
    spec_singular = [r for r in spec_rows if str(r[3]).startswith("singular")]
    return (
        f"{len(singular)} of {len(rows)} runs went singular; of the spec's {len(spec_rows)} runs "
        f"(its two starts per case) {len(spec_singular)} (the spec reports 5 of 8)"
    )


#: The partition slices drawn by :func:`explicit_partition_markdown`: ``(file stem, fixed axis,
#: fixed value)`` (axes e₁, e₂, e₃ = 0, 1, 2).
EXPLICIT_SLICES: tuple[tuple[str, int, float], ...] = (
    ("explicit-mpc_slice_e3-0", 2, 0.0),
    ("explicit-mpc_slice_e1-0", 0, 0.0),
)


def explicit_partition_markdown(out_dir: str | Path, *, plots: bool = True) -> str:
    """Builds the explicit MPC of spec ``mpc-apf.md`` §10 (the law of the ``mpc-apf-circle``
    scenario: default problem), measures the build, draws the :data:`EXPLICIT_SLICES` of its
    partition into ``out_dir`` and returns the report section."""
    from ._native import ExplicitMpc
    from .report import fmt

    start = time.perf_counter()
    law = ExplicitMpc.build()
    seconds = time.perf_counter() - start
    out = Path(out_dir)
    parts = [
        "## Explicit MPC partition",
        "",
        f"The explicit law of the `mpc-apf-circle` scenario (spec mpc-apf.md §10, v_r = "
        f"{fmt(law.operating_point[0])} m/s, ω_r = {fmt(law.operating_point[1])} rad/s, N = {law.N}, "
        f"T = {fmt(law.T)} s): **{law.n_regions} regions** over the box "
        f"{[round(float(v), 4) for v in law.box_lo]} … {[round(float(v), 4) for v in law.box_hi]}, "
        f"built in {seconds * 1e3:.0f} ms on this machine (the spec: 66 regions). Problem hash "
        f"`{law.problem_hash[:16]}…`. Slices of the partition, one colour per region:",
        "",
    ]
    if plots:
        out.mkdir(parents=True, exist_ok=True)
        for stem, axis, value in EXPLICIT_SLICES:
            path = law.plot_slice(out / f"{stem}.png", fixed_axis=axis, fixed_value=value)
            parts += [f"![explicit MPC partition, e{axis + 1} = {value}]({Path(path).name})", ""]
    return "\n".join(parts)
