"""Unicycle and DiffDrive: step, derivative, jacobians, saturate, wheel maps, validation."""

from __future__ import annotations

import pickle
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import nonholo
from conftest import raises_exactly, random_inputs, random_states
from nonholo import DiffDrive, ParameterError, ShapeError, Unicycle

INTEGRATORS = ["euler", "rk4", "exact"]

finite = st.floats(-50.0, 50.0, allow_nan=False, allow_infinity=False)
states = hnp.arrays(np.float64, st.tuples(st.integers(1, 12), st.just(3)), elements=finite)


# ---- construction, properties, repr ----


def test_unicycle_defaults_and_properties() -> None:
    m = Unicycle()
    assert (m.v_min, m.v_max, m.omega_max) == (-np.inf, np.inf, np.inf)
    b = Unicycle(v_min=-0.5, v_max=1.0, omega_max=2.0)
    assert (b.v_min, b.v_max, b.omega_max) == (-0.5, 1.0, 2.0)
    assert b.name == "unicycle"
    assert b.state_names == ["x", "y", "theta"]
    assert b.input_names == ["v", "omega"]
    assert b.state_units == ["m", "m", "rad"]
    assert b.input_units == ["m/s", "rad/s"]
    assert repr(m) == "Unicycle(v_min=-inf, v_max=inf, omega_max=inf)"
    assert repr(b) == "Unicycle(v_min=-0.5, v_max=1.0, omega_max=2.0)"
    assert Unicycle.__doc__ and "omega" in Unicycle.__doc__


def test_diffdrive_defaults_and_properties() -> None:
    d = DiffDrive()
    assert (d.wheel_radius, d.half_width, d.wheel_speed_max) == (0.025, 0.06, 27.0)
    assert d.name == "diffdrive"
    assert d.state_names == ["x", "y", "theta"]
    assert d.input_names == ["v", "omega"]
    assert repr(d) == "DiffDrive(wheel_radius=0.025, half_width=0.06, wheel_speed_max=27.0)"
    assert DiffDrive(wheel_speed_max=float("inf")).wheel_speed_max == np.inf


@pytest.mark.parametrize("m", [Unicycle(v_min=-1.0, v_max=2.0, omega_max=3.0), DiffDrive(0.03, 0.1, 20.0)])
def test_repr_evaluates_back_and_pickles(m: Any) -> None:
    inf = np.inf  # noqa: F841 - used by eval of "inf"
    again = eval(repr(m), {"Unicycle": Unicycle, "DiffDrive": DiffDrive, "inf": np.inf})
    assert again == m
    assert pickle.loads(pickle.dumps(m)) == m
    assert m != (Unicycle() if isinstance(m, Unicycle) else DiffDrive())


# ---- step ----


def test_step_single_is_1d_and_batch_is_2d(model: Any) -> None:
    x1 = model.step(np.zeros(3), np.array([1.0, 0.0]), 0.1)
    assert x1.shape == (3,) and x1.dtype == np.float64
    xb = model.step(np.zeros((4, 3)), np.tile([1.0, 0.0], (4, 1)), 0.1)
    assert xb.shape == (4, 3) and xb.dtype == np.float64 and xb.flags.c_contiguous
    np.testing.assert_array_equal(x1, [0.1, 0.0, 0.0])
    assert model.step(np.zeros((0, 3)), np.zeros((0, 2)), 0.1).shape == (0, 3)


def test_step_known_values() -> None:
    m = Unicycle()
    # A quarter circle of radius 1 with the exact integrator.
    x = m.step(np.zeros(3), np.array([np.pi / 2, np.pi / 2]), 1.0, integrator="exact")
    np.testing.assert_allclose(x, [1.0, 1.0, np.pi / 2], atol=1e-12)
    # RK4 is close to exact on a small step, Euler worse.
    xe = m.step(np.zeros(3), np.array([1.0, 1.0]), 0.1, integrator="exact")
    xr = m.step(np.zeros(3), np.array([1.0, 1.0]), 0.1, integrator="rk4")
    xu = m.step(np.zeros(3), np.array([1.0, 1.0]), 0.1, integrator="euler")
    assert np.abs(xr - xe).max() < 1e-7 < np.abs(xu - xe).max()


