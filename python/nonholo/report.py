"""Metric tables and Markdown reports of scenario results.

Data apart from rendering: ``*_table`` functions turn results into :class:`Table` values (headers
and raw cells), ``render_markdown`` / ``render_text`` format them (numbers to 4 significant
digits), and :func:`write_report` writes ``report.md``, ``results.json`` and the figures of
:mod:`nonholo.plotting`. Everything works on any object with the ``ScenarioResult`` attributes
(``name``, ``description``, ``runs``, ``trajectories``, ``to_json``).

Spherical-robot scenarios (``spherical-*``, controllers labelled ``"FLC"`` and ``"MPC"``) get
the layout of the paper they reproduce (Keymasi-Khalaji et al., *Sci. Rep.* 15:13859, 2025;
spec ``spherical.md`` §8): :func:`paper_table` per robot with the paper's own Table 3–5 below it
(numbers in :mod:`nonholo.paper`), :func:`reference_table` against the spec's §10.1 reference run,
and :func:`claims_table` / :func:`claims_summary`, which test the paper's four claims on the
measured numbers. Scenarios whose controller switches modes (the MPC + APF supervisor) get
:func:`mode_table`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

import numpy as np

from .studies import PAPER_LAW_PREFIX

__all__ = [
    "CLAIMS",
    "ClaimCheck",
    "Table",
    "check_claims",
    "claims_markdown",
    "claims_summary",
    "claims_table",
    "error_table",
    "fmt",
    "has_paper_layout",
    "input_names",
    "input_table",
    "is_spherical",
    "mode_table",
    "model_l_markdown",
    "overview_table",
    "paper_run",
    "paper_table",
    "reference_table",
    "render_markdown",
    "render_report",
    "render_text",
    "robots",
    "run_labels",
    "run_table",
    "scenario_markdown",
    "summary_table",
    "write_report",
    "write_results_json",
]

Cell = Union[str, float, int, bool, None]

#: Row labels of the statistic tables and the metric-key prefix of each.
STATISTICS: tuple[tuple[str, str], ...] = (("RMS", "rms"), ("MAE", "mae"), ("MSE", "mse"), ("Max", "max"))

_ERROR_KEYS = {"ex", "ey"}


@dataclass
class Table:
    """A table as data: a caption, column headers and rows of raw cells."""

    headers: list[str]
    rows: list[list[Cell]] = field(default_factory=list)
    caption: str = ""
    #: Per column, ``"l"`` or ``"r"``; default: first column left, the rest right.
    align: list[str] | None = None

    def alignment(self) -> list[str]:
        return self.align or ["l"] + ["r"] * (len(self.headers) - 1)


# --- formatting ---------------------------------------------------------------------------


def fmt(value: Cell, digits: int = 4) -> str:
    """A cell as text: floats to ``digits`` significant digits, ``None`` as an em dash."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "n/a"
        if math.isinf(value):
            return "∞" if value > 0 else "−∞"
        if value == 0.0:
            return "0"
        return f"{value:.{digits}g}"
    return str(value)


def _md_escape(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_markdown(table: Table, digits: int = 4) -> str:
    """A GitHub-flavoured Markdown table (with its caption in bold above it, if any)."""
    cells = [[_md_escape(fmt(c, digits)) for c in row] for row in table.rows]
    sep = {"l": ":---", "r": "---:", "c": ":---:"}
    lines = []
    if table.caption:
        lines += [f"**{_md_escape(table.caption)}**", ""]
    lines.append("| " + " | ".join(_md_escape(h) for h in table.headers) + " |")
    lines.append("| " + " | ".join(sep[a] for a in table.alignment()) + " |")
    lines += ["| " + " | ".join(row) + " |" for row in cells]
    return "\n".join(lines) + "\n"


def render_text(table: Table, digits: int = 4) -> str:
    """A plain-text table with padded columns, for a terminal."""
    cells = [[fmt(c, digits) for c in row] for row in table.rows]
    widths = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(table.headers)]

    def line(values: Sequence[str]) -> str:
        parts = [v.ljust(w) if a == "l" else v.rjust(w) for v, w, a in zip(values, widths, table.alignment())]
        return "  ".join(parts).rstrip()

    out = [line(table.headers), line(["-" * w for w in widths])] + [line(r) for r in cells]
    if table.caption:
        out.insert(0, table.caption)
    return "\n".join(out) + "\n"


