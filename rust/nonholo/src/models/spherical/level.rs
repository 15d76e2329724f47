//! Model O, "level platform / omnidirectional" (spec `spherical.md` §2.2, RECONSTRUCTED
//! idealisation, the default): the 2-DOF pendulum hangs from an internal platform that stays
//! level with the constant heading `ψ₀ = platform_heading`, so the two motors roll the shell
//! about two fixed horizontal axes. Shell angular velocity `ω = R_z(ψ₀)[φ̇, β̇, 0]ᵀ`.
//!
//! The maps use `ψ₀` from the parameters; the state's `ψ` is constant (`ψ̇ = 0`) and unused.

use super::params::SphericalParams;
use crate::math::{Matrix2, Real, SMatrix, SVector, Vector2};

/// `q̇ = S v`, constant:
/// $$S = \begin{bmatrix} R c_{\psi_0} & R s_{\psi_0}\\ R s_{\psi_0} & -R c_{\psi_0}\\ 0&0\\ 1&0\\ 0&1\end{bmatrix}$$
/// `sc = (sin ψ₀, cos ψ₀)`, settled at construction.
#[inline]
pub(super) fn s_matrix<T: Real>(p: &SphericalParams<T>, sc: (T, T)) -> SMatrix<T, 5, 2> {
    let (s, c) = sc;
    let r = p.radius;
    let (z, o) = (T::zero(), T::one());
    SMatrix::<T, 5, 2>::new(r * c, r * s, r * s, -r * c, z, z, o, z, z, o)
}

/// `A q̇ = 0`: rolling without slip and `ψ̇ = 0`.
/// $$A = \begin{bmatrix}1&0&0&-R c_{\psi_0}&-R s_{\psi_0}\\0&1&0&-R s_{\psi_0}&R c_{\psi_0}\\0&0&1&0&0\end{bmatrix}$$
#[inline]
pub(super) fn constraint_matrix<T: Real>(p: &SphericalParams<T>, sc: (T, T)) -> SMatrix<T, 3, 5> {
    let (s, c) = sc;
    let r = p.radius;
    let (z, o) = (T::zero(), T::one());
    SMatrix::<T, 3, 5>::new(o, z, z, -r * c, -r * s, z, o, z, -r * s, r * c, z, z, o, z, z)
}

/// `M = diag(m, m, I_s + I_f, I_s, I_s)`: `T = ½m(ẋ² + ẏ²) + ½I_s(β̇² + φ̇²)` on the constraint
/// manifold (the `ψ` entry is the platform's turning inertia; `ψ̇ = 0`).
#[inline]
pub(super) fn mass_matrix<T: Real>(p: &SphericalParams<T>) -> SMatrix<T, 5, 5> {
    let m = p.total_mass();
    let is = p.shell_inertia;
    SMatrix::<T, 5, 5>::from_diagonal(&SVector::<T, 5>::new(m, m, is + p.frame_inertia, is, is))
}

/// `M̄ = J₀ I₂`, `J₀ = I_s + (m_s + m_p) R²`.
#[inline]
pub(super) fn reduced_mass<T: Real>(p: &SphericalParams<T>) -> Matrix2<T> {
    Matrix2::identity() * p.rolling_inertia()
}

/// `n̄ = 0` (`M` constant, `Ṡ = 0`, `U` constant).
#[inline]
pub(super) fn reduced_bias<T: Real>() -> Vector2<T> {
    Vector2::zeros()
}

/// `U = m_p g (R − l)`: the pendulum hangs at a fixed offset below the centre.
#[inline]
pub(super) fn potential_energy<T: Real>(p: &SphericalParams<T>) -> T {
    p.pendulum_mass * p.gravity * (p.radius - p.pendulum_offset)
}
