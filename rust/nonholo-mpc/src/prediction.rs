//! The condensed QP of spec `mpc-apf.md` §9.2 for a *time-varying* model sequence
//! `e_{k+1} = A_k e_k + B_k u_k` (§11.3 option 2), built in place in `O(N²)` so the online MPC
//! can re-linearise every step without allocating. For `A_k ≡ A, B_k ≡ B` it equals
//! [`crate::condensed::CondensedQp`] (the tests check it to 1e-13).
//!
//! With the cost-to-go matrices `S_N = P`, `S_m = Q + A_mᵀ S_{m+1} A_m` (`m = N−1 … 1`) and the
//! transition `Φ(i, j) = A_{i−1} ⋯ A_j` (`Φ(j, j) = I`), the blocks of
//! `J = ½ Uᵀ H U + xᵀ F U + ½ xᵀ Y x` are
//!
//! $$\tfrac12 H_{ii} = R + B_i^\top S_{i+1} B_i,\qquad
//!   \tfrac12 H_{ij} = B_i^\top S_{i+1}\,\Phi(i{+}1, j{+}1)\,B_j\ (i > j),$$
//! $$\tfrac12 F_{\cdot j} = \Phi(j{+}1, 0)^\top S_{j+1} B_j,\qquad
//!   \tfrac12 Y = Q + A_0^\top S_1 A_0 .$$
//!
//! Each block row `i` is one sweep of the row vector `V = B_iᵀ S_{i+1}` through
//! `V ← V A_j` (`j = i, …, 0`): the sweep's last value is `½ F_{·i}ᵀ`.

use crate::condensed::{MpcWeights, NU, NX};
use crate::dense::{cholesky_in_place, spd_inverse};
use crate::linalg::{DMatrix, SMatrix};
use nonholo::error::{Error, Result};

/// One stage of the prediction model: `e_{k+1} = A e_k + B u_k` (§8.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageModel {
    /// `A_k` (3 × 3).
    pub a: SMatrix<f64, NX, NX>,
    /// `B_k` (3 × 2).
    pub b: SMatrix<f64, NX, NU>,
}

/// Condensed QP data `H, F, Y` (and `H⁻¹`) of a model sequence, updated in place.
#[derive(Debug, Clone)]
pub struct Prediction {
    horizon: usize,
    /// Hessian `H` (`2N × 2N`, symmetric positive definite).
    pub h: DMatrix<f64>,
    /// Cross term `F` (`3 × 2N`): the gradient at `U = 0` is `Fᵀ x`.
    pub f: DMatrix<f64>,
    /// Constant term `Y` (`3 × 3`): `J(0; x) = ½ xᵀ Y x`.
    pub y: SMatrix<f64, NX, NX>,
    /// `H⁻¹` (the polish step reads its columns).
    pub h_inv: DMatrix<f64>,
    /// Cost-to-go `S_1 … S_N` (workspace).
    s: Vec<SMatrix<f64, NX, NX>>,
    /// Cholesky workspace.
    chol: DMatrix<f64>,
}

impl Prediction {
    /// Buffers for horizon `horizon` (≥ 1); the data are zero until [`Prediction::update`].
    pub fn new(horizon: usize) -> Self {
        let n = NU * horizon;
        Self {
            horizon,
            h: DMatrix::zeros(n, n),
            f: DMatrix::zeros(NX, n),
            y: SMatrix::zeros(),
            h_inv: DMatrix::zeros(n, n),
            s: vec![SMatrix::zeros(); horizon + 1],
            chol: DMatrix::zeros(n, n),
        }
    }

    /// The horizon `N`.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// Rebuilds `H, F, Y, H⁻¹` for `models` (`N` stages) and `weights` (their `q, r, p`; their
    /// horizon is not read). Does not allocate.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`"models"`) unless there are `N` models (nothing changed);
    /// [`Error::Singular`] (`"H"`) when `H` is not numerically positive definite (then `H, F, Y`
    /// are updated but `h_inv` is stale and must not be used).
    pub fn update(&mut self, models: &[StageModel], weights: &MpcWeights) -> Result<()> {
        let n = self.horizon;
        if models.len() != n {
            return Err(Error::InvalidParameter { field: "models", reason: "needs one model per stage" });
        }
        let q = SMatrix::<f64, NX, NX>::from_diagonal(&weights.q.into());
        let p = SMatrix::<f64, NX, NX>::from_diagonal(&weights.p.into());
        let r = SMatrix::<f64, NU, NU>::from_diagonal(&weights.r.into());
        // s[m] = S_m for m = 1..N (s[0] unused).
        self.s[n] = p;
        for m in (1..n).rev() {
            let a = &models[m].a;
            self.s[m] = q + a.transpose() * self.s[m + 1] * a;
        }
        self.y = (q + models[0].a.transpose() * self.s[1] * models[0].a) * 2.0;
        for i in 0..n {
            let bi = &models[i].b;
            let mut v: SMatrix<f64, NU, NX> = bi.transpose() * self.s[i + 1];
            let hii = (r + v * bi) * 2.0;
            self.h.fixed_view_mut::<NU, NU>(NU * i, NU * i).copy_from(&hii);
            v *= models[i].a;
            for j in (0..i).rev() {
                let hij = v * models[j].b * 2.0;
                self.h.fixed_view_mut::<NU, NU>(NU * i, NU * j).copy_from(&hij);
                self.h.fixed_view_mut::<NU, NU>(NU * j, NU * i).copy_from(&hij.transpose());
                v *= models[j].a;
            }
            self.f.fixed_view_mut::<NX, NU>(0, NU * i).copy_from(&(v.transpose() * 2.0));
        }
        self.chol.copy_from(&self.h);
        let dim = NU * n;
        if !cholesky_in_place(self.chol.as_mut_slice(), dim, 1e-13) {
            return Err(Error::Singular { what: "H" });
        }
        spd_inverse(self.chol.as_slice(), dim, self.h_inv.as_mut_slice());
        Ok(())
    }