def test_step_wraps_the_heading(model: Any) -> None:
    x = model.step(np.array([0.0, 0.0, 3.0]), np.array([0.0, 10.0]), 0.1)
    assert -np.pi < x[2] <= np.pi
    np.testing.assert_allclose(x[2], 4.0 - 2 * np.pi)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_step_batch_equals_loop_bit_for_bit(model: Any, integrator: str, rng: np.random.Generator) -> None:
    x = random_states(rng, 257)
    u = random_inputs(rng, 257)
    batch = model.step(x, u, 0.05, integrator)
    loop = np.stack([model.step(x[i], u[i], 0.05, integrator) for i in range(len(x))])
    assert np.array_equal(batch, loop)


@given(x=states, data=st.data())
def test_step_batch_equals_loop_property(x: np.ndarray, data: st.DataObject) -> None:
    u = data.draw(hnp.arrays(np.float64, (x.shape[0], 2), elements=st.floats(-5, 5)))
    dt = data.draw(st.floats(1e-4, 1.0))
    integrator = data.draw(st.sampled_from(INTEGRATORS))
    for m in (Unicycle(), DiffDrive()):
        batch = m.step(x, u, dt, integrator=integrator)
        for i in range(x.shape[0]):
            assert np.array_equal(batch[i], m.step(x[i], u[i], dt, integrator=integrator))


def test_step_accepts_lists_and_strided_arrays(model: Any, rng: np.random.Generator) -> None:
    big = random_states(rng, 10)
    x = big[::2]  # not contiguous
    u = random_inputs(rng, 5)
    assert not x.flags.c_contiguous
    np.testing.assert_array_equal(model.step(x, u, 0.1), model.step(np.ascontiguousarray(x), u, 0.1))
    np.testing.assert_array_equal(model.step([0, 0, 0], (1, 0), 0.1), [0.1, 0, 0])


def test_step_does_not_modify_inputs(model: Any, rng: np.random.Generator) -> None:
    x = random_states(rng, 3)
    u = random_inputs(rng, 3)
    x0, u0 = x.copy(), u.copy()
    out = model.step(x, u, 0.1)
    assert np.array_equal(x, x0) and np.array_equal(u, u0)
    out[:] = 0.0  # the output is a fresh, writeable array
    assert np.array_equal(x, x0)


# ---- shape / dtype / finiteness errors, for every array entry point ----


def _entry_points(m: Any) -> dict[str, Any]:
    eps = {
        "step": lambda x, u: m.step(x, u, 0.1),
        "derivative": m.derivative,
        "jacobians": m.jacobians,
    }
    return eps


BAD_X_SHAPES = [(), (2,), (4,), (3, 2), (2, 3, 3), (1, 4)]


@pytest.mark.parametrize("shape", BAD_X_SHAPES)
@pytest.mark.parametrize("method", ["step", "derivative", "jacobians"])
def test_wrong_state_shape(model: Any, method: str, shape: tuple[int, ...]) -> None:
    x = np.zeros(shape)
    with raises_exactly(ShapeError, "`x`", "(3,) or (N, 3)", str(shape).replace(",)", ",)")):
        _entry_points(model)[method](x, np.zeros(2))


@pytest.mark.parametrize("method", ["step", "derivative", "jacobians"])
def test_input_batch_must_match_state(model: Any, method: str) -> None:
    f = _entry_points(model)[method]
    with raises_exactly(ShapeError, "`u`", "(5, 2)", "(2,)"):
        f(np.zeros((5, 3)), np.zeros(2))
    with raises_exactly(ShapeError, "`u`", "(5, 2)", "(4, 2)"):
        f(np.zeros((5, 3)), np.zeros((4, 2)))
    with raises_exactly(ShapeError, "`u`", "(2,)", "(1, 2)"):
        f(np.zeros(3), np.zeros((1, 2)))
    with raises_exactly(ShapeError, "`u`", "(3,)"):
        f(np.zeros(3), np.zeros(3))


