"""Property tests (issue 13) of formations (``Formation``, ``simulate_formation``) and the fuzzy
engines: any setting, start, size and input gives a typed error or finite poses and outputs
(metrics may hold the documented sentinels: ``inf`` clearance without obstacles, ``NaN`` settled
statistics before the settle time), never a mutated input; sizes are bounded before allocating."""

from __future__ import annotations

from typing import Any

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import nonholo
from _properties import (
    REFUSED,
    check_call,
    check_dtype_rule,
    converted_arrays,
    edge_floats,
    edge_sizes,
    float_arrays,
    refused,
)
from nonholo import Formation, FuzzyEngine, NonholoError

# Documented sentinels of a formation result (docs/scenarios.md "non-finite values"; the convoy
# windows' NaN = never, `simulate_formation`'s docstring).
SENTINELS = (
    "windows",
    "metrics",
    "obstacle_clearance",
    "robot_clearance",
    "min_obstacle_clearance",
    "min_robot_clearance",
)
FIELDS = st.sampled_from(
    ["followers", "starts", "plan", "dt", "filter_tau", "wheel_radius", "half_width", "obstacles"]
)


def _value(draw: st.DrawFn, key: str) -> Any:
    f = edge_floats(-2.0, 2.0)
    if key == "followers":
        return [[draw(f), draw(f)] for _ in range(draw(st.sampled_from([0, 1, 2, 64])))]
    if key == "starts":
        return [[draw(f), draw(f), draw(f)] for _ in range(draw(st.integers(0, 4)))]
    if key == "plan":
        return {"start": [draw(f), draw(f), draw(f)], "speed": draw(f), "segments": [[draw(f), draw(f)]]}
    if key == "obstacles":
        return [
            {
                "shape": {"kind": "circle", "radius": draw(f)},
                "motion": {"kind": "static", "position": [draw(f), draw(f)]},
            }
        ]
    return draw(f)


@st.composite
def formations(draw: st.DrawFn) -> dict[str, Any]:
    kw: dict[str, Any] = {}
    if draw(st.booleans()):
        kw["ttc"] = draw(st.sampled_from(["npi", "flc", "pp", "dp", "pn", "xx"]))
    for key in draw(st.lists(FIELDS, max_size=2, unique=True)):
        kw[key] = _value(draw, key)
    if draw(st.integers(0, 5)) == 0:
        kw = {"spherical": {}}
    return kw


@settings(deadline=None)
@given(
    kw=formations(),
    steps=edge_sizes(-1, 6),
    record=st.sampled_from(["full", "final", "none"]),
    starts=st.one_of(st.none(), float_arrays((3, 3), edge_floats(-2.0, 2.0))),
)
def test_simulate_formation_is_typed_or_finite(
    kw: dict[str, Any], steps: int, record: str, starts: Any
) -> None:
    assume(-(2**63) <= steps < 2**63)  # beyond int64: the test below
    try:
        f = Formation(**kw)
    except NonholoError:
        return
    assert Formation.from_dict(f.to_dict()) == f
    if starts is not None and starts.shape[-2:] != (f.n_robots, 3):
        starts = starts[..., :0, :] if starts.ndim >= 2 else starts
    out = check_call(nonholo._native.simulate_formation, f, steps, starts, record, allow=SENTINELS)
    if out is REFUSED:
        return
    assert 1 <= steps <= 20, "a huge step count ran"
    assert out["pose"].shape[-2:] == (f.n_robots, 3)


def test_simulate_formation_refuses_int64_overflow_with_a_parameter_error() -> None:
    assert refused(nonholo.simulate_formation, Formation(), steps=2**63)


@settings(deadline=None)
@given(
    items=st.dictionaries(
        st.text(max_size=8), st.one_of(st.none(), st.integers(), st.floats(), st.text(max_size=4)), max_size=3
    )
)
def test_formation_from_dict_of_junk_is_typed(items: dict[str, Any]) -> None:
    check_call(Formation.from_dict, items, check_finite=False)


# ---- fuzzy engines ----

TABLES = ["tracking", "obstacle_avoiding", "vehicle_avoiding"]


@settings(deadline=None)
@given(
    table=st.sampled_from(TABLES),
    defuzz=st.sampled_from(["grid", "exact", "mean"]),
    points=edge_sizes(-1, 400),
    extend=edge_floats(0.0, 1.0),
    data=st.data(),
)
def test_fuzzy_engines_are_typed_or_finite(
    table: str, defuzz: str, points: int, extend: float, data: st.DataObject
) -> None:
    assume(-(2**63) <= points < 2**63)  # beyond int64: the test below
    try:
        eng = FuzzyEngine(table, defuzz, points, extend)
    except NonholoError:
        return
    assert defuzz == "exact" or 2 <= points <= 100001
    x = data.draw(float_arrays((eng.n_inputs,)))
    out = check_call(eng.infer, x)
    if out is not REFUSED:
        assert out.shape == (*x.shape[:-1], eng.n_outputs)
        for j, (lo, hi) in enumerate(eng.output_universes):
            span = (hi - lo) * (1 + extend)
            assert np.all(out[..., j] >= lo - span) and np.all(out[..., j] <= hi + span)


@settings(deadline=None)
@given(table=st.sampled_from(TABLES), data=st.data())
def test_fuzzy_inputs_follow_the_dtype_rule(table: str, data: st.DataObject) -> None:
    eng = FuzzyEngine(table)
    check_dtype_rule(eng.infer, data.draw(converted_arrays((2, eng.n_inputs))))


def test_fuzzy_points_beyond_int64_are_a_parameter_error() -> None:
    assert refused(FuzzyEngine, "tracking", points=2**63)
