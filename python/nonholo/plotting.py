"""Matplotlib figures of scenario results: Cartesian paths, tracking errors, inputs.

matplotlib is an optional dependency (``pip install nonholo[plot]``) and is imported lazily,
inside the functions, through the object-oriented API with the Agg canvas: nothing here touches
pyplot's global state or the user's backend, and every figure is released once saved.

A figure is built from *layers*, plain functions ``draw_*(ax, ...)`` that add one kind of artist
to an axes (reference, robot paths, start markers, obstacles). A new overlay is one more
``draw_*`` function and one call in the ``plot_*`` function that composes the figure.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import NonholoError

__all__ = [
    "MissingPlotDependency",
    "Series",
    "draw_obstacles",
    "draw_reference",
    "draw_robot_paths",
    "draw_start_markers",
    "input_unit",
    "plot_errors",
    "plot_inputs",
    "plot_paths",
    "save_scenario_plots",
    "series",
    "slug",
]


class MissingPlotDependency(NonholoError, ImportError):
    """matplotlib is not installed; plots need the ``plot`` extra."""


#: Units of common input names, used when a trajectory does not carry its own ``input_units``.
INPUT_UNITS: dict[str, str] = {
    "v": "m/s",
    "omega": "rad/s",
    "w": "rad/s",
    "a": "m/s²",
    "alpha": "rad/s²",
    "wl": "rad/s",
    "wr": "rad/s",
    "omega_l": "rad/s",
    "omega_r": "rad/s",
    "tau": "N·m",
    "tau1": "N·m",
    "tau2": "N·m",
    "tau_1": "N·m",
    "tau_2": "N·m",
    "tau_x": "N·m",
    "tau_y": "N·m",
}

_LINESTYLES = ("-", "--", "-.", ":")


def _matplotlib() -> tuple[Any, Any]:
    """Imports matplotlib on first use; returns ``(Figure, FigureCanvasAgg)``."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise MissingPlotDependency(
            "plotting needs matplotlib: install it with `pip install nonholo[plot]`"
        ) from exc
    return Figure, FigureCanvasAgg


def _new_figure(
    nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float], sharex: bool = False
) -> tuple[Any, list[Any]]:
    Figure, FigureCanvasAgg = _matplotlib()
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
    return fig, [ax for row in axes for ax in row]


def _save(fig: Any, path: str | Path, dpi: int) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    fig.clear()  # release the artists now; the Figure is not registered with pyplot
    return path


def slug(name: str) -> str:
    """A file-name-safe form of a scenario name (``"Diamond / FL"`` → ``"diamond_fl"``)."""
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", name.strip()).strip("_").lower()
    return s or "scenario"


def input_unit(name: str, traj: Any = None) -> str:
    """Unit of input ``name``: the trajectory's own ``input_units`` if it has them, else a table."""
    units = getattr(traj, "input_units", None)
    names = list(getattr(traj, "input_names", []) or [])
    if units is not None and name in names:
        unit = units[names.index(name)]
        if unit:
            return str(unit)
    return INPUT_UNITS.get(name, INPUT_UNITS.get(name.lower(), ""))


def _with_unit(label: str, unit: str) -> str:
    return f"{label} [{unit}]" if unit else label


@dataclass(frozen=True)
class Series:
    """One robot of one controller's trajectory, with its plot style."""

    controller: str
    robot: int
    traj: Any
    color: str
    linestyle: str
    label: str

    @property
    def xy(self) -> np.ndarray:
        """Positions ``(T+1, 2)`` from the state columns named ``x`` and ``y`` (else 0 and 1)."""
        names = list(getattr(self.traj, "state_names", []) or [])
        ix = names.index("x") if "x" in names else 0
        iy = names.index("y") if "y" in names else 1
        x = np.asarray(self.traj.x)
        return np.stack([x[:, self.robot, ix], x[:, self.robot, iy]], axis=1)


