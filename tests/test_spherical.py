"""The spherical robot from Python (spec spherical.md §2–§4, §7): SphericalRobot, TaylorPredictive,
SphericalFl, TorqueCascade, and simulate / BatchSim on spherical plants.

The maths is checked against independent computations made here in NumPy: A S = 0 and
det G in closed form, the reduced dynamics against S^T M S and S^T(M dS/dt v + n) with dS/dt by
finite differences, the power balance of open-loop rollouts, the analytic v̇_d of Model O
against the cascade's finite differences, exponential error decay, FL == Taylor at k = 1/h.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import nonholo
from conftest import raises_exactly
from nonholo import (
    BatchSim,
    Obstacle,
    ObstacleField,
    ParameterError,
    ShapeError,
    SolverError,
    SphericalFl,
    SphericalRobot,
    Spiral,
    TaylorPredictive,
    TorqueCascade,
    UnsupportedError,
    Waypoints,
    simulate,
)

SPIRAL = Spiral(1.0, 0.15, 2.0 * math.pi / 30.0)  # spec §6, Eq. 54
HALTED = nonholo.STATUS_NAMES.index("halted")
SATURATED = nonholo.STATUS_NAMES.index("saturated")


def configurations(rng: np.random.Generator, n: int, lean_max: float = 1.2) -> np.ndarray:
    """``(n, 5)`` configurations ``[x, y, psi, beta, phi]`` inside Model L's valid domain."""
    q = rng.uniform(-3.0, 3.0, size=(n, 5))
    q[:, 4] = rng.uniform(-lean_max, lean_max, size=n)
    return np.ascontiguousarray(q)


@pytest.fixture(params=["level", "lean"])
def robot(request: pytest.FixtureRequest) -> SphericalRobot:
    return SphericalRobot(request.param, "torque")


# ---- shapes, dtypes, names, pickling ----


def test_state_and_input_layout_per_inputs() -> None:
    dyn = SphericalRobot()
    kin = SphericalRobot("level", "velocity")
    assert (dyn.variant, dyn.inputs, dyn.nx, dyn.name) == ("level", "torque", 7, "spherical_dynamic")
    assert (kin.inputs, kin.nx, kin.name) == ("velocity", 5, "spherical_kinematic")
    assert dyn.state_names == ["x", "y", "psi", "beta", "phi", "beta_dot", "phi_dot"]
    assert kin.state_names == ["x", "y", "psi", "beta", "phi"]
    assert dyn.input_names == ["tau_beta", "tau_phi"]
    assert kin.input_names == ["beta_dot", "phi_dot"]
    assert len(dyn.state_units) == 7 and dyn.input_units == ["N m", "N m"]
    assert dyn.rolling_inertia == pytest.approx(0.014 + 2.0 * 0.15**2, rel=1e-15)


@pytest.mark.parametrize("inputs", ["torque", "velocity"])
def test_step_and_derivative_shapes_and_batches(inputs: str, rng: np.random.Generator) -> None:
    r = SphericalRobot("lean", inputs)
    nx = r.nx
    x = np.hstack([configurations(rng, 6), rng.normal(size=(6, nx - 5))])
    u = rng.normal(size=(6, 2))
    for out in (r.step(x, u, 1e-3), r.derivative(x, u)):
        assert out.shape == (6, nx) and out.dtype == np.float64
    one = r.step(x[2], u[2], 1e-3, integrator="euler")
    assert one.shape == (nx,)
    # A batch is the loop of single calls, bit for bit.
    batch = r.step(x, u, 1e-3)
    for i in range(6):
        np.testing.assert_array_equal(batch[i], r.step(x[i], u[i], 1e-3))
    assert r.derivative(list(x[0]), list(u[0])).shape == (nx,)


