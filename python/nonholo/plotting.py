"""Matplotlib figures of scenario results: Cartesian paths, tracking errors, inputs, controller
modes, and 2-D slices of an explicit-MPC partition.

matplotlib is an optional dependency (``pip install nonholo[plot]``) and is imported lazily,
inside the functions, through the object-oriented API with the Agg canvas: nothing here touches
pyplot's global state or the user's backend, and every figure is released once saved.

A figure is built from *layers*, plain functions ``draw_*(ax, ...)`` that add one kind of artist
to an axes (reference, robot paths, start markers, obstacles). A new overlay is one more
``draw_*`` function and one call in the ``plot_*`` function that composes the figure.

Results with several agents per environment (``n_agents = K > 1``) are drawn folded
(:meth:`nonholo.ScenarioResult.fold_agents`): robot ``env·K + agent`` is one more robot, with its
own reference when the robots track different ones (:func:`draw_reference`).

Trajectories whose controller switches modes (``Trajectory.mode``, e.g. the MPC + APF supervisor
of spec mpc-apf.md §12: 0 = TRACK with the explicit law, 1 = TRACK with the online-QP fallback,
2 = AVOID) get the mode intervals shaded on the error and input plots and a mode timeline
(:func:`plot_modes`).

:func:`animate` draws a run frame by frame (robots to scale, trails, the reference, obstacles at
each frame's time) into a GIF or an MP4, with the writer and the obstacle geometry of
:mod:`nonholo.animation`.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._trajectory import folded
from .animation import (
    check_animation_path,
    drawn_radius,
    frame_indices,
    heading,
    obstacle_outlines,
    save_animation,
)
from .errors import NonholoError, ParameterError, ShapeError
from .plot_data import robust_limits, staircase

__all__ = [
    "ERROR_AXES",
    "INPUT_UNITS",
    "LEGEND_MAX_SERIES",
    "MODE_COLORS",
    "STATE_UNITS",
    "MissingPlotDependency",
    "Series",
    "animate",
    "draw_mode_spans",
    "draw_obstacles",
    "draw_reference",
    "draw_robot_paths",
    "draw_start_markers",
    "finish_plane",
    "input_unit",
    "mode_intervals",
    "mode_names",
    "modes_vary",
    "partition_slice_labels",
    "plot_errors",
    "plot_inputs",
    "plot_modes",
    "plot_partition_slice",
    "plot_paths",
    "save_scenario_plots",
    "series",
    "slug",
    "state_unit",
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
    # spherical robot (spec spherical.md §2): pendulum torques of the β and φ channels, and the
    # rates that are the inputs of its kinematic-only mode
    "tau_beta": "N·m",
    "tau_phi": "N·m",
    "beta_dot": "rad/s",
    "phi_dot": "rad/s",
}

#: Units of common state names (unicycle pose, spherical-robot configuration and rates).
STATE_UNITS: dict[str, str] = {
    "x": "m",
    "y": "m",
    "theta": "rad",
    "v": "m/s",
    "omega": "rad/s",
    "psi": "rad",
    "beta": "rad",
    "phi": "rad",
    "beta_dot": "rad/s",
    "phi_dot": "rad/s",
}


def _registry_modes() -> dict[str, list[str]]:
    """Mode names per controller kind, from the registry (``nonholo.registry()``)."""
    from ._native import registry

    return {str(c["kind"]): [str(m) for m in c["modes"]] for c in registry()["controllers"]}


def mode_names(result: Any) -> dict[int, str]:
    """The names of ``result``'s mode codes (``Trajectory.mode``): the registry's names of each
    controller's modes (``ScenarioResult.mode_names``, else by each run's ``kind``), merged in
    order; ``{code: "mode <code>"}`` for codes no controller names."""
    names: dict[int, str] = {}
    per_label = getattr(result, "mode_names", None) or {}
    lists: list[list[str]] = [list(v) for v in per_label.values()]
    if not lists:
        kinds = _registry_modes()
        lists = [kinds.get(str(getattr(run, "kind", "")), []) for run in getattr(result, "runs", []) or []]
    for modes in lists:
        for code, name in enumerate(modes):
            names.setdefault(code, name)
    return names


#: Shading colour per mode code; other codes cycle through ``C3``... .
MODE_COLORS: dict[int, str] = {0: "tab:green", 1: "tab:orange", 2: "tab:red"}

_MODE_ALPHA = {0: 0.08}  # TRACK explicit is the normal case: barely tinted

_LINESTYLES = ("-", "--", "-.", ":")

#: Up to this many (controller, robot) series a figure's legend names every robot; above it (a
#: fleet of several agents per environment, say) one entry per controller, ``"<label> · robots
#: 0–<R-1>"``, on its first robot's line.
LEGEND_MAX_SERIES = 12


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


class FigureClock:
    """The time spent on figures and animations, from their figure's creation
    (:func:`_new_figure`) to the written file, and the number of files; with ``progress`` set
    (a callable taking one line), one line per file. ``nonholo demo`` prints the total beside
    the rest of its time."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.files = 0
        self.progress: Any = None

    def reset(self) -> None:
        """Zero the totals (the progress callback is kept)."""
        self.seconds, self.files = 0.0, 0

    def started(self, fig: Any) -> None:
        """Marks the start of ``fig``'s work."""
        fig._nonholo_started = time.perf_counter()

    def finished(self, fig: Any, path: Path) -> None:
        """Adds ``fig``'s time since :meth:`started` (nothing if it was not started here)."""
        t0 = getattr(fig, "_nonholo_started", None)
        if t0 is None:
            return
        elapsed = time.perf_counter() - t0
        fig._nonholo_started = None
        self.seconds += elapsed
        self.files += 1
        if self.progress is not None:
            self.progress(f"figure {path.name} ({elapsed:.1f} s)")


