"""Writing animations, and the pieces of a run's animation that need no figure:
:func:`save_animation` (GIF through Pillow, MP4 through ffmpeg; the writer of
:func:`nonholo.plotting.animate` and :func:`nonholo.horizon.animate_horizon`),
:func:`check_animation_path`, :func:`frame_indices` (the frames spread over the samples),
:func:`obstacle_outlines` (obstacles where they are at a time), :func:`drawn_radius` and
:func:`heading`.

The animation of a run itself is :func:`nonholo.plotting.animate` (a figure like the others of
:mod:`nonholo.plotting`, which builds on this module). matplotlib is imported on use.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import NonholoError, ParameterError

__all__ = [
    "DEFAULT_ROBOT_RADIUS",
    "FORMATS",
    "MissingAnimationWriter",
    "check_animation_path",
    "drawn_radius",
    "frame_indices",
    "heading",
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
    """What writing an animation needs is not installed: matplotlib (the ``plot`` extra), or
    ffmpeg for an ``.mp4``."""


# --- writing ------------------------------------------------------------------------------


def check_animation_path(path: str | Path) -> Path:
    """``path`` as a ``Path`` if :func:`save_animation` can write it: matplotlib importable, the
    suffix one of :data:`FORMATS` (:class:`ParameterError` otherwise) and, for ``.mp4``, ffmpeg
    on the ``PATH`` (:class:`MissingAnimationWriter` otherwise, as for a missing matplotlib)."""
    try:
        from matplotlib.animation import writers
    except ImportError as exc:
        raise MissingAnimationWriter(
            "animations need matplotlib: install it with `pip install nonholo[plot]`"
        ) from exc
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ParameterError(
            f"{str(path)!r}: an animation is written as {' or '.join(FORMATS)} (by its suffix)"
        )
    if FORMATS[suffix] == "ffmpeg":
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


# --- robots ---------------------------------------------------------------------------


def heading(traj: Any, robot: int) -> NDArray[np.float64]:
    """Heading per sample ``(T+1,)`` of robot ``robot`` (of a trajectory with one robot axis):
    the state ``theta`` of a planar robot, else the direction of travel — a spherical robot's
    ``psi`` is its frame's yaw (constant for Model O), not where it rolls. While the robot stands
    still the last direction of travel is kept (the first one before it moves)."""
    names = list(traj.state_names)
    if "theta" in names:
        return np.asarray(traj.x[:, robot, names.index("theta")], dtype=float)
    columns = [names.index(n) if n in names else i for i, n in enumerate(("x", "y"))]
    xy = np.asarray(traj.x[:, robot][:, columns], dtype=float)
    step = np.diff(xy, axis=0, append=xy[-1:])
    angle = np.arctan2(step[:, 1], step[:, 0])
    moving = np.hypot(step[:, 0], step[:, 1]) > 0.0
    if moving.any():
        last = np.maximum.accumulate(np.where(moving, np.arange(len(angle)), -1))
        last[last < 0] = int(np.argmax(moving))
        angle = angle[last]
    return np.asarray(angle, dtype=float)


def drawn_radius(
    trajectories: Iterable[Any], robot_radius: float | None = None, fallback: float = 0.0
) -> float:
    """The radius robots are drawn with: the first collision record's ``robot_radius`` (the
    simulated one) when positive, else ``robot_radius`` (:class:`ParameterError` unless finite
    and > 0), else ``fallback`` when positive, else :data:`DEFAULT_ROBOT_RADIUS`."""
    for traj in trajectories:
        contacts = getattr(traj, "contacts", None)
        if contacts and float(contacts.get("robot_radius", 0.0)) > 0.0:
            return float(contacts["robot_radius"])
    if robot_radius is not None:
        if not (np.isfinite(robot_radius) and robot_radius > 0.0):
            raise ParameterError(f"`robot_radius`: must be finite and > 0, got {robot_radius!r}")
        return float(robot_radius)
    return float(fallback) if fallback > 0.0 else DEFAULT_ROBOT_RADIUS