def test_model_maps_shapes(robot: SphericalRobot, rng: np.random.Generator) -> None:
    q = configurations(rng, 4)
    v = rng.normal(size=(4, 2))
    shapes = {
        "s_matrix": (5, 2),
        "position_map": (2, 2),
        "position_map_inverse": (2, 2),
        "constraint_matrix": (3, 5),
        "mass_matrix": (5, 5),
        "reduced_mass": (2, 2),
    }
    for name, shape in shapes.items():
        fn = getattr(robot, name)
        assert fn(q).shape == (4, *shape), name
        assert fn(q[0]).shape == shape, name
    assert robot.reduced_bias(q, v).shape == (4, 2) and robot.reduced_bias(q[0], v[0]).shape == (2,)
    assert robot.bias(q, rng.normal(size=(4, 5))).shape == (4, 5)
    assert robot.input_matrix().shape == (5, 2)
    assert isinstance(robot.lean_margin(q[0]), float) and robot.lean_margin(q).shape == (4,)
    assert isinstance(robot.energy(q[0], v[0]), float) and robot.energy(q, v).shape == (4,)


def test_pickle_and_repr_round_trip() -> None:
    r = SphericalRobot("lean", "torque", radius=0.2, shell_mass=1.5, pendulum_offset=0.07, tau_max=3.0)
    back = pickle.loads(pickle.dumps(r))
    assert back == r and back.tau_max == 3.0 and back.pendulum_offset == 0.07
    assert back != SphericalRobot("lean", "torque")
    assert "variant='lean'" in repr(r) and "tau_max=3.0" in repr(r)
    k = SphericalRobot("level", "velocity", platform_heading=0.4)
    assert pickle.loads(pickle.dumps(k)) == k


# ---- errors ----


def test_shape_errors_name_expected_and_received() -> None:
    r = SphericalRobot()
    with raises_exactly(ShapeError, "`x`", "(7,) or (N, 7)", "(5,)"):
        r.derivative(np.zeros(5), np.zeros(2))
    with raises_exactly(ShapeError, "`u`", "(3, 2)", "(2, 2)"):
        r.step(np.zeros((3, 7)), np.zeros((2, 2)), 0.01)
    with raises_exactly(ShapeError, "`q`", "(5,) or (N, 5)", "(7,)"):
        r.s_matrix(np.zeros(7))
    with raises_exactly(ShapeError, "`v`", "(2,)"):
        r.reduced_bias(np.zeros(5), np.zeros(3))
    with raises_exactly(ShapeError, "float64", "bool"):
        r.position_map(np.zeros(5, dtype=bool))
    law = TaylorPredictive(r)
    with raises_exactly(ShapeError, "`x`", "(5,) or (N, 5)", "(7,)"):
        law.control(np.zeros(7), 0.0, SPIRAL)
    with raises_exactly(ShapeError, "`x`", "(7,) or (N, 7)", "(5,)"):
        TorqueCascade(law).control(np.zeros(5), 0.0, SPIRAL)
    with raises_exactly(ShapeError, "`x0`", "(7,) or (N, 7)", "(3,)"):
        simulate(r, TorqueCascade(law), SPIRAL, np.zeros(3), steps=1)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"radius": -1.0}, "radius"),
        ({"shell_mass": 0.0}, "shell_mass"),
        ({"shell_inertia": math.nan}, "shell_inertia"),
        ({"pendulum_mass": -0.1}, "pendulum_mass"),
        ({"pendulum_offset": 0.2}, "pendulum_offset"),
        ({"frame_inertia": -1.0}, "frame_inertia"),
        ({"gravity": -9.81}, "gravity"),
        ({"platform_heading": math.inf}, "platform_heading"),
        ({"tau_max": 0.0}, "tau_max"),
        ({"model": "wobbly"}, "model"),
        ({"inputs": "voltage"}, "inputs"),
        ({"inputs": "velocity", "tau_max": 2.0}, "tau_max"),
    ],
)
def test_bad_robot_parameters_name_the_field(kwargs: dict[str, object], field: str) -> None:
    with raises_exactly(ParameterError, f"`{field}`"):
        SphericalRobot(**kwargs)  # type: ignore[arg-type]


