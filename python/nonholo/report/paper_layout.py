"""The measured numbers of the spherical-robot scenarios in the layout of the paper they
reproduce (Keymasi-Khalaji et al., *Sci. Rep.* 15:13859, 2025; spec ``spherical.md`` §8).

:func:`is_spherical` and :func:`has_paper_layout` tell which results get this layout,
:func:`paper_run` finds a robot's FLC or MPC run, :func:`paper_table` lays one robot out as the
paper's Tables 3–5 with the paper's own numbers below it (:mod:`nonholo.paper`) and
:func:`reference_table` sets the runs beside the spec's §10.1 reference runs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .._trajectory import folded
from ..paper import PAPER_COLUMNS, PAPER_ROWS, paper_table_for, reference_runs_for
from .results import _metric, robots
from .table import Cell, Table, fmt

__all__ = [
    "PAPER_CELLS",
    "PAPER_CONTROLLERS",
    "has_paper_layout",
    "is_spherical",
    "paper_run",
    "paper_table",
    "reference_table",
]

#: Controller labels of the spherical scenarios and the controller kind accepted for each when a
#: result labels them differently: FLC = feedback linearisation (spec §3.2), MPC = the Taylor-series
#: predictive law (§3.1), both with the torque law of §4.
PAPER_CONTROLLERS: Mapping[str, str] = {"FLC": "spherical_fl", "MPC": "taylor_predictive"}

#: The paper's eight columns as (controller label, metric suffix): τ₁ = τ_β (``tau_beta``) and
#: τ₂ = τ_φ (``tau_phi``) by convention — the paper's own torque order is unknown (spec §8).
PAPER_CELLS: tuple[tuple[str, str], ...] = (
    ("FLC", "ex"),
    ("FLC", "ey"),
    ("MPC", "ex"),
    ("MPC", "ey"),
    ("FLC", "tau_beta"),
    ("FLC", "tau_phi"),
    ("MPC", "tau_beta"),
    ("MPC", "tau_phi"),
)

_SPHERICAL_STATES = {"beta", "phi"}


def is_spherical(result: Any) -> bool:
    """Whether ``result`` is a spherical-robot scenario: its name starts with ``spherical`` or a
    trajectory has the states ``beta`` and ``phi``."""
    if str(result.name).startswith("spherical"):
        return True
    return any(
        _SPHERICAL_STATES <= set(getattr(traj, "state_names", None) or [])
        for traj in getattr(result, "trajectories", {}).values()
    )


def paper_run(result: Any, robot: int, label: str) -> Any | None:
    """The run of controller ``label`` (``"FLC"`` / ``"MPC"``) for ``robot``: matched by label,
    else by the kind in :data:`PAPER_CONTROLLERS`; ``None`` if there is none."""
    runs = [run for run in folded(result).runs if int(run.robot) == robot]
    for run in runs:
        if str(run.controller) == label:
            return run
    kind = PAPER_CONTROLLERS.get(label)
    return next((run for run in runs if str(run.kind) == kind), None)


def has_paper_layout(result: Any) -> bool:
    """A spherical result with an FLC and an MPC run for every robot (so the paper's tables apply)."""
    if not is_spherical(result) or not result.runs:
        return False
    return all(paper_run(result, r, c) is not None for r in robots(result) for c in PAPER_CONTROLLERS)


def _start(result: Any, robot: int) -> tuple[float, float] | None:
    """The robot's initial position from the first trajectory that has it."""
    for traj in getattr(result, "trajectories", {}).values():
        x = np.asarray(traj.x)
        if x.ndim != 3 or robot >= x.shape[1]:
            continue
        names = list(getattr(traj, "state_names", None) or [])
        ix = names.index("x") if "x" in names else 0
        iy = names.index("y") if "y" in names else 1
        return float(x[0, robot, ix]), float(x[0, robot, iy])
    return None


def _point(p: tuple[float, float] | None) -> str:
    return "—" if p is None else f"({fmt(float(p[0]), 3)}, {fmt(float(p[1]), 3)})"


def paper_table(result: Any, robot: int, *, include_paper: bool = True) -> Table:
    """The measured numbers of one robot in the layout of the paper's Tables 3–5 (spec §8).

    Rows RMS / MAE / MSE; columns e_x FLC, e_y FLC, e_x MPC, e_y MPC, τ₁ FLC, τ₂ FLC, τ₁ MPC,
    τ₂ MPC with **τ₁ = τ_β** (``tau_beta``) and **τ₂ = τ_φ** (``tau_phi``) — which torque the paper
    lists first is unknown. A missing run or metric is an empty cell. With ``include_paper`` and a
    paper table for the scenario (:data:`nonholo.paper.PAPER_TABLES`), its rows follow, labelled
    ``paper RMS`` / ``paper MAE`` / ``paper MSE``.
    """
    result = folded(result)
    rows: list[list[Cell]] = []
    for row, prefix in PAPER_ROWS:
        cells: list[Cell] = [row]
        for label, suffix in PAPER_CELLS:
            run = paper_run(result, robot, label)
            cells.append(None if run is None else _metric(run, f"{prefix}_{suffix}"))
        rows.append(cells)
    published = paper_table_for(str(result.name)) if include_paper else None
    caption = (
        f"{result.name}, robot {robot} (start {_point(_start(result, robot))}) in the paper's layout: "
        "e = r − p [m] (MSE in m²), τ₁ = τ_β, τ₂ = τ_φ [N·m]"
    )
    if published is not None:
        rows += [[f"paper {row}", *published.rows[row]] for row, _ in PAPER_ROWS]
        caption += (
            f"; 'paper' rows: the paper's Table {published.number} ({published.title}; start point "
            "not stated, its τ₁/τ₂ order unknown)"
        )
    return Table(["", *PAPER_COLUMNS], rows, caption=caption)


def reference_table(result: Any) -> Table | None:
    """Measured runs beside spec spherical.md §10.1 (the reconstruction's own Model O runs), one
    ``measured`` and one ``spec §10.1`` row per robot and controller; ``None`` without reference.

    The spec's clearance is min(d_i − D_i) of the robot *centre*; the measured ``min_clearance`` is
    the collision monitor's signed distance of the robot disc, smaller by the robot radius. Max |τ|
    measured = the larger of ``max_tau_beta`` and ``max_tau_phi``.
    """
    reference = reference_runs_for(str(result.name))
    if reference is None:
        return None
    result = folded(result)
    rows: list[list[Cell]] = []
    for robot in robots(result):
        for label in PAPER_CONTROLLERS:
            run = paper_run(result, robot, label)
            spec = reference.get(robot, {}).get(label)
            if run is None and spec is None:
                continue
            if run is not None:
                peaks = [v for k in ("max_tau_beta", "max_tau_phi") if (v := _metric(run, k)) is not None]
                rows.append(
                    [
                        robot,
                        _point(_start(result, robot)),
                        label,
                        "measured",
                        _metric(run, "min_clearance"),
                        _metric(run, "final_error"),
                        _metric(run, "rms_ex"),
                        _metric(run, "rms_ey"),
                        _metric(run, "rms_tau_beta"),
                        _metric(run, "rms_tau_phi"),
                        max(peaks) if peaks else None,
                    ]
                )
            if spec is not None:
                rows.append(
                    [
                        robot,
                        _point(spec.start),
                        label,
                        "spec §10.1",
                        spec.clearance,
                        f"< {fmt(spec.final_error_max)}",
                        spec.rms_ex,
                        spec.rms_ey,
                        spec.rms_tau_beta,
                        spec.rms_tau_phi,
                        spec.max_abs_tau,
                    ]
                )
    radius = getattr(result, "robot_radius", None)
    note = f" (robot radius {fmt(float(radius))} m)" if radius else ""
    return Table(
        [
            "robot",
            "start",
            "controller",
            "source",
            "clearance [m]",
            "final ‖e‖ [m]",
            "RMS e_x [m]",
            "RMS e_y [m]",
            "RMS τ_β [N·m]",
            "RMS τ_φ [N·m]",
            "max |τ| [N·m]",
        ],
        rows,
        caption="Against the reconstruction's reference runs (spec spherical.md §10.1, Model O); "
        f"spec clearance is centre-based, measured clearance is of the robot disc{note}",
        align=["r", "l", "l", "l"] + ["r"] * 7,
    )
