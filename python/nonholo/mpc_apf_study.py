"""The MPC + APF paper's own figures (``docs/mpc.md``): one obstacle episode of the
``mpc-apf-circle`` built-in, recorded step by step, drawn as the paper draws it.

:func:`record_episode` drives the scenario's :class:`~nonholo.MpcApf` through
:meth:`~nonholo.BatchSim.step` (the supervisor's episode log is then readable:
:meth:`~nonholo.MpcApf.episodes`) — the same states as the scenario's rollout, bit for bit.
:func:`plot_episode` draws the path around the obstacle with the safety circle ``r_s``, the
forward detection ellipse at ``t_det`` (frozen at ``φ* = θ(t_det)``, semi-axes ``ρ₀/√a`` along
and ``ρ₀/√b`` across), the virtual goal and the hand-over point; :func:`plot_robot_errors` the
robot-frame errors ``e₁, e₂, e₃`` with ``t_det`` and ``t_arr`` marked; :func:`episode_markdown`
is the demo's section: both figures and the episode table beside the spec's prototype run.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .animation import obstacle_outlines
from .plotting import _new_figure, _save, draw_obstacles, finish_plane

__all__ = [
    "SPEC_EPISODE",
    "EpisodeRecord",
    "episode_markdown",
    "episode_table_rows",
    "plot_episode",
    "plot_robot_errors",
    "record_episode",
]

#: The spec's prototype run of ``mpc-apf-circle`` (spec ``mpc-apf.md`` §15, the PROTO column of
#: ``docs/mpc.md``): one episode ended by arrival.
SPEC_EPISODE: dict[str, Any] = {
    "t_detect": 8.84,
    "p_detect": (0.723, -1.366),
    "goal": (-0.529, -2.075),
    "goal_rho": 1.05,
    "t_end": 12.06,
    "duration": 3.22,
    "path_length": 1.449,
    "e_handover": (0.266, -0.742, -0.436),
    "d_min": 0.4169,
}


@dataclass
class EpisodeRecord:
    """One step-by-step run of an MPC + APF scenario."""

    name: str
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    #: Robot-frame errors ``(T+1, 3)``: ``e₁`` along the heading, ``e₂`` across, ``e₃ = θ_r − θ``.
    e_robot: np.ndarray
    reference_path: np.ndarray
    episodes: list[dict[str, Any]]
    obstacles: Any
    robot_radius: float
    safety_radius: float
    repulsion: dict[str, float]
    #: Wall time of each ``MpcApf.control`` call from Python [s] (the explicit law's evaluation,
    #: the supervisor and the call's conversion overhead).
    control_seconds: np.ndarray

    @property
    def d_min(self) -> float:
        """The closest robot-centre to obstacle-centre distance over the episodes [m]."""
        return min((ep["min_distance"] for ep in self.episodes), default=float("inf"))


def _robot_errors(x: np.ndarray, reference: Any, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pos, vel, _acc = reference.sample(t)
    dx, dy = pos[:, 0] - x[:, 0], pos[:, 1] - x[:, 1]
    c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
    e3 = np.arctan2(vel[:, 1], vel[:, 0]) - x[:, 2]
    e3 = (e3 + np.pi) % (2 * np.pi) - np.pi
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy, e3]), pos


def record_episode(name: str = "mpc-apf-circle") -> EpisodeRecord:
    """Runs the built-in ``name`` (an ``mpc_apf`` controller, its first start) step by step."""
    import nonholo

    scenario = nonholo.load_scenario(name)
    _label, system = scenario.systems()[0]
    spec = system.controllers[0]
    if not isinstance(spec, nonholo.MpcApf):
        raise nonholo.UnsupportedError(f"`{name}`: its controller is not MpcApf")
    # The system's controller takes its model from the plant: bind it for stepping by hand.
    mpc = nonholo.MpcApf(system.model, **{k: v for k, v in spec.to_dict().items() if k != "kind"})
    x0 = np.asarray(scenario.starts[0], dtype=np.float64)
    sim = system.batch(x0[None])
    steps = round(scenario.duration / scenario.dt)
    obs, _ = sim.reset()
    xs, us, ts = [obs[0]], [], [sim.time]
    field_ = system.obstacles
    seconds = []
    for _ in range(steps):
        t0 = time.perf_counter()
        u, _status = mpc.control(
            obs, sim.time, system.reference, sim.dt, obstacles=field_, robot_radius=system.robot_radius
        )
        seconds.append(time.perf_counter() - t0)
        obs, _info = sim.step(u)
        xs.append(obs[0])
        us.append(u[0])
        ts.append(sim.time)
    t, x = np.asarray(ts), np.asarray(xs)
    e_robot, ref = _robot_errors(x, system.reference, t)
    return EpisodeRecord(
        name=name,
        t=t,
        x=x,
        u=np.asarray(us),
        e_robot=e_robot,
        reference_path=ref,
        episodes=list(mpc.episodes(0)),
        obstacles=field_,
        robot_radius=system.robot_radius,
        safety_radius=float(mpc.safety_radius),
        repulsion=dict(mpc.repulsion),
        control_seconds=np.asarray(seconds),
    )


def _ellipse(center: Any, phi: float, a: float, b: float, rho0: float, n: int = 120) -> np.ndarray:
    s = np.linspace(0.0, 2 * np.pi, n)
    along, across = rho0 / np.sqrt(a), rho0 / np.sqrt(b)
    local = np.column_stack([along * np.cos(s), across * np.sin(s)])
    c, sn = np.cos(phi), np.sin(phi)
    return local @ np.array([[c, sn], [-sn, c]]) + np.asarray(center)


def plot_episode(rec: EpisodeRecord, path: str | Path, *, dpi: int = 120) -> Path:
    """The path around the obstacle as the paper draws it (see the module docstring)."""
    fig, (ax,) = _new_figure(figsize=(6.4, 6.0))
    ax.plot(rec.reference_path[:, 0], rec.reference_path[:, 1], "k--", linewidth=0.8, label="reference")
    ax.plot(rec.x[:, 0], rec.x[:, 1], color="C0", linewidth=1.5, label="robot")
    draw_obstacles(ax, [{"outlines": [o]} for o in obstacle_outlines(rec.obstacles, 0.0)])
    for i, ep in enumerate(rec.episodes):
        first = i == 0
        ob = np.asarray(ep["obstacle"])
        ring = np.linspace(0, 2 * np.pi, 100)
        ax.plot(
            ob[0] + rec.safety_radius * np.cos(ring),
            ob[1] + rec.safety_radius * np.sin(ring),
            color="C3",
            linestyle=":",
            label=f"safety circle r_s = {rec.safety_radius:g} m" if first else None,
        )
        r = rec.repulsion
        e = _ellipse(ep["p_detect"], ep["heading"], r["a"], r["b"], r["rho0"])
        ax.plot(
            e[:, 0], e[:, 1], color="C1", linewidth=1.0, label="detection ellipse at t_det" if first else None
        )
        ax.plot(*ep["p_detect"], "o", color="C1")
        ax.annotate(
            f"t_det = {ep['t_detect']:.2f} s", ep["p_detect"], textcoords="offset points", xytext=(6, 6)
        )
        ax.plot(*ep["goal"], "*", color="C2", markersize=12, label="virtual goal g" if first else None)
        if ep["t_end"] is not None:
            k = int(np.argmin(np.abs(rec.t - ep["t_end"])))
            ax.plot(rec.x[k, 0], rec.x[k, 1], "s", color="C2", markerfacecolor="none")
            ax.annotate(
                f"t_arr = {ep['t_end']:.2f} s", rec.x[k, :2], textcoords="offset points", xytext=(6, -12)
            )
    finish_plane(ax, f"{rec.name}: obstacle episode", legend="upper right")
    return _save(fig, path, dpi)


def plot_robot_errors(rec: EpisodeRecord, path: str | Path, *, dpi: int = 120) -> Path:
    """``e₁``, ``e₂`` [m] and ``e₃`` [rad] in the robot frame against time, AVOID shaded."""
    fig, axes = _new_figure(3, 1, figsize=(7.0, 6.0), sharex=True)
    for i, (ax, name, unit) in enumerate(zip(axes, ("e_1", "e_2", "e_3"), ("m", "m", "rad"))):
        ax.plot(rec.t, rec.e_robot[:, i], color="C0", linewidth=1.2)
        for ep in rec.episodes:
            end = ep["t_end"] if ep["t_end"] is not None else rec.t[-1]
            ax.axvspan(ep["t_detect"], end, color="C1", alpha=0.15, linewidth=0)
            for tt in (ep["t_detect"], ep["t_end"]):
                if tt is not None:
                    ax.axvline(tt, color="C1", linewidth=0.8, linestyle="--")
        ax.axhline(0.0, color="k", linewidth=0.5, alpha=0.5)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f"{rec.name}: robot-frame errors (AVOID shaded, t_det / t_arr dashed)")
    axes[-1].set_xlabel("t [s]")
    return _save(fig, path, dpi)


def _fmt(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, (tuple, list)):
        return "(" + ", ".join(f"{c:.4g}" for c in v) + ")"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def episode_table_rows(rec: EpisodeRecord) -> list[tuple[str, str, str]]:
    """``(quantity, measured, spec prototype)`` rows of the first episode (the spec's run has
    one), ``d_min`` over every episode."""
    if not rec.episodes:
        return [("episodes", "0", "1")]
    ep = rec.episodes[0]
    duration = None if ep["t_end"] is None else ep["t_end"] - ep["t_detect"]
    measured: dict[str, Any] = {
        "t_detect": ep["t_detect"],
        "p_detect": ep["p_detect"],
        "goal": ep["goal"],
        "goal_rho": ep["goal_rho"],
        "t_end": ep["t_end"],
        "duration": duration,
        "path_length": ep["path_length"],
        "e_handover": ep["e_handover"],
        "d_min": rec.d_min,
    }
    labels = {
        "t_detect": "detection t_det [s]",
        "p_detect": "robot at detection [m]",
        "goal": "virtual goal g [m]",
        "goal_rho": "ρ*(g)",
        "t_end": f"hand-over t_arr [s] ({ep['ended_by'] or 'running'})",
        "duration": "AVOID duration [s]",
        "path_length": "AVOID path length [m]",
        "e_handover": "error e at hand-over (e₁, e₂, e₃)",
        "d_min": "d_min, closest centre distance [m]",
    }
    rows = [(labels[k], _fmt(measured[k]), _fmt(SPEC_EPISODE[k])) for k in labels]
    rows.insert(0, ("episodes", str(len(rec.episodes)), "1"))
    return rows


def episode_markdown(out_dir: str | Path, *, plots: bool = True, name: str = "mpc-apf-circle") -> str:
    """The demo's section: the episode figures (with ``plots``) and the episode table."""
    rec = record_episode(name)
    out = Path(out_dir)
    lines = [
        "## The MPC + APF obstacle episode (the paper's figures)",
        "",
        f"`{name}` stepped through `BatchSim.step` (the same states as its rollout): the supervisor "
        f"tracks with the explicit MPC until the obstacle enters the forward detection ellipse, then "
        f"steers with the potential field to the virtual goal and hands back on arrival "
        f"(`docs/mpc.md`). Safety radius r_s = {rec.safety_radius:g} m.",
        "",
    ]
    if plots:
        out.mkdir(parents=True, exist_ok=True)
        p1 = plot_episode(rec, out / "mpc-apf-episode.png")
        p2 = plot_robot_errors(rec, out / "mpc-apf-robot-errors.png")
        lines += [
            f"![{name}: obstacle episode]({p1.name})",
            "",
            f"![{name}: robot-frame errors]({p2.name})",
            "",
        ]
    lines += [
        "**Episode: measured beside the spec's prototype run**",
        "",
        "| quantity | measured | spec (prototype) |",
        "| --- | ---: | ---: |",
    ]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in episode_table_rows(rec)]
    clear = rec.d_min - rec.safety_radius
    us = rec.control_seconds * 1e6
    lines += [
        "",
        f"The closest approach keeps {clear:.4g} m beyond the safety circle "
        f"({'kept' if clear > 0 else 'violated'}). One supervisor step (explicit MPC or the APF "
        f"heading loop) from Python took {np.median(us):.1f} µs median and "
        f"{np.percentile(us, 99):.1f} µs p99 over the {len(us)} steps, call overhead included "
        "(one run, wall clock).",
        "",
    ]
    return "\n".join(lines)
