//! Circle reference.

use crate::error::{check_finite, check_magnitude, Error, Result};
use crate::math::{Real, Vector2};
use crate::reference::{RefSample, Reference};

/// A circle of radius `ρ` about centre `c`, travelled at angular rate `Ω` (counter-clockwise for
/// `Ω > 0`) from phase `φ₀`:
///
/// $$r(t) = c + \rho\,[\cos(\Omega t + \varphi_0),\ \sin(\Omega t + \varphi_0)]$$
///
/// ```
/// use nonholo::prelude::*;
/// let c = Circle::new(1.5, -0.3, [0.0, 0.0], core::f64::consts::FRAC_PI_2).unwrap();
/// let s = c.sample(0.0);
/// assert!((s.pos - Vector2::new(0.0, 1.5)).norm() < 1e-12);
/// assert!((s.speed() - 0.45).abs() < 1e-12);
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
pub struct Circle<T> {
    /// Radius `ρ` \[m\], > 0.
    pub radius: T,
    /// Angular rate `Ω` [rad/s] (sign = direction).
    pub omega: T,
    /// Centre `c` \[m\].
    #[cfg_attr(feature = "serde", serde(with = "crate::math::serde_vec2", default = "crate::math::zero2"))]
    pub center: Vector2<T>,
    /// Phase `φ₀` at `t = 0` \[rad\].
    #[cfg_attr(feature = "serde", serde(default = "crate::math::zero"))]
    pub phase: T,
}

impl<T: Real> Circle<T> {
    /// A circle reference.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a radius ≤ 0 or a radius, rate or centre beyond
    /// [`crate::error::MAX_MAGNITUDE`], [`Error::NonFinite`] for NaN/inf anywhere.
    pub fn new(radius: T, omega: T, center: [T; 2], phase: T) -> Result<Self> {
        // Within the world bound, r·ω² (the acceleration) stays finite.
        check_magnitude("radius", radius.to_f64())?;
        check_magnitude("omega", omega.to_f64())?;
        check_magnitude("center", center[0].to_f64())?;
        check_magnitude("center", center[1].to_f64())?;
        check_finite("phase", phase)?;
        if radius <= T::zero() {
            return Err(Error::InvalidParameter { field: "radius", reason: "must be > 0" });
        }
        Ok(Self { radius, omega, center: Vector2::new(center[0], center[1]), phase })
    }
}

impl<T: Real> Reference<T> for Circle<T> {
    #[inline]
    fn sample(&self, t: T) -> RefSample<T> {
        let (s, c) = (self.omega * t + self.phase).sincos();
        let rw = self.radius * self.omega;
        let rw2 = rw * self.omega;
        RefSample {
            pos: self.center + Vector2::new(c, s) * self.radius,
            vel: Vector2::new(-s, c) * rw,
            acc: Vector2::new(-c, -s) * rw2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::testing::assert_derivatives;

    #[test]
    fn derivatives_match_finite_differences() {
        let c = Circle::new(2.0, 0.7, [1.0, -2.0], 0.3).unwrap();
        assert_derivatives(&c, (0..50).map(|k| k as f64 * 0.37), 1e-7);
        let s = c.sample(1.0);
        assert!((s.turn_rate() - 0.7).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(matches!(
            Circle::new(0.0, 1.0, [0.0, 0.0], 0.0),
            Err(Error::InvalidParameter { field: "radius", .. })
        ));
        assert!(matches!(
            Circle::new(1.0, f64::NAN, [0.0, 0.0], 0.0),
            Err(Error::NonFinite { field: "omega" })
        ));
    }
}
