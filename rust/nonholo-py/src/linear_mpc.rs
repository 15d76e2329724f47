//! Online linear MPC from Python: `LinearMpc` (clarabel + exact polish, spec `mpc-apf.md`
//! §8–§9, §11.2–§11.3), a thin builder of its [`MpcSettings`] spec, and its answers
//! (`MpcSolution`, `SolveInfo`).
//!
//! Thin: every number comes from `nonholo_mpc::online::LinearMpc`; this module converts and
//! maps errors.

use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use nonholo::math::Vector3;
use nonholo_mpc::online::{LinearMpc, MpcSettings, QpSolution};
use nonholo_mpc::qp::{Formulation, QpStatus};
use nonholo_sim::system::ControllerSpec;

use crate::convert::{array, detached, finite, fmt_shape, positive, rows};
use crate::errors::{CoreResultExt, ParameterError, ShapeError, SolverError};
use crate::evaluate::{command_out, control_rows};
use crate::models::fr;
use crate::references::extract_reference;
use crate::spec::{from_checked_kwargs, spec_class, ArrayField, Dim, PySpec};

/// One `(n,)` vector argument (dtype, shape, finiteness and the world bound checked by
/// [`rows`]).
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

/// The name of a QP status.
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

    /// clarabel iterations (0 when the hot start or the active-set step answered).
    #[getter]
    fn iterations(&self) -> u32 {
        self.inner.iterations
    }

    /// The path that answered: ``"hot_start"`` (the previous active set, verified),
    /// ``"active_set"`` (the exact dual active-set step), ``"clarabel"`` or ``"none"``.
    #[getter]
    fn method(&self) -> &'static str {
        self.inner.method.name()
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

    /// The path that answered (see ``MpcSolution.method``).
    #[getter]
    fn method(&self) -> &'static str {
        self.inner.method.name()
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
/// ``v = v_r cos e_3 − u*_1``, ``ω = ω_r − u*_2`` (§11.2) clipped to ``limits``. Settings
/// (keywords; defaults the spec's problem, Rust ``MpcSettings::default()``): ``horizon`` (10),
/// ``period`` (0.02 s), ``q`` ((1, 1, 0.5)), ``r`` ((1, 1)), ``p`` ((20, 100, 15)), ``u_min`` /
/// ``u_max`` (the box, ((-0.15, -1.5), (0.45, 0.9))), ``du_max`` (None), ``formulation``
/// (``"condensed"`` / ``"sparse"``), ``linearization`` (``"at_time"``, ``"fixed"``,
/// ``"along_horizon"``), ``discretization`` (``"euler"`` / ``"zoh"``), ``nominal``
/// ((0.45, -0.3)), ``input_bounds`` (``"fixed"`` / ``"from_limits"``), ``limits``
/// (``{"v_min": 0, "v_max": 0.6, "omega_max": 1.2}``), ``polish``, ``hot_start``, ``active_set`` (the exact dual active-set step between the hot start and clarabel, default True), ``max_iter``
/// (100), ``tol`` (1e-8), ``time_limit`` (inf); the same names as in scenario files.
///
/// ``solve(e)`` answers the QP for one error; ``control(x, t, reference)`` is one closed-loop
/// step per row of ``x`` (each row has its own memory, sized by the first call like
/// ``PidHeading``); ``qp_matrices(e)`` exports the exact standard-form QP clarabel receives.
#[pyclass(module = "nonholo._native", name = "LinearMpc", skip_from_py_object)]
pub struct PyLinearMpc {
    spec: ControllerSpec,
    /// The controller of `solve`, `qp_matrices` and of row 0 of `control`.
    pub(crate) primary: LinearMpc,
    /// Controllers of rows 1.. of `control` (sized by the first batched call).
    others: Vec<LinearMpc>,
    /// Number of rows `control` is sized for (0: not yet).
    n_rows: usize,
}

impl PyLinearMpc {
    /// The settings.
    pub(crate) fn settings(&self) -> &MpcSettings {
        match &self.spec {
            ControllerSpec::LinearMpc(s) => s,
            _ => unreachable!("a LinearMpc holds a linear_mpc spec"),
        }
    }
}