def series(result: Any) -> list[Series]:
    """Every (controller, robot) pair of a result, in trajectory order, with colours and styles.

    One colour per controller and one line style per robot when several controllers are compared;
    one colour per robot when there is a single controller (formations).
    """
    trajs: Mapping[str, Any] = result.trajectories
    colors = [f"C{i}" for i in range(10)]
    out: list[Series] = []
    single = len(trajs) == 1
    for ci, (label, traj) in enumerate(trajs.items()):
        n = int(np.asarray(traj.x).shape[1])
        for r in range(n):
            if single:
                color, ls = colors[r % 10], _LINESTYLES[(r // 10) % len(_LINESTYLES)]
            else:
                color, ls = colors[ci % 10], _LINESTYLES[r % len(_LINESTYLES)]
            name = label if n == 1 else f"{label} · robot {r}"
            out.append(Series(label, r, traj, color, ls, name))
    return out


def _reference(result: Any) -> np.ndarray | None:
    for traj in result.trajectories.values():
        ref = getattr(traj, "reference", None)
        if ref is not None:
            return np.asarray(ref)
    return None


# --- layers -------------------------------------------------------------------------------


def draw_reference(ax: Any, reference: np.ndarray | None) -> None:
    """The reference path ``(T+1, 2)`` as a thin dashed black line with a star at its start.

    Drawn above the robot paths, so it stays visible where the tracking is exact.
    """
    if reference is None or len(reference) == 0:
        return
    ref = np.asarray(reference)
    ax.plot(ref[:, 0], ref[:, 1], color="k", linestyle="--", linewidth=0.9, label="reference", zorder=4)
    ax.plot(ref[0, 0], ref[0, 1], marker="*", color="k", markersize=10, linestyle="none", zorder=6)


def draw_robot_paths(ax: Any, items: Iterable[Series]) -> None:
    """One line per (controller, robot) path, with a hollow square at its end."""
    for s in items:
        xy = s.xy
        ax.plot(
            xy[:, 0], xy[:, 1], color=s.color, linestyle=s.linestyle, linewidth=1.5, label=s.label, zorder=3
        )
        ax.plot(
            xy[-1, 0],
            xy[-1, 1],
            marker="s",
            markerfacecolor="none",
            color=s.color,
            linestyle="none",
            zorder=4,
        )


def draw_start_markers(ax: Any, items: Iterable[Series]) -> None:
    """A filled circle at every robot's initial position."""
    for s in items:
        xy = s.xy
        ax.plot(xy[0, 0], xy[0, 1], marker="o", color=s.color, linestyle="none", markersize=6, zorder=5)


def draw_obstacles(ax: Any, obstacles: Iterable[Any] | None, times: Sequence[float] | None = None) -> None:
    """Obstacles as grey patches; a moving one is drawn at each of ``times``, fading with time.

    Accepted forms (mappings or objects with these attributes): ``{"outlines": [(M, 2) arrays]}``
    — world-frame outlines at successive instants, as ``ScenarioResult.obstacles`` carries them
    (several outlines = a moving obstacle, drawn fading from the first to the last) —,
    ``{"circle": (cx, cy), "radius": r}`` or ``{"center": (cx, cy), "radius": r}`` for circles,
    ``{"vertices": [(x, y), ...]}`` for polygons; a callable ``at(t)`` (or ``pose_at``) returning
    an offset ``(dx, dy)`` makes one of the latter moving.
    """
    if not obstacles:
        return
    from matplotlib.patches import Circle, Polygon

    def get(o: Any, key: str) -> Any:
        return o.get(key) if isinstance(o, Mapping) else getattr(o, key, None)

    for ob in obstacles:
        outlines = get(ob, "outlines")
        if outlines is not None:
            n = len(outlines)
            for j, outline in enumerate(outlines):
                alpha = 0.45 if n == 1 else 0.12 + 0.43 * (j + 1) / n
                poly = Polygon(np.asarray(outline, dtype=float), closed=True)
                poly.set(facecolor="0.5", edgecolor="0.25", alpha=alpha, zorder=1)
                ax.add_patch(poly)
            continue
        center = get(ob, "center")
        if center is None:
            center = get(ob, "circle")
        verts = get(ob, "vertices")
        at = get(ob, "at") or get(ob, "pose_at")
        instants = list(times) if (callable(at) and times) else [None]
        for j, t in enumerate(instants):
            dx, dy = (0.0, 0.0) if t is None else tuple(np.asarray(at(t), dtype=float)[:2])
            alpha = 0.45 if len(instants) == 1 else 0.15 + 0.45 * (j + 1) / len(instants)
            patch: Any
            if center is not None:
                c = np.asarray(center, dtype=float)
                patch = Circle((c[0] + dx, c[1] + dy), float(get(ob, "radius")))
            elif verts is not None:
                patch = Polygon(np.asarray(verts, dtype=float) + np.array([dx, dy]), closed=True)
            else:
                continue
            patch.set(facecolor="0.5", edgecolor="0.25", alpha=alpha, zorder=1)
            ax.add_patch(patch)


# --- figures ------------------------------------------------------------------------------


def plot_paths(
    result: Any,
    path: str | Path,
    *,
    obstacles: Iterable[Any] | None = None,
    obstacle_times: Sequence[float] | None = None,
    dpi: int = 120,
) -> Path:
    """Cartesian paths of every robot per controller over the reference, equal aspect."""
    items = series(result)
    fig, (ax,) = _new_figure(figsize=(6.4, 5.6))
    draw_obstacles(ax, obstacles, obstacle_times)
    draw_reference(ax, _reference(result))
    draw_robot_paths(ax, items)
    draw_start_markers(ax, items)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{result.name}: paths (● start, □ end)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return _save(fig, path, dpi)


def plot_errors(result: Any, path: str | Path, *, dpi: int = 120) -> Path:
    """Tracking errors e_x and e_y (r − p) against time, one panel each."""
    items = series(result)
    fig, axes = _new_figure(2, 1, figsize=(7.0, 5.2), sharex=True)
    for axis, (ax, name) in enumerate(zip(axes, ("e_x", "e_y"))):
        for s in items:
            t = np.asarray(s.traj.t)
            e = np.asarray(s.traj.err)[:, s.robot, axis]
            ax.plot(t, e, color=s.color, linestyle=s.linestyle, linewidth=1.3, label=s.label)
        ax.axhline(0.0, color="k", linewidth=0.6, alpha=0.5)
        ax.set_ylabel(f"{name} [m]")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"{result.name}: tracking error")
    axes[0].legend(loc="best", fontsize="small")
    return _save(fig, path, dpi)


def _input_names(items: Sequence[Series]) -> list[str]:
    names: list[str] = []
    for s in items:
        nu = np.asarray(s.traj.u).shape[2]
        for n in getattr(s.traj, "input_names", None) or [f"u{i}" for i in range(nu)]:
            if n not in names:
                names.append(n)
    return names


def plot_inputs(result: Any, path: str | Path, *, dpi: int = 120) -> Path:
    """Inputs against time, one panel per input name (zero-order hold, as applied)."""
    items = series(result)
    names = _input_names(items)
    fig, axes = _new_figure(max(len(names), 1), 1, figsize=(7.0, 1.2 + 2.0 * max(len(names), 1)), sharex=True)
    for ax, name in zip(axes, names):
        unit = ""
        for s in items:
            traj_names = list(getattr(s.traj, "input_names", None) or [])
            if traj_names and name not in traj_names:
                continue
            j = traj_names.index(name) if traj_names else int(name[1:])
            u = np.asarray(s.traj.u)[:, s.robot, j]
            t = np.asarray(s.traj.t)
            # u[k] holds over [t[k], t[k+1]): a staircase with the time stamps as edges
            ax.stairs(
                u,
                t[: len(u) + 1],
                baseline=None,
                color=s.color,
                linestyle=s.linestyle,
                linewidth=1.2,
                label=s.label,
            )
            unit = unit or input_unit(name, s.traj)
        ax.set_ylabel(_with_unit(name, unit))
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"{result.name}: inputs")
    if names:
        axes[0].legend(loc="best", fontsize="small")
    return _save(fig, path, dpi)


def save_scenario_plots(
    result: Any, out_dir: str | Path, *, stem: str | None = None, dpi: int = 120
) -> dict[str, Path]:
    """Writes ``<stem>_paths.png``, ``<stem>_errors.png`` and ``<stem>_inputs.png`` into ``out_dir``.

    Returns the written files keyed by ``"paths"``, ``"errors"``, ``"inputs"``.
    """
    out = Path(out_dir)
    stem = stem or slug(result.name)
    obstacles = getattr(result, "obstacles", None)
    return {
        "paths": plot_paths(result, out / f"{stem}_paths.png", obstacles=obstacles, dpi=dpi),
        "errors": plot_errors(result, out / f"{stem}_errors.png", dpi=dpi),
        "inputs": plot_inputs(result, out / f"{stem}_inputs.png", dpi=dpi),
    }
