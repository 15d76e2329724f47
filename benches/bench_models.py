"""Bare batch model calls: nonholo vs vectorised NumPy vs Numba (prange), measured in the same run.

``Unicycle.step(x, u, dt, integrator="rk4")`` and ``Unicycle.derivative(x, u)`` on 200,000 rows
(``x`` (N, 3) and ``u`` (N, 2) float64 C-contiguous, seeded: positions uniform in [−5, 5]²,
headings in [−π, π), v in [−1.5, 1.5], ω in [−4, 4]), dt = 0.01 s, and the same calls of
``DiffDrive()`` (wheel radius 0.025 m, half-width 0.06 m, 27 rad/s: its derivative is the
unicycle's with u = (v, ω), unsaturated, so the peers are the same maths). The Python call is
included in every timing: argument checks, the output allocation, the result array.

- f(x, u) = (v cos θ, v sin θ, ω).
- RK4 under a zero-order hold, the classical formula: k1 = f(x), k2 = f(x + dt/2 k1),
  k3 = f(x + dt/2 k2), k4 = f(x + dt k3), x⁺ = x + (k1 + 2 (k2 + k3) + k4) dt/6, θ wrapped to
  (−π, π] (nonholo's wrap_angle).

Peers:

- NumPy, the formula as written (``rk4``: four evaluations of f on (N, 3) arrays), and NumPy
  ``rk4 fused``: the same formula with what the unicycle allows a careful NumPy user to see (f
  depends on θ only and ω is held, so k3 = k2 bit for bit; only the heading stages are formed),
  which is nonholo's fused step. The target ratio is against the formula as written; the ratio
  against the fused variant is printed too.
- Numba: ``@njit(parallel=True, fastmath=False, error_model="numpy")`` with ``prange`` over rows,
  the formula as written per row (LLVM may merge the k2/k3 evaluations), output allocated per call
  as nonholo does, all Numba threads; compiled (warmed up) before the timing (libm sin/cos: the
  llvmlite wheels from PyPI have no SVML; the numba line prints the state).

Each call is timed ``--repeats`` times, interleaved (every implementation once per repeat, so
load drift affects all alike) in a seeded random order per repeat (a call right after some
others runs slower; a fixed order would charge that to the same call every time);
the script prints the median and p99 per call, M rows/s, and the ratios (target:
``Unicycle.step`` ≥ 10x NumPy RK4), never asserting on time.

Agreement: nonholo vs NumPy to 1e-12 relative (|a − b| ≤ 1e-12 max(|b|, 1), headings modulo 2π)
for step and derivative, both models; nonholo evaluates sin/cos with its own kernel (within 2 ulp
of the correctly rounded value), NumPy with its SIMD or libm ones, Numba with libm, so the results
agree to a few ulp, not bit for bit. The peers are checked against each other the same way.

Numba is a bench-only peer (the ``bench`` extra); without it the Numba rows are skipped (said so).

    python benches/bench_models.py [--quick] [--rows 200000] [--repeats 30]
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import random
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

DT = 0.01
PI, TWO_PI = math.pi, 2.0 * math.pi
REL_TOL = 1e-12
TARGET = 10.0  # Unicycle.step vs NumPy RK4 (the formula as written)


def inputs(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Seeded C-contiguous float64 rows ``x`` (N, 3) and ``u`` (N, 2)."""
    rng = np.random.default_rng(seed)
    x = rng.uniform([-5.0, -5.0, -math.pi], [5.0, 5.0, math.pi], size=(n, 3))
    u = rng.uniform([-1.5, -4.0], [1.5, 4.0], size=(n, 2))
    return np.ascontiguousarray(x), np.ascontiguousarray(u)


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


# ---- NumPy


