"""A leader-follower formation of differential-drive robots through a corridor.

``nonholo.Formation`` (docs/formation.md) puts each follower on a virtual robot that rides the
leader's driven path at a curvilinear offset ``(p, q)`` (0.8 m behind, 0.4 m to either side);
the fuzzy tracking controller (FLC) steers every robot to its virtual one, fuzzy obstacle and
vehicle avoidance blend in, and the convoy supervisor narrows the triangle into a line where the
two discs leave too little room (the built-in ``formation-corridor``).
``nonholo.simulate_formation`` runs it in Rust.

Writes ``formation.png`` (paths, robots to scale) and ``formation.gif``; prints the metrics.
Run: ``python examples/formation.py [--out DIR] [--quick]``.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

import nonholo
from nonholo.formation_plots import plot_formation_paths
from nonholo.plotting import animate

NAME = Path(__file__).stem


def as_trajectory(run: nonholo.FormationResult) -> nonholo.Trajectory:
    """The run as a ``Trajectory`` of one environment of ``K`` agents (what ``animate`` draws):
    the virtual robots' positions are each robot's reference."""
    target = np.concatenate([run.target, run.target[-1:]])[..., :2]  # (T+1, N, K, 2)
    status = np.zeros(run.command.shape[:-1], dtype=np.uint8)
    names = ["x", "y", "theta"], ["omega_R", "omega_L"]
    return nonholo.Trajectory(
        run.t,
        run.pose,
        run.command,
        status,
        target - run.pose[..., :2],
        target,
        run.dt,
        *names,
        n_agents=run.n_robots,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("examples-out") / NAME, help="output directory")
    parser.add_argument(
        "--quick", action="store_true", default=os.environ.get("NONHOLO_EXAMPLES_QUICK") == "1"
    )
    args = parser.parse_args()
    frames = 14 if args.quick else 120  # quick: fewer frames; the 40 s run itself takes 0.05 s

    corridor = nonholo.load_formation_scenario("formation-corridor")
    flc = nonholo.Formation("flc", obstacles=corridor.formation["obstacles"])  # the improved supervisor
    run = nonholo.simulate_formation(flc, steps=4000)  # 40 s at 100 Hz
    for i, (mse, settled) in enumerate(zip(run.metrics["mse"][0], run.metrics["max_error_settled"][0])):
        window = run.windows[0][i - 1]["narrowed"] if i else None
        convoy = f", convoy {window[0]:.2f}-{window[1]:.2f} s" if window else ""
        robot = f"follower {i}" if i else "leader"
        print(f"{robot}: MSE {mse:.4f} m², max error after 10 s {settled:.3f} m{convoy}")

    args.out.mkdir(parents=True, exist_ok=True)
    plot_formation_paths(run, args.out / f"{NAME}.png", instants=(0.0, 8.0, 16.0, 24.0, 28.0, 31.0), dpi=100)
    animate(
        as_trajectory(run),
        args.out / f"{NAME}.gif",
        obstacles=list(flc.obstacles),
        robot_radius=0.06,  # the robots' half-width
        max_frames=frames,
        dpi=60,
        figsize=(7.0, 3.2),
        title="FLC formation (crosses: virtual robots)",
    )
    print(f"wrote {args.out / NAME}.png and {NAME}.gif")

    windows = [w["narrowed"] for w in run.windows[0]]
    print(
        f"metrics: robots={run.n_robots} obstacle_clearance={run.obstacle_clearance.min():.4f} "
        f"robot_clearance={run.robot_clearance.min():.4f} max_mse={run.metrics['mse'].max():.4f} "
        f"max_error_settled={run.metrics['max_error_settled'].max():.3f} "
        f"convoy_windows={sum(w is not None for w in windows)}"
    )


if __name__ == "__main__":
    main()
