"""FL + APF batch benchmark: nonholo vs vectorised NumPy vs Numba (prange), measured in the same run.

10,000 unicycles track a circle (centre 0, radius ρ = 2 m, Ω = 0.5 rad/s, phase 0) with feedback
linearisation of the look-ahead point (ℓ = 0.1 m, K = diag(2, 2)) on the error modified by the tanh
potential field of six static circular obstacles (spec spherical.md §5, η = 4, σ = 2, robot disc
0.15 m), the command clipped to |v| ≤ 1.5 m/s, |ω| ≤ 4 rad/s; RK4 with the input held over the
step, dt = 0.01 s, 1000 steps; starts seeded uniform in [−3, 3]² × [−π, π). This is the workload of
the registry's lane kernel for FL + APF over static circles (``BatchSim.uses_lanes``). Per robot
and step (t = k dt, c = (x, y) the axle):

- the field F = Σ_i m(s_i) (c − o_i)/d_i, d_i = max(‖c − o_i‖, 1e-9), s_i = d_i − (R_i + r_robot),
  m(s) = η/(1 + exp(2σ s)), summed over the obstacles in order, no cut-off;
- ē = (r − p) + F, χ = ṙ + K ē, v = cos θ χ_x + sin θ χ_y, ω = (cos θ χ_y − sin θ χ_x)/ℓ, clipped;
- x⁺ = x + (k1 + 2 (k2 + k3) + k4) dt/6 with f = (v cos θ, v sin θ, ω), θ wrapped to (−π, π];
- the collision monitor on every state, the start state included (as nonholo's rollout observes
  it): clearance = min_i (‖c − o_i‖ − R_i − r_robot), its minimum over time per robot and the
  contact onsets (clearance ≤ 0 after > 0).

The peers write the same maths and share what nonholo shares: one sin/cos of θ for the law and k1,
one for k2 = k3 (f depends on θ only, and ω is held, so both stages see θ + ω dt/2), and the
reference sampled once per step for all robots (``math.sin``/``math.cos``); they also compute the
centre distances of a state once, for its monitor sample and the next step's field.

- NumPy: vectorised over robots, one Python iteration per step, the obstacle terms as
  (6, N) arrays (their sum over axis 0 adds the obstacles in order).
- Numba: ``@njit(parallel=True, fastmath=False, error_model="numpy")``, ``prange`` over robots
  with the whole time loop inside each robot (no synchronisation between steps: the fastest
  layout; a ``prange`` over robots inside the step loop pays a parallel region per step), all
  Numba threads; compiled (warmed up) before the timing. Its exp/sin/cos are libm calls (the
  llvmlite wheels from PyPI have no SVML; the numba line prints the state).
- nonholo: ``BatchSim(...).rollout(steps, stride=steps)`` (a fresh BatchSim per repeat, built
  outside the timing; the rollout includes the monitor and its record).

Only the rollouts are timed, interleaved per repeat so load drift affects all alike (nonholo and
Numba each run once untimed first: thread pools, compilation). The script prints robot-steps/s
(from the median), the median and p99 seconds per rollout (over a handful of repeats the p99 is
close to the max), the ratios nonholo/NumPy (target ≥ 10x) and nonholo/Numba (target ≥ 3x), and
never asserts on time.

Agreement. The implementations differ in the last bits (nonholo's own exp and sin/cos kernels
within 1-2 ulp, NumPy's SIMD ones, libm in Numba; nonholo multiplies by 1/ℓ and writes the
profile as a/(a + b), exp(−|2σs|) = a/b, one division per obstacle), and near the obstacles, where
the field bends the flow, such
differences can grow over 1000 steps (a robot on the boundary between passing an obstacle left or
right picks either side). So the check is two-fold: after a short horizon (``--check-steps``, 100)
every robot's state must agree to 1e-9 between every pair; after the full horizon the script prints
the max state difference, how many robots agree to 1e-9, the max min-clearance difference and how
many robots count the same onsets, and fails only if more than 1% of the robots differ by more
than 1e-6 (state or min clearance).

Numba is a bench-only peer (the ``bench`` extra); without it the Numba row is skipped (said so).

    python benches/bench_fl_apf.py [--quick] [--robots 10000] [--steps 1000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time
from typing import Any, Callable

import numpy as np

import nonholo

try:
    import numba
    from numba import njit, prange
except ImportError as exc:  # pragma: no cover - bench-only dependency
    numba = None
    NUMBA_MISSING = f"{exc} (pip install numba, or the `bench` extra)"
else:
    NUMBA_MISSING = ""

# Reference, law, field, plant and simulation (the values of the nonholo calls below).
RHO, OMEGA = 2.0, 0.5  # circle r(t) = ρ (cos Ωt, sin Ωt), centre 0, phase 0
RW = RHO * OMEGA  # |ṙ|, as the core rounds it (ṙ = (−sin Ωt, cos Ωt) ρΩ)
LOOKAHEAD, K1, K2 = 0.1, 2.0, 2.0
ETA, SIGMA = 4.0, 2.0
TWO_SIGMA = 2.0 * SIGMA
D_MIN = 1e-9  # guard of the centre distance
ROBOT_RADIUS = 0.15
V_MIN, V_MAX, W_MAX = -1.5, 1.5, 4.0
DT = 0.01
HALF, SIXTH = 0.5 * DT, DT / 6.0
PI, TWO_PI = math.pi, 2.0 * math.pi
STATE_TOL = 1e-9  # short-horizon agreement, every robot
LONG_TOL, LONG_FRACTION = 1e-6, 0.01  # full horizon: at most 1% of the robots beyond 1e-6


def obstacle_table() -> np.ndarray:
    """The six circles as rows ``[x, y, R]``: centre at angle iπ/3 + 0.2, 2 ± 0.45 m from the
    origin (+ for even i), radius 0.2 + 0.05 i."""
    rows = []
    for i in range(6):
        a = i * math.pi / 3.0 + 0.2
        dist = 2.0 + 0.45 if i % 2 == 0 else 2.0 - 0.45
        rows.append((dist * math.cos(a), dist * math.sin(a), 0.2 + 0.05 * i))
    return np.array(rows)


def start_states(n: int, seed: int = 0) -> np.ndarray:
    """Seeded uniform starts in [−3, 3]² × [−π, π)."""
    rng = np.random.default_rng(seed)
    return rng.uniform([-3.0, -3.0, -math.pi], [3.0, 3.0, math.pi], size=(n, 3))


def wrap(a: np.ndarray) -> np.ndarray:
    """nonholo's wrap_angle to (−π, π], in place: only the entries outside the range change (as
    nonholo, which skips the arithmetic when every lane is inside)."""
    out = ~((a > -PI) & (a <= PI))
    if out.any():
        b = a[out]
        w = b - TWO_PI * np.ceil((b - PI) / TWO_PI)
        w = np.where(w <= -PI, w + TWO_PI, w)
        a[out] = np.where(w > PI, w - TWO_PI, w)
    return a


# ---- the three implementations: each returns (final states (N, 3), min clearance (N,), onsets (N,))


def numpy_rollout(x0: np.ndarray, steps: int, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised NumPy over robots; the obstacle terms as (6, N) arrays."""
    x, y, th = (x0[:, j].copy() for j in range(3))
    ox, oy, rad = (obs[:, j : j + 1] for j in range(3))  # (6, 1), broadcast against (N,)
    size = rad + ROBOT_RADIUS
    n = x.shape[0]
    min_c = np.full(n, np.inf)
    touching = np.zeros(n, dtype=bool)
    onsets = np.zeros(n, dtype=np.int64)
    for k in range(steps + 1):
        # Centre distances of the current state: its monitor sample, then the field.
        dx, dy = x - ox, y - oy
        d = np.sqrt(dx * dx + dy * dy)
        clear = ((d - rad) - ROBOT_RADIUS).min(axis=0)
        np.minimum(min_c, clear, out=min_c)
        now = clear <= 0.0
        onsets += now & ~touching
        touching = now
        if k == steps:
            break
        dg = np.maximum(d, D_MIN)
        m = ETA / (1.0 + np.exp(TWO_SIGMA * (dg - size)))
        fx = (dx / dg * m).sum(axis=0)
        fy = (dy / dg * m).sum(axis=0)
        t = k * DT
        sr, cr = math.sin(OMEGA * t), math.cos(OMEGA * t)
        rx, ry, vx, vy = cr * RHO, sr * RHO, -sr * RW, cr * RW
        s, c = np.sin(th), np.cos(th)
        chx = vx + K1 * ((rx - (x + LOOKAHEAD * c)) + fx)
        chy = vy + K2 * ((ry - (y + LOOKAHEAD * s)) + fy)
        v = np.clip(c * chx + s * chy, V_MIN, V_MAX)
        w = np.clip((c * chy - s * chx) / LOOKAHEAD, -W_MAX, W_MAX)
        th2, th4 = th + HALF * w, th + DT * w
        s2, c2, s4, c4 = np.sin(th2), np.cos(th2), np.sin(th4), np.cos(th4)
        x = x + (v * c + 2.0 * (v * c2 + v * c2) + v * c4) * SIXTH
        y = y + (v * s + 2.0 * (v * s2 + v * s2) + v * s4) * SIXTH
        th = wrap(th + (w + 2.0 * (w + w) + w) * SIXTH)
    return np.column_stack([x, y, th]), min_c, onsets