#: The process-wide :class:`FigureClock`.
FIGURES = FigureClock()


def _new_figure(
    nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float], sharex: bool = False
) -> tuple[Any, list[Any]]:
    Figure, FigureCanvasAgg = _matplotlib()
    fig = Figure(figsize=figsize, layout="constrained")
    FIGURES.started(fig)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
    return fig, [ax for row in axes for ax in row]


def _save(fig: Any, path: str | Path, dpi: int) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    fig.clear()  # release the artists now; the Figure is not registered with pyplot
    FIGURES.finished(fig, path)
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


def state_unit(name: str) -> str:
    """Unit of state ``name`` from :data:`STATE_UNITS` (empty if unknown)."""
    return STATE_UNITS.get(name, STATE_UNITS.get(name.lower(), ""))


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
    #: The controller's marker when several controllers are compared ("" for none): their
    #: curves often coincide (MPC and FLC tracking the same reference), and staggered hollow
    #: markers keep each one visible under the others.
    marker: str = ""
    #: The controller's position among the compared ones (staggers the markers).
    slot: int = 0

    def marks(self, n: int, per_line: int = 14) -> dict[str, Any]:
        """Matplotlib keywords for this series' markers on a line of ``n`` points: about
        ``per_line`` hollow markers, offset by the controller's slot so they do not overlap."""
        if not self.marker or n < 2:
            return {}
        every = max(n // per_line, 1)
        return {
            "marker": self.marker,
            "markevery": (min(self.slot * every // 3, n - 1), every),
            "markersize": 4.5,
            "markerfacecolor": "none",
        }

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
    one colour per robot when there is a single controller (formations). A result with several
    agents per environment is folded first: robot ``env·K + agent``. With more than
    :data:`LEGEND_MAX_SERIES` series only each controller's first robot is labelled (for every
    robot of that controller); the other labels start with ``_`` (no legend entry).
    """
    trajs: Mapping[str, Any] = folded(result).trajectories
    colors = [f"C{i}" for i in range(10)]
    out: list[Series] = []
    single = len(trajs) == 1
    every_robot = sum(int(np.asarray(t.x).shape[1]) for t in trajs.values()) <= LEGEND_MAX_SERIES
    for ci, (label, traj) in enumerate(trajs.items()):
        n = int(np.asarray(traj.x).shape[1])
        for r in range(n):
            if single:
                color, ls = colors[r % 10], _LINESTYLES[(r // 10) % len(_LINESTYLES)]
            else:
                color, ls = colors[ci % 10], _LINESTYLES[r % len(_LINESTYLES)]
            if n == 1:
                name = label
            elif every_robot:
                name = f"{label} · robot {r}"
            else:
                name = f"{label} · robots 0–{n - 1}" if r == 0 else f"_{label} · robot {r}"
            marker = "" if single else _MARKERS[ci % len(_MARKERS)]
            out.append(Series(label, r, traj, color, ls, name, marker, ci))
    return out


#: One marker per compared controller (see :attr:`Series.marker`).
_MARKERS = ("o", "s", "^", "D", "v", "P")


def _reference(result: Any) -> np.ndarray | None:
    """The reference of the first trajectory that has one: ``(T+1, 2)``, or ``(T+1, R, 2)`` per
    robot of the folded result (robot ``env·K + agent``)."""
    for traj in folded(result).trajectories.values():
        ref = getattr(traj, "reference", None)
        if ref is not None:
            return np.asarray(ref)
    return None


# --- layers -------------------------------------------------------------------------------


def draw_reference(ax: Any, reference: np.ndarray | None) -> None:
    """The reference path ``(T+1, 2)`` as a thin dashed black line with a star at its start; a
    per-robot reference ``(T+1, R, 2)`` as one such line per robot, only the first labelled.

    Drawn above the robot paths, so it stays visible where the tracking is exact.
    """
    if reference is None or len(reference) == 0:
        return
    ref = np.asarray(reference)
    paths = [ref[:, r] for r in range(ref.shape[1])] if ref.ndim == 3 else [ref]
    for i, path in enumerate(paths):
        label = "reference" if i == 0 else "_nolegend_"
        ax.plot(path[:, 0], path[:, 1], color="k", linestyle="--", linewidth=0.9, label=label, zorder=4)
        ax.plot(path[0, 0], path[0, 1], marker="*", color="k", markersize=10, linestyle="none", zorder=6)


def draw_robot_paths(ax: Any, items: Iterable[Series]) -> None:
    """One line per (controller, robot) path, with a hollow square at its end."""
    for s in items:
        xy = s.xy
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            color=s.color,
            linestyle=s.linestyle,
            linewidth=1.5,
            label=s.label,
            zorder=3,
            **s.marks(len(xy)),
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
            stamps = get(ob, "times")
            labels: list[tuple[np.ndarray, float, list[float]]] = []
            for j, outline in enumerate(outlines):
                alpha = 0.45 if n == 1 else 0.12 + 0.43 * (j + 1) / n
                pts = np.asarray(outline, dtype=float)
                poly = Polygon(pts, closed=True)
                poly.set(facecolor="0.5", edgecolor="0.25", alpha=alpha, zorder=1)
                ax.add_patch(poly)
                if n > 1 and stamps is not None and j < len(stamps):
                    _stamp(labels, pts, float(stamps[j]))
            for centre, top, ts in labels:
                _time_label(ax, np.array([centre[0], top]), ts)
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
            if t is not None and len(instants) > 1:
                c = np.asarray(center if center is not None else np.mean(verts, axis=0), dtype=float)
                r = float(get(ob, "radius") or 0.0)
                _time_label(ax, c[:2] + np.array([dx, dy + r]), [float(t)])


def _stamp(labels: list[tuple[np.ndarray, float, list[float]]], outline: np.ndarray, t: float) -> None:
    """Adds instant ``t`` of an obstacle outline to ``labels`` (centre, top, times): instants
    drawn at the same place share one label."""
    centre, top = outline.mean(axis=0), float(outline[:, 1].max())
    size = float(np.ptp(outline, axis=0).max()) or 1.0
    for c, _top, ts in labels:
        if np.hypot(*(c - centre)) < 0.25 * size:
            ts.append(t)
            return
    labels.append((centre, top, [t]))


def _time_label(ax: Any, at: np.ndarray, times: Sequence[float]) -> None:
    """A small ``t = …, … s`` label just above a moving obstacle's drawn instant(s)."""
    ax.annotate(
        "t = " + ", ".join(f"{t:.3g}" for t in times) + " s",
        at,
        xytext=(0, 3),
        textcoords="offset points",
        ha="center",
        va="bottom",
        fontsize="x-small",
        color="0.15",
        zorder=2,
    )


def mode_intervals(t: np.ndarray, mode: np.ndarray) -> list[tuple[float, float, int]]:
    """Maximal intervals of constant mode as ``(t_start, t_end, code)``.

    ``mode[k]`` holds over ``[t[k], t[k+1])``, like an input, so ``t`` has one sample more.
    """
    t = np.asarray(t, dtype=float)
    mode = np.asarray(mode).astype(int).ravel()
    if mode.size == 0:
        return []
    edges = np.flatnonzero(np.diff(mode)) + 1  # first step of every new mode
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [mode.size]])
    return [(float(t[a]), float(t[b]), int(mode[a])) for a, b in zip(starts, ends)]


