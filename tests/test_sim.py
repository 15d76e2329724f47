"""simulate, BatchSim and Trajectory: shapes, determinism, metrics, validation."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import nonholo
from conftest import assert_releases_the_gil, raises_exactly, random_states
from nonholo import (
    BatchSim,
    Circle,
    DiffDrive,
    FeedbackLinearization,
    ParameterError,
    PidHeading,
    ShapeError,
    Trajectory,
    Unicycle,
    UnsupportedError,
    simulate,
)

CIRCLE = Circle(2.0, 0.5)
METRIC_KEYS = {
    "rms_ex", "rms_ey", "mae_ex", "mae_ey", "mse_ex", "mse_ey", "max_ex", "max_ey",
    "final_error", "max_error", "settling_time", "reach_time",
    "rms_v", "mae_v", "mse_v", "max_v", "rms_omega", "mae_omega", "mse_omega", "max_omega",
    "control_effort", "delta_u_rms", "halted", "min_clearance", "collisions", "time_in_collision",
}  # fmt: skip


def _check_layout(tr: Trajectory, steps: int, n: int) -> None:
    expected = {
        "t": ((steps + 1,), np.float64),
        "x": ((steps + 1, n, 3), np.float64),
        "u": ((steps, n, 2), np.float64),
        "status": ((steps, n), np.uint8),
        "err": ((steps + 1, n, 2), np.float64),
        "reference": ((steps + 1, 2), np.float64),
    }
    for name, (shape, dtype) in expected.items():
        a = getattr(tr, name)
        assert isinstance(a, np.ndarray), name
        assert a.shape == shape, (name, a.shape, shape)
        assert a.dtype == dtype, (name, a.dtype)
        assert a.flags.c_contiguous, name
    assert tr.n_envs == n and tr.n_steps == steps and len(tr) == steps + 1
    assert tr.state_names == ["x", "y", "theta"] and tr.input_names == ["v", "omega"]
    assert isinstance(tr.dt, float) and isinstance(tr.halts, list)


@pytest.mark.parametrize("n", [1, 3])
def test_trajectory_layout(n: int, rng: np.random.Generator) -> None:
    x0 = random_states(rng, n)
    tr = simulate(Unicycle(), FeedbackLinearization(Unicycle()), CIRCLE, x0, steps=50)
    _check_layout(tr, 50, n)
    np.testing.assert_array_equal(tr.x[0], x0)
    np.testing.assert_allclose(tr.t, np.arange(51) * 0.01, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(tr.reference, CIRCLE.sample(tr.t)[0])
    assert tr.halts == [] and tr.dt == 0.01
    assert "Trajectory(n_envs=" in repr(tr)


def test_one_dimensional_x0_is_one_environment() -> None:
    tr = simulate(Unicycle(), PidHeading(Unicycle()), CIRCLE, np.array([0.0, 0.0, 0.0]), duration=0.5)
    _check_layout(tr, 50, 1)


def test_err_is_reference_minus_tracked_point() -> None:
    fl = FeedbackLinearization(Unicycle(), lookahead=0.2)
    tr = simulate(Unicycle(), fl, CIRCLE, np.zeros((2, 3)), steps=30)
    lp = fl.lookahead_point(tr.x.reshape(-1, 3)).reshape(31, 2, 2)
    np.testing.assert_allclose(tr.err, tr.reference[:, None, :] - lp, atol=1e-15)
    pid = simulate(Unicycle(), PidHeading(Unicycle()), CIRCLE, np.zeros((2, 3)), steps=30)
    np.testing.assert_allclose(pid.err, pid.reference[:, None, :] - pid.x[:, :, :2], atol=1e-15)


def test_fl_closed_loop_converges() -> None:
    x0 = np.array([[2.5, 0.0, 1.0], [0.0, 0.0, 0.0], [-1.0, 2.0, 3.0]])
    tr = simulate(Unicycle(), FeedbackLinearization(Unicycle()), CIRCLE, x0, duration=20.0)
    assert np.linalg.norm(tr.err[-1], axis=1).max() < 1e-3
    m = tr.metrics()
    assert (m["final_error"] < 1e-3).all()


def test_simulate_equals_a_python_loop_bit_for_bit() -> None:
    plant = Unicycle(v_min=-1.0, v_max=1.0, omega_max=1.5)
    ctrl = FeedbackLinearization(Unicycle())  # controller model differs from the plant
    x = np.array([[2.5, 0.0, 1.0], [0.0, -1.0, 2.0]])
    tr = simulate(plant, ctrl, CIRCLE, x, steps=100, integrator="rk4")
    for k in range(100):
        assert np.array_equal(tr.x[k], x)
        u, s = ctrl.control(x, k * 0.01, CIRCLE, dt=0.01)
        u, clipped = plant.saturate(u)
        assert np.array_equal(tr.u[k], u)
        assert np.array_equal(tr.status[k], np.where(clipped & (s == 0), 1, s))
        x = plant.step(x, u, 0.01, "rk4")
    assert np.array_equal(tr.x[100], x)


@pytest.mark.parametrize("make_ctrl", [lambda m: FeedbackLinearization(m), lambda m: PidHeading(m)])
@pytest.mark.parametrize("integrator", ["euler", "rk4", "exact"])
def test_parallel_equals_serial_bit_for_bit(
    make_ctrl: Any, integrator: str, rng: np.random.Generator
) -> None:
    model = DiffDrive()
    x0 = random_states(rng, 700)  # several rayon chunks
    kw: dict[str, Any] = {"steps": 40, "integrator": integrator}
    par = simulate(model, make_ctrl(model), CIRCLE, x0, parallel=True, **kw)
    ser = simulate(model, make_ctrl(model), CIRCLE, x0, parallel=False, **kw)
    for name in ("t", "x", "u", "status", "err", "reference"):
        assert np.array_equal(getattr(par, name), getattr(ser, name)), name


def test_batch_equals_single_runs(rng: np.random.Generator) -> None:
    x0 = random_states(rng, 5)
    ctrl = PidHeading(Unicycle())
    batch = simulate(Unicycle(), ctrl, CIRCLE, x0, steps=60)
    for i in range(5):
        one = simulate(Unicycle(), ctrl, CIRCLE, x0[i], steps=60)
        assert np.array_equal(batch.x[:, i], one.x[:, 0])
        assert np.array_equal(batch.u[:, i], one.u[:, 0])


def test_simulate_does_not_touch_the_controller_memory() -> None:
    pid = PidHeading(Unicycle())
    pid.control(np.zeros((2, 3)), 0.0, CIRCLE)
    before = pid.integral.copy()
    a = simulate(Unicycle(), pid, CIRCLE, np.zeros((4, 3)), steps=20)
    b = simulate(Unicycle(), PidHeading(Unicycle()), CIRCLE, np.zeros((4, 3)), steps=20)
    assert np.array_equal(pid.integral, before) and pid.n_rows == 2
    assert np.array_equal(a.x, b.x)


def test_stride_thins_the_record() -> None:
    x0 = np.array([[2.5, 0.0, 1.0]])
    full = simulate(Unicycle(), FeedbackLinearization(Unicycle()), CIRCLE, x0, steps=100)
    thin = simulate(Unicycle(), FeedbackLinearization(Unicycle()), CIRCLE, x0, steps=100, stride=10)
    _check_layout(thin, 10, 1)
    assert thin.dt == pytest.approx(0.1)
    assert np.array_equal(thin.x, full.x[::10])
    assert np.array_equal(thin.t, full.t[::10])
    assert np.array_equal(thin.u, full.u[9::10])


def test_duration_and_steps() -> None:
    args = (Unicycle(), FeedbackLinearization(Unicycle()), CIRCLE, np.zeros(3))
    assert simulate(*args, duration=1.0, dt=0.02).n_steps == 50
    assert simulate(*args, duration=0.0).n_steps == 0
    assert simulate(*args, steps=0).x.shape == (1, 1, 3)
    with raises_exactly(ParameterError, "`steps` or `duration`"):
        simulate(*args)
    with raises_exactly(ParameterError, "not both"):
        simulate(*args, steps=10, duration=1.0)
    with raises_exactly(ParameterError, "`duration`"):
        simulate(*args, duration=-1.0)
    with raises_exactly(ParameterError, "`duration`"):
        simulate(*args, duration=np.nan)
    with raises_exactly(ParameterError, "`steps`"):
        simulate(*args, steps=-1)
    with raises_exactly(ParameterError, "`stride`"):
        simulate(*args, steps=10, stride=0)
    with raises_exactly(ParameterError, "`dt`"):
        simulate(*args, steps=10, dt=0.0)
    with raises_exactly(ParameterError, "`integrator`"):
        simulate(*args, steps=10, integrator="rk45")


def test_simulate_validates_objects_and_x0() -> None:
    m, c = Unicycle(), FeedbackLinearization(Unicycle())
    with raises_exactly(UnsupportedError, "`model`"):
        simulate(c, c, CIRCLE, np.zeros(3), steps=1)
    with raises_exactly(UnsupportedError, "`controller`"):
        simulate(m, m, CIRCLE, np.zeros(3), steps=1)
    with raises_exactly(UnsupportedError, "`reference`"):
        simulate(m, c, m, np.zeros(3), steps=1)
    with raises_exactly(ShapeError, "`x0`", "(3,) or (N, 3)", "(2, 2)"):
        simulate(m, c, CIRCLE, np.zeros((2, 2)), steps=1)
    with raises_exactly(ShapeError, "`x0`", "complex64"):
        simulate(m, c, CIRCLE, np.zeros(3, dtype=np.complex64), steps=1)
    with raises_exactly(ParameterError, "`x0[1]`"):
        simulate(m, c, CIRCLE, np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]]), steps=1)


def test_halted_environment_is_reported_not_raised() -> None:
    # Starts so far out that the tracking error overflows: the law cannot be evaluated. (A
    # reference that fast, Circle(1e308, 10), is now refused by the world bound.)
    m = Unicycle()
    x0 = np.array([[1.5e308, 0.0, 0.0], [-1.5e308, 0.0, 0.0]])
    tr = simulate(m, FeedbackLinearization(m), Circle(1.0, 10.0), x0, steps=5)
    assert [h[:2] for h in tr.halts] == [(0, 0), (1, 0)]
    assert "NaN or infinity" in tr.halts[0][2]
    assert (tr.status == 5).all()
    assert (tr.u == 0).all()
    np.testing.assert_array_equal(tr.x[-1], x0)
    np.testing.assert_array_equal(tr.metrics()["halted"], [1.0, 1.0])


# ---- BatchSim ----


def test_batchsim_continues_where_it_stopped(rng: np.random.Generator) -> None:
    x0 = random_states(rng, 4)
    ctrl = PidHeading(Unicycle())
    sim = BatchSim(Unicycle(), ctrl, CIRCLE, x0, dt=0.02, integrator="exact", parallel=False)
    assert sim.n_envs == 4 and sim.time == 0.0 and sim.dt == 0.02
    assert sim.integrator == "exact" and sim.parallel is False and sim.model == Unicycle()
    np.testing.assert_array_equal(sim.states, x0)
    a = sim.rollout(30)
    assert sim.time == pytest.approx(0.6)
    b = sim.rollout(20, stride=2)
    _check_layout(b, 10, 4)
    np.testing.assert_array_equal(sim.states, b.x[-1])
    whole = BatchSim(Unicycle(), ctrl, CIRCLE, x0, dt=0.02, integrator="exact").rollout(50)
    assert np.array_equal(whole.x[:31], a.x)
    assert np.array_equal(whole.x[30::2], b.x)
    assert np.array_equal(whole.u[30:].reshape(10, 2, 4, 2)[:, 1], b.u)
    assert "BatchSim(" in repr(sim)


def test_batchsim_validation() -> None:
    m, c = Unicycle(), FeedbackLinearization(Unicycle())
    with raises_exactly(ParameterError, "`dt`"):
        BatchSim(m, c, CIRCLE, np.zeros(3), dt=-1.0)
    with raises_exactly(ShapeError, "`x0`"):
        BatchSim(m, c, CIRCLE, np.zeros(4))
    sim = BatchSim(m, c, CIRCLE, np.zeros((2, 3)))
    with raises_exactly(ParameterError, "`stride`"):
        sim.rollout(10, stride=0)
    with raises_exactly(ParameterError, "`steps`"):
        sim.rollout(-5)
    with raises_exactly(ParameterError, "too large"):
        sim.rollout(10**12)
    assert sim.time == 0.0  # failed calls did not advance it
    np.testing.assert_array_equal(sim.states, np.zeros((2, 3)))


# ---- Trajectory and metrics ----


def test_metrics_keys_and_shapes() -> None:
    tr = simulate(Unicycle(), PidHeading(Unicycle()), CIRCLE, np.zeros((3, 3)), duration=5.0)
    m = tr.metrics()
    assert set(m) == METRIC_KEYS
    for k, v in m.items():
        assert isinstance(v, np.ndarray) and v.shape == (3,) and v.dtype == np.float64, k
    np.testing.assert_allclose(m["rms_ex"], np.sqrt((tr.err[:, :, 0] ** 2).mean(axis=0)))
    np.testing.assert_allclose(m["max_v"], np.abs(tr.u[:, :, 0]).max(axis=0))
    np.testing.assert_allclose(m["final_error"], np.linalg.norm(tr.err[-1], axis=1))
    assert (m["halted"] == 0).all()
    assert nonholo.trajectory_metrics(tr, 0.05).keys() == m.keys()


def test_settling_threshold() -> None:
    x0 = np.array([3.0, 0.0, 0.0])
    tr = simulate(Unicycle(), FeedbackLinearization(Unicycle()), CIRCLE, x0, duration=10.0)
    loose = tr.metrics(settle_threshold=1.0)["settling_time"]
    tight = tr.metrics(settle_threshold=1e-3)["settling_time"]
    assert loose[0] < tight[0] < 10.0
    assert tr.metrics(settle_threshold=1e-30)["settling_time"][0] == np.inf
    for bad in (0.0, -1.0, np.nan):
        with raises_exactly(ParameterError, "`settle_threshold`"):
            tr.metrics(settle_threshold=bad)


def test_trajectory_built_by_hand() -> None:
    t = np.array([0.0, 0.5, 1.0])
    x = np.zeros((3, 1, 3))
    u = np.ones((2, 1, 2))
    status = np.zeros((2, 1), dtype=np.uint8)
    err = np.array([[[3.0, 4.0]], [[0.0, 0.0]], [[0.0, 0.0]]])
    ref = np.zeros((3, 2))
    tr = Trajectory(t, x, u, status, err, ref, 0.5, ["x", "y", "theta"], ["v", "omega"])
    m = tr.metrics(settle_threshold=0.1)
    assert m["max_error"][0] == 5.0 and m["final_error"][0] == 0.0
    assert m["settling_time"][0] == 0.5
    with raises_exactly(ShapeError, "`u`", "(2, 1, 2)"):
        Trajectory(t, x, np.ones((3, 1, 2)), status, err, ref, 0.5, ["x", "y", "theta"], ["v", "omega"])
    with raises_exactly(ShapeError, "`status`", "uint8"):
        Trajectory(t, x, u, status.astype(np.int64), err, ref, 0.5, ["x", "y", "theta"], ["v", "omega"])
    with raises_exactly(ShapeError, "`input_names`"):
        Trajectory(t, x, u, status, err, ref, 0.5, ["x", "y", "theta"], ["v"])
    # A trajectory whose arrays were replaced badly is refused by the metrics, not a crash.
    tr.err = np.zeros((2, 1, 2))
    with raises_exactly(ShapeError, "`trajectory.err`", "(3, 1, 2)"):
        tr.metrics()


def test_package_docstring_example() -> None:
    import doctest

    failures, tried = doctest.testmod(nonholo, verbose=False)
    assert tried > 0 and failures == 0


@pytest.mark.parametrize("parallel", [True, False])
def test_rollouts_release_the_gil(parallel: bool) -> None:
    """While a long rollout runs in a thread, this thread keeps running Python code (the rollout
    grows until it lasts long enough to observe)."""
    m = Unicycle()

    def rollout(steps: int) -> None:
        simulate(
            m,
            FeedbackLinearization(m),
            CIRCLE,
            np.zeros((4000, 3)),
            steps=steps,
            stride=100,
            parallel=parallel,
        )

    assert_releases_the_gil(rollout, (1000, 4000, 16000))
