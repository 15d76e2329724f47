"""The formation method's fuzzy controllers (spec formation §7.2, §8, §9, §18 item 5).

``FuzzyEngine`` against (a) a Mamdani engine written here in NumPy from the spec's tables — the
same discretisation, so the outputs agree to 1e-9 — and (b) scikit-fuzzy (a test-only
dependency) on its own universes with its own centroid, which integrates the piecewise-linear
interpolant of the sampled aggregate: the two differ by the discretisation error only, which this
file bounds (``SKFUZZY_BOUND``) and checks against the exact centroid (``defuzz="exact"``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import skfuzzy as fuzz

import nonholo
from nonholo import FuzzyEngine

PI = math.pi


def tri(a: float, b: float, c: float) -> tuple[float, float, float, float]:
    return (a, b, b, c)


def trap(a: float, b: float, c: float, d: float) -> tuple[float, float, float, float]:
    return (a, b, c, d)


AVOID_OUT = [
    tri(-1.4, -1.0, -0.6),
    tri(-0.8, -0.4, 0.0),
    tri(-0.3, 0.0, 0.3),
    tri(0.0, 0.4, 0.8),
    tri(0.6, 1.0, 1.4),
]
DESNO, MALO_DESNO, NULA, MALO_LEVO, LEVO = range(5)

# The spec's tables, written out again here (independently of the Rust constants):
# (inputs as (lo, hi, clamp, sets), outputs as (lo, hi, sets), rules as (antecedent, consequent)).
TABLES = {
    "tracking": (
        [
            (0.0, 1.0, True, [trap(0, 0, 0.03, 0.10), tri(0.03, 0.10, 0.30), trap(0.10, 0.30, 1, 1)]),
            (
                -PI,
                PI,
                True,
                [
                    trap(-PI, -PI, -2.0, -1.2),
                    tri(-2.0, -0.9, 0),
                    tri(-0.5, 0, 0.5),
                    tri(0, 0.9, 2.0),
                    trap(1.2, 2.0, PI, PI),
                ],
            ),
        ],
        [
            (0.0, 1.0, [tri(-0.4, 0, 0.4), tri(0.1, 0.5, 0.9), tri(0.6, 1, 1.4)]),
            (
                -1.0,
                1.0,
                [
                    tri(-1.4, -1, -0.6),
                    tri(-0.9, -0.5, -0.1),
                    tri(-0.4, 0, 0.4),
                    tri(0.1, 0.5, 0.9),
                    tri(0.6, 1, 1.4),
                ],
            ),
        ],
        # Table 1: rows Blizu, Srednje, Daleko; columns NzD, NpD, Np, NpL, NzL; (speed, turn).
        [
            ((d, a), out)
            for d, row in enumerate(
                [
                    [(0, 2), (0, 1), (0, 2), (0, 3), (0, 2)],
                    [(0, 0), (1, 1), (2, 2), (1, 3), (0, 4)],
                    [(0, 0), (1, 0), (2, 2), (1, 4), (0, 4)],
                ]
            )
            for a, out in enumerate(row)
        ],
    ),
    "obstacle_avoiding": (
        [
            (0.0, 1.0, True, [trap(0, 0, 0.1, 0.4), trap(0.1, 0.4, 1, 1)]),
            (
                -2.0,
                2.0,
                False,
                [
                    tri(-2.0, -1.6, -1.2),
                    trap(-1.6, -1.2, -0.05, 0.05),
                    trap(-0.05, 0.05, 1.2, 1.6),
                    tri(1.2, 1.6, 2.0),
                ],
            ),
        ],
        [(-1.0, 1.0, AVOID_OUT)],
        [
            ((d, t), (out,))
            for d, row in enumerate(
                [[MALO_LEVO, LEVO, DESNO, MALO_DESNO], [NULA, MALO_LEVO, MALO_DESNO, NULA]]
            )
            for t, out in enumerate(row)
        ],
    ),
    "vehicle_avoiding": (
        [
            (0.0, 1.0, True, [trap(0, 0, 0.1, 0.4), trap(0.1, 0.4, 1, 1)]),
            (-1.5, 1.5, True, [trap(-1.5, -1.5, -0.1, 0), tri(-0.1, 0.2, 0.5), trap(0.2, 0.5, 1.5, 1.5)]),
            (
                -PI,
                PI,
                True,
                [
                    trap(-PI, -PI, -2.0, -1.4),
                    trap(-2.0, -1.4, -0.05, 0.05),
                    trap(-0.05, 0.05, 1.4, 2.0),
                    trap(1.4, 2.0, PI, PI),
                ],
            ),
        ],
        [(-1.0, 1.0, AVOID_OUT)],
        # Table 3: rows (d, v_ap) = (Blizu|Daleko) x (Velika, Srednja, Negativna); columns θ.
        [
            ((d, v, t), (out,))
            for (d, v), row in zip(
                [(0, 2), (0, 1), (0, 0), (1, 2), (1, 1), (1, 0)],
                [
                    [NULA, LEVO, DESNO, NULA],
                    [NULA, LEVO, DESNO, NULA],
                    [NULA, MALO_LEVO, MALO_DESNO, NULA],
                    [NULA, MALO_LEVO, MALO_DESNO, NULA],
                    [NULA, MALO_LEVO, MALO_DESNO, NULA],
                    [NULA, NULA, NULA, NULA],
                ],
            )
            for t, out in enumerate(row)
        ],
    ),
}
EXTEND, POINTS = 0.4, 361


def membership(x: np.ndarray | float, abcd: tuple[float, float, float, float]) -> np.ndarray:
    """Trapezoid / triangle membership, vectorised (0 outside [a, d], shoulders allowed)."""
    a, b, c, d = abcd
    x = np.atleast_1d(np.asarray(x, dtype=float))
    m = np.zeros_like(x)
    rise = (x >= a) & (x < b)
    m[rise] = (x[rise] - a) / (b - a)
    m[(x >= b) & (x <= c)] = 1.0
    fall = (x > c) & (x <= d)
    m[fall] = (d - x[fall]) / (d - c)
    return m


def clip_levels(table: str, x: np.ndarray) -> list[np.ndarray]:
    """Per output, the clip level of each set (rules min-AND, max over rules)."""
    inputs, outputs, rules = TABLES[table]
    mus = []
    for value, (lo, hi, clamp, sets) in zip(x, inputs):
        v = min(max(value, lo), hi) if clamp else value
        mus.append([float(membership(v, s)[0]) for s in sets])
    levels = [np.zeros(len(sets)) for _, _, sets in outputs]
    for when, then in rules:
        w = min(mus[i][s] for i, s in enumerate(when))
        for o, s in enumerate(then):
            levels[o][s] = max(levels[o][s], w)
    return levels


def numpy_engine(table: str, x: np.ndarray) -> np.ndarray:
    """The spec's Mamdani engine: centroid on 361 uniform points of [lo − 0.4, hi + 0.4]."""
    _, outputs, _ = TABLES[table]
    out = []
    for (lo, hi, sets), levels in zip(outputs, clip_levels(table, x)):
        y = np.linspace(lo - EXTEND, hi + EXTEND, POINTS)
        agg = np.zeros_like(y)
        for s, h in zip(sets, levels):
            if h > 0:
                agg = np.maximum(agg, np.minimum(h, membership(y, s)))
        total = agg.sum()
        out.append(0.0 if total == 0 else float(np.clip((y * agg).sum() / total, lo, hi)))
    return np.array(out)


