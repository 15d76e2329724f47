"""Spherical-robot batch benchmark: nonholo's BatchSim vs a vectorised NumPy implementation.

10,000 spherical robots (Model O, the level-platform plant, torque inputs; spec spherical.md
§2.2) track the spiral of §6 (Eq. 54) with the Taylor-series predictive law (§3.1, h = 0.5 s,
w_u = 0) inside the Lyapunov torque cascade (§4, K = diag(10, 10)), whose desired acceleration
v̇_d is the central finite difference of the law along t and along q̇ = S(q) v (step 1e-6),
exactly as ``nonholo::control::TorqueCascade`` computes it; RK4 under a zero-order hold,
dt = 5e-3 s. The NumPy version writes the same maths in the same floating-point order,
vectorised over robots. The script checks that the final states agree, and prints robot-steps/s
(medians over repeats, both runs interleaved) and the ratio. It also times a single robot:
``nonholo.simulate`` vs the same maths as a plain Python loop.

The reference is sampled once per step for all robots (at t and t ± ε). By default
(``--reference nonholo``) the NumPy version takes these three scalars from
``nonholo.Spiral.sample``, so both sides see the same reference bits and the final states must
agree bit for bit; one more NumPy run then evaluates the reference with ``math.sin``/``math.cos``
and prints its gap (libm and nonholo's sin/cos differ in the last ulp now and then, which the
1/ε = 1e6 of the finite difference amplifies to ~1e-11). ``--reference numpy`` times that
variant instead.

    PYTHONPATH=python python benches/bench_spherical.py [--robots 10000] [--steps 2000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

import nonholo

# Plant (spec §9 defaults), reference (Eq. 54), laws (§3.1, §4), simulation (§7).
R, M_S, I_S, M_P = 0.15, 1.0, 0.014, 1.0
J0 = I_S + (M_S + M_P) * R * R  # rolling inertia, same operation order as the core
R0, C, OMEGA = 1.0, 0.15, 2.0 * math.pi / 30.0
H, KB, KF, EPS = 0.5, 10.0, 10.0, 1e-6
TWO_EPS = EPS + EPS
DT = 5e-3
# Model O with ψ₀ = 0: G = R [[1, 0], [0, -1]], G⁻¹ = Gᵀ / R² (entries as the core rounds them).
GI00, GI11 = R / (R * R), -R / (R * R)
PI, TWO_PI = math.pi, 2.0 * math.pi


def start_states(n: int) -> np.ndarray:
    """Deterministic start positions spread over a 6 m square around the spiral, at rest."""
    i = np.arange(n, dtype=np.float64)
    z = np.zeros((n, 7))
    z[:, 0] = -3.0 + 6.0 * ((i * 0.618033988749895) % 1.0)
    z[:, 1] = -3.0 + 6.0 * ((i * 0.7548776662466927) % 1.0)
    return z


def spiral_math(t: float) -> tuple[float, float, float, float]:
    """Spiral position and velocity at t with math.sin/cos (the core's formula and order)."""
    s, co = math.sin(OMEGA * t), math.cos(OMEGA * t)
    rho = R0 + C * t
    return co * rho, s * rho, C * co - rho * OMEGA * s, C * s + rho * OMEGA * co


def spiral_sampler(kind: str):
    if kind == "numpy":
        return lambda ts: [spiral_math(t) for t in ts]
    ref = nonholo.Spiral(R0, C, OMEGA)

    def sample(ts):
        pos, vel, _ = ref.sample(np.asarray(ts))
        return [(pos[i, 0], pos[i, 1], vel[i, 0], vel[i, 1]) for i in range(len(ts))]

    return sample


def law(r: tuple[float, float, float, float], px: np.ndarray, py: np.ndarray):
    """Taylor predictive law, w_u = 0, no obstacles: v_d = G⁻¹(ṙ + (r − p)/h)."""
    rx, ry, rvx, rvy = r
    return GI00 * ((rx - px) / H + rvx), GI11 * ((ry - py) / H + rvy)


def wrap(a: np.ndarray) -> np.ndarray:
    """nonholo's wrap_angle to (-π, π] (unchanged inside the range)."""
    w = a - TWO_PI * np.ceil((a - PI) / TWO_PI)
    w = np.where(w <= -PI, w + TWO_PI, w)
    w = np.where(w > PI, w - TWO_PI, w)
    return np.where((a > -PI) & (a <= PI), a, w)


def numpy_rollout(z0: np.ndarray, steps: int, sampler) -> np.ndarray:
    """Taylor law + torque cascade (finite-difference v̇_d) + RK4, vectorised over robots."""
    x, y, psi, beta, phi, v0, v1 = (z0[:, j].copy() for j in range(7))
    half, sixth = DT * 0.5, DT / 6.0
    for k in range(steps):
        t = k * DT
        r_t, r_p, r_m = sampler((t, t + EPS, t - EPS))
        # v_d and its total derivative (TorqueCascade::desired_motion).
        vd0, vd1 = law(r_t, x, y)
        p0, p1 = law(r_p, x, y)
        m0, m1 = law(r_m, x, y)
        dt0, dt1 = (p0 - m0) / TWO_EPS, (p1 - m1) / TWO_EPS
        dqx, dqy = (R * v0) * EPS, (-(R * v1)) * EPS  # (S(q) v) ε
        p0, p1 = law(r_t, x + dqx, y + dqy)
        m0, m1 = law(r_t, x - dqx, y - dqy)
        vdd0, vdd1 = dt0 + (p0 - m0) / TWO_EPS, dt1 + (p1 - m1) / TWO_EPS
        # τ = M̄ (v̇_d + K e_v) + n̄, n̄ = 0.
        tau0, tau1 = J0 * (vdd0 + KB * (vd0 - v0)), J0 * (vdd1 + KF * (vd1 - v1))
        # RK4 of ż = [S v, τ / J0] under a zero-order hold (k3 = k2: v̇ is constant).
        a0, a1 = tau0 / J0, tau1 / J0
        v0h, v1h = v0 + a0 * half, v1 + a1 * half
        v0e, v1e = v0 + a0 * DT, v1 + a1 * DT
        x = x + (R * v0 + (R * v0h + R * v0h) * 2.0 + R * v0e) * sixth
        y = y + (-(R * v1) + (-(R * v1h) + -(R * v1h)) * 2.0 + -(R * v1e)) * sixth
        beta = wrap(beta + (v0 + (v0h + v0h) * 2.0 + v0e) * sixth)
        phi = wrap(phi + (v1 + (v1h + v1h) * 2.0 + v1e) * sixth)
        psi = wrap(psi + 0.0)
        v0 = v0 + (a0 + (a0 + a0) * 2.0 + a0) * sixth
        v1 = v1 + (a1 + (a1 + a1) * 2.0 + a1) * sixth
    return np.column_stack([x, y, psi, beta, phi, v0, v1])


def python_loop_rollout(z0: np.ndarray, steps: int) -> np.ndarray:
    """The same maths for one robot as a plain Python loop (math module scalars)."""
    x, y, psi, beta, phi, v0, v1 = (float(c) for c in z0)
    half, sixth = DT * 0.5, DT / 6.0

    def wrap1(a: float) -> float:
        if -PI < a <= PI:
            return a
        w = a - TWO_PI * math.ceil((a - PI) / TWO_PI)
        return w + TWO_PI if w <= -PI else (w - TWO_PI if w > PI else w)

    for k in range(steps):
        t = k * DT
        rx, ry, rvx, rvy = spiral_math(t)
        px, py, pvx, pvy = spiral_math(t + EPS)
        mx, my, mvx, mvy = spiral_math(t - EPS)
        vd0, vd1 = GI00 * ((rx - x) / H + rvx), GI11 * ((ry - y) / H + rvy)
        dt0 = (GI00 * ((px - x) / H + pvx) - GI00 * ((mx - x) / H + mvx)) / TWO_EPS
        dt1 = (GI11 * ((py - y) / H + pvy) - GI11 * ((my - y) / H + mvy)) / TWO_EPS
        dqx, dqy = (R * v0) * EPS, (-(R * v1)) * EPS
        dq0 = (GI00 * ((rx - (x + dqx)) / H + rvx) - GI00 * ((rx - (x - dqx)) / H + rvx)) / TWO_EPS
        dq1 = (GI11 * ((ry - (y + dqy)) / H + rvy) - GI11 * ((ry - (y - dqy)) / H + rvy)) / TWO_EPS
        tau0 = J0 * ((dt0 + dq0) + KB * (vd0 - v0))
        tau1 = J0 * ((dt1 + dq1) + KF * (vd1 - v1))
        a0, a1 = tau0 / J0, tau1 / J0
        v0h, v1h = v0 + a0 * half, v1 + a1 * half
        v0e, v1e = v0 + a0 * DT, v1 + a1 * DT
        x += (R * v0 + (R * v0h + R * v0h) * 2.0 + R * v0e) * sixth
        y += (-(R * v1) + (-(R * v1h) + -(R * v1h)) * 2.0 + -(R * v1e)) * sixth
        beta = wrap1(beta + (v0 + (v0h + v0h) * 2.0 + v0e) * sixth)
        phi = wrap1(phi + (v1 + (v1h + v1h) * 2.0 + v1e) * sixth)
        v0 += (a0 + (a0 + a0) * 2.0 + a0) * sixth
        v1 += (a1 + (a1 + a1) * 2.0 + a1) * sixth
    return np.array([x, y, psi, beta, phi, v0, v1])


def controller() -> tuple[nonholo.SphericalRobot, nonholo.TorqueCascade]:
    robot = nonholo.SphericalRobot("level", "torque")
    law = nonholo.TaylorPredictive(robot, horizon=H)
    return robot, nonholo.TorqueCascade(law, gains=(KB, KF), fd_step=EPS)


def nonholo_rollout(z0: np.ndarray, steps: int) -> np.ndarray:
    robot, cascade = controller()
    sim = nonholo.BatchSim(robot, cascade, nonholo.Spiral(R0, C, OMEGA), z0, dt=DT, integrator="rk4")
    return sim.rollout(steps, stride=steps).x[-1]


def timed(fn, *args) -> tuple[float, np.ndarray]:
    t0 = time.perf_counter()
    out = fn(*args)
    return time.perf_counter() - t0, out


def max_state_gap(a: np.ndarray, b: np.ndarray) -> float:
    d = a - b
    d[:, 2:5] = (d[:, 2:5] + np.pi) % (2.0 * np.pi) - np.pi  # angles compare modulo 2π
    return float(np.abs(d).max())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=int, default=10_000)
    ap.add_argument("--steps", type=int, default=2000, help="steps of 5 ms (2000 = 10 s of the spiral)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--reference", choices=("numpy", "nonholo"), default="nonholo")
    args = ap.parse_args()
    n, steps = args.robots, args.steps
    z0 = start_states(n)
    sampler = spiral_sampler(args.reference)

    nh_times, np_times = [], []
    for _ in range(args.repeats):  # interleaved, so load drift affects both alike
        t, nh_z = timed(nonholo_rollout, z0, steps)
        nh_times.append(t)
        t, np_z = timed(numpy_rollout, z0, steps, sampler)
        np_times.append(t)
    gap = max_state_gap(nh_z, np_z)
    bitwise = int(np.count_nonzero(np.all(nh_z == np_z, axis=1)))
    libm_gap = gap if args.reference == "numpy" else None
    if libm_gap is None:
        libm_gap = max_state_gap(nh_z, numpy_rollout(z0, steps, spiral_sampler("numpy")))

    # One robot: nonholo.simulate vs the plain Python loop of the same maths.
    robot, cascade = controller()
    spiral = nonholo.Spiral(R0, C, OMEGA)
    one_nh = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        one_z = nonholo.simulate(robot, cascade, spiral, z0[0], dt=DT, steps=steps, stride=steps).x[-1, 0]
        one_nh.append(time.perf_counter() - t0)
    loop_t, loop_z = timed(python_loop_rollout, z0[0], steps)
    gap_loop = max_state_gap(one_z[None, :], loop_z[None, :])

    rate = lambda secs, robots: robots * steps / secs  # noqa: E731
    nh_rate = rate(statistics.median(nh_times), n)
    np_rate = rate(statistics.median(np_times), n)
    err = float(np.hypot(*(nh_z[:, :2] - np.array(spiral_math(steps * DT)[:2])).T).max())
    print(
        f"spherical Model O, Taylor + torque cascade (FD v̇_d) + RK4 on the spiral: {n} robots x {steps} "
        f"steps, dt {DT}, median of {args.repeats} (reference: {args.reference})"
    )
    print(f"  nonholo BatchSim {nh_rate / 1e6:8.2f} M robot-steps/s   ({statistics.median(nh_times):.3f} s)")
    print(
        f"  numpy            {np_rate / 1e6:8.2f} M robot-steps/s   ({statistics.median(np_times):.3f} s)"
        f"   max |state diff| {gap:.1e}, {bitwise}/{n} robots bit-identical"
    )
    print(f"  numpy with the reference from math.sin/cos: max |state diff| {libm_gap:.1e}")
    print(f"  ratio nonholo/numpy {nh_rate / np_rate:6.2f}x   (target >= 3x)")
    print(f"  max tracking error at the end {err:.1e} m")
    one_rate, loop_rate = steps / statistics.median(one_nh), steps / loop_t
    print(
        f"single robot: nonholo.simulate {one_rate / 1e3:8.1f} k steps/s, "
        f"python loop {loop_rate / 1e3:6.1f} k steps/s, ratio {one_rate / loop_rate:6.1f}x   "
        f"max |state diff| {gap_loop:.1e}"
    )
    if args.reference == "nonholo" and bitwise != n:
        raise SystemExit(f"numpy with nonholo's reference samples is not bit-identical ({bitwise}/{n})")
    if max(gap, libm_gap, gap_loop) > 1e-9:
        raise SystemExit(f"results differ: numpy {gap:.3e}, loop {gap_loop:.3e} (tolerance 1e-9)")


if __name__ == "__main__":
    main()
