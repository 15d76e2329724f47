"""References: sampling shapes, analytic derivatives, parameters and validation."""

from __future__ import annotations

import pickle
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import nonholo
from conftest import raises_exactly
from nonholo import Circle, Diamond, Lemniscate, ParameterError, ShapeError, Spiral, Waypoints


def test_scalar_sample_gives_three_2_vectors(reference: Any) -> None:
    out = reference.sample(0.7)
    assert isinstance(out, tuple) and len(out) == 3
    for a in out:
        assert a.shape == (2,) and a.dtype == np.float64
    # int and numpy scalars and 0-d arrays are scalars too
    for t in (1, np.float64(0.7), np.array(0.7)):
        for a in reference.sample(t):
            assert a.shape == (2,)
    assert all(np.array_equal(a, b) for a, b in zip(reference.sample(np.array(0.7)), out))


def test_array_sample_gives_three_t_by_2_arrays(reference: Any) -> None:
    t = np.linspace(0.0, 5.0, 11)
    pos, vel, acc = reference.sample(t)
    for a in (pos, vel, acc):
        assert a.shape == (11, 2) and a.dtype == np.float64 and a.flags.c_contiguous
    for k, tk in enumerate(t):
        p, v, a = reference.sample(float(tk))
        assert np.array_equal(pos[k], p) and np.array_equal(vel[k], v) and np.array_equal(acc[k], a)
    assert reference.sample(np.zeros(0))[0].shape == (0, 2)
    assert reference.sample([0.0, 1.0])[0].shape == (2, 2)


def _smooth_times(reference: Any) -> np.ndarray:
    """Times away from the kinks of piecewise references."""
    if isinstance(reference, Diamond):
        q = reference.period / 4
        return np.array([0.3, 0.6, 1.1]) * q + q * np.array([0, 1, 2])
    if isinstance(reference, Waypoints):
        ts = reference.times
        return (ts[:-1] + ts[1:]) / 2
    return np.linspace(-3.0, 7.0, 13)