def _mode_color(code: int) -> str:
    return MODE_COLORS.get(code, f"C{(code + 1) % 10}")


def _mode_name(code: int, names: Mapping[int, str] | None) -> str:
    return (names or {}).get(code, f"mode {code}")


def draw_mode_spans(
    ax: Any,
    t: np.ndarray,
    mode: np.ndarray,
    *,
    ymin: float = 0.0,
    ymax: float = 1.0,
    names: Mapping[int, str] | None = None,
    labelled: set[int] | None = None,
) -> None:
    """Shades each constant-mode interval of ``mode`` over ``t`` between the axes fractions ``ymin``
    and ``ymax``, in the colour of its code (:data:`MODE_COLORS`), behind the data.

    A code is given a legend label (its name in ``names``, see :func:`mode_names`) the first time
    it is drawn; pass
    the same ``labelled`` set to several calls on one axes to label each code once.
    """
    labelled = set() if labelled is None else labelled
    for t0, t1, code in mode_intervals(t, mode):
        label = None if code in labelled else _mode_name(code, names)
        labelled.add(code)
        ax.axvspan(
            t0,
            t1,
            ymin=ymin,
            ymax=ymax,
            color=_mode_color(code),
            alpha=_MODE_ALPHA.get(code, 0.18),
            linewidth=0,
            label=label,
            zorder=0,
        )


