"""MPC step benchmark: nonholo's online MPC vs OSQP and DAQP on the identical QP, and the explicit law.

The parameter points are the Kanayama errors (spec mpc-apf.md §8.1) along a closed-loop run of
nonholo's LinearMpc on the spec's circle (v_r = 0.45, ω_r = −0.3, T = 0.02 s) from the spec's
start (e(0) = (0.3, 0.3, 0): input bounds active over the first seconds). For N = 10 and N = 30,
every point's QP is taken from ``LinearMpc.qp_matrices`` (the arrays clarabel receives) and solved by

- nonholo ``LinearMpc.solve`` from Python (clarabel + exact active-set polish), both formulations,
  and with ``hot_start=True`` (the previous point's active set solved exactly and verified;
  clarabel only when that fails);
- OSQP on the same arrays (condensed and sparse; eps 1e-9, polishing and warm start on, the
  problem set up once and only ``q`` / ``l, u`` updated per point, as OSQP's MPC example does);
- DAQP (dense, the box-constrained condensed form: ``H = P``, simple bounds read off ``A = [I; −I]``,
  one ``daqp.Model`` updated per point, so it warm-starts from the previous active set).

It checks that every answer agrees with nonholo's polished optimum to 1e-5 (prints the max
difference), and prints the median and p99 wall time per solve (µs, Python call included; the
peers' ``q`` is precomputed outside the timing) and the ratios. Then it times the explicit law
(``ExplicitMpc``, N = 10) from Python: one ``evaluate`` call per point, and one batch call.

Peers: ``pip install osqp daqp scipy`` (the ``bench`` extra); without them the script says so and
exits 0.

    python benches/bench_mpc.py [--points 300] [--passes 3]
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import time
from collections.abc import Iterator
from typing import Any, Callable

import numpy as np

import nonholo

try:
    import daqp
    import osqp
    import scipy.sparse as sp
except ImportError as exc:  # pragma: no cover - depends on the environment
    print(
        f"bench_mpc: the peer solver package {exc.name!r} is not installed; "
        "install the peers with `pip install osqp daqp scipy` (or the `bench` extra). Skipping."
    )
    sys.exit(0)

V_R, W_R, DT = 0.45, -0.3, 0.02
REFERENCE = nonholo.Circle(1.5, W_R, center=(0.0, 0.0), phase=math.pi / 2)
X0 = np.array([-0.3, 1.2, 0.0])  # spec §13 start: e(0) = (0.3, 0.3, 0)
TOL = 1e-5


def error_points(n: int) -> np.ndarray:
    """Kanayama errors e = Rot(θ)ᵀ (r − p), θ_r − θ (§8.1) along a closed-loop LinearMpc run."""
    traj = nonholo.simulate(
        nonholo.Unicycle(0.0, 0.6, 1.2), nonholo.LinearMpc(), REFERENCE, X0, dt=DT, steps=n
    )
    x = traj.x[:n, 0, :]
    pos, vel, _ = REFERENCE.sample(traj.t[:n])
    th_r = np.arctan2(vel[:, 1], vel[:, 0])
    dx, dy = pos[:, 0] - x[:, 0], pos[:, 1] - x[:, 1]
    c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
    e3 = (th_r - x[:, 2] + np.pi) % (2 * np.pi) - np.pi
    return np.ascontiguousarray(np.column_stack([c * dx + s * dy, -s * dx + c * dy, e3]))


def csc(t: tuple[Any, Any, Any, tuple[int, int]]) -> Any:
    data, indices, indptr, shape = t
    return sp.csc_matrix((data, indices, indptr), shape=shape)


@contextlib.contextmanager
def c_stdout_silenced() -> Iterator[None]:
    """Sends the C-level stdout to /dev/null (OSQP's polish prints "Polishing not needed" even
    with ``verbose=False``); Python's own prints are flushed first."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(devnull)
        os.close(saved)


def sweep(points: np.ndarray, solve: Callable[[int], np.ndarray], times: list[int]) -> list[np.ndarray]:
    """One sweep along the points; appends per-solve wall times (ns) and returns the answers."""
    answers = []
    for i in range(len(points)):
        t0 = time.perf_counter_ns()
        u = solve(i)
        times.append(time.perf_counter_ns() - t0)
        answers.append(np.asarray(u))
    return answers


