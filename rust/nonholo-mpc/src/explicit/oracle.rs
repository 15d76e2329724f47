//! The exact QP oracle of the mpQP builder (spec `mpc-apf.md` §10.2): a primal active-set
//! method for the box-constrained condensed QP
//!
//! $$\min_U\ \tfrac12 U^\top H U + x^\top F U \quad\text{s.t.}\quad \underline u \le U_i \le \overline u,$$
//!
//! with `H ≻ 0`. Every iterate minimises the cost exactly (Cholesky solve) on the face fixed by
//! the working set, so the final active set is identified combinatorially, not to a first-order
//! solver's tolerance. The multipliers follow from the KKT condition `H U + Fᵀx + Gᵀλ = 0`
//! with `G = [I; −I]`: `λ_i = −∇_i` for an upper bound (row `i`), `λ_{n+i} = ∇_i` for a lower
//! bound (row `n + i`).

use crate::condensed::CondensedQp;
use crate::linalg::{DMatrix, DVector};

/// A multiplier above this is *strongly* active (spec §10.4).
pub const STRONGLY_ACTIVE: f64 = 1e-12;
/// A bound is released when its multiplier is below `−RELEASE_TOL` (rounding-level slack).
const RELEASE_TOL: f64 = 1e-14;

/// Why the oracle failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpError {
    /// `x` has the wrong length or a NaN/∞ entry.
    BadParameter,
    /// `H` (or a principal submatrix) is not numerically positive definite.
    NotPositiveDefinite,
    /// The active-set iteration did not terminate within its cap (never observed).
    IterationLimit,
}

impl core::fmt::Display for QpError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::BadParameter => write!(f, "x: wrong length or non-finite"),
            Self::NotPositiveDefinite => write!(f, "H: not positive definite"),
            Self::IterationLimit => write!(f, "active-set iteration cap reached"),
        }
    }
}

impl std::error::Error for QpError {}

/// Where a variable sits in the working set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Free,
    Upper,
    Lower,
}

/// The optimum of the box QP at one parameter `x`.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxQpSolution {
    /// The minimiser `U*` (`2N`), variables at a bound hold the bound value exactly.
    pub u: DVector<f64>,
    /// Strongly active constraint rows (sorted; row `i < n` = upper bound of `U_i`, row `n + i`
    /// = lower bound), the active set `A(x)` of spec §10.2.
    pub active: Vec<usize>,
    /// Rows at a bound with a multiplier `≤ 1e-12` (weakly active: dual degeneracy).
    pub weakly_active: Vec<usize>,
    /// Multipliers of `active`, same order (all `> 1e-12`).
    pub multipliers: Vec<f64>,
    /// `½ Uᵀ H U + xᵀ F U` (without the `½ xᵀ Y x` term).
    pub cost: f64,
    /// Active-set iterations used.
    pub iterations: usize,
}

/// The exact box-QP solver for one condensed problem (`H`, `F`, bounds).
#[derive(Debug, Clone)]
pub struct ExactBoxQp {
    h: DMatrix<f64>,
    ft: DMatrix<f64>,
    lb: DVector<f64>,
    ub: DVector<f64>,
    chol: nalgebra::Cholesky<f64, nalgebra::Dyn>,
}

impl ExactBoxQp {
    /// Takes `H`, `F` and the bounds from `qp` (`w = [ū…; −u̲…]`, spec §9.2).
    ///
    /// # Errors
    /// [`QpError::NotPositiveDefinite`] if `H` has no Cholesky factor.
    pub fn new(qp: &CondensedQp) -> Result<Self, QpError> {
        let n = qp.h.nrows();
        let ub = DVector::from_fn(n, |i, _| qp.w[i]);
        let lb = DVector::from_fn(n, |i, _| -qp.w[n + i]);
        let chol = qp.h.clone().cholesky().ok_or(QpError::NotPositiveDefinite)?;
        Ok(Self { h: qp.h.clone(), ft: qp.f.transpose(), lb, ub, chol })
    }

    /// Number of decision variables `2N`.
    pub fn n_vars(&self) -> usize {
        self.h.nrows()
    }

    /// Number of parameters (`3`).
    pub fn n_params(&self) -> usize {
        self.ft.ncols()
    }

