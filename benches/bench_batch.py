"""Batch rollout benchmark: nonholo vs vectorised NumPy vs a plain Python loop, in one run.

10,000 unicycles track a circle with the feedback-linearisation law (look-ahead point, spec
spherical.md §3.2 applied to the unicycle), RK4 under a zero-order hold, dt = 0.01 s, 1000 steps.
All three implement the same maths; the script checks that their final states agree to 1e-9
and prints robot-steps/s and the ratios (medians over repeats). It also measures the cost of one
single-robot ``Unicycle.step`` call from Python (FFI overhead).

    python benches/bench_batch.py [--robots 10000] [--steps 1000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

import nonholo

RADIUS, OMEGA = 2.0, 0.5  # circle reference r(t) = R [cos Ωt, sin Ωt]
LOOKAHEAD, K1, K2 = 0.1, 2.0, 2.0  # nonholo.FeedbackLinearization defaults
DT = 0.01


def start_states(n: int) -> np.ndarray:
    """Deterministic spread of start poses around the circle (same as the criterion bench)."""
    i = np.arange(n, dtype=np.float64)
    a = i * 0.618033988749895 * 2.0 * np.pi
    r = 2.0 + 0.5 * ((np.arange(n) * 7919) % 1000) / 1000.0
    return np.column_stack([r * np.cos(a), r * np.sin(a), np.sin(i * 1.3) * 3.0])


def wrap(th: np.ndarray) -> np.ndarray:
    """Wrap to (-pi, pi], as nonholo does after each step."""
    turns = np.ceil((th - np.pi) / (2.0 * np.pi))
    return np.where((th > -np.pi) & (th <= np.pi), th, th - 2.0 * np.pi * turns)


def unicycle_f(th: np.ndarray, v: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return v * np.cos(th), v * np.sin(th), w


def numpy_rollout(x0: np.ndarray, steps: int) -> np.ndarray:
    """Vectorised NumPy: FL law, then classical RK4 with four evaluations of the dynamics."""
    x, y, th = (x0[:, j].copy() for j in range(3))
    for k in range(steps):
        t = k * DT
        sr, cr = math.sin(OMEGA * t), math.cos(OMEGA * t)
        rx, ry, vx, vy = RADIUS * cr, RADIUS * sr, -sr * RADIUS * OMEGA, cr * RADIUS * OMEGA
        s, c = np.sin(th), np.cos(th)
        chx = vx + K1 * (rx - (x + LOOKAHEAD * c))
        chy = vy + K2 * (ry - (y + LOOKAHEAD * s))
        v = c * chx + s * chy
        w = (c * chy - s * chx) / LOOKAHEAD
        h = 0.5 * DT
        k1 = unicycle_f(th, v, w)
        k2 = unicycle_f(th + h * k1[2], v, w)
        k3 = unicycle_f(th + h * k2[2], v, w)
        k4 = unicycle_f(th + DT * k3[2], v, w)
        x = x + (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]) * (DT / 6.0)
        y = y + (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]) * (DT / 6.0)
        th = wrap(th + (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]) * (DT / 6.0))
    return np.column_stack([x, y, th])


def python_loop_rollout(x0: np.ndarray, steps: int) -> np.ndarray:
    """The same maths as a plain Python loop over robots (math module scalars)."""
    out = np.empty_like(x0)
    h = 0.5 * DT
    for i in range(x0.shape[0]):
        x, y, th = (float(v) for v in x0[i])
        for k in range(steps):
            t = k * DT
            sr, cr = math.sin(OMEGA * t), math.cos(OMEGA * t)
            s, c = math.sin(th), math.cos(th)
            chx = -sr * RADIUS * OMEGA + K1 * (RADIUS * cr - (x + LOOKAHEAD * c))
            chy = cr * RADIUS * OMEGA + K2 * (RADIUS * sr - (y + LOOKAHEAD * s))
            v = c * chx + s * chy
            w = (c * chy - s * chx) / LOOKAHEAD
            th2, th4 = th + h * w, th + DT * w
            c2, s2, c4, s4 = math.cos(th2), math.sin(th2), math.cos(th4), math.sin(th4)
            x += (v * c + 2.0 * (v * c2 + v * c2) + v * c4) * (DT / 6.0)
            y += (v * s + 2.0 * (v * s2 + v * s2) + v * s4) * (DT / 6.0)
            th += (w + 2.0 * (w + w) + w) * (DT / 6.0)
            if not (-math.pi < th <= math.pi):
                th -= 2.0 * math.pi * math.ceil((th - math.pi) / (2.0 * math.pi))
        out[i] = (x, y, th)
    return out


def numpy_per_robot_rollout(x0: np.ndarray, steps: int) -> np.ndarray:
    """A Python loop over robots with each robot's state a small NumPy array (what a NumPy user
    writes before vectorising across robots). Same maths as `numpy_rollout`."""
    out = np.empty_like(x0)
    for i in range(x0.shape[0]):
        out[i] = numpy_rollout(x0[i : i + 1], steps)[0]
    return out


def nonholo_rollout(x0: np.ndarray, steps: int) -> np.ndarray:
    model = nonholo.Unicycle()
    fl = nonholo.FeedbackLinearization(model, lookahead=LOOKAHEAD, gains=(K1, K2))
    sim = nonholo.BatchSim(model, fl, nonholo.Circle(RADIUS, OMEGA), x0, dt=DT, integrator="rk4")
    return sim.rollout(steps, stride=steps).x[-1]


def timed(fn, *args) -> tuple[float, np.ndarray]:
    t0 = time.perf_counter()
    out = fn(*args)
    return time.perf_counter() - t0, out


def max_state_gap(a: np.ndarray, b: np.ndarray) -> float:
    d = a - b
    d[:, 2] = (d[:, 2] + np.pi) % (2.0 * np.pi) - np.pi  # headings compare modulo 2π
    return float(np.abs(d).max())


def single_step_cost(repeats: int = 200_000) -> float:
    """Median seconds per `Unicycle.step` call on one (3,) state."""
    model = nonholo.Unicycle()
    x, u = np.array([0.0, 0.0, 0.1]), np.array([1.0, 0.5])
    samples = []
    for _ in range(7):
        t0 = time.perf_counter()
        for _ in range(repeats // 7):
            model.step(x, u, 0.01)
        samples.append((time.perf_counter() - t0) / (repeats // 7))
    return statistics.median(samples)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=int, default=10_000)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--loop-robots", type=int, default=100, help="robots for the (slow) Python loop")
    args = ap.parse_args()
    n, steps = args.robots, args.steps
    x0 = start_states(n)

    nh_times, np_times = [], []
    for _ in range(args.repeats):  # interleaved, so load drift affects both alike
        t, nh_x = timed(nonholo_rollout, x0, steps)
        nh_times.append(t)
        t, np_x = timed(numpy_rollout, x0, steps)
        np_times.append(t)
    loop_n = min(args.loop_robots, n)
    loop_t, loop_x = timed(python_loop_rollout, x0[:loop_n], steps)
    nploop_n = max(1, loop_n // 4)
    nploop_t, nploop_x = timed(numpy_per_robot_rollout, x0[:nploop_n], steps)

    gap_np = max_state_gap(nh_x, np_x)
    gap_loop = max_state_gap(nh_x[:loop_n], loop_x)
    gap_nploop = max_state_gap(nh_x[:nploop_n], nploop_x)
    rate = lambda secs, robots: robots * steps / secs  # noqa: E731
    nh_rate = rate(statistics.median(nh_times), n)
    np_rate = rate(statistics.median(np_times), n)
    loop_rate = rate(loop_t, loop_n)
    nploop_rate = rate(nploop_t, nploop_n)
    print(f"batch FL + RK4 on a circle: {n} robots x {steps} steps, dt {DT}, median of {args.repeats}")
    print(f"  nonholo       {nh_rate / 1e6:10.2f} M robot-steps/s")
    print(f"  numpy         {np_rate / 1e6:10.2f} M robot-steps/s   max |state diff| {gap_np:.1e}")
    print(
        f"  python loop   {loop_rate / 1e6:10.4f} M robot-steps/s   max |state diff| {gap_loop:.1e}"
        f" ({loop_n} robots, math module scalars)"
    )
    print(
        f"  numpy per robot {nploop_rate / 1e6:8.4f} M robot-steps/s   max |state diff| {gap_nploop:.1e}"
        f" ({nploop_n} robots, Python loop over robots, NumPy inside)"
    )
    print(f"  ratio nonholo/numpy              {nh_rate / np_rate:8.2f}x   (target >= 3x)")
    print(f"  ratio nonholo/python loop (math) {nh_rate / loop_rate:8.1f}x   (target >= 100x)")
    print(f"  ratio nonholo/python loop (numpy per robot) {nh_rate / nploop_rate:8.1f}x")
    step_s = single_step_cost()
    print(f"single-robot Unicycle.step from Python: {step_s * 1e6:.3f} us per call (target <= 2 us)")
    if max(gap_np, gap_loop, gap_nploop) > 1e-9:
        gaps = f"numpy {gap_np:.3e}, loop {gap_loop:.3e}, numpy per robot {gap_nploop:.3e}"
        raise SystemExit(f"results differ: {gaps} (tolerance 1e-9)")


if __name__ == "__main__":
    main()
