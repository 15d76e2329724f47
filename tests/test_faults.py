"""Fault injection (issue 13, "reliability"): every controller with a solver or a fallback, under
solvers limited to one iteration, infeasible constraint sets, a robot spawned inside an obstacle
and sensor dropouts, returns its documented fallback command and status: finite, inside its
box, never an exception for a solver fault (docs/mpc.md, docs/nmpc.md "Outcomes and fallback",
docs/scenarios.md, ``_native.pyi``).

The library has no state estimator: a dropped measurement reaches a controller as a NaN state,
which every ``control`` entry point refuses with a ``ParameterError`` naming ``x`` (DESIGN
"Errors"), and which ``BatchSim`` refuses in ``states =`` / ``step``. The one estimator inside a
controller, the NMPC's constant-velocity obstacle fit, is fed gaps, repeated and backward
times."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import nonholo
from conftest import raises_exactly
from nonholo import (
    BatchSim,
    Circle,
    Diamond,
    ExplicitMpc,
    FeedbackLinearization,
    FlApf,
    LinearMpc,
    Motion,
    MpcApf,
    Nmpc,
    Obstacle,
    ObstacleField,
    ParameterError,
    SafetyFilter,
    SphericalNmpc,
    SphericalRobot,
    Spiral,
    TaylorPredictive,
    TorqueCascade,
    Unicycle,
)

OK, SATURATED, SOLVER_MAX_ITER, INFEASIBLE, FALLBACK, HALTED = range(6)
assert nonholo.STATUS_NAMES[SOLVER_MAX_ITER] == "solver_max_iter"

# The linear MPC's problem (spec mpc-apf §13): the circle, a start off it.
MPC_REF = Circle(1.5, -0.3, phase=np.pi / 2)
MPC_X = np.array([-0.3, 1.2, 0.0])
MPC_LIMITS = Unicycle(0.0, 0.6, 1.2)
# The NMPC benchmark course's diamond and start (tests/test_nmpc.py).
DIAMOND = Diamond(3.0, 2 * np.pi / 40, timing="constant_speed")
NMPC_X = np.array([3.0, 0.0, 3 * np.pi / 4])
# A circle through the robot, for the obstacle faults.
CIRCLE = Circle(2.0, 0.3)
ON_X = np.array([2.0, 0.0, np.pi / 2])
# An obstacle centred on the robot, covering it.
ON_ROBOT = ObstacleField([Obstacle.circle(0.5, (2.0, 0.0))])
QP_SOLVERS = ["riccati", "clarabel"]


def _run_on_robot(law: Any) -> Any:
    """Two seconds of a unicycle under ``law`` from ``ON_X``, inside the disc ``ON_ROBOT``."""
    return nonholo.simulate(
        Unicycle(), law, CIRCLE, ON_X, dt=0.05, steps=40, obstacles=ON_ROBOT, robot_radius=0.2
    )


def in_box(u: np.ndarray, lo: Any, hi: Any) -> bool:
    u = np.asarray(u)
    return bool(np.all(np.isfinite(u)) and np.all(u >= np.asarray(lo)) and np.all(u <= np.asarray(hi)))


def limited_mpc(**kw: Any) -> LinearMpc:
    """A linear MPC whose only path is clarabel, limited to one iteration (the exact hot start
    and the dual active-set step answer before clarabel otherwise)."""
    return LinearMpc(max_iter=1, hot_start=False, active_set=False, **kw)


# ---- LinearMpc ----


def test_linear_mpc_one_iteration_uses_the_last_iterate_with_solver_max_iter() -> None:
    for polish in (True, False):
        m = limited_mpc(polish=polish)
        u, status = m.control(MPC_X, 0.0, MPC_REF)
        info = m.last_solve
        assert int(status) == SOLVER_MAX_ITER and info.control_status == "solver_max_iter"
        assert info.status == "max_iterations" and info.method == "clarabel" and info.iterations == 1
        assert not info.fallback and not info.polished and m.mode == 0  # clarabel's iterate
        assert in_box(u, (0.0, -1.2), (0.6, 1.2))  # the spec's limits
    # solve() too: the iterate is usable, finite, inside the auxiliary box.
    s = limited_mpc().solve([0.3, 0.3, 0.0])
    assert s.status == "max_iterations" and s.iterations == 1 and s.usable and not s.polished
    assert in_box(s.u, m.u_min, m.u_max) and np.isfinite(s.cost)
    # The default paths make the iteration limit moot: the exact step answers (§9 numbers).
    s = LinearMpc(max_iter=1).solve([0.3, 0.3, 0.0])
    assert s.method in ("active_set", "hot_start") and s.polished and s.iterations == 0
    np.testing.assert_allclose(s.u0, [-0.15, -0.05125], atol=1e-5)


def test_linear_mpc_one_iteration_in_simulate_never_falls_back() -> None:
    tr = nonholo.simulate(
        MPC_LIMITS, limited_mpc(period=0.02), MPC_REF, MPC_X, dt=0.02, steps=50, integrator="exact"
    )
    assert np.all(tr.status == SOLVER_MAX_ITER) and np.all(tr.mode == 0)
    assert in_box(tr.u, (0.0, -1.2), (0.6, 1.2)) and np.all(np.isfinite(tr.x))
    assert tr.halts == []


def test_linear_mpc_infeasible_rate_bounds_give_the_fallback() -> None:
    """A previous input far outside the box with a tight rate bound: no input satisfies both."""
    m = LinearMpc(du_max=(0.01, 0.01))
    m.set_previous_input((10.0, 10.0))
    s = m.solve([0.3, 0.3, 0.0])
    assert s.status == "infeasible" and not s.usable and s.cost == np.inf
    np.testing.assert_array_equal(s.u, 0.0)  # zero when not usable, never NaN
    # Cold (no plan): u = 0 in auxiliary coordinates, the pure feed-forward (v_r, omega_r).
    m = LinearMpc(du_max=(0.01, 0.01))
    m.set_previous_input((10.0, 10.0))
    u, status = m.control(MPC_X, 0.0, MPC_REF)
    assert int(status) == INFEASIBLE and m.last_solve.fallback and m.mode == 2
    np.testing.assert_allclose(u, [0.45, -0.3], atol=1e-12)
    # Warm: the previous plan shifted, within the limits; the next step recovers.
    m = LinearMpc(du_max=(0.01, 0.01))
    m.control(MPC_X, 0.0, MPC_REF)
    m.set_previous_input((10.0, 10.0))
    u, status = m.control(MPC_X, 0.02, MPC_REF)
    assert int(status) == INFEASIBLE and m.last_solve.fallback and m.mode == 2
    assert in_box(u, (0.0, -1.2), (0.6, 1.2))
    u, status = m.control(MPC_X, 0.04, MPC_REF)
    assert int(status) in (OK, SATURATED) and not m.last_solve.fallback


def test_linear_mpc_contradictory_bounds_are_refused() -> None:
    with raises_exactly(ParameterError, "u_min"):
        LinearMpc(u_min=(1.0, 0.0), u_max=(0.0, 1.0))


# ---- Nmpc ----


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_nmpc_one_qp_iteration_cold_brakes(qp_solver: str) -> None:
    """docs/nmpc.md: the first QP failed without a previous plan -> `Braking`, the zero input
    clipped into the box, status `solver_max_iter`; every step of a run the same."""
    law = Nmpc(Unicycle(), qp_solver=qp_solver, qp_max_iter=1)
    u, status = law.control(NMPC_X, 0.0, DIAMOND)
    assert int(status) == SOLVER_MAX_ITER and law.info()["status"] == "braking"
    np.testing.assert_array_equal(u, [0.0, 0.0])
    # A box that excludes zero: the zero input clipped into it.
    law = Nmpc(Unicycle(), qp_solver=qp_solver, qp_max_iter=1, u_min=(0.2, -2.0), u_max=(1.0, 2.0))
    u, status = law.control(NMPC_X, 0.0, DIAMOND)
    assert int(status) == SOLVER_MAX_ITER and law.info()["status"] == "braking"
    np.testing.assert_array_equal(u, [0.2, 0.0])
    tr = nonholo.simulate(
        Unicycle(), Nmpc(Unicycle(), qp_solver=qp_solver, qp_max_iter=1), DIAMOND, NMPC_X, dt=0.05, steps=20
    )
    assert np.all(tr.status == SOLVER_MAX_ITER) and np.all(tr.mode == 1)
    np.testing.assert_array_equal(tr.u, 0.0)
    np.testing.assert_array_equal(tr.x[-1, 0], NMPC_X)


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_nmpc_one_sqp_iteration_is_the_real_time_iteration(qp_solver: str) -> None:
    law = Nmpc(Unicycle(), qp_solver=qp_solver, max_sqp_iter=1)
    for k in range(3):
        u, status = law.control(NMPC_X, 0.05 * k, DIAMOND)
        assert int(status) == OK and law.info()["status"] in ("solved", "budget")
        assert law.info()["sqp_iterations"] == 1 and in_box(u, law.u_min, law.u_max)


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_nmpc_exhausted_time_budget_gives_a_command_in_the_box(qp_solver: str) -> None:
    """A budget of 1 ns: `Budget` (ok, the last QP's input) or the fallback, never NaN."""
    law = Nmpc(Unicycle(), qp_solver=qp_solver, time_limit=1e-9)
    for k in range(3):
        u, status = law.control(NMPC_X, 0.05 * k, DIAMOND)
        info = law.info()["status"]
        assert info in ("solved", "budget", "fallback_plan", "braking")
        assert int(status) in ((OK,) if info in ("solved", "budget") else (SOLVER_MAX_ITER, FALLBACK))
        assert in_box(u, law.u_min, law.u_max)


def _fallback_run() -> list[tuple[int, np.ndarray, str, np.ndarray]]:
    """Steps a clarabel NMPC limited to 5 QP iterations along the course: its first 13 steps
    solve, then every QP fails, so the fallback runs on the last plan. Returns per fallback
    step (steps since the plan, the command, the status, the plan's inputs)."""
    law = Nmpc(Unicycle(), qp_solver="clarabel", qp_max_iter=5)
    x, plan, made, out = NMPC_X.copy(), None, 0, []
    for k in range(34):
        u, status = law.control(x, 0.05 * k, DIAMOND)
        info = law.info()["status"]
        if info in ("solved", "budget"):
            plan, made = law.plan()[1].copy(), k
        else:
            assert plan is not None
            out.append((k - made, u, info, plan))
            assert int(status) == SOLVER_MAX_ITER and in_box(u, law.u_min, law.u_max)
        x = Unicycle().step(x, u, 0.05)
    return out


def test_nmpc_fallback_plan_lasts_a_horizon_then_brakes() -> None:
    out = _fallback_run()
    assert len(out) > 20
    for age, u, info, _plan in out:
        assert info == ("fallback_plan" if age < 20 else "braking")
        if info == "braking":
            np.testing.assert_array_equal(u, 0.0)
    # The first fallback step applies the plan's second input.
    age, u, _, plan = out[0]
    assert age == 1
    np.testing.assert_array_equal(u, plan[1])


def test_nmpc_fallback_plan_is_the_plan_shifted_by_the_steps_since_it_was_made() -> None:
    """docs/nmpc.md: `FallbackPlan` = "the previous plan, shifted" by the steps since it was
    computed (nmpc/mod.rs): the k-th consecutive fallback applies the plan's input k."""
    for age, u, info, plan in _fallback_run():
        if info == "fallback_plan":
            np.testing.assert_array_equal(u, plan[age], err_msg=f"fallback step {age}")


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_nmpc_start_inside_an_obstacle_is_softened(qp_solver: str) -> None:
    """The robot's disc inside a disc (off its centre): `Softened`, status `infeasible`, a
    command in the box (docs/nmpc.md)."""
    for off in (0.05, 0.2, 0.4):
        field = ObstacleField([Obstacle.circle(0.5, (2.0 + off, 0.0))])
        law = Nmpc(Unicycle(), qp_solver=qp_solver)
        u, status = law.control(ON_X, 0.0, CIRCLE, obstacles=field)
        assert int(status) == INFEASIBLE and law.info()["status"] == "softened"
        assert law.info()["max_slack"] > 0.1 and in_box(u, law.u_min, law.u_max)


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_nmpc_robot_on_an_obstacle_centre_gets_a_documented_outcome(qp_solver: str) -> None:
    """At the centre (the normal is degenerate) the Riccati interior point reaches its limit and
    brakes, clarabel softens: either is a documented outcome with a command in the box; in
    simulate the monitors report the contact and the robot gets out."""
    law = Nmpc(Unicycle(), qp_solver=qp_solver)
    u, status = law.control(ON_X, 0.0, CIRCLE, obstacles=ON_ROBOT)
    info = law.info()["status"]
    assert (info, int(status)) in (("softened", INFEASIBLE), ("braking", SOLVER_MAX_ITER))
    assert in_box(u, law.u_min, law.u_max)
    tr = _run_on_robot(Nmpc(Unicycle(), qp_solver=qp_solver))
    contacts = tr.contacts
    assert contacts is not None and int(contacts["collisions"][0]) == 1
    assert float(contacts["min_clearance"][0]) == pytest.approx(-0.7)
    assert float(contacts["clearance"][-1, 0]) > 0.0  # out by the end
    assert tr.halts == [] and np.all(np.isfinite(tr.u)) and np.all(np.isin(tr.status, [0, 2, 3]))


def test_nmpc_estimator_with_gaps_repeats_and_backward_times_stays_finite() -> None:
    """The constant-velocity obstacle fit fed dropped samples (a 5 s gap), repeated times
    (zero spacing) and a step back in time."""
    moving = ObstacleField([Obstacle.circle(0.3, motion=Motion.constant_velocity((3.0, 1.0), (-0.3, 0.0)))])
    law = Nmpc(Unicycle(), prediction={"kind": "constant_velocity", "window": 0.5, "growth": 0.1})
    for t in (0.0, 0.0, 0.0, 0.05, 0.05, 5.0, 5.0, 2.0, 1e-300, 5.0 + 1e-12):
        u, status = law.control(ON_X, t, CIRCLE, obstacles=moving)
        assert int(status) in (OK, INFEASIBLE) and in_box(u, law.u_min, law.u_max)


# ---- SphericalNmpc and its torque cascade ----

SPIRAL = Spiral(1.0, 0.15, 0.2)
Q0 = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
KINEMATIC = SphericalRobot(inputs="velocity")


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_spherical_nmpc_one_qp_iteration_brakes(qp_solver: str) -> None:
    law = SphericalNmpc(KINEMATIC, qp_solver=qp_solver, qp_max_iter=1)
    u, status = law.control(Q0, 0.0, SPIRAL)
    assert int(status) == SOLVER_MAX_ITER and law.info()["status"] == "braking"
    np.testing.assert_array_equal(u, 0.0)


def test_spherical_nmpc_start_inside_an_obstacle_is_softened() -> None:
    law = SphericalNmpc(KINEMATIC)
    field = ObstacleField([Obstacle.circle(0.3, (1.05, 0.0))])
    u, status = law.control(Q0, 0.0, SPIRAL, obstacles=field)
    assert int(status) == INFEASIBLE and law.info()["status"] == "softened"
    assert in_box(u, law.u_min, law.u_max)


def test_torque_cascade_of_a_limited_spherical_nmpc_brakes_in_simulate() -> None:
    """The cascade reports its law's status and mode (nmpc mode 1 = fallback); torques finite."""
    law = TorqueCascade(SphericalNmpc(KINEMATIC, qp_max_iter=1))
    z0 = np.zeros(7)
    z0[0] = 1.0
    tr = nonholo.simulate(SphericalRobot(), law, SPIRAL, z0, dt=0.01, steps=20)
    assert np.all(tr.status == SOLVER_MAX_ITER) and np.all(tr.mode == 1)
    assert np.all(np.isfinite(tr.u)) and np.all(np.isfinite(tr.x)) and tr.halts == []


# ---- SafetyFilter ----


def test_safety_filter_with_the_robot_covered_is_infeasible_with_a_command_in_the_box() -> None:
    """No input keeps the barrier (the robot is inside the obstacle): the slack's answer with
    status `infeasible` (docs/nmpc.md "Safety filter"), inside `[u_min, u_max]`."""
    boxed = ObstacleField([Obstacle.box((5.0, 5.0), (2.0, 0.0))])
    ring = ObstacleField(
        [
            Obstacle.circle(0.1, (2.0 + 0.35 * np.cos(a), 0.35 * np.sin(a)))
            for a in np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
        ]
    )
    for field in (ON_ROBOT, boxed, ring):
        sf = SafetyFilter(FeedbackLinearization(Unicycle()))
        u, status = sf.control(ON_X, 0.0, CIRCLE, obstacles=field)
        assert int(status) == INFEASIBLE and sf.intervened()
        assert in_box(u, sf.u_min, sf.u_max)


def test_safety_filter_passes_an_inner_solver_fault_through() -> None:
    """Around an NMPC limited to one QP iteration: no barrier binds, so the inner braking
    command and its `solver_max_iter` pass unchanged; covered, `infeasible` wins."""
    sf = SafetyFilter(Nmpc(Unicycle(), qp_max_iter=1))
    u, status = sf.control(NMPC_X, 0.0, DIAMOND)
    assert int(status) == SOLVER_MAX_ITER and not sf.intervened()
    np.testing.assert_array_equal(u, 0.0)
    sf = SafetyFilter(Nmpc(Unicycle(), qp_max_iter=1))
    u, status = sf.control(ON_X, 0.0, CIRCLE, obstacles=ON_ROBOT)
    assert int(status) == INFEASIBLE and sf.intervened() and in_box(u, sf.u_min, sf.u_max)
    sf = SafetyFilter(limited_mpc())
    u, status = sf.control(MPC_X, 0.0, MPC_REF)
    assert int(status) == SOLVER_MAX_ITER and in_box(u, sf.u_min, sf.u_max)


def test_safety_filter_contradictory_bounds_are_refused() -> None:
    with raises_exactly(ParameterError, "u_min", "u_max"):
        SafetyFilter(FeedbackLinearization(Unicycle()), u_min=(1.0, 0.0), u_max=(0.0, 1.0))


def test_safety_filter_start_inside_an_obstacle_in_simulate_reports_contact() -> None:
    tr = _run_on_robot(SafetyFilter(FeedbackLinearization(Unicycle())))
    contacts = tr.contacts
    assert contacts is not None and int(contacts["collisions"][0]) == 1
    assert contacts["events"][0][0] == 0.0  # the onset at t = 0
    assert np.any(tr.status == INFEASIBLE) and np.all(np.isin(tr.status, [OK, INFEASIBLE]))
    assert np.all(tr.mode[tr.status[:, 0] == INFEASIBLE] == 1)  # filtered
    assert tr.halts == [] and in_box(tr.u, (-1.0, -2.0), (1.0, 2.0))
    assert float(contacts["clearance"][-1, 0]) > 0.0


# ---- MpcApf and the explicit law ----


def test_mpc_apf_explicit_law_out_of_its_box_uses_the_online_qp() -> None:
    """An error outside the explored box: TRACK fallback QP (mode 1), the online QP's answer."""
    far = [5.0, 5.0, 2.0]
    explicit = MpcApf(MPC_LIMITS, track_law="explicit")
    u, status = explicit.control(far, 0.0, MPC_REF)
    online = MpcApf(MPC_LIMITS, track_law="online")
    u_online, status_online = online.control(far, 0.0, MPC_REF)
    np.testing.assert_array_equal(u, u_online)
    assert int(status) == int(status_online) == SATURATED
    tr = nonholo.simulate(
        MPC_LIMITS,
        MpcApf(MPC_LIMITS),
        MPC_REF,
        [far, MPC_X],
        dt=0.02,
        steps=30,
        integrator="exact",
    )
    assert np.all(tr.mode[:, 0] == 1) and np.all(tr.mode[:, 1] == 0)
    assert np.all(np.isfinite(tr.u)) and tr.halts == []


def test_mpc_apf_robot_inside_an_obstacle_keeps_a_finite_command() -> None:
    field = ObstacleField([Obstacle.circle(0.3, (0.0, 1.5))])
    for law in ("explicit", "online", "unconstrained"):
        m = MpcApf(MPC_LIMITS, track_law=law)
        u, status = m.control([0.0, 1.5, 0.0], 0.0, MPC_REF, obstacles=field, robot_radius=0.15)
        assert int(status) in (OK, SATURATED) and in_box(u, (0.0, -1.2), (0.6, 1.2))
    tr = nonholo.simulate(
        MPC_LIMITS,
        MpcApf(MPC_LIMITS),
        MPC_REF,
        [0.0, 1.5, 0.0],
        dt=0.02,
        steps=50,
        integrator="exact",
        obstacles=field,
        robot_radius=0.15,
    )
    contacts = tr.contacts
    assert contacts is not None and int(contacts["collisions"][0]) == 1
    assert float(contacts["clearance"][0, 0]) < 0.0 and np.all(np.isfinite(tr.u))


def test_explicit_law_out_of_region_and_a_limited_fallback() -> None:
    """docs/mpc.md: outside the box region -1 and u = 0 (feed-forward) unless a fallback is given;
    with a fallback its online answer, also when that solver is limited to one iteration."""
    law = ExplicitMpc.build(progress=False)
    far = np.array([[5.0, 0.0, 0.0], [0.1, 0.1, 0.0], [0.0, -4.0, 1.0]])
    u, region = law.evaluate(far)
    assert region.tolist()[0] == -1 and region.tolist()[2] == -1 and region[1] >= 0
    np.testing.assert_array_equal(u[[0, 2]], 0.0)
    mpc = LinearMpc()
    u_fb, region_fb = law.evaluate(far, fallback=mpc)
    np.testing.assert_array_equal(region_fb, region)
    np.testing.assert_array_equal(u_fb[1], u[1])
    for i in (0, 2):
        np.testing.assert_array_equal(u_fb[i], LinearMpc().solve(far[i]).u0)
    u_lim, _ = law.evaluate(far, fallback=limited_mpc(polish=False))
    assert np.all(np.isfinite(u_lim))


def test_linear_mpc_iteration_limit_answer_respects_the_input_box() -> None:
    """`usable` says "u is a minimiser": an answer at clarabel's limit used as the command (and
    as the explicit law's fallback) should at least satisfy the QP's box `u_min <= u <= u_max`."""
    m = limited_mpc(polish=False)
    s = m.solve([5.0, 5.0, 2.0])
    assert s.usable and s.status == "max_iterations"
    assert in_box(s.u0, m.u_min, m.u_max), f"u0 = {s.u0} outside [{m.u_min}, {m.u_max}]"
    law = ExplicitMpc.build(progress=False)
    u, _ = law.evaluate([[5.0, 0.0, 0.0], [0.0, -4.0, 1.0]], fallback=limited_mpc(polish=False))
    assert in_box(u, m.u_min, m.u_max)


# ---- sensor dropouts: NaN measurements ----

PLANAR = {
    "feedback_linearization": lambda: FeedbackLinearization(Unicycle()),
    "fl_apf": lambda: FlApf(Unicycle()),
    "pid_heading": lambda: nonholo.PidHeading(Unicycle()),
    "linear_mpc": lambda: LinearMpc(),
    "mpc_apf": lambda: MpcApf(MPC_LIMITS),
    "nmpc": lambda: Nmpc(Unicycle()),
    "safety_filter": lambda: SafetyFilter(FeedbackLinearization(Unicycle())),
}


@pytest.mark.parametrize("kind", sorted(PLANAR))
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_dropped_measurement_is_a_typed_error_for_every_controller(kind: str, bad: float) -> None:
    """No estimator: a NaN / inf state is refused with the field named, before any memory is
    touched, and a good measurement afterwards gives a finite command."""
    law = PLANAR[kind]()
    ref = MPC_REF
    good = MPC_X
    law.control(good, 0.0, ref)
    for i in range(3):
        x = good.copy()
        x[i] = bad
        with raises_exactly(ParameterError, "`x`", "NaN or infinity"):
            law.control(x, 0.02, ref)
        with raises_exactly(ParameterError, "`x[1]`"):
            law.control(np.array([good, x]), 0.02, ref)
    u, _ = law.control(good, 0.02, ref)
    assert np.all(np.isfinite(u))


def test_a_dropped_measurement_is_a_typed_error_for_the_spherical_laws() -> None:
    bad = np.full(5, np.nan)
    for law in (TaylorPredictive(KINEMATIC), nonholo.SphericalFl(KINEMATIC), SphericalNmpc(KINEMATIC)):
        with raises_exactly(ParameterError, "`x`"):
            law.control(bad, 0.0, SPIRAL)
    with raises_exactly(ParameterError, "`x`"):
        TorqueCascade(TaylorPredictive(KINEMATIC)).control(np.full(7, np.nan), 0.0, SPIRAL)
    with raises_exactly(ParameterError, "`e`"):
        ExplicitMpc.build(progress=False).evaluate([np.nan, 0.0, 0.0], fallback=LinearMpc())


def test_batch_sim_refuses_dropped_states_and_actions_and_keeps_its_state() -> None:
    m = Unicycle()
    b = BatchSim(m, FeedbackLinearization(m), CIRCLE, np.zeros((3, 3)))
    before = b.states
    bad = np.zeros((3, 3))
    bad[1, 2] = np.nan
    with raises_exactly(ParameterError, "`states[1]`"):
        b.states = bad
    with raises_exactly(ParameterError, "`actions[2]`"):
        b.step(np.array([[0.1, 0.0], [0.1, 0.0], [np.inf, 0.0]]))
    with raises_exactly(ParameterError, "`noise`"):
        b.reset(seed=1, noise=[np.nan, 0.0, 0.0])
    with raises_exactly(ParameterError, "`x0[0]`"):
        nonholo.simulate(m, FeedbackLinearization(m), CIRCLE, [np.nan, 0.0, 0.0], steps=3)
    np.testing.assert_array_equal(b.states, before)
    assert b.time == 0.0
    tr = b.rollout(5)
    assert np.all(tr.status == OK) and np.all(np.isfinite(tr.x))


# ---- an obstacle spawned on the robot in the step loop ----


def test_step_loop_reports_a_robot_spawned_inside_an_obstacle() -> None:
    """`reset` reports the negative clearance and `step` terminates exactly that environment."""
    m = Unicycle()
    b = BatchSim(
        m,
        SafetyFilter(FeedbackLinearization(m)),
        CIRCLE,
        np.array([ON_X, [-2.0, 0.0, -np.pi / 2]]),
        obstacles=ON_ROBOT,
        robot_radius=0.2,
        dt=0.05,
    )
    obs, info = b.reset()
    assert info["clearance"][0] < 0.0 < info["clearance"][1]
    obs, info = b.step(np.zeros((2, 2)))
    assert info["terminated"].tolist() == [True, False] and not info["halted"].any()
    assert np.all(np.isfinite(obs))


def test_a_corrupted_huge_heading_is_wrapped_or_refused() -> None:
    """A finite but absurd heading (a corrupted measurement, or 1e300 rad/s actions in the step
    loop): the next heading is wrapped to (-pi, pi] (ARCHITECTURE "Arrays") or refused."""
    m = Unicycle()
    for theta in (1e18, 3.7e28, 1e31):
        try:
            th = float(m.step([0.0, 0.0, theta], [0.0, 0.0], 0.01)[2])
        except ParameterError:
            continue
        assert -np.pi < th <= np.pi, f"theta {theta:g} -> {th}"
    b = BatchSim(m, FeedbackLinearization(m), CIRCLE, np.zeros((1, 3)))
    try:
        obs, _ = b.step([[0.0, 1e300]])
    except ParameterError:
        return
    assert -np.pi < obs[0, 2] <= np.pi, f"heading {obs[0, 2]}"