impl PySpec for PyLinearMpc {
    type Spec = ControllerSpec;
    const CLASS: &'static str = "LinearMpc";
    const TAG: Option<(&'static str, &'static str)> = Some(("kind", "linear_mpc"));
    const ARRAYS: &'static [ArrayField] = &[
        ("q", &[Dim::Fixed(3)]),
        ("r", &[Dim::Fixed(2)]),
        ("p", &[Dim::Fixed(3)]),
        ("u_min", &[Dim::Fixed(2)]),
        ("u_max", &[Dim::Fixed(2)]),
        ("du_max", &[Dim::Fixed(2)]),
        ("nominal", &[Dim::Fixed(2)]),
    ];
    const OPTIONAL: &'static [&'static str] = &["du_max"];
    fn spec(&self) -> &ControllerSpec {
        &self.spec
    }
    fn from_spec(_py: Python<'_>, spec: ControllerSpec) -> PyResult<Self> {
        let ControllerSpec::LinearMpc(settings) = &spec else {
            return Err(ParameterError::new_err("LinearMpc: expected kind = \"linear_mpc\""));
        };
        if settings.weights.horizon > MAX_HORIZON {
            return Err(ParameterError::new_err(format!(
                "LinearMpc: horizon: at most {MAX_HORIZON}, got {}",
                settings.weights.horizon
            )));
        }
        settings.validate().map_err(|e| ParameterError::new_err(format!("LinearMpc: {e}")))?;
        let primary = LinearMpc::new(settings.clone()).py()?;
        Ok(Self { spec, primary, others: Vec::new(), n_rows: 0 })
    }
}

/// `limits` given as a sequence `(v_min, v_max, omega_max)` (the order the unicycle's limits
/// are written in) becomes its table `{v_min, v_max, omega_max}`, in place.
///
/// # Errors
/// `ShapeError` for a sequence that is not 3 numbers.
pub(crate) fn limits_as_table(kw: &Bound<'_, PyDict>) -> PyResult<()> {
    let Some(l) = kw.get_item("limits")? else { return Ok(()) };
    if l.is_none() || l.cast::<PyDict>().is_ok() {
        return Ok(());
    }
    let arr = crate::convert::f64_array(&l, "limits", "(3,) (v_min, v_max, omega_max)")?;
    let v: Vec<f64> = numpy::PyArrayMethods::to_owned_array(&arr).iter().copied().collect();
    if v.len() != 3 || numpy::PyUntypedArrayMethods::ndim(&arr) != 1 {
        return Err(ShapeError::new_err(format!(
            "`limits`: expected (v_min, v_max, omega_max) or a dict, got shape {}",
            fmt_shape(numpy::PyUntypedArrayMethods::shape(&arr))
        )));
    }
    let d = PyDict::new(kw.py());
    d.set_item("v_min", v[0])?;
    d.set_item("v_max", v[1])?;
    d.set_item("omega_max", v[2])?;
    kw.set_item("limits", d)
}

/// The largest horizon the bindings accept (a larger one would allocate without bound).
pub(crate) use nonholo_mpc::condensed::MAX_HORIZON;

spec_class!(PyLinearMpc, {
    #[new]
    #[pyo3(signature = (**settings))]
    fn new(py: Python<'_>, settings: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let kw = PyDict::new(py);
        if let Some(s) = settings {
            kw.update(s.as_mapping())?;
        }
        limits_as_table(&kw)?;
        Self::from_spec(py, from_checked_kwargs(Some(&kw), Self::ARRAYS, Self::TAG, Self::CLASS)?)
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
    /// ``reset()``. ``dt`` is not read: call every ``period`` seconds (the model's).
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
        let dt = positive("dt", dt.unwrap_or(self.settings().period))?;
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
            self.others.push(LinearMpc::new(self.settings().clone()).py()?);
        }
        self.n_rows = n;
        let (primary, others) = (&mut self.primary, &mut self.others);
        let (u, s) = detached(py, || -> nonholo::error::Result<(Vec<f64>, Vec<u8>)> {
            let (mut u, mut s) = control_rows(std::slice::from_mut(primary), &xs.rows[..1], t, &r, dt, None)?;
            if n > 1 {
                let (u2, s2) = control_rows(&mut others[..n - 1], &xs.rows[1..], t, &r, dt, None)?;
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
        let f = match formulation {
            None => self.settings().formulation,
            Some("condensed") => Formulation::Condensed,
            Some("sparse") => Formulation::Sparse,
            Some(other) => {
                return Err(ParameterError::new_err(format!(
                    "`formulation` must be one of \"condensed\", \"sparse\", got {other:?}"
                )))
            }
        };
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
        out.set_item("formulation", if f == Formulation::Sparse { "sparse" } else { "condensed" })?;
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

    /// Uses one model built at ``(v_r, omega_r)`` for every stage (``control`` overrides it
    /// unless ``linearization="fixed"``). Applies to ``solve`` / ``qp_matrices`` and row 0.
    fn set_model(&mut self, v_r: f64, omega_r: f64) -> PyResult<()> {
        self.primary.set_model(v_r, omega_r).py()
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
});

pub(crate) fn register_linear_mpc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyLinearMpc>()?;
    m.add_class::<PyMpcSolution>()?;
    m.add_class::<PySolveInfo>()?;
    Ok(())
}
