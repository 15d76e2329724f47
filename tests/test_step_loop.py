"""The step-by-step loop of ``BatchSim`` (Gymnasium style): ``reset``, ``step(actions)``,
settable states, ``terminated`` / ``truncated``, and the exact conversion of float32 / integer
arrays. The loop driven by a controller's own ``control`` must equal the closed-loop rollout
bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import nonholo
from nonholo import (
    BatchSim,
    Circle,
    FeedbackLinearization,
    FlApf,
    Obstacle,
    ObstacleField,
    ParameterError,
    ShapeError,
    SphericalRobot,
    TaylorPredictive,
    Unicycle,
)

CIRCLE = Circle(radius=1.0, omega=0.5)


def _starts(n: int, seed: int = 3) -> np.ndarray:
    g = np.random.default_rng(seed)
    return np.column_stack([g.uniform(0.5, 1.5, n), g.uniform(-0.5, 0.5, n), g.uniform(-np.pi, np.pi, n)])


def _loop(sim: BatchSim, law, steps: int, **control) -> list[np.ndarray]:
    """Drives ``sim`` with ``law.control`` for ``steps`` steps; the states after each step."""
    out = []
    obs, _ = sim.reset()
    for _ in range(steps):
        u, _status = law.control(obs, sim.time, CIRCLE, sim.dt, **control)
        obs, info = sim.step(u)
        assert np.array_equal(info["u"], u)
        out.append(obs)
    return out


def test_a_policy_loop_equals_the_rollout_bit_for_bit() -> None:
    model, law, x0 = Unicycle(), FeedbackLinearization(Unicycle()), _starts(40)
    traj = BatchSim(model, law, CIRCLE, x0).rollout(150)
    states = _loop(BatchSim(model, law, CIRCLE, x0), law, 150)
    for k, x in enumerate(states):
        assert np.array_equal(x, traj.x[k + 1]), f"step {k}"


def test_a_policy_loop_among_obstacles_equals_the_rollout_and_reports_clearance() -> None:
    model = Unicycle()
    field = ObstacleField([Obstacle.circle(0.2, (1.0, 0.6)), Obstacle.circle(0.25, (-0.5, 1.0))])
    law = FlApf(model)
    x0 = _starts(25, seed=8)
    kw = {"obstacles": field, "robot_radius": 0.1}
    traj = BatchSim(model, law, CIRCLE, x0, **kw).rollout(200)
    sim = BatchSim(model, law, CIRCLE, x0, **kw)
    obs, info = sim.reset()
    assert np.array_equal(info["clearance"], traj.contacts["clearance"][0])
    for k in range(200):
        u, _ = law.control(obs, sim.time, CIRCLE, sim.dt, obstacles=field, robot_radius=0.1)
        obs, info = sim.step(u)
        assert np.array_equal(obs, traj.x[k + 1])
        assert np.array_equal(info["clearance"], traj.contacts["clearance"][k + 1])
        assert np.array_equal(info["terminated"], info["clearance"] <= 0.0)


def test_a_spherical_policy_loop_equals_the_rollout() -> None:
    robot = SphericalRobot("level", "velocity")
    law = TaylorPredictive(robot)
    x0 = np.array([[0.2, -0.1, 0.0, 0.0, 0.0], [1.1, 0.3, 0.2, -0.1, 0.05]])
    traj = BatchSim(robot, law, CIRCLE, x0).rollout(100)
    states = _loop(BatchSim(robot, law, CIRCLE, x0), law, 100)
    for k, x in enumerate(states):
        assert np.array_equal(x, traj.x[k + 1])


def test_agents_get_an_agent_axis_and_the_robot_clearance() -> None:
    model = Unicycle()
    law = FeedbackLinearization(model)
    x0 = np.array([[[1.0, 0.0, 0.0], [1.0, 0.5, 0.0]]] * 3)
    sim = BatchSim(model, [law, law], CIRCLE, x0, robot_radius=0.1)
    obs, info = sim.reset()
    assert obs.shape == (3, 2, 3) and info["robot_clearance"].shape == (3, 2)
    assert np.allclose(info["robot_clearance"], 0.5 - 0.2)
    obs, info = sim.step(np.zeros((3, 2, 2)))
    assert np.array_equal(obs, x0)  # zero input: nobody moves
    assert info["u"].shape == (3, 2, 2) and info["status"].shape == (3, 2)
    assert info["terminated"].shape == (3,) and not info["terminated"].any()
    with pytest.raises(ShapeError, match=r"\(3, 2, 2\)"):
        sim.step(np.zeros((3, 2)))


def test_driving_into_an_obstacle_terminates_that_environment_only() -> None:
    model = Unicycle()
    field = ObstacleField([Obstacle.circle(0.2, (0.6, 0.0))])
    x0 = np.array([[0.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    sim = BatchSim(model, FeedbackLinearization(model), CIRCLE, x0, obstacles=field, robot_radius=0.1)
    sim.reset()
    hit = None
    for k in range(100):
        _, info = sim.step(np.array([[0.5, 0.0], [0.5, 0.0]]))
        if info["terminated"][0]:
            hit = k
            break
    assert hit is not None and not info["terminated"][1]
    # The robot is stopped by the contact check at clearance <= 0: the robot disc reached the circle.
    assert info["clearance"][0] <= 0.0 < info["clearance"][1]
    assert sim.states[0, 0] == pytest.approx(0.6 - 0.3, abs=0.5 * sim.dt + 1e-12)


def test_saturation_and_truncation() -> None:
    model = Unicycle(v_max=0.5, omega_max=1.0)
    sim = BatchSim(model, FeedbackLinearization(model), CIRCLE, _starts(4))
    sim.max_steps = 3
    sim.reset()
    v_max = model.v_max
    for k in range(3):
        _, info = sim.step(np.full((4, 2), 100.0))
        assert info["truncated"].tolist() == [k == 2] * 4
        assert np.all(info["u"][:, 0] == v_max)
        assert set(info["status"].tolist()) == {nonholo.STATUS_NAMES.index("saturated")}
    sim.reset()
    _, info = sim.step(np.zeros((4, 2)))
    assert not info["truncated"].any()
    with pytest.raises(ParameterError, match="max_steps"):
        sim.max_steps = 0
    sim.max_steps = None
    assert sim.max_steps is None


def test_reset_returns_to_the_start_with_fresh_memory_and_reproducible_noise() -> None:
    model = Unicycle()
    x0 = _starts(6)
    sim = BatchSim(model, FeedbackLinearization(model), CIRCLE, x0)
    sim.rollout(20)
    obs, info = sim.reset()
    assert sim.time == 0.0 and info["t"] == 0.0 and np.array_equal(obs, x0)
    assert np.array_equal(sim.start_states, x0)
    sigma = [0.1, 0.1, 0.0]
    a, ia = sim.reset(seed=7, noise=sigma)
    b, ib = sim.reset(noise=sigma)  # the next episode: another draw
    c, ic = sim.reset(seed=7, noise=sigma)  # the same seed again: the first draw
    assert np.array_equal(a, c) and ia["seed"] == ic["seed"] != ib["seed"]
    assert not np.array_equal(a, b)
    assert np.array_equal(a[:, 2], x0[:, 2])  # a zero deviation keeps the heading
    assert 0.0 < np.abs(a[:, :2] - x0[:, :2]).max() < 0.6
    # A rollout after a reset equals a rollout of a fresh batch from the same states.
    sim.reset()
    fresh = BatchSim(model, FeedbackLinearization(model), CIRCLE, x0).rollout(30)
    assert np.array_equal(sim.rollout(30).x, fresh.x)


def test_bad_arguments_change_nothing() -> None:
    model = Unicycle()
    x0 = _starts(3)
    sim = BatchSim(model, FeedbackLinearization(model), CIRCLE, x0)
    sim.rollout(5)
    before, t = sim.states, sim.time
    bad = [
        (lambda: sim.step(np.zeros((3, 3))), ShapeError, "actions"),
        (lambda: sim.step(np.full((3, 2), np.nan)), ParameterError, "actions"),
        (lambda: sim.step(np.zeros((3, 2), dtype=bool)), ShapeError, "bool"),
        (lambda: sim.reset(noise=[0.1, 0.1]), ShapeError, "noise"),
        (lambda: sim.reset(noise=[-0.1, 0.1, 0.0]), ParameterError, "noise"),
        (lambda: sim.reset(states=np.full((3, 3), np.inf)), ParameterError, "states"),
        (lambda: sim.reset(states=x0, noise=[0.1, 0.0, 0.0]), ParameterError, "not both"),
        (lambda: setattr(sim, "states", np.zeros((2, 3))), ShapeError, "states"),
    ]
    for call, kind, text in bad:
        with pytest.raises(kind, match=text):
            call()
        assert np.array_equal(sim.states, before) and sim.time == t


def test_states_can_be_set() -> None:
    model = Unicycle()
    sim = BatchSim(model, FeedbackLinearization(model), CIRCLE, _starts(3))
    target = _starts(3, seed=11)
    sim.states = target
    assert np.array_equal(sim.states, target)
    obs, _ = sim.reset(states=target[::-1].copy())
    assert np.array_equal(obs, target[::-1]) and sim.time == 0.0


def test_float32_and_integer_arrays_convert_exactly_and_large_integers_are_refused() -> None:
    model = Unicycle()
    x0 = np.array([[1, 0, 0], [2, 1, 0]])  # integers: exact
    sim = BatchSim(model, FeedbackLinearization(model), CIRCLE, x0)
    assert sim.states.dtype == np.float64 and np.array_equal(sim.states, x0)
    u32 = np.array([[0.3, 0.1], [0.2, -0.4]], dtype=np.float32)
    a, _ = sim.step(u32)
    sim.reset()
    b, _ = sim.step(u32.astype(np.float64))
    assert np.array_equal(a, b)
    with pytest.raises(ParameterError, match="2\\^53"):
        sim.step(np.array([[2**53, 0], [0, 0]], dtype=np.int64))
    with pytest.raises(ParameterError, match="2\\^53"):
        sim.step(np.array([[2**64 - 1, 0], [0, 0]], dtype=np.uint64))
    sim.step(np.array([[10**9, 0], [0, 0]], dtype=np.int64))  # exact: accepted (then saturated)
    with pytest.raises(ParameterError, match="world bound"):  # exact, but beyond the world bound
        sim.step(np.array([[2**53 - 1, 0], [0, 0]], dtype=np.int64))
    with pytest.raises(ShapeError, match="complex"):
        sim.step(np.zeros((2, 2), dtype=np.complex128))
    with pytest.raises(ShapeError, match="dtype"):
        sim.step([["a", "b"], ["c", "d"]])


def test_every_array_argument_follows_the_same_conversion_rule() -> None:
    m = Unicycle()
    x, u = np.array([0.25, -0.5, 0.125]), np.array([0.5, 0.25])
    want = m.step(x, u, 0.01)
    for dx, du in [(np.float32, np.float16), (np.int8, np.uint16), (np.int64, np.float32)]:
        xi = x.astype(dx) if np.issubdtype(dx, np.floating) else np.array([0, -1, 0], dtype=dx)
        ui = u.astype(du) if np.issubdtype(du, np.floating) else np.array([1, 0], dtype=du)
        got = m.step(xi, ui, 0.01)
        assert np.array_equal(got, m.step(xi.astype(np.float64), ui.astype(np.float64), 0.01))
    assert np.array_equal(m.step(x.astype(np.float32), u.astype(np.float32), 0.01), want)
    # A list of Python ints is an integer array: the same rule.
    with pytest.raises(ParameterError, match="2\\^53"):
        m.step([2**60, 0, 0], u, 0.01)
    with pytest.raises(ShapeError, match="object"):
        m.step([2**70, 0, 0], u, 0.01)
