//! Model predictive control: `LinearMpc` (online, clarabel + exact polish, spec `mpc-apf.md`
//! §8–§9, §11.2–§11.3), its answers (`MpcSolution`, `SolveInfo`), and `ExplicitMpc` (the
//! explicit law of §10: build, point location §11.1, JSON / compact binary storage §10.5).
//!
//! Thin: every number comes from `nonholo_mpc::online::LinearMpc`, `nonholo_mpc::explicit` and
//! the no_std evaluator `nonholo::explicit::ExplicitLaw`; this module converts and maps errors.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict};

use nonholo::explicit::format::ExplicitLawBuf;
use nonholo::explicit::{DecodeError, Fallback, PiecewiseAffineLaw};
use nonholo::math::Vector3;
use nonholo::models::UnicycleBounds;
use nonholo_mpc::condensed::MpcWeights;
use nonholo_mpc::error_model::Discretization;
use nonholo_mpc::explicit::{
    build, BuildError, BuildOutput, BuildSettings, BuildStats, ExplicitMpcLaw, ExplicitProblem, InputLimits,
    LawIoError, Progress,
};
use nonholo_mpc::online::{InputBounds, LinearMpc, Linearization, MpcSettings, QpSolution};
use nonholo_mpc::qp::{Formulation, QpStatus};
use nonholo_sim::systems::PlanarController;

use crate::controllers::{command_out, control_rows};
use crate::convert::{array, count, detached, finite, fmt_shape, positive, rows, rows_out, type_name};
use crate::errors::{CoreResultExt, ParameterError, ShapeError, SolverError, UnsupportedError};
use crate::models::fr;
use crate::references::extract_reference;

// ---- helpers ----

/// One `(n,)` vector argument (dtype, shape and finiteness checked by [`rows`]).
fn vector<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    let r = rows::<N>(obj, name)?;
    match (r.batched, r.rows.first()) {
        (false, Some(v)) => Ok(core::array::from_fn(|i| v[i])),
        _ => Err(ShapeError::new_err(format!(
            "`{name}`: expected shape ({N},), got {}",
            fmt_shape(&r.shape())
        ))),
    }
}

/// `obj` as an `(n,)` vector, or `default` when `None`.
fn vector_or<const N: usize>(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    default: [f64; N],
) -> PyResult<[f64; N]> {
    obj.map_or(Ok(default), |o| vector::<N>(o, name))
}

/// A string option among `choices` (`ParameterError` naming the field and the choices).
fn choice<T: Copy>(name: &str, value: &str, choices: &[(&str, T)]) -> PyResult<T> {
    choices.iter().find(|(n, _)| *n == value).map(|(_, v)| *v).ok_or_else(|| {
        let names: Vec<String> = choices.iter().map(|(n, _)| format!("{n:?}")).collect();
        ParameterError::new_err(format!("`{name}` must be one of {}, got {value:?}", names.join(", ")))
    })
}

const FORMULATIONS: [(&str, Formulation); 2] =
    [("condensed", Formulation::Condensed), ("sparse", Formulation::Sparse)];
const LINEARIZATIONS: [(&str, Linearization); 3] = [
    ("at_time", Linearization::AtTime),
    ("fixed", Linearization::Fixed),
    ("along_horizon", Linearization::AlongHorizon),
];
const DISCRETIZATIONS: [(&str, Discretization); 2] =
    [("euler", Discretization::Euler), ("zoh", Discretization::ZeroOrderHold)];
const INPUT_BOUNDS: [(&str, InputBounds); 2] =
    [("fixed", InputBounds::Fixed), ("from_limits", InputBounds::FromLimits)];

fn name_of<T: PartialEq>(choices: &[(&'static str, T)], v: &T) -> &'static str {
    choices.iter().find(|(_, c)| c == v).map_or("?", |(n, _)| n)
}

/// The name of a QP outcome, as Python sees it.
fn status_name(s: QpStatus) -> &'static str {
    match s {
        QpStatus::Unsolved => "unsolved",
        QpStatus::Solved => "solved",
        QpStatus::AlmostSolved => "almost_solved",
        QpStatus::MaxIterations => "max_iterations",
        QpStatus::Infeasible => "infeasible",
        QpStatus::Failed => "failed",
        QpStatus::NonFiniteData => "non_finite_data",
    }
}

/// `(v_min, v_max, omega_max)` physical limits.
fn limits_arg(obj: Option<&Bound<'_, PyAny>>, default: UnicycleBounds<f64>) -> PyResult<UnicycleBounds<f64>> {
    match obj {
        None => Ok(default),
        Some(o) => {
            let r = rows::<3>(o, "limits")?;
            match (r.batched, r.rows.first()) {
                (false, Some(v)) => Ok(UnicycleBounds { v_min: v[0], v_max: v[1], omega_max: v[2] }),
                _ => Err(ShapeError::new_err(format!(
                    "`limits`: expected (v_min, v_max, omega_max) of shape (3,), got {}",
                    fmt_shape(&r.shape())
                ))),
            }
        }
    }
}

// ---- LinearMpc ----

/// The answer of one MPC QP (``LinearMpc.solve``): the optimal input sequence and how it was
/// obtained.
#[pyclass(module = "nonholo._native", name = "MpcSolution", frozen)]
#[derive(Debug)]
pub struct PyMpcSolution {
    inner: QpSolution,
    horizon: usize,
}

#[pymethods]
impl PyMpcSolution {
    /// The auxiliary input sequence ``U* = (u_0, …, u_{N-1})`` (spec §8.3), ``(N, 2)`` (zeros
    /// when the solve gave no usable iterate; see ``usable``).
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, self.inner.u.clone(), &[self.horizon, 2])
    }

    /// The first input ``u*_0`` ``(2,)``.
    #[getter]
    fn u0<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, self.inner.first().to_vec(), &[2])
    }

    /// The MPC cost ``J(U*; e)`` of §9.1 (``inf`` when not usable).
    #[getter]
    fn cost(&self) -> f64 {
        self.inner.cost
    }

    /// clarabel's outcome: ``"solved"``, ``"almost_solved"``, ``"max_iterations"``,
    /// ``"infeasible"``, ``"failed"``, ``"non_finite_data"`` or ``"unsolved"``.
    #[getter]
    fn status(&self) -> &'static str {
        status_name(self.inner.status)
    }

    /// clarabel iterations (0 when the hot start verified the previous active set).
    #[getter]
    fn iterations(&self) -> u32 {
        self.inner.iterations
    }

    /// ``u`` is the polished, KKT-verified exact optimum.
    #[getter]
    fn polished(&self) -> bool {
        self.inner.polished
    }

    /// The active inequality rows when polished (§9.2 numbering: ``i < 2N`` upper bound of
    /// ``U_i``, ``2N + i`` lower bound; then the ``du_max`` rows), sorted; empty otherwise.
    #[getter]
    fn active(&self) -> Vec<usize> {
        self.inner.active.clone()
    }

    /// ``u`` is a minimiser (polished, or clarabel returned an iterate).
    #[getter]
    fn usable(&self) -> bool {
        self.inner.is_usable()
    }

    fn __repr__(&self) -> String {
        let u = self.inner.first();
        format!(
            "MpcSolution(u0=({}, {}), cost={}, status={:?}, iterations={}, polished={}, active={:?})",
            fr(u[0]),
            fr(u[1]),
            fr(self.inner.cost),
            status_name(self.inner.status),
            self.inner.iterations,
            if self.inner.polished { "True" } else { "False" },
            self.inner.active
        )
    }
}

