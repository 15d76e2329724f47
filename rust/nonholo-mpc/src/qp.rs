//! The MPC problem of spec `mpc-apf.md` §9.1 as a standard-form QP, in two formulations, and its
//! clarabel 0.11 solver, built once and updated in place every step.
//!
//! Standard form (clarabel's): `min ½ zᵀ P z + qᵀ z` s.t. `A z + s = b`, `s ∈ {0}^{m_eq} × ℝ₊^{m_in}`,
//! i.e. `A_eq z = b_eq`, `A_in z ≤ b_in`, with `P` stored as its upper triangle.
//!
//! - [`Formulation::Condensed`] (§9.2): `z = U` (`2N`), `P = H`, `q = Fᵀ x`, `A = G`, `b = w`.
//! - [`Formulation::Sparse`]: `z = (U, e_1, …, e_N)` (`5N`), `P = blkdiag(2R̄, 2Q̄)` (`Q̄` ends with
//!   `P`), `q = 0`; equalities `e_1 − B_0 u_0 = A_0 x`, `e_{k+1} − A_k e_k − B_k u_k = 0`; then the
//!   rows `G` on the `U` part. The constant `xᵀ Q x` of `e_0` is not in the objective.
//!
//! Updates keep the sparsity pattern: every entry of `A_k`, `B_k` and of the dense `H` is a
//! structural nonzero, even where its value is 0 (zero-dropping, presolve and chordal
//! decomposition are off, as clarabel's `update_*` require).

use crate::condensed::{MpcWeights, NU, NX};
use crate::linalg::{DMatrix, SMatrix};
use crate::polish::Row;
use crate::prediction::{Prediction, StageModel};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nonholo::error::{Error, Result};

/// How the QP is posed to the solver.
///
/// Measured (`benches/benches/mpc.rs`, clarabel 0.11, one step incl. polish): condensed is faster
/// up to `N ≈ 15` (≈ 1.3× at the spec's `N = 10`), sparse beyond (1.7–2.3× at `N = 30`); see
/// [`Formulation::fastest_for`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Formulation {
    /// Inputs only (`2N` variables, dense `H`, §9.2). The default (faster at the spec's `N = 10`).
    #[default]
    Condensed,
    /// Inputs and predicted errors (`5N` variables), dynamics as equalities; sparse `P`, `A`.
    Sparse,
}

impl Formulation {
    /// The measured faster formulation for horizon `horizon`: condensed for `N ≤ 16`, sparse
    /// above (the dense `H` makes clarabel's KKT factorisation grow as `N³`, the sparse one as `N`).
    pub fn fastest_for(horizon: usize) -> Self {
        if horizon <= 16 {
            Self::Condensed
        } else {
            Self::Sparse
        }
    }
}

/// A sparse matrix in compressed-sparse-column form (the layout clarabel, OSQP and
/// `scipy.sparse.csc_matrix` share).
#[derive(Debug, Clone, PartialEq)]
pub struct Csc {
    /// Rows.
    pub nrows: usize,
    /// Columns.
    pub ncols: usize,
    /// Column pointers (`ncols + 1`).
    pub colptr: Vec<usize>,
    /// Row index of each stored entry (ascending within a column).
    pub rowval: Vec<usize>,
    /// Value of each stored entry (explicit zeros are kept: they are update slots).
    pub nzval: Vec<f64>,
}

impl Csc {
    /// Builds from `(row, col, value)` triplets with distinct positions; also returns, for each
    /// triplet, the index of its entry in `nzval`.
    pub(crate) fn from_triplets(nrows: usize, ncols: usize, t: &[(usize, usize, f64)]) -> (Self, Vec<usize>) {
        let mut order: Vec<usize> = (0..t.len()).collect();
        order.sort_by_key(|&k| (t[k].1, t[k].0));
        let mut colptr = vec![0; ncols + 1];
        let mut rowval = Vec::with_capacity(t.len());
        let mut nzval = Vec::with_capacity(t.len());
        let mut slot = vec![0; t.len()];
        for (nz, &k) in order.iter().enumerate() {
            let (r, c, v) = t[k];
            debug_assert!(r < nrows && c < ncols);
            colptr[c + 1] += 1;
            rowval.push(r);
            nzval.push(v);
            slot[k] = nz;
        }
        for c in 0..ncols {
            colptr[c + 1] += colptr[c];
        }
        (Self { nrows, ncols, colptr, rowval, nzval }, slot)
    }

