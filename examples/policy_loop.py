"""A Python policy drives the Rust batch step by step (a Gymnasium-style loop).

``BatchSim.reset(seed=..., noise=...)`` perturbs the start states, ``BatchSim.step(actions)``
applies one step of the policy's inputs through the plant's saturation, the integrator and the
collision monitor (README, "Step by step"). The policy here is FL + APF written in NumPy (the law
of docs/potential.md); an environment is ``terminated`` when its robot touches the disc across
the circle, ``truncated`` after ``max_steps``. The same law in Rust (``nonholo.FlApf``) rolled out
from the same starts gives the same states to rounding, and the policy without its field
(plain FL) touches the disc from every start.

Writes ``policy_loop.png`` (paths, clearance) and ``policy_loop.gif``; prints the metrics.
Run: ``python examples/policy_loop.py [--out DIR] [--quick]``.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import nonholo
from nonholo.animation import obstacle_outlines
from nonholo.plotting import animate

NAME = Path(__file__).stem
L, K, ETA, SIGMA, RADIUS = 0.1, 2.0, 2.0, 3.0, 0.1  # look-ahead, gain, field (docs/potential.md), robot disc
CENTER, SIZE = 1.65 * np.array([np.cos(2.0), np.sin(2.0)]), 0.2  # a disc across the circle


def policy(obs: np.ndarray, t: float, circle: nonholo.Circle, eta: float) -> np.ndarray:
    """FL of the look-ahead point on the error shifted by the disc's tanh field: ``(N, 2)``."""
    theta = obs[:, 2]
    c, s = np.cos(theta), np.sin(theta)
    pos, vel, _ = circle.sample(t)
    gap = obs[:, :2] - CENTER
    dist = np.linalg.norm(gap, axis=1, keepdims=True)
    force = eta / (1.0 + np.exp(2.0 * SIGMA * (dist - SIZE - RADIUS))) * gap / dist
    w = vel + K * (pos - (obs[:, :2] + L * np.column_stack([c, s])) + force)
    return np.column_stack([c * w[:, 0] + s * w[:, 1], (c * w[:, 1] - s * w[:, 0]) / L])


def episode(sim: nonholo.BatchSim, circle: nonholo.Circle, eta: float) -> tuple[np.ndarray, ...]:
    """One episode of every environment: states, inputs, clearances and the step each ended at."""
    obs, info = sim.reset(seed=3, noise=[0.3, 0.3, 0.5])  # the same perturbed starts every time
    xs, us, clearance = [obs], [], [info["clearance"]]
    done, ended = np.zeros(sim.num_envs, dtype=bool), np.full(sim.num_envs, sim.max_steps)
    while not done.all():
        obs, info = sim.step(policy(obs, info["t"], circle, eta))
        xs.append(obs)
        us.append(info["u"])
        clearance.append(info["clearance"])
        ended[~done & info["terminated"]] = len(us)
        done |= info["terminated"] | info["truncated"]
    return np.array(xs), np.array(us), np.array(clearance), ended


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("examples-out") / NAME, help="output directory")
    parser.add_argument(
        "--quick", action="store_true", default=os.environ.get("NONHOLO_EXAMPLES_QUICK") == "1"
    )
    args = parser.parse_args()
    n, steps, frames = (64, 600, 14) if args.quick else (1024, 1000, 100)

    model = nonholo.Unicycle(v_min=-1.0, v_max=1.5, omega_max=3.0)
    circle = nonholo.Circle(1.5, 0.5)
    field = nonholo.ObstacleField([nonholo.Obstacle.circle(SIZE, tuple(CENTER))])
    law = nonholo.FlApf(
        model, lookahead=L, gains=(K, K), potential={"kind": "tanh", "eta": ETA, "sigma": SIGMA}
    )
    start = np.tile([1.5, 0.0, np.pi / 2], (n, 1))
    sim = nonholo.BatchSim(model, law, circle, start, obstacles=field, robot_radius=RADIUS)
    sim.max_steps = steps

    records = {eta: episode(sim, circle, eta) for eta in (ETA, 0.0)}  # with the field, then plain FL
    x, u, clearance, ended = records[ETA]
    hits = {eta: int((r[3] < steps).sum()) for eta, r in records.items()}
    rust = nonholo.BatchSim(model, law, circle, x[0], obstacles=field, robot_radius=RADIUS).rollout(len(u))
    same = np.abs(rust.x - x).max()
    print(f"{NAME}: {n} environments, {steps} steps of {sim.dt} s; vs Rust FL+APF rollout: {same:.1e}")
    print(f"terminated (touched the disc): with the field {hits[ETA]}, without {hits[0.0]}")

    t = np.arange(len(x)) * sim.dt
    ref = circle.sample(t)[0]
    fig = Figure(figsize=(10, 4.5), layout="constrained")
    ax, ax_c = fig.subplots(1, 2)
    for outline in obstacle_outlines(field, 0.0):
        ax.fill(outline[:, 0], outline[:, 1], color="0.5", alpha=0.6, lw=0)
    ax.plot(ref[:, 0], ref[:, 1], "k--", lw=0.8, zorder=5, label="reference")
    for eta, color in ((0.0, "C3"), (ETA, "C0")):
        xe, _, ce, _ = records[eta]
        ax.plot(xe[:, :20, 0], xe[:, :20, 1], color=color, lw=0.7)
        ax_c.plot(
            np.arange(len(ce)) * sim.dt,
            ce.min(axis=1),
            color=color,
            label=f"η = {eta:g}, {hits[eta]} terminated",
        )
    ax.set(aspect="equal", xlabel="x [m]", ylabel="y [m]", title="20 policy runs: FL + APF (blue), FL (red)")
    ax_c.axhline(0.0, color="k", lw=0.8)
    ax_c.set(xlabel="t [s]", ylabel="min clearance over envs [m]", title="robot disc to the obstacle")
    ax_c.legend()
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / f"{NAME}.png", dpi=100)
    few = slice(0, 6)  # the policy's own record of 6 environments, as a Trajectory
    heading = np.stack([np.cos(x[:, few, 2]), np.sin(x[:, few, 2])], axis=-1)
    err = ref[:, None, :] - (x[:, few, :2] + L * heading)  # of the tracked (look-ahead) point
    status = np.zeros(u[:, few, 0].shape, dtype=np.uint8)
    traj = nonholo.Trajectory(
        t, x[:, few], u[:, few], status, err, ref, sim.dt, ["x", "y", "theta"], ["v", "omega"]
    )
    animate(
        traj,
        args.out / f"{NAME}.gif",
        obstacles=field,
        robot_radius=RADIUS,
        max_frames=frames,
        dpi=60,
        title="NumPy policy",
    )
    print(f"wrote {args.out / NAME}.png and {NAME}.gif")

    print(
        f"metrics: envs={n} terminated={hits[ETA]} truncated={int((ended == steps).sum())} "
        f"fl_terminated={hits[0.0]} min_clearance={clearance.min():.4f} "
        f"policy_vs_rust={same:.2e} final_error={np.linalg.norm(err[-1], axis=-1).max():.2e}"
    )


if __name__ == "__main__":
    main()