def _mode_series(items: Sequence[Series]) -> list[Series]:
    """The series whose trajectory has a non-zero mode for its robot."""
    out = []
    for s in items:
        mode = getattr(s.traj, "mode", None)
        if mode is not None and np.any(np.asarray(mode)[:, s.robot] != 0):
            out.append(s)
    return out


def _shade_modes(ax: Any, items: Sequence[Series], *, label: bool, names: Mapping[int, str]) -> None:
    """Mode shading of every series with modes: full height for one, else one strip per series
    along the bottom of the axes (5 % of its height each)."""
    moded = _mode_series(items)
    labelled: set[int] = set() if label else set(range(256))  # uint8 codes: all taken = no labels
    for j, s in enumerate(moded):
        lo, hi = (0.0, 1.0) if len(moded) == 1 else (0.05 * j, 0.05 * (j + 1))
        mode = np.asarray(s.traj.mode)[:, s.robot]
        draw_mode_spans(ax, np.asarray(s.traj.t), mode, ymin=lo, ymax=hi, names=names, labelled=labelled)


def _legend(ax: Any, names: Mapping[int, str]) -> None:
    """The axes legend with the mode entries first, in code order, then the data series."""
    handles, labels = ax.get_legend_handles_labels()
    rank = {name: code for code, name in names.items()}
    order = sorted(range(len(labels)), key=lambda i: (0, rank[labels[i]]) if labels[i] in rank else (1, i))
    ax.legend([handles[i] for i in order], [labels[i] for i in order], loc="best", fontsize="small")


def modes_vary(result: Any) -> bool:
    """Whether some robot of some trajectory of ``result`` changes mode during its run."""
    for traj in result.trajectories.values():
        mode = getattr(traj, "mode", None)
        if mode is None:
            continue
        mode = np.asarray(mode)
        if mode.size and np.any(mode != mode[:1]):
            return True
    return False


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
    finish_plane(ax, f"{result.name}: paths (● start, □ end)")
    return _save(fig, path, dpi)