def timed_passes(
    points: np.ndarray, passes: int, solvers: dict[str, Callable[[int], np.ndarray]]
) -> dict[str, tuple[np.ndarray, list[np.ndarray]]]:
    """``passes`` sweeps per solver, interleaved (pass 1 of every solver, then pass 2, ...), so
    load drift on the shared machine affects all alike. Per-solve times and the last answers."""
    times: dict[str, list[int]] = {name: [] for name in solvers}
    answers: dict[str, list[np.ndarray]] = {}
    for _ in range(passes):
        for name, solve in solvers.items():
            if name.startswith("OSQP"):
                with c_stdout_silenced():
                    answers[name] = sweep(points, solve, times[name])
            else:
                answers[name] = sweep(points, solve, times[name])
    return {name: (np.array(times[name], dtype=np.float64), answers[name]) for name in solvers}


def stats(times_ns: np.ndarray) -> tuple[float, float]:
    return float(np.median(times_ns)) * 1e-3, float(np.percentile(times_ns, 99)) * 1e-3


def cond_or_sparse(horizon: int) -> str:
    """nonholo's measured faster formulation (``Formulation::fastest_for``)."""
    return "condensed" if horizon <= 16 else "sparse"


def bench_horizon(horizon: int, points: np.ndarray, passes: int) -> dict[str, float]:
    n_u = 2 * horizon
    # clarabel every step (cold) and the default, hot-started solver
    cond = nonholo.LinearMpc(horizon=horizon, hot_start=False)
    sparse = nonholo.LinearMpc(horizon=horizon, formulation="sparse", hot_start=False)
    hot = nonholo.LinearMpc(horizon=horizon, formulation=cond_or_sparse(horizon), hot_start=True)
    ref = [cond.solve(e).u.ravel().copy() for e in points]
    assert all(cond.solve(e).polished for e in points[:5])
    n_active = sum(bool(cond.solve(e).active) for e in points)
    qc = [cond.qp_matrices(e) for e in points]
    qs = [sparse.qp_matrices(e, formulation="sparse") for e in points]
    q0, s0 = qc[0], qs[0]
    assert np.array_equal(q0["A"], np.vstack([np.eye(n_u), -np.eye(n_u)]))
    upper, lower = q0["b"][:n_u], -q0["b"][n_u:]
    solvers: dict[str, Callable[[int], np.ndarray]] = {}
    rust_c: list[float] = []
    rust_s: list[float] = []

    # nonholo, from Python: the call, conversion and the returned object included; the time
    # measured inside Rust (SolveInfo.solve_time) is collected on the side.
    def nonholo_cond(i: int) -> np.ndarray:
        u = cond.solve(points[i]).u
        rust_c.append(cond.last_solve.solve_time * 1e9)
        return u

    def nonholo_sparse(i: int) -> np.ndarray:
        u = sparse.solve(points[i]).u
        rust_s.append(sparse.last_solve.solve_time * 1e9)
        return u

    solvers["nonholo condensed"] = nonholo_cond
    solvers["nonholo sparse"] = nonholo_sparse
    # The exact KKT solve of the previous point's active set, verified; clarabel only when it fails.
    solvers[f"nonholo {cond_or_sparse(horizon)} hot start"] = lambda i: hot.solve(points[i]).u

    osqp_settings = dict(
        eps_abs=1e-9, eps_rel=1e-9, polishing=True, warm_starting=True, max_iter=20000, verbose=False
    )
    # OSQP on the condensed arrays: A z ≤ b  ->  -inf ≤ A z ≤ b.
    oc = osqp.OSQP()
    oc.setup(
        csc(q0["P_csc"]), q0["q"], csc(q0["A_csc"]), np.full(len(q0["b"]), -np.inf), q0["b"], **osqp_settings
    )

    def osqp_cond(i: int) -> np.ndarray:
        oc.update(q=qc[i]["q"])
        r = oc.solve(raise_error=False)
        return r.x

    solvers["OSQP condensed"] = osqp_cond
    # OSQP on the sparse arrays: equality rows l = u = b, then the inequalities.
    n_eq = s0["n_eq"]
    l_s = [np.concatenate([q["b"][:n_eq], np.full(q["n_ineq"], -np.inf)]) for q in qs]
    os_ = osqp.OSQP()
    os_.setup(csc(s0["P_csc"]), s0["q"], csc(s0["A_csc"]), l_s[0], s0["b"], **osqp_settings)

    def osqp_sparse(i: int) -> np.ndarray:
        os_.update(l=l_s[i], u=qs[i]["b"])
        r = os_.solve(raise_error=False)
        return r.x[:n_u]

    solvers["OSQP sparse"] = osqp_sparse
    # DAQP, dense box form (simple bounds only: A has no rows).
    dq = daqp.Model()
    dq.setup(np.ascontiguousarray(q0["P"]), q0["q"].copy(), np.zeros((0, n_u)), upper.copy(), lower.copy())

    def daqp_box(i: int) -> np.ndarray:
        dq.update(f=qc[i]["q"])
        x, _fval, flag, _info = dq.solve()
        if flag < 1:
            raise SystemExit(f"DAQP exit flag {flag} at point {i}")
        return x

    solvers["DAQP box (dense)"] = daqp_box
    results = timed_passes(points, passes, solvers)

    best = f"nonholo {cond_or_sparse(horizon)}"
    best_med = stats(results[best][0])[0]
    print(
        f"N = {horizon}: {n_u} variables; condensed {len(q0['b'])} inequality rows, sparse "
        f"{s0['n_eq']} equality + {s0['n_ineq']} inequality rows; {n_active}/{len(points)} points with "
        f"an active bound; {passes} passes"
    )
    print(f"  {'solver':<28} {'median µs':>10} {'p99 µs':>9} {'max |U - U*|':>13} {'median / ' + best:>28}")
    worst = 0.0
    out: dict[str, float] = {}
    for name, (times, answers) in results.items():
        diff = max(float(np.abs(np.asarray(a).ravel()[:n_u] - r).max()) for a, r in zip(answers, ref))
        if not name.startswith("nonholo"):
            worst = max(worst, diff)
        med, p99 = stats(times)
        out[name] = med
        print(f"  {name:<28} {med:10.2f} {p99:9.2f} {diff:13.1e} {med / best_med:27.2f}x")
    for name, rust in (("nonholo condensed", rust_c), ("nonholo sparse", rust_s)):
        med, p99 = stats(np.array(rust))
        print(f"  {name + ' (in Rust)':<28} {med:10.2f} {p99:9.2f}   (SolveInfo.solve_time)")
    print(f"  max |U_peer - U_nonholo| = {worst:.2e} (tolerance {TOL:g})")
    if worst > TOL:
        raise SystemExit(f"N = {horizon}: answers differ by {worst:.3e} > {TOL}")
    return out


