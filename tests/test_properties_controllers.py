"""Property tests (issue 13) of the controllers: FL, FL + APF, PID, the linear MPC, the explicit
MPC, the NMPC, the safety filter, MPC + APF and the spherical laws. Any state, time, step, obstacle
set and setting gives a typed error or a finite command, never a panic, never a mutated input."""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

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
from nonholo import (
    Circle,
    ExplicitMpc,
    FeedbackLinearization,
    FlApf,
    LinearMpc,
    MpcApf,
    Nmpc,
    NonholoError,
    Obstacle,
    ObstacleField,
    PidHeading,
    SafetyFilter,
    SphericalFl,
    SphericalNmpc,
    SphericalRobot,
    TaylorPredictive,
    TorqueCascade,
    Unicycle,
)

BOUNDED = Unicycle(v_min=-1.0, v_max=1.0, omega_max=2.0)
REF = Circle(1.0, 0.5)
FIELDS = {
    "none": None,
    "empty": ObstacleField([]),
    "two": ObstacleField([Obstacle.circle(0.3, (1.2, 0.4)), Obstacle.box((0.2, 0.1), (-0.5, 1.0), 0.3)]),
    "moving": ObstacleField([Obstacle.circle(0.2, motion=Obstacle.circle(1.0).motion)]),
}
PLANAR: dict[str, Callable[[], Any]] = {
    "fl": lambda: FeedbackLinearization(BOUNDED),
    "fl_apf": lambda: FlApf(BOUNDED),
    "fl_apf_firas": lambda: FlApf(
        BOUNDED, potential={"kind": "firas", "eta": 0.5, "rho0": 0.5, "rho_min": 0.05}
    ),
    "pid": lambda: PidHeading(BOUNDED),
    "linear_mpc": lambda: LinearMpc(horizon=4),
    "nmpc": lambda: Nmpc(BOUNDED, horizon=4, max_sqp_iter=2),
    "safety_filter": lambda: SafetyFilter(FeedbackLinearization(BOUNDED)),
    "mpc_apf": lambda: MpcApf(BOUNDED, track_law="online", horizon=4),
}
TAKES_OBSTACLES = {"fl_apf", "fl_apf_firas", "nmpc", "safety_filter", "mpc_apf"}
SPHERICAL_VEL = SphericalRobot("level", "velocity")
SPHERICAL: dict[str, Callable[[], Any]] = {
    "taylor": lambda: TaylorPredictive(SPHERICAL_VEL),
    "spherical_fl": lambda: SphericalFl(SPHERICAL_VEL),
    "taylor_lean": lambda: TaylorPredictive(SphericalRobot("lean", "velocity"), tracking_point="lean_aware"),
    "spherical_nmpc": lambda: SphericalNmpc(SPHERICAL_VEL, horizon=4, max_sqp_iter=2),
    "cascade": lambda: TorqueCascade(TaylorPredictive(SPHERICAL_VEL)),
    "cascade_fl": lambda: TorqueCascade(SphericalFl(SphericalRobot("lean", "velocity"))),
}


def _command_ok(out: Any, rows: tuple[int, ...]) -> None:
    if out is REFUSED:
        return
    u, status = out
    assert u.shape == (*rows, 2), u.shape
    assert np.all(np.asarray(status) < 16)


@settings(deadline=None)
@given(
    name=st.sampled_from(sorted(PLANAR)),
    x=float_arrays((3,), edge_floats(-5.0, 5.0)),
    t=edge_floats(0.0, 20.0),
    dt=edge_floats(0.0, 0.1),
    field=st.sampled_from(sorted(FIELDS)),
    robot_radius=edge_floats(0.0, 0.5),
)
def test_planar_controllers_are_typed_or_finite(
    name: str, x: np.ndarray, t: float, dt: float, field: str, robot_radius: float
) -> None:
    law = PLANAR[name]()
    kw: dict[str, Any] = {"dt": dt}
    if name in TAKES_OBSTACLES:
        kw.update(obstacles=FIELDS[field], robot_radius=robot_radius)
    out = check_call(law.control, x, t, REF, **kw)
    _command_ok(out, x.shape[:-1])
    # A second call on the same rows continues from the memory, or is refused as the first was.
    check_call(law.control, x, t, REF, **kw)
    law.reset()


