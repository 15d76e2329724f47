"""Metric tables over scenario results: tracking errors, inputs, a per-run summary, the compact
table of ``nonholo run``, the overview of several scenarios and the controller modes.

Each function folds a result with several agents per environment first (robot ``env·K + agent``,
:meth:`nonholo.ScenarioResult.fold_agents`); the summary, run and mode tables then add an ``env``
and an ``agent`` column after ``robot``, and the captions of one robot's tables name both.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from .._trajectory import folded
from ..plotting import input_unit, mode_intervals, mode_names
from .results import (
    _metric,
    _multi_robot,
    _settling,
    agent_cells,
    agent_headers,
    input_names,
    robot_note,
    run_labels,
)
from .table import Cell, Table

__all__ = [
    "NARROW_COLUMNS",
    "RUN_COLUMNS",
    "STATISTICS",
    "error_table",
    "input_table",
    "mode_table",
    "overview_table",
    "run_table",
    "summary_table",
]

#: Row labels of the statistic tables and the metric-key prefix of each.
STATISTICS: tuple[tuple[str, str], ...] = (("RMS", "rms"), ("MAE", "mae"), ("MSE", "mse"), ("Max", "max"))


def _selected(result: Any, robot: int | None) -> list[tuple[str, Any]]:
    """``(column label, run)`` of every run, or of one robot's runs (then labelled by controller)."""
    if robot is None:
        return list(zip(run_labels(result), result.runs))
    return [(str(run.controller), run) for run in result.runs if int(run.robot) == robot]


def error_table(result: Any, robot: int | None = None) -> Table:
    """Tracking-error statistics: rows RMS / MAE / MSE / Max, columns e_x, e_y per run (m, m²).

    With ``robot``, only that robot's runs, one column pair per controller (the papers' layout).
    """
    result = folded(result)
    selected = _selected(result, robot)
    headers = [""]
    for label, _ in selected:
        headers += [f"{label} e_x", f"{label} e_y"]
    rows: list[list[Cell]] = []
    for row, prefix in STATISTICS:
        cells: list[Cell] = [row]
        for _, run in selected:
            cells += [_metric(run, f"{prefix}_ex"), _metric(run, f"{prefix}_ey")]
        rows.append(cells)
    caption = f"Tracking error e = r − p [m] (MSE in m²){robot_note(result, robot)}"
    return Table(headers, rows, caption=caption)


def input_table(result: Any, robot: int | None = None) -> Table:
    """Input statistics: rows RMS / MAE / MSE / Max, columns each input per run (or per controller
    for one ``robot``)."""
    result = folded(result)
    headers = [""]
    columns: list[tuple[Any, str]] = []
    units: dict[str, str] = {}
    for label, run in _selected(result, robot):
        traj = getattr(result, "trajectories", {}).get(run.controller)
        for name in input_names(result, run):
            headers.append(f"{label} {name}")
            columns.append((run, name))
            units.setdefault(name, input_unit(name, traj))
    rows = [[row] + [_metric(run, f"{prefix}_{name}") for run, name in columns] for row, prefix in STATISTICS]
    listing = ", ".join(f"{n} [{u}]" if u else n for n, u in units.items())
    return Table(
        headers, rows, caption=f"Inputs: {listing} (MSE in squared units){robot_note(result, robot)}"
    )


def _has(result: Any, key: str) -> bool:
    return any(key in run.metrics for run in result.runs)


def summary_table(result: Any) -> Table:
    """Per run: final / max error, settling time, control effort, Δu RMS, halted (+ obstacles, and
    the other robots with several agents per environment)."""
    result = folded(result)
    headers = [
        "controller",
        "kind",
        "robot",
        *agent_headers(result),
        "final error [m]",
        "max error [m]",
        "settling time [s]",
        "control effort",
        "Δu RMS",
        "halted",
    ]
    extra = [
        (k, h)
        for k, h in (
            ("collisions", "collisions"),
            ("min_clearance", "min clearance [m]"),
            ("robot_collisions", "robot collisions"),
            ("min_robot_clearance", "min robot clearance [m]"),
        )
        if _has(result, k)
    ]
    headers += [h for _, h in extra]
    rows: list[list[Cell]] = []
    for run in result.runs:
        halted = _metric(run, "halted")
        row: list[Cell] = [
            str(run.controller),
            str(run.kind),
            int(run.robot),
            *agent_cells(result, run.robot),
            _metric(run, "final_error"),
            _metric(run, "max_error"),
            _settling(_metric(run, "settling_time")),
            _metric(run, "control_effort"),
            _metric(run, "delta_u_rms"),
            None if halted is None else bool(halted),
        ]
        for key, _ in extra:
            v = _metric(run, key)
            counted = key in ("collisions", "robot_collisions")
            row.append(int(v) if counted and v is not None and math.isfinite(v) else v)
        rows.append(row)
    return Table(headers, rows, align=["l", "l"] + ["r"] * (len(headers) - 2))


#: Columns of the compact table `nonholo run` prints, in order; absent keys are left out.
RUN_COLUMNS = (
    "rms_ex",
    "rms_ey",
    "mae_ex",
    "mae_ey",
    "max_error",
    "final_error",
    "settling_time",
    "control_effort",
    "delta_u_rms",
    "halted",
    "collisions",
    "min_clearance",
    "robot_collisions",
    "min_robot_clearance",
)


