"""The pendulum-driven spherical robot on a spiral among obstacles: torque cascade + Taylor law.

``nonholo.TaylorPredictive`` (the paper's "MPC", docs/spherical.md) gives the rolling rates that
minimise the predicted error half a second ahead, on the error shifted by the tanh repulsion of
the obstacles; ``nonholo.TorqueCascade`` turns them into pendulum torques through the Lyapunov
torque layer of the full Model O dynamics (state ``[x, y, psi, beta, phi, beta_dot, phi_dot]``).
The spiral and the four obstacles are the paper's (built-in ``spherical-spiral-static``); the
same cascade without the obstacle term rolls through all four.

Writes ``spherical_robot.png`` (paths, torques) and ``spherical_robot.gif``; prints the metrics.
Run: ``python examples/spherical_robot.py [--out DIR] [--quick]``.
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
R = 0.15  # shell radius [m]: the robot disc of the collision monitor


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("examples-out") / NAME, help="output directory")
    parser.add_argument(
        "--quick", action="store_true", default=os.environ.get("NONHOLO_EXAMPLES_QUICK") == "1"
    )
    args = parser.parse_args()
    frames = 14 if args.quick else 120  # quick: fewer frames; the 40 s run itself takes 0.1 s

    robot = nonholo.SphericalRobot("level", "torque")  # Model O, R = 0.15 m
    spiral = nonholo.Spiral(1.0, 0.15, 2 * np.pi / 30)  # r = 1 + 0.15 t, one turn per 30 s

    def beside(t: float, side: float, size: float) -> nonholo.Obstacle:
        """A disc of inflated size ``size`` 0.2 m to the right (``side = 1``) of the spiral at ``t``."""
        pos, vel, _ = spiral.sample(t)
        right = np.array([vel[1], -vel[0]]) / np.linalg.norm(vel)
        return nonholo.Obstacle.circle(size - R, tuple(pos + side * 0.2 * right))

    field = nonholo.ObstacleField(
        [beside(6, 1, 0.5), beside(13, -1, 0.6), beside(20, 1, 0.6), beside(28, -1, 0.8)]
    )
    x0 = np.zeros((3, 7))  # at rest at the paper's three starts
    x0[:, :2] = [[3.0, -2.0], [-1.0, -1.0], [2.5, 1.0]]
    runs = {}
    for name, avoid in (("avoiding", True), ("blind", False)):
        law = nonholo.TaylorPredictive(
            robot, horizon=0.5, avoid_obstacles=avoid, repulsion={"eta": 4.0, "sigma": 2.0}
        )
        cascade = nonholo.TorqueCascade(law, gains=(10.0, 10.0))
        runs[name] = nonholo.simulate(
            robot,
            cascade,
            spiral,
            x0,
            dt=5e-3,
            duration=40.0,
            obstacles=field,
            robot_radius=R,
            control="every_stage",
        )
    traj, blind = runs["avoiding"], runs["blind"]
    m, b = traj.metrics(), blind.metrics()
    for r in range(len(x0)):
        print(
            f"robot {r}: min clearance {m['min_clearance'][r]:.3f} m (blind {b['min_clearance'][r]:+.3f}), "
            f"RMS e = ({m['rms_ex'][r]:.3f}, {m['rms_ey'][r]:.3f}) m, RMS tau = ({m['rms_tau_beta'][r]:.3f}, "
            f"{m['rms_tau_phi'][r]:.3f}) N m"
        )

    fig = Figure(figsize=(11, 4.5), layout="constrained")
    ax, ax_tau = fig.subplots(1, 2, width_ratios=(1.4, 1))
    for outline in obstacle_outlines(field, 0.0):
        ax.fill(outline[:, 0], outline[:, 1], color="0.55", alpha=0.6, lw=0)
    ax.plot(traj.reference[:, 0], traj.reference[:, 1], "k--", lw=0.8, zorder=5, label="spiral")
    for r in range(len(x0)):
        ax.plot(traj.x[:, r, 0], traj.x[:, r, 1], f"C{r}", lw=1.2, label=f"robot {r}")
    ax.plot(blind.x[:, 0, 0], blind.x[:, 0, 1], "C0:", lw=1, label="robot 0, no obstacle term")
    ax.set(aspect="equal", xlabel="x [m]", ylabel="y [m]", title="Taylor law + torque cascade")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize="small")
    ax_tau.plot(traj.t[:-1], traj.u[:, 0, 0], "C0", lw=0.8, label="τ_β")
    ax_tau.plot(traj.t[:-1], traj.u[:, 0, 1], "C1", lw=0.8, label="τ_φ")
    ax_tau.set(xlabel="t [s]", ylabel="torque [N m]", title="robot 0 torques (start peak cut)", ylim=(-3, 3))
    ax_tau.legend()
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / f"{NAME}.png", dpi=100)
    animate(
        traj, args.out / f"{NAME}.gif", obstacles=field, max_frames=frames, dpi=60, title="spherical robot"
    )
    print(f"wrote {args.out / NAME}.png and {NAME}.gif")

    print(
        f"metrics: min_clearance={m['min_clearance'].min():.4f} collisions={int(m['collisions'].sum())} "
        f"blind_collisions={int(b['collisions'].sum())} max_final_error={m['final_error'].max():.2e} "
        f"max_rms_tau={max(m['rms_tau_beta'].max(), m['rms_tau_phi'].max()):.3f} "
        f"max_tau={np.abs(traj.u).max():.2f}"
    )


if __name__ == "__main__":
    main()
