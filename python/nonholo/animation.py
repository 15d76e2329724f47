"""Animations of recorded runs: :func:`animate` draws a :class:`~nonholo.Trajectory` or a
:class:`~nonholo.ScenarioResult` frame by frame (robots to scale as discs with a heading tick,
their trails, the reference, the obstacles where they are at each frame's time, a time label)
and writes a GIF (Pillow) or an MP4 (ffmpeg); :func:`save_animation` is the writer it shares with
:func:`nonholo.horizon.animate_horizon`. Also importable as ``nonholo.plotting.animate``.

Like :mod:`nonholo.plotting`, it needs matplotlib (``pip install nonholo[plot]``), uses the Agg
canvas and never touches pyplot's global state.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._trajectory import folded
from .errors import NonholoError, ParameterError
from .plotting import FIGURES, LEGEND_MAX_SERIES, Series, _matplotlib, _new_figure, series

__all__ = [
    "DEFAULT_ROBOT_RADIUS",
    "FORMATS",
    "MissingAnimationWriter",
    "animate",
    "check_animation_path",
    "frame_indices",
    "obstacle_outlines",
    "save_animation",
]

#: The radius [m] robots are drawn with when neither the trajectory's collision record nor the
#: caller gives one.
DEFAULT_ROBOT_RADIUS = 0.1

#: The file suffixes :func:`save_animation` writes, and the matplotlib writer of each.
FORMATS: dict[str, str] = {".gif": "pillow", ".mp4": "ffmpeg"}

_CIRCLE_POINTS = 64


class MissingAnimationWriter(NonholoError, ImportError):
    """The program a format needs is not installed (ffmpeg for ``.mp4``)."""


# --- writing ------------------------------------------------------------------------------


def check_animation_path(path: str | Path) -> Path:
    """``path`` as a ``Path`` if :func:`save_animation` can write it: matplotlib importable, the
    suffix one of :data:`FORMATS` (:class:`ParameterError` otherwise) and, for ``.mp4``, ffmpeg
    on the ``PATH`` (:class:`MissingAnimationWriter` otherwise)."""
    _matplotlib()
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ParameterError(
            f"{str(path)!r}: an animation is written as {' or '.join(FORMATS)} (by its suffix)"
        )
    if FORMATS[suffix] == "ffmpeg":
        from matplotlib.animation import writers

        if not writers.is_available("ffmpeg"):
            raise MissingAnimationWriter(
                f"writing {str(path)!r} (MP4) needs ffmpeg on the PATH, which was not found: install "
                "ffmpeg, or write a .gif"
            )
    return path


def save_animation(
    fig: Any,
    draw: Callable[[int], Any],
    frames: Sequence[int],
    path: str | Path,
    *,
    fps: int,
    dpi: int,
) -> Path:
    """Renders ``draw(frame)`` for every entry of ``frames`` on ``fig`` and writes the animation
    to ``path`` (its parent folders are made): a GIF through matplotlib's ``PillowWriter``, an
    MP4 through ``FFMpegWriter`` (see :func:`check_animation_path` for the errors). Releases
    the figure's artists afterwards and returns the path.

    The figure is drawn once per frame, straight into the writer (what ``FuncAnimation.save``
    does with a second draw per frame), and its layout is computed on the first frame only: the
    frames of one animation keep the same axes."""
    path = check_animation_path(path)
    from matplotlib.animation import FFMpegWriter, PillowWriter

    if fps < 1:
        raise ParameterError(f"`fps`: must be >= 1, got {fps}")
    writer = PillowWriter(fps=fps) if FORMATS[path.suffix.lower()] == "pillow" else FFMpegWriter(fps=fps)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with writer.saving(fig, str(path), dpi):
            for i, frame in enumerate(frames):
                draw(frame)
                writer.grab_frame()
                if i == 0:
                    fig.set_layout_engine("none")  # keep the first frame's layout
    finally:
        fig.clear()
    FIGURES.finished(fig, path)
    return path


def frame_indices(samples: int, max_frames: int) -> NDArray[np.int64]:
    """``min(samples, max_frames)`` sample indices spread evenly over ``0 … samples - 1``, the
    first and the last included (:class:`ParameterError` for ``max_frames < 1``)."""
    if max_frames < 1:
        raise ParameterError(f"`max_frames`: must be >= 1, got {max_frames}")
    count = min(int(samples), int(max_frames))
    if count == 1:
        return np.zeros(1, dtype=np.int64)
    # spacing >= 1, so the rounded indices are distinct
    return np.rint(np.linspace(0, samples - 1, count)).astype(np.int64)


# --- obstacles ----------------------------------------------------------------------------


def _shape_outline(shape: Mapping[str, Any]) -> NDArray[np.float64]:
    """The outline ``(M, 2)`` of an ``Obstacle.to_dict()["shape"]`` in the obstacle's frame."""
    kind = shape.get("kind")
    if kind == "circle":
        a = np.linspace(0.0, 2.0 * np.pi, _CIRCLE_POINTS, endpoint=False)
        return np.asarray(float(shape["radius"]) * np.column_stack([np.cos(a), np.sin(a)]), dtype=float)
    if kind == "box":
        hx, hy = (float(v) for v in shape["half_extents"])
        return np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    if kind == "polygon":
        return np.asarray(shape["vertices"], dtype=float).reshape(-1, 2)
    if kind == "capsule":
        half, r = float(shape["half_length"]), float(shape["radius"])
        a = np.linspace(-np.pi / 2, np.pi / 2, _CIRCLE_POINTS // 2)
        right = np.column_stack([half + r * np.cos(a), r * np.sin(a)])
        return np.concatenate([right, -right])
    raise ParameterError(f"obstacle shape kind {kind!r}: expected circle, box, polygon or capsule")


def _posed(local: NDArray[np.float64], pose: Any) -> NDArray[np.float64]:
    x, y, angle = (float(v) for v in np.asarray(pose, dtype=float)[:3])
    c, s = np.cos(angle), np.sin(angle)
    return np.asarray(local @ np.array([[c, s], [-s, c]]) + np.array([x, y]), dtype=float)


def _get(ob: Any, key: str) -> Any:
    return ob.get(key) if isinstance(ob, Mapping) else getattr(ob, key, None)


def _interpolated(outlines: Sequence[Any], times: Sequence[float], t: float) -> NDArray[np.float64]:
    """An outline record at ``t``: linear between the recorded instants (exact for a static or a
    translating obstacle at constant velocity), held before the first and after the last."""
    shapes = [np.asarray(o, dtype=float) for o in outlines]
    if len(shapes) == 1 or len(times) != len(shapes):
        return shapes[0]
    ts = np.asarray(times, dtype=float)
    j = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2))
    span = ts[j + 1] - ts[j]
    w = 0.0 if span <= 0.0 else float(np.clip((t - ts[j]) / span, 0.0, 1.0))
    result: NDArray[np.float64] = (1.0 - w) * shapes[j] + w * shapes[j + 1]
    return result