    /// The dense matrix (for tests and small exports); `None` when the arrays are inconsistent.
    pub fn to_dense(&self) -> Option<DMatrix<f64>> {
        let nnz = self.rowval.len();
        if self.colptr.len() != self.ncols + 1 || self.nzval.len() != nnz || self.colptr[self.ncols] != nnz {
            return None;
        }
        let mut m = DMatrix::zeros(self.nrows, self.ncols);
        for c in 0..self.ncols {
            let (lo, hi) = (self.colptr[c], self.colptr[c + 1]);
            if lo > hi || hi > nnz {
                return None;
            }
            for k in lo..hi {
                *m.get_mut((self.rowval[k], c))? = self.nzval[k];
            }
        }
        Some(m)
    }

    pub(crate) fn to_clarabel(&self) -> CscMatrix<f64> {
        CscMatrix::new(self.nrows, self.ncols, self.colptr.clone(), self.rowval.clone(), self.nzval.clone())
    }
}

/// The MPC QP in clarabel's standard form (module docs), exactly as handed to the solver: a
/// benchmark against another solver (OSQP, DAQP) builds its problem from these arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct StandardQp {
    /// Which formulation these matrices are.
    pub formulation: Formulation,
    /// `P` (upper triangle), `n × n`.
    pub p: Csc,
    /// `q` (`n`).
    pub q: Vec<f64>,
    /// `A` (`(m_eq + m_in) × n`): equality rows first.
    pub a: Csc,
    /// `b` (`m_eq + m_in`).
    pub b: Vec<f64>,
    /// Number of equality rows `m_eq` (0 for the condensed form).
    pub n_eq: usize,
    /// Number of inequality rows `m_in`.
    pub n_ineq: usize,
    /// Constant to add to the objective to get the MPC cost `J` (`½ xᵀ Y x` condensed,
    /// `xᵀ Q x` sparse).
    pub cost_offset: f64,
}

impl StandardQp {
    /// Number of decision variables.
    pub fn n(&self) -> usize {
        self.p.ncols
    }
}

/// Builds the standard-form QP at error `x` (module docs). `pred` must hold the condensed data
/// of `models` (used by the condensed form only).
pub(crate) fn standard_qp(
    formulation: Formulation,
    models: &[StageModel],
    weights: &MpcWeights,
    pred: &Prediction,
    rows: &[Row],
    w: &[f64],
    x: &SMatrix<f64, NX, 1>,
) -> (StandardQp, Slots) {
    let horizon = models.len();
    let nu = NU * horizon;
    let m_in = rows.len();
    match formulation {
        Formulation::Condensed => {
            let mut tp = Vec::with_capacity(nu * (nu + 1) / 2);
            for j in 0..nu {
                for i in 0..=j {
                    tp.push((i, j, pred.h[(i, j)]));
                }
            }
            let (p, p_slots) = Csc::from_triplets(nu, nu, &tp);
            let mut ta = Vec::new();
            for (r, row) in rows.iter().enumerate() {
                ta.extend(row.entries().map(|(j, v)| (r, j, v)));
            }
            let (a, _) = Csc::from_triplets(m_in, nu, &ta);
            let mut q = vec![0.0; nu];
            pred.gradient(x, &mut q);
            let cost_offset = 0.5 * (x.transpose() * pred.y * x)[(0, 0)];
            let qp = StandardQp { formulation, p, q, a, b: w.to_vec(), n_eq: 0, n_ineq: m_in, cost_offset };
            (qp, Slots { p: p_slots, a_model: Vec::new(), b_model: Vec::new() })
        }
        Formulation::Sparse => {
            let n = nu + NX * horizon;
            let m_eq = NX * horizon;
            let e_col = |k: usize| nu + NX * k; // column of e_{k+1}
            let mut tp = Vec::with_capacity(n);
            for k in 0..horizon {
                for i in 0..NU {
                    tp.push((NU * k + i, NU * k + i, 2.0 * weights.r[i]));
                }
                let d = if k + 1 == horizon { &weights.p } else { &weights.q };
                for (i, di) in d.iter().enumerate() {
                    tp.push((e_col(k) + i, e_col(k) + i, 2.0 * di));
                }
            }
            let (p, _) = Csc::from_triplets(n, n, &tp);
            let mut ta = Vec::new();
            // Triplet indices of −A_k (k ≥ 1) and −B_k, to map them to nzval slots.
            let mut a_t = vec![usize::MAX; horizon * NX * NX];
            let mut b_t = vec![0; horizon * NX * NU];
            for (k, m) in models.iter().enumerate() {
                for i in 0..NX {
                    let row = NX * k + i;
                    ta.push((row, e_col(k) + i, 1.0));
                    if k > 0 {
                        for j in 0..NX {
                            a_t[(k * NX + i) * NX + j] = ta.len();
                            ta.push((row, e_col(k - 1) + j, -m.a[(i, j)]));
                        }
                    }
                    for j in 0..NU {
                        b_t[(k * NX + i) * NU + j] = ta.len();
                        ta.push((row, NU * k + j, -m.b[(i, j)]));
                    }
                }
            }
            for (r, row) in rows.iter().enumerate() {
                ta.extend(row.entries().map(|(j, v)| (m_eq + r, j, v)));
            }
            let (a, slots) = Csc::from_triplets(m_eq + m_in, n, &ta);
            let a_model = a_t.iter().map(|&t| if t == usize::MAX { usize::MAX } else { slots[t] }).collect();
            let b_model = b_t.iter().map(|&t| slots[t]).collect();
            let mut b = vec![0.0; m_eq + m_in];
            let ax = models[0].a * x;
            b[..NX].copy_from_slice(ax.as_slice());
            b[m_eq..].copy_from_slice(w);
            let cost_offset = (0..NX).map(|i| weights.q[i] * x[i] * x[i]).sum();
            let qp =
                StandardQp { formulation, p, q: vec![0.0; n], a, b, n_eq: m_eq, n_ineq: m_in, cost_offset };
            (qp, Slots { p: Vec::new(), a_model, b_model })
        }
    }
}

