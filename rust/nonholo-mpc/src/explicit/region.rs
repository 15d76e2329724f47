//! Critical regions of the box-constrained mpQP (spec `mpc-apf.md` §10.1): the affine law of an
//! active set from the KKT conditions, the half-space rows of its region, Chebyshev balls,
//! redundancy removal and facet centres (§10.2).
//!
//! For an active set `A` (fixed variables `U_W = b_W` at their bounds, free variables `f`) the
//! KKT conditions give
//!
//! $$U_f(x) = -H_{ff}^{-1}\big(F_f^\top x + H_{fW} b_W\big),\qquad
//!   \nabla(x) = H U(x) + F^\top x,\qquad \lambda_i = \mp\nabla_i(x)\ \ (i\in A),$$
//!
//! the same affine maps as `λ_A = −(G_A H⁻¹ G_Aᵀ)⁻¹(w_A + S_A x)` of §10.1, computed on the
//! free block (better conditioned than forming `H⁻¹`). The region is
//! `{x ∈ X : u̲ ≤ U_f(x) ≤ ū (primal), λ_A(x) ≥ 0 (dual)}`.

use super::lp::{maximize, LpOutcome};
use super::oracle::ExactBoxQp;
use crate::linalg::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Parameter dimension of the unicycle error model.
pub const NP: usize = crate::condensed::NX;

/// Where a half-space row of a critical region comes from (spec §10.2 tags).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RowTag {
    /// Primal feasibility of an inactive constraint row (index into `G`).
    Primal(usize),
    /// Dual feasibility `λ ≥ 0` of an active constraint row (index into `G`).
    Dual(usize),
    /// A face of the parameter box: `i < 3` is `x_i ≤ hi_i`, `3 + i` is `−x_i ≤ −lo_i`.
    Box(usize),
}

/// One half-space `a·x ≤ b` with `‖a‖ = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfSpace {
    /// Unit outward normal.
    pub a: [f64; NP],
    /// Offset.
    pub b: f64,
    /// Origin of the row.
    pub tag: RowTag,
}

impl HalfSpace {
    /// `a·x − b` (positive outside).
    pub fn violation(&self, x: &[f64; NP]) -> f64 {
        self.a[0] * x[0] + self.a[1] * x[1] + self.a[2] * x[2] - self.b
    }
}

/// The affine optimiser of one active set: `U(x) = K x + k` and the gradient
/// `∇(x) = (H K + Fᵀ) x + H k`.
#[derive(Debug, Clone)]
pub struct AffineLaw {
    /// `K` (`2N × 3`).
    pub gain: DMatrix<f64>,
    /// `k` (`2N`).
    pub offset: DVector<f64>,
    grad_gain: DMatrix<f64>,
    grad_offset: DVector<f64>,
}

/// The parameter box `X = [lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamBox {
    /// Lower corner.
    pub lo: [f64; NP],
    /// Upper corner.
    pub hi: [f64; NP],
}

impl ParamBox {
    /// Componentwise membership.
    pub fn contains(&self, x: &[f64; NP]) -> bool {
        (0..NP).all(|i| x[i] >= self.lo[i] && x[i] <= self.hi[i])
    }

    /// Clips `x` into the box.
    pub fn clip(&self, x: &[f64; NP]) -> [f64; NP] {
        core::array::from_fn(|i| x[i].clamp(self.lo[i], self.hi[i]))
    }

    fn rows(&self) -> impl Iterator<Item = HalfSpace> + '_ {
        (0..NP).flat_map(move |i| {
            let mut e = [0.0; NP];
            e[i] = 1.0;
            let up = HalfSpace { a: e, b: self.hi[i], tag: RowTag::Box(i) };
            e[i] = -1.0;
            let down = HalfSpace { a: e, b: -self.lo[i], tag: RowTag::Box(NP + i) };
            [up, down]
        })
    }

    /// Loose lower bounds of the LP variables (the box rows hold `x`; a margin beyond the
    /// `+1` relaxation of the redundancy test keeps the bounds inactive).
    fn lp_lower(&self) -> [f64; NP] {
        core::array::from_fn(|i| self.lo[i] - 2.0 - (self.hi[i] - self.lo[i]))
    }

    fn diameter(&self) -> f64 {
        (0..NP).map(|i| (self.hi[i] - self.lo[i]).powi(2)).sum::<f64>().sqrt()
    }
}

