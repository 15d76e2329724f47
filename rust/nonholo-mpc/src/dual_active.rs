//! An exact dual active-set method (Goldfarb–Idnani) for the condensed MPC QP
//!
//! $$\min_U\ \tfrac12 U^\top H U + c^\top U\quad\text{s.t.}\quad g_i^\top U \le w_i,\ i = 1 … m,$$
//!
//! with `H ≻ 0` given by its inverse (the condensed prediction keeps `H⁻¹`) and rows of one or two
//! nonzeros ([`Row`]: input bounds, input-rate bounds). `docs/mpc.md`, "The exact step".
//!
//! Every iterate is the minimiser of the cost with the working set `𝒜` as equalities and
//! multipliers `λ_𝒜 ≥ 0` (dual feasible); the method adds the most violated row `p`, moving
//! along the step that keeps `𝒜` satisfied,
//!
//! $$z = H^{-1} g_p - H^{-1} G_{\mathcal A}^\top r,\quad r = M^{-1} G_{\mathcal A} H^{-1} g_p,\quad
//!   M = G_{\mathcal A} H^{-1} G_{\mathcal A}^\top,$$
//!
//! `U ← U − t z`, `λ_𝒜 ← λ_𝒜 − t r`, `λ_p ← λ_p + t`, with `t` the smaller of the full step
//! `t₂ = (g_pᵀU − w_p)/(g_pᵀz)` (row `p` becomes active) and the partial step
//! `t₁ = min_{r_j > 0} λ_j / r_j` (row `j` leaves). The cost rises strictly with every step, so the
//! method ends after finitely many steps: at the optimum (no row violated), or with a proof of
//! infeasibility (`g_pᵀz = 0` and no `r_j > 0`). `M`'s Cholesky factor grows by one row per added
//! constraint and loses one, with a rank-one update of the rows below, when one leaves (both
//! `O(|𝒜|²)`).
//!
//! The start is any set of rows (`warm`), reduced until its multipliers are non-negative; the
//! online MPC starts it empty (from the unconstrained minimiser) once its hot start has failed.
//! At the end the final active set's KKT system is solved exactly with the maintained factor
//! (`λ = M⁻¹(G_𝒜U_∅ − w_𝒜)`, `U = U_∅ − H⁻¹G_𝒜ᵀλ`, not the accumulated updates) and checked with
//! the polish's acceptance test ([`crate::polish`]: every row primal feasible, every multiplier
//! non-negative, within its tolerances, in a form NaN fails), so the answer is the same exact,
//! verified optimum as every other path of [`crate::online::LinearMpc`]. No allocation after
//! [`DualActiveSet::new`].

use crate::polish::{clip_to_box, rounding_slack, row_holds, Row, POLISH_DUAL_TOL};

/// Relative size under which `g_pᵀ z` counts as zero (`g_p` depends linearly on the working
/// rows).
const DEPENDENT_TOL: f64 = 1e-12;
/// Relative violation above which a row is added.
const VIOLATION_TOL: f64 = 1e-11;

/// True when the pivot `x` (of a row whose `g H⁻¹ g` is `scale`) is clearly positive: the row
/// is independent of the working rows. False for NaN.
fn clear_pivot(x: f64, scale: f64) -> bool {
    x > DEPENDENT_TOL * scale.max(f64::MIN_POSITIVE)
}

/// Solves `Lᵀ x = b` in place (`x` holds `b`), `L` lower triangular with row stride `n`.
fn back_substitute(l: &[f64], n: usize, x: &mut [f64]) {
    for a in (0..x.len()).rev() {
        let mut s = x[a];
        for b in a + 1..x.len() {
            s -= l[b * n + a] * x[b];
        }
        x[a] = s / l[a * n + a];
    }
}

/// `out = base − Σ_a coef_a · col_a` with the columns of `cols` at `a · n`.
fn minus_columns(out: &mut [f64], base: &[f64], coef: &[f64], cols: &[f64], n: usize) {
    out.copy_from_slice(base);
    for (a, &ca) in coef.iter().enumerate() {
        for (o, h) in out.iter_mut().zip(&cols[a * n..(a + 1) * n]) {
            *o -= ca * h;
        }
    }
}