/// Where the model-dependent values live in `nzval` (`usize::MAX`: no slot).
#[derive(Debug, Clone)]
pub(crate) struct Slots {
    /// Condensed: slot of `H[i, j]` (`i ≤ j`), in column-major upper order.
    p: Vec<usize>,
    /// Sparse: slot of `−A_k[i, j]` at `(k·3 + i)·3 + j` (none for `k = 0`).
    a_model: Vec<usize>,
    /// Sparse: slot of `−B_k[i, j]` at `(k·3 + i)·2 + j`.
    b_model: Vec<usize>,
}

/// Solver settings handed to clarabel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SolverOptions {
    pub max_iter: u32,
    pub tol: f64,
    pub time_limit: f64,
}

/// What one clarabel solve returned, mapped to the crate's vocabulary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QpStatus {
    /// Not solved yet.
    #[default]
    Unsolved,
    /// Converged to the requested tolerance.
    Solved,
    /// Converged to clarabel's reduced tolerance.
    AlmostSolved,
    /// Iteration or time limit; the last iterate is returned.
    MaxIterations,
    /// Primal (or dual) infeasible: no input sequence satisfies the constraints.
    Infeasible,
    /// Numerical failure, insufficient progress, or a failed data update.
    Failed,
    /// The data (error, reference) contained NaN or infinity; nothing was solved.
    NonFiniteData,
}

impl QpStatus {
    pub(crate) fn from_clarabel(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Solved => Self::Solved,
            SolverStatus::AlmostSolved => Self::AlmostSolved,
            SolverStatus::MaxIterations | SolverStatus::MaxTime => Self::MaxIterations,
            SolverStatus::PrimalInfeasible
            | SolverStatus::DualInfeasible
            | SolverStatus::AlmostPrimalInfeasible
            | SolverStatus::AlmostDualInfeasible => Self::Infeasible,
            SolverStatus::Unsolved => Self::Unsolved,
            _ => Self::Failed,
        }
    }

    /// True when the solver's iterate is a (possibly inexact) minimiser: `Solved`,
    /// `AlmostSolved` or `MaxIterations`.
    pub fn has_iterate(self) -> bool {
        matches!(self, Self::Solved | Self::AlmostSolved | Self::MaxIterations)
    }
}

/// The clarabel solver of one formulation with its in-place update buffers.
pub(crate) struct ClarabelQp {
    formulation: Formulation,
    horizon: usize,
    solver: DefaultSolver<f64>,
    slots: Slots,
    p_nz: Vec<f64>,
    a_nz: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    n_eq: usize,
    /// A data update was refused (never expected with the settings used); the next solve fails.
    update_failed: bool,
}

impl SolverOptions {
    /// clarabel's settings for a QP built once and updated in place: quiet, presolve and
    /// zero-dropping off (what `update_*` need), these limits and tolerances.
    pub(crate) fn clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettings {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            max_iter: self.max_iter,
            time_limit: self.time_limit,
            tol_gap_abs: self.tol,
            tol_gap_rel: self.tol,
            tol_feas: self.tol,
            ..DefaultSettings::default()
        }
    }
}

