"""Fuzzy inference per evaluation: nonholo vs scikit-fuzzy on the same rule base, same run.

The formation method's tracking controller (spec formation §7.2, Table 1: inputs d, α; outputs
v_c, ω_c; 15 rules; Mamdani min/min/max; centroid on 361 points of the output universe extended
by 0.4), read from ``FuzzyEngine("tracking")``'s own tables (``input_sets``, ``output_sets``,
``rules``) and built three ways:

- nonholo ``FuzzyEngine.infer`` on one row from Python (per call), and on a batch of rows
  (per row: the rows in parallel, the GIL released);
- scikit-fuzzy's control API (``ControlSystemSimulation``: the documented way; universes of 1001
  points for the inputs and the spec's 361-point extended output universe, centroid);
- scikit-fuzzy's functions, the inference written by hand the way a speed-minded user would
  (``interp_membership`` on precomputed membership arrays, ``np.fmin`` / ``np.fmax``,
  ``defuzz(..., "centroid")``): its fastest configuration.

Inputs: seeded uniform d ∈ [0, 1.2], α ∈ [−π, π], drawn afresh for every repeat (a controller
never sees the same input twice; with repeated inputs the control API's result cache, on by
default, answers from memory: ~0.2 ms per "evaluation" instead of the ~20 ms of an inference, and
the ratio would measure a dictionary lookup). Each implementation evaluates the same inputs,
interleaved per repeat; the script prints the median and p99 time per evaluation, the ratios
(target: ≥ 1000x the faster scikit-fuzzy variant, per evaluation), and the agreement (max |Δ|
against nonholo's exact centroid: the discretisations differ by ~1e-4; never asserts on time).

    python benches/bench_fuzzy.py [--quick] [--evals 300] [--repeats 7]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import nonholo

try:
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl
except ImportError as exc:  # pragma: no cover - bench-only dependency
    raise SystemExit(
        f"scikit-fuzzy is needed: {exc} (pip install scikit-fuzzy, or the `bench` extra)"
    ) from exc

TARGET = 1000.0
INPUT_POINTS = 1001


def mf(universe: np.ndarray, kind: str, corners: tuple[float, ...]) -> np.ndarray:
    a, b, c, d = corners
    return fuzz.trimf(universe, [a, b, d]) if kind == "tri" else fuzz.trapmf(universe, [a, b, c, d])


def universes(engine: nonholo.FuzzyEngine, extend: float = 0.4) -> tuple[list[np.ndarray], list[np.ndarray]]:
    ins = [np.linspace(lo, hi, INPUT_POINTS) for lo, hi in engine.input_universes]
    outs = [np.linspace(lo - extend, hi + extend, 361) for lo, hi in engine.output_universes]
    return ins, outs


def skfuzzy_functions(engine: nonholo.FuzzyEngine):
    """The inference by hand with scikit-fuzzy's primitives, membership arrays precomputed."""
    ins, outs = universes(engine)
    in_mf = [[mf(u, k, c) for k, c in sets] for u, sets in zip(ins, engine.input_sets)]
    out_mf = [[mf(u, k, c) for k, c in sets] for u, sets in zip(outs, engine.output_sets)]
    rules = engine.rules
    bounds = engine.input_universes

    def infer(x: np.ndarray) -> np.ndarray:
        mus = [
            [fuzz.interp_membership(u, m, min(max(v, lo), hi)) for m in sets]
            for v, u, sets, (lo, hi) in zip(x, ins, in_mf, bounds)
        ]
        result = np.zeros(len(outs))
        for o, (u, sets) in enumerate(zip(outs, out_mf)):
            agg = np.zeros_like(u)
            for when, then in rules:
                w = min(mus[i][s] for i, s in enumerate(when) if s is not None)
                if w > 0 and then[o] is not None:
                    agg = np.fmax(agg, np.fmin(w, sets[then[o]]))
            lo, hi = engine.output_universes[o]
            result[o] = 0.0 if agg.sum() == 0 else min(max(fuzz.defuzz(u, agg, "centroid"), lo), hi)
        return result

    return infer