/// How [`DualActiveSet::solve`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DualOutcome {
    /// No row is violated: [`DualActiveSet::active_set`] is the optimal active set.
    Optimal {
        /// Rows added and removed.
        iterations: usize,
    },
    /// A violated row depends on the working rows with no multiplier to trade: the rows are
    /// inconsistent.
    Infeasible,
    /// The iteration cap (`4 m + 20` steps) was reached or a quantity stopped being finite
    /// (never observed on well-posed data).
    Failed,
    /// The final active set's exact KKT solve failed the acceptance test (the polish's
    /// tolerances); nothing is returned.
    NotVerified,
    /// The data do not match the workspace; nothing was computed.
    InvalidInput,
}

/// Workspace of the dual active-set method for `n` variables and `m` rows.
#[derive(Debug, Clone)]
pub struct DualActiveSet {
    n: usize,
    m: usize,
    /// Working rows, in insertion order.
    active: Vec<usize>,
    is_active: Vec<bool>,
    /// `λ_𝒜`, in the order of `active`.
    lambda: Vec<f64>,
    /// `H⁻¹ g_a` per working row: column `a` at `a · n`.
    hg: Vec<f64>,
    /// Lower Cholesky factor of `M`, row `a` at `a · n` (stride `n`).
    l: Vec<f64>,
    u: Vec<f64>,
    /// `U_∅ = −H⁻¹ c`.
    u_free: Vec<f64>,
    z: Vec<f64>,
    /// `H⁻¹ g_p` of the row being added.
    hp: Vec<f64>,
    /// `L⁻¹ G_𝒜 H⁻¹ g_p`, then `r`.
    y: Vec<f64>,
    r: Vec<f64>,
    sorted: Vec<usize>,
}