def skfuzzy_engine(table: str, x: np.ndarray, n_out: int = 1401, n_in: int = 2001) -> np.ndarray:
    """The same rules through scikit-fuzzy: sampled input and output universes of its own,
    ``interp_membership``, ``np.fmin`` clipping, ``np.fmax`` aggregation, ``defuzz(centroid)``."""
    inputs, outputs, rules = TABLES[table]
    mus = []
    for value, (lo, hi, clamp, sets) in zip(x, inputs):
        v = min(max(value, lo), hi) if clamp else value
        grid = np.linspace(lo, hi, n_in)
        mf = [fuzz.trapmf(grid, list(s)) for s in sets]
        mus.append([float(fuzz.interp_membership(grid, m, v)) if lo <= v <= hi else 0.0 for m in mf])
    result = []
    for o, (lo, hi, sets) in enumerate(outputs):
        y = np.linspace(lo - EXTEND, hi + EXTEND, n_out)
        agg = np.zeros_like(y)
        for when, then in rules:
            w = min(mus[i][s] for i, s in enumerate(when))
            if w > 0:
                agg = np.fmax(agg, np.fmin(w, fuzz.trapmf(y, list(sets[then[o]]))))
        result.append(0.0 if agg.sum() == 0 else float(np.clip(fuzz.defuzz(y, agg, "centroid"), lo, hi)))
    return np.array(result)