def test_bad_controller_parameters_name_the_field() -> None:
    r = SphericalRobot()
    field = ObstacleField([Obstacle.circle(0.5, (1.0, 1.0))])
    cases = [
        (lambda: TaylorPredictive(r, horizon=0.0), "horizon"),
        (lambda: TaylorPredictive(r, control_weight=-1.0), "control_weight"),
        (lambda: TaylorPredictive(r, repulsion={"eta": -1.0}), "repulsion.eta"),
        (lambda: TaylorPredictive(r, repulsion={"sigma": 0.0}), "repulsion.sigma"),
        (lambda: TaylorPredictive(r, repulsion={"eta": 1.0, "sgima": 1.0}), "repulsion.sgima"),
        (
            lambda: TaylorPredictive(r).control(np.zeros(5), 0.0, SPIRAL, obstacles=field, robot_radius=-0.1),
            "robot_radius",
        ),
        (lambda: TaylorPredictive(r, tracking_point="nose"), "tracking_point"),
        (
            lambda: TaylorPredictive(r, tracking_point={"kind": "lean_aware", "lookahed": 0.1}),
            "tracking_point.lookahed",
        ),
        (lambda: SphericalFl(r, gains=(0.0, 1.0)), "gains"),
        (lambda: SphericalFl(r, obstacle_feedback="cubic"), "obstacle_feedback"),
        (lambda: TorqueCascade(SphericalFl(r), gains=(1.0, -1.0)), "gains"),
        (lambda: TorqueCascade(SphericalFl(r), fd_step=0.0), "fd_step"),
        (lambda: TorqueCascade(SphericalFl(r), tau_max=-1.0), "tau_max"),
    ]
    for build, name in cases:
        with raises_exactly(ParameterError, f"`{name}`"):
            build()
    lean = SphericalRobot("lean", "torque")
    with raises_exactly(ParameterError, "`tracking_point.max_angle`", "< pi/2"):
        SphericalFl(lean, tracking_point={"max_angle": 2.0})


def test_unsupported_combinations() -> None:
    level, lean = SphericalRobot(), SphericalRobot("lean", "velocity")
    with raises_exactly(UnsupportedError, "lean-aware", "Model O"):
        TaylorPredictive(level, tracking_point="lean_aware")
    assert TaylorPredictive(lean, tracking_point="lean_aware").tracking_point["kind"] == "lean_aware"
    with raises_exactly(UnsupportedError, "`robot`", "SphericalRobot", "Unicycle"):
        TaylorPredictive(nonholo.Unicycle())  # type: ignore[arg-type]
    with raises_exactly(UnsupportedError, "`law`", "TaylorPredictive, a SphericalFl or a SphericalNmpc"):
        TorqueCascade(TorqueCascade(SphericalFl(level)))  # type: ignore[arg-type]
    # Controllers must fit the plant's inputs.
    with raises_exactly(UnsupportedError, 'inputs = "velocity"', "torque_cascade"):
        simulate(level, TaylorPredictive(level), SPIRAL, np.zeros(7), steps=1)
    kin = SphericalRobot("level", "velocity")
    with raises_exactly(UnsupportedError, 'inputs = "torque"', 'inputs = "velocity"'):
        simulate(kin, TorqueCascade(TaylorPredictive(kin)), SPIRAL, np.zeros(5), steps=1)
    with raises_exactly(UnsupportedError, '`taylor_predictive` needs model = "spherical"', '"unicycle"'):
        simulate(nonholo.Unicycle(), TaylorPredictive(level), SPIRAL, np.zeros(3), steps=1)


def test_non_finite_inputs_are_refused() -> None:
    r = SphericalRobot()
    law = SphericalFl(r)
    with raises_exactly(ParameterError, "`x`", "NaN"):
        law.control([0.0, math.nan, 0.0, 0.0, 0.0], 0.0, SPIRAL)
    with raises_exactly(ParameterError, "`t`"):
        law.control(np.zeros(5), math.inf, SPIRAL)
    with raises_exactly(ParameterError, "`x0[1]`"):
        simulate(r, TorqueCascade(law), SPIRAL, [[0.0] * 7, [math.inf] + [0.0] * 6], steps=1)