def test_velocity_and_acceleration_match_finite_differences(reference: Any) -> None:
    h = 1e-5
    t = _smooth_times(reference)
    _, v0, a0 = reference.sample(t)
    pm, vm, _ = reference.sample(t - h)
    pp, vp, _ = reference.sample(t + h)
    np.testing.assert_allclose((pp - pm) / (2 * h), v0, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose((vp - vm) / (2 * h), a0, rtol=1e-6, atol=1e-6)


def test_circle_values_and_properties() -> None:
    c = Circle(1.5, -0.3, center=(1.0, 2.0), phase=np.pi / 2)
    assert (c.radius, c.omega, c.center, c.phase) == (1.5, -0.3, (1.0, 2.0), np.pi / 2)
    p, v, a = c.sample(0.0)
    np.testing.assert_allclose(p, [1.0, 3.5], atol=1e-12)
    assert np.linalg.norm(v) == pytest.approx(0.45)
    np.testing.assert_allclose(a, [-0.0, -1.5 * 0.09], atol=1e-12)
    t = np.linspace(0, 30, 50)
    pos = c.sample(t)[0]
    np.testing.assert_allclose(np.linalg.norm(pos - [1.0, 2.0], axis=1), 1.5)
    assert Circle(2.0, 0.5).center == (0.0, 0.0)
    assert Circle(2.0, 0.5, center=np.array([1.0, 1.0])).center == (1.0, 1.0)


def test_diamond_is_on_its_square() -> None:
    for timing in ("smooth", "constant_speed"):
        d = Diamond(3.0, 0.4, center=(1.0, -1.0), timing=timing)
        assert d.timing == timing and d.a == 3.0 and d.omega == 0.4 and d.center == (1.0, -1.0)
        assert d.period == pytest.approx(2 * np.pi / 0.4)
        pos = d.sample(np.linspace(0, 40, 301))[0]
        np.testing.assert_allclose(np.abs(pos[:, 0] - 1.0) + np.abs(pos[:, 1] + 1.0), 3.0, atol=1e-12)
    assert Diamond(1.0, 1.0).timing == "smooth"


def test_spiral_radius_grows() -> None:
    s = Spiral(1.0, 0.15, 2 * np.pi / 30, center=(0.5, 0.0))
    assert (s.r0, s.c, s.center) == (1.0, 0.15, (0.5, 0.0))
    t = np.linspace(0, 20, 21)
    r = np.linalg.norm(s.sample(t)[0] - [0.5, 0.0], axis=1)
    np.testing.assert_allclose(r, 1.0 + 0.15 * t)


def test_lemniscate_shape() -> None:
    lem = Lemniscate(2.0, 0.5, center=(1.0, 0.0))
    assert lem.period == pytest.approx(4 * np.pi)
    p, v, _ = lem.sample(0.0)
    np.testing.assert_allclose(p, [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(v, [1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(lem.sample(lem.period / 4)[0], [3.0, 0.0], atol=1e-12)


def test_waypoints_pass_through_points_and_rest_outside() -> None:
    pts = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    ts = np.array([0.0, 1.0, 2.0])
    for smooth in (False, True):
        w = Waypoints(pts, ts, smooth=smooth)
        assert len(w) == 3 and w.smooth is smooth
        np.testing.assert_array_equal(w.points, pts)
        np.testing.assert_array_equal(w.times, ts)
        np.testing.assert_allclose(w.sample(ts)[0], pts, atol=1e-12)
        p, v, a = w.sample(5.0)
        np.testing.assert_array_equal(p, [2.0, 0.0])
        assert not v.any() and not a.any()
    assert Waypoints(pts, ts, smooth=True).sample(0.5)[0][1] == pytest.approx(0.6875)


@pytest.mark.parametrize(
    "make",
    [
        lambda: Circle(2.0, 0.5, (1.0, 2.0), 0.25),
        lambda: Diamond(1.0, -2.0, timing="constant_speed"),
        lambda: Spiral(1.0, 0.1, 0.2),
        lambda: Lemniscate(2.0, 0.3, (0.0, 1.0)),
        lambda: Waypoints([[0.0, 0.0], [1.0, 1.0]], [0.0, 2.0], smooth=True),
    ],
)
def test_repr_and_pickle(make: Any) -> None:
    r = make()
    assert pickle.loads(pickle.dumps(r)) == r
    ns = {c: getattr(nonholo, c) for c in ("Circle", "Diamond", "Spiral", "Lemniscate", "Waypoints")}
    assert eval(repr(r), ns) == r
    assert type(r).__doc__


# ---- validation ----


@pytest.mark.parametrize("t", [np.nan, np.inf, -np.inf])
def test_non_finite_time(reference: Any, t: float) -> None:
    with raises_exactly(ParameterError, "`t`"):
        reference.sample(t)
    with raises_exactly(ParameterError, "`t[1]`"):
        reference.sample(np.array([0.0, t]))


def test_bad_time_shapes_and_dtypes(reference: Any) -> None:
    with raises_exactly(ShapeError, "`t`", "(2, 2)"):
        reference.sample(np.zeros((2, 2)))
    with raises_exactly(ShapeError, "`t`", "complex64"):
        reference.sample(np.zeros(3, dtype=np.complex64))
    with raises_exactly(ShapeError, "`t`", "bool"):
        reference.sample(np.zeros(3, dtype=bool))
    with raises_exactly(ShapeError, "`t`", "str"):
        reference.sample("now")


@pytest.mark.parametrize(
    "center", [(1.0,), (1.0, 2.0, 3.0), [[1.0, 2.0]], "xy", np.zeros(2, dtype=np.complex64)]
)
def test_bad_center(center: Any) -> None:
    for make in (
        lambda c: Circle(1.0, 1.0, center=c),
        lambda c: Diamond(1.0, 1.0, center=c),
        lambda c: Spiral(1.0, 0.1, 1.0, center=c),
        lambda c: Lemniscate(1.0, 1.0, center=c),
    ):
        with raises_exactly(ShapeError, "`center`"):
            make(center)


def test_waypoints_validation() -> None:
    with raises_exactly(ShapeError, "`points`", "(n, 2)", "(3,)"):
        Waypoints(np.zeros(3), np.zeros(3))
    with raises_exactly(ShapeError, "`times`", "(2,)", "(3,)"):
        Waypoints(np.zeros((2, 2)), np.arange(3.0))
    with raises_exactly(ShapeError, "`times`", "bool"):
        Waypoints(np.zeros((2, 2)), np.array([False, True]))
    with raises_exactly(ParameterError, "`times`"):
        Waypoints([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], [0.0, 2.0, 1.0])
    with raises_exactly(ParameterError, "`points`"):
        Waypoints([[0.0, np.nan], [1.0, 0.0]], [0.0, 1.0])
    with raises_exactly(ParameterError, "`points`", "64"):
        Waypoints(np.zeros((65, 2)), np.arange(65.0))
    assert len(Waypoints(np.zeros((64, 2)), np.arange(64.0))) == 64


@given(radius=st.floats(1e-3, 1e3), omega=st.floats(-10, 10), t=st.floats(-1e3, 1e3))
def test_circle_speed_property(radius: float, omega: float, t: float) -> None:
    p, v, a = Circle(radius, omega).sample(t)
    assert np.linalg.norm(p) == pytest.approx(radius, rel=1e-12)
    assert np.linalg.norm(v) == pytest.approx(radius * abs(omega), rel=1e-12, abs=1e-150)
    assert np.linalg.norm(a) == pytest.approx(radius * omega**2, rel=1e-12, abs=1e-150)