/// The affine law of active set `active` (sorted rows of `G`).
///
/// # Errors
/// `None` if the free block of `H` is not positive definite (cannot happen for `H ≻ 0`), or an
/// active set holds both bounds of one variable.
pub fn affine_law(qp: &ExactBoxQp, active: &[usize]) -> Option<AffineLaw> {
    let n = qp.n_vars();
    let h = qp.hessian();
    let ft = qp.f_transpose();
    let mut fixed: Vec<Option<f64>> = vec![None; n];
    for &r in active {
        let (i, v) = if r < n { (r, qp.upper()[r]) } else { (r - n, qp.lower()[r - n]) };
        if fixed[i].is_some() {
            return None;
        }
        fixed[i] = Some(v);
    }
    let free: Vec<usize> = (0..n).filter(|&i| fixed[i].is_none()).collect();
    let mut gain = DMatrix::zeros(n, NP);
    let mut offset = DVector::zeros(n);
    for i in 0..n {
        if let Some(v) = fixed[i] {
            offset[i] = v;
        }
    }
    if !free.is_empty() {
        let hff = DMatrix::from_fn(free.len(), free.len(), |a, b| h[(free[a], free[b])]);
        let chol = hff.cholesky()?;
        let rhs_gain = DMatrix::from_fn(free.len(), NP, |a, j| -ft[(free[a], j)]);
        let rhs_off = DVector::from_fn(free.len(), |a, _| {
            let i = free[a];
            -(0..n).filter_map(|j| fixed[j].map(|v| h[(i, j)] * v)).sum::<f64>()
        });
        let kf = chol.solve(&rhs_gain);
        let cf = chol.solve(&rhs_off);
        for (a, &i) in free.iter().enumerate() {
            for j in 0..NP {
                gain[(i, j)] = kf[(a, j)];
            }
            offset[i] = cf[a];
        }
    }
    let grad_gain = h * &gain + ft;
    let grad_offset = h * &offset;
    Some(AffineLaw { gain, offset, grad_gain, grad_offset })
}

/// The raw rows of `CR_A`: primal rows of the free variables, dual rows of the active set and
/// the box rows, each normalised; `None` if a zero row has a negative offset (empty set).
pub fn region_rows(
    qp: &ExactBoxQp,
    active: &[usize],
    law: &AffineLaw,
    x_box: &ParamBox,
) -> Option<Vec<HalfSpace>> {
    let n = qp.n_vars();
    let mut fixed = vec![false; n];
    for &r in active {
        fixed[r % n] = true;
    }
    let mut rows = Vec::new();
    let mut push = |a: [f64; NP], b: f64, tag: RowTag| -> bool {
        let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if norm <= 1e-13 {
            return b >= -1e-13;
        }
        rows.push(HalfSpace { a: a.map(|v| v / norm), b: b / norm, tag });
        true
    };
    let row = |m: &DMatrix<f64>, i: usize| -> [f64; NP] { core::array::from_fn(|j| m[(i, j)]) };
    for i in (0..n).filter(|&i| !fixed[i]) {
        // Primal: K_i x + k_i ≤ ū_i and −K_i x − k_i ≤ −u̲_i.
        let k = row(&law.gain, i);
        if !push(k, qp.upper()[i] - law.offset[i], RowTag::Primal(i)) {
            return None;
        }
        if !push(k.map(|v| -v), law.offset[i] - qp.lower()[i], RowTag::Primal(n + i)) {
            return None;
        }
    }
    for &r in active {
        // Dual: λ_r ≥ 0 with λ = −∇_i (upper bound) or ∇_i (lower bound).
        let i = r % n;
        let g = row(&law.grad_gain, i);
        let ok = if r < n {
            push(g, -law.grad_offset[i], RowTag::Dual(r))
        } else {
            push(g.map(|v| -v), law.grad_offset[i], RowTag::Dual(r))
        };
        if !ok {
            return None;
        }
    }
    rows.extend(x_box.rows());
    Some(rows)
}

/// Chebyshev ball `max r s.t. a_i·x + r ≤ b_i` of unit rows: `(centre, radius)`, or `None` if the
/// set is empty.
pub fn chebyshev_ball(rows: &[HalfSpace], x_box: &ParamBox) -> Option<([f64; NP], f64)> {
    let coeffs: Vec<[f64; NP + 1]> = rows.iter().map(|r| [r.a[0], r.a[1], r.a[2], 1.0]).collect();
    let refs: Vec<&[f64]> = coeffs.iter().map(|c| c.as_slice()).collect();
    let b: Vec<f64> = rows.iter().map(|r| r.b).collect();
    let lo = x_box.lp_lower();
    let lower = [lo[0], lo[1], lo[2], -2.0 * x_box.diameter() - 1.0];
    match maximize(&[0.0, 0.0, 0.0, 1.0], &refs, &b, &lower) {
        LpOutcome::Optimal { z, value } if value >= 0.0 => Some(([z[0], z[1], z[2]], value)),
        _ => None,
    }
}