    /// Writes the gradient at `U = 0`, `c = Fᵀ x`, into `c` (its first `min(len, 2N)` entries).
    pub fn gradient(&self, x: &SMatrix<f64, NX, 1>, c: &mut [f64]) {
        let len = c.len().min(self.f.ncols());
        let c = &mut c[..len];
        for (j, cj) in c.iter_mut().enumerate() {
            *cj = (0..NX).map(|i| self.f[(i, j)] * x[i]).sum();
        }
    }

    /// The cost `J = ½ Uᵀ H U + xᵀ F U + ½ xᵀ Y x` of input sequence `u` (`2N`) from error `x`;
    /// `+∞` when `u` has the wrong length.
    pub fn cost(&self, x: &SMatrix<f64, NX, 1>, u: &[f64]) -> f64 {
        let dim = NU * self.horizon;
        if u.len() != dim {
            return f64::INFINITY;
        }
        let mut quad = 0.0;
        for j in 0..dim {
            let hu: f64 = (0..dim).map(|i| self.h[(i, j)] * u[i]).sum();
            let fx: f64 = (0..NX).map(|i| self.f[(i, j)] * x[i]).sum();
            quad += u[j] * (0.5 * hu + fx);
        }
        quad + 0.5 * (x.transpose() * self.y * x)[(0, 0)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::condensed::CondensedQp;
    use crate::error_model::{discretize, Discretization};
    use crate::linalg::DVector;

    fn ltv_models(n: usize, disc: Discretization) -> Vec<StageModel> {
        (0..n)
            .map(|k| {
                let (a, b) = discretize(0.3 + 0.05 * k as f64, (0.4 * k as f64).sin(), 0.05, disc);
                StageModel { a, b }
            })
            .collect()
    }

    #[test]
    fn lti_sequence_equals_the_condensed_module() {
        for disc in [Discretization::Euler, Discretization::ZeroOrderHold] {
            for horizon in [1, 2, 10, 30] {
                let w = MpcWeights { horizon, ..MpcWeights::default() };
                let (a, b) = discretize(0.45, -0.3, 0.02, disc);
                let want = CondensedQp::new(&a, &b, &w).unwrap();
                let mut pred = Prediction::new(horizon);
                assert!(pred.update(&vec![StageModel { a, b }; horizon], &w).is_ok());
                assert!((&pred.h - &want.h).abs().max() < 1e-13);
                assert!((&pred.f - &want.f).abs().max() < 1e-13);
                let y = DMatrix::from_iterator(3, 3, pred.y.iter().copied());
                assert!((y - &want.y).abs().max() < 1e-12);
                let eye = &pred.h * &pred.h_inv;
                assert!((eye - DMatrix::identity(2 * horizon, 2 * horizon)).abs().max() < 1e-13);
            }
        }
    }

    #[test]
    fn ltv_cost_equals_the_rolled_out_cost() {
        // Independent of the recursion: simulate the LTV model and sum the stage costs.
        let horizon = 7;
        let w = MpcWeights { horizon, q: [1.0, 2.0, 0.5], r: [0.3, 0.7], ..MpcWeights::default() };
        let models = ltv_models(horizon, Discretization::ZeroOrderHold);
        let mut pred = Prediction::new(horizon);
        assert!(pred.update(&models, &w).is_ok());
        assert!(pred.update(&models[1..], &w).is_err());
        let rollout = |x: &SMatrix<f64, 3, 1>, u: &[f64]| {
            let mut e = *x;
            let mut j = 0.0;
            for (k, m) in models.iter().enumerate() {
                let uk = SMatrix::<f64, 2, 1>::new(u[2 * k], u[2 * k + 1]);
                j += (0..3).map(|i| w.q[i] * e[i] * e[i]).sum::<f64>()
                    + (0..2).map(|i| w.r[i] * uk[i] * uk[i]).sum::<f64>();
                e = m.a * e + m.b * uk;
            }
            j + (0..3).map(|i| w.p[i] * e[i] * e[i]).sum::<f64>()
        };
        for s in 0..10 {
            let x = SMatrix::<f64, 3, 1>::from_fn(|i, _| ((s * 3 + i) as f64 * 0.71).sin());
            let u: Vec<f64> = (0..2 * horizon).map(|i| ((s * 20 + i) as f64 * 0.13).cos() * 0.4).collect();
            let j = rollout(&x, &u);
            let got = pred.cost(&x, &u);
            assert!((got - j).abs() < 1e-12 * (1.0 + j.abs()), "{got} vs {j}");
            // The gradient H U + Fᵀx equals central differences of the rolled-out cost (exact for
            // a quadratic up to rounding).
            let mut c = vec![0.0; 2 * horizon];
            pred.gradient(&x, &mut c);
            let g = &pred.h * DVector::from_column_slice(&u) + DVector::from_column_slice(&c);
            let hstep = 1e-4;
            for i in 0..2 * horizon {
                let (mut up, mut um) = (u.clone(), u.clone());
                up[i] += hstep;
                um[i] -= hstep;
                let fd = (rollout(&x, &up) - rollout(&x, &um)) / (2.0 * hstep);
                assert!((fd - g[i]).abs() < 1e-9, "grad {i}: {fd} vs {}", g[i]);
            }
        }
    }
}