def input_grid(table: str, n: int) -> np.ndarray:
    """A grid over each input's universe and a little beyond (clamping and unclamped inputs)."""
    inputs = TABLES[table][0]
    axes = [np.linspace(lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo), n) for lo, hi, _, _ in inputs]
    return np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)


@pytest.mark.parametrize("table", list(TABLES))
def test_engine_equals_a_numpy_mamdani_engine_to_1e9(table: str) -> None:
    engine = FuzzyEngine(table)
    x = input_grid(table, 41 if len(TABLES[table][0]) == 2 else 15)
    got = engine.infer(x)
    want = np.array([numpy_engine(table, row) for row in x])
    assert got.shape == want.shape == (len(x), engine.n_outputs)
    assert np.max(np.abs(got - want)) <= 1e-9
    # The grid reaches the outputs' extremes and, for the unclamped OAC bearing beyond ±2 rad,
    # the no-rule-fires branch (exactly 0).
    assert np.max(np.abs(got)) > 0.95
    if table == "obstacle_avoiding":
        assert np.any(np.abs(x[:, 1]) > 2.0) and np.all(got[np.abs(x[:, 1]) > 2.0] == 0.0)
    # Single rows give the batch's rows.
    for row, y in zip(x[::97], got[::97]):
        assert np.array_equal(engine.infer(row), y)


# scikit-fuzzy samples the aggregate on 1401 points (step h = 0.002 on [-1.4, 1.4]) and
# integrates their linear interpolant; the spec's grid sums 361 samples (h = 0.0078), the
# trapezoid rule for an aggregate that vanishes at both ends. Both are exact on every linear
# piece and err only at the aggregate's kinks between samples, each by at most h²/8 x the slope
# jump (≤ 2.5 per unit for these sets) in area, against an area ≥ 0.01 whenever a rule fires
# with strength ≥ 0.05: a centroid error of order 1e-4 for the spec grid, 1e-5 for
# scikit-fuzzy's. Measured over the grids below: spec grid vs scikit-fuzzy ≤ 5.3e-5, exact vs
# scikit-fuzzy ≤ 5.5e-6. Bounds with margin:
SKFUZZY_BOUND = 1e-3
EXACT_BOUND = 5e-5


@pytest.mark.parametrize("table", list(TABLES))
def test_engine_agrees_with_scikit_fuzzy_within_the_discretisation_error(table: str) -> None:
    grid_engine, exact = FuzzyEngine(table), FuzzyEngine(table, defuzz="exact")
    x = input_grid(table, 17 if len(TABLES[table][0]) == 2 else 7)
    theirs = np.array([skfuzzy_engine(table, row) for row in x])
    ours, ours_exact = grid_engine.infer(x), exact.infer(x)
    gap_exact = np.max(np.abs(ours_exact - theirs))
    gap_grid = np.max(np.abs(ours - theirs))
    assert gap_exact <= EXACT_BOUND, f"exact centroid vs scikit-fuzzy: {gap_exact:.2e}"
    assert gap_grid <= SKFUZZY_BOUND, f"spec grid vs scikit-fuzzy: {gap_grid:.2e}"
    assert gap_grid > 0.0, "different discretisations should not agree bit for bit"