def _one_outline(ob: Any, t: float) -> NDArray[np.float64] | None:
    if callable(getattr(ob, "pose", None)) and callable(getattr(ob, "to_dict", None)):  # an Obstacle
        return _posed(_shape_outline(ob.to_dict()["shape"]), ob.pose(t))
    if isinstance(ob, Mapping) and "shape" in ob and "motion" in ob:  # Obstacle.to_dict() form
        from ._native import Obstacle

        return _one_outline(Obstacle.from_dict(dict(ob)), t)
    outlines = _get(ob, "outlines")
    if outlines is not None:  # ScenarioResult.obstacles
        return _interpolated(outlines, _get(ob, "times") or [], t) if len(outlines) else None
    at = _get(ob, "at") or _get(ob, "pose_at")
    offset = np.asarray(at(t), dtype=float)[:2] if callable(at) else np.zeros(2)
    center = _get(ob, "center")
    center = _get(ob, "circle") if center is None else center
    if center is not None:
        circle = _shape_outline({"kind": "circle", "radius": _get(ob, "radius")})
        return np.asarray(circle + np.asarray(center, dtype=float)[:2] + offset, dtype=float)
    vertices = _get(ob, "vertices")
    if vertices is not None:
        return np.asarray(np.asarray(vertices, dtype=float).reshape(-1, 2) + offset, dtype=float)
    return None


