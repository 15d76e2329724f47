"""FL + APF: feedback linearisation with a potential field among static and moving obstacles.

``nonholo.FlApf`` (docs/potential.md) runs the FL law on the error shifted by the tanh
repulsion of every sensed obstacle: a disc and a box beside the circle, and a disc that
crosses it while the robots come by. Plain feedback linearisation on the same starts drives
through all three; the collision monitor (every step, robot discs of 0.15 m) counts the contacts.

Writes ``apf_obstacles.png`` (paths, clearance) and ``apf_obstacles.gif``; prints the metrics.
Run: ``python examples/apf_obstacles.py [--out DIR] [--quick]``.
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


def on_circle(angle: float, radius: float = 3.0) -> tuple[float, float]:
    return radius * np.cos(angle), radius * np.sin(angle)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("examples-out") / NAME, help="output directory")
    parser.add_argument(
        "--quick", action="store_true", default=os.environ.get("NONHOLO_EXAMPLES_QUICK") == "1"
    )
    args = parser.parse_args()
    duration, frames = (24.0, 14) if args.quick else (30.0, 120)

    model = nonholo.Unicycle(v_min=-1.0, v_max=1.5, omega_max=3.0)
    circle = nonholo.Circle(radius=3.0, omega=0.25)
    out = np.array(on_circle(5.0, 1.0))  # the crossing disc moves outwards: on the path at t = 20 s
    crossing = nonholo.Motion.constant_velocity(tuple(1.0 * out), tuple(0.1 * out))
    field = nonholo.ObstacleField(
        [
            nonholo.Obstacle.circle(0.3, on_circle(1.9)),
            nonholo.Obstacle.box((0.25, 0.15), on_circle(3.6, 3.2), angle=3.6),
            nonholo.Obstacle.circle(0.25, motion=crossing),
        ]
    )
    rng = np.random.default_rng(1)
    x0 = np.column_stack(
        [3 + rng.uniform(-0.4, 0.4, 4), rng.uniform(-0.4, 0.4, 4), np.pi / 2 + rng.uniform(-0.5, 0.5, 4)]
    )
    laws = {
        "FL+APF": nonholo.FlApf(model, potential={"kind": "tanh", "eta": 4.0, "sigma": 2.0}),
        "FL": nonholo.FeedbackLinearization(model),
    }
    runs = {
        name: nonholo.simulate(model, law, circle, x0, duration=duration, obstacles=field, robot_radius=0.15)
        for name, law in laws.items()
    }
    for name, traj in runs.items():
        clearance, contacts = traj.contacts["min_clearance"].min(), int(traj.contacts["collisions"].sum())
        print(f"{name:7s} min clearance {clearance:+.3f} m, contacts {contacts}")

    fig = Figure(figsize=(10, 4.5), layout="constrained")
    ax, ax_c = fig.subplots(1, 2)
    for t in np.linspace(0.0, duration, 7):  # the outlines at t; the moving disc (the last) darkens
        for outline in obstacle_outlines(field, t)[-1 if t > 0 else 0 :]:
            ax.fill(outline[:, 0], outline[:, 1], color="0.4", alpha=0.2 + 0.6 * t / duration, lw=0)
    ax.plot(
        runs["FL"].reference[:, 0], runs["FL"].reference[:, 1], "k--", lw=0.8, zorder=5, label="reference"
    )
    for color, (name, traj) in zip(("C0", "C3"), runs.items()):
        ax.plot(traj.x[:, :, 0], traj.x[:, :, 1], color=color, lw=1)
        ax.plot([], [], color=color, label=name)
        ax_c.plot(traj.t, traj.contacts["clearance"], color=color, lw=1)
    ax.set(aspect="equal", xlabel="x [m]", ylabel="y [m]", title="paths (moving disc darker later)")
    ax.legend(loc="upper right")
    ax_c.axhline(0.0, color="k", lw=0.8)
    ax_c.set(xlabel="t [s]", ylabel="clearance [m]", title="robot disc to nearest obstacle")
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / f"{NAME}.png", dpi=100)
    animate(
        runs["FL+APF"], args.out / f"{NAME}.gif", obstacles=field, max_frames=frames, dpi=60, title="FL + APF"
    )
    print(f"wrote {args.out / NAME}.png and {NAME}.gif")

    apf, fl = runs["FL+APF"], runs["FL"]
    print(
        f"metrics: apf_min_clearance={apf.contacts['min_clearance'].min():.4f} "
        f"apf_collisions={int(apf.contacts['collisions'].sum())} "
        f"fl_collisions={int(fl.contacts['collisions'].sum())} "
        f"apf_max_final_error={apf.metrics()['final_error'].max():.2e}"
    )


if __name__ == "__main__":
    main()