# ---- model identities (spec §11, T1–T4) ----


def test_constraints_annihilate_admissible_velocities(
    robot: SphericalRobot, rng: np.random.Generator
) -> None:
    q = configurations(rng, 50)
    a, s = robot.constraint_matrix(q), robot.s_matrix(q)
    assert np.abs(a @ s).max() < 1e-15
    assert all(np.linalg.matrix_rank(si) == 2 for si in s)
    np.testing.assert_array_equal(robot.position_map(q), s[:, :2, :])
    # The last two rows of S pick v: (beta_dot, phi_dot) = v.
    np.testing.assert_array_equal(s[:, 3:, :], np.broadcast_to(np.eye(2), (50, 2, 2)))


def test_position_map_determinant_and_gram(robot: SphericalRobot, rng: np.random.Generator) -> None:
    q = configurations(rng, 50)
    g = robot.position_map(q)
    r2 = robot.radius**2
    c = np.cos(q[:, 4]) if robot.variant == "lean" else np.ones(50)
    np.testing.assert_allclose(np.linalg.det(g), -r2 * c, rtol=1e-12, atol=1e-16)
    gram = np.einsum("nki,nkj->nij", g, g)
    expect = np.zeros((50, 2, 2))
    expect[:, 0, 0], expect[:, 1, 1] = r2 * c**2, r2
    np.testing.assert_allclose(gram, expect, atol=1e-15)
    np.testing.assert_allclose(
        g @ robot.position_map_inverse(q), np.broadcast_to(np.eye(2), g.shape), atol=1e-12
    )
    np.testing.assert_allclose(robot.lean_margin(q), np.abs(c), rtol=1e-15)


def test_reduced_dynamics_match_the_projected_lagrangian(
    robot: SphericalRobot, rng: np.random.Generator
) -> None:
    """M̄ = Sᵀ M S and n̄ = Sᵀ(M Ṡ v + n) at q̇ = S v, with Ṡ by central differences (spec T3)."""
    q = configurations(rng, 20)
    v = rng.normal(size=(20, 2))
    s, m = robot.s_matrix(q), robot.mass_matrix(q)
    np.testing.assert_allclose(robot.reduced_mass(q), np.einsum("nki,nkl,nlj->nij", s, m, s), atol=1e-14)
    qdot = np.einsum("nij,nj->ni", s, v)
    h = 1e-6
    s_dot = (robot.s_matrix(q + h * qdot) - robot.s_matrix(q - h * qdot)) / (2 * h)
    n = robot.bias(q, qdot)
    expect = np.einsum("nki,nk->ni", s, np.einsum("nkl,nlj,nj->nk", m, s_dot, v) + n)
    np.testing.assert_allclose(robot.reduced_bias(q, v), expect, atol=1e-8)
    # The plant's derivative is [S v, M̄⁻¹(τ − n̄)].
    tau = rng.normal(size=(20, 2))
    z = np.hstack([q, v])
    f = robot.derivative(z, tau)
    np.testing.assert_allclose(f[:, :5], qdot, atol=1e-15)
    vdot = np.linalg.solve(robot.reduced_mass(q), (tau - robot.reduced_bias(q, v))[..., None])[..., 0]
    np.testing.assert_allclose(f[:, 5:], vdot, rtol=1e-12, atol=1e-12)


def test_lumped_case_gives_j0_diag_cos2_one() -> None:
    r = SphericalRobot("lean", "torque", pendulum_offset=0.0, frame_inertia=0.0)
    phi = np.linspace(-1.3, 1.3, 9)
    q = np.zeros((9, 5))
    q[:, 4] = phi
    j0 = r.rolling_inertia
    mbar = r.reduced_mass(q)
    np.testing.assert_allclose(mbar[:, 0, 0], j0 * np.cos(phi) ** 2, rtol=1e-14)
    np.testing.assert_allclose(mbar[:, 1, 1], j0, rtol=1e-14)


