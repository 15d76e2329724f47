"""Figures of formation runs (:class:`nonholo.FormationResult`), drawn the way the report draws
them: leader black, follower 1 blue, follower 2 red; solid lines are the real robots, dotted the
virtual ones; obstacles are pink discs with a dotted circle for the edge enlarged by the robot's
half-width. Matplotlib is imported on use (``pip install nonholo[plot]``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._formation import FormationResult
from .plotting import _new_figure, _save

__all__ = ["plot_formation_errors", "plot_formation_offsets", "plot_formation_paths", "plot_formation_wheels"]

COLORS = ("black", "tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange")
#: Every ``STRIDE``-th sample is drawn (0.05 s at the default period): the figures stay light.
STRIDE = 5


def _color(i: int) -> str:
    return COLORS[i % len(COLORS)]


def _name(i: int) -> str:
    return "leader" if i == 0 else f"follower {i}"


def _radius(run: FormationResult) -> float:
    """The robots' collision radius: the half-width ``b`` of a differential-drive robot, the
    sphere's radius ``R`` of a spherical one."""
    f = run.formation
    if f is None:
        return 0.06
    if f.spherical is not None:
        return float(f.spherical["robot"]["radius"])
    return 0.06 if f.half_width is None else float(f.half_width)


def _obstacles(run: FormationResult) -> list[dict[str, Any]]:
    return [] if run.formation is None else list(run.formation.obstacles)


def _obstacle_at(ob: dict[str, Any], t: float) -> tuple[float, float, float] | None:
    """A disc obstacle's centre and radius at ``t`` (static and constant-velocity motions)."""
    shape, motion = ob.get("shape", {}), ob.get("motion", {})
    if shape.get("kind") != "circle":
        return None
    r = float(shape["radius"])
    if motion.get("kind") == "static":
        x, y = motion["position"]
        return float(x), float(y), r
    if motion.get("kind") == "constant_velocity":
        (x, y), (vx, vy) = motion["origin"], motion["velocity"]
        dt = t - float(motion.get("t0", 0.0))
        return float(x) + vx * dt, float(y) + vy * dt, r
    return None


def plot_formation_paths(
    run: FormationResult,
    path: str | Path,
    *,
    instants: Sequence[float] = (0.0, 5.0, 10.0, 20.0, 27.0, 35.0),
    formation: int = 0,
    dpi: int = 120,
) -> Path:
    """The robots' paths (solid) and their virtual robots' (dotted), the robots drawn to scale
    (discs of their collision radius with a heading tick: the half-width ``b``, or a sphere's
    ``R``) at ``instants``, the obstacles where they are then, each with the dotted edge enlarged
    by that radius."""
    from matplotlib.patches import Circle

    fig, (ax,) = _new_figure(figsize=(9.0, 4.8))
    b = _radius(run)
    t_end = float(run.t[-1])
    for i in range(run.n_robots):
        xy = run.pose[::STRIDE, formation, i, :2]
        ax.plot(xy[:, 0], xy[:, 1], color=_color(i), lw=1.2, label=_name(i))
        if run.target is not None:
            tg = run.target[::STRIDE, formation, i, :2]
            ax.plot(tg[:, 0], tg[:, 1], color=_color(i), lw=0.8, ls=":")
    times = [t for t in instants if t <= t_end]
    for t in times:
        k = round(t / run.dt)
        for i in range(run.n_robots):
            x, y, th = run.pose[k, formation, i]
            ax.add_patch(Circle((x, y), b, fill=False, color=_color(i), lw=1.0))
            ax.plot([x, x + 1.6 * b * np.cos(th)], [y, y + 1.6 * b * np.sin(th)], color=_color(i), lw=1.0)
        ax.annotate(
            f"{t:g} s", run.pose[k, formation, 0, :2], xytext=(4, 6), textcoords="offset points", fontsize=7
        )
    for ob in _obstacles(run):
        moving = ob.get("motion", {}).get("kind") != "static"
        for j, t in enumerate(times if moving else [0.0]):
            disc = _obstacle_at(ob, t)
            if disc is None:
                continue
            x, y, r = disc
            alpha = 0.35 + 0.5 * (j + 1) / max(len(times), 1) if moving else 0.6
            ax.add_patch(Circle((x, y), r, color="pink", alpha=alpha, lw=0))
            ax.add_patch(Circle((x, y), r + b, fill=False, color="palevioletred", ls=":", lw=0.8))
            if moving:
                ax.annotate(f"{t:g} s", (x, y), fontsize=6, ha="center", va="center")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{run.label}: paths (solid), virtual robots (dotted), robots to scale")
    ax.legend(fontsize=8, loc="best")
    return _save(fig, path, dpi)


