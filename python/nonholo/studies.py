"""Derived experiments run by ``nonholo demo`` besides the built-in scenarios.

:func:`paper_laws_on_model_l` reproduces the finding of spec ``spherical.md`` §10.3: on the
physically faithful Model L, the paper's position-only laws (the shell's centre tracks the
reference) drive the lean to the singularity ``|cos φ| ≤ 0.05`` in most obstacle runs. It reruns
the built-in ``spherical-lean-*-static`` scenarios with the centre as tracked point instead of the
lean-aware point they ship with (``docs/spherical.md``); the simulator reports each singular run
as halted (never a NaN). The study's cases, names and control applications are the data of
:mod:`nonholo.model_l_cases`; its outcome is laid out for the report by
:func:`singularity_table` and :func:`singularity_summary` (:mod:`nonholo.report.model_l`). All
of these are re-exported here.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ._native import ExplicitMpc, Scenario, load_scenario
from .model_l_cases import CONTROL_MODES, PAPER_LAW_CASES, PAPER_LAW_PREFIX
from .report.model_l import singularity_summary, singularity_table
from .report.table import fmt

__all__ = [
    "CONTROL_MODES",
    "EXPLICIT_SLICES",
    "PAPER_LAW_CASES",
    "PAPER_LAW_PREFIX",
    "explicit_partition_markdown",
    "nmpc_horizon_markdown",
    "paper_law_scenario",
    "paper_laws_on_model_l",
    "singularity_summary",
    "singularity_table",
]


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


#: The partition slices drawn by :func:`explicit_partition_markdown`: ``(file stem, fixed axis,
#: fixed value)`` (axes e₁, e₂, e₃ = 0, 1, 2). The e₃ = 0 and e₂ = 0 slices cut 30 and 20 of
#: the 66 regions; an e₁ = 0 slice lies wholly in the unconstrained region (one colour), so it
#: is not drawn.
EXPLICIT_SLICES: tuple[tuple[str, int, float], ...] = (
    ("explicit-mpc_slice_e3-0", 2, 0.0),
    ("explicit-mpc_slice_e2-0", 1, 0.0),
)


def explicit_partition_markdown(out_dir: str | Path, *, plots: bool = True) -> str:
    """Builds the explicit MPC of spec ``mpc-apf.md`` §10 (the law of the ``mpc-apf-circle``
    scenario: default problem), measures the build, draws the :data:`EXPLICIT_SLICES` of its
    partition into ``out_dir`` and returns the report section."""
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


#: The built-in scenario whose NMPC run the horizon study replays.
NMPC_COURSE = "unicycle-nmpc-course"


def nmpc_horizon_markdown(out_dir: str | Path, *, plots: bool = True) -> str:
    """Replays the NMPC of the :data:`NMPC_COURSE` scenario by hand (:func:`record_horizon`),
    keeping every step's predicted horizon; draws the horizon at eight instants and animates the
    whole run into ``out_dir`` (``nmpc_horizon.png``, ``nmpc_horizon.gif``) and returns the report
    section (the run's clearance, RMS and per-step solve times, measured here)."""
    import numpy as np

    from . import _native as api
    from .horizon import animate_horizon, plot_horizon, record_horizon

    scenario = load_scenario(NMPC_COURSE)
    spec = scenario.to_dict()
    ref = spec["reference"]
    reference = api.Diamond(ref["a"], ref["omega"], timing=ref["timing"])
    obstacles = [api.Obstacle.from_dict(o) for o in spec["obstacles"]]
    field = api.ObstacleField(obstacles)
    drawn = [
        {"center": o["motion"]["position"], "radius": o["shape"]["radius"]}
        for o in spec["obstacles"]
        if o["shape"]["kind"] == "circle"
    ]
    nmpc = next(c for c in spec["controllers"] if c.get("name") == "NMPC")
    # Empty weights / bounds in a scenario table mean the model's defaults: leave them out.
    settings = {k: v for k, v in nmpc.items() if k not in ("kind", "name") and v != []}
    law = api.Nmpc(api.Unicycle(), **settings)
    rec = record_horizon(
        law,
        api.Unicycle(),
        reference,
        scenario.starts[0],
        steps=scenario.steps,
        dt=scenario.dt,
        obstacles=field,
        robot_radius=law.robot_radius,
    )
    err = rec.x[:-1, :2] - np.array([reference.sample(float(t))[0] for t in rec.t])
    rms = float(np.sqrt((err**2).sum(axis=1).mean()))
    micros = rec.solve_time * 1e6
    parts = [
        "## NMPC horizon",
        "",
        f"The `NMPC` of the `{NMPC_COURSE}` scenario stepped by hand from Python "
        f"(`nonholo.horizon.record_horizon`, {len(rec.t)} steps of {fmt(scenario.dt)} s), every "
        f"step's predicted horizon kept: {rec.collisions} collision(s), minimum clearance "
        f"{fmt(rec.min_clearance)} m (margin {fmt(law.margin)} m), position RMS {fmt(rms)} m; the solve "
        f"took {np.median(micros):.0f} µs median and {np.percentile(micros, 99):.0f} µs p99 per step on "
        "this machine (one run, wall clock).",
        "",
    ]
    if plots:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        png = plot_horizon(rec, out / "nmpc_horizon.png", reference=reference, obstacles=drawn)
        gif = animate_horizon(rec, out / "nmpc_horizon.gif", reference=reference, obstacles=drawn, stride=8)
        parts += [
            f"![NMPC horizon at eight instants]({png.name})",
            "",
            f"![NMPC horizon, animated]({gif.name})",
            "",
        ]
    return "\n".join(parts)
