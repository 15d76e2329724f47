"""Metric tables and Markdown reports of scenario results.

Data apart from rendering: ``*_table`` functions turn results into :class:`Table` values (headers
and raw cells), ``render_markdown`` / ``render_text`` format them (numbers to 4 significant
digits), and :func:`write_report` writes ``report.md``, ``results.json`` and the figures of
:mod:`nonholo.plotting`. Everything works on any object with the ``ScenarioResult`` attributes
(``name``, ``description``, ``runs``, ``trajectories``, ``to_json``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

__all__ = [
    "Table",
    "error_table",
    "fmt",
    "input_names",
    "input_table",
    "overview_table",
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


# --- documents ----------------------------------------------------------------------------


def scenario_markdown(result: Any, images: Mapping[str, str] | None = None) -> str:
    """The Markdown section of one scenario: description, figures and its three tables.

    ``images`` maps ``"paths"`` / ``"errors"`` / ``"inputs"`` to paths relative to the report.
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
    if seed is not None:
        facts.append(f"seed {seed}")
    parts += ["; ".join(facts) + ".", ""]
    if "paths" in images:
        parts += [f"![{result.name}: paths]({images['paths']})", ""]
    # one table per robot when there are several: columns stay one group per controller
    per_robot: list[int | None] = list(robots(result)) if _multi_robot(result) else [None]
    parts += [render_markdown(error_table(result, r)) for r in per_robot]
    if "errors" in images:
        parts += [f"![{result.name}: tracking error]({images['errors']})", ""]
    for r in per_robot:
        inputs = input_table(result, r)
        if len(inputs.headers) > 1:
            parts += [render_markdown(inputs)]
    if "inputs" in images:
        parts += [f"![{result.name}: inputs]({images['inputs']})", ""]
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
) -> str:
    """The whole report: an overview table with one row per scenario, then one section each.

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
    for res in results:
        parts.append(scenario_markdown(res, images.get(res.name)))
    return "\n".join(parts)


def write_results_json(results: Sequence[Any], path: str | Path) -> Path:
    """``{"scenarios": [ScenarioResult.to_json(), ...]}`` to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"scenarios": [json.loads(r.to_json()) for r in results]}
    path.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    return path


def write_report(
    results: Sequence[Any], out_dir: str | Path, *, plots: bool = True, title: str = "nonholo demo report"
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
            files = plotting.save_scenario_plots(res, out, stem=stem)
            images[res.name] = {k: p.name for k, p in files.items()}
    write_results_json(results, out / "results.json")
    report = out / "report.md"
    report.write_text(render_report(results, images, title), encoding="utf-8")
    return report