impl ClarabelQp {
    pub(crate) fn new(qp: &StandardQp, slots: Slots, horizon: usize, opts: SolverOptions) -> Result<Self> {
        let settings = opts.clarabel();
        let cones = if qp.n_eq > 0 {
            vec![SupportedConeT::ZeroConeT(qp.n_eq), SupportedConeT::NonnegativeConeT(qp.n_ineq)]
        } else {
            vec![SupportedConeT::NonnegativeConeT(qp.n_ineq)]
        };
        let solver =
            DefaultSolver::new(&qp.p.to_clarabel(), &qp.q, &qp.a.to_clarabel(), &qp.b, &cones, settings)
                .map_err(|_| Error::InvalidParameter {
                    field: "settings",
                    reason: "clarabel refused the QP",
                })?;
        if !solver.is_data_update_allowed() {
            return Err(Error::Unsupported { what: "clarabel data updates with these settings" });
        }
        Ok(Self {
            formulation: qp.formulation,
            horizon,
            solver,
            slots,
            p_nz: qp.p.nzval.clone(),
            a_nz: qp.a.nzval.clone(),
            q: qp.q.clone(),
            b: qp.b.clone(),
            n_eq: qp.n_eq,
            update_failed: false,
        })
    }

    /// New models (`pred` holds their condensed data when the formulation is condensed).
    pub(crate) fn set_models(&mut self, models: &[StageModel], pred: &Prediction) {
        match self.formulation {
            Formulation::Condensed => {
                let nu = NU * self.horizon;
                let mut t = 0;
                for j in 0..nu {
                    for i in 0..=j {
                        self.p_nz[self.slots.p[t]] = pred.h[(i, j)];
                        t += 1;
                    }
                }
                let ok = self.solver.update_P(&self.p_nz).is_ok();
                self.update_failed |= !ok;
            }
            Formulation::Sparse => {
                for (k, m) in models.iter().enumerate() {
                    for i in 0..NX {
                        if k > 0 {
                            for j in 0..NX {
                                self.a_nz[self.slots.a_model[(k * NX + i) * NX + j]] = -m.a[(i, j)];
                            }
                        }
                        for j in 0..NU {
                            self.a_nz[self.slots.b_model[(k * NX + i) * NU + j]] = -m.b[(i, j)];
                        }
                    }
                }
                let ok = self.solver.update_A(&self.a_nz).is_ok();
                self.update_failed |= !ok;
            }
        }
    }

    /// New error `x`: `q = c = Fᵀx` (condensed) or `b_eq = A_0 x` (sparse).
    pub(crate) fn set_x(&mut self, x: &SMatrix<f64, NX, 1>, c: &[f64], a0: &SMatrix<f64, NX, NX>) {
        match self.formulation {
            Formulation::Condensed => {
                self.q.copy_from_slice(c);
                let ok = self.solver.update_q(&self.q).is_ok();
                self.update_failed |= !ok;
            }
            Formulation::Sparse => {
                let ax = a0 * x;
                self.b[..NX].copy_from_slice(ax.as_slice());
                let ok = self.solver.update_b(&self.b).is_ok();
                self.update_failed |= !ok;
            }
        }
    }

    /// New right-hand side `w` of the inequality rows.
    pub(crate) fn set_w(&mut self, w: &[f64]) {
        self.b[self.n_eq..].copy_from_slice(w);
        let ok = self.solver.update_b(&self.b).is_ok();
        self.update_failed |= !ok;
    }

    /// Solves; the iterate is read with [`ClarabelQp::inputs`], [`ClarabelQp::duals`], …
    pub(crate) fn solve(&mut self) -> (QpStatus, u32) {
        if self.update_failed {
            return (QpStatus::Failed, 0);
        }
        self.solver.solve();
        let s = &self.solver.solution;
        (QpStatus::from_clarabel(s.status), s.iterations)
    }

    /// The `U` part of the iterate.
    pub(crate) fn inputs(&self) -> &[f64] {
        &self.solver.solution.x[..NU * self.horizon]
    }

    /// Duals of the inequality rows.
    pub(crate) fn duals(&self) -> &[f64] {
        &self.solver.solution.z[self.n_eq..]
    }

    /// Slacks of the inequality rows.
    pub(crate) fn slacks(&self) -> &[f64] {
        &self.solver.solution.s[self.n_eq..]
    }
}
