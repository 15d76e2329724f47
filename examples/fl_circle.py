"""Feedback linearisation of a unicycle on a circle, from a batch of random starts.

The law of docs/spherical.md §3.2 (applied to a point ``l = 0.1 m`` ahead of the axle, see
ARCHITECTURE.md "Documented deviations") drives every robot's look-ahead point onto the circle
with ``e(t) = e(0) exp(-k t)`` once the inputs stop saturating. The whole batch runs in Rust in
one call (``nonholo.simulate``), and a batch equals the loop of single runs bit for bit.

Writes ``fl_circle.png`` (paths, error norms) and ``fl_circle.gif``; prints the metrics.
Run: ``python examples/fl_circle.py [--out DIR] [--quick]``.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import nonholo
from nonholo.plotting import animate

NAME = Path(__file__).stem


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("examples-out") / NAME, help="output directory")
    parser.add_argument(
        "--quick", action="store_true", default=os.environ.get("NONHOLO_EXAMPLES_QUICK") == "1"
    )
    args = parser.parse_args()
    n, duration, frames = (100, 10.0, 12) if args.quick else (1000, 20.0, 80)

    model = nonholo.Unicycle(v_max=1.5, omega_max=4.0)
    circle = nonholo.Circle(radius=2.0, omega=0.5)
    fl = nonholo.FeedbackLinearization(model, lookahead=0.1, gains=(2.0, 2.0))
    rng = np.random.default_rng(0)
    x0 = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-np.pi, np.pi, n)])

    clock = time.perf_counter()
    traj = nonholo.simulate(model, fl, circle, x0, dt=0.01, duration=duration)
    elapsed = time.perf_counter() - clock
    few = nonholo.simulate(model, fl, circle, x0[:6], dt=0.01, duration=duration)  # 6 single runs
    m = traj.metrics(settle_threshold=0.01)
    err = np.linalg.norm(traj.err, axis=-1)  # (T+1, N) look-ahead point error [m]
    print(f"{NAME}: {n} unicycles, {duration:g} s at 100 Hz (RK4) in {elapsed * 1e3:.1f} ms")

    fig = Figure(figsize=(10, 4.5), layout="constrained")
    ax, ax_err = fig.subplots(1, 2)
    ax.plot(traj.reference[:, 0], traj.reference[:, 1], "k--", lw=1, zorder=5, label="reference")
    for r in range(min(n, 25)):
        ax.plot(traj.x[:, r, 0], traj.x[:, r, 1], lw=0.8)
    ax.set(aspect="equal", xlabel="x [m]", ylabel="y [m]", title=f"paths of 25 of {n} robots")
    ax.legend(loc="upper right")
    ax_err.semilogy(traj.t, np.median(err, axis=1), "C0", label="median")
    ax_err.fill_between(
        traj.t, err.min(axis=1) + 1e-12, err.max(axis=1), color="C0", alpha=0.25, label="range"
    )
    t1 = np.searchsorted(traj.t, 3.0)  # the slope k = 2 1/s of the linearised error, through t = 3 s
    ax_err.semilogy(traj.t, np.median(err[t1]) * np.exp(-2.0 * (traj.t - 3.0)), "k:", label="∝ exp(−2t)")
    ax_err.set(xlabel="t [s]", ylabel="‖e‖ [m]", title="look-ahead point error", ylim=(1e-9, 10))
    ax_err.legend()
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / f"{NAME}.png", dpi=100)
    animate(few, args.out / f"{NAME}.gif", max_frames=frames, dpi=60, title="feedback linearisation")
    print(f"wrote {args.out / NAME}.png and {NAME}.gif")

    same = bool(np.array_equal(few.x, traj.x[:, :6]))
    print(
        f"metrics: robots={n} max_final_error={m['final_error'].max():.3e} "
        f"median_settling_time={np.median(m['settling_time']):.2f} "
        f"settled_fraction={np.isfinite(m['settling_time']).mean():.3f} "
        f"batch_equals_single={int(same)}"
    )


if __name__ == "__main__":
    main()