if numba is not None:

    @njit(parallel=True, fastmath=False, cache=False, error_model="numpy")
    def _numba_kernel(x0, steps, obs, out_x, out_min, out_onsets):  # pragma: no cover - compiled
        n, n_obs = x0.shape[0], obs.shape[0]
        ref = np.empty((steps, 4))  # the reference once per step, for all robots
        for k in range(steps):
            t = k * DT
            sr, cr = math.sin(OMEGA * t), math.cos(OMEGA * t)
            ref[k, 0], ref[k, 1], ref[k, 2], ref[k, 3] = cr * RHO, sr * RHO, -sr * RW, cr * RW
        for i in prange(n):
            x, y, th = x0[i, 0], x0[i, 1], x0[i, 2]
            min_c, touching, onsets = math.inf, False, 0
            for k in range(steps + 1):
                fx, fy, clear = 0.0, 0.0, math.inf
                for j in range(n_obs):
                    dx, dy = x - obs[j, 0], y - obs[j, 1]
                    d = math.sqrt(dx * dx + dy * dy)
                    cj = (d - obs[j, 2]) - ROBOT_RADIUS
                    if cj < clear:
                        clear = cj
                    dg = max(d, D_MIN)
                    m = ETA / (1.0 + math.exp(TWO_SIGMA * (dg - (obs[j, 2] + ROBOT_RADIUS))))
                    fx = fx + dx / dg * m
                    fy = fy + dy / dg * m
                min_c = min(min_c, clear)
                now = clear <= 0.0
                if now and not touching:
                    onsets += 1
                touching = now
                if k == steps:
                    break
                s, c = math.sin(th), math.cos(th)
                chx = ref[k, 2] + K1 * ((ref[k, 0] - (x + LOOKAHEAD * c)) + fx)
                chy = ref[k, 3] + K2 * ((ref[k, 1] - (y + LOOKAHEAD * s)) + fy)
                v = min(max(c * chx + s * chy, V_MIN), V_MAX)
                w = min(max((c * chy - s * chx) / LOOKAHEAD, -W_MAX), W_MAX)
                th2, th4 = th + HALF * w, th + DT * w
                s2, c2, s4, c4 = math.sin(th2), math.cos(th2), math.sin(th4), math.cos(th4)
                x = x + (v * c + 2.0 * (v * c2 + v * c2) + v * c4) * SIXTH
                y = y + (v * s + 2.0 * (v * s2 + v * s2) + v * s4) * SIXTH
                th = th + (w + 2.0 * (w + w) + w) * SIXTH
                if not (-PI < th <= PI):  # nonholo's wrap_angle
                    a = th
                    th = a - TWO_PI * math.ceil((a - PI) / TWO_PI)
                    if th <= -PI:
                        th += TWO_PI
                    if th > PI:
                        th -= TWO_PI
            out_x[i, 0], out_x[i, 1], out_x[i, 2] = x, y, th
            out_min[i], out_onsets[i] = min_c, onsets