/// What the last ``LinearMpc.solve`` / ``control`` step did.
#[pyclass(module = "nonholo._native", name = "SolveInfo", frozen)]
#[derive(Debug)]
pub struct PySolveInfo {
    inner: nonholo_mpc::online::SolveInfo,
}

#[pymethods]
impl PySolveInfo {
    /// clarabel's outcome (see ``MpcSolution.status``).
    #[getter]
    fn status(&self) -> &'static str {
        status_name(self.inner.status)
    }

    /// clarabel iterations.
    #[getter]
    fn iterations(&self) -> u32 {
        self.inner.iterations
    }

    /// Wall time of the step in seconds (update + solve + polish; in ``control`` also the
    /// linearisation), measured in Rust.
    #[getter]
    fn solve_time(&self) -> f64 {
        self.inner.solve_time_ns as f64 * 1e-9
    }

    /// The answer was polished to the exact optimum.
    #[getter]
    fn polished(&self) -> bool {
        self.inner.polished
    }

    /// The status reported with the command (one of ``STATUS_NAMES``; ``"ok"`` after ``solve``).
    #[getter]
    fn control_status(&self) -> &'static str {
        self.inner.control_status.name()
    }

    /// The command came from the fallback (shifted previous plan, or ``u = 0``).
    #[getter]
    fn fallback(&self) -> bool {
        self.inner.fallback
    }

    fn __repr__(&self) -> String {
        format!(
            "SolveInfo(status={:?}, iterations={}, solve_time={}, polished={}, control_status={:?}, \
             fallback={})",
            status_name(self.inner.status),
            self.inner.iterations,
            fr(self.inner.solve_time_ns as f64 * 1e-9),
            if self.inner.polished { "True" } else { "False" },
            self.inner.control_status.name(),
            if self.inner.fallback { "True" } else { "False" }
        )
    }
}

/// Online linear MPC of the unicycle tracking error (spec ``mpc-apf.md`` §8–§9)::
///
///     min_U  Σ_{k<N} (e_kᵀ Q e_k + u_kᵀ R u_k) + e_Nᵀ P e_N
///     s.t.   e_0 = e,  e_{k+1} = A_k e_k + B_k u_k,  u_min ≤ u_k ≤ u_max  (, |Δu_k| ≤ du_max)
///
/// solved by clarabel and polished to the exact optimum; the command is
/// ``v = v_r cos e_3 − u*_1``, ``ω = ω_r − u*_2`` (§11.2) clipped to ``limits``. Defaults are
/// the spec's problem (Rust ``MpcSettings::default()``).
///
/// ``solve(e)`` answers the QP for one error; ``control(x, t, reference)`` is one closed-loop
/// step per row of ``x`` (each row has its own memory, sized by the first call like
/// ``PidHeading``); ``qp_matrices(e)`` exports the exact standard-form QP clarabel receives.
#[pyclass(module = "nonholo._native", name = "LinearMpc")]
pub struct PyLinearMpc {
    settings: MpcSettings,
    /// The controller of `solve`, `qp_matrices` and of row 0 of `control`.
    primary: LinearMpc,
    /// Controllers of rows 1.. of `control` (sized by the first batched call).
    others: Vec<LinearMpc>,
    /// Number of rows `control` is sized for (0: not yet).
    n_rows: usize,
}

impl PyLinearMpc {
    /// The settings (for the simulator variant).
    pub(crate) fn settings(&self) -> &MpcSettings {
        &self.settings
    }

    /// Builds the simulator's controller from these settings (memory reset).
    pub(crate) fn planar_controller(&self) -> PyResult<PlanarController> {
        PlanarController::linear_mpc(self.settings.clone()).py()
    }
}