def obstacle_outlines(obstacles: Any, t: float) -> list[NDArray[np.float64]]:
    """World-frame outlines ``(M, 2)`` of ``obstacles`` at time ``t``, one per obstacle.

    Accepted: an ``ObstacleField`` or ``Obstacle`` objects (exact: their shape at their pose at
    ``t``), ``Obstacle.to_dict()`` mappings (a scenario's ``obstacles``), the outline records of
    ``ScenarioResult.obstacles`` (``{"outlines", "times"}``: interpolated between the recorded
    instants, exact for static and constant-velocity obstacles) and the simple mappings of
    :func:`nonholo.plotting.draw_obstacles`. Entries of another form are skipped."""
    if obstacles is None:
        return []
    if hasattr(obstacles, "obstacles") and not isinstance(obstacles, Mapping):  # an ObstacleField
        obstacles = obstacles.obstacles
    out = []
    for ob in obstacles:
        outline = _one_outline(ob, float(t))
        if outline is not None and len(outline):
            out.append(outline)
    return out


# --- the animation ------------------------------------------------------------------------


def _items(subject: Any) -> list[Series]:
    """The drawn robots: :func:`nonholo.plotting.series` of a result (colour per controller);
    for a trajectory one colour per robot ``env·K + agent``."""
    if hasattr(subject, "trajectories"):
        return series(subject)
    traj = folded(subject)
    n = int(traj.x.shape[1])
    labels = ["robot"] if n == 1 else [f"robot {r}" for r in range(n)]
    if n > LEGEND_MAX_SERIES:
        labels = [f"robots 0–{n - 1}" if r == 0 else f"_robot {r}" for r in range(n)]
    return [Series("", r, traj, f"C{r % 10}", "-", labels[r]) for r in range(n)]


def _heading(traj: Any, robot: int) -> NDArray[np.float64]:
    """Heading per sample ``(T+1,)``: the state ``theta`` (or ``psi``), else the direction of
    travel."""
    names = list(traj.state_names)
    for name in ("theta", "psi"):
        if name in names:
            return np.asarray(traj.x[:, robot, names.index(name)], dtype=float)
    names_xy = [names.index(n) if n in names else i for i, n in enumerate(("x", "y"))]
    xy = np.asarray(traj.x[:, robot][:, names_xy], dtype=float)
    step = np.diff(xy, axis=0, append=xy[-1:])
    return np.arctan2(step[:, 1], step[:, 0])


def _radius(subject: Any, trajectories: Iterable[Any], robot_radius: float | None) -> float:
    """The collision record's radius, else ``robot_radius``, else the result's, else the default."""
    for traj in trajectories:
        contacts = getattr(traj, "contacts", None)
        if contacts and float(contacts.get("robot_radius", 0.0)) > 0.0:
            return float(contacts["robot_radius"])
    if robot_radius is not None:
        if not (np.isfinite(robot_radius) and robot_radius > 0.0):
            raise ParameterError(f"`robot_radius`: must be finite and > 0, got {robot_radius!r}")
        return float(robot_radius)
    own = float(getattr(subject, "robot_radius", 0.0) or 0.0)
    return own if own > 0.0 else DEFAULT_ROBOT_RADIUS