#: The columns of the default (narrow, ~110 characters) ``nonholo run`` table; ``--wide`` shows
#: every :data:`RUN_COLUMNS` entry (the JSON always holds every metric).
NARROW_COLUMNS = (
    "rms_ex",
    "rms_ey",
    "max_error",
    "final_error",
    "settling_time",
    "halted",
    "collisions",
    "min_clearance",
    "robot_collisions",
    "min_robot_clearance",
)


def run_table(result: Any, *, wide: bool = False) -> Table:
    """The controller × robot metric table of ``nonholo run``: :data:`NARROW_COLUMNS` (a
    ``halted`` column only when a run was halted), or the controller kind and every
    :data:`RUN_COLUMNS` with ``wide``."""
    result = folded(result)
    keys = [k for k in (RUN_COLUMNS if wide else NARROW_COLUMNS) if _has(result, k)]
    if not wide and all(not _metric(run, "halted") for run in result.runs):
        keys = [k for k in keys if k != "halted"]
    rows: list[list[Cell]] = []
    for run in result.runs:
        row: list[Cell] = [str(run.controller), *([str(run.kind)] if wide else []), int(run.robot)]
        row += agent_cells(result, run.robot)
        for k in keys:
            v = _metric(run, k)
            if k == "settling_time":
                row.append(_settling(v))
            elif k in ("halted", "collisions", "robot_collisions") and v is not None and math.isfinite(v):
                row.append(int(v))
            else:
                row.append(v)
        rows.append(row)
    headers = ["controller", *(["kind"] if wide else []), "robot", *agent_headers(result), *keys]
    left = 2 if wide else 1
    return Table(headers, rows, align=["l"] * left + ["r"] * (len(headers) - left))


def _rms_position(run: Any) -> float | None:
    ex, ey = _metric(run, "rms_ex"), _metric(run, "rms_ey")
    return None if ex is None or ey is None else math.hypot(ex, ey)


def overview_table(results: Iterable[Any], sections: Mapping[str, str] | None = None) -> Table:
    """One row per scenario: description, controllers, robots and the lowest RMS ‖e‖. Each name
    links to its section: the heading ``sections[name]`` when given (a result shown inside
    another section), else the heading named after the scenario."""
    sections = sections or {}
    rows: list[list[Cell]] = []
    for res in map(folded, results):
        scored = [(e, run) for run in res.runs if (e := _rms_position(run)) is not None and math.isfinite(e)]
        best = min(scored, key=lambda p: p[0]) if scored else None
        controllers = list(dict.fromkeys(str(run.controller) for run in res.runs))
        rows.append(
            [
                f"[{res.name}](#{_anchor(sections.get(res.name, res.name))})",
                str(res.description),
                ", ".join(controllers),
                len({run.robot for run in res.runs}),
                None if best is None else best[0],
                None
                if best is None
                else (
                    f"{best[1].controller} r{best[1].robot}" if _multi_robot(res) else str(best[1].controller)
                ),
            ]
        )
    return Table(
        ["scenario", "description", "controllers", "robots", "lowest RMS ‖e‖ [m]", "by"],
        rows,
        align=["l", "l", "l", "r", "r", "l"],
    )


def _anchor(name: str) -> str:
    """GitHub's heading anchor: lower case, punctuation dropped, spaces to hyphens."""
    keep = "".join(c for c in name.lower() if c.isalnum() or c in " -_")
    return keep.replace(" ", "-")


def mode_table(result: Any, names: Mapping[int, str] | None = None) -> Table | None:
    """Per controller and robot with a non-zero ``mode``: time spent in each mode [s], the number of
    episodes (entries) of each non-zero mode and the number of switches; ``None`` if every mode
    is 0. ``names`` maps codes to names (default: the MPC + APF supervisor's, spec mpc-apf.md §12).
    """
    result = folded(result)
    names = mode_names(result) if names is None else names
    per_run: list[tuple[str, int, list[tuple[float, float, int]]]] = []
    for label, traj in getattr(result, "trajectories", {}).items():
        mode = getattr(traj, "mode", None)
        if mode is None:
            continue
        mode = np.asarray(mode)
        for r in range(mode.shape[1]):
            if np.any(mode[:, r] != 0):
                per_run.append((str(label), r, mode_intervals(np.asarray(traj.t), mode[:, r])))
    if not per_run:
        return None
    codes = sorted({code for _, _, spans in per_run for _, _, code in spans})
    label_of = {c: names.get(c, f"mode {c}") for c in codes}
    headers = ["controller", "robot", *agent_headers(result)] + [f"{label_of[c]} [s]" for c in codes]
    headers += [f"{label_of[c]} episodes" for c in codes if c != 0] + ["switches"]
    rows: list[list[Cell]] = []
    for label, r, spans in per_run:
        row: list[Cell] = [label, r, *agent_cells(result, r)]
        row += [sum(t1 - t0 for t0, t1, code in spans if code == c) for c in codes]
        row += [sum(code == c for _, _, code in spans) for c in codes if c != 0]
        rows.append([*row, len(spans) - 1])
    return Table(headers, rows, caption="Controller modes", align=["l"] + ["r"] * (len(headers) - 1))