def numba_rollout(x0: np.ndarray, steps: int, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Numba kernel (outputs allocated per call, as the other implementations do)."""
    n = x0.shape[0]
    out_x, out_min, out_onsets = np.empty((n, 3)), np.empty(n), np.empty(n, dtype=np.int64)
    _numba_kernel(x0, steps, obs, out_x, out_min, out_onsets)
    return out_x, out_min, out_onsets


def nonholo_sim(x0: np.ndarray, obs: np.ndarray) -> Any:
    """A fresh BatchSim at the start states (built outside the timing)."""
    model = nonholo.Unicycle(v_min=V_MIN, v_max=V_MAX, omega_max=W_MAX)
    law = nonholo.FlApf(
        model,
        lookahead=LOOKAHEAD,
        gains=(K1, K2),
        potential={"kind": "tanh", "eta": ETA, "sigma": SIGMA},
    )
    field = nonholo.ObstacleField([nonholo.Obstacle.circle(r, (ox, oy)) for ox, oy, r in obs.tolist()])
    circle = nonholo.Circle(RHO, OMEGA)
    sim = nonholo.BatchSim(model, law, circle, x0, dt=DT, obstacles=field, robot_radius=ROBOT_RADIUS)
    assert sim.uses_lanes  # the registry's lane kernel for FL + APF over static circles
    return sim


def nonholo_rollout(sim: Any, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    traj = sim.rollout(steps, stride=steps)  # traj.x (T+1, N, 3); contacts["min_clearance"] (N,)
    contacts = traj.contacts
    return (
        traj.x[-1],
        np.asarray(contacts["min_clearance"], dtype=np.float64),
        np.asarray(contacts["collisions"], dtype=np.int64),
    )


# ---- measurement and comparison


def timed(fn: Callable[..., Any], *args: Any) -> tuple[float, Any]:
    t0 = time.perf_counter()
    out = fn(*args)
    return time.perf_counter() - t0, out


def state_gaps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per robot max |difference| of the states (headings modulo 2π)."""
    d = a - b
    d[:, 2] = (d[:, 2] + np.pi) % (2.0 * np.pi) - np.pi
    return np.abs(d).max(axis=1)


def compare(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]) -> dict[str, float]:
    gaps, c_gap = state_gaps(a[0], b[0]), np.abs(a[1] - b[1])
    return {
        "state": float(gaps.max()),
        "agree": int((gaps <= STATE_TOL).sum()),
        "far": int(((gaps > LONG_TOL) | (c_gap > LONG_TOL)).sum()),
        "clearance": float(c_gap.max()),
        "onsets": int((a[2] == b[2]).sum()),
    }


