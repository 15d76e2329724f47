//! The condensed (dense) form of the linear MPC problem of spec `mpc-apf.md` §9:
//!
//! $$\min_U\ \sum_{k=0}^{N-1}\big(e_k^\top Q e_k + u_k^\top R u_k\big) + e_N^\top P e_N,
//!   \quad e_0 = x,\ e_{k+1} = A e_k + B u_k,\ \underline u \le u_k \le \overline u$$
//!
//! becomes `J = ½ Uᵀ H U + xᵀ F U + ½ xᵀ Y x` subject to `G U ≤ w` (§9.2), with
//! `H = 2(S_uᵀ Q̄ S_u + R̄)`, `F = 2 S_xᵀ Q̄ S_u`, `Y = 2(S_xᵀ Q̄ S_x + Q)`,
//! `Q̄ = blkdiag(Q, …, Q, P)` (`N − 1` copies of `Q`, then `P` alone on `e_N`).

use crate::linalg::{DMatrix, DVector, SMatrix};

/// Number of error states of the unicycle tracking model.
pub const NX: usize = 3;
/// Number of auxiliary inputs.
pub const NU: usize = 2;

/// Weights, horizon and input box of the MPC problem (§9.1).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct MpcWeights {
    /// Horizon `N` (prediction = control horizon). Default 10 (spec).
    pub horizon: usize,
    /// Diagonal of the stage weight `Q`. Default `(1, 1, 0.5)`.
    pub q: [f64; NX],
    /// Diagonal of the input weight `R`. Default `(1, 1)`.
    pub r: [f64; NU],
    /// Diagonal of the terminal weight `P`. Default `(20, 100, 15)`.
    pub p: [f64; NX],
    /// Lower input bound `u̲`. Default `(−0.15, −1.5)` (§9.1 mapping of the physical limits).
    pub u_min: [f64; NU],
    /// Upper input bound `ū`. Default `(0.45, 0.9)`.
    pub u_max: [f64; NU],
}

impl Default for MpcWeights {
    fn default() -> Self {
        Self {
            horizon: 10,
            q: [1.0, 1.0, 0.5],
            r: [1.0, 1.0],
            p: [20.0, 100.0, 15.0],
            u_min: [-0.15, -1.5],
            u_max: [0.45, 0.9],
        }
    }
}

/// The longest horizon a condensed QP is built for: `S_u` alone holds `6N²` numbers (48 MB at
/// `N = 1000`); every linear-MPC entry point (Python, scenarios, the explicit builder) is
/// refused above it before anything is allocated.
pub const MAX_HORIZON: usize = 1000;

/// Why [`CondensedQp::new`] refused its inputs.
#[derive(Debug, Clone, PartialEq)]
pub enum CondensedError {
    /// Horizon 0.
    ZeroHorizon,
    /// Horizon above [`MAX_HORIZON`].
    HorizonTooLong,
    /// A weight is negative or non-finite (`R` must be positive).
    BadWeight(&'static str),
    /// `u_min > u_max` for some input, or a bound is NaN.
    BadBounds,
}

impl core::fmt::Display for CondensedError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::ZeroHorizon => write!(f, "horizon: must be >= 1"),
            Self::HorizonTooLong => write!(f, "horizon: must be at most {MAX_HORIZON}"),
            Self::BadWeight(w) => write!(f, "{w}: weights must be finite, Q and P >= 0, R > 0"),
            Self::BadBounds => write!(f, "u_min/u_max: bounds must satisfy u_min <= u_max"),
        }
    }
}

impl std::error::Error for CondensedError {}

impl From<CondensedError> for nonholo::error::Error {
    /// The core error naming the same field (`horizon`, the weight, or `u_min`).
    fn from(e: CondensedError) -> Self {
        use nonholo::error::Error;
        match e {
            CondensedError::ZeroHorizon => {
                Error::InvalidParameter { field: "horizon", reason: "must be >= 1" }
            }
            CondensedError::HorizonTooLong => {
                Error::InvalidParameter { field: "horizon", reason: "must be at most 1000" }
            }
            CondensedError::BadWeight(field) => {
                Error::InvalidParameter { field, reason: "weights must be finite, Q and P >= 0, R > 0" }
            }
            CondensedError::BadBounds => {
                Error::InvalidParameter { field: "u_min", reason: "must be <= u_max" }
            }
        }
    }
}