@pytest.mark.parametrize("dtype", [np.complex128, np.bool_, object])
@pytest.mark.parametrize("method", ["step", "derivative", "jacobians"])
def test_wrong_dtype(model: Any, method: str, dtype: Any) -> None:
    f = _entry_points(model)[method]
    with raises_exactly(ShapeError, "`x`", "float64", np.dtype(dtype).name if dtype is not object else ""):
        f(np.zeros(3, dtype=dtype), np.zeros(2))
    with raises_exactly(ShapeError, "`u`", "float64"):
        f(np.zeros(3), np.zeros(2, dtype=dtype))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("method", ["step", "derivative", "jacobians"])
def test_non_finite_arrays(model: Any, method: str, bad: float) -> None:
    f = _entry_points(model)[method]
    x = np.zeros((3, 3))
    x[1, 2] = bad
    with raises_exactly(ParameterError, "`x[1]`", "NaN or infinity"):
        f(x, np.zeros((3, 2)))
    with raises_exactly(ParameterError, "`u`", "NaN or infinity"):
        f(np.zeros(3), np.array([0.0, bad]))


@pytest.mark.parametrize("dt", [0.0, -0.1, np.nan, np.inf])
def test_step_rejects_bad_dt(model: Any, dt: float) -> None:
    with raises_exactly(ParameterError, "`dt`"):
        model.step(np.zeros(3), np.zeros(2), dt)


def test_saturate_and_wheel_maps_validate() -> None:
    for m in (Unicycle(), DiffDrive()):
        with raises_exactly(ShapeError, "`u`", "(2,) or (N, 2)", "(3,)"):
            m.saturate(np.zeros(3))
        with raises_exactly(ShapeError, "`u`", "complex128"):
            m.saturate(np.zeros(2, dtype=np.complex128))
        with raises_exactly(ParameterError, "`u`"):
            m.saturate(np.array([np.nan, 0.0]))
    d = DiffDrive()
    with raises_exactly(ShapeError, "`u`", "(2, 3)"):
        d.wheel_speeds(np.zeros((2, 3)))
    with raises_exactly(ShapeError, "`w`", "bool"):
        d.body_velocity(np.zeros(2, dtype=bool))
    with raises_exactly(ParameterError, "`w[0]`"):
        d.body_velocity(np.array([[np.inf, 0.0]]))


# ---- derivative, jacobians ----


def test_derivative_formula(model: Any, rng: np.random.Generator) -> None:
    x = random_states(rng, 20)
    u = random_inputs(rng, 20)
    f = model.derivative(x, u)
    expected = np.column_stack([u[:, 0] * np.cos(x[:, 2]), u[:, 0] * np.sin(x[:, 2]), u[:, 1]])
    np.testing.assert_allclose(f, expected, rtol=1e-15, atol=1e-15)
    assert model.derivative(x[0], u[0]).shape == (3,)


def test_jacobian_shapes(model: Any) -> None:
    a, b = model.jacobians(np.zeros(3), np.zeros(2))
    assert a.shape == (3, 3) and b.shape == (3, 2)
    a, b = model.jacobians(np.zeros((7, 3)), np.zeros((7, 2)))
    assert a.shape == (7, 3, 3) and b.shape == (7, 3, 2)
    assert a.dtype == b.dtype == np.float64