#[pymethods]
impl PyLinearMpc {
    #[new]
    #[pyo3(signature = (
        *, N = 10, T = 0.02, Q = None, R = None, P = None, u_min = None, u_max = None, du_max = None,
        formulation = "condensed", linearization = "at_time", polish = true, discretization = "euler",
        nominal = None, input_bounds = "fixed", limits = None, hot_start = true, max_iter = 100,
        tol = 1e-8, time_limit = f64::INFINITY
    ))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        N: i64,
        T: f64,
        Q: Option<&Bound<'_, PyAny>>,
        R: Option<&Bound<'_, PyAny>>,
        P: Option<&Bound<'_, PyAny>>,
        u_min: Option<&Bound<'_, PyAny>>,
        u_max: Option<&Bound<'_, PyAny>>,
        du_max: Option<&Bound<'_, PyAny>>,
        formulation: &str,
        linearization: &str,
        polish: bool,
        discretization: &str,
        nominal: Option<&Bound<'_, PyAny>>,
        input_bounds: &str,
        limits: Option<&Bound<'_, PyAny>>,
        hot_start: bool,
        max_iter: i64,
        tol: f64,
        time_limit: f64,
    ) -> PyResult<Self> {
        let d = MpcSettings::default();
        let w = &d.weights;
        let horizon = count("N", N, 1)?;
        let max_iter = count("max_iter", max_iter, 1)?;
        let settings = MpcSettings {
            weights: MpcWeights {
                horizon,
                q: vector_or(Q, "Q", w.q)?,
                r: vector_or(R, "R", w.r)?,
                p: vector_or(P, "P", w.p)?,
                u_min: vector_or(u_min, "u_min", w.u_min)?,
                u_max: vector_or(u_max, "u_max", w.u_max)?,
            },
            period: positive("T", T)?,
            discretization: choice("discretization", discretization, &DISCRETIZATIONS)?,
            formulation: choice("formulation", formulation, &FORMULATIONS)?,
            linearization: choice("linearization", linearization, &LINEARIZATIONS)?,
            nominal: vector_or(nominal, "nominal", d.nominal)?,
            input_bounds: choice("input_bounds", input_bounds, &INPUT_BOUNDS)?,
            du_max: du_max.map(|o| vector::<2>(o, "du_max")).transpose()?,
            limits: limits_arg(limits, d.limits)?,
            polish,
            hot_start,
            max_iter: u32::try_from(max_iter)
                .map_err(|_| ParameterError::new_err(format!("`max_iter` is too large: {max_iter}")))?,
            tol,
            time_limit,
        };
        let primary = LinearMpc::new(settings.clone()).py()?;
        Ok(Self { settings, primary, others: Vec::new(), n_rows: 0 })
    }

    /// Solves the MPC QP at the error ``e`` ``(3,)`` = ``(e_1, e_2, e_3)`` (§8.1) with the
    /// current model (built at ``nominal``, or moved by ``set_model`` / ``control``).
    fn solve(&mut self, e: &Bound<'_, PyAny>) -> PyResult<PyMpcSolution> {
        let x = vector::<3>(e, "e")?;
        let sol = self.primary.solve(&Vector3::from(x)).clone();
        Ok(PyMpcSolution { inner: sol, horizon: self.primary.horizon() })
    }

    /// One closed-loop step at time ``t`` for ``x`` ``(3,)`` or ``(N, 3)`` (poses
    /// ``[x, y, θ]``): returns ``(u, status)`` with ``u = [v, ω]`` ``(2,)``/``(N, 2)`` and
    /// ``status`` an int / uint8 array (see ``STATUS_NAMES``). Each row keeps its own memory
    /// (previous plan, ``u_{-1}``); the number of rows is fixed by the first call until
    /// ``reset()``. ``dt`` is not read: call every ``T`` seconds (the model's period).
    #[pyo3(signature = (x, t, reference, dt = None))]
    fn control<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        dt: Option<f64>,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyAny>)> {
        let xs = rows::<3>(x, "x")?;
        let t = finite("t", t)?;
        let dt = positive("dt", dt.unwrap_or(self.settings.period))?;
        let r = extract_reference(reference, "reference")?;
        let n = xs.len();
        if self.n_rows != 0 && self.n_rows != n {
            return Err(ShapeError::new_err(format!(
                "`x`: this LinearMpc holds memory for {} row(s), got {} (shape {}); call reset() to resize",
                self.n_rows,
                n,
                fmt_shape(&xs.shape())
            )));
        }
        if n == 0 {
            return command_out(py, &xs, Vec::new(), Vec::new());
        }
        while self.others.len() + 1 < n {
            self.others.push(LinearMpc::new(self.settings.clone()).py()?);
        }
        self.n_rows = n;
        let (primary, others) = (&mut self.primary, &mut self.others);
        let (u, s) = detached(py, || -> nonholo::error::Result<(Vec<f64>, Vec<u8>)> {
            let (mut u, mut s) = control_rows(std::slice::from_mut(primary), &xs.rows[..1], t, &r, dt)?;
            if n > 1 {
                let (u2, s2) = control_rows(&mut others[..n - 1], &xs.rows[1..], t, &r, dt)?;
                u.extend(u2);
                s.extend(s2);
            }
            Ok((u, s))
        })?
        .py()?;
        command_out(py, &xs, u, s)
    }

    /// The QP at error ``e`` in clarabel's standard form ``min ½ zᵀPz + qᵀz`` s.t.
    /// ``A z + s = b``, ``s ∈ {0}^{n_eq} × ℝ₊^{n_ineq}`` (equality rows first), exactly as the
    /// solver receives it, for ``formulation`` (default: this controller's). Returns a dict:
    /// ``P`` (full symmetric, dense ``(n, n)``), ``q`` ``(n,)``, ``A`` dense ``(m, n)``, ``b``
    /// ``(m,)``, ``n_eq``, ``n_ineq``, ``cost_offset`` (add to the objective to get ``J``),
    /// ``formulation``, and ``P_csc`` / ``A_csc`` = ``(data, indices, indptr, shape)`` (``P``:
    /// the upper triangle; ``scipy.sparse.csc_matrix(P_csc[:3], shape=P_csc[3])``). Condensed:
    /// ``z = U``; sparse: ``z = (U, e_1, …, e_N)``.
    #[pyo3(signature = (e, formulation = None))]
    fn qp_matrices<'py>(
        &mut self,
        py: Python<'py>,
        e: &Bound<'py, PyAny>,
        formulation: Option<&str>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let x = vector::<3>(e, "e")?;
        let f =
            formulation.map_or(Ok(self.settings.formulation), |s| choice("formulation", s, &FORMULATIONS))?;
        let qp = self.primary.standard_qp(f, &Vector3::from(x));
        let (p, a) = match (qp.p.to_dense(), qp.a.to_dense()) {
            (Some(p), Some(a)) => (p, a),
            _ => return Err(SolverError::new_err("internal error: inconsistent CSC export")),
        };
        let n = qp.n();
        let m = qp.a.nrows;
        // Row-major dense arrays; P symmetrised from its stored upper triangle.
        let p_full: Vec<f64> =
            (0..n).flat_map(|i| (0..n).map(move |j| (i, j))).map(|(i, j)| p[(i.min(j), i.max(j))]).collect();
        let a_rows: Vec<f64> =
            (0..m).flat_map(|i| (0..n).map(move |j| (i, j))).map(|(i, j)| a[(i, j)]).collect();
        let out = PyDict::new(py);
        out.set_item("P", array(py, p_full, &[n, n])?)?;
        out.set_item("q", array(py, qp.q.clone(), &[n])?)?;
        out.set_item("A", array(py, a_rows, &[m, n])?)?;
        out.set_item("b", array(py, qp.b.clone(), &[m])?)?;
        out.set_item("n_eq", qp.n_eq)?;
        out.set_item("n_ineq", qp.n_ineq)?;
        out.set_item("cost_offset", qp.cost_offset)?;
        out.set_item("formulation", name_of(&FORMULATIONS, &f))?;
        for (key, c) in [("P_csc", &qp.p), ("A_csc", &qp.a)] {
            let nnz = c.nzval.len();
            let idx: Vec<i64> = c.rowval.iter().map(|&v| v as i64).collect();
            let ptr: Vec<i64> = c.colptr.iter().map(|&v| v as i64).collect();
            let np = ptr.len();
            let t = (
                array(py, c.nzval.clone(), &[nnz])?,
                array(py, idx, &[nnz])?,
                array(py, ptr, &[np])?,
                (c.nrows, c.ncols),
            );
            out.set_item(key, t)?;
        }
        Ok(out)
    }

    /// Uses one model built at ``(v_r, w_r)`` for every stage (``control`` overrides it unless
    /// ``linearization="fixed"``). Applies to ``solve`` / ``qp_matrices`` and row 0.
    fn set_model(&mut self, v_r: f64, w_r: f64) -> PyResult<()> {
        self.primary.set_model(v_r, w_r).py()
    }

    /// Sets ``u_{-1}`` of the ``du_max`` rows (auxiliary coordinates; ``None``: no bound on
    /// ``u_0``) of ``solve`` / ``qp_matrices`` and row 0.
    #[pyo3(signature = (u))]
    fn set_previous_input(&mut self, u: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let u = u.map(|o| vector::<2>(o, "u")).transpose()?;
        self.primary.set_previous_input(u).py()
    }

    /// Clears every row's memory (plan, ``u_{-1}``, hot start) and forgets the number of rows.
    fn reset(&mut self) {
        use nonholo::control::Controller;
        self.primary.reset();
        self.others.clear();
        self.n_rows = 0;
    }

    /// What the last ``solve`` / ``control`` step of ``solve``'s controller (row 0) did.
    #[getter]
    fn last_solve(&self) -> PySolveInfo {
        PySolveInfo { inner: self.primary.last_solve() }
    }

    /// The mode code of row 0's last ``control`` step: 0 clarabel's answer, 1 polished, 2 fallback.
    #[getter]
    fn mode(&self) -> u8 {
        use nonholo::control::Controller;
        self.primary.mode()
    }

    /// Number of rows ``control`` is sized for (0 before the first call / after ``reset()``).
    #[getter]
    fn n_rows(&self) -> usize {
        self.n_rows
    }

    /// Horizon ``N``.
    #[getter]
    #[allow(non_snake_case)]
    fn N(&self) -> usize {
        self.settings.weights.horizon
    }

    /// Sampling period ``T`` [s].
    #[getter]
    #[allow(non_snake_case)]
    fn T(&self) -> f64 {
        self.settings.period
    }

    /// Diagonal of ``Q``.
    #[getter]
    #[allow(non_snake_case)]
    fn Q(&self) -> (f64, f64, f64) {
        let q = self.settings.weights.q;
        (q[0], q[1], q[2])
    }

    /// Diagonal of ``R``.
    #[getter]
    #[allow(non_snake_case)]
    fn R(&self) -> (f64, f64) {
        let r = self.settings.weights.r;
        (r[0], r[1])
    }

    /// Diagonal of the terminal weight ``P``.
    #[getter]
    #[allow(non_snake_case)]
    fn P(&self) -> (f64, f64, f64) {
        let p = self.settings.weights.p;
        (p[0], p[1], p[2])
    }

    /// Lower bound of the auxiliary inputs.
    #[getter]
    fn u_min(&self) -> (f64, f64) {
        let u = self.settings.weights.u_min;
        (u[0], u[1])
    }

    /// Upper bound of the auxiliary inputs.
    #[getter]
    fn u_max(&self) -> (f64, f64) {
        let u = self.settings.weights.u_max;
        (u[0], u[1])
    }

    /// Rate bound per input, or ``None``.
    #[getter]
    fn du_max(&self) -> Option<(f64, f64)> {
        self.settings.du_max.map(|d| (d[0], d[1]))
    }

    /// ``"condensed"`` or ``"sparse"``.
    #[getter]
    fn formulation(&self) -> &'static str {
        name_of(&FORMULATIONS, &self.settings.formulation)
    }

    /// ``"at_time"``, ``"fixed"`` or ``"along_horizon"``.
    #[getter]
    fn linearization(&self) -> &'static str {
        name_of(&LINEARIZATIONS, &self.settings.linearization)
    }

    /// ``"euler"`` or ``"zoh"``.
    #[getter]
    fn discretization(&self) -> &'static str {
        name_of(&DISCRETIZATIONS, &self.settings.discretization)
    }

    /// ``"fixed"`` or ``"from_limits"``.
    #[getter]
    fn input_bounds(&self) -> &'static str {
        name_of(&INPUT_BOUNDS, &self.settings.input_bounds)
    }

    /// ``(v_r, w_r)`` of the model built at construction.
    #[getter]
    fn nominal(&self) -> (f64, f64) {
        (self.settings.nominal[0], self.settings.nominal[1])
    }

    /// Physical limits ``(v_min, v_max, omega_max)`` of the final clip.
    #[getter]
    fn limits(&self) -> (f64, f64, f64) {
        let l = self.settings.limits;
        (l.v_min, l.v_max, l.omega_max)
    }

    /// The exact active-set polish is on.
    #[getter]
    fn polish(&self) -> bool {
        self.settings.polish
    }

    /// The active-set hot start is on.
    #[getter]
    fn hot_start(&self) -> bool {
        self.settings.hot_start
    }

    fn __repr__(&self) -> String {
        let s = &self.settings;
        let w = &s.weights;
        format!(
            "LinearMpc(N={}, T={}, Q=({}, {}, {}), R=({}, {}), P=({}, {}, {}), formulation={:?}, \
             linearization={:?})",
            w.horizon,
            fr(s.period),
            fr(w.q[0]),
            fr(w.q[1]),
            fr(w.q[2]),
            fr(w.r[0]),
            fr(w.r[1]),
            fr(w.p[0]),
            fr(w.p[1]),
            fr(w.p[2]),
            name_of(&FORMULATIONS, &s.formulation),
            name_of(&LINEARIZATIONS, &s.linearization)
        )
    }
}