/// The condensed QP data for one `(A, B)` (§9.2).
#[derive(Debug, Clone, PartialEq)]
pub struct CondensedQp {
    /// Horizon `N`.
    pub horizon: usize,
    /// `S_x` (`3N × 3`): stacked `A, A², …, A^N`.
    pub s_x: DMatrix<f64>,
    /// `S_u` (`3N × 2N`): block lower-triangular `A^{k−j} B`.
    pub s_u: DMatrix<f64>,
    /// Hessian `H` (`2N × 2N`), symmetric positive definite.
    pub h: DMatrix<f64>,
    /// Cross term `F` (`3 × 2N`).
    pub f: DMatrix<f64>,
    /// Constant term `Y` (`3 × 3`).
    pub y: DMatrix<f64>,
    /// Constraint matrix `G = [I; −I]` (`4N × 2N`): row `i < 2N` is the upper bound of `U_i`.
    pub g: DMatrix<f64>,
    /// Constraint right-hand side `w = [1_N ⊗ ū; −1_N ⊗ u̲]`.
    pub w: DVector<f64>,
}

impl CondensedQp {
    /// Builds the condensed matrices for the discrete model `(a, b)` and `weights`.
    ///
    /// # Errors
    /// [`CondensedError`] for a zero horizon, bad weights or crossed bounds.
    pub fn new(
        a: &SMatrix<f64, NX, NX>,
        b: &SMatrix<f64, NX, NU>,
        weights: &MpcWeights,
    ) -> Result<Self, CondensedError> {
        let n = weights.horizon;
        if n == 0 {
            return Err(CondensedError::ZeroHorizon);
        }
        if n > MAX_HORIZON {
            return Err(CondensedError::HorizonTooLong);
        }
        let nonneg = |v: &[f64]| v.iter().all(|x| x.is_finite() && *x >= 0.0);
        if !nonneg(&weights.q) {
            return Err(CondensedError::BadWeight("q"));
        }
        if !nonneg(&weights.p) {
            return Err(CondensedError::BadWeight("p"));
        }
        if !weights.r.iter().all(|x| x.is_finite() && *x > 0.0) {
            return Err(CondensedError::BadWeight("r"));
        }
        if !(0..NU).all(|i| weights.u_min[i] <= weights.u_max[i]) {
            return Err(CondensedError::BadBounds);
        }
        let a = DMatrix::from_iterator(NX, NX, a.iter().copied());
        let b = DMatrix::from_iterator(NX, NU, b.iter().copied());
        // Powers A^0 … A^N.
        let mut powers = vec![DMatrix::<f64>::identity(NX, NX)];
        for k in 1..=n {
            powers.push(&a * &powers[k - 1]);
        }
        let mut s_x = DMatrix::zeros(NX * n, NX);
        let mut s_u = DMatrix::zeros(NX * n, NU * n);
        for k in 1..=n {
            s_x.view_mut((NX * (k - 1), 0), (NX, NX)).copy_from(&powers[k]);
            for j in 1..=k {
                s_u.view_mut((NX * (k - 1), NU * (j - 1)), (NX, NU)).copy_from(&(&powers[k - j] * &b));
            }
        }
        let mut q_bar = DMatrix::zeros(NX * n, NX * n);
        for k in 0..n {
            let d = if k + 1 == n { &weights.p } else { &weights.q };
            for i in 0..NX {
                q_bar[(NX * k + i, NX * k + i)] = d[i];
            }
        }
        let r_bar = DMatrix::from_diagonal(&DVector::from_iterator(NU * n, (0..n).flat_map(|_| weights.r)));
        let q = DMatrix::from_diagonal(&DVector::from_row_slice(&weights.q));
        let h = (s_u.transpose() * &q_bar * &s_u + r_bar) * 2.0;
        let f = s_x.transpose() * &q_bar * &s_u * 2.0;
        let y = (s_x.transpose() * &q_bar * &s_x + q) * 2.0;
        let eye = DMatrix::<f64>::identity(NU * n, NU * n);
        let mut g = DMatrix::zeros(2 * NU * n, NU * n);
        g.view_mut((0, 0), (NU * n, NU * n)).copy_from(&eye);
        g.view_mut((NU * n, 0), (NU * n, NU * n)).copy_from(&(-eye));
        let w = DVector::from_iterator(
            2 * NU * n,
            (0..n).flat_map(|_| weights.u_max).chain((0..n).flat_map(|_| weights.u_min.map(|v| -v))),
        );
        Ok(Self { horizon: n, s_x, s_u, h, f, y, g, w })
    }

    /// The cost `½ Uᵀ H U + xᵀ F U + ½ xᵀ Y x` of input sequence `u` from error `x`.
    pub fn cost(&self, x: &DVector<f64>, u: &DVector<f64>) -> f64 {
        0.5 * (u.transpose() * &self.h * u)[(0, 0)]
            + (x.transpose() * &self.f * u)[(0, 0)]
            + 0.5 * (x.transpose() * &self.y * x)[(0, 0)]
    }

