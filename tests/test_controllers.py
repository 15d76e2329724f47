"""Controllers: FeedbackLinearization and PidHeading from Python."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import nonholo
from conftest import raises_exactly, random_states
from nonholo import (
    Circle,
    DiffDrive,
    FeedbackLinearization,
    ParameterError,
    PidHeading,
    ShapeError,
    Unicycle,
    UnsupportedError,
)

CIRCLE = Circle(2.0, 0.5)


@pytest.fixture(params=["fl", "pid"])
def controller(request: pytest.FixtureRequest) -> Any:
    return FeedbackLinearization(Unicycle()) if request.param == "fl" else PidHeading(Unicycle())


# ---- construction ----


def test_defaults_properties_repr() -> None:
    fl = FeedbackLinearization(Unicycle())
    assert fl.lookahead == 0.1 and fl.gains == (2.0, 2.0)
    assert fl.model == Unicycle()
    assert repr(fl) == (
        "FeedbackLinearization(Unicycle(v_min=-inf, v_max=inf, omega_max=inf), "
        "lookahead=0.1, gains=(2.0, 2.0))"
    )
    fl2 = FeedbackLinearization(DiffDrive(), lookahead=0.2, gains=(1.0, 3.0))
    assert fl2.lookahead == 0.2 and fl2.gains == (1.0, 3.0) and fl2.model == DiffDrive()
    pid = PidHeading(Unicycle())
    assert (pid.kp, pid.ki, pid.kd, pid.i_max, pid.speed) == (4.0, 0.2, 0.05, 0.5, 0.45)
    assert pid.n_rows == 0 and pid.integral.shape == (0,)
    assert repr(PidHeading(DiffDrive(), kp=1.0)).startswith("PidHeading(DiffDrive(")
    assert FeedbackLinearization.__doc__ and PidHeading.__doc__


def test_status_names() -> None:
    assert nonholo.STATUS_NAMES == ("ok", "saturated", "solver_max_iter", "infeasible", "fallback", "halted")


# ---- shapes of control ----


def test_control_single_and_batch_shapes(controller: Any) -> None:
    u, s = controller.control(np.array([2.5, 0.0, 1.0]), 0.0, CIRCLE)
    assert u.shape == (2,) and u.dtype == np.float64
    assert isinstance(s, int) and s in (0, 1)
    controller.reset()
    u, s = controller.control(np.zeros((5, 3)), 0.0, CIRCLE, dt=0.02)
    assert u.shape == (5, 2) and s.shape == (5,) and s.dtype == np.uint8


def test_fl_batch_equals_loop(rng: np.random.Generator) -> None:
    fl = FeedbackLinearization(Unicycle(v_max=1.0, omega_max=2.0))
    x = random_states(rng, 40)
    u, s = fl.control(x, 1.3, CIRCLE)
    for i in range(len(x)):
        ui, si = fl.control(x[i], 1.3, CIRCLE)
        assert np.array_equal(u[i], ui) and s[i] == si
    assert set(np.unique(s)) <= {0, 1} and (s == 1).any()  # bounds are tight: some are saturated


def test_fl_law_value() -> None:
    # At the look-ahead point on the reference, with the reference velocity along the heading:
    # v = |dr/dt|, omega = 0 on a straight-ish instant of the circle.
    fl = FeedbackLinearization(Unicycle(), lookahead=0.1)
    p, _, _ = CIRCLE.sample(0.0)  # p = (2, 0), velocity (0, 1)
    x = np.array([p[0], p[1] - 0.1, np.pi / 2])
    u, s = fl.control(x, 0.0, CIRCLE)
    np.testing.assert_allclose(u, [1.0, 0.0], atol=1e-12)
    assert s == 0
    np.testing.assert_allclose(fl.lookahead_point(x), p, atol=1e-12)
    lp = fl.lookahead_point(np.zeros((4, 3)))
    np.testing.assert_allclose(lp, np.tile([0.1, 0.0], (4, 1)))


def test_fl_on_a_circle_converges_below_a_millimetre() -> None:
    model = Unicycle()
    fl = FeedbackLinearization(model)
    x = np.array([[2.5, 0.0, 1.0], [0.0, 0.0, 0.0], [-1.0, 3.0, -2.0]])
    dt = 0.01
    for k in range(2000):
        u, _ = fl.control(x, k * dt, CIRCLE)
        x = model.step(x, u, dt)
    err = np.linalg.norm(CIRCLE.sample(2000 * dt)[0] - fl.lookahead_point(x), axis=1)
    assert err.max() < 1e-3


def test_saturated_status() -> None:
    fl = FeedbackLinearization(Unicycle(v_min=-0.1, v_max=0.1, omega_max=0.1))
    u, s = fl.control(np.array([10.0, 10.0, 0.0]), 0.0, CIRCLE)
    assert s == 1 and abs(u[0]) <= 0.1 and abs(u[1]) <= 0.1


# ---- PID memory ----


def test_pid_keeps_one_memory_per_row(rng: np.random.Generator) -> None:
    x = random_states(rng, 6)
    batch = PidHeading(Unicycle())
    singles = [PidHeading(Unicycle()) for _ in range(6)]
    for k in range(5):
        u, s = batch.control(x, 0.1 * k, CIRCLE, dt=0.1)
        for i, c in enumerate(singles):
            ui, si = c.control(x[i], 0.1 * k, CIRCLE, dt=0.1)
            assert np.array_equal(u[i], ui) and s[i] == si
    assert batch.n_rows == 6
    np.testing.assert_array_equal(batch.integral, [c.integral[0] for c in singles])
    np.testing.assert_array_equal(batch.prev_error, [c.prev_error[0] for c in singles])


def test_pid_memory_advances_and_resets() -> None:
    pid = PidHeading(Unicycle(), kp=0.0, ki=1.0, kd=0.0, i_max=10.0)
    x = np.zeros(3)
    # The reference at t=0 is (2, 0): heading error 0. Use a point behind to get a constant error.
    ref = Circle(1.0, 1e-9, center=(0.0, 1.0), phase=np.pi / 2)  # ~(0, 2): error pi/2
    u1, _ = pid.control(x, 0.0, ref, dt=0.1)
    u2, _ = pid.control(x, 0.0, ref, dt=0.1)
    assert u2[1] == pytest.approx(2 * u1[1])
    assert pid.integral[0] == pytest.approx(2 * 0.1 * np.pi / 2)
    pid.reset()
    assert pid.n_rows == 0
    u3, _ = pid.control(x, 0.0, ref, dt=0.1)
    assert np.array_equal(u3, u1)


def test_pid_row_count_is_fixed_until_reset() -> None:
    pid = PidHeading(Unicycle())
    pid.control(np.zeros((4, 3)), 0.0, CIRCLE)
    with raises_exactly(ShapeError, "4 row(s)", "got 3", "reset()"):
        pid.control(np.zeros((3, 3)), 0.0, CIRCLE)
    with raises_exactly(ShapeError, "4 row(s)", "got 1"):
        pid.control(np.zeros(3), 0.0, CIRCLE)
    assert pid.n_rows == 4
    pid.reset()
    u, _ = pid.control(np.zeros((3, 3)), 0.0, CIRCLE)
    assert u.shape == (3, 2) and pid.n_rows == 3
    # (3,) and (1, 3) share one row of memory
    one = PidHeading(Unicycle())
    one.control(np.zeros(3), 0.0, CIRCLE)
    one.control(np.zeros((1, 3)), 0.0, CIRCLE)
    assert one.n_rows == 1


@pytest.mark.parametrize(
    "bad_call",
    [
        lambda c: c.control(np.array([[0.0, 0.0, np.nan]] * 2), 0.1, CIRCLE),
        lambda c: c.control(np.zeros((2, 3)), np.nan, CIRCLE),
        lambda c: c.control(np.zeros((2, 3)), 0.1, CIRCLE, dt=0.0),
        lambda c: c.control(np.zeros((2, 3)), 0.1, CIRCLE, dt=np.inf),
        lambda c: c.control(np.zeros((2, 3)), 0.1, "circle"),
        lambda c: c.control(np.zeros((2, 2)), 0.1, CIRCLE),
        lambda c: c.control(np.zeros((2, 3), dtype=np.complex64), 0.1, CIRCLE),
        lambda c: c.control(np.zeros((5, 3)), 0.1, CIRCLE),
    ],
)
def test_pid_failed_call_leaves_memory_unchanged(bad_call: Any) -> None:
    x = np.array([[0.0, 0.0, 0.3], [1.0, -1.0, 2.0]])
    pid = PidHeading(Unicycle())
    twin = PidHeading(Unicycle())
    pid.control(x, 0.0, CIRCLE)
    twin.control(x, 0.0, CIRCLE)
    before = (pid.integral.copy(), pid.prev_error.copy())
    with pytest.raises(nonholo.NonholoError):
        bad_call(pid)
    assert np.array_equal(pid.integral, before[0]) and np.array_equal(pid.prev_error, before[1])
    # The next good call behaves exactly as on a controller that never saw the failure.
    a = pid.control(x, 0.01, CIRCLE)
    b = twin.control(x, 0.01, CIRCLE)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


# ---- validation of control, for both laws ----


def test_control_rejects_bad_inputs(controller: Any) -> None:
    with raises_exactly(ShapeError, "`x`", "(3,) or (N, 3)", "(2,)"):
        controller.control(np.zeros(2), 0.0, CIRCLE)
    with raises_exactly(ShapeError, "`x`", "bool"):
        controller.control(np.zeros(3, dtype=bool), 0.0, CIRCLE)
    with raises_exactly(ParameterError, "`x`", "NaN"):
        controller.control(np.array([np.inf, 0.0, 0.0]), 0.0, CIRCLE)
    with raises_exactly(ParameterError, "`t`"):
        controller.control(np.zeros(3), np.inf, CIRCLE)
    with raises_exactly(ParameterError, "`dt`"):
        controller.control(np.zeros(3), 0.0, CIRCLE, dt=-1.0)
    with raises_exactly(UnsupportedError, "`reference`", "Circle"):
        controller.control(np.zeros(3), 0.0, Unicycle())
    with raises_exactly(ShapeError, "`x`"):
        FeedbackLinearization(Unicycle()).lookahead_point(np.zeros(4))


def test_controllers_accept_any_model_and_every_reference(reference: Any) -> None:
    for model in (Unicycle(), DiffDrive()):
        for c in (FeedbackLinearization(model), PidHeading(model)):
            u, _ = c.control(np.zeros((3, 3)), 0.5, reference)
            assert np.isfinite(u).all()
            if isinstance(model, DiffDrive):
                assert (np.abs(model.wheel_speeds(u)) <= model.wheel_speed_max + 1e-9).all()


def test_mpc_apf_from_python_avoids_the_obstacle_of_the_builtin() -> None:
    """The MPC + APF supervisor built in Python, run with simulate among the built-in's obstacle,
    equals the scenario file's run (one spec) and keeps clear of the obstacle."""
    sc = nonholo.load_scenario("mpc-apf-circle")
    spec = sc.to_dict()
    entry = spec["controllers"][0]
    law = nonholo.MpcApf.from_dict({k: v for k, v in entry.items() if k != "name"})  # `name`: a label
    model = nonholo.Unicycle.from_dict(spec["plant"])
    reference = nonholo.Circle.from_dict(spec["reference"])
    field = nonholo.ObstacleField([nonholo.Obstacle.from_dict(o) for o in spec["obstacles"]])
    x0 = np.asarray(sc.starts, dtype=float).reshape(-1, 3)[:1]
    traj = nonholo.simulate(
        model,
        law,
        reference,
        x0,
        dt=spec["dt"],
        duration=spec["duration"],
        integrator=spec.get("integrator", "rk4"),
        obstacles=field,
        robot_radius=spec.get("robot_radius", 0.0),
    )
    assert traj.contacts is not None and traj.contacts["collisions"][0] == 0
    assert traj.contacts["min_clearance"][0] > 0.0
    assert 2 in set(np.unique(traj.mode))  # an AVOID episode happened
    result = sc.run()
    ours = next(r for r in result.runs if r.robot == 0)
    np.testing.assert_array_equal(result.trajectories[ours.controller].x[:, 0], traj.x[:, 0])


def test_mpc_apf_explicit_law_needs_a_bounded_input_box() -> None:
    free = nonholo.Unicycle()  # infinite limits
    law = nonholo.MpcApf(free)
    with pytest.raises(nonholo.ParameterError, match="u_min"):
        nonholo.simulate(free, law, nonholo.Circle(1.5, 0.3), [1.5, 0.0, 1.6], dt=0.02, steps=2)
    online = nonholo.MpcApf(free, track_law="online")
    with pytest.raises(nonholo.ParameterError, match="u_min"):
        nonholo.simulate(free, online, nonholo.Circle(1.5, 0.3), [1.5, 0.0, 1.6], dt=0.02, steps=2)