impl DualActiveSet {
    /// A workspace for `n` variables and `m` rows.
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            n,
            m,
            active: Vec::with_capacity(n),
            is_active: vec![false; m],
            lambda: Vec::with_capacity(n),
            hg: vec![0.0; n * n],
            l: vec![0.0; n * n],
            u: vec![0.0; n],
            u_free: vec![0.0; n],
            z: vec![0.0; n],
            hp: vec![0.0; n],
            y: vec![0.0; n],
            r: vec![0.0; n],
            sorted: Vec::with_capacity(n),
        }
    }

    /// The active set of the last [`DualOutcome::Optimal`], sorted.
    pub fn active_set(&self) -> &[usize] {
        &self.sorted
    }

    /// The minimiser after [`DualOutcome::Optimal`]: the exact KKT solve of the final active
    /// set (`λ = M⁻¹(G_𝒜 U_∅ − w_𝒜)`, `U = U_∅ − H⁻¹G_𝒜ᵀλ` with the maintained factor of `M`),
    /// verified primal and dual feasible with the polish's tolerances.
    pub fn solution(&self) -> &[f64] {
        &self.u
    }

    /// Solves `min ½ UᵀHU + cᵀU s.t. rows·U ≤ w` given `h_inv = H⁻¹` (`n × n`, column-major),
    /// starting from the rows with `warm(i)` (see the module docs).
    pub fn solve(
        &mut self,
        h_inv: &[f64],
        c: &[f64],
        rows: &[Row],
        w: &[f64],
        warm: impl Fn(usize) -> bool,
    ) -> DualOutcome {
        let (n, m) = (self.n, self.m);
        let rows_ok = rows.iter().all(|r| r.len >= 1 && r.len <= 2 && r.entries().all(|(j, _)| j < n));
        if h_inv.len() != n * n || c.len() != n || rows.len() != m || w.len() != m || !rows_ok {
            return DualOutcome::InvalidInput;
        }
        if !self.warm_start(h_inv, c, rows, w, &warm) {
            return DualOutcome::Failed;
        }
        let cap = 4 * m + 20;
        let mut iterations = 0;
        let slack = rounding_slack(&self.u_free);
        loop {
            // The most violated row outside the working set (beyond the rounding of `U`).
            let mut p = None;
            let mut worst = VIOLATION_TOL;
            for (i, row) in rows.iter().enumerate() {
                if !self.is_active[i] {
                    let excess = (row.dot(&self.u) - w[i] - slack) / (1.0 + w[i].abs());
                    if excess > worst {
                        (worst, p) = (excess, Some(i));
                    } else if excess.is_nan() {
                        return DualOutcome::Failed;
                    }
                }
            }
            let Some(p) = p else {
                // The answer: the exact KKT solve of the final set, verified.
                if !(self.kkt_solve(rows, w) && self.verified(rows, w, c, slack)) {
                    return DualOutcome::NotVerified;
                }
                clip_to_box(rows, w, &mut self.u);
                self.sorted.clear();
                self.sorted.extend_from_slice(&self.active);
                self.sorted.sort_unstable();
                return DualOutcome::Optimal { iterations };
            };
            let mut lambda_p = 0.0;
            loop {
                iterations += 1;
                if iterations > cap {
                    return DualOutcome::Failed;
                }
                let (gz, dp) = self.direction(h_inv, rows, p);
                let dependent = !clear_pivot(gz, dp);
                // Partial step: the first working multiplier to reach zero.
                let ma = self.active.len();
                let (mut t1, mut leave) = (f64::INFINITY, None);
                for a in 0..ma {
                    if self.r[a] > 0.0 {
                        // A multiplier at −0 from rounding blocks at once (t = 0).
                        let t = (self.lambda[a] / self.r[a]).max(0.0);
                        if t < t1 {
                            (t1, leave) = (t, Some(a));
                        }
                    }
                }
                let t2 = if dependent { f64::INFINITY } else { (rows[p].dot(&self.u) - w[p]) / gz };
                if !t2.is_finite() && leave.is_none() {
                    return if dependent { DualOutcome::Infeasible } else { DualOutcome::Failed };
                }
                let t = t1.min(t2);
                if !(t.is_finite() && t >= 0.0) {
                    return DualOutcome::Failed;
                }
                if !dependent {
                    for (ui, zi) in self.u.iter_mut().zip(&self.z) {
                        *ui -= t * zi;
                    }
                }
                for a in 0..ma {
                    self.lambda[a] -= t * self.r[a];
                }
                lambda_p += t;
                if t2 <= t1 {
                    if !self.add(p, lambda_p, gz) {
                        return DualOutcome::Failed;
                    }
                    break;
                }
                let Some(a) = leave else { return DualOutcome::Failed };
                if !self.remove(a) {
                    return DualOutcome::Failed;
                }
            }
        }
    }

    /// Fills `hp = H⁻¹ g_p`, `y`, `r` and `z` for adding `p`; returns `(g_pᵀ z, g_pᵀ H⁻¹ g_p)`
    /// (`g_pᵀ z = g_pᵀH⁻¹g_p − |y|²`, the pivot `p` would add to the factor).
    fn direction(&mut self, h_inv: &[f64], rows: &[Row], p: usize) -> (f64, f64) {
        let n = self.n;
        self.hp.fill(0.0);
        for (k, v) in rows[p].entries() {
            for (hi, h) in self.hp.iter_mut().zip(&h_inv[k * n..(k + 1) * n]) {
                *hi += v * h;
            }
        }
        let ma = self.active.len();
        // y = L⁻¹ (G_𝒜 H⁻¹ g_p), then r = L⁻ᵀ y.
        for a in 0..ma {
            let mut s: f64 = rows[self.active[a]].entries().map(|(k, v)| v * self.hp[k]).sum();
            for b in 0..a {
                s -= self.l[a * n + b] * self.y[b];
            }
            self.y[a] = s / self.l[a * n + a];
        }
        let yy: f64 = self.y[..ma].iter().map(|v| v * v).sum();
        self.r[..ma].copy_from_slice(&self.y[..ma]);
        back_substitute(&self.l, n, &mut self.r[..ma]);
        minus_columns(&mut self.z, &self.hp, &self.r[..ma], &self.hg, n);
        let dp: f64 = rows[p].entries().map(|(k, v)| v * self.hp[k]).sum();
        (dp - yy, dp)
    }

    /// Appends `p` (with `H⁻¹ g_p` in `hp`, `y` from [`Self::direction`], `pivot = g_pᵀ z > 0`)
    /// to the working set and the factor; `false` when the set is full or the pivot not finite.
    fn add(&mut self, p: usize, lambda_p: f64, pivot: f64) -> bool {
        let n = self.n;
        let ma = self.active.len();
        if ma == n || !pivot.is_finite() {
            return false;
        }
        for b in 0..ma {
            self.l[ma * n + b] = self.y[b];
        }
        self.l[ma * n + ma] = pivot.sqrt();
        self.hg[ma * n..(ma + 1) * n].copy_from_slice(&self.hp);
        self.active.push(p);
        self.lambda.push(lambda_p);
        self.is_active[p] = true;
        true
    }

    /// Drops working row `a`: its row and column leave the factor, and the trailing block takes
    /// the removed column as a rank-one update (`O(|𝒜|²)`); `false` when a pivot stops being
    /// positive (then nothing is usable).
    fn remove(&mut self, a: usize) -> bool {
        let n = self.n;
        let ma = self.active.len();
        let i = self.active.remove(a);
        self.lambda.remove(a);
        self.is_active[i] = false;
        self.hg.copy_within((a + 1) * n..ma * n, a * n);
        // x = the removed column below the diagonal (rows a+1 … ma−1), kept in `y`.
        for q in a + 1..ma {
            self.y[q - a - 1] = self.l[q * n + a];
        }
        // Shift rows a+1 … up by one and their columns a+1 … left by one.
        for q in a + 1..ma {
            for j in 0..a {
                self.l[(q - 1) * n + j] = self.l[q * n + j];
            }
            for j in a + 1..=q {
                self.l[(q - 1) * n + (j - 1)] = self.l[q * n + j];
            }
        }
        // Rank-one update of the trailing block (rows and columns a … ma−2) with x.
        let p = ma - 1 - a;
        for k in 0..p {
            let d = self.l[(a + k) * n + (a + k)];
            let r = d.hypot(self.y[k]);
            if !(r > 0.0 && r.is_finite()) {
                return false;
            }
            let (c, s) = (r / d, self.y[k] / d);
            self.l[(a + k) * n + (a + k)] = r;
            for q in k + 1..p {
                let lq = (self.l[(a + q) * n + (a + k)] + s * self.y[q]) / c;
                self.y[q] = c * self.y[q] - s * lq;
                self.l[(a + q) * n + (a + k)] = lq;
            }
        }
        true
    }

    /// Cholesky factor of `M = G_𝒜 H⁻¹ G_𝒜ᵀ` from the stored columns.
    fn refactor(&mut self, rows: &[Row]) -> bool {
        let n = self.n;
        let ma = self.active.len();
        for a in 0..ma {
            for b in 0..=a {
                let mut s: f64 = rows[self.active[a]].entries().map(|(k, v)| v * self.hg[b * n + k]).sum();
                for q in 0..b {
                    s -= self.l[a * n + q] * self.l[b * n + q];
                }
                if a == b {
                    let scale =
                        rows[self.active[a]].entries().map(|(k, v)| v * self.hg[a * n + k]).sum::<f64>();
                    if !clear_pivot(s, scale) {
                        return false;
                    }
                    self.l[a * n + a] = s.sqrt();
                } else {
                    self.l[a * n + b] = s / self.l[b * n + b];
                }
            }
        }
        true
    }

    /// `λ_𝒜 = M⁻¹ (G_𝒜 U_∅ − w_𝒜)` and `U = U_∅ − Σ λ_a H⁻¹ g_a` from the factor and the stored
    /// columns; `false` when a value is not finite.
    fn kkt_solve(&mut self, rows: &[Row], w: &[f64]) -> bool {
        let n = self.n;
        let ma = self.active.len();
        self.lambda.clear();
        for a in 0..ma {
            let i = self.active[a];
            let mut s = rows[i].dot(&self.u_free) - w[i];
            for b in 0..a {
                s -= self.l[a * n + b] * self.lambda[b];
            }
            self.lambda.push(s / self.l[a * n + a]);
        }
        back_substitute(&self.l, n, &mut self.lambda[..ma]);
        minus_columns(&mut self.u, &self.u_free, &self.lambda[..ma], &self.hg, n);
        self.lambda.iter().chain(&self.u).all(|v| v.is_finite())
    }

    /// The polish's acceptance test ([`crate::polish`]): every row within
    /// [`crate::polish::POLISH_PRIMAL_TOL`] (relative) and the rounding `slack`, every multiplier
    /// `≥ −`[`POLISH_DUAL_TOL`]`·(1 + ‖c‖∞)`, in a form NaN fails.
    fn verified(&self, rows: &[Row], w: &[f64], c: &[f64], slack: f64) -> bool {
        let c_scale = 1.0 + c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        self.lambda.iter().all(|&l| l >= -POLISH_DUAL_TOL * c_scale)
            && rows.iter().zip(w).all(|(row, &wi)| row_holds(row, &self.u, wi, slack))
    }

    /// The start: the `warm` rows, reduced until the multipliers of the equality-constrained
    /// minimiser are non-negative (every negative one dropped, then re-solved); the empty set
    /// when that fails. Leaves `u`, `lambda`, the factor and `hg` consistent.
    fn warm_start(
        &mut self,
        h_inv: &[f64],
        c: &[f64],
        rows: &[Row],
        w: &[f64],
        warm: &impl Fn(usize) -> bool,
    ) -> bool {
        let n = self.n;
        self.active.clear();
        self.lambda.clear();
        self.is_active.fill(false);
        for i in 0..self.m {
            if warm(i) && self.active.len() < n {
                self.active.push(i);
                self.is_active[i] = true;
            }
        }
        // U_∅ = −H⁻¹ c (columns of H⁻¹, contiguous).
        self.u_free.fill(0.0);
        for (k, &ck) in c.iter().enumerate() {
            for (ui, h) in self.u_free.iter_mut().zip(&h_inv[k * n..(k + 1) * n]) {
                *ui -= ck * h;
            }
        }
        loop {
            let ma = self.active.len();
            for a in 0..ma {
                let col = &mut self.hg[a * n..(a + 1) * n];
                col.fill(0.0);
                for (k, v) in rows[self.active[a]].entries() {
                    for (ci, h) in col.iter_mut().zip(&h_inv[k * n..(k + 1) * n]) {
                        *ci += v * h;
                    }
                }
            }
            if !self.refactor(rows) {
                if ma == 0 {
                    return false;
                }
                self.active.clear();
                self.is_active.fill(false);
                continue;
            }
            if !self.kkt_solve(rows, w) {
                return false;
            }
            if self.lambda.iter().all(|&v| v >= 0.0) {
                return true;
            }
            // Drop every negative multiplier and solve again (ends: the set shrinks).
            let mut keep = 0;
            for a in 0..ma {
                let i = self.active[a];
                if self.lambda[a] >= 0.0 {
                    self.active[keep] = i;
                    keep += 1;
                } else {
                    self.is_active[i] = false;
                }
            }
            self.active.truncate(keep);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::DMatrix;
    use crate::polish::{PolishOutcome, Polisher};

    /// A small deterministic generator (no test dependency).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// `H = AᵀA + 0.1 I`, its inverse (column-major), `c`.
    fn problem(n: usize, rng: &mut Lcg) -> (DMatrix<f64>, DMatrix<f64>, Vec<f64>) {
        let a = DMatrix::from_fn(n, n, |_, _| rng.next());
        let h = a.transpose() * &a + DMatrix::identity(n, n) * 0.1;
        let h_inv = h.clone().try_inverse().unwrap();
        let c = (0..n).map(|_| 3.0 * rng.next()).collect();
        (h, h_inv, c)
    }

    fn box_rows(n: usize, lo: f64, hi: f64) -> (Vec<Row>, Vec<f64>) {
        let rows = (0..n).map(|i| Row::single(i, 1.0)).chain((0..n).map(|i| Row::single(i, -1.0))).collect();
        let w = std::iter::repeat_n(hi, n).chain(std::iter::repeat_n(-lo, n)).collect();
        (rows, w)
    }

    /// Projected coordinate descent on the box, to convergence: an independent box-QP solver.
    fn coordinate_descent(h: &DMatrix<f64>, c: &[f64], lo: f64, hi: f64) -> Vec<f64> {
        let n = c.len();
        let mut u = vec![0.0; n];
        for _ in 0..200_000 {
            let mut moved = 0.0f64;
            for i in 0..n {
                let g: f64 = (0..n).filter(|&j| j != i).map(|j| h[(i, j)] * u[j]).sum::<f64>() + c[i];
                let new = (-g / h[(i, i)]).clamp(lo, hi);
                moved = moved.max((new - u[i]).abs());
                u[i] = new;
            }
            if moved < 1e-14 {
                break;
            }
        }
        u
    }

    /// Random box QPs from cold and from wrong warm sets: the optimal active set, which the
    /// polish accepts as exact with no correction, equal to an independent coordinate descent.
    #[test]
    fn box_qps_match_coordinate_descent_from_any_start() {
        let mut rng = Lcg(7);
        for trial in 0..200 {
            let n = 2 + trial % 19;
            let (h, h_inv, c) = problem(n, &mut rng);
            let (rows, w) = box_rows(n, -0.4, 0.6);
            let mut gi = DualActiveSet::new(n, 2 * n);
            let mut polish = Polisher::new(n, 2 * n);
            let want = coordinate_descent(&h, &c, -0.4, 0.6);
            let seed = trial as u64;
            let warms: [&dyn Fn(usize) -> bool; 3] =
                [&|_| false, &|i| i % 3 == 0, &move |i| (i as u64 + seed) % 2 == 1];
            for warm in warms {
                let out = gi.solve(h_inv.as_slice(), &c, &rows, &w, warm);
                assert!(matches!(out, DualOutcome::Optimal { .. }), "trial {trial}: {out:?}");
                let set = gi.active_set().to_vec();
                let exact = polish.polish(&h_inv, &c, &rows, &w, |i| set.contains(&i));
                assert_eq!(exact, PolishOutcome::Exact { corrections: 0 }, "trial {trial}");
                for (a, b) in polish.solution().iter().zip(&want) {
                    assert!((a - b).abs() < 1e-9, "trial {trial}: {a} vs {b}");
                }
                for (a, b) in gi.solution().iter().zip(polish.solution()) {
                    assert!((a - b).abs() < 1e-9, "trial {trial}: iterate {a} vs {b}");
                }
            }
        }
    }

    /// Rate rows `|U_i − U_{i−2}| ≤ 0.2` on top of the box (two nonzeros per row): the active
    /// set found passes the polish's KKT check (primal and dual feasible: the optimum).
    #[test]
    fn rate_rows_give_a_verified_optimum() {
        let mut rng = Lcg(11);
        for trial in 0..100 {
            let n = 4 + 2 * (trial % 10);
            let (_, h_inv, c) = problem(n, &mut rng);
            let (mut rows, mut w) = box_rows(n, -1.0, 1.0);
            for sign in [1.0, -1.0] {
                for i in 2..n {
                    rows.push(Row::pair(i, sign, i - 2, -sign));
                    w.push(0.2);
                }
            }
            let m = rows.len();
            let mut gi = DualActiveSet::new(n, m);
            let out = gi.solve(h_inv.as_slice(), &c, &rows, &w, |_| false);
            assert!(matches!(out, DualOutcome::Optimal { .. }), "trial {trial}: {out:?}");
            let set = gi.active_set().to_vec();
            let mut polish = Polisher::new(n, m);
            assert_eq!(
                polish.polish(&h_inv, &c, &rows, &w, |i| set.contains(&i)),
                PolishOutcome::Exact { corrections: 0 },
                "trial {trial}"
            );
        }
    }

    /// `U_0 ≤ −1` and `−U_0 ≤ −1` cannot both hold: infeasible, never a wrong "optimum";
    /// mismatched sizes are refused.
    #[test]
    fn inconsistent_rows_are_infeasible_and_bad_sizes_refused() {
        let h_inv = [1.0, 0.0, 0.0, 1.0];
        let rows = [Row::single(0, 1.0), Row::single(0, -1.0)];
        let mut gi = DualActiveSet::new(2, 2);
        assert_eq!(gi.solve(&h_inv, &[0.0, 0.0], &rows, &[-1.0, -1.0], |_| false), DualOutcome::Infeasible);
        assert_eq!(gi.solve(&h_inv, &[0.0], &rows, &[-1.0, -1.0], |_| false), DualOutcome::InvalidInput);
        assert_eq!(gi.solve(&h_inv, &[f64::NAN, 0.0], &rows, &[1.0, 1.0], |_| false), DualOutcome::Failed);
        // The same workspace still solves a feasible problem afterwards.
        assert_eq!(
            gi.solve(&h_inv, &[-5.0, 0.0], &rows, &[1.0, 1.0], |_| false),
            DualOutcome::Optimal { iterations: 1 }
        );
        assert_eq!(gi.active_set(), &[0]);
    }
}