    /// The unconstrained minimiser `U* = −H⁻¹ Fᵀ x`, or `None` if `H` is not positive definite.
    pub fn unconstrained_minimizer(&self, x: &DVector<f64>) -> Option<DVector<f64>> {
        let chol = self.h.clone().cholesky()?;
        Some(-chol.solve(&(self.f.transpose() * x)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error_model::{discretize, Discretization};

    fn spec_qp() -> CondensedQp {
        let (a, b) = discretize(0.45, -0.3, 0.02, Discretization::Euler);
        CondensedQp::new(&a, &b, &MpcWeights::default()).unwrap()
    }

    /// The cost summed along an explicit simulation of the model (independent of S_x, S_u).
    fn simulated_cost(x0: &DVector<f64>, u: &DVector<f64>) -> f64 {
        let (a, b) = discretize(0.45, -0.3, 0.02, Discretization::Euler);
        let w = MpcWeights::default();
        let mut e = SMatrix::<f64, 3, 1>::from_column_slice(x0.as_slice());
        let mut j = 0.0;
        for k in 0..w.horizon {
            let uk = SMatrix::<f64, 2, 1>::new(u[2 * k], u[2 * k + 1]);
            j += (0..3).map(|i| w.q[i] * e[i] * e[i]).sum::<f64>()
                + (0..2).map(|i| w.r[i] * uk[i] * uk[i]).sum::<f64>();
            e = a * e + b * uk;
        }
        j + (0..3).map(|i| w.p[i] * e[i] * e[i]).sum::<f64>()
    }

    #[test]
    fn matches_the_spec_reference_numbers() {
        // §9.2 [PROTO]: H ≻ 0, cond(H) ≈ 1.09, diag(H) ∈ [2.012, 2.0234].
        let qp = spec_qp();
        let eig = qp.h.clone().symmetric_eigen().eigenvalues;
        let (lo, hi) = (eig.min(), eig.max());
        assert!(lo > 0.0);
        assert!((hi / lo - 1.09).abs() < 0.01, "cond(H) = {}", hi / lo);
        let d = qp.h.diagonal();
        assert!(d.min() > 2.0115 && d.max() < 2.0235, "diag(H) in [{}, {}]", d.min(), d.max());
        assert_eq!((qp.f.nrows(), qp.f.ncols()), (3, 20));
        assert_eq!((qp.g.nrows(), qp.g.ncols()), (40, 20));
        assert_eq!(qp.w[0], 0.45);
        assert_eq!(qp.w[21], 1.5);
    }

    #[test]
    fn condensed_cost_equals_the_simulated_cost() {
        // With H = 2(·), F = 2(·), Y = 2(·), the condensed cost equals the spec's J exactly.
        let qp = spec_qp();
        for s in 0..20 {
            let x = DVector::from_fn(3, |i, _| ((s * 3 + i) as f64 * 0.37).sin());
            let u = DVector::from_fn(20, |i, _| ((s * 20 + i) as f64 * 0.11).cos() * 0.3);
            let lhs = qp.cost(&x, &u);
            let rhs = simulated_cost(&x, &u);
            assert!((lhs - rhs).abs() < 1e-10 * (1.0 + rhs.abs()), "{lhs} vs {rhs}");
        }
    }

    #[test]
    fn unconstrained_minimizer_zeroes_the_gradient_and_beats_perturbations() {
        let qp = spec_qp();
        let x = DVector::from_row_slice(&[0.3, 0.3, 0.0]);
        let u = qp.unconstrained_minimizer(&x).unwrap();
        let grad = &qp.h * &u + qp.f.transpose() * &x;
        assert!(grad.norm() < 1e-12);
        let j0 = qp.cost(&x, &u);
        for i in 0..20 {
            let mut up = u.clone();
            up[i] += 1e-3;
            assert!(qp.cost(&x, &up) > j0);
        }
    }

    #[test]
    fn bad_weights_are_refused() {
        let (a, b) = discretize(0.45, -0.3, 0.02, Discretization::Euler);
        let w = MpcWeights { horizon: 0, ..MpcWeights::default() };
        assert_eq!(CondensedQp::new(&a, &b, &w), Err(CondensedError::ZeroHorizon));
        let long = MpcWeights { horizon: MAX_HORIZON + 1, ..w.clone() };
        assert_eq!(CondensedQp::new(&a, &b, &long), Err(CondensedError::HorizonTooLong));
        let w = MpcWeights { r: [0.0, 1.0], ..MpcWeights::default() };
        assert_eq!(CondensedQp::new(&a, &b, &w), Err(CondensedError::BadWeight("r")));
        let w = MpcWeights { q: [f64::NAN, 1.0, 1.0], ..MpcWeights::default() };
        assert_eq!(CondensedQp::new(&a, &b, &w), Err(CondensedError::BadWeight("q")));
        let w = MpcWeights { u_min: [1.0, -1.0], ..MpcWeights::default() };
        assert_eq!(CondensedQp::new(&a, &b, &w), Err(CondensedError::BadBounds));
    }
}
