//! The detection ellipse and FIRAS repulsion in its metric (spec `mpc-apf.md` §4, §5.1).

use super::check_non_negative;
use crate::error::{check_positive, Error, Result};
use crate::math::{Matrix2, Real, Vector2};

/// The ellipse matrix of spec `mpc-apf.md` §4,
///
/// $$M(\varphi) = R(\varphi)\,\mathrm{diag}(a, b)\,R(\varphi)^\top =
///   \begin{bmatrix} a c^2 + b s^2 & (a - b) c s\\ (a - b) c s & a s^2 + b c^2\end{bmatrix},
///   \quad c = \cos\varphi,\ s = \sin\varphi:$$
///
/// symmetric positive definite for `a, b > 0`, eigenvalue `a` along `(cos φ, sin φ)` and `b`
/// across; the ellipse `ρ_E = 1` has semi-axes `1/√a` along `φ` and `1/√b` across.
///
/// ```
/// use nonholo::potential::ellipse_matrix;
/// let m = ellipse_matrix(4.0, 1.0, core::f64::consts::FRAC_PI_2);
/// assert!((m[(1, 1)] - 4.0).abs() < 1e-15 && (m[(0, 0)] - 1.0).abs() < 1e-15);
/// ```
#[inline]
pub fn ellipse_matrix<T: Real>(a: T, b: T, phi: T) -> Matrix2<T> {
    let (s, c) = phi.sincos();
    let off = (a - b) * c * s;
    Matrix2::new(a * c * c + b * s * s, off, off, a * s * s + b * c * c)
}

/// The ellipse "distance" (dimensionless) of spec `mpc-apf.md` §4,
///
/// $$\rho_E(p;\,c) = \sqrt{(p - c)^\top M\,(p - c)},$$
///
/// symmetric in `p − c`: "`c` lies inside the ellipse centred at `p`" and "`p` lies inside the
/// ellipse centred at `c`" (same `M`) are the same test.
#[inline]
pub fn ellipse_distance<T: Real>(m: &Matrix2<T>, p: &Vector2<T>, c: &Vector2<T>) -> T {
    let d = p - c;
    (d.dot(&(m * d))).max(T::zero()).sqrt()
}

/// FIRAS repulsion from a point obstacle `p_o` in the metric of a frozen ellipse `M* = M(φ*)`
/// (spec `mpc-apf.md` §5.1, eq. (4); Khatib 1986 in the ellipse metric, gain RECONSTRUCTED):
///
/// $$\rho^*(p) = \max\!\Big(\sqrt{(p - p_o)^\top M^* (p - p_o)},\ \rho_{\min}\Big),\qquad
///   P_r(p) = \begin{cases}\tfrac12\,\eta\left(\dfrac1{\rho^*} - \dfrac1{\rho_0}\right)^2,
///   & \rho^* \le \rho_0\\ 0, & \text{otherwise}\end{cases}$$
///
/// $$-\nabla P_r(p) = \eta\left(\frac1{\rho^*} - \frac1{\rho_0}\right)\frac{M^*(p - p_o)}{(\rho^*)^3}
///   \quad(\rho^* \le \rho_0),\qquad 0\ \text{otherwise},$$
///
/// from `∇ρ* = M*(p − p_o)/ρ*`. `P_r` and `∇P_r` vanish continuously at `ρ* = ρ₀`, and the force
/// points away in the `M*` metric: `(−∇P_r)ᵀ(p − p_o) = η(1/ρ* − 1/ρ₀)ρ_E²/ρ*³ ≥ 0`. Below the
/// guard (`ρ_E < ρ_min`) the spec's formula is kept, so the force still points away but is not
/// the gradient of the (flat) clamped potential there.
///
/// The matrix is frozen by the caller at the detection instant: `let m = rep.matrix(theta_det)`
/// (spec §4), so the field of an avoidance episode is static.
///
/// ```
/// use nonholo::math::Vector2;
/// use nonholo::potential::EllipseRepulsion;
/// let rep = EllipseRepulsion::<f64>::default();
/// let m = rep.matrix(0.0);
/// let (p_o, p) = (Vector2::new(0.0, -1.5), Vector2::new(0.3, -1.4));
/// let f = rep.force(&m, &p, &p_o);
/// assert!(f.dot(&(p - p_o)) > 0.0);
/// assert!(rep.potential(&m, &Vector2::new(2.0, -1.5), &p_o) == 0.0); // outside the ellipse
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct EllipseRepulsion<T> {
    /// Eigenvalue `a` [1/m²] along the heading (`> 0`): semi-axis `1/√a`. Default
    /// `1/0.8² = 1.5625` (0.8 m ahead; spec `mpc-apf.md` §4, RECONSTRUCTED).
    pub a: T,
    /// Eigenvalue `b` [1/m²] across the heading (`> 0`): semi-axis `1/√b`. Default
    /// `1/0.5² = 4.0` (0.5 m sideways; spec §4, RECONSTRUCTED).
    pub b: T,
    /// Gain `η` (`>= 0`). Default 0.5 (spec §5.1, RECONSTRUCTED).
    pub eta: T,
    /// Influence level `ρ₀` of `ρ*` (`> 0`). Default 1 (the ellipse itself, spec §5.1).
    pub rho0: T,
    /// Guard `ρ_min` on `ρ*` (`0 < ρ_min < ρ₀`). Default 10⁻³ (spec §5.1).
    pub rho_min: T,
}

impl<T: Real> Default for EllipseRepulsion<T> {
    fn default() -> Self {
        Self { a: T::c(1.5625), b: T::c(4.0), eta: T::c(0.5), rho0: T::one(), rho_min: T::c(1e-3) }
    }
}

