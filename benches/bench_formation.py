"""10,000 formations in a batch: nonholo vs NumPy and Numba, same run, same maths.

Three robots per formation (leader + two followers, formation §14 starts perturbed by seeded
uniform noise of ±0.05), obstacle-free course, the nPI and PN (+ fix) tracking controllers with
every layer of the step (virtual followers from the leader's history, fuzzy VAC, CC, priority,
saturation, filter, kinematics). Peers, written independently from the spec
(``benches/formation_numpy.py``): the vectorised NumPy step (one Python loop over time, arrays of
N formations) and the Numba ``prange`` kernel (its best configuration: compiled before timing).
nonholo runs its default path: ``simulate_formation(..., record="final")`` (groups of eight
formations stepped together in SIMD lanes, groups over threads, metrics accumulated while
running).

Each implementation runs the same starts, interleaved per repeat, each after a pause of 0.3 s
(the peer before it may leave threads spinning: OpenBLAS after NumPy's matrix-vector product,
Numba's pool, rayon's workers; a run must not share the two cores with them); the script prints the median and
p99 of robot-steps/s over the repeats, the ratios (target ≥ 10× NumPy) and the agreement of the
final poses with NumPy's (PN: to rounding; nPI amplifies rounding near its dead-zone edge, see
``formation_numpy.py``, so its agreement is quoted over a short horizon). Never asserts on time.

    python benches/bench_formation.py [--quick] [--formations 10000] [--steps 200] [--repeats 5]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import nonholo

sys.path.insert(0, str(Path(__file__).resolve().parent))
import formation_numpy as ref

#: Seconds each run waits for the previous peer's threads to go idle.
SETTLE = 0.3

SPEC_STARTS = np.array([[0.0, 0.0, 0.0], [-1.4, 0.5, -0.3], [-1.3, -0.7, 0.4]])


def starts(n: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return SPEC_STARTS[None] + rng.uniform(-0.05, 0.05, (n, 3, 3))


def run_nonholo(ttc: str, x0: np.ndarray, steps: int) -> np.ndarray:
    out = nonholo.simulate_formation(nonholo.Formation(ttc), steps=steps, starts=x0, record="final")
    return out.pose[-1]


def run_numpy(ttc: str, x0: np.ndarray, steps: int) -> np.ndarray:
    return ref.simulate(x0, steps, ttc=ttc)["x"][-1]


def run_numba(ttc: str, x0: np.ndarray, steps: int) -> np.ndarray:
    return ref.simulate_numba(x0, steps, ttc=ttc)["x"][-1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1,000 formations, 100 steps, 3 repeats")
    ap.add_argument("--formations", type=int, default=10_000)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    n, steps, repeats = (1000, 100, 3) if args.quick else (args.formations, args.steps, args.repeats)
    x0 = starts(n)
    peers = {"nonholo": run_nonholo, "numpy": run_numpy}
    try:
        import numba  # noqa: F401

        peers["numba"] = run_numba
    except ImportError:
        print("numba not installed: skipping its column")
    print(f"{n} formations x 3 robots x {steps} steps, obstacle-free course")
    for ttc in ("pn", "npi"):
        if "numba" in peers:  # compile outside the timing
            run_numba(ttc, x0[:2], 2)
        rates: dict[str, list[float]] = {k: [] for k in peers}
        finals: dict[str, np.ndarray] = {}
        order = list(peers)
        rng = np.random.default_rng(0)
        for _ in range(repeats):
            rng.shuffle(order)
            for name in order:
                time.sleep(SETTLE)
                t0 = time.perf_counter()
                finals[name] = peers[name](ttc, x0, steps)
                rates[name].append(3 * n * steps / (time.perf_counter() - t0))
        print(f"\n{ttc.upper()}: robot-steps/s, median (p99 = slowest of {repeats})")
        med = {k: float(np.median(v)) for k, v in rates.items()}
        for name, v in rates.items():
            print(f"  {name:8s} median {med[name]:14,.0f}   p99 {float(np.percentile(v, 1)):14,.0f}")
        for name in peers:
            if name != "nonholo":
                target = " (target >= 10x)" if name == "numpy" else ""
                print(f"  nonholo / {name}: {med['nonholo'] / med[name]:.1f}x{target}")
        short = min(steps, 500)
        a = run_nonholo(ttc, x0[:200], short)
        b = run_numpy(ttc, x0[:200], short)
        print(
            f"  agreement with NumPy, 200 formations x {short} steps: max |Δpose| = {np.abs(a - b).max():.2e}"
        )
        full = np.abs(finals["nonholo"] - finals["numpy"]).max()
        print(f"  agreement at {steps} steps over all formations: max |Δpose| = {full:.2e}")


if __name__ == "__main__":
    main()