@pytest.mark.parametrize("model", ["lean", "level"])
def test_power_balance_under_open_loop_torques(model: str) -> None:
    """Spec T4: Δ(½vᵀM̄v + U) equals the work of the torques, ∫τᵀv dt, over 5 s of RK4."""
    r = SphericalRobot(model, "torque")
    dt, steps = 1e-4, 50_000
    z = np.array([0.0, 0.0, 0.3, 0.0, 0.2, 1.0, 0.3])
    e0, work = r.energy(z[:5], z[5:]), 0.0
    for k in range(steps):
        t = k * dt
        tau = np.array([0.05 * math.sin(t), 0.2 * math.cos(2 * t)])
        nz = r.step(z, tau, dt)
        # The torque is held over the step, so its work is τ · Δ(β, φ) (β wraps: unwrap it).
        dbeta = (nz[3] - z[3] + math.pi) % (2 * math.pi) - math.pi
        dphi = nz[4] - z[4] if model == "lean" else (nz[4] - z[4] + math.pi) % (2 * math.pi) - math.pi
        work += tau[0] * dbeta + tau[1] * dphi
        z = nz
    gap = r.energy(z[:5], z[5:]) - e0 - work
    assert abs(gap) < 1e-6, gap
    assert abs(work) > 1e-3  # the torques did work: the check is not vacuous


# ---- kinematic laws and the torque layer ----


def test_fl_equals_taylor_at_k_equal_one_over_h(robot: SphericalRobot, rng: np.random.Generator) -> None:
    """Spec T7: Taylor(h, w_u = 0) == FL(k₁ = k₂ = 1/h), per call."""
    q = configurations(rng, 40)
    for h in (0.5, 0.3, 1.7):
        taylor = TaylorPredictive(robot, horizon=h)
        fl = SphericalFl(robot, gains=(1 / h, 1 / h))
        for t in (0.0, 3.7, 21.0):
            ut, st = taylor.control(q, t, SPIRAL)
            uf, sf = fl.control(q, t, SPIRAL)
            np.testing.assert_allclose(ut, uf, rtol=1e-12, atol=1e-12)
            assert st.dtype == np.uint8 and st.shape == (40,) and not st.any() and not sf.any()


def test_taylor_closed_form_minimises_its_cost(rng: np.random.Generator) -> None:
    """Spec T9: with w_u > 0 the law is the minimiser of J(u) = ½|Ē − hGu|² + ½w_u|u|²."""
    r = SphericalRobot("lean", "velocity")
    h, w = 0.5, 1e-3
    law = TaylorPredictive(r, horizon=h, control_weight=w)
    q = configurations(rng, 10)
    t = 2.0
    u, _ = law.control(q, t, SPIRAL)
    pos, vel, _ = SPIRAL.sample(t)
    g = r.position_map(q)
    e_bar = (pos - q[:, :2]) + h * vel
    grad = -h * np.einsum("nki,nk->ni", g, e_bar - h * np.einsum("nij,nj->ni", g, u)) + w * u
    assert np.abs(grad).max() < 1e-9
    # ... and it is the solution of the normal equations, computed here independently.
    normal = h * h * np.einsum("nki,nkj->nij", g, g) + w * np.eye(2)
    expect = np.linalg.solve(normal, h * np.einsum("nki,nk->ni", g, e_bar)[..., None])[..., 0]
    np.testing.assert_allclose(u, expect, rtol=1e-10)


def test_fl_law_is_the_inverse_of_the_position_map(robot: SphericalRobot, rng: np.random.Generator) -> None:
    q = configurations(rng, 20)
    k1, k2, t = 1.5, 3.0, 4.2
    u, _ = SphericalFl(robot, gains=(k1, k2)).control(q, t, SPIRAL)
    pos, vel, _ = SPIRAL.sample(t)
    chi = vel + np.array([k1, k2]) * (pos - q[:, :2])
    np.testing.assert_allclose(np.einsum("nij,nj->ni", robot.position_map(q), u), chi, rtol=1e-12, atol=1e-12)


