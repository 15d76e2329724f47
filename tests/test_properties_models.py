"""Property tests (issue 13) of the models and ``simulate``: any shape, dtype, value and size gives
a typed nonholo error or a finite answer, never a panic, never a mutated input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import nonholo
from _properties import (
    REFUSED,
    batched_pairs,
    check_call,
    check_dtype_rule,
    converted_arrays,
    edge_floats,
    edge_sizes,
    finite_floats,
    float_arrays,
    refused,
)
from nonholo import Circle, DiffDrive, FeedbackLinearization, ParameterError, SphericalRobot, Unicycle

PLANAR = {
    "unicycle": Unicycle,
    "unicycle_bounded": lambda: Unicycle(v_min=-0.5, v_max=1.0, omega_max=2.0),
    "diffdrive": DiffDrive,
}
SPHERICAL = {
    "level_torque": lambda: SphericalRobot("level", "torque"),
    "lean_torque": lambda: SphericalRobot("lean", "torque"),
    "level_velocity": lambda: SphericalRobot("level", "velocity"),
    "lean_velocity": lambda: SphericalRobot("lean", "velocity"),
}
INTEGRATORS = st.sampled_from(["euler", "rk4", "exact", "leapfrog", ""])
IN_BOUND = finite_floats(-1e6, 1e6)


@settings(deadline=None)
@given(
    name=st.sampled_from(sorted(PLANAR)),
    x=float_arrays((3,)),
    u=float_arrays((2,)),
    dt=edge_floats(0.0, 1.0),
    integrator=INTEGRATORS,
)
def test_planar_model_calls_are_typed_or_finite(
    name: str, x: np.ndarray, u: np.ndarray, dt: float, integrator: str
) -> None:
    m = PLANAR[name]()
    # Values beyond the world bound (1e9) are refused; the finiteness of the answers is checked
    # below 1e150, where the maps once overflowed (the test below).
    big = max(np.abs(x).max(initial=0), np.abs(u).max(initial=0), abs(dt) if np.isfinite(dt) else 0) > 1e150
    check_call(m.step, x, u, dt, integrator)
    check_call(m.derivative, x, u, check_finite=not big)
    check_call(m.jacobians, x, u, check_finite=not big)
    check_call(m.saturate, u, check_finite=not big)
    if isinstance(m, DiffDrive):
        check_call(m.wheel_speeds, u, check_finite=not big)
        check_call(m.body_velocity, u, check_finite=not big)


@settings(deadline=None)
@given(
    name=st.sampled_from(sorted(PLANAR)),
    xu=batched_pairs((3,), (2,), IN_BOUND),
    dt=st.floats(1e-6, 1.0),
)
def test_planar_step_in_range_is_finite_and_batch_equals_rows(
    name: str, xu: tuple[np.ndarray, np.ndarray], dt: float
) -> None:
    m = PLANAR[name]()
    x, u = xu
    out = check_call(m.step, x, u, dt)
    assert out is not REFUSED and out.shape == x.shape
    if x.ndim == 2:
        for i in range(x.shape[0]):
            assert np.array_equal(out[i], m.step(x[i], u[i], dt))


@settings(deadline=None)
@given(name=st.sampled_from(sorted(PLANAR)), arr=converted_arrays((2, 3)))
def test_planar_state_arrays_follow_the_dtype_rule(name: str, arr: np.ndarray) -> None:
    m = PLANAR[name]()
    check_dtype_rule(lambda x: m.derivative(x, np.full((2, 2), 0.5)), arr)


@settings(deadline=None)
@given(arr=converted_arrays((2,)))
def test_input_arrays_follow_the_dtype_rule(arr: np.ndarray) -> None:
    m = DiffDrive()
    check_dtype_rule(m.wheel_speeds, arr)
    check_dtype_rule(lambda u: m.step(np.zeros(3), u, 0.1), arr)


@settings(deadline=None)
@given(a=edge_floats(), b=edge_floats(), c=edge_floats())
def test_model_constructors_are_typed_or_round_trip(a: float, b: float, c: float) -> None:
    for make in (
        lambda: Unicycle(a, b, c),
        lambda: DiffDrive(wheel_radius=abs(a), half_width=abs(b), wheel_speed_max=c),
    ):
        try:
            m = make()
        except nonholo.NonholoError:
            continue
        assert type(m).from_dict(m.to_dict()) == m


@settings(deadline=None)
@given(name=st.sampled_from(sorted(SPHERICAL)), q=float_arrays((5,)), v=float_arrays((2,)))
def test_spherical_model_maps_are_typed_or_finite(name: str, q: np.ndarray, v: np.ndarray) -> None:
    r = SPHERICAL[name]()
    big = max(np.abs(q).max(initial=0), np.abs(v).max(initial=0)) > 1e100
    for method in ("s_matrix", "position_map", "constraint_matrix", "mass_matrix", "lean_margin"):
        check_call(getattr(r, method), q)
    check_call(r.position_map_inverse, q)
    check_call(r.reduced_mass, q)
    check_call(
        r.bias, q, np.pad(v, [(0, 0)] * (v.ndim - 1) + [(0, 3)]) if v.size else v, check_finite=not big
    )
    check_call(r.reduced_bias, q, v, check_finite=not big)
    # ``energy`` squares the velocities (it overflowed beyond 1e154; now refused past 1e9: below).
    check_call(r.energy, q, v, check_finite=not big)


@settings(deadline=None)
@given(
    name=st.sampled_from(sorted(SPHERICAL)), data=st.data(), dt=edge_floats(0.0, 0.1), integrator=INTEGRATORS
)
def test_spherical_step_is_typed_or_finite(
    name: str, data: st.DataObject, dt: float, integrator: str
) -> None:
    r = SPHERICAL[name]()
    x = data.draw(float_arrays((r.nx,), finite_floats(-3.0, 3.0)))
    u = data.draw(float_arrays((2,), finite_floats(-3.0, 3.0)))
    check_call(r.step, x, u, dt, integrator)
    check_call(r.derivative, x, u)
    check_call(r.saturate, u)


@settings(deadline=None)
@given(
    params=st.dictionaries(
        st.sampled_from(
            [
                "radius",
                "shell_mass",
                "shell_inertia",
                "pendulum_mass",
                "pendulum_offset",
                "frame_inertia",
                "gravity",
                "platform_heading",
                "tau_max",
            ]
        ),
        edge_floats(),
        max_size=3,
    )
)
def test_spherical_constructor_is_typed_or_valid(params: dict[str, float]) -> None:
    try:
        r = SphericalRobot("level", "torque", **params)
    except nonholo.NonholoError:
        return
    assert SphericalRobot.from_dict(r.to_dict()) == r
    check_call(r.mass_matrix, np.zeros(5))


# ---- simulate ----

_X0 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]])


@settings(deadline=None)
@given(steps=edge_sizes(-2, 6), stride=st.one_of(st.none(), edge_sizes(-1, 4)))
def test_simulate_sizes_are_refused_before_allocating_or_run(steps: int, stride: int | None) -> None:
    assume(steps < 2**63 and (stride is None or -(2**63) <= stride < 2**63))  # beyond int64: the test below
    # A large stride records few samples, so a long rollout is legal work (bounded only by the
    # world bound on t0 + steps dt): not a size to try here.
    assume(stride is None or stride <= 1 or steps <= 20)
    m = Unicycle()
    kw = {} if stride is None else {"stride": stride}
    x0 = _X0.copy()
    try:
        tr = nonholo.simulate(m, FeedbackLinearization(m), Circle(1.0, 0.5), x0, steps=steps, **kw)
    except ParameterError:
        return
    assert np.array_equal(x0, _X0)
    assert 0 <= steps <= 20, "a huge size ran instead of being refused"
    assert np.all(np.isfinite(tr.x)) and tr.x.shape[1:] == (2, 3)


@settings(deadline=None)
@given(
    duration=st.one_of(st.none(), edge_floats(0.0, 0.1)),
    dt=edge_floats(0.0, 0.05),
    x0=float_arrays((3,)),
    robot_radius=edge_floats(0.0, 1.0),
    control=st.sampled_from(["held", "every_stage", "sometimes"]),
)
def test_simulate_arguments_are_typed_or_finite(
    duration: float | None, dt: float, x0: np.ndarray, robot_radius: float, control: str
) -> None:
    # The number of steps is bounded by the refusal of large rollouts (or the world bound on
    # t0 + steps dt): only tiny durations run.
    assume(
        duration is None or not (np.isfinite(duration) and np.isfinite(dt) and dt > 0 and duration / dt > 50)
    )
    m = Unicycle(v_min=-1.0, v_max=1.0, omega_max=2.0)
    kw = {"steps": 3} if duration is None else {"duration": duration}
    out = check_call(
        nonholo.simulate,
        m,
        FeedbackLinearization(m),
        Circle(1.0, 0.5),
        x0,
        dt=dt,
        robot_radius=robot_radius,
        control=control,
        **kw,
        check_finite=False,
    )
    if out is not REFUSED:
        # Halts freeze a robot instead of producing NaN; huge starts are legal states.
        assert np.all(np.isfinite(out.x)) and np.all(np.isfinite(out.t))


@pytest.mark.parametrize("kw", [{"steps": 2**63}, {"steps": 5, "stride": -(2**63) - 1}])
def test_simulate_refuses_sizes_beyond_int64_with_a_parameter_error(kw: dict[str, int]) -> None:
    m = Unicycle()
    assert refused(nonholo.simulate, m, FeedbackLinearization(m), Circle(1.0, 0.5), _X0, **kw)


_B = 1.7976931348623157e308
_OVERFLOWS = {
    "diffdrive_wheel_speeds": lambda: DiffDrive().wheel_speeds(np.array([0.0, _B])),
    "diffdrive_body_velocity": lambda: DiffDrive().body_velocity(np.array([_B, -_B])),
    "spherical_energy": lambda: SphericalRobot().energy(np.ones(5), np.full(2, 1e300)),
    "spherical_derivative_torque": lambda: SphericalRobot().derivative(np.zeros(7), np.full(2, _B)),
    "spherical_lean_derivative": lambda: SphericalRobot("lean").derivative(
        np.full(7, 1e300), np.full(2, 1e300)
    ),
    "spherical_lean_bias": lambda: SphericalRobot("lean").bias(np.ones(5), np.full(5, 1e300)),
    "spherical_lean_reduced_bias": lambda: SphericalRobot("lean").reduced_bias(np.ones(5), np.full(2, 1e300)),
}


@pytest.mark.parametrize("case", sorted(_OVERFLOWS))
def test_model_maps_of_huge_inputs_are_refused_or_finite(case: str) -> None:
    check_call(_OVERFLOWS[case])


def test_integer_and_float_states_are_checked_alike() -> None:
    x = np.array([[2**40, 0, 0], [0, 0, 0]])
    u = np.full((2, 2), 0.5)
    m = Unicycle()
    assert (check_call(m.derivative, x, u) is REFUSED) == (
        check_call(m.derivative, x.astype(float), u) is REFUSED
    )