def test_spec_reference_values() -> None:
    ttc = FuzzyEngine("tracking")
    for x, want in [
        ((0.0, 0.0), (0.0, 0.0)),
        ((0.10, 0.0), (1.0, 0.0)),
        ((0.5, 0.3), (0.77, 0.465)),
        ((0.5, -0.3), (0.77, -0.465)),
        ((0.5, 1.0), (0.5, 1.0)),
        ((0.5, 2.5), (0.0, 1.0)),
        ((0.2, -2.0), (0.0, -1.0)),
    ]:
        assert np.allclose(ttc.infer(x), want, atol=0.02), x
    oac = FuzzyEngine("obstacle_avoiding")
    for x, want in [
        ((0.05, -0.5), 1.0),
        ((0.05, 0.5), -1.0),
        ((0.25, -0.5), 0.70),
        ((0.05, -1.6), 0.40),
        ((0.6, -0.5), 0.40),
    ]:
        assert abs(oac.infer(x)[0] - want) <= 0.02, x
    assert abs(oac.infer((0.05, 0.0))[0]) < 1e-12  # the dead-ahead tie (a symmetric aggregate)
    assert oac.infer((0.05, 2.5))[0] == 0.0  # behind
    vac = FuzzyEngine("vehicle_avoiding")
    for x, want in [
        ((0.05, 0.6, -0.5), 1.0),
        ((0.05, -0.5, -0.5), 0.40),
        ((0.5, 0.6, -0.5), 0.40),
        ((0.05, 0.6, 3.0), 0.0),
        ((0.25, 0.35, -1.0), 0.70),
    ]:
        assert abs(vac.infer(x)[0] - want) <= 0.02, x


def test_engine_metadata_and_errors() -> None:
    e = FuzzyEngine("vehicle_avoiding", defuzz="exact")
    assert (e.table, e.n_inputs, e.n_outputs) == ("vehicle_avoiding", 3, 1)
    assert e.input_universes == [(0.0, 1.0), (-1.5, 1.5), (-PI, PI)] and e.output_universes == [(-1.0, 1.0)]
    assert "vehicle_avoiding" in repr(e)
    # The tables as data: the engine's own sets and rules are the spec's, as written out here.
    for table, (inputs, outputs, rules) in TABLES.items():
        f = FuzzyEngine(table)
        assert [[corners for _, corners in v] for v in f.input_sets] == [
            [tuple(s) for s in v[3]] for v in inputs
        ]
        assert [[corners for _, corners in v] for v in f.output_sets] == [
            [tuple(s) for s in v[2]] for v in outputs
        ]
        assert f.input_clamped == [v[2] for v in inputs]
        assert [(tuple(w), tuple(t)) for w, t in f.rules] == [(tuple(w), tuple(t)) for w, t in rules]
    with pytest.raises(nonholo.ParameterError, match="table"):
        FuzzyEngine("steering")
    with pytest.raises(nonholo.ParameterError, match="defuzz"):
        FuzzyEngine(defuzz="bisector")
    for points in (1, -5, 10**9):
        with pytest.raises(nonholo.ParameterError, match="points"):
            FuzzyEngine(points=points)
    with pytest.raises(nonholo.ParameterError, match="extend"):
        FuzzyEngine(extend=-0.1)
    with pytest.raises(nonholo.ShapeError, match="x"):
        FuzzyEngine().infer(np.zeros((4, 3)))
    with pytest.raises(nonholo.ParameterError, match="x"):
        FuzzyEngine().infer([0.1, float("nan")])
