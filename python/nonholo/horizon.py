"""The NMPC's predicted horizon, step by step (``docs/nmpc.md``): :func:`record_horizon` steps an
:class:`~nonholo.Nmpc` (or :class:`~nonholo.SphericalNmpc`) in closed loop on its model and keeps
every step's plan; :func:`plot_horizon` draws a few of those plans over the driven path and
:func:`animate_horizon` writes the whole run as an animated GIF (what ``nonholo demo`` shows for
the ``unicycle-nmpc-course`` scenario).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .animation import save_animation
from .plotting import FIGURES, _matplotlib, _new_figure, _save, draw_obstacles

__all__ = ["HorizonRecord", "animate_horizon", "plot_horizon", "record_horizon"]

#: The largest number of steps :func:`record_horizon` keeps (each step stores a whole plan).
MAX_STEPS = 100_000


@dataclass(frozen=True)
class HorizonRecord:
    """A closed-loop NMPC run with every step's plan.

    ``t`` ``(K,)`` the step times, ``x`` ``(K + 1, nx)`` the states (the start first), ``u``
    ``(K, nu)`` the applied inputs, ``plans`` ``(K, N + 1, nx)`` the predicted states of each
    step (from the measured state), ``status`` ``(K,)`` the control statuses, ``outcome`` the
    NMPC's status name per step, ``solve_time`` ``(K,)`` [s] the time of each step's solve,
    ``clearance`` ``(K + 1,)`` [m] the robot disc's signed distance to the obstacles (``inf``
    without obstacles)."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    plans: np.ndarray
    status: np.ndarray
    outcome: list[str]
    solve_time: np.ndarray
    clearance: np.ndarray

    @property
    def min_clearance(self) -> float:
        """The smallest clearance of the run [m]."""
        return float(self.clearance.min())

    @property
    def collisions(self) -> int:
        """Steps at which the disc overlapped an obstacle."""
        return int((self.clearance < 0.0).sum())


def record_horizon(
    law: Any,
    model: Any,
    reference: Any,
    x0: Any,
    *,
    steps: int,
    dt: float | None = None,
    obstacles: Any = None,
    robot_radius: float = 0.0,
) -> HorizonRecord:
    """Steps ``law`` (an ``Nmpc`` / ``SphericalNmpc``, reset first) ``steps`` times from ``x0``
    on ``model`` (its RK4 step of ``dt``, default the law's prediction step) tracking
    ``reference`` among ``obstacles`` (an ``ObstacleField`` or None), keeping every plan.

    Raises ``ValueError`` for ``steps`` outside ``1 … MAX_STEPS`` or a non-positive ``dt``."""
    if not 1 <= steps <= MAX_STEPS:
        raise ValueError(f"`steps` must be in 1..={MAX_STEPS}, got {steps}")
    dt = float(law.dt if dt is None else dt)
    if not dt > 0.0:
        raise ValueError(f"`dt` must be > 0, got {dt}")
    law.reset()
    x = np.asarray(x0, dtype=float).copy()
    xs, us, plans, status, outcome, times = [x.copy()], [], [], [], [], []
    ts = np.arange(steps) * dt
    for t in ts:
        u, s = law.control(x, float(t), reference, dt=dt, obstacles=obstacles, robot_radius=robot_radius)
        states, _ = law.plan()
        info = law.info()
        plans.append(states.copy())
        us.append(np.asarray(u, dtype=float))
        status.append(int(s))
        outcome.append(str(info["status"]))
        times.append(float(info["solve_time"]))
        x = np.asarray(model.step(x, u, dt), dtype=float)
        xs.append(x.copy())
    x_all = np.array(xs)
    if obstacles is not None and len(obstacles) > 0:
        t_all = np.arange(steps + 1) * dt
        clearance = np.array(
            [float(obstacles.signed_distance(p[:2], robot_radius, t)) for p, t in zip(x_all, t_all)]
        )
    else:
        clearance = np.full(steps + 1, np.inf)
    return HorizonRecord(
        t=ts,
        x=x_all,
        u=np.array(us),
        plans=np.array(plans),
        status=np.array(status, dtype=np.uint8),
        outcome=outcome,
        solve_time=np.array(times),
        clearance=clearance,
    )


