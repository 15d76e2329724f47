//! Exact polish of an interior-point answer (spec `mpc-apf.md` §10.1 law for one active set).
//!
//! An interior-point solver stops a few orders of magnitude short of the exact optimum
//! (clarabel at its default tolerances: ~1e-6 on `u` where the active set changes). Its duals
//! and slacks identify the active set `𝒜` reliably, and for a strictly convex QP
//!
//! $$\min_U\ \tfrac12 U^\top H U + c^\top U\quad\text{s.t.}\quad G U \le w$$
//!
//! the KKT system of `𝒜` is linear and solved exactly:
//!
//! $$\lambda_{\mathcal A} = \big(G_{\mathcal A} H^{-1} G_{\mathcal A}^\top\big)^{-1}
//!   \big(G_{\mathcal A} U_\emptyset - w_{\mathcal A}\big),\qquad
//!   U = U_\emptyset - H^{-1} G_{\mathcal A}^\top \lambda_{\mathcal A},\qquad U_\emptyset = -H^{-1}c .$$
//!
//! The candidate is accepted only if it is primal feasible (`G_ℐ U ≤ w_ℐ`) and dual feasible
//! (`λ_𝒜 ≥ 0`): then it satisfies every KKT condition and is *the* optimum, exact to rounding.
//! When the check fails, a few primal–dual active-set corrections are tried (drop the most
//! negative multiplier, else add the most violated row); if none passes, the caller keeps the
//! interior-point answer. A candidate with a non-finite entry, or with any row (active ones
//! included) not within the primal tolerance, never passes: comparisons with NaN are false, so
//! the acceptance is tested in the form a NaN fails (`excess ≤ tol`, `λ ≥ −tol`), once more over
//! every row and multiplier before `Exact` is returned.

use crate::linalg::DMatrix;

/// Primal feasibility tolerance of the polish check: `G_i U − w_i ≤ tol · (1 + |w_i|) + s`,
/// `s` the [`rounding_slack`] of the candidate.
pub const POLISH_PRIMAL_TOL: f64 = 1e-9;
/// Rounding allowance per unit of `‖U_∅‖∞` ([`rounding_slack`]).
pub const ROUNDING_PER_SCALE: f64 = 256.0 * f64::EPSILON;

/// The rounding a row check of `U = U_∅ − H⁻¹G_𝒜ᵀλ` must allow: the sum cancels terms of the
/// size of `U_∅ = −H⁻¹c`, so `G_i U` carries an error of a few `ε·‖U_∅‖∞` however exact the
/// active set. With the relative tolerance alone, large errors (‖e‖ ≳ 10⁷, `U_∅ ~ 10¹⁰`) were
/// never verified and fell to the interior-point solver, which called the box "infeasible"
/// (issue 13). `ROUNDING_PER_SCALE · ‖u_free‖∞`.
pub fn rounding_slack(u_free: &[f64]) -> f64 {
    ROUNDING_PER_SCALE * u_free.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

/// True when every row has one entry (an input box) and the box is not empty: such a QP is
/// always feasible, whatever a solver reports.
pub(crate) fn box_only_feasible(rows: &[Row], w: &[f64]) -> bool {
    rows.iter().all(|r| r.len == 1 && r.val[0] != 0.0)
        && rows.iter().zip(w).all(|(r, &wr)| {
            // Every opposite row on the same entry leaves room: `lo ≤ hi`.
            let (i, v) = (r.idx[0], r.val[0]);
            rows.iter().zip(w).all(|(q, &wq)| {
                q.idx[0] != i || q.val[0].signum() == v.signum() || {
                    let (hi, lo) = if v > 0.0 { (wr / v, wq / q.val[0]) } else { (wq / q.val[0], wr / v) };
                    lo <= hi
                }
            })
        })
}

/// Whether row `row` holds at `u` within the primal tolerance and `slack`, in a form NaN fails.
#[inline]
pub(crate) fn row_holds(row: &Row, u: &[f64], wi: f64, slack: f64) -> bool {
    (row.dot(u) - wi - slack) / (1.0 + wi.abs()) <= POLISH_PRIMAL_TOL
}

/// Moves each entry of `u` onto the bound of every single-entry row it exceeds (the input
/// box): after a verified solve only rounding (within the [`rounding_slack`]) can put it
/// there, and an answer exactly inside the box is what the caller applies.
pub(crate) fn clip_to_box(rows: &[Row], w: &[f64], u: &mut [f64]) {
    for (row, &wi) in rows.iter().zip(w) {
        if row.len == 1 && row.val[0] != 0.0 {
            let (i, v) = (row.idx[0], row.val[0]);
            let bound = wi / v;
            if v > 0.0 && u[i] > bound || v < 0.0 && u[i] < bound {
                u[i] = bound;
            }
        }
    }
}
/// Dual feasibility tolerance of the polish check: `λ_a ≥ −tol · (1 + ‖c‖_∞)`.
pub const POLISH_DUAL_TOL: f64 = 1e-9;
/// Active-set corrections tried after the first candidate fails its check.
pub const POLISH_MAX_CORRECTIONS: usize = 4;

/// One inequality row `Σ val_k U_{idx_k} ≤ w` with one or two nonzeros (input bounds have one,
/// input-rate bounds `±(u_k − u_{k−1})` two).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Column indices of the nonzeros (only the first `len` are used).
    pub idx: [usize; 2],
    /// Values of the nonzeros.
    pub val: [f64; 2],
    /// Number of nonzeros (1 or 2).
    pub len: usize,
}

