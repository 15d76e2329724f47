//! Model L, "lean-to-turn" (spec `spherical.md` §2.1, DERIVED): the pendulum axle is fixed in
//! the shell, so sideways rolling leans the axle frame by `φ` and forward rolling while leaned
//! turns the heading, `ψ̇ = −β̇ sin φ`.
//!
//! Every function takes `q = [x, y, ψ, β, φ]` and, where needed, `v = [β̇, φ̇]` or `q̇`.

use super::params::SphericalParams;
use crate::math::{Matrix2, Real, SMatrix, SVector, Vector2};

/// `(sin ψ, cos ψ, sin φ, cos φ)` of a configuration, computed once per evaluation.
#[derive(Debug, Clone, Copy)]
pub(super) struct Trig<T> {
    sp: T,
    cp: T,
    sf: T,
    cf: T,
}

impl<T: Real> Trig<T> {
    #[inline]
    pub(super) fn of(q: &SVector<T, 5>) -> Self {
        let (sp, cp) = q[2].sincos();
        let (sf, cf) = q[4].sincos();
        Self { sp, cp, sf, cf }
    }
}

#[inline]
fn trig<T: Real>(q: &SVector<T, 5>) -> (T, T, T, T) {
    let t = Trig::of(q);
    (t.sp, t.cp, t.sf, t.cf)
}

/// Eq. 4–5: `q̇ = S(q) v`.
///
/// $$S = \begin{bmatrix} R c_\psi c_\phi & R s_\psi\\ R s_\psi c_\phi & -R c_\psi\\ -s_\phi & 0\\
///   1 & 0\\ 0 & 1\end{bmatrix}$$
#[inline]
pub(super) fn s_matrix<T: Real>(p: &SphericalParams<T>, q: &SVector<T, 5>) -> SMatrix<T, 5, 2> {
    s_matrix_trig(p, &Trig::of(q))
}

/// [`s_matrix`] from precomputed trigonometry.
#[inline]
pub(super) fn s_matrix_trig<T: Real>(p: &SphericalParams<T>, t: &Trig<T>) -> SMatrix<T, 5, 2> {
    let (sp, cp, sf, cf) = (t.sp, t.cp, t.sf, t.cf);
    let r = p.radius;
    let (z, o) = (T::zero(), T::one());
    SMatrix::<T, 5, 2>::new(r * cp * cf, r * sp, r * sp * cf, -r * cp, -sf, z, o, z, z, o)
}

/// `∂(S(q) v)/∂q` (5×5): only the `ψ` and `φ` columns are non-zero,
///
/// $$\frac{\partial \dot x}{\partial \psi} = R(-s_\psi c_\phi \dot\beta + c_\psi \dot\phi),\quad
///   \frac{\partial \dot x}{\partial \phi} = -R c_\psi s_\phi \dot\beta,\quad
///   \frac{\partial \dot y}{\partial \psi} = R(c_\psi c_\phi \dot\beta + s_\psi \dot\phi),\quad
///   \frac{\partial \dot y}{\partial \phi} = -R s_\psi s_\phi \dot\beta,\quad
///   \frac{\partial \dot\psi}{\partial \phi} = -c_\phi \dot\beta.$$
pub(super) fn velocity_jacobian<T: Real>(
    p: &SphericalParams<T>,
    q: &SVector<T, 5>,
    v: &Vector2<T>,
) -> SMatrix<T, 5, 5> {
    let (sp, cp, sf, cf) = trig(q);
    let r = p.radius;
    let (bd, fd) = (v[0], v[1]);
    let mut a = SMatrix::<T, 5, 5>::zeros();
    a[(0, 2)] = r * (-sp * cf * bd + cp * fd);
    a[(0, 4)] = -r * cp * sf * bd;
    a[(1, 2)] = r * (cp * cf * bd + sp * fd);
    a[(1, 4)] = -r * sp * sf * bd;
    a[(2, 4)] = -cf * bd;
    a
}

