"""Linear MPC and explicit MPC from Python (spec mpc-apf.md §8–§11).

The maths is checked against independent NumPy computations: the condensed QP rebuilt from the
spec's formulas (§8.5, §9.2), an independent projected-gradient solver for the box QP, the KKT
conditions of every answer, and the spec's reference numbers (§10.3).
"""

from __future__ import annotations

import math
import pickle
import signal
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import nonholo
from conftest import raises_exactly
from nonholo import (
    Circle,
    ExplicitMpc,
    LinearMpc,
    ParameterError,
    ShapeError,
    SolverError,
    Unicycle,
    UnsupportedError,
)

V_R, W_R, T = 0.45, -0.3, 0.02
Q, R, P = np.array([1.0, 1.0, 0.5]), np.array([1.0, 1.0]), np.array([20.0, 100.0, 15.0])
U_MIN, U_MAX = np.array([-0.15, -1.5]), np.array([0.45, 0.9])
BOX = np.array([1.5, 1.5, math.pi / 2])


@pytest.fixture(scope="module")
def law() -> ExplicitMpc:
    """The spec's default explicit law (§10.3)."""
    return ExplicitMpc.build()


def box_points(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.ascontiguousarray(rng.uniform(-BOX, BOX, size=(n, 3)))


# ---- independent NumPy references ----


def euler_model(v_r: float = V_R, w_r: float = W_R, t: float = T) -> tuple[np.ndarray, np.ndarray]:
    """§8.5: A = I + T A_c, B = T B_c."""
    a_c = np.array([[0.0, w_r, 0.0], [-w_r, 0.0, v_r], [0.0, 0.0, 0.0]])
    b_c = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    return np.eye(3) + t * a_c, t * b_c


def condensed(n: int = 10) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """§9.2: H = 2(S_uᵀ Q̄ S_u + R̄), F = 2 S_xᵀ Q̄ S_u, Y = 2(S_xᵀ Q̄ S_x + Q)."""
    a, b = euler_model()
    s_x = np.vstack([np.linalg.matrix_power(a, k) for k in range(1, n + 1)])
    s_u = np.zeros((3 * n, 2 * n))
    for k in range(n):
        for j in range(k + 1):
            s_u[3 * k : 3 * k + 3, 2 * j : 2 * j + 2] = np.linalg.matrix_power(a, k - j) @ b
    q_bar = np.diag(np.concatenate([np.tile(Q, n - 1), P]))
    r_bar = np.diag(np.tile(R, n))
    h = 2.0 * (s_u.T @ q_bar @ s_u + r_bar)
    f = 2.0 * s_x.T @ q_bar @ s_u
    y = 2.0 * (s_x.T @ q_bar @ s_x + np.diag(Q))
    return h, f, y


def projected_gradient(h: np.ndarray, c: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """min ½ Uᵀ H U + cᵀ U on a box, by projected gradient (step 1/λ_max, linear convergence
    at rate 1 − 1/cond(H) ≈ 0.08 here): an independent solver."""
    step = 1.0 / np.linalg.eigvalsh(h).max()
    u = np.clip(np.zeros_like(c), lo, hi)
    for _ in range(2000):
        nxt = np.clip(u - step * (h @ u + c), lo, hi)
        if np.abs(nxt - u).max() < 1e-15:
            break
        u = nxt
    return u


def kkt_residual(qp: dict[str, Any], z: np.ndarray, active: list[int]) -> tuple[float, float, float]:
    """(max primal violation, stationarity residual, min multiplier) of ``z`` for the standard-form
    QP, with the multipliers of the ``active`` inequality rows from least squares."""
    p, q, a, b, n_eq = qp["P"], qp["q"], qp["A"], qp["b"], qp["n_eq"]
    viol = float(max(np.abs(a[:n_eq] @ z - b[:n_eq]).max(initial=0.0), (a[n_eq:] @ z - b[n_eq:]).max()))
    rows = list(range(n_eq)) + [n_eq + i for i in active]
    grad = p @ z + q
    lam, *_ = np.linalg.lstsq(a[rows].T, -grad, rcond=None)
    stat = float(np.abs(grad + a[rows].T @ lam).max())
    return viol, stat, float(lam[n_eq:].min(initial=0.0))


# ---- LinearMpc: construction and errors ----


def test_linear_mpc_defaults_are_the_spec() -> None:
    m = LinearMpc()
    assert (m.horizon, m.period) == (10, 0.02)
    assert m.q == (1.0, 1.0, 0.5) and m.r == (1.0, 1.0) and m.p == (20.0, 100.0, 15.0)
    assert m.u_min == (-0.15, -1.5) and m.u_max == (0.45, 0.9) and m.du_max is None
    assert (m.formulation, m.linearization, m.discretization, m.input_bounds) == (
        "condensed",
        "at_time",
        "euler",
        "fixed",
    )
    assert m.nominal == (0.45, -0.3) and m.limits == {"v_min": 0.0, "v_max": 0.6, "omega_max": 1.2}
    assert m.polish and m.hot_start and m.n_rows == 0
    assert repr(m).startswith("LinearMpc(horizon=10, q=(1.0, 1.0, 0.5)")
    # The same settings in every form: keywords, dict, pickle.
    assert LinearMpc.from_dict(m.to_dict()) == m and pickle.loads(pickle.dumps(m)) == m
    assert LinearMpc.__doc__ and ExplicitMpc.__doc__


@pytest.mark.parametrize(
    ("kwargs", "cls", "words"),
    [
        ({"horizon": 0}, ParameterError, ["horizon", ">= 1"]),
        ({"horizon": -3}, ParameterError, ["horizon"]),
        ({"horizon": 10**6}, ParameterError, ["horizon", "1000"]),
        ({"period": 0.0}, ParameterError, ["period"]),
        ({"period": math.nan}, ParameterError, ["period"]),
        ({"q": (1.0, 1.0)}, ShapeError, ["q", "(3,)"]),
        ({"q": [[1.0, 1.0, 1.0]]}, ShapeError, ["q"]),
        ({"q": (1.0, -1.0, 1.0)}, ParameterError, ["q"]),
        ({"r": (0.0, 1.0)}, ParameterError, ["r"]),
        ({"p": (1.0, math.inf, 1.0)}, ParameterError, ["p"]),
        ({"N": 10}, ParameterError, ["N", "unknown field", "horizon"]),
        ({"u_min": (1.0, -1.5)}, ParameterError, ["u_min"]),
        ({"u_max": np.array([True, False])}, ShapeError, ["u_max", "float64", "bool"]),
        ({"du_max": (0.0, 1.0)}, ParameterError, ["du_max"]),
        ({"formulation": "dense"}, ParameterError, ["formulation", "condensed", "sparse"]),
        ({"linearization": "ltv"}, ParameterError, ["linearization", "along_horizon"]),
        ({"discretization": "rk4"}, ParameterError, ["discretization"]),
        ({"input_bounds": "none"}, ParameterError, ["input_bounds"]),
        ({"limits": (0.0, -1.0, 1.0)}, ParameterError, ["v_max"]),
        ({"max_iter": 0}, ParameterError, ["max_iter"]),
        ({"tol": -1.0}, ParameterError, ["tol"]),
    ],
)
def test_linear_mpc_bad_parameters(kwargs: dict[str, Any], cls: type[Exception], words: list[str]) -> None:
    with raises_exactly(cls, *words):
        LinearMpc(**kwargs)


def test_linear_mpc_is_keyword_only() -> None:
    with pytest.raises(TypeError):
        LinearMpc(10)  # type: ignore[misc]


def test_solve_bad_inputs_leave_the_controller_usable() -> None:
    m = LinearMpc()
    with raises_exactly(ShapeError, "e", "(3,)"):
        m.solve([0.1, 0.2])
    with raises_exactly(ShapeError, "e"):
        m.solve(np.zeros((2, 3)))
    with raises_exactly(ParameterError, "e", "NaN"):
        m.solve([0.1, math.nan, 0.0])
    with raises_exactly(ShapeError, "float64"):
        m.solve(np.array([0, 0, 0], dtype=np.complex128))
    with raises_exactly(ParameterError, "formulation"):
        m.qp_matrices([0.0, 0.0, 0.0], formulation="qp")
    with raises_exactly(ParameterError, "v_r"):
        m.set_model(math.inf, 0.0)
    with raises_exactly(ShapeError, "u"):
        m.set_previous_input([1.0, 2.0, 3.0])
    assert m.solve([0.3, 0.3, 0.0]).polished


# ---- LinearMpc: the maths ----


def test_spec_point_u0() -> None:
    """§10.3: at e(0) = (0.3, 0.3, 0), A = {20, 22, 24, 26} and u₀ = (−0.15, −0.05125)."""
    m = LinearMpc()
    s = m.solve(np.array([0.3, 0.3, 0.0]))
    assert s.status == "solved" and s.polished and s.usable
    assert s.u.shape == (10, 2) and s.u0.shape == (2,)
    np.testing.assert_allclose(s.u0, [-0.15, -0.05125], atol=1e-5)
    assert s.active == [20, 22, 24, 26]
    assert m.last_solve.polished and m.last_solve.status == "solved" and m.last_solve.solve_time > 0.0
    assert "u0=(-0.15" in repr(s)


def test_qp_matrices_are_the_condensed_qp_of_the_spec() -> None:
    """P, q, A, b of the condensed form equal §9.2 rebuilt in NumPy from §8.5's A, B."""
    a, b = euler_model()
    np.testing.assert_allclose(b, [[0.02, 0], [0, 0], [0, 0.02]], atol=1e-15)
    np.testing.assert_allclose(a, [[1, -0.006, 0], [0.006, 1, 0.009], [0, 0, 1]], atol=1e-15)
    h, f, y = condensed()
    x = np.array([0.3, -0.2, 0.4])
    qp = LinearMpc().qp_matrices(x)
    assert qp["formulation"] == "condensed" and (qp["n_eq"], qp["n_ineq"]) == (0, 40)
    np.testing.assert_allclose(qp["P"], h, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(qp["q"], f.T @ x, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(qp["A"], np.vstack([np.eye(20), -np.eye(20)]))
    np.testing.assert_allclose(qp["b"], np.concatenate([np.tile(U_MAX, 10), -np.tile(U_MIN, 10)]))
    assert qp["cost_offset"] == pytest.approx(0.5 * x @ y @ x, rel=1e-12)
    # Reference numbers of §9.2.
    d = np.diag(qp["P"])
    assert 2.012 - 1e-4 <= d.min() and d.max() <= 2.0234 + 1e-4
    assert np.linalg.cond(qp["P"]) == pytest.approx(1.09, abs=0.01)
    # CSC export: the upper triangle exactly as stored.
    data, indices, indptr, shape = qp["P_csc"]
    dense = np.zeros(shape)
    for c in range(shape[1]):
        dense[indices[indptr[c] : indptr[c + 1]], c] = data[indptr[c] : indptr[c + 1]]
    np.testing.assert_array_equal(dense, np.triu(qp["P"]))
    assert indices.dtype == np.int64 and len(indptr) == shape[1] + 1


def test_solutions_match_an_independent_solver_and_satisfy_kkt(rng: np.random.Generator) -> None:
    """U* equals projected gradient on the NumPy-built QP; KKT holds with λ ≥ 0; the cost is J."""
    h, f, _ = condensed()
    lo, hi = np.tile(U_MIN, 10), np.tile(U_MAX, 10)
    m = LinearMpc()
    for x in box_points(rng, 60):
        s = m.solve(x)
        assert s.polished
        u = s.u.ravel()
        np.testing.assert_allclose(u, projected_gradient(h, f.T @ x, lo, hi), atol=1e-9)
        qp = m.qp_matrices(x)
        viol, stat, lam_min = kkt_residual(qp, u, s.active)
        assert viol <= 1e-12 and stat <= 1e-10 and lam_min >= -1e-10
        j = 0.5 * u @ qp["P"] @ u + qp["q"] @ u + qp["cost_offset"]
        assert s.cost == pytest.approx(j, rel=1e-10)


def test_sparse_formulation_same_optimum_and_dynamics(rng: np.random.Generator) -> None:
    """The sparse QP (inputs and predicted errors) gives the condensed optimum, and its
    equality rows are the error dynamics e_{k+1} = A e_k + B u_k."""
    cond, sparse = LinearMpc(), LinearMpc(formulation="sparse")
    a, b = euler_model()
    for x in box_points(rng, 20):
        sc, ss = cond.solve(x), sparse.solve(x)
        np.testing.assert_allclose(ss.u, sc.u, atol=1e-9)
        assert ss.cost == pytest.approx(sc.cost, rel=1e-9)
        qp = sparse.qp_matrices(x)
        assert qp["formulation"] == "sparse" and qp["n_eq"] == 30 and qp["P"].shape == (50, 50)
        e, es = x, []
        for k in range(10):
            e = a @ e + b @ sc.u[k]
            es.append(e)
        z = np.concatenate([sc.u.ravel(), np.concatenate(es)])
        np.testing.assert_allclose(qp["A"][:30] @ z, qp["b"][:30], atol=1e-12)
        assert 0.5 * z @ qp["P"] @ z + qp["cost_offset"] == pytest.approx(sc.cost, rel=1e-10)


def test_du_max_rows_bound_the_rate() -> None:
    """|u_k − u_{k−1}| ≤ du_max from u_{−1} along the plan. At this point the ramp meets the box
    (u₁ = −0.05, −0.10, −0.15, −0.15, …): box and rate rows together are linearly dependent
    (LICQ fails, §10.4), so the polish declines and clarabel's answer (tol 1e-8) is returned;
    at a milder point the rate-bound optimum is polished and exact."""
    du = np.array([0.05, 0.1])
    m = LinearMpc(du_max=du)
    m.set_previous_input([0.0, 0.0])
    s = m.solve([0.6, -0.4, 0.3])
    assert s.usable and s.status == "solved"
    steps = np.diff(np.vstack([[0.0, 0.0], s.u]), axis=0)
    assert np.all(np.abs(steps) <= du + 1e-7)
    assert np.any(np.isclose(np.abs(steps), du, atol=1e-7))  # the bound binds here
    free = LinearMpc().solve([0.6, -0.4, 0.3])
    assert s.cost > free.cost + 1e-3  # a constraint that binds costs something
    mild = m.solve([0.1, -0.05, 0.02])
    assert mild.polished
    steps = np.diff(np.vstack([[0.0, 0.0], mild.u]), axis=0)
    assert np.all(np.abs(steps) <= du + 1e-12)
    qp = m.qp_matrices([0.1, -0.05, 0.02])
    assert qp["n_ineq"] == 80  # box rows, then the rate rows
    viol, stat, lam_min = kkt_residual(qp, mild.u.ravel(), mild.active)
    assert viol <= 1e-12 and stat <= 1e-10 and lam_min >= -1e-10


def test_control_maps_u_to_v_omega() -> None:
    """§11.2: v = v_r cos e₃ − u₁*, ω = ω_r − u₂* with e the Kanayama error (§8.1) of the pose."""
    ref = Circle(1.5, W_R, center=(0.0, 0.0), phase=math.pi / 2)
    pos, vel, _ = ref.sample(0.7)
    th_r = math.atan2(vel[1], vel[0])
    x = np.array([pos[0] - 0.05, pos[1] + 0.04, th_r + 0.1])
    c, s = math.cos(x[2]), math.sin(x[2])
    dx, dy = pos[0] - x[0], pos[1] - x[1]
    e = np.array([c * dx + s * dy, -s * dx + c * dy, th_r - x[2]])
    u0 = LinearMpc().solve(e).u0
    u, status = LinearMpc().control(x, 0.7, ref)
    np.testing.assert_allclose(u, [V_R * math.cos(e[2]) - u0[0], W_R - u0[1]], atol=1e-9)
    assert status in (0, 1)


def test_closed_loop_with_simulate_converges() -> None:
    """The spec's circle from the §13 start: the error decays (slowly, §9.1) and the inputs stay
    within the physical limits; the first simulated input is the controller's command."""
    ref = Circle(1.5, W_R, center=(0.0, 0.0), phase=math.pi / 2)
    x0 = np.array([-0.3, 1.2, 0.0])
    mpc = LinearMpc()
    traj = nonholo.simulate(Unicycle(0.0, 0.6, 1.2), mpc, ref, x0, dt=T, duration=25.0, integrator="exact")
    err = np.linalg.norm(traj.err[:, 0], axis=1)
    assert err[-1] < 0.05 < err[0]
    assert np.all(traj.u[:, 0, 0] >= -1e-12) and np.all(traj.u[:, 0, 0] <= 0.6 + 1e-12)
    assert np.all(np.abs(traj.u[:, 0, 1]) <= 1.2 + 1e-12)
    assert set(np.unique(traj.mode)) <= {0, 1}  # clarabel or polished, never the fallback
    u0, _ = LinearMpc().control(x0, 0.0, ref)
    np.testing.assert_allclose(traj.u[0, 0], u0, atol=1e-12)
    assert mpc.n_rows == 0  # the simulator ran its own copy


def test_batch_sim_parallel_equals_serial_and_single_runs() -> None:
    """Each environment gets its own fresh controller: a parallel batch equals the serial one and
    each single-robot run, bit for bit."""
    ref = Circle(1.5, W_R, center=(0.0, 0.0), phase=math.pi / 2)
    x0 = np.array([[-0.3, 1.2, 0.0], [0.2, 1.7, -0.3], [0.0, 1.3, 0.2], [-0.1, 1.5, 0.4]])
    model, mpc = Unicycle(0.0, 0.6, 1.2), LinearMpc()
    par = nonholo.simulate(model, mpc, ref, x0, dt=T, steps=150, integrator="exact", parallel=True)
    ser = nonholo.simulate(model, mpc, ref, x0, dt=T, steps=150, integrator="exact", parallel=False)
    np.testing.assert_array_equal(par.x, ser.x)
    np.testing.assert_array_equal(par.u, ser.u)
    for i in range(4):
        one = nonholo.simulate(model, mpc, ref, x0[i], dt=T, steps=150, integrator="exact")
        np.testing.assert_array_equal(one.x[:, 0], par.x[:, i])


def test_control_batch_memory_and_reset() -> None:
    ref = Circle(1.5, W_R, center=(0.0, 0.0), phase=math.pi / 2)
    m = LinearMpc()
    xs = np.array([[-0.3, 1.2, 0.0], [0.1, 1.6, -0.2], [0.0, 1.4, 0.1]])
    u, s = m.control(xs, 0.0, ref)
    assert u.shape == (3, 2) and s.shape == (3,) and s.dtype == np.uint8 and m.n_rows == 3
    for i in range(3):  # each row equals a fresh controller on that row
        ui, _ = LinearMpc().control(xs[i], 0.0, ref)
        np.testing.assert_allclose(u[i], ui, atol=1e-12)
    with raises_exactly(ShapeError, "3 row(s)", "reset()"):
        m.control(xs[:2], 0.02, ref)
    m.reset()
    u1, s1 = m.control(xs[0], 0.0, ref)
    assert u1.shape == (2,) and isinstance(s1, int) and m.n_rows == 1
    with raises_exactly(ParameterError, "t"):
        m.control(xs[0], math.nan, ref)
    with raises_exactly(UnsupportedError, "reference"):
        m.control(xs[0], 0.0, "circle")  # type: ignore[arg-type]


# ---- ExplicitMpc ----


def test_default_law_has_66_regions_and_the_spec_structure(law: ExplicitMpc) -> None:
    """§10.3: 66 regions, active-set sizes 1, 11, 10, …, 2, only u₁ bounds ever active, and the
    unconstrained law F_∅ of the spec."""
    assert law.n_regions == 66 and law.has_full_law
    assert (law.horizon, law.period, law.discretization) == (10, 0.02, "euler")
    assert law.operating_point == (0.45, -0.3)
    np.testing.assert_allclose(law.box_hi, BOX)
    reg = law.regions
    sizes = np.bincount([len(a) for a in reg["active"]], minlength=11)
    assert sizes.tolist() == [1, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2]
    rows = np.concatenate([a for a in reg["active"] if a])
    assert np.all(rows % 2 == 0)  # even rows = u₁ bounds
    i0 = next(i for i, a in enumerate(reg["active"]) if not a)
    f0 = [[-0.54029, -0.07976, -0.00821], [-0.00843, -0.16236, -0.38150]]
    np.testing.assert_allclose(reg["F"][i0], f0, atol=6e-6)
    np.testing.assert_allclose(reg["g"][i0], 0.0, atol=1e-15)
    radii = reg["cheb_radius"]
    assert radii.min() == pytest.approx(5.2e-5, rel=0.05) and radii.max() == pytest.approx(0.566, rel=0.01)
    assert len(reg["H"]) == 66 and reg["H"][0].shape[1] == 3 and reg["F"].shape == (66, 2, 3)
    for h in reg["H"]:
        np.testing.assert_allclose(np.linalg.norm(h, axis=1), 1.0, atol=1e-12)
    assert len(law.problem_hash) == 64 and law.build_stats is not None
    assert law.build_stats["uncovered_after_repair"] == 0
    u, region = law.evaluate([0.3, 0.3, 0.0])
    assert reg["active"][region] == [20, 22, 24, 26]
    np.testing.assert_allclose(u, [-0.15, -0.05125], atol=1e-5)


def test_explicit_equals_online_qp_on_random_points(law: ExplicitMpc, rng: np.random.Generator) -> None:
    """2,000 uniform points of the box: u*_exp = u*_QP (spec: 2.5e-15) and the stored full
    sequence K_full e + k_full is the whole QP optimum."""
    xs = box_points(rng, 2000)
    u, region = law.evaluate(xs)
    assert u.shape == (2000, 2) and region.shape == (2000,) and region.dtype == np.int64
    assert np.all(region >= 0)
    reg, m = law.regions, LinearMpc()
    worst, worst_seq = 0.0, 0.0
    for i, x in enumerate(xs):
        s = m.solve(x)
        worst = max(worst, float(np.abs(u[i] - s.u0).max()))
        seq = reg["K_full"][region[i]] @ x + reg["k_full"][region[i]]
        worst_seq = max(worst_seq, float(np.abs(seq - s.u.ravel()).max()))
    assert worst <= 1e-6 and worst_seq <= 1e-6
    assert worst <= 1e-12  # both are exact: agreement to rounding
    # Single evaluation equals the batch row.
    u1, r1 = law.evaluate(xs[17])
    np.testing.assert_array_equal(u1, u[17])
    assert r1 == region[17]


def test_law_is_continuous_across_region_boundaries(law: ExplicitMpc, rng: np.random.Generator) -> None:
    """Along segments crossing many facets, |Δu| ≤ L |Δe| with L the largest gain (§10.3:
    the law is continuous; jumps across facets are ~1e-16)."""
    lip = max(np.linalg.norm(f, 2) for f in law.regions["F"])
    for _ in range(20):
        a, b = box_points(rng, 2)
        s = np.linspace(0.0, 1.0, 4001)[:, None]
        pts = np.ascontiguousarray(a + s * (b - a))
        u, region = law.evaluate(pts)
        assert np.all(region >= 0)
        step = np.linalg.norm(b - a) / 4000
        assert np.abs(np.diff(u, axis=0)).max() <= lip * step * (1 + 1e-9) + 1e-12


def test_save_load_round_trips(law: ExplicitMpc, tmp_path: Path, rng: np.random.Generator) -> None:
    js, bn = tmp_path / "law.json", tmp_path / "law.bin"
    assert Path(law.save(js)) == js and Path(law.save(bn)) == bn
    from_json, from_bin = ExplicitMpc.load(js), ExplicitMpc.load(str(bn))
    assert from_json.to_bytes() == law.to_bytes() == from_bin.to_bytes() == bn.read_bytes()
    assert from_json.to_json() == law.to_json()
    assert from_json.has_full_law and not from_bin.has_full_law
    assert from_json.problem_hash == from_bin.problem_hash == law.problem_hash
    xs = box_points(rng, 2000)
    u, r = law.evaluate(xs)
    for other in (
        from_json,
        from_bin,
        ExplicitMpc.from_bytes(law.to_bytes()),
        ExplicitMpc.from_json(law.to_json()),
    ):
        u2, r2 = other.evaluate(xs)
        np.testing.assert_array_equal(u2, u)
        np.testing.assert_array_equal(r2, r)
    for key in ("F", "g", "cheb_center", "cheb_radius"):
        np.testing.assert_array_equal(from_json.regions[key], law.regions[key])
    assert from_json.regions["active"] == law.regions["active"]
    rb = from_bin.regions
    np.testing.assert_array_equal(rb["F"], law.regions["F"])
    for h1, h2 in zip(rb["H"], law.regions["H"]):
        np.testing.assert_array_equal(h1, h2)
    assert rb["active"] is None and rb["cheb_center"] is None and from_bin.problem is None
    assert from_json.problem is not None and from_json.problem["q"] == [1.0, 1.0, 0.5]
    # A binary law cannot be written as JSON; bad files are typed errors.
    with raises_exactly(UnsupportedError, "JSON", "binary"):
        from_bin.save(tmp_path / "again.json")
    with raises_exactly(ParameterError, "extension"):
        law.save(tmp_path / "law.txt")
    corrupt = bytearray(law.to_bytes())
    corrupt[200] ^= 0xFF
    with raises_exactly(ParameterError, "checksum"):
        ExplicitMpc.from_bytes(bytes(corrupt))
    with raises_exactly(ParameterError, "explicit law"):
        ExplicitMpc.from_bytes(law.to_bytes()[:-9])
    tampered = js.read_text().replace('"v_r":0.45', '"v_r":0.46')
    with raises_exactly(ParameterError, "sha256"):
        ExplicitMpc.from_json(tampered)
    with pytest.raises(FileNotFoundError):
        ExplicitMpc.load(tmp_path / "missing.json")
    sniffed = tmp_path / "law.dat"
    sniffed.write_bytes(law.to_bytes())
    assert ExplicitMpc.load(sniffed).n_regions == 66


def test_outside_box_is_flagged_never_nan(law: ExplicitMpc) -> None:
    xs = np.array([[2.0, 0.0, 0.0], [0.1, -0.2, 0.3], [0.0, 0.0, 1.6], [-1.5, 1.5, -math.pi / 2]])
    u, region = law.evaluate(xs)
    assert np.all(np.isfinite(u))
    assert region[0] == -1 and region[2] == -1 and region[1] >= 0 and region[3] >= 0  # box corner inside
    np.testing.assert_array_equal(u[[0, 2]], 0.0)
    u_s, r_s = law.evaluate([5.0, 5.0, 5.0])
    assert r_s == -1 and np.all(np.isfinite(u_s))
    # With a fallback controller the flagged rows get the online QP's answer (§11.1).
    m = LinearMpc()
    u_fb, r_fb = law.evaluate(xs, fallback=m)
    np.testing.assert_array_equal(r_fb, region)
    np.testing.assert_allclose(u_fb[0], LinearMpc().solve(xs[0]).u0, atol=1e-12)
    np.testing.assert_allclose(u_fb[2], LinearMpc().solve(xs[2]).u0, atol=1e-12)
    np.testing.assert_array_equal(u_fb[[1, 3]], u[[1, 3]])
    with raises_exactly(ParameterError, "fallback"):
        law.evaluate(xs, fallback=LinearMpc(horizon=5))
    with raises_exactly(ParameterError, "e", "NaN"):
        law.evaluate([0.0, math.nan, 0.0])
    with raises_exactly(ShapeError, "e"):
        law.evaluate(np.zeros((4, 2)))


def test_progress_callback_and_cancellation(capsys: pytest.CaptureFixture[str]) -> None:
    seen: list[dict[str, int]] = []
    law = ExplicitMpc.build(progress=seen.append)
    assert law.n_regions == 66
    assert [p["regions"] for p in seen] == list(range(1, 67))  # one call per stored region
    assert all(p["visited"] >= p["regions"] for p in seen)

    def stop(p: dict[str, int]) -> None:
        if p["regions"] == 5:
            raise RuntimeError("enough")

    with raises_exactly(RuntimeError, "enough"):
        ExplicitMpc.build(progress=stop)

    def interrupt(p: dict[str, int]) -> None:
        signal.raise_signal(signal.SIGINT)  # as Ctrl-C: Python raises KeyboardInterrupt here

    # A process started in the background by a non-interactive shell inherits an ignored SIGINT
    # (Python then installs no handler): install Python's own for the test, restore it after.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            ExplicitMpc.build(progress=interrupt)
    finally:
        signal.signal(signal.SIGINT, previous)
    # The module is still usable afterwards; True prints, False is silent; other objects are refused.
    assert ExplicitMpc.build(progress=True).n_regions == 66
    assert "explicit MPC build: done, 66 regions" in capsys.readouterr().err
    assert ExplicitMpc.build(progress=False).n_regions == 66
    assert capsys.readouterr().err == ""
    with raises_exactly(UnsupportedError, "progress", "str"):
        ExplicitMpc.build(progress="yes")  # type: ignore[arg-type]


def test_build_bad_parameters() -> None:
    with raises_exactly(ParameterError, "box"):
        ExplicitMpc.build(box_lo=(1.0, -1.0, -1.0), box_hi=(0.5, 1.0, 1.0))
    with raises_exactly(ParameterError, "eps_step"):
        ExplicitMpc.build(eps_step=-1e-5)
    with raises_exactly(ParameterError, "eps_step", "tol_in"):
        ExplicitMpc.build(eps_step=1e-9, tol_in=1e-8)
    with raises_exactly(ParameterError, "horizon"):
        ExplicitMpc.build(horizon=0)
    with raises_exactly(ParameterError, "limits", "u_min"):
        ExplicitMpc.build(limits=(0.0, 0.6, 1.2), u_min=(-0.1, -1.0))
    with raises_exactly(ParameterError, "discretization"):
        ExplicitMpc.build(discretization="exact")
    with raises_exactly(ShapeError, "box_hi"):
        ExplicitMpc.build(box_hi=(1.0, 1.0))
    with raises_exactly(SolverError, "max_regions"):
        ExplicitMpc.build(max_regions=10)


def test_limits_option_and_zoh_variant() -> None:
    """limits=(0, 0.6, 1.2) at the spec's point gives the spec's bounds, hence the same law;
    the exact-ZOH variant also has 66 regions (§8.5)."""
    a = ExplicitMpc.build(limits=(0.0, 0.6, 1.2))
    assert a.problem is not None
    np.testing.assert_allclose(a.problem["u_min"], U_MIN, atol=1e-15)
    np.testing.assert_allclose(a.problem["u_max"], U_MAX, atol=1e-15)
    assert a.n_regions == 66
    z = ExplicitMpc.build(discretization="zoh")
    assert z.n_regions == 66 and z.discretization == "zoh" and z.problem_hash != a.problem_hash


def test_plot_slice_written(law: ExplicitMpc, tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    out = law.plot_slice(tmp_path / "slice.png", fixed_axis=2, fixed_value=0.0, resolution=80)
    assert Path(out).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with raises_exactly(ParameterError, "fixed_axis"):
        law.plot_slice(tmp_path / "bad.png", fixed_axis=3)


@pytest.mark.parametrize(
    ("kwargs", "far"),
    [({"r": (1e-308, 1e-308)}, [1e308, 0.0, 0.0]), ({"horizon": 1}, [1e200, 0.0, 0.0])],
)
def test_hot_start_never_returns_nan_or_an_input_outside_the_box(kwargs: dict, far: list) -> None:
    # Once: u0 = (nan, nan) "solved" (tiny R), and u0 = -8.5e183 "solved" (N = 1): the hot
    # start's check passed NaN comparisons. Errors beyond the world bound are refused now; up
    # to it, whatever the status, the input is finite and boxed.
    mpc = nonholo.LinearMpc(**kwargs)
    mpc.solve([0.3, 0.3, 0.0])
    with raises_exactly(ParameterError, "world bound"):
        mpc.solve(far)
    edge = [np.sign(far[0]) * 1e9, 0.0, 0.0]
    for e in (edge, [0.3, 0.3, 0.0], edge, [-1e9, 1e9, 1e9]):
        sol = mpc.solve(e)
        u = np.asarray(sol.u)
        assert np.isfinite(u).all(), (e, sol.status, u)
        assert (u[:, 0] >= -0.15 - 1e-6).all() and (u[:, 0] <= 0.45 + 1e-6).all(), (e, u)
        assert (u[:, 1] >= -1.5 - 1e-6).all() and (u[:, 1] <= 0.9 + 1e-6).all(), (e, u)


def test_the_default_path_answers_random_points_exactly_without_clarabel() -> None:
    """The exact dual active-set step (docs/mpc.md): on errors drawn across the explicit law's
    box, in random order, the default path reports "hot_start" or "active_set" (never clarabel)
    and gives clarabel + polish's answers; ``active_set=False`` falls back to clarabel."""
    rng = np.random.default_rng(5)
    points = rng.uniform(-1.0, 1.0, (200, 3)) * np.array([1.5, 1.5, np.pi / 2])
    for horizon in (10, 30):
        default = nonholo.LinearMpc(horizon=horizon)
        clarabel = nonholo.LinearMpc(horizon=horizon, hot_start=False, active_set=False)
        assert default.active_set and not clarabel.active_set
        methods = set()
        for e in points:
            got, want = default.solve(e), clarabel.solve(e)
            assert want.method == "clarabel" and want.iterations > 0
            assert got.polished and got.iterations == 0
            methods.add(got.method)
            np.testing.assert_allclose(got.u, want.u, atol=1e-9)
        assert methods == {"hot_start", "active_set"}
        assert default.last_solve.method in ("hot_start", "active_set")