/// Chebyshev ball of facet `j` inside the hyperplane `a_j·x = b_j`, the other rows' radii scaled
/// by the norms of their normals projected onto the facet.
pub fn facet_ball(rows: &[HalfSpace], j: usize, x_box: &ParamBox) -> Option<([f64; NP], f64)> {
    let aj = rows[j].a;
    let mut coeffs: Vec<[f64; NP + 1]> = Vec::with_capacity(rows.len() + 1);
    let mut b = Vec::with_capacity(rows.len() + 1);
    for (i, r) in rows.iter().enumerate() {
        if i == j {
            continue;
        }
        let d = r.a[0] * aj[0] + r.a[1] * aj[1] + r.a[2] * aj[2];
        let p: [f64; NP] = core::array::from_fn(|k| r.a[k] - d * aj[k]);
        let pn = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        coeffs.push([r.a[0], r.a[1], r.a[2], if pn > 1e-12 { pn } else { 0.0 }]);
        b.push(r.b);
    }
    coeffs.push([aj[0], aj[1], aj[2], 0.0]);
    b.push(rows[j].b);
    coeffs.push([-aj[0], -aj[1], -aj[2], 0.0]);
    b.push(-rows[j].b);
    let refs: Vec<&[f64]> = coeffs.iter().map(|c| c.as_slice()).collect();
    let lo = x_box.lp_lower();
    let lower = [lo[0], lo[1], lo[2], -2.0 * x_box.diameter() - 1.0];
    match maximize(&[0.0, 0.0, 0.0, 1.0], &refs, &b, &lower) {
        LpOutcome::Optimal { z, value } => Some(([z[0], z[1], z[2]], value)),
        _ => None,
    }
}

/// Removes redundant rows (spec §10.2): (a) the quick box filter drops non-box rows satisfied
/// over the whole box; (b) each remaining row is kept iff maximising `a_i·x` over the other kept
/// rows with row `i` relaxed by `+1` exceeds `b_i + tol_red`. Returns the LP count.
pub fn remove_redundant(rows: &mut Vec<HalfSpace>, x_box: &ParamBox, tol_red: f64) -> usize {
    let c: [f64; NP] = core::array::from_fn(|i| 0.5 * (x_box.lo[i] + x_box.hi[i]));
    let h: [f64; NP] = core::array::from_fn(|i| 0.5 * (x_box.hi[i] - x_box.lo[i]));
    rows.retain(|r| {
        matches!(r.tag, RowTag::Box(_))
            || (0..NP).map(|i| r.a[i] * c[i] + r.a[i].abs() * h[i]).sum::<f64>() > r.b
    });
    let lower = x_box.lp_lower();
    let mut lps = 0;
    let mut i = 0;
    while i < rows.len() {
        let coeffs: Vec<&[f64]> = rows.iter().map(|r| r.a.as_slice()).collect();
        let b: Vec<f64> =
            rows.iter().enumerate().map(|(k, r)| if k == i { r.b + 1.0 } else { r.b }).collect();
        lps += 1;
        let redundant = match maximize(&rows[i].a, &coeffs, &b, &lower) {
            LpOutcome::Optimal { value, .. } => value <= rows[i].b + tol_red,
            // Empty without row i (cannot happen for a full-dimensional region): keep it.
            _ => false,
        };
        if redundant {
            rows.remove(i);
        } else {
            i += 1;
        }
    }
    lps
}

/// The axis-aligned bounding box of `{a_i·x ≤ b_i + slack}` (6 LPs), or `None` if empty.
pub fn bounding_box(rows: &[HalfSpace], x_box: &ParamBox, slack: f64) -> Option<([f64; NP], [f64; NP])> {
    let coeffs: Vec<&[f64]> = rows.iter().map(|r| r.a.as_slice()).collect();
    let b: Vec<f64> = rows.iter().map(|r| r.b + slack).collect();
    let lower = x_box.lp_lower();
    let mut lo = [0.0; NP];
    let mut hi = [0.0; NP];
    for i in 0..NP {
        for (sign, out) in [(1.0, &mut hi), (-1.0, &mut lo)] {
            let mut c = [0.0; NP];
            c[i] = sign;
            match maximize(&c, &coeffs, &b, &lower) {
                LpOutcome::Optimal { value, .. } => out[i] = sign * value,
                _ => return None,
            }
        }
    }
    Some((lo, hi))
}