def _frame(
    ax: Any, rec: HorizonRecord, k: int, reference: np.ndarray | None, obstacles: Any, *, plan: bool = True
) -> None:
    if reference is not None:
        ax.plot(reference[:, 0], reference[:, 1], color="0.75", lw=1.0, ls="--", label="reference")
    draw_obstacles(ax, obstacles, times=[float(rec.t[k])])
    ax.plot(rec.x[: k + 1, 0], rec.x[: k + 1, 1], color="C0", lw=1.5, label="driven path")
    if plan:
        p = rec.plans[k]
        ax.plot(p[:, 0], p[:, 1], color="C3", lw=1.2, marker=".", ms=3, label="predicted horizon")
        ax.plot(rec.x[k, 0], rec.x[k, 1], "o", color="C0", ms=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _reference_path(reference: Any, rec: HorizonRecord) -> np.ndarray | None:
    if reference is None:
        return None
    return np.array([reference.sample(float(t))[0] for t in rec.t])


def _instants(rec: HorizonRecord, count: int) -> list[int]:
    """``count`` steps: the lowest clearances at least one horizon apart (evenly spaced steps
    without obstacles or to fill up), in time order."""
    steps, gap = len(rec.t), rec.plans.shape[1]
    chosen: list[int] = []
    if np.isfinite(rec.clearance).any():
        for k in np.argsort(rec.clearance[:steps], kind="stable"):
            if len(chosen) == count:
                break
            if all(abs(int(k) - c) >= gap for c in chosen):
                chosen.append(int(k))
    for k in np.linspace(0, steps - 1, count).astype(int):
        if len(chosen) < count and int(k) not in chosen:
            chosen.append(int(k))
    return sorted(chosen)


def plot_horizon(
    rec: HorizonRecord,
    path: str | Path,
    *,
    reference: Any = None,
    obstacles: Any = None,
    instants: int = 8,
    dpi: int = 120,
) -> Path:
    """The driven path with the predicted horizon at ``instants`` steps: the closest approaches to
    the obstacles (at least one horizon apart), else evenly spaced; writes ``path`` (PNG) and
    returns it."""
    fig, (ax,) = _new_figure(1, 1, figsize=(6.4, 6.0))
    ref = _reference_path(reference, rec)
    _frame(ax, rec, len(rec.t) - 1, ref, None, plan=False)
    draw_obstacles(ax, obstacles, times=[0.0])
    for i, k in enumerate(_instants(rec, instants)):
        plan = rec.plans[k]
        ax.plot(plan[:, 0], plan[:, 1], color="C3", lw=1.0, alpha=0.8, label="horizon" if i == 0 else None)
        ax.plot(plan[0, 0], plan[0, 1], "o", color="C3", ms=3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"NMPC: driven path and the predicted horizon at {instants} instants")
    return _save(fig, path, dpi)


def animate_horizon(
    rec: HorizonRecord,
    path: str | Path,
    *,
    reference: Any = None,
    obstacles: Any = None,
    stride: int = 4,
    fps: int = 12,
    dpi: int = 80,
) -> Path:
    """The run as an animated GIF (``path``; an MP4 for a ``.mp4`` path, with ffmpeg): every
    ``stride``-th step, the path so far and that step's predicted horizon. Needs matplotlib (and
    Pillow, which it installs); written by :func:`nonholo.animation.save_animation`."""
    _matplotlib()
    if stride < 1:
        raise ValueError(f"`stride` must be >= 1, got {stride}")
    fig, (ax,) = _new_figure(1, 1, figsize=(5.0, 5.0))
    ref = _reference_path(reference, rec)
    lo = np.minimum(rec.x[:, :2].min(axis=0), rec.plans[:, :, :2].min(axis=(0, 1))) - 0.5
    hi = np.maximum(rec.x[:, :2].max(axis=0), rec.plans[:, :, :2].max(axis=(0, 1))) + 0.5
    frames = list(range(0, len(rec.t), stride))

    def draw(k: int) -> list[Any]:
        ax.clear()
        _frame(ax, rec, k, ref, obstacles)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_title(f"t = {rec.t[k]:5.2f} s   {rec.outcome[k]}")
        return []

    written = save_animation(fig, draw, frames, path, fps=fps, dpi=dpi)
    FIGURES.finished(fig, written)
    return written
