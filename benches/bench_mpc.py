"""MPC step benchmark: nonholo's online MPC (the default path users get) vs DAQP, OSQP and
clarabel-python on the identical QP, on two point sets, and the explicit law.

The parameter points are the Kanayama errors (spec mpc-apf.md §8.1) along the closed loop of the
built-in ``mpc-apf-circle`` scenario: the spec's circle (v_r = 0.45, ω_r = −0.3, T = 0.02 s), the
MPC + APF supervisor from the spec's start, **with the obstacle episode** (TRACK → AVOID around
the obstacle on the path → TRACK: the errors grow while the potential field steers, and the MPC
takes over far from the reference, its input bounds active). Two orders:

- **closed loop**: the points in the order of the run (what a controller sees; the hot start's
  best case),
- **shuffled**: the same points in a seeded random order (every solve starts from an unrelated
  previous active set),
- **random**: as many errors drawn uniformly from the explicit law's box (|e₁|, |e₂| ≤ 1.5 m,
  |e₃| ≤ π/2), seeded: most of them put several input bounds active, a different set each time
  (the slowest branches: the hot start fails, the active-set step has work to do).

For N = 10 and N = 30 every point's condensed QP (``LinearMpc.qp_matrices``: the arrays the solvers
receive) is solved by

- **nonholo default** — ``LinearMpc(horizon=N).solve(e)`` from Python: the previous active set
  solved exactly and verified (hot start), else the exact dual active-set step (Goldfarb–Idnani,
  warm-started from that set) verified the same way, clarabel only when both fail; the ratios are
  against this row;
- nonholo clarabel — the same with ``hot_start=False, active_set=False`` (clarabel + polish every
  step: the old fallback, for scale);
- **DAQP** (dense, simple bounds, one ``daqp.Model`` updated per point: it warm-starts from the
  previous active set) — the peer a speed-minded user picks for small dense MPC QPs;
- OSQP in its best form for this QP: ``A = I`` with ``l ≤ z ≤ u`` (the box as one row per
  variable), set up once, ``q`` updated per point, warm start and polishing on, eps 1e-9;
- clarabel-python on the condensed arrays (``A = [I; −I]``, the nonnegative cone), its
  ``update(q=…)`` per point.

Agreement: every solver's answers against DAQP's (an independent exact active-set solver), max
|ΔU| printed, the run fails above 1e-5 (1e-4 for clarabel-python, an interior point). Times:
median and p99 wall time per solve (µs, Python call included; the peers' ``q`` is precomputed
outside the timing), interleaved passes. The target line compares the default path with DAQP
(median and p99, N = 10 and 30).

Peers: ``pip install osqp daqp scipy clarabel`` (the ``bench`` extra); without them the script
says so and exits 0.

    python benches/bench_mpc.py [--points 600] [--passes 3]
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
    import clarabel
    import daqp
    import osqp
    import scipy.sparse as sp
except ImportError as exc:  # pragma: no cover - depends on the environment
    print(
        f"bench_mpc: the peer solver package {exc.name!r} is not installed; "
        "install the peers with `pip install osqp daqp scipy clarabel` (or the `bench` extra). Skipping."
    )
    sys.exit(0)

REFERENCE = nonholo.Circle(1.5, -0.3, center=(0.0, 0.0), phase=math.pi / 2)
TOL = 1e-5
#: clarabel-python stops an interior point short of the vertex (1.6e-5 seen at N = 30 with its
#: tolerances at 1e-10): its answers are held to this looser bound, the exact solvers to TOL.
IPM_TOL = 1e-4
SCENARIO = "mpc-apf-circle"


def episode_points(n: int) -> tuple[np.ndarray, list[str]]:
    """Kanayama errors e = Rot(θ)ᵀ (r − p), θ_r − θ (§8.1) along the first run of the
    ``mpc-apf-circle`` scenario (``n`` steps), and the supervisor's mode names seen."""
    scenario = nonholo.load_scenario(SCENARIO)
    _label, system = scenario.systems()[0]
    traj = system.simulate(np.array([scenario.starts[0]]), steps=n)
    x = traj.x[:n, 0, :]
    pos, vel, _ = REFERENCE.sample(traj.t[:n])
    th_r = np.arctan2(vel[:, 1], vel[:, 0])
    dx, dy = pos[:, 0] - x[:, 0], pos[:, 1] - x[:, 1]
    c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
    e3 = (th_r - x[:, 2] + np.pi) % (2 * np.pi) - np.pi
    modes = sorted({int(m) for m in np.asarray(traj.mode)[:n].ravel()})
    return np.ascontiguousarray(np.column_stack([c * dx + s * dy, -s * dx + c * dy, e3])), [
        str(m) for m in modes
    ]