/// Eq. 2–3: the rolling and no-spin constraints `A(q) q̇ = 0`.
///
/// $$A = \begin{bmatrix} 1&0&0&-R c_\psi c_\phi & -R s_\psi\\ 0&1&0&-R s_\psi c_\phi & R c_\psi\\
///   0&0&1&s_\phi&0\end{bmatrix}$$
#[inline]
pub(super) fn constraint_matrix<T: Real>(p: &SphericalParams<T>, q: &SVector<T, 5>) -> SMatrix<T, 3, 5> {
    let (sp, cp, sf, cf) = trig(q);
    let r = p.radius;
    let (z, o) = (T::zero(), T::one());
    SMatrix::<T, 3, 5>::new(o, z, z, -r * cp * cf, -r * sp, z, o, z, -r * sp * cf, r * cp, z, z, o, sf, z)
}

/// `Ṡ = ∂S/∂ψ ψ̇ + ∂S/∂φ φ̇` along `q̇ = S v` (`ψ̇ = −s_φ β̇`, `φ̇ = φ̇`).
#[inline]
pub(super) fn s_matrix_rate<T: Real>(
    p: &SphericalParams<T>,
    q: &SVector<T, 5>,
    v: &Vector2<T>,
) -> SMatrix<T, 5, 2> {
    let (sp, cp, sf, cf) = trig(q);
    let r = p.radius;
    let z = T::zero();
    let psi_dot = -sf * v[0];
    let phi_dot = v[1];
    SMatrix::<T, 5, 2>::new(
        r * (-sp * cf * psi_dot - cp * sf * phi_dot),
        r * cp * psi_dot,
        r * (cp * cf * psi_dot - sp * sf * phi_dot),
        r * sp * psi_dot,
        -cf * phi_dot,
        z,
        z,
        z,
        z,
        z,
    )
}

/// Eq. 8: the mass matrix `M(q)` of `T = ½ q̇ᵀ M q̇` (shell, axle frame, pendulum point mass).
pub(super) fn mass_matrix<T: Real>(p: &SphericalParams<T>, q: &SVector<T, 5>) -> SMatrix<T, 5, 5> {
    let (sp, cp, sf, cf) = trig(q);
    let m = p.total_mass();
    let lm = p.pendulum_offset * p.pendulum_mass;
    let l2m = p.pendulum_offset * lm;
    let (is, i_f) = (p.shell_inertia, p.frame_inertia);
    let z = T::zero();
    let (m13, m23) = (-lm * sf * cp, -lm * sf * sp);
    let (m15, m25) = (-lm * cf * sp, lm * cf * cp);
    let m33 = is + i_f + l2m * sf * sf;
    let m34 = is * sf;
    let m55 = is + i_f + l2m;
    SMatrix::<T, 5, 5>::new(
        m, z, m13, z, m15, //
        z, m, m23, z, m25, //
        m13, m23, m33, m34, z, //
        z, z, m34, is, z, //
        m15, m25, z, z, m55,
    )
}

/// Eq. 9: `n(q, q̇)` = Coriolis/centripetal terms + gravity, so `M q̈ + n = B τ + Aᵀ λ`.
pub(super) fn bias<T: Real>(p: &SphericalParams<T>, q: &SVector<T, 5>, qd: &SVector<T, 5>) -> SVector<T, 5> {
    let (sp, cp, sf, cf) = trig(q);
    let lm = p.pendulum_offset * p.pendulum_mass;
    let l2m = p.pendulum_offset * lm;
    let is = p.shell_inertia;
    let (psi_d, beta_d, phi_d) = (qd[2], qd[3], qd[4]);
    let two = T::c(2.0);
    let sq = phi_d * phi_d + psi_d * psi_d;
    SVector::<T, 5>::new(
        lm * (sf * sp * sq - two * cf * cp * phi_d * psi_d),
        -lm * (sf * cp * sq + two * cf * sp * phi_d * psi_d),
        cf * phi_d * (is * beta_d + two * l2m * sf * psi_d),
        is * cf * phi_d * psi_d,
        -is * cf * beta_d * psi_d - l2m * sf * cf * psi_d * psi_d + lm * p.gravity * sf,
    )
}