def machine() -> str:
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")), cpu)
    except OSError:
        pass
    nb = f"numba {numba.__version__}" if numba is not None else "numba not installed"
    return (
        f"{cores} cores ({os.cpu_count()} logical CPUs), {cpu}; python {platform.python_version()}, "
        f"numpy {np.__version__}, {nb}, nonholo {getattr(nonholo, '__version__', '?')}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=int, default=None, help="robots (default 10000; --quick 2000)")
    ap.add_argument("--steps", type=int, default=None, help="steps of 10 ms (default 1000; --quick 200)")
    ap.add_argument("--repeats", type=int, default=None, help="timed rollouts each (default 5; --quick 3)")
    ap.add_argument("--check-steps", type=int, default=100, help="short horizon of the 1e-9 check")
    ap.add_argument("--quick", action="store_true", help="CI-sized run: 2000 robots, 200 steps, 3 repeats")
    args = ap.parse_args()
    quick = (2000, 200, 3) if args.quick else (10_000, 1000, 5)
    n = args.robots if args.robots is not None else quick[0]
    steps = args.steps if args.steps is not None else quick[1]
    repeats = args.repeats if args.repeats is not None else quick[2]
    check_steps = max(1, min(args.check_steps, steps))
    obs, x0 = obstacle_table(), start_states(n)

    impls: dict[str, Callable[[int], tuple[np.ndarray, np.ndarray, np.ndarray]]] = {
        "numpy": lambda k: numpy_rollout(x0, k, obs),
    }
    compile_s = 0.0
    if numba is not None:
        t0 = time.perf_counter()
        numba_rollout(x0, 1, obs)  # compile (cache=False: every run compiles) and start the threads
        compile_s = time.perf_counter() - t0
        impls["numba"] = lambda k: numba_rollout(x0, k, obs)

    nonholo_rollout(nonholo_sim(x0, obs), 1)  # untimed: starts nonholo's thread pool
    times: dict[str, list[float]] = {"nonholo": [], **{name: [] for name in impls}}
    results: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    for _ in range(repeats):  # interleaved, so load drift affects all alike
        sim = nonholo_sim(x0, obs)
        t, results["nonholo"] = timed(nonholo_rollout, sim, steps)
        times["nonholo"].append(t)
        for name, run in impls.items():
            t, results[name] = timed(run, steps)
            times[name].append(t)

    # Short horizon (untimed): every robot to 1e-9.
    short = {"nonholo": nonholo_rollout(nonholo_sim(x0, obs), check_steps)}
    short.update({name: run(check_steps) for name, run in impls.items()})
    names = list(results)
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]
    short_cmp = {p: compare(short[p[0]], short[p[1]]) for p in pairs}
    long_cmp = {p: compare(results[p[0]], results[p[1]]) for p in pairs}

    print(
        f"FL + APF (6 circular obstacles, tanh field) + RK4 on a circle: {n} robots x {steps} steps, "
        f"dt {DT}, {repeats} repeats"
    )
    print(f"  machine: {machine()}")
    if numba is not None:
        print(
            f"  numba: {numba.get_num_threads()} threads, threading layer {numba.threading_layer()}, "
            f"SVML {bool(numba.config.USING_SVML)}, compile {compile_s:.1f} s (before the timing)"
        )
    else:
        print(f"  numba row skipped: numba is not importable: {NUMBA_MISSING}")
    rate = {name: n * steps / float(np.median(ts)) for name, ts in times.items()}
    print(f"  {'':<8} {'M robot-steps/s':>16} {'median s':>10} {'p99 s':>9}")
    for name, ts in times.items():
        med, p99 = float(np.median(ts)), float(np.percentile(ts, 99))
        print(f"  {name:<8} {rate[name] / 1e6:16.2f} {med:10.4f} {p99:9.4f}")
    targets = {"numpy": 10.0, "numba": 3.0}
    for name, target in targets.items():
        if name in rate:
            ratio = rate["nonholo"] / rate[name]
            met = "met" if ratio >= target else "NOT met"
            print(f"  ratio nonholo/{name:<6} {ratio:8.2f}x   (target >= {target:g}x: {met})")
        else:
            print(f"  ratio nonholo/{name:<6}      n/a   (target >= {target:g}x: {name} skipped)")

    cont = results["nonholo"]
    print(
        f"  monitor (nonholo): min clearance {cont[1].min():.3f} m, {int((cont[1] <= 0).sum())}/{n} robots "
        f"touched an obstacle, {int(cont[2].sum())} contact onsets"
    )
    print(f"agreement after {check_steps} steps (every robot to {STATE_TOL:g}):")
    for (a, b), c in short_cmp.items():
        print(
            f"  {a} vs {b}: max |state diff| {c['state']:.1e} ({c['agree']}/{n} robots within "
            f"{STATE_TOL:g}), max |min clearance diff| {c['clearance']:.1e}, same onsets {c['onsets']}/{n}"
        )
    print(
        f"agreement after {steps} steps (last-bit differences may grow near obstacles; at most "
        f"{LONG_FRACTION:.0%} of the robots beyond {LONG_TOL:g}):"
    )
    for (a, b), c in long_cmp.items():
        print(
            f"  {a} vs {b}: max |state diff| {c['state']:.1e} ({c['agree']}/{n} robots within "
            f"{STATE_TOL:g}, {c['far']} beyond {LONG_TOL:g}), max |min clearance diff| "
            f"{c['clearance']:.1e}, same onsets {c['onsets']}/{n}"
        )
    bad_short = [f"{a} vs {b} {c['state']:.3e}" for (a, b), c in short_cmp.items() if c["state"] > STATE_TOL]
    if bad_short:
        raise SystemExit(
            f"results differ after {check_steps} steps: {', '.join(bad_short)} (tol {STATE_TOL})"
        )
    bad_long = [f"{a} vs {b} {c['far']}" for (a, b), c in long_cmp.items() if c["far"] > LONG_FRACTION * n]
    if bad_long:
        raise SystemExit(
            f"results differ after {steps} steps: robots beyond {LONG_TOL:g}: {', '.join(bad_long)} "
            f"(at most {LONG_FRACTION:.0%} of {n})"
        )


if __name__ == "__main__":
    main()
