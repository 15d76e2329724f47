"""Nonlinear MPC from Python: the benchmark course in ``simulate``, stepping by hand, plans,
settings errors, specs (docs/nmpc.md)."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

import nonholo
from conftest import raises_exactly
from nonholo import Diamond, Nmpc, Obstacle, ObstacleField, ParameterError, ShapeError, Unicycle

# The benchmark course (nonholo_mpc::nmpc::course): a diamond of half-diagonal 3 m, one lap in
# 40 s at constant speed, six discs whose centres sit 0.40-0.50 m off the path.
SPOTS = [
    (0, 0.3, 0.45, 0.4),
    (0, 0.75, -0.4, 0.3),
    (1, 0.5, 0.5, 0.5),
    (2, 0.4, -0.45, 0.45),
    (3, 0.3, 0.4, 0.35),
    (3, 0.75, -0.5, 0.5),
]
START = [3.0, 0.0, 3 * np.pi / 4]


def course() -> tuple[Diamond, ObstacleField]:
    v = np.array([[3.0, 0.0], [0.0, 3.0], [-3.0, 0.0], [0.0, -3.0]])
    obstacles = []
    for e, f, off, r in SPOTS:
        a, b = v[e], v[(e + 1) % 4]
        mid = (a + b) / 2
        p = a + f * (b - a) + off * mid / np.linalg.norm(mid)
        obstacles.append(Obstacle.circle(r, p))
    return Diamond(3.0, 2 * np.pi / 40, timing="constant_speed"), ObstacleField(obstacles)


def test_the_benchmark_course_in_simulate_keeps_the_margin() -> None:
    diamond, field = course()
    law = Nmpc(Unicycle())
    tr = nonholo.simulate(
        Unicycle(), law, diamond, START, dt=0.05, steps=800, obstacles=field, robot_radius=0.2
    )
    contacts = tr.contacts
    assert contacts is not None
    assert int(contacts["collisions"][0]) == 0
    assert float(contacts["min_clearance"][0]) >= law.margin - 1e-3
    # Tracking: the position RMS over the lap (the detours around the discs included).
    ref = diamond.sample(tr.t)[0]
    rms = float(np.sqrt(np.mean(np.sum((tr.x[:, 0, :2] - ref) ** 2, axis=1))))
    assert rms < 0.25
    assert (
        np.all(np.isfinite(tr.u))
        and np.all(np.abs(tr.u[..., 0]) <= 1.0)
        and np.all(np.abs(tr.u[..., 1]) <= 2.0)
    )
    # Statuses: no fallback on this course.
    assert not np.any(np.isin(tr.status, [2, 4]))


def test_stepping_by_hand_gives_the_plan_and_the_outcome() -> None:
    diamond, field = course()
    law = Nmpc(Unicycle(), max_sqp_iter=1)
    u, status = law.control(START, 0.0, diamond, obstacles=field)
    assert u.shape == (2,) and int(status) == 0
    states, inputs = law.plan()
    assert states.shape == (21, 3) and inputs.shape == (20, 2)
    np.testing.assert_array_equal(states[0], START)
    np.testing.assert_array_equal(inputs[0], u)
    info = law.info()
    assert info["status"] in ("solved", "budget") and info["sqp_iterations"] == 1
    assert info["max_slack"] <= 1e-4 and info["solve_time"] > 0
    # Every predicted disc keeps the margin at its stage's time.
    d = field.signed_distance(states[1:, :2], 0.2, 0.0)
    assert np.all(np.asarray(d) >= 0.1 - 1e-3)
    assert law.n_rows == 1
    with raises_exactly(ShapeError, "1 row(s)", "got 2", "reset()"):
        law.control([START, START], 0.05, diamond, obstacles=field)
    with raises_exactly(ParameterError, "row 3"):
        law.plan(3)
    law.reset()
    assert law.n_rows == 0
    with raises_exactly(ParameterError, "call control() first"):
        law.info()


def test_bad_settings_are_typed_errors() -> None:
    with raises_exactly(ParameterError, "horizon"):
        Nmpc(Unicycle(), horizon=0)
    with raises_exactly(ParameterError, "horizon"):
        Nmpc(Unicycle(), horizon=10**9)
    with raises_exactly(ParameterError, "r"):
        Nmpc(Unicycle(), r=(0.0, 1.0))
    with raises_exactly(ParameterError, "qp_solver"):
        Nmpc(Unicycle(), qp_solver="riccati", du_max=(0.1, 0.1))
    with pytest.raises(ShapeError):
        Nmpc(Unicycle(), q=(1.0, 2.0))
    with pytest.raises(ParameterError):
        Nmpc(Unicycle(), margin=float("nan"))


def test_the_spec_round_trips_and_a_batch_equals_single_runs() -> None:
    law = Nmpc(Unicycle(), horizon=10, du_max=(0.2, 0.4), qp_solver="clarabel")
    assert law.to_dict()["kind"] == "nmpc" and law.du_max == (0.2, 0.4)
    assert Nmpc.from_dict(law.to_dict()) == law
    assert pickle.loads(pickle.dumps(law)) == law
    diamond, field = course()
    starts = np.array([START, [3.1, -0.1, 2.2]])
    kw = dict(dt=0.05, steps=40, obstacles=field, robot_radius=0.2)
    both = nonholo.simulate(Unicycle(), Nmpc(Unicycle()), diamond, starts, **kw)
    for e in range(2):
        one = nonholo.simulate(Unicycle(), Nmpc(Unicycle()), diamond, starts[e], **kw)
        np.testing.assert_array_equal(both.x[:, e], one.x[:, 0])


def test_an_obstacle_of_unknown_motion_is_avoided_from_its_observed_positions() -> None:
    line = nonholo.Waypoints([[0.0, 0.0], [8.0, 0.0]], [0.0, 20.0], smooth=False)
    crossing = Obstacle.circle(0.3, motion=nonholo.Motion.constant_velocity([2.0, -1.5], [0.0, 0.3]))
    field = ObstacleField([crossing])
    law = Nmpc(Unicycle(), prediction={"kind": "constant_velocity", "window": 0.5, "growth": 0.1})
    assert law.prediction == {"kind": "constant_velocity", "window": 0.5, "growth": 0.1}
    tr = nonholo.simulate(
        Unicycle(), law, line, [0.0, 0.0, 0.0], dt=0.05, steps=300, obstacles=field, robot_radius=0.2
    )
    assert tr.contacts is not None
    assert int(tr.contacts["collisions"][0]) == 0
    assert float(tr.contacts["min_clearance"][0]) >= 0.1 - 1e-3
    assert tr.x[-1, 0, 0] > 5.0
    with raises_exactly(ParameterError, "prediction.window"):
        Nmpc(Unicycle(), prediction={"kind": "constant_velocity", "window": 0.0, "growth": 0.1})


def test_an_obstacle_centred_on_the_path_is_passed() -> None:
    line = nonholo.Waypoints([[0.0, 0.0], [8.0, 0.0]], [0.0, 20.0], smooth=False)
    field = ObstacleField([Obstacle.circle(0.4, [2.0, 0.0])])
    kw = dict(dt=0.05, steps=400, obstacles=field, robot_radius=0.2)
    stuck = nonholo.simulate(Unicycle(), Nmpc(Unicycle(), escape=False), line, [0.0, 0.0, 0.0], **kw)
    assert abs(stuck.x[-1, 0, 0] - 1.3) < 1e-3
    tr = nonholo.simulate(Unicycle(), Nmpc(Unicycle()), line, [0.0, 0.0, 0.0], **kw)
    assert tr.contacts is not None and float(tr.contacts["min_clearance"][0]) >= 0.1 - 1e-3
    assert tr.x[-1, 0, 0] > 7.9 and abs(tr.x[-1, 0, 1]) < 0.01


def test_the_safety_filter_keeps_fl_clear_of_obstacles_on_the_path() -> None:
    line = nonholo.Waypoints([[0.0, 0.0], [6.0, 0.0]], [0.0, 12.0], smooth=False)
    field = ObstacleField([Obstacle.circle(0.3, [2.0, 0.05]), Obstacle.box((0.2, 0.2), [4.0, -0.1])])
    model = Unicycle(-1.0, 1.0, 2.0)
    fl = nonholo.FeedbackLinearization(model)
    kw = dict(dt=0.02, steps=700, obstacles=field, robot_radius=0.2)
    bare = nonholo.simulate(model, fl, line, [0.0, 0.0, 0.0], **kw)
    assert bare.contacts is not None and int(bare.contacts["collisions"][0]) > 0
    safe = nonholo.SafetyFilter(fl)
    tr = nonholo.simulate(model, safe, line, [0.0, 0.0, 0.0], **kw)
    assert tr.contacts is not None and int(tr.contacts["collisions"][0]) == 0
    assert np.any(tr.mode == 1) and np.any(tr.mode == 0)
    assert safe.inner == fl and nonholo.SafetyFilter.from_dict(safe.to_dict()) == safe
    assert pickle.loads(pickle.dumps(safe)) == safe
    u, _ = safe.control([1.4, 0.0, 0.0], 4.0, line, obstacles=field)  # FL drives into the disc
    assert u.shape == (2,) and safe.intervened()
    with raises_exactly(ParameterError, "margin"):
        nonholo.SafetyFilter(fl, margin=-1.0)


def test_the_spherical_nmpc_avoids_the_moving_disc_through_the_torque_layer() -> None:
    """Model O on the paper's spiral with the crossing disc (its motion not given to the NMPC),
    the NMPC inside the torque layer: no contact, the margin kept, the spiral tracked; the
    same law on the velocity plant by hand gives (5,)-state plans."""
    spiral = nonholo.Spiral(1.0, 0.15, 2 * np.pi / 30)
    disc = Obstacle.circle(
        0.45,
        motion=nonholo.Motion.constant_velocity(
            [-2.0652475842498525, 1.845798706418925], [0.4, -0.3], t0=12.0
        ),
    )
    robot = nonholo.SphericalRobot("level", "velocity")
    law = nonholo.SphericalNmpc(
        robot,
        robot_radius=0.15,
        margin=0.05,
        prediction={"kind": "constant_velocity", "window": 0.5, "growth": 0.1},
    )
    # The spherical model's defaults, shown by the getters (R = 0.15 m).
    assert law.q == (10.0, 10.0, 0.0, 0.0, 0.0) and law.r == pytest.approx((0.0225, 0.0225))
    assert law.u_max == pytest.approx((20.0, 20.0))
    cascade = nonholo.TorqueCascade(law)
    plant = nonholo.SphericalRobot("level", "torque")
    tr = nonholo.simulate(
        plant,
        cascade,
        spiral,
        [3.0, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        dt=0.005,
        duration=20.0,
        obstacles=ObstacleField([disc]),
        robot_radius=0.15,
    )
    assert tr.contacts["collisions"][0] == 0
    assert tr.contacts["min_clearance"][0] >= 0.05 - 1e-3
    assert np.isfinite(tr.u).all() and (tr.status <= 1).all()
    err = np.hypot(*tr.err[-400:, 0].T)  # the last 2 s: back on the spiral
    assert err.max() < 0.02
    # By hand, on the velocity plant: the plan has the 5 configuration states.
    u, status = law.control([3.0, -2.0, 0.0, 0.0, 0.0], 0.0, spiral)
    states, inputs = law.plan()
    assert states.shape == (21, 5) and inputs.shape == (20, 2) and status == 0
    assert np.all(np.abs(u) <= 20.0 + 1e-12)
    assert law.info()["status"] in ("solved", "budget")
    # The cascade of an NMPC keeps memory: it is run in a simulation, not evaluated by hand.
    with raises_exactly(nonholo.UnsupportedError, "keeps memory"):
        cascade.control([3.0, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0, spiral)
    again = pickle.loads(pickle.dumps(cascade))
    assert again == cascade and again.to_dict()["law"]["kind"] == "spherical_nmpc"
    with raises_exactly(ParameterError, "q"):
        nonholo.SphericalNmpc(robot, q=(1.0, 1.0, 0.1))


def test_record_horizon_keeps_every_plan_and_draws_it(tmp_path: Path) -> None:
    """Per-step plans (what the demo animates): each plan starts at the measured state, the
    run keeps the margin, and the PNG / GIF are written."""
    from nonholo.horizon import animate_horizon, plot_horizon, record_horizon

    diamond, field = course()
    law = Nmpc(Unicycle(), max_sqp_iter=1)
    rec = record_horizon(law, Unicycle(), diamond, START, steps=60, obstacles=field, robot_radius=0.2)
    assert rec.plans.shape == (60, 21, 3) and rec.x.shape == (61, 3) and rec.u.shape == (60, 2)
    np.testing.assert_array_equal(rec.plans[:, 0, :], rec.x[:-1])
    assert rec.collisions == 0 and rec.min_clearance >= 0.1 - 1e-3
    assert (rec.solve_time > 0).all() and set(rec.outcome) <= {"solved", "budget"}
    # The driven step is the plan's first predicted step (the model is the plant) up to the
    # linearisation error of the last QP's iterate (multiple shooting, one QP per step here).
    np.testing.assert_allclose(rec.plans[:, 1, :], rec.x[1:], atol=1e-4)
    with pytest.raises(ValueError, match="steps"):
        record_horizon(law, Unicycle(), diamond, START, steps=0)
    pytest.importorskip("matplotlib")
    drawn = [{"center": (2.418, 1.218), "radius": 0.4}]
    png = plot_horizon(rec, tmp_path / "h.png", reference=diamond, obstacles=drawn)
    gif = animate_horizon(rec, tmp_path / "h.gif", reference=diamond, obstacles=drawn, stride=20)
    assert png.stat().st_size > 1000 and gif.read_bytes()[:3] == b"GIF"