/// Eq. 15, closed form: `M̄ = SᵀMS = diag(M̄₁₁, M̄₂₂)` (depends on `φ` only), with
/// `m = m_s + m_p`, `c = cos φ`, `s = sin φ`:
///
/// $$\bar M_{11} = (I_s + mR^2)c^2 + I_f s^2 + 2 m_p R l\, c s^2 + m_p l^2 s^4,\qquad
///   \bar M_{22} = I_s + I_f + mR^2 - 2 m_p R l\, c + m_p l^2$$
#[inline]
pub(super) fn reduced_mass_diag<T: Real>(p: &SphericalParams<T>, q: &SVector<T, 5>) -> Vector2<T> {
    reduced_mass_diag_trig(p, &Trig::of(q))
}

/// [`reduced_mass_diag`] from precomputed trigonometry.
#[inline]
pub(super) fn reduced_mass_diag_trig<T: Real>(p: &SphericalParams<T>, t: &Trig<T>) -> Vector2<T> {
    let (s, c) = (t.sf, t.cf);
    let (r, l, mp) = (p.radius, p.pendulum_offset, p.pendulum_mass);
    let j0 = p.rolling_inertia();
    let s2 = s * s;
    let two = T::c(2.0);
    let m11 = j0 * c * c + p.frame_inertia * s2 + two * mp * r * l * c * s2 + mp * l * l * s2 * s2;
    let m22 = j0 + p.frame_inertia - two * mp * r * l * c + mp * l * l;
    Vector2::new(m11, m22)
}

/// Eq. 15, closed form: `n̄ = Sᵀ(MṠv + n)` with `q̇ = S v` (depends on `φ`, `v` only):
///
/// $$\bar n_1 = s\,\dot\beta\dot\phi\,\big[(I_f - 2I_s - 2mR^2)c + m_pRl(3 - 5s^2) + 3m_pl^2s^2c\big]$$
///
/// $$\bar n_2 = s\,\big[(I_s + mR^2)c\,\dot\beta^2 + m_pRl(2s^2-1)\dot\beta^2 - m_pl^2s^2c\,\dot\beta^2
///   + m_pRl\,\dot\phi^2 + m_p g l\big]$$
#[inline]
pub(super) fn reduced_bias<T: Real>(p: &SphericalParams<T>, q: &SVector<T, 5>, v: &Vector2<T>) -> Vector2<T> {
    reduced_bias_trig(p, &Trig::of(q), v)
}

/// [`reduced_bias`] from precomputed trigonometry.
#[inline]
pub(super) fn reduced_bias_trig<T: Real>(p: &SphericalParams<T>, t: &Trig<T>, v: &Vector2<T>) -> Vector2<T> {
    let (s, c) = (t.sf, t.cf);
    let (r, l, mp) = (p.radius, p.pendulum_offset, p.pendulum_mass);
    let j0 = p.rolling_inertia();
    let (bd, fd) = (v[0], v[1]);
    let s2 = s * s;
    let (two, three, five) = (T::c(2.0), T::c(3.0), T::c(5.0));
    let mrl = mp * r * l;
    let ml2 = mp * l * l;
    let n1 =
        s * bd * fd * ((p.frame_inertia - two * j0) * c + mrl * (three - five * s2) + three * ml2 * s2 * c);
    let bd2 = bd * bd;
    let n2 = s
        * (j0 * c * bd2 + mrl * (two * s2 - T::one()) * bd2 - ml2 * s2 * c * bd2
            + mrl * fd * fd
            + mp * p.gravity * l);
    Vector2::new(n1, n2)
}

/// `M̄` as a matrix (see [`reduced_mass_diag`]).
#[inline]
pub(super) fn reduced_mass<T: Real>(p: &SphericalParams<T>, q: &SVector<T, 5>) -> Matrix2<T> {
    Matrix2::from_diagonal(&reduced_mass_diag(p, q))
}

/// `U = m_p g (R − l cos φ)` (the pendulum's height).
#[inline]
pub(super) fn potential_energy<T: Real>(p: &SphericalParams<T>, q: &SVector<T, 5>) -> T {
    p.pendulum_mass * p.gravity * (p.radius - p.pendulum_offset * q[4].cos())
}
