//! The SQP subproblem of [`super::Nmpc`] as one clarabel QP, built once and updated in place:
//! multiple shooting, variables `z = (u_0, x_1, u_1, x_2, …, u_{N−1}, x_N, s)` with `s` the
//! `N·m` obstacle slacks (`m` obstacles per stage). Every entry that can change is a structural
//! nonzero from the start (clarabel's `update_*` keep the pattern; presolve and zero-dropping
//! are off).
//!
//! - Cost `Σ ‖x_{k+1} − x_{r,k+1}‖²_{Q (P at N)} + ‖u_k − u_{r,k}‖²_R + ρ Σ s`, as
//!   `½ zᵀ P z + qᵀ z` with `P = blkdiag(2R, 2Q, …)`; `q` carries the references and `ρ`.
//! - Equalities (linearised dynamics at the iterate): `x_{k+1} − A_k x_k − B_k u_k = c_k`
//!   (`x_0` fixed, so stage 0 has no `A_0` term).
//! - Inequalities: the input box; optional `Δu` rows; per stage and obstacle slot
//!   `d̄ + nᵀ(p − p̄) ≥ margin_k − s` written `−nᵀ p − s ≤ d̄ − nᵀ p̄ − margin_k`; `s ≥ 0`. An
//!   unused slot has `n = 0` and right-hand side 0 (`−s ≤ 0`).

use crate::qp::{Csc, QpStatus, SolverOptions};
use clarabel::solver::{DefaultSolver, IPSolver, SupportedConeT};
use nonholo::error::{Error, Result};

/// The sizes and column/row numbering of the QP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Layout {
    pub nx: usize,
    pub nu: usize,
    pub horizon: usize,
    /// Obstacle slots per stage `m`.
    pub slots: usize,
    pub du_rows: bool,
}

impl Layout {
    fn stage(&self) -> usize {
        self.nu + self.nx
    }

    /// Column of `u_k[i]`.
    pub fn u(&self, k: usize, i: usize) -> usize {
        k * self.stage() + i
    }

    /// Column of `x_{k+1}[i]` (stage `k`'s end state).
    pub fn x(&self, k: usize, i: usize) -> usize {
        k * self.stage() + self.nu + i
    }

    /// Column of the slack of stage `k`, slot `j`.
    pub fn s(&self, k: usize, j: usize) -> usize {
        self.horizon * self.stage() + k * self.slots + j
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.horizon * (self.stage() + self.slots)
    }

    /// Equality rows.
    pub fn m_eq(&self) -> usize {
        self.horizon * self.nx
    }

    /// First row of the input box (two rows per input and stage: upper, then lower).
    fn box_row(&self) -> usize {
        self.m_eq()
    }

    /// First `Δu` row (two per input and stage), after the box.
    fn du_row(&self) -> usize {
        self.box_row() + 2 * self.nu * self.horizon
    }

    /// Row of the obstacle constraint of stage `k`, slot `j`.
    pub fn obstacle_row(&self, k: usize, j: usize) -> usize {
        self.du_row() + if self.du_rows { 2 * self.nu * self.horizon } else { 0 } + k * self.slots + j
    }

    /// Row of `−s ≤ 0` for stage `k`, slot `j`.
    fn slack_row(&self, k: usize, j: usize) -> usize {
        self.obstacle_row(self.horizon - 1, self.slots - 1) + 1 + k * self.slots + j
    }

    /// Total rows.
    pub fn m(&self) -> usize {
        self.slack_row(self.horizon - 1, self.slots - 1) + 1
    }
}

/// The clarabel solver with its update buffers and the `nzval` slot of every changing entry.
pub(crate) struct OcpQp {
    pub layout: Layout,
    solver: DefaultSolver<f64>,
    a_nz: Vec<f64>,
    /// Slot of `−A_k[i, j]` at `((k − 1)·nx + i)·nx + j` (stages `k ≥ 1`).
    a_slots: Vec<usize>,
    /// Slot of `−B_k[i, j]` at `(k·nx + i)·nu + j`.
    b_slots: Vec<usize>,
    /// Slots of `−n_x`, `−n_y` of stage `k`, slot `j` at `2(k·m + j)`.
    n_slots: Vec<usize>,
    pub q: Vec<f64>,
    pub b: Vec<f64>,
    update_failed: bool,
}