def numpy_derivative(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """f(x, u) = (v cos θ, v sin θ, ω) on (N, 3) rows."""
    out = np.empty_like(x)
    th, v = x[:, 2], u[:, 0]
    out[:, 0] = v * np.cos(th)
    out[:, 1] = v * np.sin(th)
    out[:, 2] = u[:, 1]
    return out


def numpy_rk4(x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """Classical RK4 as written: four evaluations of f on the whole state."""
    k1 = numpy_derivative(x, u)
    k2 = numpy_derivative(x + (0.5 * dt) * k1, u)
    k3 = numpy_derivative(x + (0.5 * dt) * k2, u)
    k4 = numpy_derivative(x + dt * k3, u)
    out = x + (k1 + 2.0 * (k2 + k3) + k4) * (dt / 6.0)
    wrap(out[:, 2])  # in place on the heading column
    return out


def numpy_rk4_fused(x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """The same formula with k3 = k2 (f depends on θ only, ω held): the heading stages only."""
    th, v, w = x[:, 2], u[:, 0], u[:, 1]
    th2, th4 = th + (0.5 * dt) * w, th + dt * w
    c1, s1, c2, s2, c4, s4 = np.cos(th), np.sin(th), np.cos(th2), np.sin(th2), np.cos(th4), np.sin(th4)
    sixth = dt / 6.0
    out = np.empty_like(x)
    out[:, 0] = x[:, 0] + (v * c1 + 2.0 * (v * c2 + v * c2) + v * c4) * sixth
    out[:, 1] = x[:, 1] + (v * s1 + 2.0 * (v * s2 + v * s2) + v * s4) * sixth
    out[:, 2] = wrap(th + (w + 2.0 * (w + w) + w) * sixth)
    return out


# ---- Numba

if numba is not None:

    @njit(parallel=True, fastmath=False, cache=False, error_model="numpy")
    def numba_derivative(x, u):  # pragma: no cover - compiled
        n = x.shape[0]
        out = np.empty((n, 3))
        for i in prange(n):
            th, v = x[i, 2], u[i, 0]
            out[i, 0] = v * math.cos(th)
            out[i, 1] = v * math.sin(th)
            out[i, 2] = u[i, 1]
        return out

    @njit(parallel=True, fastmath=False, cache=False, error_model="numpy")
    def numba_rk4(x, u, dt):  # pragma: no cover - compiled
        n = x.shape[0]
        out = np.empty((n, 3))
        h, sixth = 0.5 * dt, dt / 6.0
        for i in prange(n):
            v, w = u[i, 0], u[i, 1]
            px, py, th = x[i, 0], x[i, 1], x[i, 2]
            # k1 .. k4 of f(x) = (v cos θ, v sin θ, ω), each at its stage state.
            a1, b1, c1 = v * math.cos(th), v * math.sin(th), w
            th2 = th + h * c1
            a2, b2, c2 = v * math.cos(th2), v * math.sin(th2), w
            th3 = th + h * c2
            a3, b3, c3 = v * math.cos(th3), v * math.sin(th3), w
            th4 = th + dt * c3
            a4, b4, c4 = v * math.cos(th4), v * math.sin(th4), w
            out[i, 0] = px + (a1 + 2.0 * (a2 + a3) + a4) * sixth
            out[i, 1] = py + (b1 + 2.0 * (b2 + b3) + b4) * sixth
            a = th + (c1 + 2.0 * (c2 + c3) + c4) * sixth
            if not (-PI < a <= PI):  # nonholo's wrap_angle
                t = a - TWO_PI * math.ceil((a - PI) / TWO_PI)
                if t <= -PI:
                    t += TWO_PI
                if t > PI:
                    t -= TWO_PI
                a = t
            out[i, 2] = a
        return out


# ---- measurement and comparison


def timed(fn: Callable[..., Any], *args: Any) -> tuple[float, Any]:
    t0 = time.perf_counter()
    out = fn(*args)
    return time.perf_counter() - t0, out


def rel_gap(a: np.ndarray, b: np.ndarray, angle: bool) -> float:
    """max |a − b| / max(|b|, 1) (the heading column modulo 2π when ``angle``)."""
    d = np.asarray(a, dtype=np.float64) - b
    if angle:
        d[:, 2] = (d[:, 2] + np.pi) % (2.0 * np.pi) - np.pi
    return float((np.abs(d) / np.maximum(np.abs(b), 1.0)).max())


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
    ap.add_argument("--rows", type=int, default=None, help="rows per call (default 200000; --quick 20000)")
    ap.add_argument("--repeats", type=int, default=None, help="timed calls each (default 30; --quick 10)")
    ap.add_argument("--quick", action="store_true", help="CI-sized run: 20000 rows, 10 repeats")
    args = ap.parse_args()
    n = args.rows if args.rows is not None else (20_000 if args.quick else 200_000)
    repeats = args.repeats if args.repeats is not None else (10 if args.quick else 30)
    x, u = inputs(n)
    uni, dd = nonholo.Unicycle(), nonholo.DiffDrive()

    # name -> (kind, call); kind "step" or "derivative" picks the comparison and the ratios.
    calls: dict[str, tuple[str, Callable[[], Any]]] = {
        "nonholo Unicycle.step": ("step", lambda: uni.step(x, u, DT, integrator="rk4")),
        "nonholo DiffDrive.step": ("step", lambda: dd.step(x, u, DT, integrator="rk4")),
        "numpy rk4": ("step", lambda: numpy_rk4(x, u, DT)),
        "numpy rk4 fused": ("step", lambda: numpy_rk4_fused(x, u, DT)),
        "nonholo Unicycle.derivative": ("derivative", lambda: uni.derivative(x, u)),
        "nonholo DiffDrive.derivative": ("derivative", lambda: dd.derivative(x, u)),
        "numpy derivative": ("derivative", lambda: numpy_derivative(x, u)),
    }
    compile_s = 0.0
    if numba is not None:
        t0 = time.perf_counter()
        numba_rk4(x, u, DT)  # compile (cache=False: every run compiles) and start the threads
        numba_derivative(x, u)
        compile_s = time.perf_counter() - t0
        calls["numba rk4"] = ("step", lambda: numba_rk4(x, u, DT))
        calls["numba derivative"] = ("derivative", lambda: numba_derivative(x, u))
    for _, call in calls.values():  # one untimed call each (first-touch, thread pools)
        call()

    times: dict[str, list[float]] = {name: [] for name in calls}
    results: dict[str, np.ndarray] = {}
    order, shuffle = list(calls), random.Random(0).shuffle
    for _ in range(repeats):
        # Interleaved, so load drift affects all alike, in a seeded random order per repeat: a
        # call runs slower right after some others (their threads still spinning, the pages of
        # their freed arrays), and a fixed order would charge that to the same call every time.
        shuffle(order)
        for name in order:
            t, results[name] = timed(calls[name][1])
            times[name].append(t)

    print(f"bare batch model calls: {n} rows (x (N, 3), u (N, 2) float64), dt {DT}, {repeats} repeats")
    print(f"  machine: {machine()}")
    if numba is not None:
        print(
            f"  numba: {numba.get_num_threads()} threads, threading layer {numba.threading_layer()}, "
            f"SVML {bool(numba.config.USING_SVML)}, compile {compile_s:.1f} s (before the timing)"
        )
    else:
        print(f"  numba rows skipped: numba is not importable: {NUMBA_MISSING}")
    med = {name: float(np.median(ts)) for name, ts in times.items()}
    print(f"  {'call':<30} {'median ms':>10} {'p99 ms':>9} {'M rows/s':>9}")
    for name, ts in times.items():
        p99 = float(np.percentile(ts, 99))
        print(f"  {name:<30} {med[name] * 1e3:10.3f} {p99 * 1e3:9.3f} {n / med[name] / 1e6:9.1f}")

    def ratio(a: str, b: str) -> str:
        return f"{med[b] / med[a]:8.2f}x" if a in med and b in med else "     n/a"

    for model in ("Unicycle", "DiffDrive"):
        step, deriv = f"nonholo {model}.step", f"nonholo {model}.derivative"
        met = "met" if med["numpy rk4"] / med[step] >= TARGET else "NOT met"
        print(
            f"  ratio {model}.step/numpy rk4 {ratio(step, 'numpy rk4')}   (target >= {TARGET:g}x: {met}); "
            f"/numpy rk4 fused {ratio(step, 'numpy rk4 fused')}; /numba rk4 {ratio(step, 'numba rk4')}"
        )
        print(
            f"  ratio {model}.derivative/numpy {ratio(deriv, 'numpy derivative')}; "
            f"/numba {ratio(deriv, 'numba derivative')}"
        )
    if numba is None:
        print("  (numba ratios n/a: numba skipped)")

    # Agreement: every implementation against NumPy (the formula as written), 1e-12 relative.
    gaps = {}
    for name, (kind, _) in calls.items():
        ref = "numpy rk4" if kind == "step" else "numpy derivative"
        if name != ref:
            gaps[name] = rel_gap(results[name], results[ref], angle=kind == "step")
    print(f"agreement with NumPy (max |a - b| / max(|b|, 1), headings modulo 2π; tolerance {REL_TOL:g}):")
    for name, gap in gaps.items():
        ref = "numpy rk4" if calls[name][0] == "step" else "numpy derivative"
        print(f"  {name:<30} vs {ref:<17} {gap:.1e}")
    bad = [f"{name} {gap:.3e}" for name, gap in gaps.items() if gap > REL_TOL]
    if bad:
        raise SystemExit(f"results differ: {', '.join(bad)} (relative tolerance {REL_TOL:g})")


if __name__ == "__main__":
    main()