@settings(deadline=None)
@given(name=st.sampled_from(sorted(PLANAR)), arr=converted_arrays((2, 3)))
def test_controller_states_follow_the_dtype_rule(name: str, arr: np.ndarray) -> None:
    law = PLANAR[name]()

    def call(x: np.ndarray) -> Any:
        law.reset()
        return law.control(x, 0.5, REF, 0.02)

    check_dtype_rule(call, arr)


@settings(deadline=None)
@given(
    name=st.sampled_from(sorted(SPHERICAL)),
    data=st.data(),
    t=edge_floats(0.0, 20.0),
    field=st.sampled_from(sorted(FIELDS)),
    robot_radius=edge_floats(0.0, 0.5),
)
def test_spherical_laws_are_typed_or_finite(
    name: str, data: st.DataObject, t: float, field: str, robot_radius: float
) -> None:
    law = SPHERICAL[name]()
    nx = 7 if name.startswith("cascade") else 5
    x = data.draw(float_arrays((nx,), edge_floats(-3.0, 3.0)))
    out = check_call(law.control, x, t, REF, 0.01, FIELDS[field], robot_radius)
    _command_ok(out, x.shape[:-1])
    if hasattr(law, "repulsive_force"):
        check_call(law.repulsive_force, x, t, FIELDS[field], robot_radius)
    if hasattr(law, "desired_motion"):
        check_call(law.desired_motion, x, t, REF, FIELDS[field], robot_radius)


@settings(deadline=None)
@given(
    horizon=edge_sizes(-1, 12),
    period=edge_floats(0.0, 0.1),
    weight=edge_floats(0.0, 10.0),
    formulation=st.sampled_from(["condensed", "sparse", "dense"]),
    max_iter=edge_sizes(0, 50),
    tol=edge_floats(0.0, 1e-3),
)
def test_linear_mpc_settings_are_refused_before_allocating_or_solve_finitely(
    horizon: int, period: float, weight: float, formulation: str, max_iter: int, tol: float
) -> None:
    try:
        mpc = LinearMpc(
            horizon=horizon,
            period=period,
            q=[weight, weight, 1.0],
            formulation=formulation,
            max_iter=max_iter,
            tol=tol,
        )
    except NonholoError:
        return
    assert 1 <= horizon <= 1000, "a huge horizon was accepted"
    assert LinearMpc.from_dict(mpc.to_dict()) == mpc
    sol = check_call(mpc.solve, np.array([0.3, -0.2, 0.1]), check_finite=False)
    if sol is not REFUSED:
        assert np.all(np.isfinite(sol.u0)) and np.all(np.isfinite(sol.u))


@settings(deadline=None)
@given(e=float_arrays((3,)), v_r=edge_floats(), omega_r=edge_floats(), u_prev=float_arrays((2,)))
def test_linear_mpc_calls_are_typed_or_finite(
    e: np.ndarray, v_r: float, omega_r: float, u_prev: np.ndarray
) -> None:
    mpc = LinearMpc(horizon=4, du_max=[0.5, 0.5])
    sol = check_call(mpc.solve, e, check_finite=False)
    if sol is not REFUSED:
        assert np.all(np.isfinite(sol.u0)) and np.all(np.isfinite(sol.u))
    check_call(mpc.qp_matrices, e)
    check_call(mpc.set_previous_input, u_prev)
    # Operating points beyond the world bound are refused (once: a panic in the next solve).
    if check_call(mpc.set_model, v_r, omega_r) is not REFUSED:
        sol = check_call(mpc.solve, np.array([0.1, 0.1, 0.1]), check_finite=False)
        if sol is not REFUSED:
            assert np.all(np.isfinite(sol.u0))