def bench_explicit(points: np.ndarray, passes: int, online_med: float) -> None:
    law = nonholo.ExplicitMpc.build()
    mpc = nonholo.LinearMpc()
    u_batch, region = law.evaluate(points)
    assert np.all(region >= 0), "trajectory left the explicit law's box"
    diff = max(float(np.abs(u_batch[i] - mpc.solve(e).u0).max()) for i, e in enumerate(points))
    single, _ = timed_passes(points, passes, {"explicit": lambda i: law.evaluate(points[i])[0]})["explicit"]
    batch = []
    for _ in range(max(passes, 5)):
        t0 = time.perf_counter_ns()
        law.evaluate(points)
        batch.append((time.perf_counter_ns() - t0) / len(points))
    big = np.ascontiguousarray(np.tile(points, (100, 1)))
    t0 = time.perf_counter_ns()
    law.evaluate(big)
    big_ns = (time.perf_counter_ns() - t0) / len(big)
    med, p99 = stats(single)
    print(
        f"explicit MPC (N = 10, {law.n_regions} regions) from Python, {len(points)} trajectory points: "
        f"max |u_explicit - u_QP| = {diff:.1e}"
    )
    print(
        f"  single evaluate(e)   median {med:8.3f} µs   p99 {p99:8.3f} µs"
        f"   (solve / this: {online_med / med:.0f}x)"
    )
    print(
        f"  batch evaluate(E)    {np.median(batch) * 1e-3:8.3f} µs per point ({len(points)} points per call)"
    )
    print(f"  batch evaluate(E)    {big_ns * 1e-3:8.3f} µs per point ({len(big)} points, GIL released)")
    if diff > TOL:
        raise SystemExit(f"explicit law differs from the QP by {diff:.3e}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=300, help="closed-loop steps (parameter points)")
    ap.add_argument("--passes", type=int, default=3, help="sweeps over the points per solver")
    args = ap.parse_args()
    points = error_points(args.points)
    print(
        f"MPC QP along a closed-loop LinearMpc run on the spec circle: {len(points)} points, "
        f"e(0) = ({points[0, 0]:.3f}, {points[0, 1]:.3f}, {points[0, 2]:.3f}); "
        f"osqp {osqp.__version__}, daqp (Model API), numpy {np.__version__}"
    )
    meds = {}
    for horizon in (10, 30):
        meds[horizon] = bench_horizon(horizon, points, args.passes)
    bench_explicit(points, args.passes, meds[10]["nonholo condensed"])


if __name__ == "__main__":
    main()