def plot_formation_errors(
    run: FormationResult, path: str | Path, *, formation: int = 0, dpi: int = 120
) -> Path:
    """The tracking errors ``e_x``, ``e_y`` per robot over time."""
    fig, axes = _new_figure(2, 1, figsize=(8.0, 4.8), sharex=True)
    e = run.error[::STRIDE, formation]
    t = run.t[:-1:STRIDE]
    for i in range(run.n_robots):
        for c, ax in enumerate(axes):
            ax.plot(t, e[:, i, c], color=_color(i), lw=1.0, label=_name(i))
    axes[0].set_ylabel("e_x [m]")
    axes[1].set_ylabel("e_y [m]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"{run.label}: tracking errors")
    return _save(fig, path, dpi)


def plot_formation_wheels(
    run: FormationResult, path: str | Path, *, formation: int = 0, dpi: int = 120
) -> Path:
    """The filtered wheel speeds per robot (right solid, left dashed); for spherical robots the
    rolling rates ``β̇`` (solid) and ``φ̇`` (dashed)."""
    assert run.wheels is not None
    if run.spherical:
        names, title = ("β̇", "φ̇"), "rolling rates"
    else:
        names, title = ("ω_R", "ω_L"), "filtered wheel speeds"
    fig, axes = _new_figure(run.n_robots, 1, figsize=(8.0, 1.8 * run.n_robots + 0.6), sharex=True)
    t = run.t[:-1:STRIDE]
    for i, ax in enumerate(axes):
        ax.plot(t, run.wheels[::STRIDE, formation, i, 0], color=_color(i), lw=1.0, label=names[0])
        ax.plot(t, run.wheels[::STRIDE, formation, i, 1], color=_color(i), lw=1.0, ls="--", label=names[1])
        ax.set_ylabel(f"{_name(i)}\n[rad/s]")
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"{run.label}: {title}")
    return _save(fig, path, dpi)


def plot_formation_offsets(
    run: FormationResult, path: str | Path, *, formation: int = 0, dpi: int = 120
) -> Path:
    """The followers' ``p`` and ``q`` over time, the convoy windows shaded."""
    assert run.p is not None and run.q is not None and run.convoy is not None
    fig, axes = _new_figure(2, 1, figsize=(8.0, 4.4), sharex=True)
    t = run.t[:-1]
    for j in range(run.n_robots - 1):
        axes[0].plot(
            t[::STRIDE], run.p[::STRIDE, formation, j], color=_color(j + 1), lw=1.2, label=_name(j + 1)
        )
        axes[1].plot(
            t[::STRIDE], run.q[::STRIDE, formation, j], color=_color(j + 1), lw=1.2, label=_name(j + 1)
        )
        window = run.windows[formation][j]["narrowed"]
        if window is not None:
            for ax in axes:
                ax.axvspan(window[0], window[1], color=_color(j + 1), alpha=0.08)
    axes[0].set_ylabel("p [m]")
    axes[1].set_ylabel("q [m]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"{run.label}: curvilinear offsets (shaded: |q| < |q⁰|)")
    return _save(fig, path, dpi)