impl OcpQp {
    /// The QP of `layout` with diagonal weights `r` (inputs), `q` (states), `p` (terminal), the
    /// box `u_min..u_max`, `Δu` bounds `du` (when `layout.du_rows`) and slack weight `rho`;
    /// `position`: the state indices of the obstacle constraints' point.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        layout: Layout,
        weights: (&[f64], &[f64], &[f64]),
        bounds: (&[f64], &[f64]),
        du: Option<&[f64]>,
        rho: f64,
        position: [usize; 2],
        opts: SolverOptions,
    ) -> Result<Self> {
        let (r, q, p) = weights;
        let (nx, nu, n, m) = (layout.nx, layout.nu, layout.n(), layout.m());
        let horizon = layout.horizon;
        let mut tp = Vec::with_capacity(n);
        for k in 0..horizon {
            for (i, &ri) in r.iter().enumerate() {
                tp.push((layout.u(k, i), layout.u(k, i), 2.0 * ri));
            }
            let w = if k + 1 == horizon { p } else { q };
            for (i, &wi) in w.iter().enumerate() {
                tp.push((layout.x(k, i), layout.x(k, i), 2.0 * wi));
            }
        }
        let (pm, _) = Csc::from_triplets(n, n, &tp);
        let mut ta: Vec<(usize, usize, f64)> = Vec::new();
        let mut a_t = vec![0; horizon.saturating_sub(1) * nx * nx];
        let mut b_t = vec![0; horizon * nx * nu];
        for k in 0..horizon {
            for i in 0..nx {
                let row = k * nx + i;
                ta.push((row, layout.x(k, i), 1.0));
                if k > 0 {
                    for j in 0..nx {
                        a_t[((k - 1) * nx + i) * nx + j] = ta.len();
                        ta.push((row, layout.x(k - 1, j), if i == j { -1.0 } else { 0.0 }));
                    }
                }
                for j in 0..nu {
                    b_t[(k * nx + i) * nu + j] = ta.len();
                    ta.push((row, layout.u(k, j), 0.0));
                }
            }
        }
        let mut b = vec![0.0; m];
        for k in 0..horizon {
            for i in 0..nu {
                let row = layout.box_row() + 2 * (k * nu + i);
                ta.push((row, layout.u(k, i), 1.0));
                b[row] = bounds.1[i];
                ta.push((row + 1, layout.u(k, i), -1.0));
                b[row + 1] = -bounds.0[i];
            }
        }
        if let Some(du) = du.filter(|_| layout.du_rows) {
            for k in 0..horizon {
                for (i, &dui) in du.iter().enumerate() {
                    let row = layout.du_row() + 2 * (k * nu + i);
                    ta.push((row, layout.u(k, i), 1.0));
                    ta.push((row + 1, layout.u(k, i), -1.0));
                    if k > 0 {
                        ta.push((row, layout.u(k - 1, i), -1.0));
                        ta.push((row + 1, layout.u(k - 1, i), 1.0));
                    }
                    b[row] = dui;
                    b[row + 1] = dui;
                }
            }
        }
        // Obstacle rows start with a unit normal so clarabel's equilibration sees their scale.
        let mut n_t = vec![0; 2 * horizon * layout.slots];
        let unit = core::f64::consts::FRAC_1_SQRT_2;
        for k in 0..horizon {
            for j in 0..layout.slots {
                let row = layout.obstacle_row(k, j);
                for (c, &pi) in position.iter().enumerate() {
                    n_t[2 * (k * layout.slots + j) + c] = ta.len();
                    ta.push((row, layout.x(k, pi), -unit));
                }
                ta.push((row, layout.s(k, j), -1.0));
                ta.push((layout.slack_row(k, j), layout.s(k, j), -1.0));
            }
        }
        let (am, slots) = Csc::from_triplets(m, n, &ta);
        let mut qv = vec![0.0; n];
        for k in 0..horizon {
            for j in 0..layout.slots {
                qv[layout.s(k, j)] = rho;
            }
        }
        let settings = opts.clarabel();
        let cones =
            [SupportedConeT::ZeroConeT(layout.m_eq()), SupportedConeT::NonnegativeConeT(m - layout.m_eq())];
        let solver =
            DefaultSolver::new(&pm.to_clarabel(), &qv, &am.to_clarabel(), &b, &cones, settings).map_err(
                |_| Error::InvalidParameter { field: "settings", reason: "clarabel refused the NMPC QP" },
            )?;
        if !solver.is_data_update_allowed() {
            return Err(Error::Unsupported { what: "clarabel data updates with these settings" });
        }
        Ok(Self {
            layout,
            solver,
            a_nz: am.nzval,
            a_slots: a_t.iter().map(|&t| slots[t]).collect(),
            b_slots: b_t.iter().map(|&t| slots[t]).collect(),
            n_slots: n_t.iter().map(|&t| slots[t]).collect(),
            q: qv,
            b,
            update_failed: false,
        })
    }

    /// Sets `A_k` (stage `k ≥ 1`) from a row-major `nx × nx` accessor.
    pub fn set_a(&mut self, k: usize, a: impl Fn(usize, usize) -> f64) {
        let nx = self.layout.nx;
        for i in 0..nx {
            for j in 0..nx {
                self.a_nz[self.a_slots[((k - 1) * nx + i) * nx + j]] = -a(i, j);
            }
        }
    }

    /// Sets `B_k`.
    pub fn set_b(&mut self, k: usize, bm: impl Fn(usize, usize) -> f64) {
        let (nx, nu) = (self.layout.nx, self.layout.nu);
        for i in 0..nx {
            for j in 0..nu {
                self.a_nz[self.b_slots[(k * nx + i) * nu + j]] = -bm(i, j);
            }
        }
    }

    /// Sets the normal of stage `k`, slot `j` (`[0, 0]` for an unused slot).
    pub fn set_normal(&mut self, k: usize, j: usize, n: [f64; 2]) {
        let at = 2 * (k * self.layout.slots + j);
        self.a_nz[self.n_slots[at]] = -n[0];
        self.a_nz[self.n_slots[at + 1]] = -n[1];
    }

    /// Writes the values of `stages` into the QP (stage 0's `A` is not a variable's).
    pub fn load<const NX: usize, const NU: usize>(&mut self, stages: &[super::riccati::Stage<NX, NU>]) {
        let l = self.layout;
        for (k, st) in stages.iter().enumerate() {
            if k > 0 {
                self.set_a(k, |i, j| st.a[(i, j)]);
            }
            self.set_b(k, |i, j| st.b[(i, j)]);
            for i in 0..NX {
                self.b[k * NX + i] = st.c[i];
                self.q[l.x(k, i)] = st.gx[i];
            }
            for i in 0..NU {
                self.q[l.u(k, i)] = st.gu[i];
            }
            for j in 0..l.slots {
                let row = l.obstacle_row(k, j);
                if j < st.count {
                    // nᵀp + s ≥ h  ⟺  −nᵀp − s ≤ −h.
                    self.set_normal(k, j, st.rows[j].n);
                    self.b[row] = -st.rows[j].h;
                } else {
                    self.set_normal(k, j, [0.0; 2]);
                    self.b[row] = 0.0;
                }
            }
        }
    }

    /// Pushes `A`, `q` and `b` to clarabel and solves.
    pub fn solve(&mut self) -> (QpStatus, u32) {
        let ok = self.solver.update_A(&self.a_nz).is_ok()
            && self.solver.update_q(&self.q).is_ok()
            && self.solver.update_b(&self.b).is_ok();
        self.update_failed |= !ok;
        if self.update_failed {
            return (QpStatus::Failed, 0);
        }
        self.solver.solve();
        let s = &self.solver.solution;
        (QpStatus::from_clarabel(s.status), s.iterations)
    }

    /// The iterate `z` (clarabel's primal `x`).
    pub fn iterate(&self) -> &[f64] {
        &self.solver.solution.x
    }

    /// The `Δu` rows' right-hand side at stage 0 for the previous command `u_prev`
    /// (`None`: unconstrained first step).
    pub fn set_du_start(&mut self, du: &[f64], u_prev: Option<&[f64]>) {
        if !self.layout.du_rows {
            return;
        }
        for i in 0..self.layout.nu {
            let row = self.layout.du_row() + 2 * i;
            let (hi, lo) = match u_prev {
                Some(u) => (du[i] + u[i], du[i] - u[i]),
                None => (1e12, 1e12),
            };
            self.b[row] = hi;
            self.b[row + 1] = lo;
        }
    }
}