# --- data ---------------------------------------------------------------------------------


def _metric(run: Any, key: str) -> float | None:
    value = run.metrics.get(key)
    return None if value is None else float(value)


def _multi_robot(result: Any) -> bool:
    return len({run.robot for run in result.runs}) > 1


def run_labels(result: Any) -> list[str]:
    """Column label per run: the controller label, plus ``r<i>`` when robots differ."""
    multi = _multi_robot(result)
    return [f"{run.controller} r{run.robot}" if multi else str(run.controller) for run in result.runs]


def input_names(result: Any, run: Any) -> list[str]:
    """Input names of a run: its trajectory's ``input_names`` that have metrics, else from the keys."""
    traj = getattr(result, "trajectories", {}).get(run.controller)
    names = [n for n in (getattr(traj, "input_names", None) or []) if f"rms_{n}" in run.metrics]
    if names:
        return names
    return [k[4:] for k in run.metrics if k.startswith("rms_") and k[4:] not in _ERROR_KEYS]


def robots(result: Any) -> list[int]:
    """The robot indices of a result's runs, in first-seen order."""
    return list(dict.fromkeys(int(run.robot) for run in result.runs))


def _selected(result: Any, robot: int | None) -> list[tuple[str, Any]]:
    """``(column label, run)`` of every run, or of one robot's runs (then labelled by controller)."""
    if robot is None:
        return list(zip(run_labels(result), result.runs))
    return [(str(run.controller), run) for run in result.runs if int(run.robot) == robot]


def _robot_note(robot: int | None) -> str:
    return "" if robot is None else f", robot {robot}"


def error_table(result: Any, robot: int | None = None) -> Table:
    """Tracking-error statistics: rows RMS / MAE / MSE / Max, columns e_x, e_y per run (m, m²).

    With ``robot``, only that robot's runs, one column pair per controller (the papers' layout).
    """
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
    return Table(headers, rows, caption=f"Tracking error e = r − p [m] (MSE in m²){_robot_note(robot)}")


def input_table(result: Any, robot: int | None = None) -> Table:
    """Input statistics: rows RMS / MAE / MSE / Max, columns each input per run (or per controller
    for one ``robot``)."""
    from .plotting import input_unit  # numpy only; matplotlib stays unimported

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
    return Table(headers, rows, caption=f"Inputs: {listing} (MSE in squared units){_robot_note(robot)}")


def _has(result: Any, key: str) -> bool:
    return any(key in run.metrics for run in result.runs)


def _settling(value: float | None) -> Cell:
    if value is None:
        return None
    return value if math.isfinite(value) else "not settled"


def summary_table(result: Any) -> Table:
    """Per run: final / max error, settling time, control effort, Δu RMS, halted (+ obstacles)."""
    headers = [
        "controller",
        "kind",
        "robot",
        "final error [m]",
        "max error [m]",
        "settling time [s]",
        "control effort",
        "Δu RMS",
        "halted",
    ]
    extra = [
        (k, h)
        for k, h in (("collisions", "collisions"), ("min_clearance", "min clearance [m]"))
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
            _metric(run, "final_error"),
            _metric(run, "max_error"),
            _settling(_metric(run, "settling_time")),
            _metric(run, "control_effort"),
            _metric(run, "delta_u_rms"),
            None if halted is None else bool(halted),
        ]
        for key, _ in extra:
            v = _metric(run, key)
            row.append(int(v) if key == "collisions" and v is not None and math.isfinite(v) else v)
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
)


def run_table(result: Any) -> Table:
    """The compact controller × robot metric table of ``nonholo run``."""
    keys = [k for k in RUN_COLUMNS if _has(result, k)]
    rows: list[list[Cell]] = []
    for run in result.runs:
        row: list[Cell] = [str(run.controller), str(run.kind), int(run.robot)]
        for k in keys:
            v = _metric(run, k)
            if k == "settling_time":
                row.append(_settling(v))
            elif k in ("halted", "collisions") and v is not None and math.isfinite(v):
                row.append(int(v))
            else:
                row.append(v)
        rows.append(row)
    return Table(["controller", "kind", "robot", *keys], rows, align=["l", "l"] + ["r"] * (len(keys) + 1))