// ---- ExplicitMpc ----

/// Region code of `evaluate` for a point outside the parameter box.
const OUTSIDE_BOX: i64 = -1;
/// Region code of `evaluate` for a point in the box but in no region.
const NOT_COVERED: i64 = -2;

fn io_err(e: LawIoError) -> PyErr {
    match e {
        LawIoError::Io(e) => PyErr::from(e),
        e => ParameterError::new_err(e.to_string()),
    }
}

fn decode_err(e: DecodeError) -> PyErr {
    ParameterError::new_err(e.to_string())
}

fn build_err(e: BuildError) -> PyErr {
    match e {
        BuildError::InvalidParameter { .. } | BuildError::Condensed(_) => {
            ParameterError::new_err(e.to_string())
        }
        BuildError::Oracle { .. } | BuildError::TooManyRegions(_) => SolverError::new_err(e.to_string()),
    }
}

/// Marker payload of the unwind that cancels a build from its progress callback.
struct Cancelled;

/// Runs the build on a worker thread with the GIL released; the calling thread waits, checks
/// for signals (Ctrl-C) every 50 ms and forwards progress to `progress` (or prints it). A
/// Python exception (from the callback or `KeyboardInterrupt`) cancels the build at its next
/// stored region and is raised; nothing is left running.
fn build_with_progress(
    py: Python<'_>,
    problem: &ExplicitProblem,
    settings: &BuildSettings,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<BuildOutput> {
    let progress = progress.filter(|p| !p.is_none());
    if let Some(p) = progress {
        if !(p.is_callable() || p.cast::<PyBool>().is_ok()) {
            return Err(UnsupportedError::new_err(format!(
                "`progress` must be a callable, True/False or None, got {}",
                type_name(p)
            )));
        }
    }
    let print = progress.is_some_and(|p| p.cast::<PyBool>().is_ok_and(|b| b.is_true()));
    let callback = progress.filter(|p| p.is_callable());
    let abort = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<Progress>();
    std::thread::scope(|s| {
        let abort = &abort;
        let worker = s.spawn(move || {
            catch_unwind(AssertUnwindSafe(|| {
                build(problem, settings, |p| {
                    if abort.load(Ordering::Relaxed) {
                        std::panic::resume_unwind(Box::new(Cancelled));
                    }
                    let _ = tx.send(p);
                })
            }))
        });
        let mut rx = Some(rx);
        let mut pending: Option<PyErr> = None;
        let mut last_print = Instant::now();
        let mut latest: Option<Progress> = None;
        while let Some(r) = rx.take() {
            let (msg, r) = py.detach(move || (r.recv_timeout(Duration::from_millis(50)), r));
            let disconnected = matches!(msg, Err(mpsc::RecvTimeoutError::Disconnected));
            if !disconnected {
                rx = Some(r);
            }
            if pending.is_some() {
                continue;
            }
            let step: PyResult<()> = (|| {
                py.check_signals()?;
                if let Ok(p) = msg {
                    latest = Some(p);
                    if let Some(cb) = callback {
                        let d = PyDict::new(py);
                        d.set_item("regions", p.regions)?;
                        d.set_item("queued", p.queued)?;
                        d.set_item("visited", p.visited)?;
                        cb.call1((d,))?;
                    } else if print && last_print.elapsed() >= Duration::from_millis(500) {
                        last_print = Instant::now();
                        print_progress(py, &p, false)?;
                    }
                }
                Ok(())
            })();
            if let Err(e) = step {
                abort.store(true, Ordering::Relaxed);
                pending = Some(e);
            }
        }
        let joined = worker.join();
        if let Some(e) = pending {
            return Err(e);
        }
        let out = match joined {
            Ok(Ok(r)) => r.map_err(build_err)?,
            Ok(Err(p)) | Err(p) => {
                let msg = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".to_string());
                return Err(SolverError::new_err(format!("internal error in the explicit-MPC build: {msg}")));
            }
        };
        if print {
            let p = latest.unwrap_or(Progress { regions: out.law.regions.len(), queued: 0, visited: 0 });
            print_progress(py, &Progress { regions: out.law.regions.len(), ..p }, true)?;
        }
        Ok(out)
    })
}

/// One progress line on `sys.stderr`.
fn print_progress(py: Python<'_>, p: &Progress, done: bool) -> PyResult<()> {
    let stderr = py.import("sys")?.getattr("stderr")?;
    let line = if done {
        format!("explicit MPC build: done, {} regions\n", p.regions)
    } else {
        format!("explicit MPC build: {} regions, {} queued, {} visited\n", p.regions, p.queued, p.visited)
    };
    stderr.call_method1("write", (line,))?;
    Ok(())
}

/// An explicit MPC law (spec ``mpc-apf.md`` §10–§11): the piecewise-affine
/// ``u*(e) = F_i e + g_i`` on critical regions ``{e : H_i e ≤ k_i}`` covering the parameter
/// box, built off line (``ExplicitMpc.build``) for the condensed QP of one operating point
/// ``(v_r, w_r)``. ``evaluate`` locates the region (ordered table scan, §11.1) in the compact
/// binary form that the no_std core evaluates. A law loaded from a ``.bin`` file holds only
/// the evaluation data (no active sets, Chebyshev balls or problem weights).
#[pyclass(module = "nonholo._native", name = "ExplicitMpc", frozen)]
pub struct PyExplicitMpc {
    /// The full law (built, or loaded from JSON).
    law: Option<ExplicitMpcLaw>,
    /// The binary form every evaluation uses.
    buf: ExplicitLawBuf<3, 2>,
    stats: Option<BuildStats>,
}

impl PyExplicitMpc {
    fn from_law(law: ExplicitMpcLaw, stats: Option<BuildStats>) -> PyResult<Self> {
        let bytes = law.to_binary().map_err(io_err)?;
        let buf = ExplicitLawBuf::from_vec(bytes).map_err(decode_err)?;
        Ok(Self { law: Some(law), buf, stats })
    }

    fn from_binary(bytes: Vec<u8>) -> PyResult<Self> {
        Ok(Self { law: None, buf: ExplicitLawBuf::from_vec(bytes).map_err(decode_err)?, stats: None })
    }

    fn full(&self, what: &str) -> PyResult<&ExplicitMpcLaw> {
        self.law.as_ref().ok_or_else(|| {
            UnsupportedError::new_err(format!(
                "{what} needs the full law; this one was loaded from the compact binary form, which holds \
                 only the evaluation data (load the .json file instead)"
            ))
        })
    }

    /// `(H_i, k_i)` of every region, from the binary view.
    fn halfspaces(&self) -> Vec<(Vec<f64>, Vec<f64>)> {
        let v = self.buf.view();
        (0..v.n_regions())
            .map(|i| {
                let rows = v.region_rows(i).unwrap_or(0..0);
                let mut h = Vec::with_capacity(3 * rows.len());
                let mut k = Vec::with_capacity(rows.len());
                for j in rows {
                    if let Some((a, b)) = v.row(j) {
                        h.extend_from_slice(&a);
                        k.push(b);
                    }
                }
                (h, k)
            })
            .collect()
    }
}

#[pymethods]
impl PyExplicitMpc {
    /// Builds the law (§10.2: geometric exploration with an exact QP oracle, then coverage
    /// repair) for the MPC problem at ``(v_r, w_r)`` over the box ``box_lo ≤ e ≤ box_hi``.
    /// Defaults are the spec's (66 regions). ``u_min`` / ``u_max`` default to the spec's box;
    /// ``limits=(v_min, v_max, omega_max)`` derives them from the physical limits at
    /// ``(v_r, w_r)`` instead (§9.1). The build runs with the GIL released; ``progress`` is a
    /// callable given ``{"regions", "queued", "visited"}`` after every stored region, or
    /// ``True`` to print to stderr. Ctrl-C (or an exception in the callback) stops the build
    /// and is raised. The remaining keywords are the builder's tolerances (``BuildSettings``).
    #[staticmethod]
    #[pyo3(signature = (
        *, v_r = 0.45, w_r = -0.3, T = 0.02, N = 10, Q = None, R = None, P = None, u_min = None,
        u_max = None, limits = None, box_lo = None, box_hi = None, discretization = "euler",
        progress = None, eps_step = None, r_min = None, tol_in = None, tol_red = None,
        facet_min_radius = None, perturbation = None, repair_step = None, coverage_samples = None,
        max_coverage_rounds = None, max_regions = None, seed = None
    ))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn build(
        py: Python<'_>,
        v_r: f64,
        w_r: f64,
        T: f64,
        N: i64,
        Q: Option<&Bound<'_, PyAny>>,
        R: Option<&Bound<'_, PyAny>>,
        P: Option<&Bound<'_, PyAny>>,
        u_min: Option<&Bound<'_, PyAny>>,
        u_max: Option<&Bound<'_, PyAny>>,
        limits: Option<&Bound<'_, PyAny>>,
        box_lo: Option<&Bound<'_, PyAny>>,
        box_hi: Option<&Bound<'_, PyAny>>,
        discretization: &str,
        progress: Option<&Bound<'_, PyAny>>,
        eps_step: Option<f64>,
        r_min: Option<f64>,
        tol_in: Option<f64>,
        tol_red: Option<f64>,
        facet_min_radius: Option<f64>,
        perturbation: Option<f64>,
        repair_step: Option<f64>,
        coverage_samples: Option<i64>,
        max_coverage_rounds: Option<i64>,
        max_regions: Option<i64>,
        seed: Option<u64>,
    ) -> PyResult<Self> {
        let d = ExplicitProblem::default();
        let w = &d.weights;
        let (mut lo, mut hi) = (w.u_min, w.u_max);
        if let Some(l) = limits {
            if u_min.is_some() || u_max.is_some() {
                return Err(ParameterError::new_err(
                    "`limits`: give either `limits` or `u_min`/`u_max`, not both",
                ));
            }
            let l = vector::<3>(l, "limits")?;
            (lo, hi) = InputLimits { v_min: l[0], v_max: l[1], w_max: l[2] }.aux_bounds(v_r, w_r);
        }
        let problem = ExplicitProblem {
            v_r,
            w_r,
            period: T,
            discretization: choice("discretization", discretization, &DISCRETIZATIONS)?,
            weights: MpcWeights {
                horizon: count("N", N, 1)?,
                q: vector_or(Q, "Q", w.q)?,
                r: vector_or(R, "R", w.r)?,
                p: vector_or(P, "P", w.p)?,
                u_min: vector_or(u_min, "u_min", lo)?,
                u_max: vector_or(u_max, "u_max", hi)?,
            },
            box_lo: vector_or(box_lo, "box_lo", d.box_lo)?,
            box_hi: vector_or(box_hi, "box_hi", d.box_hi)?,
        };
        let b = BuildSettings::default();
        let opt_count = |name: &str, v: Option<i64>, default: usize, min: i64| {
            v.map_or(Ok(default), |v| count(name, v, min))
        };
        let settings = BuildSettings {
            eps_step: eps_step.unwrap_or(b.eps_step),
            r_min: r_min.unwrap_or(b.r_min),
            tol_in: tol_in.unwrap_or(b.tol_in),
            tol_red: tol_red.unwrap_or(b.tol_red),
            facet_min_radius: facet_min_radius.unwrap_or(b.facet_min_radius),
            perturbation: perturbation.unwrap_or(b.perturbation),
            repair_step: repair_step.unwrap_or(b.repair_step),
            coverage_samples: opt_count("coverage_samples", coverage_samples, b.coverage_samples, 0)?,
            max_coverage_rounds: opt_count(
                "max_coverage_rounds",
                max_coverage_rounds,
                b.max_coverage_rounds,
                0,
            )?,
            max_regions: opt_count("max_regions", max_regions, b.max_regions, 1)?,
            seed: seed.unwrap_or(b.seed),
        };
        // Validate up front, so bad input fails before a thread is started.
        problem.validate().map_err(build_err)?;
        settings.validate().map_err(build_err)?;
        let out = build_with_progress(py, &problem, &settings, progress)?;
        Self::from_law(out.law, Some(out.stats))
    }

    /// Loads a law: ``.json`` (the full law, hash checked), ``.bin`` (the compact binary form,
    /// checksum checked); another extension is recognised by its content.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let bytes = detached(py, || std::fs::read(&path))?.map_err(PyErr::from)?;
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let binary = match ext.as_deref() {
            Some("bin") => true,
            Some("json") => false,
            _ => bytes.starts_with(&nonholo::explicit::format::MAGIC),
        };
        if binary {
            return Self::from_binary(bytes);
        }
        let text = String::from_utf8(bytes)
            .map_err(|_| ParameterError::new_err(format!("{}: not UTF-8 JSON", path.display())))?;
        let law = detached(py, || ExplicitMpcLaw::from_json(&text))?.map_err(io_err)?;
        Self::from_law(law, None)
    }

    /// A law from the compact binary form (``to_bytes()``), validated.
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<Self> {
        Self::from_binary(data.to_vec())
    }

    /// A law from its JSON text, validated (hash included).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Self::from_law(ExplicitMpcLaw::from_json(text).map_err(io_err)?, None)
    }

    /// Saves the law: ``.json`` (the full law, §10.5) or ``.bin`` (the compact binary form the
    /// no_std core reads). Returns the path.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<PathBuf> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let data: Vec<u8> = match ext.as_deref() {
            Some("bin") => self.buf.view().as_bytes().to_vec(),
            Some("json") => self.full("saving JSON")?.to_json().map_err(io_err)?.into_bytes(),
            _ => {
                return Err(ParameterError::new_err(format!(
                    "`path`: extension must be .json or .bin, got {:?}",
                    path.display().to_string()
                )))
            }
        };
        detached(py, || std::fs::write(&path, data))?.map_err(PyErr::from)?;
        Ok(path)
    }

    /// The compact binary form (``nonholo::explicit::format``; loadable by ``from_bytes`` and by
    /// the no_std ``ExplicitLaw::from_bytes``).
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, self.buf.view().as_bytes())
    }

    /// The full law as JSON text (§10.5).
    fn to_json(&self) -> PyResult<String> {
        self.full("to_json")?.to_json().map_err(io_err)
    }

    /// Evaluates the law at ``e`` ``(3,)`` or ``(N, 3)``: returns ``(u, region)`` with
    /// ``u = u*_0`` ``(2,)``/``(N, 2)`` and the region index (int / int64 ``(N,)``). Outside
    /// the box ``region = -1``, in no region ``-2``; there ``u`` is 0 (the feed-forward) or,
    /// with ``fallback`` (a ``LinearMpc`` for the same problem), its QP answer ``u*_0``. Never
    /// NaN; ``e`` is never clipped into the box.
    #[pyo3(signature = (e, fallback = None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        e: &Bound<'py, PyAny>,
        fallback: Option<&Bound<'py, PyLinearMpc>>,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyAny>)> {
        let xs = rows::<3>(e, "e")?;
        let view = self.buf.view();
        let evaluate_all = || {
            let mut u = Vec::with_capacity(2 * xs.len());
            let mut region = Vec::with_capacity(xs.len());
            for x in &xs.rows {
                match view.evaluate(&[x[0], x[1], x[2]]) {
                    Ok(ev) => {
                        u.extend_from_slice(&ev.u);
                        region.push(ev.region as i64);
                    }
                    Err(f) => {
                        u.extend_from_slice(&[0.0, 0.0]);
                        region.push(match f {
                            Fallback::NotCovered => NOT_COVERED,
                            _ => OUTSIDE_BOX,
                        });
                    }
                }
            }
            (u, region)
        };
        let (mut u, region) = if xs.len() >= 256 { detached(py, evaluate_all)? } else { evaluate_all() };
        if let Some(fb) = fallback {
            if region.iter().any(|&r| r < 0) {
                let mut mpc = fb.try_borrow_mut()?;
                self.check_fallback(&mpc)?;
                for (i, _) in region.iter().enumerate().filter(|(_, &r)| r < 0) {
                    let sol = mpc.primary.solve(&xs.rows[i]);
                    if sol.is_usable() {
                        u[2 * i..2 * i + 2].copy_from_slice(&sol.first());
                    }
                }
            }
        }
        let u = rows_out(py, u, xs.len(), &[2], xs.batched)?;
        let r = if xs.batched {
            let n = region.len();
            array(py, region, &[n])?.into_any()
        } else {
            region.first().copied().unwrap_or(OUTSIDE_BOX).into_pyobject(py)?.into_any()
        };
        Ok((u, r))
    }

    /// Number of regions.
    #[getter]
    fn n_regions(&self) -> usize {
        self.buf.view().n_regions()
    }

    /// SHA-256 of the problem data (hex), as stored by the builder.
    #[getter]
    fn problem_hash(&self) -> String {
        self.buf.view().problem_hash().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// ``(v_r, w_r)`` of the operating point.
    #[getter]
    fn operating_point(&self) -> (f64, f64) {
        use nonholo::explicit::OperatingPoint;
        self.buf.view().operating_point()
    }

    /// Sampling period ``T`` [s].
    #[getter]
    #[allow(non_snake_case)]
    fn T(&self) -> f64 {
        self.buf.view().period()
    }

    /// Horizon ``N``.
    #[getter]
    #[allow(non_snake_case)]
    fn N(&self) -> u32 {
        self.buf.view().horizon()
    }

    /// ``"euler"`` or ``"zoh"``.
    #[getter]
    fn discretization(&self) -> &'static str {
        if self.buf.view().is_zoh() {
            "zoh"
        } else {
            "euler"
        }
    }

    /// Lower corner of the parameter box ``(3,)``.
    #[getter]
    fn box_lo<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, self.buf.view().parameter_box().0.to_vec(), &[3])
    }

    /// Upper corner of the parameter box ``(3,)``.
    #[getter]
    fn box_hi<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, self.buf.view().parameter_box().1.to_vec(), &[3])
    }

    /// The full law is held (built or loaded from JSON), not only the evaluation data.
    #[getter]
    fn has_full_law(&self) -> bool {
        self.law.is_some()
    }

    /// The regions as arrays: ``H`` (list of ``(m_i, 3)`` unit rows), ``k`` (list of
    /// ``(m_i,)``), ``F`` ``(n_r, 2, 3)``, ``g`` ``(n_r, 2)``, ``neighbors`` (list of lists);
    /// with the full law also ``cheb_center`` ``(n_r, 3)``, ``cheb_radius`` ``(n_r,)``,
    /// ``active`` (list of sorted row lists, §9.2 numbering), ``K_full`` ``(n_r, 2N, 3)`` and
    /// ``k_full`` ``(n_r, 2N)`` (the whole optimal sequence ``U* = K e + k``), else ``None``.
    #[getter]
    fn regions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let v = self.buf.view();
        let nr = v.n_regions();
        let out = PyDict::new(py);
        let mut hs = Vec::with_capacity(nr);
        let mut ks = Vec::with_capacity(nr);
        for (h, k) in self.halfspaces() {
            let m = k.len();
            hs.push(array(py, h, &[m, 3])?);
            ks.push(array(py, k, &[m])?);
        }
        let (mut f, mut g): (Vec<f64>, Vec<f64>) = (Vec::with_capacity(6 * nr), Vec::with_capacity(2 * nr));
        for i in 0..nr {
            let (fi, gi) = v.region_law(i).unwrap_or(([[0.0; 3]; 2], [0.0; 2]));
            f.extend(fi.iter().flatten());
            g.extend_from_slice(&gi);
        }
        let nbrs: Vec<Vec<usize>> =
            (0..nr).map(|i| (0..v.n_neighbours(i)).map(|k| v.neighbour(i, k)).collect()).collect();
        out.set_item("H", hs)?;
        out.set_item("k", ks)?;
        out.set_item("F", array(py, f, &[nr, 2, 3])?)?;
        out.set_item("g", array(py, g, &[nr, 2])?)?;
        out.set_item("neighbors", nbrs)?;
        match &self.law {
            Some(law) => {
                let c: Vec<f64> = law.regions.iter().flat_map(|r| r.cheb_center).collect();
                let rad: Vec<f64> = law.regions.iter().map(|r| r.cheb_radius).collect();
                let active: Vec<Vec<usize>> = law.regions.iter().map(|r| r.active.clone()).collect();
                let n = 2 * law.meta.horizon;
                let kf: Vec<f64> =
                    law.regions.iter().flat_map(|r| r.gain_full.iter().flatten().copied()).collect();
                let kk: Vec<f64> = law.regions.iter().flat_map(|r| r.offset_full.iter().copied()).collect();
                out.set_item("cheb_center", array(py, c, &[nr, 3])?)?;
                out.set_item("cheb_radius", array(py, rad, &[nr])?)?;
                out.set_item("active", active)?;
                out.set_item("K_full", array(py, kf, &[nr, n, 3])?)?;
                out.set_item("k_full", array(py, kk, &[nr, n])?)?;
            }
            None => {
                for key in ["cheb_center", "cheb_radius", "active", "K_full", "k_full"] {
                    out.set_item(key, py.None())?;
                }
            }
        }
        Ok(out)
    }

    /// The problem data of the full law (``Q``, ``R``, ``P``, ``u_min``, ``u_max``, ``A``,
    /// ``B``, ``box_lo``, ``box_hi``, ...), or ``None`` for a law loaded from binary.
    #[getter]
    fn problem<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(law) = &self.law else { return Ok(None) };
        let m = &law.meta;
        let d = PyDict::new(py);
        d.set_item("v_r", m.v_r)?;
        d.set_item("w_r", m.w_r)?;
        d.set_item("T", m.period)?;
        d.set_item("N", m.horizon)?;
        d.set_item("discretization", m.disc.clone())?;
        d.set_item("Q", m.q.to_vec())?;
        d.set_item("R", m.r.to_vec())?;
        d.set_item("P", m.p.to_vec())?;
        d.set_item("u_min", m.u_lb.to_vec())?;
        d.set_item("u_max", m.u_ub.to_vec())?;
        d.set_item("A", array(py, m.a.iter().flatten().copied().collect(), &[3, 3])?)?;
        d.set_item("B", array(py, m.b.iter().flatten().copied().collect(), &[3, 2])?)?;
        d.set_item("box_lo", m.box_lo.to_vec())?;
        d.set_item("box_hi", m.box_hi.to_vec())?;
        Ok(Some(d))
    }

    /// Statistics of the build that made this law (``None`` for a loaded one): ``visited``,
    /// ``oracle_calls``, ``lps``, ``degenerate``, ``regions_before_repair``, ``repair_rounds``,
    /// ``repair_points``, ``uncovered_after_repair``, ``elapsed_s``.
    #[getter]
    fn build_stats<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(s) = &self.stats else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("visited", s.visited)?;
        d.set_item("oracle_calls", s.oracle_calls)?;
        d.set_item("lps", s.lps)?;
        d.set_item("degenerate", s.degenerate)?;
        d.set_item("regions_before_repair", s.regions_before_repair)?;
        d.set_item("repair_rounds", s.repair_rounds)?;
        d.set_item("repair_points", s.repair_points)?;
        d.set_item("uncovered_after_repair", s.uncovered_after_repair)?;
        d.set_item("elapsed_s", s.elapsed_s)?;
        Ok(Some(d))
    }

    /// Plots the 2-D slice ``e[fixed_axis] = fixed_value`` of the partition to ``path`` (PNG)
    /// with ``nonholo.plotting.plot_partition_slice`` (needs matplotlib); other keywords are
    /// passed on. Returns the path.
    #[pyo3(signature = (path, fixed_axis = 2, fixed_value = 0.0, **kwargs))]
    fn plot_slice<'py>(
        &self,
        py: Python<'py>,
        path: &Bound<'py, PyAny>,
        fixed_axis: i64,
        fixed_value: f64,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if !(0..3).contains(&fixed_axis) {
            return Err(ParameterError::new_err(format!("`fixed_axis` must be 0, 1 or 2, got {fixed_axis}")));
        }
        let fixed_value = finite("fixed_value", fixed_value)?;
        let regions = self.regions(py)?;
        let (lo, hi) = self.buf.view().parameter_box();
        let plot = py.import("nonholo.plotting")?.getattr("plot_partition_slice")?;
        plot.call(
            (
                regions.get_item("H")?,
                regions.get_item("k")?,
                lo.to_vec(),
                hi.to_vec(),
                fixed_axis,
                fixed_value,
                path,
            ),
            kwargs,
        )
    }

    fn __repr__(&self) -> String {
        let v = self.buf.view();
        let (v_r, w_r) = nonholo::explicit::OperatingPoint::operating_point(&v);
        format!(
            "ExplicitMpc(n_regions={}, v_r={}, w_r={}, T={}, N={}, full_law={})",
            v.n_regions(),
            fr(v_r),
            fr(w_r),
            fr(v.period()),
            v.horizon(),
            if self.law.is_some() { "True" } else { "False" }
        )
    }
}

impl PyExplicitMpc {
    /// The fallback controller must solve this law's QP: same horizon and period, and (with the
    /// full law) the same weights and bounds.
    fn check_fallback(&self, mpc: &PyLinearMpc) -> PyResult<()> {
        let v = self.buf.view();
        let s = mpc.settings();
        let mut same = s.weights.horizon == v.horizon() as usize && s.period == v.period();
        if let Some(law) = &self.law {
            let m = &law.meta;
            let w = &s.weights;
            same &= w.q == m.q && w.r == m.r && w.p == m.p && w.u_min == m.u_lb && w.u_max == m.u_ub;
        }
        if same {
            Ok(())
        } else {
            Err(ParameterError::new_err(
                "`fallback`: this LinearMpc solves another problem than the law (horizon, period, weights or bounds differ)",
            ))
        }
    }
}

pub(crate) fn register_mpc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyLinearMpc>()?;
    m.add_class::<PyMpcSolution>()?;
    m.add_class::<PySolveInfo>()?;
    m.add_class::<PyExplicitMpc>()?;
    Ok(())
}