impl Row {
    /// The row `v · U_i`.
    pub fn single(i: usize, v: f64) -> Self {
        Self { idx: [i, i], val: [v, 0.0], len: 1 }
    }

    /// The row `vi · U_i + vj · U_j` (`i ≠ j`).
    pub fn pair(i: usize, vi: f64, j: usize, vj: f64) -> Self {
        Self { idx: [i, j], val: [vi, vj], len: 2 }
    }

    /// The nonzeros as `(index, value)` pairs.
    #[inline]
    pub fn entries(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.idx.iter().copied().zip(self.val.iter().copied()).take(self.len)
    }

    /// `G_i · u`.
    #[inline]
    pub fn dot(&self, u: &[f64]) -> f64 {
        self.entries().map(|(i, v)| v * u[i]).sum()
    }
}

/// Outcome of [`Polisher::polish`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PolishOutcome {
    /// A KKT point was found: [`Polisher::solution`] is the exact optimum.
    Exact {
        /// Active-set corrections needed after the first candidate (0: the guess was right).
        corrections: usize,
    },
    /// More active rows than variables, or `G_𝒜 H⁻¹ G_𝒜ᵀ` singular (LICQ fails).
    Degenerate,
    /// No candidate passed the feasibility checks within [`POLISH_MAX_CORRECTIONS`], or the
    /// candidate was not finite (data too large or a Hessian too ill-conditioned for the KKT
    /// solve).
    NotVerified,
    /// The data do not match the workspace (sizes, row indices); nothing was computed.
    InvalidInput,
}

/// Workspace of the polish step for `n` variables and `m` rows; [`Polisher::polish`] does not
/// allocate.
#[derive(Debug, Clone)]
pub struct Polisher {
    n: usize,
    active: Vec<usize>,
    is_active: Vec<bool>,
    /// `H⁻¹ G_𝒜ᵀ`, `n × |𝒜|` column-major (capacity `n × n`).
    hg: Vec<f64>,
    /// `G_𝒜 H⁻¹ G_𝒜ᵀ` and its factor, `|𝒜| × |𝒜|`.
    mm: Vec<f64>,
    lambda: Vec<f64>,
    u_free: Vec<f64>,
    u: Vec<f64>,
}