def csc(t: tuple[Any, Any, Any, tuple[int, int]]) -> Any:
    data, indices, indptr, shape = t
    return sp.csc_matrix((data, indices, indptr), shape=shape)


@contextlib.contextmanager
def c_stdout_silenced() -> Iterator[None]:
    """Sends the C-level stdout to /dev/null (OSQP's polish prints "Polishing not needed" even
    with ``verbose=False``)."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        sys.stdout.flush()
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
            with c_stdout_silenced() if name.startswith("OSQP") else contextlib.nullcontext():
                answers[name] = sweep(points, solve, times[name])
    return {name: (np.array(times[name], dtype=np.float64), answers[name]) for name in solvers}


def stats(times_ns: np.ndarray) -> tuple[float, float]:
    return float(np.median(times_ns)) * 1e-3, float(np.percentile(times_ns, 99)) * 1e-3


def make_solvers(horizon: int, points: np.ndarray) -> dict[str, Callable[[int], np.ndarray]]:
    """Fresh solvers for one sweep order (each keeps its own warm start)."""
    n_u = 2 * horizon
    default = nonholo.LinearMpc(horizon=horizon)
    cold = nonholo.LinearMpc(horizon=horizon, hot_start=False, active_set=False)
    qc = [default.qp_matrices(e) for e in points]
    q0 = qc[0]
    assert np.array_equal(q0["A"], np.vstack([np.eye(n_u), -np.eye(n_u)]))
    upper, lower = q0["b"][:n_u].copy(), -q0["b"][n_u:].copy()
    solvers: dict[str, Callable[[int], np.ndarray]] = {
        "nonholo default": lambda i: default.solve(points[i]).u,
        "nonholo clarabel (cold)": lambda i: cold.solve(points[i]).u,
    }

    dq = daqp.Model()
    dq.setup(np.ascontiguousarray(q0["P"]), q0["q"].copy(), np.zeros((0, n_u)), upper.copy(), lower.copy())

    def daqp_box(i: int) -> np.ndarray:
        dq.update(f=qc[i]["q"])
        x, _fval, flag, _info = dq.solve()
        if flag < 1:
            raise SystemExit(f"DAQP exit flag {flag} at point {i}")
        return x

    solvers["DAQP (warm)"] = daqp_box

    oq = osqp.OSQP()
    oq.setup(
        csc(q0["P_csc"]),
        q0["q"],
        sp.identity(n_u, format="csc"),
        lower,
        upper,
        eps_abs=1e-9,
        eps_rel=1e-9,
        polishing=True,
        warm_starting=True,
        max_iter=20000,
        verbose=False,
    )

    def osqp_identity(i: int) -> np.ndarray:
        oq.update(q=qc[i]["q"])
        return oq.solve(raise_error=False).x

    solvers["OSQP (A = I, warm)"] = osqp_identity

    settings = clarabel.DefaultSettings()
    settings.verbose = False
    # Tighter than its defaults (1e-8) so that its answers agree with the exact ones to 1e-5.
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-10
    cones = [clarabel.NonnegativeConeT(2 * n_u)]
    cl = clarabel.DefaultSolver(csc(q0["P_csc"]), q0["q"], csc(q0["A_csc"]), q0["b"], cones, settings)

    def clarabel_py(i: int) -> np.ndarray:
        cl.update(q=qc[i]["q"])
        return np.asarray(cl.solve().x)

    solvers["clarabel-python"] = clarabel_py
    return solvers


def bench(horizon: int, points: np.ndarray, order: str, passes: int) -> tuple[float, float, float, float]:
    """One table; returns (default median, default p99, DAQP median, DAQP p99) in µs."""
    n_u = 2 * horizon
    results = timed_passes(points, passes, make_solvers(horizon, points))
    methods = nonholo.LinearMpc(horizon=horizon)
    counts: dict[str, int] = {}
    for e in points:
        m = methods.solve(e).method
        counts[m] = counts.get(m, 0) + 1
    d_med, d_p99 = stats(results["nonholo default"][0])
    daqp_answers = results["DAQP (warm)"][1]
    active = sum(bool(methods.solve(e).active) for e in points)
    print(
        f"N = {horizon}, {order} ({len(points)} points, {active} with an active bound, {passes} passes): "
        f"the default path answered by {counts}"
    )
    print(
        f"  {'solver':<26} {'median µs':>10} {'p99 µs':>9} {'max |U - U_DAQP|':>17}"
        f" {'median / default':>17} {'p99 / default':>14}"
    )
    for name, (times, answers) in results.items():
        diff = max(
            float(np.abs(np.asarray(a).ravel()[:n_u] - r).max())
            for a, r in zip(answers, daqp_answers, strict=True)
        )
        med, p99 = stats(times)
        print(f"  {name:<26} {med:10.2f} {p99:9.2f} {diff:17.1e} {med / d_med:16.2f}x {p99 / d_p99:13.2f}x")
        tol = IPM_TOL if name == "clarabel-python" else TOL
        if diff > tol:
            raise SystemExit(f"N = {horizon} {order}: {name} differs from DAQP by {diff:.3e} > {tol}")
    q_med, q_p99 = stats(results["DAQP (warm)"][0])
    return d_med, d_p99, q_med, q_p99


def bench_explicit(points: np.ndarray, passes: int, online_med: float) -> None:
    law = nonholo.ExplicitMpc.build()
    mpc = nonholo.LinearMpc()
    inside = np.all(np.abs(points) <= np.array([1.5, 1.5, math.pi / 2]), axis=1)
    pts = np.ascontiguousarray(points[inside])
    u_batch, region = law.evaluate(pts)
    assert np.all(region >= 0), "a point left the explicit law's box"
    diff = max(float(np.abs(u_batch[i] - mpc.solve(e).u0).max()) for i, e in enumerate(pts))
    single, _ = timed_passes(pts, passes, {"explicit": lambda i: law.evaluate(pts[i])[0]})["explicit"]
    batch = []
    for _ in range(max(passes, 5)):
        t0 = time.perf_counter_ns()
        law.evaluate(pts)
        batch.append((time.perf_counter_ns() - t0) / len(pts))
    med, p99 = stats(single)
    print(
        f"explicit MPC (N = 10, {law.n_regions} regions) from Python, "
        f"{len(pts)} of the points inside its box: "
        f"max |u_explicit - u_QP| = {diff:.1e}"
    )
    print(
        f"  single evaluate(e)   median {med:8.3f} µs   p99 {p99:8.3f} µs"
        f"   (online default / this: {online_med / med:.1f}x)"
    )
    print(f"  batch evaluate(E)    {np.median(batch) * 1e-3:8.3f} µs per point ({len(pts)} points per call)")
    if diff > TOL:
        raise SystemExit(f"explicit law differs from the QP by {diff:.3e}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=600, help="closed-loop steps (parameter points)")
    ap.add_argument("--passes", type=int, default=3, help="sweeps over the points per solver")
    ap.add_argument("--seed", type=int, default=0, help="seed of the shuffled order")
    args = ap.parse_args()
    points, modes = episode_points(args.points)
    rng = np.random.default_rng(args.seed)
    shuffled = np.ascontiguousarray(points[rng.permutation(len(points))])
    random = np.ascontiguousarray(
        rng.uniform(-1.0, 1.0, (len(points), 3)) * np.array([1.5, 1.5, math.pi / 2])
    )
    print(
        f"MPC QP along the {SCENARIO} closed loop (MPC + APF, obstacle episode; supervisor modes {modes}): "
        f"{len(points)} points, max |e| = ({', '.join(f'{v:.3f}' for v in np.abs(points).max(axis=0))}); "
        f"daqp, osqp {osqp.__version__}, clarabel {clarabel.__version__}, numpy {np.__version__}"
    )
    verdicts = []
    online_med = 0.0
    for horizon in (10, 30):
        for order, pts in (("closed loop", points), ("shuffled", shuffled), ("random", random)):
            d_med, d_p99, q_med, q_p99 = bench(horizon, pts, order, args.passes)
            if horizon == 10 and order == "closed loop":
                online_med = d_med
            ok = d_med <= q_med and d_p99 <= q_p99
            verdicts.append(
                f"  N = {horizon:>2} {order:<12} default {d_med:7.2f} / {d_p99:7.2f} µs vs DAQP "
                f"{q_med:7.2f} / {q_p99:7.2f} µs (median / p99): {'met' if ok else 'NOT met'}"
            )
    print("target: the default step at or below DAQP's median and p99")
    print("\n".join(verdicts))
    bench_explicit(points, args.passes, online_med)


if __name__ == "__main__":
    main()
