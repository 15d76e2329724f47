"""Property tests (issue 13) of the references: any parameter and sample time gives a typed error
or finite ``(pos, vel, acc)`` samples; sampling never mutates ``t``."""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _properties import REFUSED, check_call, check_dtype_rule, converted_arrays, edge_floats, float_arrays
from nonholo import Circle, Diamond, Lemniscate, NonholoError, Spiral, Waypoints

MAKERS: dict[str, Callable[[float, float, float], Any]] = {
    "circle": lambda a, b, c: Circle(a, b, center=(c, 0.0), phase=c),
    "diamond": lambda a, b, c: Diamond(a, b, center=(0.0, c)),
    "diamond_cs": lambda a, b, c: Diamond(a, b, center=(c, c), timing="constant_speed"),
    "spiral": lambda a, b, c: Spiral(a, b, c),
    "lemniscate": lambda a, b, c: Lemniscate(a, b, center=(c, 0.0)),
    "waypoints": lambda a, b, c: Waypoints(
        [[0.0, 0.0], [a, b], [c, 1.0]], [0.0, abs(b) or 1.0, 2 * abs(b) + 1.0]
    ),
    "waypoints_linear": lambda a, b, c: Waypoints([[0.0, 0.0], [a, c]], [0.0, abs(b) or 1.0], smooth=False),
}
# Sample times within the world bound (|t| <= 1e9); beyond it, the test below.
TIMES = st.one_of(
    st.floats(-1e9, 1e9), st.sampled_from([0.0, 1e-300, 1e9, -1e9, 5e8, float("nan"), float("inf")])
)


@settings(deadline=None)
@given(
    kind=st.sampled_from(sorted(MAKERS)), a=edge_floats(), b=edge_floats(), c=edge_floats(), data=st.data()
)
def test_references_are_typed_or_sample_finite(
    kind: str, a: float, b: float, c: float, data: st.DataObject
) -> None:
    try:
        ref = MAKERS[kind](a, b, c)
    except NonholoError:
        return
    assert type(ref).from_dict(ref.to_dict()) == ref
    t = data.draw(float_arrays((3,), TIMES, bad_shapes=True))
    out = check_call(ref.sample, t)
    if out is not REFUSED:
        pos, vel, acc = out
        assert pos.shape == vel.shape == acc.shape == (*t.shape, 2)
    tf = data.draw(TIMES)
    check_call(ref.sample, tf)


@settings(deadline=None)
@given(kind=st.sampled_from(sorted(MAKERS)), arr=converted_arrays((4,)))
def test_sample_times_follow_the_dtype_rule(kind: str, arr: np.ndarray) -> None:
    ref = MAKERS[kind](1.0, 0.5, 0.25)
    check_dtype_rule(ref.sample, arr)


@settings(deadline=None)
@given(
    n=st.sampled_from([0, 1, 2, 3, 64, 65, 200]),
    spacing=st.sampled_from([1e-300, 1e-12, 1e-9, 1e-3, 1.0, 1e8, 0.0, -1.0]),
    scale=st.sampled_from([0.0, 1.0, 1e9, 1e300]),
    smooth=st.booleans(),
)
def test_waypoint_counts_spacings_and_scales(n: int, spacing: float, scale: float, smooth: bool) -> None:
    pts = np.column_stack([np.cos(np.arange(n)), np.sin(np.arange(n))]) * scale
    times = np.arange(n, dtype=float) * spacing
    pts0, times0 = pts.copy(), times.copy()
    try:
        ref = Waypoints(pts, times, smooth=smooth)
    except NonholoError:
        return
    finally:
        assert np.array_equal(pts, pts0) and np.array_equal(times, times0)
    assert 2 <= n <= 64 and spacing > 0
    check_call(ref.sample, np.linspace(times[0], times[-1], 7))


_BEYOND_THE_BOUND = {
    "circle": lambda: Circle(1.0, 2.0).sample(1e308),
    "circle_fast": lambda: Circle(1.0, 1e9).sample(1e300),
    "lemniscate": lambda: Lemniscate(1.0, 1e8).sample(1e300),
    "spiral": lambda: Spiral(1.0, 1e9, 0.5).sample(1e300),
    "diamond": lambda: Diamond(1.0, 1e9).sample(1e300),
}


@pytest.mark.parametrize("case", sorted(_BEYOND_THE_BOUND))
def test_sample_times_beyond_the_world_bound_are_refused_or_finite(case: str) -> None:
    check_call(_BEYOND_THE_BOUND[case])