def test_cascade_desired_acceleration_matches_the_analytic_model_o_form(rng: np.random.Generator) -> None:
    """Spec §4: for Model O, Taylor with w_u = 0, v̇_d = G⁻¹(r̈ + (ṙ − G v)/h); the cascade's
    central differences (ε = 1e-6) agree to their rounding error."""
    r = SphericalRobot("level", "torque", platform_heading=0.7)
    h = 0.5
    cascade = TorqueCascade(TaylorPredictive(r, horizon=h))
    z = np.hstack([configurations(rng, 25), rng.normal(size=(25, 2))])
    t = 7.3
    vd, vdd = cascade.desired_motion(z, t, SPIRAL)
    pos, vel, acc = SPIRAL.sample(t)
    g = r.position_map(z[:, :5])
    gi = np.linalg.inv(g)
    np.testing.assert_allclose(vd, np.einsum("nij,nj->ni", gi, vel + (pos - z[:, :2]) / h), rtol=1e-12)
    expect = np.einsum("nij,nj->ni", gi, acc + (vel - np.einsum("nij,nj->ni", g, z[:, 5:])) / h)
    np.testing.assert_allclose(vdd, expect, atol=1e-6 * (1 + np.abs(expect).max()))
    # τ = M̄(v̇_d + K e_v) (n̄ = 0 for Model O).
    tau, status = cascade.control(z, t, SPIRAL)
    np.testing.assert_allclose(tau, r.rolling_inertia * (vdd + 10.0 * (vd - z[:, 5:])), rtol=1e-12)
    assert not status.any()


def test_cascade_torque_clamp_reports_saturation() -> None:
    r = SphericalRobot()
    cascade = TorqueCascade(TaylorPredictive(r), tau_max=0.5)
    z = np.zeros((2, 7))
    z[1, :2] = SPIRAL.sample(0.0)[0]  # on the reference: small torque
    z[1, 5:] = cascade.desired_motion(z[1], 0.0, SPIRAL)[0]
    tau, status = cascade.control(z, 0.0, SPIRAL)
    assert status.tolist() == [SATURATED, 0]
    assert np.abs(tau[0]).max() == 0.5 and np.abs(tau[1]).max() < 0.5


def test_repulsive_field_is_bounded_and_half_strength_on_the_boundary() -> None:
    """Spec T16 through the bindings: |F| = η/2 at d = D, points away, decays beyond 4/σ."""
    r = SphericalRobot()
    eta, sigma, size = 3.0, 2.5, 0.6
    field = ObstacleField([Obstacle.circle(size, (1.0, -1.0))])
    law = TaylorPredictive(r, repulsion={"eta": eta, "sigma": sigma})
    assert law.repulsion == {"eta": eta, "sigma": sigma} and law.avoid_obstacles
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    for d, expect in ((size, eta / 2), (size + 5.0 / sigma, None)):
        q = np.zeros((12, 5))
        q[:, 0], q[:, 1] = 1.0 + d * np.cos(ang), -1.0 + d * np.sin(ang)
        f = law.repulsive_force(q, obstacles=field)
        if expect is not None:
            np.testing.assert_allclose(np.linalg.norm(f, axis=1), expect, rtol=1e-12)
            assert (np.einsum("ni,ni->n", f, q[:, :2] - [1.0, -1.0]) > 0).all()
        else:
            assert np.linalg.norm(f, axis=1).max() < 1e-3 * eta
    # A sequence of obstacles works too; no obstacles gives F = 0.
    obstacles = [Obstacle.circle(size, (1.0, -1.0))]
    assert np.abs(SphericalFl(r).repulsive_force(q, obstacles=obstacles)).max() > 0
    assert not TaylorPredictive(r).repulsive_force(q).any()
    # The law senses the obstacles it is given; avoid_obstacles=False ignores them.
    assert not TaylorPredictive(r, avoid_obstacles=False).repulsive_force(q, obstacles=field).any()


