"""Derived experiments run by ``nonholo demo`` besides the built-in scenarios.

:func:`paper_laws_on_model_l` reproduces the finding of spec ``spherical.md`` §10.3: on the
physically faithful Model L, the paper's position-only laws (the shell's centre tracks the
reference) drive the lean to the singularity ``|cos φ| ≤ 0.05`` in most obstacle runs. It reruns
the built-in ``spherical-lean-*-static`` scenarios with the centre as tracked point instead of the
lean-aware point they ship with (``docs/spherical.md``); the simulator reports each singular run
as halted (never a NaN). :func:`singularity_table` lays the outcome out for the report.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

__all__ = [
    "CONTROL_MODES",
    "EXPLICIT_SLICES",
    "PAPER_LAW_CASES",
    "PAPER_LAW_PREFIX",
    "explicit_partition_markdown",
    "paper_law_scenario",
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

#: How the study applies the control over a step: held over the step (zero-order hold, the
#: built-ins' default) and evaluated at every RK stage (the continuous-time law of the paper's
#: simulations). The study runs both, since a singularity reached under one need not be
#: reached under the other.
CONTROL_MODES: tuple[str, ...] = ("held", "every_stage")


def _innermost_law(controller: dict[str, Any]) -> dict[str, Any]:
    """The kinematic law of a controller table (inside its wrappers, e.g. a torque cascade)."""
    while isinstance(controller.get("law"), dict):
        controller = controller["law"]
    return controller


def paper_law_scenario(name: str, control: str = "held") -> Any:
    """The built-in scenario ``name`` with every controller's ``tracking_point`` set to the
    shell's centre (the paper's laws), the control applied as ``control`` (``"held"`` or
    ``"every_stage"``), and the scenario renamed (``spherical-lean-paper-…``, with an
    ``-every-stage`` suffix for that mode). Returns a ``Scenario``.

    Raises ``ValueError`` for a scenario whose controllers have no tracking point to replace.
    """
    from ._native import Scenario, load_scenario

    if control not in CONTROL_MODES:
        raise ValueError(f"`control` must be one of {CONTROL_MODES}, got {control!r}")
    spec = load_scenario(name).to_dict()
    laws = [_innermost_law(c) for c in spec["controllers"]]
    if not any("tracking_point" in law for law in laws):
        raise ValueError(f"{name}: no controller has a `tracking_point` to replace")
    for law in laws:
        law["tracking_point"] = {"kind": "centre"}
    suffix = "" if control == "held" else "-" + control.replace("_", "-")
    spec["name"] = PAPER_LAW_PREFIX + name.removeprefix("spherical-lean-") + suffix
    spec["description"] = (
        f"Model L with the paper's centre-tracking laws ({name} otherwise, control {control}): "
        "reproduces the lean singularity of spec spherical.md §10.3"
    )
    spec["control"] = control
    return Scenario.from_dict(spec)


def paper_laws_on_model_l(
    names: Sequence[str] = PAPER_LAW_CASES, controls: Sequence[str] = CONTROL_MODES
) -> list[Any]:
    """Runs each built-in of ``names`` with the paper's centre-tracking laws, once per control
    application of ``controls``; returns the ``ScenarioResult`` of each (singular runs are
    halted robots, ``halted = 1``), names in order, then controls."""
    return [paper_law_scenario(n, c).run() for n in names for c in controls]


def _halt_time(result: Any, controller: str, robot: int) -> float | None:
    traj = result.trajectories.get(controller)
    for env, step, *_rest in getattr(traj, "halts", None) or []:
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
    """Per control application: ``"held: k of n runs went singular; of the spec's 8 runs (its
    two starts per case, robots 0 and 1) m (the spec reports 5 of 8)"``, joined by ``"; "``."""
    rows = singularity_table(results).rows
    parts = []
    for control in dict.fromkeys(str(r[1]) for r in rows):
        mine = [r for r in rows if r[1] == control]
        singular = [r for r in mine if str(r[4]).startswith("singular")]
        spec_rows = [r for r in mine if int(r[3]) in (0, 1)]
        spec_singular = [r for r in spec_rows if str(r[4]).startswith("singular")]
        parts.append(
            f"{control}: {len(singular)} of {len(mine)} runs went singular, of the spec's "
            f"{len(spec_rows)} runs (its two starts per case) {len(spec_singular)}"
        )
    return "; ".join(parts) + " (the spec reports 5 of 8)"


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
        f"{fmt(law.operating_point[0])} m/s, ω_r = {fmt(law.operating_point[1])} rad/s, N = {law.horizon}, "
        f"T = {fmt(law.period)} s): **{law.n_regions} regions** over the box "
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