impl<T: Real> EllipseRepulsion<T> {
    /// Checks `a, b > 0`, `η >= 0`, `ρ₀ > 0`, `0 < ρ_min < ρ₀`, all finite.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming `a`, `b`, `eta`, `rho0` or
    /// `rho_min`.
    pub fn validate(&self) -> Result<()> {
        check_positive("a", self.a)?;
        check_positive("b", self.b)?;
        check_non_negative("eta", self.eta)?;
        check_positive("rho0", self.rho0)?;
        check_positive("rho_min", self.rho_min)?;
        if self.rho_min >= self.rho0 {
            return Err(Error::InvalidParameter { field: "rho_min", reason: "must be < rho0" });
        }
        // Within the world bound every potential and gradient stays finite.
        crate::error::check_magnitude("a", self.a.to_f64())?;
        crate::error::check_magnitude("b", self.b.to_f64())?;
        crate::error::check_magnitude("eta", self.eta.to_f64())?;
        crate::error::check_magnitude("rho0", self.rho0.to_f64())?;
        crate::error::check_scale("rho_min", self.rho_min)?;
        Ok(())
    }

    /// `M(φ) = R(φ) diag(a, b) R(φ)ᵀ` ([`ellipse_matrix`]).
    #[inline]
    pub fn matrix(&self, phi: T) -> Matrix2<T> {
        ellipse_matrix(self.a, self.b, phi)
    }

    /// `ρ*(p) = max(ρ_E(p; p_o), ρ_min)` in the metric `m`.
    #[inline]
    pub fn guarded_distance(&self, m: &Matrix2<T>, p: &Vector2<T>, p_o: &Vector2<T>) -> T {
        ellipse_distance(m, p, p_o).max(self.rho_min)
    }

    /// The repulsive potential `P_r(p)` of obstacle `p_o` in the frozen metric `m` (eq. (4)).
    #[inline]
    pub fn potential(&self, m: &Matrix2<T>, p: &Vector2<T>, p_o: &Vector2<T>) -> T {
        let rho = self.guarded_distance(m, p, p_o);
        if rho > self.rho0 {
            return T::zero();
        }
        let k = T::one() / rho - T::one() / self.rho0;
        T::c(0.5) * self.eta * k * k
    }

    /// The repulsive force `−∇P_r(p) = η(1/ρ* − 1/ρ₀) M(p − p_o)/ρ*³` (0 for `ρ* > ρ₀`).
    #[inline]
    pub fn force(&self, m: &Matrix2<T>, p: &Vector2<T>, p_o: &Vector2<T>) -> Vector2<T> {
        let rho = self.guarded_distance(m, p, p_o);
        if rho > self.rho0 {
            return Vector2::zeros();
        }
        (m * (p - p_o)) * (self.eta * (T::one() / rho - T::one() / self.rho0) / (rho * rho * rho))
    }

    /// The detection test of spec §4: the sensor ellipse is centred at the robot `p` and
    /// aligned with its heading `θ`, and only looks ahead,
    ///
    /// $$\text{detect} \iff \rho_E(p_o;\,p, \theta) \le 1\ \wedge\
    ///   (p_o - p)^\top[\cos\theta, \sin\theta]^\top > 0 .$$
    ///
    /// The level is the ellipse itself (`1`, independent of `ρ₀`); the half-plane keeps an
    /// obstacle just passed from being re-detected behind the robot.
    #[inline]
    pub fn detect(&self, p_o: &Vector2<T>, p: &Vector2<T>, theta: T) -> bool {
        let (s, c) = theta.sincos();
        let ahead = (p_o - p).dot(&Vector2::new(c, s)) > T::zero();
        ahead && ellipse_distance(&self.matrix(theta), p_o, p) <= T::one()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrix_has_the_eigen_structure() {
        // a = 1/0.8², b = 1/0.5²: semi-axes 0.8 along φ and 0.5 across.
        let (a, b, phi) = (1.5625f64, 4.0, 0.7f64);
        let m = ellipse_matrix(a, b, phi);
        assert_eq!(m[(0, 1)], m[(1, 0)]);
        let (s, c) = phi.sincos();
        let (u, w) = (Vector2::new(c, s), Vector2::new(-s, c));
        assert!((m * u - u * a).norm() < 1e-14);
        assert!((m * w - w * b).norm() < 1e-14);
        // ρ_E = 1 at the ends of both semi-axes.
        let o = Vector2::new(0.3, -1.0);
        for p in [o + u * 0.8, o - u * 0.8, o + w * 0.5, o - w * 0.5] {
            let e = ellipse_distance(&m, &p, &o) - 1.0;
            assert!(e < 1e-14 && e > -1e-14);
        }
    }

    #[test]
    fn detection_looks_ahead_only() {
        let rep = EllipseRepulsion::<f64>::default();
        let p = Vector2::new(0.0, 0.0);
        assert!(rep.detect(&Vector2::new(0.7, 0.0), &p, 0.0));
        assert!(!rep.detect(&Vector2::new(-0.7, 0.0), &p, 0.0)); // inside, but behind
        assert!(!rep.detect(&Vector2::new(0.81, 0.0), &p, 0.0)); // ahead, outside 0.8 m
        assert!(!rep.detect(&Vector2::new(0.1, 0.55), &p, 0.0)); // beyond 0.5 m sideways
        assert!(rep.detect(&Vector2::new(0.0, 0.7), &p, core::f64::consts::FRAC_PI_2));
    }

    #[test]
    fn validate_names_the_field() {
        let bad = EllipseRepulsion { b: -1.0, ..EllipseRepulsion::default() };
        assert!(matches!(bad.validate(), Err(Error::InvalidParameter { field: "b", .. })));
        assert!(EllipseRepulsion::<f32>::default().validate().is_ok());
    }
}