def finish_plane(ax: Any, title: str, *, legend: str = "best") -> None:
    """The finish of every figure of the plane: equal scales, x / y in metres, the title, a
    light grid and the legend at ``legend``."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc=legend, fontsize="small")


def plot_errors(result: Any, path: str | Path, *, dpi: int = 120) -> Path:
    """Tracking errors e_x and e_y (r − p) against time, one panel each; controller modes shaded."""
    items = series(result)
    fig, axes = _new_figure(2, 1, figsize=(7.0, 5.2), sharex=True)
    for axis, (ax, name) in enumerate(zip(axes, ("e_x", "e_y"))):
        _shade_modes(ax, items, label=axis == 0, names=mode_names(result))
        for s in items:
            t = np.asarray(s.traj.t)
            e = np.asarray(s.traj.err)[:, s.robot, axis]
            ax.plot(
                t, e, color=s.color, linestyle=s.linestyle, linewidth=1.3, label=s.label, **s.marks(len(t))
            )
        ax.axhline(0.0, color="k", linewidth=0.6, alpha=0.5)
        ax.set_ylabel(f"{name} [m]")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"{result.name}: tracking error")
    _legend(axes[0], mode_names(result))
    return _save(fig, path, dpi)


def _input_names(items: Sequence[Series]) -> list[str]:
    names: list[str] = []
    for s in items:
        nu = np.asarray(s.traj.u).shape[2]
        for n in getattr(s.traj, "input_names", None) or [f"u{i}" for i in range(nu)]:
            if n not in names:
                names.append(n)
    return names


def _clip_spikes(ax: Any, drawn: Sequence[tuple[np.ndarray, np.ndarray]], unit: str) -> None:
    """Robust y-limits for the signals ``(t, u)`` of a panel (:func:`robust_limits`): a rare
    spike (a start-up torque) no longer flattens the rest; the panel says what it clipped."""
    if not drawn:
        return
    values = np.concatenate([u for _, u in drawn])
    limits, clipped = robust_limits(values)
    if limits is None:
        return
    ax.set_ylim(*limits)
    t_all = np.concatenate([t for t, _ in drawn])
    finite = np.where(np.isfinite(values), np.abs(values), -np.inf)
    k = int(np.argmax(finite))
    ax.text(
        0.99,
        0.97,
        f"{clipped} sample(s) beyond the axes; peak {values[k]:.4g}{' ' + unit if unit else ''} "
        f"at t = {t_all[k]:.4g} s",
        transform=ax.transAxes,
        ha="right",
        va="top",
        fontsize="x-small",
        bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.8, "linewidth": 0},
    )


def plot_inputs(result: Any, path: str | Path, *, dpi: int = 120) -> Path:
    """Inputs against time, one panel per input name (zero-order hold, as applied), with units
    (:func:`input_unit`); controller modes shaded."""
    items = series(result)
    names = _input_names(items)
    fig, axes = _new_figure(max(len(names), 1), 1, figsize=(7.0, 1.2 + 2.0 * max(len(names), 1)), sharex=True)
    for i, (ax, name) in enumerate(zip(axes, names)):
        _shade_modes(ax, items, label=i == 0, names=mode_names(result))
        unit = ""
        drawn: list[tuple[np.ndarray, np.ndarray]] = []
        for s in items:
            traj_names = list(getattr(s.traj, "input_names", None) or [])
            if traj_names and name not in traj_names:
                continue
            j = traj_names.index(name) if traj_names else int(name[1:])
            u = np.asarray(s.traj.u)[:, s.robot, j]
            t = np.asarray(s.traj.t)
            # u[k] holds over [t[k], t[k+1]): a staircase with the time stamps as edges
            x, y = staircase(t[: len(u) + 1], u)
            ax.plot(
                x, y, color=s.color, linestyle=s.linestyle, linewidth=1.2, label=s.label, **s.marks(len(x))
            )
            drawn.append((t[: len(u)], u))
            unit = unit or input_unit(name, s.traj)
        _clip_spikes(ax, drawn, unit)
        ax.set_ylabel(_with_unit(name, unit))
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"{result.name}: inputs")
    if names:
        _legend(axes[0], mode_names(result))
    return _save(fig, path, dpi)


def plot_modes(
    result: Any, path: str | Path, *, names: Mapping[int, str] | None = None, dpi: int = 120
) -> Path:
    """The controller mode of every (controller, robot) against time, as a staircase over shaded
    mode bands, y ticks named by ``names`` (default :func:`mode_names` of the result)."""
    names = mode_names(result) if names is None else names
    items = [s for s in series(result) if getattr(s.traj, "mode", None) is not None]
    fig, (ax,) = _new_figure(figsize=(7.0, 1.6 + 0.25 * max(len(items), 1)))
    codes: set[int] = set()
    spread = min(0.08, 0.7 / max(len(items) - 1, 1))
    for j, s in enumerate(items):
        mode = np.asarray(s.traj.mode)[:, s.robot].astype(float)
        t = np.asarray(s.traj.t)
        codes.update(int(c) for c in np.unique(mode))
        # overlapping staircases stay distinguishable, and inside their mode's band (±0.35)
        offset = spread * (j - (len(items) - 1) / 2)
        x, y = staircase(t[: len(mode) + 1], mode + offset)
        ax.plot(x, y, color=s.color, linestyle=s.linestyle, linewidth=1.4, label=s.label)
    for code in sorted(codes):
        ax.axhspan(code - 0.4, code + 0.4, color=_mode_color(code), alpha=0.12, linewidth=0, zorder=0)
    ax.set_yticks(sorted(codes), [_mode_name(c, names) for c in sorted(codes)])
    ax.set_ylim(min(codes, default=0) - 0.5, max(codes, default=0) + 0.5)
    ax.set_xlabel("t [s]")
    ax.set_title(f"{result.name}: controller mode")
    ax.grid(True, axis="x", alpha=0.3)
    if len(items) > 1:
        ax.legend(loc="best", fontsize="small")
    return _save(fig, path, dpi)


def plot_lean(result: Any, path: str | Path, *, dpi: int = 120, margin: float = 0.05) -> Path:
    """The pendulum lean ``φ`` (the state named ``phi``) of every (controller, robot) against
    time, with the singular band ``|cos φ| ≤ margin`` of Model L shaded (where the simulator
    halts a run) and each halt marked; the figure behind the Model L finding."""
    items = series(result)
    fig, (ax,) = _new_figure(figsize=(7.0, 3.6))
    edge = float(np.degrees(np.arccos(margin)))
    for s in items:
        names = list(getattr(s.traj, "state_names", None) or [])
        if "phi" not in names:
            continue
        t = np.asarray(s.traj.t)
        phi = np.degrees(np.asarray(s.traj.x)[:, s.robot, names.index("phi")])
        ax.plot(t, phi, color=s.color, linestyle=s.linestyle, linewidth=1.2, label=s.label, **s.marks(len(t)))
        for h in getattr(s.traj, "halts", None) or []:
            if h[0] == s.robot:
                k = min(int(h[1]), len(t) - 1)
                ax.plot(t[k], phi[k], "x", color=s.color, markersize=8)
    for sign in (1, -1):
        ax.axhspan(sign * edge, sign * 180.0, color="C3", alpha=0.1, linewidth=0)
    ax.axhline(edge, color="C3", linewidth=0.6, linestyle="--", label=f"|cos φ| = {margin:g}")
    ax.axhline(-edge, color="C3", linewidth=0.6, linestyle="--")
    ax.set_ylim(-100.0, 100.0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("φ [deg]")
    ax.set_title(f"{result.name}: pendulum lean (halts marked ×)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return _save(fig, path, dpi)


def save_scenario_plots(
    result: Any, out_dir: str | Path, *, stem: str | None = None, dpi: int = 120
) -> dict[str, Path]:
    """Writes ``<stem>_paths.png``, ``<stem>_errors.png``, ``<stem>_inputs.png`` and, when the
    controller mode varies (:func:`modes_vary`), ``<stem>_modes.png`` into ``out_dir``.

    Returns the written files keyed by ``"paths"``, ``"errors"``, ``"inputs"`` (and ``"modes"``).
    """
    out = Path(out_dir)
    stem = stem or slug(result.name)
    obstacles = getattr(result, "obstacles", None)
    files = {
        "paths": plot_paths(result, out / f"{stem}_paths.png", obstacles=obstacles, dpi=dpi),
        "errors": plot_errors(result, out / f"{stem}_errors.png", dpi=dpi),
        "inputs": plot_inputs(result, out / f"{stem}_inputs.png", dpi=dpi),
    }
    if modes_vary(result):
        files["modes"] = plot_modes(result, out / f"{stem}_modes.png", dpi=dpi)
    return files


# --- animations ---------------------------------------------------------------------------


def _animated(subject: Any) -> list[Series]:
    """The robots :func:`animate` draws: :func:`series` of a result (a colour per controller); for
    a trajectory a colour per robot ``env·K + agent``."""
    if hasattr(subject, "trajectories"):
        return series(subject)
    traj = folded(subject)
    n = int(traj.x.shape[1])
    labels = ["robot"] if n == 1 else [f"robot {r}" for r in range(n)]
    if n > LEGEND_MAX_SERIES:
        labels = [f"robots 0–{n - 1}" if r == 0 else f"_robot {r}" for r in range(n)]
    return [Series("", r, traj, f"C{r % 10}", "-", labels[r]) for r in range(n)]


def _robot_reference(s: Series) -> np.ndarray | None:
    """Robot ``s.robot``'s reference ``(T+1, 2)`` (the shared array itself when it is shared)."""
    ref = getattr(s.traj, "reference", None)
    if ref is None:
        return None
    ref = np.asarray(ref, dtype=float)
    return ref if ref.ndim == 2 else ref[:, s.robot]