def test_singular_configuration_is_a_solver_error() -> None:
    r = SphericalRobot("lean", "velocity")
    q = np.array([[0.0, 0.0, 0.0, 0.0, 0.1], [0.0, 0.0, 0.0, 0.0, 1.55]])
    with raises_exactly(SolverError, "`x[1]`", "singular"):
        SphericalFl(r).control(q, 0.0, SPIRAL)
    with raises_exactly(SolverError, "`q[1]`"):
        r.position_map_inverse(q)


# ---- closed loop ----


def test_closed_loop_model_o_torque_converges_on_the_spiral() -> None:
    """Spec T12: Model O, Taylor + torque cascade, obstacle-free spiral from (3, −2) at rest."""
    r = SphericalRobot()
    tr = simulate(
        r, TorqueCascade(TaylorPredictive(r)), SPIRAL, [3.0, -2.0, 0, 0, 0, 0, 0], dt=5e-3, duration=40
    )
    assert tr.x.shape == (8001, 1, 7) and tr.u.shape == (8000, 1, 2) and tr.status.shape == (8000, 1)
    assert tr.state_names == r.state_names and tr.input_names == r.input_names
    err = np.linalg.norm(tr.err[:, 0], axis=1)
    assert err[-1] < 1e-3 and err[int(5.0 / 5e-3) :].max() < 5e-2
    np.testing.assert_allclose(tr.err[:, 0], tr.reference - tr.x[:, 0, :2], atol=0)
    assert not tr.halts and not tr.status.any()
    assert np.abs(tr.u).max() < 30.0  # spec T11: the peak is the start-up transient


def test_closed_loop_velocity_plant_decays_exponentially() -> None:
    """Kinematic loop: ė = −e/h exactly for the continuous law, so |e(t)| ≈ |e(0)| e^{−t/h}."""
    r = SphericalRobot("level", "velocity")
    h = 0.5
    pos0 = SPIRAL.sample(0.0)[0]
    x0 = np.array([pos0[0] + 0.3, pos0[1] - 0.4, 0.0, 0.0, 0.0])
    tr = simulate(r, TaylorPredictive(r, horizon=h), SPIRAL, x0, dt=1e-3, duration=4.0)
    err = np.linalg.norm(tr.err[:, 0], axis=1)
    t = tr.t
    # The ZOH discretisation adds O(dt) relative error and O(dt·|r̈|) bias; both are tiny here.
    np.testing.assert_allclose(err[:2000], 0.5 * np.exp(-t[:2000] / h), rtol=5e-3, atol=2e-4)
    assert err[-1] < 2e-4


def test_fl_and_taylor_closed_loops_coincide_without_obstacles() -> None:
    """Spec T14: with k = 1/h the two laws give the same torque-plant trajectory."""
    r = SphericalRobot()
    x0 = np.array([[3.0, -2.0, 0, 0, 0, 0, 0], [-1.0, -1.0, 0, 0, 0, 0, 0]])
    a = simulate(r, TorqueCascade(TaylorPredictive(r, horizon=0.5)), SPIRAL, x0, dt=5e-3, duration=10)
    b = simulate(r, TorqueCascade(SphericalFl(r, gains=(2.0, 2.0))), SPIRAL, x0, dt=5e-3, duration=10)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)