def skfuzzy_control(engine: nonholo.FuzzyEngine):
    """scikit-fuzzy's control API on the same sets and rules."""
    ins, outs = universes(engine)
    ants = [ctrl.Antecedent(u, f"in{i}") for i, u in enumerate(ins)]
    cons = [ctrl.Consequent(u, f"out{o}", defuzzify_method="centroid") for o, u in enumerate(outs)]
    for var, sets in zip(ants + cons, engine.input_sets + engine.output_sets):
        for j, (k, c) in enumerate(sets):
            var[f"s{j}"] = mf(var.universe, k, c)
    rules = []
    for when, then in engine.rules:
        terms = [ants[i][f"s{s}"] for i, s in enumerate(when) if s is not None]
        antecedent = terms[0]
        for t in terms[1:]:
            antecedent = antecedent & t
        rules.append(ctrl.Rule(antecedent, [cons[o][f"s{s}"] for o, s in enumerate(then) if s is not None]))
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))
    bounds = engine.input_universes

    def infer(x: np.ndarray) -> np.ndarray:
        for i, (v, (lo, hi)) in enumerate(zip(x, bounds)):
            sim.input[f"in{i}"] = min(max(v, lo), hi)
        sim.compute()
        return np.array([sim.output.get(f"out{o}", 0.0) for o in range(len(outs))])

    return infer


def per_eval(fn, xs: np.ndarray) -> tuple[float, np.ndarray]:
    t0 = time.perf_counter()
    out = np.array([fn(x) for x in xs])
    return (time.perf_counter() - t0) / len(xs), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--evals", type=int, default=None, help="evaluations per repeat and peer (default 300)")
    ap.add_argument("--repeats", type=int, default=None, help="repeats (default 7)")
    ap.add_argument("--batch", type=int, default=200_000, help="rows of the batch call")
    ap.add_argument("--quick", action="store_true", help="CI-sized run")
    args = ap.parse_args()
    evals = args.evals or (60 if args.quick else 300)
    repeats = args.repeats or (3 if args.quick else 7)
    rng = np.random.default_rng(0)

    def draw(n: int) -> np.ndarray:
        return np.column_stack([rng.uniform(0.0, 1.2, n), rng.uniform(-np.pi, np.pi, n)])

    xs = draw(evals)

    engine = nonholo.FuzzyEngine("tracking")
    exact = nonholo.FuzzyEngine("tracking", defuzz="exact")
    peers = {
        "nonholo infer (one row per call)": engine.infer,
        "scikit-fuzzy functions": skfuzzy_functions(engine),
        "scikit-fuzzy control API": skfuzzy_control(engine),
    }
    times: dict[str, list[float]] = {name: [] for name in peers}
    times["nonholo infer (batch, per row)"] = []
    results: dict[str, np.ndarray] = {}
    for fn in peers.values():  # untimed warm-up
        fn(draw(1)[0])
    engine.infer(draw(1000))
    for _ in range(repeats):
        # Fresh inputs per repeat, the same for every implementation; the last repeat's are kept
        # for the agreement check.
        xs, big = draw(evals), draw(args.batch)
        for name, fn in peers.items():
            t, results[name] = per_eval(fn, xs)
            times[name].append(t)
        t0 = time.perf_counter()
        engine.infer(big)
        times["nonholo infer (batch, per row)"].append((time.perf_counter() - t0) / len(big))

    print(
        f"fuzzy TTC (15 rules, 361-point centroid): {evals} evaluations x {repeats} repeats, "
        f"batch {args.batch} rows"
    )
    print(f"  {'implementation':<34} {'median us':>11} {'p99 us':>10}")
    med = {}
    for name, ts in times.items():
        med[name] = float(np.median(ts))
        print(f"  {name:<34} {med[name] * 1e6:11.3f} {float(np.percentile(ts, 99)) * 1e6:10.3f}")
    best_peer = min(("scikit-fuzzy functions", "scikit-fuzzy control API"), key=med.__getitem__)
    for ours in ("nonholo infer (one row per call)", "nonholo infer (batch, per row)"):
        r = med[best_peer] / med[ours]
        verdict = "met" if r >= TARGET else "NOT met"
        print(f"  ratio {ours} / {best_peer}: {r:9.0f}x   (target >= {TARGET:.0f}x: {verdict})")
    ref = exact.infer(xs)
    print("agreement (max |output - nonholo exact centroid| over the inputs):")
    for name, out in results.items():
        print(f"  {name:<34} {np.max(np.abs(out - ref)):.2e}")


if __name__ == "__main__":
    main()
