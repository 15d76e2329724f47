//! Archimedean spiral reference (spec `spherical.md` §6, Eq. 54).

use crate::error::{check_magnitude, Error, Result};
use crate::math::{Real, Vector2};
use crate::reference::{RefSample, Reference};

/// An Archimedean spiral about centre `c`: radius $\rho(t) = r_0 + c_r t$ growing (or shrinking)
/// linearly while the angle $\omega t$ turns at rate `ω` (counter-clockwise for $\omega > 0$):
///
/// $$x = c_x + (r_0 + c_r t)\cos\omega t,\qquad y = c_y + (r_0 + c_r t)\sin\omega t$$
///
/// $$\dot x = c_r\cos\omega t - (r_0 + c_r t)\,\omega\sin\omega t,\qquad
///   \dot y = c_r\sin\omega t + (r_0 + c_r t)\,\omega\cos\omega t$$
///
/// $$\ddot x = -2c_r\omega\sin\omega t - (r_0 + c_r t)\,\omega^2\cos\omega t,\qquad
///   \ddot y = 2c_r\omega\cos\omega t - (r_0 + c_r t)\,\omega^2\sin\omega t$$
///
/// (`c_r` is the constructor's `c`, the radial rate in m/s.) The formula is used as is for every
/// `t`: the radius $\rho(t)$ is *signed*, so for `c < 0` the spiral shrinks to the centre at
/// $t = r_0/|c|$ and then grows again on the opposite side, and for `t < -r_0/c` (negative
/// times, `c > 0`) it is likewise reflected through the centre. The intended range is the one
/// where $\rho(t) \ge 0$.
///
/// ```
/// use nonholo::prelude::*;
/// // The spec's spiral: r0 = 1 m, c = 0.15 m/s, ω = 2π/30 rad/s.
/// let s = Spiral::new(1.0, 0.15, 2.0 * core::f64::consts::PI / 30.0, [0.0, 0.0]).unwrap();
/// let p = s.sample(12.0).pos;
/// assert!((p - Vector2::new(-2.265, 1.646)).norm() < 1e-3);
/// assert!((s.radius(12.0) - 2.8).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "T: Real + serde::Serialize",
        deserialize = "T: Real + serde::Deserialize<'de>"
    ))
)]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Spiral<T> {
    /// Initial radius `r₀` \[m\], ≥ 0.
    pub r0: T,
    /// Radial rate `c` \[m/s\] (> 0 if `r₀ = 0`).
    pub c: T,
    /// Angular rate `ω` \[rad/s\] (sign = direction; 0 gives a straight radial line).
    pub omega: T,
    /// Centre \[m\].
    #[cfg_attr(feature = "serde", serde(with = "crate::math::serde_vec2", default = "crate::math::zero2"))]
    pub center: Vector2<T>,
}

impl<T: Real> Spiral<T> {
    /// A spiral reference.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for NaN/inf in `r0`, `c`, `omega` or `center`;
    /// [`Error::InvalidParameter`] for a value beyond [`crate::error::MAX_MAGNITUDE`], `r0 < 0` (field `"r0"`) or for `r0 = 0` with `c ≤ 0`
    /// (field `"c"`: the reference would sit at the centre, or start there with a negative
    /// radius).
    pub fn new(r0: T, c: T, omega: T, center: [T; 2]) -> Result<Self> {
        // Within the world bound every sample at a time within it stays finite.
        check_magnitude("r0", r0.to_f64())?;
        check_magnitude("c", c.to_f64())?;
        check_magnitude("omega", omega.to_f64())?;
        check_magnitude("center", center[0].to_f64())?;
        check_magnitude("center", center[1].to_f64())?;
        if r0 < T::zero() {
            return Err(Error::InvalidParameter { field: "r0", reason: "must be >= 0" });
        }
        if r0 == T::zero() && c <= T::zero() {
            return Err(Error::InvalidParameter { field: "c", reason: "must be > 0 when r0 = 0" });
        }
        Ok(Self { r0, c, omega, center: Vector2::new(center[0], center[1]) })
    }

    /// The signed radius $\rho(t) = r_0 + c\,t$ \[m\].
    #[inline]
    pub fn radius(&self, t: T) -> T {
        self.r0 + self.c * t
    }
}