def _index(t: NDArray[np.float64], time: float) -> int:
    """The last sample of ``t`` at or before ``time`` (the first one before it starts)."""
    return int(np.clip(np.searchsorted(t, time + 1e-12, side="right") - 1, 0, len(t) - 1))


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
    with ffmpeg; see :func:`save_animation`); returns the path, or the matplotlib
    ``FuncAnimation`` when ``path`` is None (e.g. for ``to_jshtml()`` in a notebook).

    Every robot of every environment and agent is drawn (folded, robot ``env·K + agent``; every
    controller of a result, one colour each as in :func:`nonholo.plotting.series`), to scale as a
    disc of the robot radius (the trajectory's ``contacts["robot_radius"]`` when it has one, else
    ``robot_radius``, else the result's, else :data:`DEFAULT_ROBOT_RADIUS`) with a tick along its
    heading, over its trail (``trail``), the reference path (dashed) with a cross at each robot's
    current reference point, the obstacles at the frame's time (``obstacles``, see
    :func:`obstacle_outlines`; default a result's ``obstacles`` record) and a time label.
    ``max_frames`` frames are spread evenly over the samples (:func:`frame_indices`, first and
    last included); a result's frames are timed on its longest trajectory."""
    if path is not None:
        path = check_animation_path(path)
    items = _items(subject)
    if not items:
        raise ParameterError("`subject`: nothing to animate (no trajectory)")
    trajectories = list({id(s.traj): s.traj for s in items}.values())
    radius = _radius(subject, trajectories, robot_radius)
    if obstacles is None:
        obstacles = getattr(subject, "obstacles", None)
    timeline = np.asarray(max(trajectories, key=len).t, dtype=float)
    frames = frame_indices(len(timeline), max_frames)
    frame_times = timeline[frames]

    xy = [s.xy for s in items]
    heading = [_heading(s.traj, s.robot) for s in items]
    refs = [_robot_reference(s) for s in items]
    shapes = [obstacle_outlines(obstacles, float(t)) for t in frame_times]

    fig, (ax,) = _new_figure(1, 1, figsize=figsize)
    points = [p for p in xy] + [r for r in refs if r is not None] + [o for f in shapes for o in f]
    everything = np.concatenate(points)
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
        ax.plot(
            ref[:, 0],
            ref[:, 1],
            color="k",
            ls="--",
            lw=0.8,
            alpha=0.6,
            zorder=4,
            label="reference" if j == 0 else None,
        )
    obstacle_patches = [
        Polygon(o, closed=True, facecolor="0.55", edgecolor="0.25", alpha=0.6) for o in shapes[0]
    ]
    for patch in obstacle_patches:
        ax.add_patch(patch)
    trails, discs, ticks, targets = [], [], [], []
    for s in items:
        trails.append(ax.plot([], [], color=s.color, ls=s.linestyle, lw=1.2, label=s.label)[0])
        disc = Circle((0.0, 0.0), radius, facecolor=s.color, edgecolor="k", lw=0.6, alpha=0.75, zorder=5)
        ax.add_patch(disc)
        discs.append(disc)
        ticks.append(ax.plot([], [], color="k", lw=1.2, zorder=6)[0])
        targets.append(ax.plot([], [], marker="x", color=s.color, ms=5, ls="none", zorder=6)[0])
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", ha="left", fontsize="small")
    if sum(not s.label.startswith("_") for s in items) <= LEGEND_MAX_SERIES:
        ax.legend(loc="upper right", fontsize="x-small")

    def draw(frame: int) -> list[Any]:
        time = float(frame_times[frame])
        for patch, outline in zip(obstacle_patches, shapes[frame]):
            patch.set_xy(outline)
        for i, s in enumerate(items):
            k = _index(np.asarray(s.traj.t, dtype=float), time)
            p = xy[i][k]
            discs[i].center = (float(p[0]), float(p[1]))
            tip = p + 1.6 * radius * np.array([np.cos(heading[i][k]), np.sin(heading[i][k])])
            ticks[i].set_data([p[0], tip[0]], [p[1], tip[1]])
            if trail:
                trails[i].set_data(xy[i][: k + 1, 0], xy[i][: k + 1, 1])
            ref = refs[i]
            if ref is not None:
                targets[i].set_data([ref[k, 0]], [ref[k, 1]])
        label.set_text(f"t = {time:.2f} s")
        return []

    if path is None:
        from matplotlib.animation import FuncAnimation

        return FuncAnimation(fig, draw, frames=range(len(frames)), blit=False, interval=1000.0 / fps)
    return save_animation(fig, draw, range(len(frames)), path, fps=fps, dpi=dpi)


def _robot_reference(s: Series) -> NDArray[np.float64] | None:
    """Robot ``s.robot``'s reference ``(T+1, 2)`` (the shared array itself when it is shared)."""
    ref = getattr(s.traj, "reference", None)
    if ref is None:
        return None
    ref = np.asarray(ref, dtype=float)
    return ref if ref.ndim == 2 else ref[:, s.robot]