    /// `H`.
    pub fn hessian(&self) -> &DMatrix<f64> {
        &self.h
    }

    /// `Fᵀ` (`2N × 3`).
    pub fn f_transpose(&self) -> &DMatrix<f64> {
        &self.ft
    }

    /// Lower bounds of `U`.
    pub fn lower(&self) -> &DVector<f64> {
        &self.lb
    }

    /// Upper bounds of `U`.
    pub fn upper(&self) -> &DVector<f64> {
        &self.ub
    }

    /// Solves the QP at parameter `x` (primal active set, exact face minimisers).
    ///
    /// # Errors
    /// [`QpError`] for a bad `x`, a singular face or the iteration cap.
    pub fn solve(&self, x: &[f64]) -> Result<BoxQpSolution, QpError> {
        let n = self.n_vars();
        if x.len() != self.n_params() || x.iter().any(|v| !v.is_finite()) {
            return Err(QpError::BadParameter);
        }
        let c = &self.ft * DVector::from_column_slice(x);
        // Start: the unconstrained minimiser clipped into the box (feasible).
        let mut u = -self.chol.solve(&c);
        let mut side = vec![Side::Free; n];
        for i in 0..n {
            if u[i] >= self.ub[i] {
                u[i] = self.ub[i];
                side[i] = Side::Upper;
            } else if u[i] <= self.lb[i] {
                u[i] = self.lb[i];
                side[i] = Side::Lower;
            }
        }
        let max_iter = 20 * n + 50;
        for it in 1..=max_iter {
            let free: Vec<usize> = (0..n).filter(|&i| side[i] == Side::Free).collect();
            // Face minimiser: H_ff U_f = −(c_f + H_fW U_W).
            let target = if free.is_empty() {
                DVector::zeros(0)
            } else {
                let hff = DMatrix::from_fn(free.len(), free.len(), |a, b| self.h[(free[a], free[b])]);
                let rhs = DVector::from_fn(free.len(), |a, _| {
                    let i = free[a];
                    -(c[i]
                        + (0..n)
                            .filter(|&j| side[j] != Side::Free)
                            .map(|j| self.h[(i, j)] * u[j])
                            .sum::<f64>())
                });
                hff.cholesky().ok_or(QpError::NotPositiveDefinite)?.solve(&rhs)
            };
            // Longest feasible step towards it (Bland-like: lowest index on ties).
            let mut alpha = 1.0;
            let mut block: Option<(usize, Side)> = None;
            for (a, &i) in free.iter().enumerate() {
                let p = target[a] - u[i];
                if target[a] > self.ub[i] {
                    let s = (self.ub[i] - u[i]) / p;
                    if s < alpha {
                        alpha = s;
                        block = Some((i, Side::Upper));
                    }
                } else if target[a] < self.lb[i] {
                    let s = (self.lb[i] - u[i]) / p;
                    if s < alpha {
                        alpha = s;
                        block = Some((i, Side::Lower));
                    }
                }
            }
            if let Some((j, s)) = block {
                let alpha = alpha.max(0.0);
                for (a, &i) in free.iter().enumerate() {
                    u[i] += alpha * (target[a] - u[i]);
                    u[i] = u[i].clamp(self.lb[i], self.ub[i]);
                }
                side[j] = s;
                u[j] = if s == Side::Upper { self.ub[j] } else { self.lb[j] };
                continue;
            }
            for (a, &i) in free.iter().enumerate() {
                u[i] = target[a];
            }
            // Multipliers of the working set; release the most negative one.
            let grad = &self.h * &u + &c;
            let mut worst: Option<(usize, f64)> = None;
            for i in 0..n {
                let lam = match side[i] {
                    Side::Free => continue,
                    Side::Upper => -grad[i],
                    Side::Lower => grad[i],
                };
                if lam < -RELEASE_TOL && worst.is_none_or(|(_, w)| lam < w) {
                    worst = Some((i, lam));
                }
            }
            if let Some((i, _)) = worst {
                side[i] = Side::Free;
                continue;
            }
            let mut rows: Vec<(usize, f64)> = Vec::new();
            let mut weak = Vec::new();
            for i in 0..n {
                let (row, lam) = match side[i] {
                    Side::Free => continue,
                    Side::Upper => (i, -grad[i]),
                    Side::Lower => (n + i, grad[i]),
                };
                if lam > STRONGLY_ACTIVE {
                    rows.push((row, lam));
                } else {
                    weak.push(row);
                }
            }
            rows.sort_by_key(|r| r.0);
            weak.sort_unstable();
            let cost = 0.5 * u.dot(&(&self.h * &u)) + c.dot(&u);
            return Ok(BoxQpSolution {
                active: rows.iter().map(|r| r.0).collect(),
                multipliers: rows.iter().map(|r| r.1).collect(),
                weakly_active: weak,
                u,
                cost,
                iterations: it,
            });
        }
        Err(QpError::IterationLimit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::condensed::MpcWeights;
    use crate::error_model::{discretize, Discretization};

    fn qp() -> CondensedQp {
        let (a, b) = discretize(0.45, -0.3, 0.02, Discretization::Euler);
        CondensedQp::new(&a, &b, &MpcWeights::default()).unwrap()
    }

    /// KKT: stationarity with the returned multipliers, primal feasibility, complementarity and
    /// dual feasibility. For a strictly convex QP these certify the unique global optimum.
    fn assert_kkt(cq: &CondensedQp, o: &ExactBoxQp, x: &[f64], s: &BoxQpSolution) {
        let n = o.n_vars();
        let mut lam = DVector::<f64>::zeros(2 * n);
        for (r, l) in s.active.iter().zip(&s.multipliers) {
            lam[*r] = *l;
        }
        let xv = DVector::from_column_slice(x);
        let station = &cq.h * &s.u + cq.f.transpose() * &xv + cq.g.transpose() * &lam;
        assert!(station.amax() < 1e-11, "stationarity {}", station.amax());
        let slack = &cq.w - &cq.g * &s.u;
        for r in 0..2 * n {
            assert!(slack[r] >= -1e-15, "row {r} violated");
            if lam[r] > 0.0 {
                assert!(slack[r].abs() < 1e-15, "complementarity row {r}");
            }
        }
        assert!(s.multipliers.iter().all(|l| *l > STRONGLY_ACTIVE));
    }

    #[test]
    fn satisfies_kkt_and_beats_every_feasible_perturbation() {
        let cq = qp();
        let o = ExactBoxQp::new(&cq).unwrap();
        let mut rng = nonholo::math::SplitMix64::new(1);
        let mut uniform = || rng.uniform();
        let mut constrained = 0;
        for _ in 0..300 {
            // Beyond the explored box as well, so that many bounds bind.
            let x = [6.0 * uniform() - 3.0, 6.0 * uniform() - 3.0, 4.0 * uniform() - 2.0];
            let s = o.solve(&x).unwrap();
            assert_kkt(&cq, &o, &x, &s);
            constrained += usize::from(!s.active.is_empty());
            // Feasible perturbations never lower the cost.
            for k in 0..20 {
                let mut up = s.u.clone();
                up[k] = (up[k] + 1e-4 * (uniform() - 0.5)).clamp(o.lower()[k], o.upper()[k]);
                let cost = 0.5 * up.dot(&(&cq.h * &up))
                    + (cq.f.transpose() * DVector::from_column_slice(&x)).dot(&up);
                assert!(cost >= s.cost - 1e-14);
            }
        }
        assert!(constrained > 100, "{constrained}");
    }

    #[test]
    fn spec_point_has_the_spec_active_set() {
        // §10.3: at e = (0.3, 0.3, 0), A = {20, 22, 24, 26}, u₀ = (−0.15, −0.05125).
        let o = ExactBoxQp::new(&qp()).unwrap();
        let s = o.solve(&[0.3, 0.3, 0.0]).unwrap();
        assert_eq!(s.active, vec![20, 22, 24, 26]);
        assert!((s.u[0] + 0.15).abs() < 1e-15 && (s.u[1] + 0.05125).abs() < 1e-5, "{}", s.u[1]);
        assert!(o.solve(&[0.0, 0.0, 0.0]).unwrap().active.is_empty());
        assert_eq!(o.solve(&[f64::NAN, 0.0, 0.0]), Err(QpError::BadParameter));
        assert_eq!(o.solve(&[0.0, 0.0]), Err(QpError::BadParameter));
    }
}