impl<T: Real> Reference<T> for Spiral<T> {
    #[inline]
    fn sample(&self, t: T) -> RefSample<T> {
        let (s, co) = (self.omega * t).sincos();
        let (rho, c, w) = (self.radius(t), self.c, self.omega);
        let two = T::c(2.0);
        RefSample {
            pos: self.center + Vector2::new(co, s) * rho,
            vel: Vector2::new(c * co - rho * w * s, c * s + rho * w * co),
            acc: Vector2::new(-two * c * w * s - rho * w * w * co, two * c * w * co - rho * w * w * s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::testing::assert_derivatives;
    use core::f64::consts::PI;

    #[test]
    fn derivatives_match_finite_differences() {
        for (r0, c, w) in [(1.0, 0.15, 2.0 * PI / 30.0), (3.0, -0.2, -0.8), (0.0, 0.5, 1.7), (2.0, 0.1, 0.0)]
        {
            let s = Spiral::new(r0, c, w, [0.5, -1.5]).unwrap();
            assert_derivatives(&s, (0..120).map(|k| -2.0 + k as f64 * 0.37), 1e-7);
        }
    }

    #[test]
    fn radius_is_r0_plus_ct() {
        let s = Spiral::new(1.0, 0.15, 2.0 * PI / 30.0, [2.0, 3.0]).unwrap();
        for k in 0..400 {
            let t = k as f64 * 0.1;
            let r = (s.sample(t).pos - s.center).norm();
            assert!((r - (1.0 + 0.15 * t)).abs() < 1e-12, "t={t}: {r}");
            assert!((s.radius(t) - (1.0 + 0.15 * t)).abs() < 1e-15);
        }
    }

    #[test]
    fn turns_counter_clockwise_for_positive_omega() {
        let w = 2.0 * PI / 30.0;
        for (omega, sign) in [(w, 1.0), (-w, -1.0)] {
            let s = Spiral::new(1.0, 0.15, omega, [0.0, 0.0]).unwrap();
            assert!((s.sample(0.0).pos - Vector2::new(1.0, 0.0)).norm() < 1e-15);
            let p = s.sample(7.5).pos; // a quarter turn
            assert!((p - Vector2::new(0.0, sign * (1.0 + 0.15 * 7.5))).norm() < 1e-12);
        }
    }

    #[test]
    fn matches_the_spec_table_point() {
        // spherical.md §6: r_spiral(12) = (−2.265, 1.646).
        let s = Spiral::new(1.0, 0.15, 2.0 * PI / 30.0, [0.0, 0.0]).unwrap();
        let p = s.sample(12.0).pos;
        assert!((p - Vector2::new(-2.265, 1.646)).norm() < 1e-3, "{p}");
    }

    #[test]
    fn rejects_bad_parameters() {
        let o = [0.0, 0.0];
        assert!(matches!(Spiral::new(-0.1, 0.1, 1.0, o), Err(Error::InvalidParameter { field: "r0", .. })));
        assert!(matches!(Spiral::new(0.0, 0.0, 1.0, o), Err(Error::InvalidParameter { field: "c", .. })));
        assert!(matches!(Spiral::new(0.0, -0.1, 1.0, o), Err(Error::InvalidParameter { field: "c", .. })));
        assert!(matches!(Spiral::new(f64::NAN, 0.1, 1.0, o), Err(Error::NonFinite { field: "r0" })));
        assert!(matches!(Spiral::new(1.0, f64::INFINITY, 1.0, o), Err(Error::NonFinite { field: "c" })));
        assert!(matches!(Spiral::new(1.0, 0.1, f64::NAN, o), Err(Error::NonFinite { field: "omega" })));
        assert!(matches!(
            Spiral::new(1.0, 0.1, 1.0, [f64::NAN, 0.0]),
            Err(Error::NonFinite { field: "center" })
        ));
        assert!(matches!(
            Spiral::new(1.0, 0.1, 1.0, [0.0, f64::INFINITY]),
            Err(Error::NonFinite { field: "center" })
        ));
        // Allowed: r0 > 0 with c ≤ 0, and r0 = 0 with c > 0.
        assert!(Spiral::new(1.0, -0.1, 1.0, o).is_ok());
        assert!(Spiral::new(1.0, 0.0, 1.0, o).is_ok());
        assert!(Spiral::new(0.0, 0.1, 1.0, o).is_ok());
    }

    #[test]
    fn runs_in_f32() {
        let s = Spiral::<f32>::new(1.0, 0.15, 0.2, [0.0, 0.0]).unwrap();
        for k in 0..100 {
            let t = k as f32 * 0.4;
            assert!(((s.sample(t).pos - s.center).norm() - s.radius(t)).abs() < 1e-5);
        }
    }
}