impl Polisher {
    /// A workspace for `n` variables and `m` inequality rows.
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            n,
            active: Vec::with_capacity(m),
            is_active: vec![false; m],
            hg: vec![0.0; n * n],
            mm: vec![0.0; n * n],
            lambda: vec![0.0; n],
            u_free: vec![0.0; n],
            u: vec![0.0; n],
        }
    }

    /// The polished minimiser (valid after [`PolishOutcome::Exact`]).
    pub fn solution(&self) -> &[f64] {
        &self.u
    }

    /// The active rows of the last candidate, sorted (valid after [`PolishOutcome::Exact`]).
    pub fn active_set(&self) -> &[usize] {
        &self.active
    }

    /// The multipliers `λ_𝒜 ≥ 0` of [`Polisher::active_set`], in the same order.
    pub fn multipliers(&self) -> &[f64] {
        &self.lambda[..self.active.len()]
    }

    /// Solves the KKT system of the active set `guess` (row `i` active when `guess(i)`) of
    /// `min ½ UᵀHU + cᵀU s.t. rows·U ≤ w`, given `h_inv = H⁻¹`, and verifies it (module docs),
    /// with up to [`POLISH_MAX_CORRECTIONS`] corrections.
    pub fn polish(
        &mut self,
        h_inv: &DMatrix<f64>,
        c: &[f64],
        rows: &[Row],
        w: &[f64],
        guess: impl Fn(usize) -> bool,
    ) -> PolishOutcome {
        self.polish_with(h_inv, c, rows, w, guess, POLISH_MAX_CORRECTIONS)
    }

    /// [`Polisher::polish`] with up to `max_corrections` active-set corrections (0: only the
    /// guess is solved and checked).
    pub fn polish_with(
        &mut self,
        h_inv: &DMatrix<f64>,
        c: &[f64],
        rows: &[Row],
        w: &[f64],
        guess: impl Fn(usize) -> bool,
        max_corrections: usize,
    ) -> PolishOutcome {
        let n = self.n;
        let m = self.is_active.len();
        let rows_ok = rows.iter().all(|r| r.len >= 1 && r.len <= 2 && r.entries().all(|(j, _)| j < n));
        if h_inv.nrows() != n
            || h_inv.ncols() != n
            || c.len() != n
            || rows.len() != m
            || w.len() != m
            || !rows_ok
        {
            return PolishOutcome::InvalidInput;
        }
        let h = h_inv.as_slice();
        // u_free = −H⁻¹ c, column by column (contiguous).
        self.u_free.fill(0.0);
        for (k, &ck) in c.iter().enumerate() {
            for (ui, hk) in self.u_free.iter_mut().zip(&h[k * n..(k + 1) * n]) {
                *ui -= ck * hk;
            }
        }
        self.active.clear();
        for (i, flag) in self.is_active.iter_mut().enumerate() {
            *flag = guess(i);
            if *flag {
                self.active.push(i);
            }
        }
        let c_scale = 1.0 + c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let slack = rounding_slack(&self.u_free);
        for corrections in 0..=max_corrections {
            if !self.solve_active(h, rows, w) {
                return PolishOutcome::Degenerate;
            }
            let ma = self.active.len();
            let (mut worst_dual, mut worst_dual_at) = (-POLISH_DUAL_TOL * c_scale, None);
            for a in 0..ma {
                if self.lambda[a] < worst_dual {
                    (worst_dual, worst_dual_at) = (self.lambda[a], Some(a));
                }
            }
            let (mut worst_primal, mut worst_primal_at) = (0.0, None);
            for (i, row) in rows.iter().enumerate() {
                if !self.is_active[i] {
                    let excess = (row.dot(&self.u) - w[i] - slack) / (1.0 + w[i].abs());
                    if excess > POLISH_PRIMAL_TOL && excess > worst_primal {
                        (worst_primal, worst_primal_at) = (excess, Some(i));
                    }
                }
            }
            match (worst_dual_at, worst_primal_at) {
                (None, None) => {
                    return if self.verified(rows, w, c_scale, slack) {
                        clip_to_box(rows, w, &mut self.u);
                        PolishOutcome::Exact { corrections }
                    } else {
                        PolishOutcome::NotVerified
                    };
                }
                (Some(a), _) => {
                    let i = self.active.remove(a);
                    self.is_active[i] = false;
                }
                (None, Some(i)) => {
                    let at = self.active.partition_point(|&r| r < i);
                    self.active.insert(at, i);
                    self.is_active[i] = true;
                }
            }
        }
        PolishOutcome::NotVerified
    }

    /// The whole acceptance test in a form NaN fails: every entry of `u` and `λ_𝒜` finite,
    /// every multiplier `≥ −tol·c_scale` and every row (active ones included) within the
    /// primal tolerance and `slack`.
    fn verified(&self, rows: &[Row], w: &[f64], c_scale: f64, slack: f64) -> bool {
        let ma = self.active.len();
        self.u.iter().all(|v| v.is_finite())
            && self.lambda[..ma].iter().all(|&l| l.is_finite() && l >= -POLISH_DUAL_TOL * c_scale)
            && rows.iter().zip(w).all(|(row, &wi)| row_holds(row, &self.u, wi, slack))
    }

    /// Fills `u`, `lambda` for the current active set; `false` when degenerate.
    fn solve_active(&mut self, h: &[f64], rows: &[Row], w: &[f64]) -> bool {
        let n = self.n;
        let ma = self.active.len();
        if ma > n {
            return false;
        }
        for (a, &r) in self.active.iter().enumerate() {
            let col = &mut self.hg[a * n..(a + 1) * n];
            col.fill(0.0);
            for (j, v) in rows[r].entries() {
                for (i, ci) in col.iter_mut().enumerate() {
                    *ci += v * h[i + j * n];
                }
            }
        }
        for b in 0..ma {
            for (a, &r) in self.active.iter().enumerate() {
                self.mm[a + b * ma] = rows[r].entries().map(|(j, v)| v * self.hg[j + b * n]).sum();
            }
        }
        if !crate::dense::cholesky_in_place(&mut self.mm[..ma * ma], ma, 1e-12) {
            return false;
        }
        for (a, &r) in self.active.iter().enumerate() {
            self.lambda[a] = rows[r].dot(&self.u_free) - w[r];
        }
        crate::dense::cholesky_solve(&self.mm[..ma * ma], ma, &mut self.lambda[..ma]);
        self.u.copy_from_slice(&self.u_free);
        for a in 0..ma {
            let la = self.lambda[a];
            for (ui, hi) in self.u.iter_mut().zip(&self.hg[a * n..(a + 1) * n]) {
                *ui -= la * hi;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The box QP of the test below, `n` variables in `[−1, 1]`.
    fn unit_box(n: usize) -> (Vec<Row>, Vec<f64>) {
        let rows = (0..n).map(|i| Row::single(i, 1.0)).chain((0..n).map(|i| Row::single(i, -1.0))).collect();
        (rows, vec![1.0; 2 * n])
    }

    /// A candidate that is not finite, or that only looks feasible because a comparison with
    /// NaN is false, is never accepted (issue: a hot start once returned NaN as "solved").
    #[test]
    fn non_finite_or_overflowing_candidates_are_never_exact() {
        let n = 2;
        let (rows, w) = unit_box(n);
        let mut p = Polisher::new(n, 2 * n);
        let guesses: [&dyn Fn(usize) -> bool; 3] = [&|_| false, &|i| i == 0, &|i| i == 0 || i == n + 1];
        for guess in guesses {
            // NaN and overflowing linear terms; an overflowing inverse Hessian.
            for (c, scale) in
                [([f64::NAN, 0.0], 1.0), ([1e308, -1e308], 1.0), ([0.3, -0.2], 1e308), ([1e200, 1.0], 1e200)]
            {
                let h_inv = DMatrix::identity(n, n) * scale;
                let out = p.polish(&h_inv, &c, &rows, &w, guess);
                if let PolishOutcome::Exact { .. } = out {
                    assert!(
                        p.solution().iter().all(|v| v.is_finite() && v.abs() <= 1.0 + 1e-9),
                        "{c:?} {scale}"
                    );
                }
            }
        }
        // The same workspace still finds the clip of an ordinary target exactly afterwards.
        let h_inv = DMatrix::identity(n, n);
        let out = p.polish(&h_inv, &[-5.0, 5.0], &rows, &w, |i| i == 0 || i == n + 1);
        assert_eq!(out, PolishOutcome::Exact { corrections: 0 });
        assert_eq!(p.solution(), &[1.0, -1.0]);
    }

    /// `min ½|U − t|²` over the box `[lo, hi]`: the answer is the clip of `t`.
    #[test]
    fn identity_hessian_box_qp_is_the_clip_even_from_a_wrong_guess() {
        let n = 6;
        let t: [f64; 6] = [0.3, -2.0, 1.7, 0.0, 0.99, -1.01];
        let c: Vec<f64> = t.iter().map(|v| -v).collect();
        let mut rows = Vec::new();
        let mut w = Vec::new();
        for i in 0..n {
            rows.push(Row::single(i, 1.0));
            w.push(1.0);
        }
        for i in 0..n {
            rows.push(Row::single(i, -1.0));
            w.push(1.0);
        }
        let h_inv = DMatrix::identity(n, n);
        let mut p = Polisher::new(n, 2 * n);
        // Right guess: row 2 (upper of U_2), rows n + 1, n + 5 (lower of U_1, U_5).
        let out = p.polish(&h_inv, &c, &rows, &w, |i| i == 2 || i == n + 1 || i == n + 5);
        assert_eq!(out, PolishOutcome::Exact { corrections: 0 });
        let want: Vec<f64> = t.iter().map(|v| v.clamp(-1.0, 1.0)).collect();
        for (a, b) in p.solution().iter().zip(&want) {
            assert!((a - b).abs() < 1e-15);
        }
        assert_eq!(p.active_set(), &[2, n + 1, n + 5]);
        for (l, want) in p.multipliers().iter().zip([0.7, 1.0, 0.01]) {
            assert!((l - want).abs() < 1e-15, "{l} vs {want}");
        }
        // Wrong guess (one extra, one missing): the corrections recover it.
        let out = p.polish(&h_inv, &c, &rows, &w, |i| i == 2 || i == 0);
        assert!(matches!(out, PolishOutcome::Exact { corrections } if corrections > 0));
        for (a, b) in p.solution().iter().zip(&want) {
            assert!((a - b).abs() < 1e-15);
        }
        // Contradictory rows on one variable (both bounds active): degenerate.
        let out = p.polish(&h_inv, &c, &rows, &w, |i| i == 0 || i == n);
        assert_eq!(out, PolishOutcome::Degenerate);
        // Mismatched sizes are refused, not a panic.
        assert_eq!(p.polish(&h_inv, &c[1..], &rows, &w, |_| false), PolishOutcome::InvalidInput);
        assert_eq!(p.polish(&h_inv, &c, &rows[1..], &w[1..], |_| false), PolishOutcome::InvalidInput);
    }
}