def animate(
    subject: Any,
    path: str | Path | None = None,
    *,
    obstacles: Any = None,
    robot_radius: float | None = None,
    fps: int = 20,
    max_frames: int = 200,
    trail: bool = True,
    dpi: int = 80,
    figsize: tuple[float, float] = (5.0, 5.0),
    title: str | None = None,
) -> Any:
    """The run of ``subject`` (a :class:`~nonholo.Trajectory` or a
    :class:`~nonholo.ScenarioResult`) as an animation written to ``path`` (``.gif``, or ``.mp4``
    with ffmpeg: :func:`nonholo.animation.save_animation`); returns the path, or the matplotlib
    ``FuncAnimation`` when ``path`` is None (e.g. for ``to_jshtml()`` in a notebook).

    Every robot of every environment and agent is drawn (folded, robot ``env·K + agent``; every
    controller of a result, a colour each as in :func:`series`), to scale as a disc of the robot
    radius (:func:`~nonholo.animation.drawn_radius`: the trajectory's ``contacts["robot_radius"]``
    when it has one, else ``robot_radius``, else the result's, else a small default) with a tick
    along its heading, over its trail (``trail``), the reference path (dashed) with a cross at
    each robot's current reference point, the obstacles at the frame's time (``obstacles``, any
    form :func:`~nonholo.animation.obstacle_outlines` takes; default a result's ``obstacles``
    record, whose outlines at a few instants are interpolated: pass the scenario's obstacles for
    their exact motion) and a time label. ``max_frames`` frames are spread evenly over the
    samples (:func:`~nonholo.animation.frame_indices`, first and last included); a result's
    frames are timed on its longest trajectory, each robot shown at its last sample up to then.
    """
    _matplotlib()
    if path is not None:
        path = check_animation_path(path)
    items = _animated(subject)
    if not items:
        raise ParameterError("`subject`: nothing to animate (no trajectory)")
    trajectories = list({id(s.traj): s.traj for s in items}.values())
    radius = drawn_radius(trajectories, robot_radius, float(getattr(subject, "robot_radius", 0.0) or 0.0))
    if obstacles is None:
        obstacles = getattr(subject, "obstacles", None)
    timeline = np.asarray(max(trajectories, key=len).t, dtype=float)
    frame_times = timeline[frame_indices(len(timeline), max_frames)]

    xy = [s.xy for s in items]
    headings = [heading(s.traj, s.robot) for s in items]
    refs = [_robot_reference(s) for s in items]
    shapes = [obstacle_outlines(obstacles, float(t)) for t in frame_times]
    samples = [
        np.clip(
            np.searchsorted(np.asarray(s.traj.t), frame_times + 1e-12, side="right") - 1, 0, len(s.traj.t) - 1
        )
        for s in items
    ]

    fig, (ax,) = _new_figure(1, 1, figsize=figsize)
    everything = np.concatenate([*xy, *[r for r in refs if r is not None], *[o for f in shapes for o in f]])
    everything = everything[np.isfinite(everything).all(axis=1)]
    lo, hi = everything.min(axis=0) - 2.5 * radius, everything.max(axis=0) + 2.5 * radius
    pad = 0.04 * float(max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.set_title(title if title is not None else str(getattr(subject, "name", "") or "trajectory"))

    from matplotlib.patches import Circle, Polygon

    drawn_refs = {r.tobytes(): r for r in refs if r is not None}  # a shared reference once
    for j, ref in enumerate(drawn_refs.values()):
        label = "reference" if j == 0 else None
        ax.plot(ref[:, 0], ref[:, 1], color="k", ls="--", lw=0.8, alpha=0.6, zorder=4, label=label)
    patches = [Polygon(o, closed=True, facecolor="0.55", edgecolor="0.25", alpha=0.6) for o in shapes[0]]
    for patch in patches:
        ax.add_patch(patch)
    trails, discs, ticks, targets = [], [], [], []
    for s in items:
        trails.append(ax.plot([], [], color=s.color, ls=s.linestyle, lw=1.2, label=s.label)[0])
        disc = Circle((0.0, 0.0), radius, facecolor=s.color, edgecolor="k", lw=0.6, alpha=0.75, zorder=5)
        ax.add_patch(disc)
        discs.append(disc)
        ticks.append(ax.plot([], [], color="k", lw=1.2, zorder=6)[0])
        targets.append(ax.plot([], [], marker="x", color=s.color, ms=5, ls="none", zorder=6)[0])
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", ha="left", fontsize="small")
    if sum(not s.label.startswith("_") for s in items) <= LEGEND_MAX_SERIES:
        ax.legend(loc="upper right", fontsize="x-small")

    def draw(frame: int) -> list[Any]:
        for patch, outline in zip(patches, shapes[frame]):
            patch.set_xy(outline)
        for i in range(len(items)):
            k = int(samples[i][frame])
            p = xy[i][k]
            discs[i].center = (float(p[0]), float(p[1]))
            tip = p + 1.6 * radius * np.array([np.cos(headings[i][k]), np.sin(headings[i][k])])
            ticks[i].set_data([p[0], tip[0]], [p[1], tip[1]])
            if trail:
                trails[i].set_data(xy[i][: k + 1, 0], xy[i][: k + 1, 1])
            ref = refs[i]
            if ref is not None:
                targets[i].set_data([ref[k, 0]], [ref[k, 1]])
        clock.set_text(f"t = {frame_times[frame]:.2f} s")
        return []

    frames = range(len(frame_times))
    if path is None:
        from matplotlib.animation import FuncAnimation

        return FuncAnimation(fig, draw, frames=frames, blit=False, interval=1000.0 / fps)
    written = save_animation(fig, draw, frames, path, fps=fps, dpi=dpi)
    FIGURES.finished(fig, written)
    return written


# --- explicit-MPC partitions (spec mpc-apf.md §10) ---------------------------------------

#: Axis labels of the error coordinates e = (e₁, e₂, e₃) of the explicit MPC (spec mpc-apf.md §8.1).
ERROR_AXES: tuple[str, ...] = ("e₁ [m]", "e₂ [m]", "e₃ [rad]")


def _region_color(i: int) -> tuple[float, float, float]:
    """A distinct colour per region index (tab20, tab20b, tab20c: 60 colours, then repeating)."""
    from matplotlib import colormaps

    maps = ("tab20", "tab20b", "tab20c")
    cmap = colormaps[maps[(i // 20) % 3]]
    r, g, b, _ = cmap(i % 20)  # an integer indexes the 20-entry table directly
    return float(r), float(g), float(b)


def partition_slice_labels(
    regions_H: Sequence[Any],
    regions_k: Sequence[Any],
    box_lo: Sequence[float],
    box_hi: Sequence[float],
    fixed_axis: int,
    fixed_value: float,
    *,
    resolution: int = 200,
    tol: float = 1e-9,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The region of every point of a grid on a 2-D slice of a polyhedral partition of ℝ³.

    Region ``i`` is ``{x : H_i x ≤ k_i}`` (``H_i (m_i, 3)``, ``k_i (m_i,)``), tested with slack
    ``tol``. The slice fixes coordinate ``fixed_axis`` to ``fixed_value``; the two free axes (in
    increasing order) are sampled at the centres of a ``resolution × resolution`` grid of cells
    covering ``[box_lo, box_hi]``. Returns ``(a, b, labels)``: the free-axis coordinates ``a``,
    ``b`` ``(resolution,)`` and ``labels (resolution, resolution)`` int, ``labels[j, i]`` = index
    of the *first* region containing ``(a[i], b[j])`` or ``-1`` if none.

    Raises :class:`ShapeError` for mis-shaped regions or box and :class:`ParameterError` for a bad
    axis, an empty box, a fixed value outside it or a non-positive resolution.
    """
    lo = np.asarray(box_lo, dtype=float)
    hi = np.asarray(box_hi, dtype=float)
    if lo.shape != (3,) or hi.shape != (3,):
        raise ShapeError(f"`box_lo`, `box_hi`: expected shape (3,), got {lo.shape} and {hi.shape}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi)):
        raise ParameterError("`box_lo`, `box_hi`: expected finite bounds with box_lo < box_hi")
    if fixed_axis not in (0, 1, 2):
        raise ParameterError(f"`fixed_axis`: expected 0, 1 or 2, got {fixed_axis!r}")
    if not (np.isfinite(fixed_value) and lo[fixed_axis] <= fixed_value <= hi[fixed_axis]):
        raise ParameterError(
            f"`fixed_value`: expected a value in [{lo[fixed_axis]}, {hi[fixed_axis]}], got {fixed_value!r}"
        )
    if int(resolution) < 1:
        raise ParameterError(f"`resolution`: expected a positive integer, got {resolution!r}")
    if len(regions_H) != len(regions_k):
        raise ShapeError(f"`regions_k`: expected {len(regions_H)} arrays (one per H), got {len(regions_k)}")
    free = [i for i in range(3) if i != fixed_axis]
    n = int(resolution)
    axes = [lo[i] + (np.arange(n) + 0.5) * (hi[i] - lo[i]) / n for i in free]
    bb, aa = np.meshgrid(axes[1], axes[0], indexing="ij")  # (n_b, n_a), row j = b[j]
    points = np.empty((3, aa.size))
    points[free[0]] = aa.ravel()
    points[free[1]] = bb.ravel()
    points[fixed_axis] = fixed_value
    labels = np.full(aa.size, -1, dtype=int)
    for i, (H, k) in enumerate(zip(regions_H, regions_k)):
        H = np.asarray(H, dtype=float)
        k = np.asarray(k, dtype=float)
        if H.ndim != 2 or H.shape[1] != 3 or k.shape != (H.shape[0],):
            raise ShapeError(f"region {i}: expected H (m, 3) and k (m,), got {H.shape} and {k.shape}")
        inside = np.all(H @ points <= k[:, None] + tol, axis=0)
        labels[(labels < 0) & inside] = i
    return axes[0], axes[1], labels.reshape(aa.shape)


def plot_partition_slice(
    regions_H: Sequence[Any],
    regions_k: Sequence[Any],
    box_lo: Sequence[float],
    box_hi: Sequence[float],
    fixed_axis: int,
    fixed_value: float,
    path: str | Path,
    *,
    resolution: int = 300,
    annotate: bool = True,
    title: str | None = None,
    tol: float = 1e-9,
    dpi: int = 120,
) -> Path:
    """A 2-D slice of an explicit-MPC partition, each grid point coloured by its region.

    The grid and the region test are :func:`partition_slice_labels`'s (the first region that
    contains a point wins; white = no region: outside the explored set or a gap). Axes are
    labelled e₁, e₂, e₃ (:data:`ERROR_AXES`); with ``annotate``, each region visible on the slice
    is numbered at the centroid of its grid points. Colours: :func:`_region_color` of the index.
    """
    a, b, labels = partition_slice_labels(
        regions_H, regions_k, box_lo, box_hi, fixed_axis, fixed_value, resolution=resolution, tol=tol
    )
    image = np.ones((*labels.shape, 3))
    visible = [int(i) for i in np.unique(labels) if i >= 0]
    for i in visible:
        image[labels == i] = _region_color(i)
    free = [i for i in range(3) if i != fixed_axis]
    lo, hi = np.asarray(box_lo, dtype=float), np.asarray(box_hi, dtype=float)
    fig, (ax,) = _new_figure(figsize=(6.0, 5.2))
    ax.imshow(
        image,
        origin="lower",
        extent=(lo[free[0]], hi[free[0]], lo[free[1]], hi[free[1]]),
        interpolation="nearest",
        aspect="auto",
    )
    if annotate:
        for i in visible:
            rows, cols = np.nonzero(labels == i)
            centre = (float(a[cols].mean()), float(b[rows].mean()))
            ax.text(*centre, str(i), ha="center", va="center", fontsize="x-small")
    ax.set_xlabel(ERROR_AXES[free[0]])
    ax.set_ylabel(ERROR_AXES[free[1]])
    uncovered = float(np.mean(labels < 0))
    fixed = ERROR_AXES[fixed_axis].split(" ")[0]
    ax.set_title(
        title
        or f"explicit MPC partition, slice {fixed} = {fixed_value:g}\n{len(visible)} of {len(regions_H)} "
        f"regions visible, {100 * uncovered:.1f} % uncovered"
    )
    return _save(fig, path, dpi)