def _rms_position(run: Any) -> float | None:
    ex, ey = _metric(run, "rms_ex"), _metric(run, "rms_ey")
    return None if ex is None or ey is None else math.hypot(ex, ey)


def overview_table(results: Iterable[Any]) -> Table:
    """One row per scenario: description, controllers, robots and the lowest RMS ‖e‖."""
    rows: list[list[Cell]] = []
    for res in results:
        scored = [(e, run) for run in res.runs if (e := _rms_position(run)) is not None and math.isfinite(e)]
        best = min(scored, key=lambda p: p[0]) if scored else None
        controllers = list(dict.fromkeys(str(run.controller) for run in res.runs))
        rows.append(
            [
                f"[{res.name}](#{_anchor(res.name)})",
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


def _seed(result: Any) -> Any:
    seed = getattr(result, "seed", None)
    if seed is None:
        try:
            seed = json.loads(result.to_json()).get("seed")
        except (AttributeError, ValueError, TypeError):
            seed = None
    return seed


# --- the spherical-robot paper (spec spherical.md §8) -------------------------------------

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
    runs = [run for run in result.runs if int(run.robot) == robot]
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


def _traj_of(result: Any, run: Any) -> Any | None:
    return getattr(result, "trajectories", {}).get(run.controller) if run is not None else None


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
    from .paper import PAPER_COLUMNS, PAPER_ROWS, paper_table_for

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
    from .paper import reference_runs_for

    reference = reference_runs_for(str(result.name))
    if reference is None:
        return None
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


#: The paper's claims tested by :func:`check_claims`: key, statement, compared quantity.
CLAIMS: tuple[tuple[str, str, str], ...] = (
    ("a", "lower position-error RMS for MPC than FLC", "√(RMS e_x² + RMS e_y²) [m]"),
    ("b", "lower torques for MPC than FLC", "√(RMS τ_β² + RMS τ_φ²) [N·m]"),
    ("c", "faster convergence for MPC than FLC", "reach time: first ‖e‖ < threshold [s]"),
    ("d", "no collision for either controller", "min clearance [m]"),
)


@dataclass(frozen=True)
class ClaimCheck:
    """One claim tested on one robot of one scenario.

    ``flc`` and ``mpc`` are the compared quantity of :data:`CLAIMS` (``inf`` = never settled /
    no obstacle); ``holds`` is ``None`` when a number is missing; ``note`` names halted runs and,
    for claim (d), the collision counts.
    """

    scenario: str
    robot: int
    claim: str
    flc: float | None
    mpc: float | None
    holds: bool | None
    note: str = ""

    @property
    def verdict(self) -> str:
        """``"holds"``, ``"does not hold"`` or ``"n/a"``."""
        return "n/a" if self.holds is None else ("holds" if self.holds else "does not hold")


def _norm(run: Any, a: str, b: str) -> float | None:
    va, vb = _metric(run, a), _metric(run, b)
    return None if va is None or vb is None else math.hypot(va, vb)


def _lower(mpc: float | None, flc: float | None) -> bool | None:
    """``mpc < flc`` strictly (``inf < inf`` is false: neither settled); ``None`` if unknown/NaN."""
    if mpc is None or flc is None or math.isnan(mpc) or math.isnan(flc):
        return None
    return mpc < flc


def _collision_free(run: Any) -> bool | None:
    clearance, collisions = _metric(run, "min_clearance"), _metric(run, "collisions")
    if clearance is None or math.isnan(clearance):
        return None
    return clearance > 0.0 and (collisions is None or collisions == 0.0)


def _halt_note(result: Any, label: str, run: Any) -> str:
    halted = _metric(run, "halted")
    if not halted:
        return ""
    traj = _traj_of(result, run)
    for env, step, reason in getattr(traj, "halts", None) or []:
        if int(env) == int(run.robot):
            return f"{label} halted at step {step} ({reason})"
    return f"{label} halted"


def _convergence(run: Any) -> float | None:
    """How fast the start-up error is removed: ``reach_time`` (first time ‖e‖ is below the
    settling threshold), else ``settling_time`` for results without it. The settling time of an
    obstacle run is set by the last obstacle passage, not by convergence."""
    reach = _metric(run, "reach_time")
    return _metric(run, "settling_time") if reach is None else reach


def check_claims(results: Iterable[Any]) -> list[ClaimCheck]:
    """The paper's claims (:data:`CLAIMS`) on every robot of every spherical result with FLC and MPC.

    (a) MPC has the lower √(rms_ex² + rms_ey²); (b) MPC has the lower √(rms_tau_beta² +
    rms_tau_phi²), the RMS of the torque vector; (c) MPC reaches ‖e‖ below the settling threshold
    first (``reach_time``; never counts as ∞, and two runs that never get there, or get there at
    the same sample, do not make the claim hold); (d) both runs have
    ``collisions == 0`` and ``min_clearance > 0``. Comparisons are strict.
    """
    checks: list[ClaimCheck] = []
    for res in results:
        if not has_paper_layout(res):
            continue
        for robot in robots(res):
            flc, mpc = paper_run(res, robot, "FLC"), paper_run(res, robot, "MPC")
            halts = "; ".join(n for n in (_halt_note(res, "FLC", flc), _halt_note(res, "MPC", mpc)) if n)
            name = str(res.name)
            pos = (_norm(flc, "rms_ex", "rms_ey"), _norm(mpc, "rms_ex", "rms_ey"))
            tau = (_norm(flc, "rms_tau_beta", "rms_tau_phi"), _norm(mpc, "rms_tau_beta", "rms_tau_phi"))
            settle = (_convergence(flc), _convergence(mpc))
            for key, (f, m) in (("a", pos), ("b", tau), ("c", settle)):
                checks.append(ClaimCheck(name, robot, key, f, m, _lower(m, f), halts))
            free = (_collision_free(flc), _collision_free(mpc))
            holds = None if None in free else all(free)
            counts = [_metric(r, "collisions") for r in (flc, mpc)]
            parts = [halts] if halts else []
            if None not in counts:
                parts.insert(0, f"collisions FLC {fmt(counts[0])}, MPC {fmt(counts[1])}")
            clear = (_metric(flc, "min_clearance"), _metric(mpc, "min_clearance"))
            checks.append(ClaimCheck(name, robot, "d", clear[0], clear[1], holds, "; ".join(parts)))
    return checks


def _claim_cell(claim: str, value: float | None) -> Cell:
    return _settling(value) if claim == "c" else value


def claims_table(results: Iterable[Any]) -> Table:
    """One row per spherical scenario, robot and claim: the FLC and MPC numbers and the verdict."""
    quantity = {key: q for key, _, q in CLAIMS}
    rows: list[list[Cell]] = [
        [
            c.scenario,
            c.robot,
            f"({c.claim})",
            quantity[c.claim],
            _claim_cell(c.claim, c.flc),
            _claim_cell(c.claim, c.mpc),
            c.verdict,
            c.note,
        ]
        for c in check_claims(results)
    ]
    return Table(
        ["scenario", "robot", "claim", "quantity", "FLC", "MPC", "result", "note"],
        rows,
        caption="The paper's claims, measured per scenario and robot",
        align=["l", "r", "l", "l", "r", "r", "l", "l"],
    )


def claims_summary(results: Iterable[Any]) -> list[str]:
    """One line per claim: in how many (scenario, robot) cases it holds, does not hold, or is n/a."""
    checks = check_claims(results)
    lines = []
    for key, statement, _ in CLAIMS:
        mine = [c for c in checks if c.claim == key]
        held = sum(c.holds is True for c in mine)
        failed = sum(c.holds is False for c in mine)
        line = f"({key}) {statement}: holds in {held} of {len(mine)} cases, does not hold in {failed}"
        unknown = len(mine) - held - failed
        lines.append(line + (f", not measurable in {unknown}" if unknown else ""))
    return lines


CLAIMS_HEADING = "The paper's claims in this reproduction"


def claims_markdown(results: Sequence[Any]) -> str:
    """The report section testing the paper's claims on the measured numbers (empty without any
    spherical result with FLC and MPC). Every verdict and count is computed from the metrics."""
    table = claims_table(results)
    if not table.rows:
        return ""
    scenarios = list(dict.fromkeys(str(row[0]) for row in table.rows))
    parts = [
        f"## {CLAIMS_HEADING}",
        "",
        "Keymasi-Khalaji, Mokhtari & Bathaei (*Sci. Rep.* 15:13859, 2025) compare their Taylor-series "
        "predictive controller (MPC) with feedback linearisation (FLC), both driving a torque law, and "
        "state that MPC tracks more closely (a), needs less torque (b) and converges faster (c), and "
        "that the robot avoids every obstacle (d). Each claim is tested below on every robot "
        f"(starting point) of {len(scenarios)} scenario(s): {', '.join(scenarios)}. Convergence (c): "
        "the first time ‖e‖ is below the scenario's settling threshold (0.05 m unless the scenario "
        "sets another), i.e. how fast the start-up error is removed (the settling time of an obstacle "
        "run is set by the last obstacle passage instead). A case is one (scenario, robot) pair.",
        "",
    ]
    parts += [f"- {line}" for line in claims_summary(results)]
    parts += ["", render_markdown(table)]
    return "\n".join(parts)


# --- controller modes (switching supervisors) ---------------------------------------------


def mode_table(result: Any, names: Mapping[int, str] | None = None) -> Table | None:
    """Per controller and robot with a non-zero ``mode``: time spent in each mode [s], the number of
    episodes (entries) of each non-zero mode and the number of switches; ``None`` if every mode
    is 0. ``names`` maps codes to names (default: the MPC + APF supervisor's, spec mpc-apf.md §12).
    """
    from .plotting import mode_intervals, mode_names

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
    headers = ["controller", "robot"] + [f"{label_of[c]} [s]" for c in codes]
    headers += [f"{label_of[c]} episodes" for c in codes if c != 0] + ["switches"]
    rows: list[list[Cell]] = []
    for label, r, spans in per_run:
        row: list[Cell] = [label, r]
        row += [sum(t1 - t0 for t0, t1, code in spans if code == c) for c in codes]
        row += [sum(code == c for _, _, code in spans) for c in codes if c != 0]
        rows.append([*row, len(spans) - 1])
    return Table(headers, rows, caption="Controller modes", align=["l"] + ["r"] * (len(headers) - 1))


# --- documents ----------------------------------------------------------------------------


def scenario_markdown(result: Any, images: Mapping[str, str] | None = None) -> str:
    """The Markdown section of one scenario: description, figures and its tables.

    ``images`` maps ``"paths"`` / ``"errors"`` / ``"inputs"`` (and ``"modes"``) to paths relative to
    the report. A spherical result with FLC and MPC runs (:func:`has_paper_layout`) gets, per robot,
    :func:`paper_table` (with the paper's own table when there is one) in place of the generic error
    and input tables, then :func:`reference_table`; any other result gets :func:`error_table` and
    :func:`input_table` per robot. A result with controller modes also gets :func:`mode_table`.
    """
    images = images or {}
    parts = [f"## {result.name}", ""]
    if result.description:
        parts += [str(result.description), ""]
    seed = _seed(result)
    steps = _steps(result)
    facts = [f"{len(result.runs)} run(s)"]
    if steps:
        facts.append(f"{steps[0]} steps of {fmt(steps[1])} s")
    control = getattr(result, "control", None)
    if control:
        facts.append(
            "control held over each step" if control == "held" else "control evaluated at every RK stage"
        )
    agents = int(getattr(result, "n_agents", 1) or 1)
    if agents > 1:
        facts.append(f"{agents} agents per environment")
    if seed is not None:
        facts.append(f"seed {seed}")
    parts += ["; ".join(facts) + ".", ""]
    if "paths" in images:
        parts += [f"![{result.name}: paths]({images['paths']})", ""]
    paper = has_paper_layout(result)
    # one table per robot when there are several: columns stay one group per controller
    per_robot: list[int | None] = list(robots(result)) if _multi_robot(result) else [None]
    if paper:
        parts += [render_markdown(paper_table(result, r)) for r in robots(result)]
    else:
        parts += [render_markdown(error_table(result, r)) for r in per_robot]
    if "errors" in images:
        parts += [f"![{result.name}: tracking error]({images['errors']})", ""]
    if not paper:
        for r in per_robot:
            inputs = input_table(result, r)
            if len(inputs.headers) > 1:
                parts += [render_markdown(inputs)]
    if "inputs" in images:
        parts += [f"![{result.name}: inputs]({images['inputs']})", ""]
    modes = mode_table(result)
    if modes is not None:
        parts += [render_markdown(modes)]
    if "modes" in images:
        parts += [f"![{result.name}: controller modes]({images['modes']})", ""]
    reference = reference_table(result) if paper else None
    if reference is not None:
        parts += [render_markdown(reference)]
    parts += ["**Settling time, final error, effort**", "", render_markdown(summary_table(result))]
    return "\n".join(parts)


def _steps(result: Any) -> tuple[int, float] | None:
    for traj in getattr(result, "trajectories", {}).values():
        try:
            return len(traj.t) - 1, float(traj.dt)
        except (AttributeError, TypeError):
            return None
    return None


def render_report(
    results: Sequence[Any],
    images: Mapping[str, Mapping[str, str]] | None = None,
    title: str = "nonholo demo report",
    extra_sections: Sequence[str] = (),
) -> str:
    """The whole report: an overview table with one row per scenario, the section testing the
    paper's claims (:func:`claims_markdown`, when there are spherical results), then one section
    per scenario.

    ``images`` maps a scenario name to its ``scenario_markdown`` images.
    """
    images = images or {}
    parts = [
        f"# {title}",
        "",
        "Every built-in scenario, run by `nonholo demo`. Errors are e = r − p (reference minus "
        "tracked point), in the world frame; statistics over the whole run.",
        "",
        render_markdown(overview_table(results)),
    ]
    studies = [r for r in results if str(r.name).startswith(PAPER_LAW_PREFIX)]
    scenarios = [r for r in results if not str(r.name).startswith(PAPER_LAW_PREFIX)]
    claims = claims_markdown(scenarios)
    if claims:
        parts.append(claims)
    if studies:
        parts.append(model_l_markdown(studies, images))
    parts += [section for section in extra_sections if section]
    for res in scenarios:
        parts.append(scenario_markdown(res, images.get(res.name)))
    return "\n".join(parts)


MODEL_L_HEADING = "Model L under the paper's laws"


def model_l_markdown(studies: Sequence[Any], images: Mapping[str, Mapping[str, str]] | None = None) -> str:
    """The report section of :func:`nonholo.studies.paper_laws_on_model_l`: the count of singular
    runs (computed), the per-run outcomes and the paths."""
    from .studies import singularity_summary, singularity_table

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
    return "\n".join(parts)


def write_results_json(results: Sequence[Any], path: str | Path) -> Path:
    """``{"scenarios": [ScenarioResult.to_json(), ...]}`` to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"scenarios": [json.loads(r.to_json()) for r in results]}
    path.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    return path


def write_report(
    results: Sequence[Any],
    out_dir: str | Path,
    *,
    plots: bool = True,
    title: str = "nonholo demo report",
    extra_sections: Sequence[str] = (),
) -> Path:
    """Writes ``report.md``, ``results.json`` and (if ``plots``) the PNGs into ``out_dir``.

    Returns the path of ``report.md``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    images: dict[str, dict[str, str]] = {}
    if plots:
        from . import plotting

        stems: set[str] = set()
        for res in results:
            stem = plotting.slug(res.name)
            while stem in stems:  # two scenarios with one slug keep separate files
                stem += "_"
            stems.add(stem)
            if str(res.name).startswith(PAPER_LAW_PREFIX):  # the Model L study shows its paths only
                obstacles = getattr(res, "obstacles", None)
                files = {"paths": plotting.plot_paths(res, out / f"{stem}_paths.png", obstacles=obstacles)}
            else:
                files = plotting.save_scenario_plots(res, out, stem=stem)
            images[res.name] = {k: p.name for k, p in files.items()}
    write_results_json(results, out / "results.json")
    report = out / "report.md"
    report.write_text(render_report(results, images, title, extra_sections), encoding="utf-8")
    return report