@settings(deadline=None)
@given(
    horizon=edge_sizes(-1, 8),
    max_obstacles=edge_sizes(-1, 20),
    dt=edge_floats(0.0, 0.2),
    margin=edge_floats(0.0, 1.0),
    qp_solver=st.sampled_from(["auto", "riccati", "clarabel", "osqp"]),
)
def test_nmpc_and_filter_settings_are_refused_before_allocating(
    horizon: int, max_obstacles: int, dt: float, margin: float, qp_solver: str
) -> None:
    try:
        law = Nmpc(
            BOUNDED, horizon=horizon, max_obstacles=max_obstacles, dt=dt, margin=margin, qp_solver=qp_solver
        )
    except NonholoError:
        pass
    else:
        assert 1 <= horizon <= 1000 and 1 <= max_obstacles <= 16
        assert Nmpc.from_dict(law.to_dict()) == law
        if horizon <= 8:
            _command_ok(
                check_call(law.control, np.array([1.2, 0.1, 1.5]), 0.0, REF, obstacles=FIELDS["two"]), ()
            )
    try:
        SafetyFilter(FeedbackLinearization(BOUNDED), max_obstacles=max_obstacles, margin=margin)
    except NonholoError:
        return
    assert 1 <= max_obstacles <= 16


_EXPLICIT = ExplicitMpc.build(horizon=3)


@settings(deadline=None)
@given(e=float_arrays((3,)))
def test_explicit_mpc_evaluation_is_typed_or_finite(e: np.ndarray) -> None:
    out = check_call(_EXPLICIT.evaluate, e)
    if out is not REFUSED:
        _u, region = out
        assert np.all(np.asarray(region) >= -2) and np.all(np.asarray(region) < _EXPLICIT.n_regions)


@settings(deadline=None)
@given(data=st.data())
def test_explicit_mpc_from_corrupted_bytes_and_json_is_typed(data: st.DataObject) -> None:
    raw = bytearray(_EXPLICIT.to_bytes())
    for _ in range(data.draw(st.integers(1, 4))):
        op = data.draw(st.sampled_from(["flip", "cut", "grow", "word"]))
        i = data.draw(st.integers(0, len(raw) - 1)) if raw else 0
        if op == "flip" and raw:
            raw[i] ^= 1 << data.draw(st.integers(0, 7))
        elif op == "cut":
            del raw[i:]
        elif op == "grow":
            raw[i:i] = data.draw(st.binary(min_size=1, max_size=16))
        elif raw:
            raw[i : i + 4] = data.draw(
                st.sampled_from([b"\xff\xff\xff\xff", b"\x00\x00\x00\x00", b"\xff\xff\xff\x7f"])
            )
    law = check_call(ExplicitMpc.from_bytes, bytes(raw), check_finite=False)
    if law is not REFUSED:
        check_call(law.evaluate, np.array([[0.1, -0.1, 0.05], [1e9, 0.0, 0.0]]))
    text = _EXPLICIT.to_json()
    j = data.draw(st.integers(0, len(text)))
    check_call(
        ExplicitMpc.from_json,
        text[:j] + data.draw(st.sampled_from(["", "1e400", "-", "null", "]", "9" * 30])) + text[j:],
        check_finite=False,
    )


def test_nmpc_plan_of_a_negative_row_is_a_typed_error() -> None:
    assert refused(Nmpc(BOUNDED).plan, -1)


def test_linear_mpc_with_a_huge_operating_point_is_refused_or_solves() -> None:
    mpc = LinearMpc(horizon=4)

    def go() -> Any:
        mpc.set_model(-1e20, -1e10)
        return mpc.solve(np.array([0.1, 0.1, 0.1])).u0

    check_call(go)


def test_linear_mpc_with_few_iterations_and_a_long_period_is_refused_or_solves() -> None:
    check_call(lambda: LinearMpc(horizon=3, period=1e3, max_iter=1).solve(np.array([0.3, -0.2, 0.1])).u0)