def _fd_jacobians(m: Any, x: np.ndarray, u: np.ndarray, h: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    a = np.empty((3, 3))
    b = np.empty((3, 2))
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        a[:, j] = (m.derivative(x + e, u) - m.derivative(x - e, u)) / (2 * h)
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        b[:, j] = (m.derivative(x, u + e) - m.derivative(x, u - e)) / (2 * h)
    return a, b


@given(
    x=hnp.arrays(np.float64, 3, elements=st.floats(-10, 10)),
    u=hnp.arrays(np.float64, 2, elements=st.floats(-3, 3)),
)
def test_jacobians_match_finite_differences(x: np.ndarray, u: np.ndarray) -> None:
    for m in (Unicycle(), DiffDrive()):
        a, b = m.jacobians(x, u)
        fa, fb = _fd_jacobians(m, x, u)
        np.testing.assert_allclose(a, fa, atol=1e-7)
        np.testing.assert_allclose(b, fb, atol=1e-7)


def test_jacobians_batch_equals_loop(model: Any, rng: np.random.Generator) -> None:
    x = random_states(rng, 9)
    u = random_inputs(rng, 9)
    a, b = model.jacobians(x, u)
    for i in range(9):
        ai, bi = model.jacobians(x[i], u[i])
        assert np.array_equal(a[i], ai) and np.array_equal(b[i], bi)
    # Row-major layout: A[0, 2] = -v sin(theta), B[2, 1] = 1.
    np.testing.assert_allclose(a[:, 0, 2], -u[:, 0] * np.sin(x[:, 2]))
    np.testing.assert_allclose(a[:, 1, 2], u[:, 0] * np.cos(x[:, 2]))
    assert np.all(b[:, 2, 1] == 1.0) and np.all(b[:, 2, 0] == 0.0)


# ---- saturation ----


def test_unicycle_saturate() -> None:
    m = Unicycle(v_min=-0.5, v_max=1.0, omega_max=2.0)
    u, clipped = m.saturate(np.array([0.5, 1.0]))
    assert clipped is False
    np.testing.assert_array_equal(u, [0.5, 1.0])
    u, clipped = m.saturate(np.array([3.0, -5.0]))
    assert clipped is True
    np.testing.assert_array_equal(u, [1.0, -2.0])
    ub, cb = m.saturate(np.array([[0.5, 1.0], [3.0, -5.0], [-1.0, 0.0]]))
    assert cb.dtype == np.bool_ and cb.shape == (3,)
    np.testing.assert_array_equal(cb, [False, True, True])
    np.testing.assert_array_equal(ub, [[0.5, 1.0], [1.0, -2.0], [-0.5, 0.0]])
    u, clipped = Unicycle().saturate(np.array([1e9, -1e9]))
    assert clipped is False
    with pytest.raises(nonholo.ParameterError, match="world bound"):
        Unicycle().saturate(np.array([1e300, -1e300]))


@given(u=hnp.arrays(np.float64, st.tuples(st.integers(1, 10), st.just(2)), elements=st.floats(-100, 100)))
def test_diffdrive_saturate_scales_wheels_and_keeps_curvature(u: np.ndarray) -> None:
    d = DiffDrive()
    us, clipped = d.saturate(u)
    w = d.wheel_speeds(us)
    assert np.all(np.abs(w) <= d.wheel_speed_max * (1 + 1e-12))
    for i in range(len(u)):
        if clipped[i]:
            # same direction in the (v, omega) plane, scaled by a factor in (0, 1)
            cross = us[i, 0] * u[i, 1] - us[i, 1] * u[i, 0]
            assert abs(cross) <= 1e-12 * float(u[i] @ u[i])
            k = np.linalg.norm(us[i]) / np.linalg.norm(u[i])
            assert 0 < k < 1
            assert float(us[i] @ u[i]) > 0
        else:
            assert np.array_equal(us[i], u[i])


# ---- wheel maps ----


@given(u=hnp.arrays(np.float64, st.tuples(st.integers(0, 20), st.just(2)), elements=st.floats(-10, 10)))
def test_diffdrive_round_trip(u: np.ndarray) -> None:
    d = DiffDrive(0.03, 0.08, 30.0)
    w = d.wheel_speeds(u)
    assert w.shape == u.shape
    np.testing.assert_allclose(d.body_velocity(w), u, atol=1e-12)


def test_diffdrive_wheel_speeds_values() -> None:
    d = DiffDrive(wheel_radius=0.5, half_width=0.25)
    np.testing.assert_allclose(d.wheel_speeds(np.array([1.0, 2.0])), [(1 + 0.5) / 0.5, (1 - 0.5) / 0.5])
    # v = r w / 2, omega = r w / (2 b)
    np.testing.assert_allclose(d.body_velocity(np.array([2.0, 0.0])), [0.5, 2.0])
    assert d.wheel_speeds(np.zeros((3, 2))).shape == (3, 2)
    assert nonholo.DiffDrive().wheel_speeds([0.3, 1.0]).shape == (2,)
