"""MPC + APF: explicit-MPC tracking switched to a potential-field detour near an obstacle.

``nonholo.MpcApf`` (docs/mpc.md) tracks the circle with the explicit MPC law (66 regions,
evaluated by point location) and, when an obstacle enters its sensor ellipse ahead, switches to
AVOID: a PID heading loop toward a virtual goal beside the obstacle, back to TRACK on arrival.
The same supervisor with the online QP as its TRACK law drives the same states: the explicit law
*is* the QP's solution. The problem is the spec's (built-in scenario ``mpc-apf-circle``).

Writes ``mpc_apf.png`` (paths, modes) and ``mpc_apf.gif``; prints the metrics.
Run: ``python examples/mpc_apf.py [--out DIR] [--quick]``.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

import nonholo
from nonholo.plotting import animate

NAME = Path(__file__).stem
MODES = {0: "TRACK (explicit)", 1: "TRACK (QP fallback)", 2: "AVOID", 3: "TRACK (online QP)"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("examples-out") / NAME, help="output directory")
    parser.add_argument(
        "--quick", action="store_true", default=os.environ.get("NONHOLO_EXAMPLES_QUICK") == "1"
    )
    args = parser.parse_args()
    duration, frames = 25.0, (14 if args.quick else 120)  # quick: fewer frames (the run takes 0.1 s)

    model = nonholo.Unicycle(v_min=0.0, v_max=0.6, omega_max=1.2)
    circle = nonholo.Circle(1.5, -0.3, phase=np.pi / 2)  # clockwise, from (0, 1.5)
    field = nonholo.ObstacleField([nonholo.Obstacle.circle(0.15, (0.0, -1.5))])
    x0 = np.array([[-0.3, 1.2, 0.0], [0.2, 1.0, -0.5], [-0.5, 1.8, 0.3]])
    run = {"dt": 0.02, "duration": duration, "integrator": "exact", "obstacles": field, "robot_radius": 0.15}
    traj = nonholo.simulate(model, nonholo.MpcApf(model), circle, x0, **run)
    online = nonholo.simulate(model, nonholo.MpcApf(model, track_law="online"), circle, x0, **run)

    mode = traj.mode.astype(int)  # (T, N): the supervisor's branch per step
    entries = (mode[1:] == 2) & (mode[:-1] != 2)  # the steps that switch TRACK -> AVOID
    for r in range(len(x0)):
        t_avoid = traj.t[:-1][np.flatnonzero(mode[:, r] == 2)]
        span = f"{t_avoid[0]:.2f}-{t_avoid[-1] + traj.dt:.2f} s" if len(t_avoid) else "never"
        print(f"robot {r}: AVOID {span}, min clearance {traj.contacts['min_clearance'][r]:.3f} m")

    fig = Figure(figsize=(10, 4.5), layout="constrained")
    ax, ax_m = fig.subplots(1, 2, width_ratios=(1, 1.3))
    ax.add_patch(Circle((0.0, -1.5), 0.15, color="0.4", label="obstacle"))
    ax.add_patch(Circle((0.0, -1.5), 0.3, fill=False, ls=":", color="0.4", label="safety radius"))
    ax.plot(traj.reference[:, 0], traj.reference[:, 1], "k--", lw=0.8, zorder=5, label="reference")
    for r in range(len(x0)):
        xy = traj.x[:, r, :2]
        ax.plot(xy[:, 0], xy[:, 1], f"C{r}", lw=1.2, label=f"robot {r}")
        avoid = np.flatnonzero(mode[:, r] == 2)
        ax.plot(xy[avoid, 0], xy[avoid, 1], color=f"C{r}", lw=5, alpha=0.35)
        ax_m.step(traj.t[:-1], mode[:, r] + 0.06 * r, where="post", color=f"C{r}")
    ax.set(aspect="equal", xlabel="x [m]", ylabel="y [m]", title="paths (thick: AVOID)")
    ax.legend(loc="center", fontsize="small")
    codes = sorted(int(c) for c in np.unique(mode))
    ax_m.set_yticks(codes, [MODES.get(c, str(c)) for c in codes])
    ax_m.set(xlabel="t [s]", title="supervisor mode")
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / f"{NAME}.png", dpi=100)
    animate(traj, args.out / f"{NAME}.gif", obstacles=field, max_frames=frames, dpi=60, title="MPC + APF")
    print(f"wrote {args.out / NAME}.png and {NAME}.gif")

    print(
        f"metrics: min_clearance={traj.contacts['min_clearance'].min():.4f} "
        f"collisions={int(traj.contacts['collisions'].sum())} avoid_episodes={int(entries.sum())} "
        f"fallback_steps={int((mode == 1).sum())} explicit_vs_online={np.abs(traj.x - online.x).max():.1e} "
        f"max_final_error={traj.metrics()['final_error'].max():.4f}"
    )


if __name__ == "__main__":
    main()
