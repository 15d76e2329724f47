"""Nonlinear MPC with obstacle constraints, and its predicted horizon step by step.

``nonholo.Nmpc`` (docs/nmpc.md) solves a Gauss-Newton SQP on the RK4 prediction every step,
keeping the robot disc ``margin`` (0.1 m) clear of each obstacle along the whole 1 s horizon
(soft constraints with an exact L1 penalty). Here it drives the diamond of the NMPC benchmark
past a disc beside the path and a disc crossing it at 0.3 m/s, whose motion the law is *not*
told: it fits a velocity to what it observes (``prediction = constant_velocity``).
``nonholo.horizon.record_horizon`` steps the law by hand and keeps every step's plan.

Writes ``nmpc_horizon.png`` (plans at the closest approaches) and ``nmpc_horizon.gif`` (the
horizon moving); prints the metrics. Run: ``python examples/nmpc_horizon.py [--out DIR] [--quick]``.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

import nonholo
from nonholo.animation import obstacle_outlines
from nonholo.horizon import animate_horizon, plot_horizon, record_horizon

NAME = Path(__file__).stem


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("examples-out") / NAME, help="output directory")
    parser.add_argument(
        "--quick", action="store_true", default=os.environ.get("NONHOLO_EXAMPLES_QUICK") == "1"
    )
    args = parser.parse_args()
    steps, stride = (240, 24) if args.quick else (800, 8)  # 12 s (the first edge) or one lap of 40 s

    model = nonholo.Unicycle()  # |v| <= 1 m/s, |omega| <= 2 rad/s
    diamond = nonholo.Diamond(3.0, 2 * np.pi / 40, timing="constant_speed")  # from (3, 0), 40 s a lap
    across = np.array([1.0, 1.0]) / np.sqrt(2)  # normal of the first edge
    on_path = np.array([3.0 - 0.3 * 8.0, 0.3 * 8.0])  # where the reference is at t = 8 s
    crossing = nonholo.Motion.constant_velocity(tuple(on_path - 8.0 * 0.3 * across), tuple(0.3 * across))
    field = nonholo.ObstacleField(
        [
            nonholo.Obstacle.circle(0.4, (2.418, 1.218)),
            nonholo.Obstacle.circle(0.3, motion=crossing),
            nonholo.Obstacle.circle(0.5, (-1.854, 1.854)),
        ]
    )
    observed = {"kind": "constant_velocity", "window": 1.0, "growth": 0.0}  # fit over the last 1 s
    law = nonholo.Nmpc(model, horizon=20, dt=0.05, margin=0.1, prediction=observed)
    rec = record_horizon(
        law, model, diamond, [3.0, 0.0, 2.356], steps=steps, obstacles=field, robot_radius=0.2
    )

    err = np.linalg.norm(rec.x[1:, :2] - diamond.sample(rec.t + law.dt)[0], axis=1)
    fallbacks = sum(rec.outcome.count(name) for name in ("fallback_plan", "braking"))
    outcomes = {name: rec.outcome.count(name) for name in sorted(set(rec.outcome))}
    print(f"{NAME}: {steps} steps of {law.dt} s, plans {rec.plans.shape}, outcomes {outcomes}")
    median, p99 = np.quantile(rec.solve_time, [0.5, 0.99]) * 1e6
    print(f"solve time median {median:.0f} µs, p99 {p99:.0f} µs")

    # The horizon figures take drawing records: the PNG each obstacle's outlines at a few instants
    # (the moving disc fades in), the GIF each disc moved by "at"(t), its pose at the frame's time.
    instants = np.linspace(0.0, rec.t[-1], 6)
    outlines = [
        {"outlines": [obstacle_outlines([ob], t)[0] for t in (instants[:1] if ob.is_static else instants)]}
        for ob in field.obstacles
    ]
    moved = [
        {"center": (0, 0), "radius": ob.to_dict()["shape"]["radius"], "at": ob.pose} for ob in field.obstacles
    ]
    args.out.mkdir(parents=True, exist_ok=True)
    plot_horizon(rec, args.out / f"{NAME}.png", reference=diamond, obstacles=outlines, instants=6, dpi=90)
    animate_horizon(rec, args.out / f"{NAME}.gif", reference=diamond, obstacles=moved, stride=stride, dpi=60)
    print(f"wrote {args.out / NAME}.png and {NAME}.gif")

    print(
        f"metrics: steps={steps} collisions={rec.collisions} min_clearance={rec.min_clearance:.4f} "
        f"margin={law.margin} rms_error={np.sqrt(np.mean(err**2)):.4f} "
        f"median_solve_us={median:.1f} fallbacks={fallbacks}"
    )


if __name__ == "__main__":
    main()