@pytest.mark.parametrize("inputs", ["torque", "velocity"])
def test_batch_equals_loop_of_single_simulations_bit_for_bit(inputs: str, rng: np.random.Generator) -> None:
    r = SphericalRobot("level", inputs)
    law = TaylorPredictive(r)
    ctrl = TorqueCascade(law) if inputs == "torque" else law
    x0 = np.zeros((7, r.nx))
    x0[:, :2] = rng.uniform(-3, 3, size=(7, 2))
    if inputs == "torque":
        x0[:, 5:] = rng.normal(size=(7, 2))
    kw = {"dt": 5e-3, "steps": 400}
    batch = simulate(r, ctrl, SPIRAL, x0, **kw)
    serial = simulate(r, ctrl, SPIRAL, x0, parallel=False, **kw)
    for name in ("x", "u", "err", "status"):
        np.testing.assert_array_equal(getattr(batch, name), getattr(serial, name))
    for i in range(7):
        one = simulate(r, ctrl, SPIRAL, x0[i], **kw)
        for name in ("x", "u", "err", "status", "mode"):
            np.testing.assert_array_equal(getattr(batch, name)[:, i], getattr(one, name)[:, 0])
    # BatchSim continues where it stopped: two rollouts equal one.
    sim = BatchSim(r, ctrl, SPIRAL, x0, dt=5e-3)
    first, second = sim.rollout(150), sim.rollout(250)
    np.testing.assert_array_equal(np.concatenate([first.x, second.x[1:]]), batch.x)
    np.testing.assert_array_equal(sim.states, batch.x[-1])
    assert sim.states.shape == (7, r.nx) and sim.time == pytest.approx(2.0)
    assert sim.model == r and "spherical" in repr(sim)


def test_obstacle_avoidance_keeps_clearance_and_is_monitored() -> None:
    """Spec T13 (one start): the spiral's static obstacles (§6) are avoided; the system's
    obstacles are sensed by the law and checked by the monitor, which reports their clearance."""
    r = SphericalRobot()
    centres = [(0.712, 1.963), (-2.537, 1.078), (-2.129, -3.617), (4.581, -2.010)]
    field = ObstacleField([Obstacle.circle(d, c) for c, d in zip(centres, (0.5, 0.6, 0.6, 0.8))])
    x0 = np.array([3.0, -2.0, 0, 0, 0, 0, 0])
    for law in (TaylorPredictive(r), SphericalFl(r)):
        tr = simulate(r, TorqueCascade(law), SPIRAL, x0, dt=5e-3, duration=40, obstacles=field)
        assert tr.contacts is not None
        assert tr.contacts["min_clearance"][0] > 0.1
        assert tr.contacts["collisions"][0] == 0
        assert np.linalg.norm(tr.err[-1, 0]) < 1e-2
        assert tr.mode.any()  # the field was active at some point
    plain = simulate(r, TorqueCascade(TaylorPredictive(r)), SPIRAL, x0, dt=5e-3, steps=10)
    assert plain.contacts is None


@pytest.mark.parametrize("inputs", ["velocity", "torque"])
def test_model_l_leaving_its_domain_halts_the_environment(inputs: str) -> None:
    """Spec T18: a heading 90° off a straight reference drives Model L's lean to ±π/2 (§2.1.7);
    the simulator halts that environment (status, halts), never returning NaN, while an aligned
    environment in the same batch runs on."""
    r = SphericalRobot("lean", inputs)
    law = SphericalFl(r)
    ctrl = TorqueCascade(law) if inputs == "torque" else law
    line = Waypoints([[0.0, 0.0], [20.0, 0.0]], [0.0, 20.0])
    x0 = np.zeros((2, r.nx))
    x0[0, 2] = math.pi / 2  # heading across the line
    tr = simulate(r, ctrl, line, x0, dt=2e-3, duration=5.0)
    assert np.isfinite(tr.x).all() and np.isfinite(tr.u).all()
    assert [h[0] for h in tr.halts] == [0]
    _env, step, reason, agent = tr.halts[0]
    assert agent == 0
    assert "lean" in reason and step > 0
    assert (tr.status[step:, 0] == HALTED).all() and (tr.status[:step, 0] != HALTED).all()
    np.testing.assert_array_equal(
        tr.x[step + 1 :, 0], np.broadcast_to(tr.x[step, 0], tr.x[step + 1 :, 0].shape)
    )
    assert r.lean_margin(tr.x[-1, 0, :5]) > 0.05  # the frozen state is the last valid one
    assert not (tr.status[:, 1] == HALTED).any()
    assert np.linalg.norm(tr.err[-1, 1]) < 1e-2  # (the torque plant starts at rest: slower)
    metrics = nonholo.trajectory_metrics(tr)
    assert metrics["halted"].tolist() == [1.0, 0.0]
