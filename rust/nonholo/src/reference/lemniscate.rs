//! Lemniscate-of-Gerono (figure-eight) reference.

use crate::error::{check_magnitude, check_positive, Error, Result};
use crate::math::{Real, Vector2};
use crate::reference::{RefSample, Reference};

/// A figure-eight, the lemniscate of Gerono $x^4 = a^2(x^2 - y^2)$ about centre `c`, with lobes
/// at $x = \pm a$, one lap per period $2\pi/|\Omega|$:
///
/// $$x = c_x + a\sin\Omega t,\qquad y = c_y + a\sin\Omega t\cos\Omega t = c_y + \tfrac a2\sin 2\Omega t$$
///
/// $$\dot r = a\Omega\,[\cos\Omega t,\ \cos 2\Omega t],\qquad
///   \ddot r = -a\Omega^2\,[\sin\Omega t,\ 2\sin 2\Omega t]$$
///
/// It starts at the centre heading along $(1, 1)$ for $\Omega > 0$ (the right lobe is run
/// clockwise, the left one counter-clockwise); $\Omega < 0$ runs the same curve backwards. The
/// speed $a|\Omega|\sqrt{\cos^2\Omega t + \cos^2 2\Omega t}$ never vanishes: it is
/// $a|\Omega|$ at the lobe tips, $\sqrt2\,a|\Omega|$ at the crossing, and at least
/// $\tfrac{\sqrt7}{4}a|\Omega|$ (where $\cos^2\Omega t = 3/8$).
///
/// ```
/// use nonholo::prelude::*;
/// let l = Lemniscate::new(2.0, 0.5, [1.0, 0.0]).unwrap();
/// let s = l.sample(0.0);
/// assert!((s.pos - Vector2::new(1.0, 0.0)).norm() < 1e-12);
/// assert!((s.vel - Vector2::new(1.0, 1.0)).norm() < 1e-12);
/// let tip = l.sample(l.period() / 4.0).pos; // right lobe tip (c_x + a, c_y)
/// assert!((tip - Vector2::new(3.0, 0.0)).norm() < 1e-12);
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
pub struct Lemniscate<T> {
    /// Half-width `a` \[m\] (centre to lobe tip), > 0.
    pub a: T,
    /// Rate `Ω` \[rad/s\], ≠ 0 (sign = direction).
    pub omega: T,
    /// Centre (the crossing point) \[m\].
    #[cfg_attr(feature = "serde", serde(with = "crate::math::serde_vec2", default = "crate::math::zero2"))]
    pub center: Vector2<T>,
}

impl<T: Real> Lemniscate<T> {
    /// A lemniscate reference.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for NaN/inf in `a`, `omega` or `center`; [`Error::InvalidParameter`]
    /// for a value beyond [`crate::error::MAX_MAGNITUDE`], `a ≤ 0` (field `"a"`) or `omega = 0` (field `"omega"`: the period would be infinite).
    pub fn new(a: T, omega: T, center: [T; 2]) -> Result<Self> {
        check_positive("a", a)?;
        // Within the world bound every sample (a·ω² at most) stays finite.
        check_magnitude("a", a.to_f64())?;
        check_magnitude("omega", omega.to_f64())?;
        check_magnitude("center", center[0].to_f64())?;
        check_magnitude("center", center[1].to_f64())?;
        if omega == T::zero() {
            return Err(Error::InvalidParameter { field: "omega", reason: "must be nonzero" });
        }
        Ok(Self { a, omega, center: Vector2::new(center[0], center[1]) })
    }

    /// The lap period $2\pi/|\Omega|$ \[s\].
    #[inline]
    pub fn period(&self) -> T {
        T::two_pi() / self.omega.abs()
    }
}

impl<T: Real> Reference<T> for Lemniscate<T> {
    #[inline]
    fn sample(&self, t: T) -> RefSample<T> {
        let (s1, c1) = (self.omega * t).sincos();
        let (s2, c2) = (T::c(2.0) * self.omega * t).sincos();
        let a = self.a;
        let aw = a * self.omega;
        let aw2 = aw * self.omega;
        RefSample {
            pos: self.center + Vector2::new(a * s1, a * T::c(0.5) * s2),
            vel: Vector2::new(c1, c2) * aw,
            acc: Vector2::new(-s1, -T::c(2.0) * s2) * aw2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::testing::assert_derivatives;

    #[test]
    fn derivatives_match_finite_differences() {
        for w in [0.5, -1.3] {
            let l = Lemniscate::new(2.0, w, [1.0, -1.0]).unwrap();
            assert_derivatives(&l, (0..100).map(|k| -3.0 + k as f64 * 0.29), 1e-7);
        }
    }

    #[test]
    fn lies_on_the_gerono_curve() {
        let l = Lemniscate::new(2.0, 0.7, [1.0, -1.0]).unwrap();
        for k in 0..500 {
            let p = l.sample(k as f64 * 0.05).pos - l.center;
            let (x2, y2) = (p[0] * p[0], p[1] * p[1]);
            assert!((x2 * x2 - 4.0 * (x2 - y2)).abs() < 1e-12, "{p}");
            assert!(p[0].abs() <= 2.0 + 1e-12 && p[1].abs() <= 1.0 + 1e-12);
        }
    }

    #[test]
    fn one_lap_returns_and_crosses_at_half_period() {
        let l = Lemniscate::new(2.0, 0.7, [1.0, -1.0]).unwrap();
        let (a, b) = (l.sample(0.3), l.sample(0.3 + l.period()));
        assert!((a.pos - b.pos).norm() < 1e-12 && (a.vel - b.vel).norm() < 1e-12);
        // Back at the crossing at half a lap, heading along (-1, 1)·aΩ: the other diagonal.
        let s = l.sample(l.period() / 2.0);
        assert!((s.pos - l.center).norm() < 1e-12);
        assert!((s.vel - Vector2::new(-1.4, 1.4)).norm() < 1e-12);
    }

    #[test]
    fn speed_bounds_and_lobe_direction() {
        let l = Lemniscate::new(2.0, 0.5, [0.0, 0.0]).unwrap();
        let vmin = 7f64.sqrt() / 4.0 * 2.0 * 0.5;
        let mut lo = f64::INFINITY;
        for k in 0..20_000 {
            let s = l.sample(k as f64 * l.period() / 20_000.0);
            assert!(s.speed() >= vmin * (1.0 - 1e-12));
            lo = lo.min(s.speed());
        }
        assert!(lo < vmin * (1.0 + 1e-6));
        // Right tip at T/4 moving down (clockwise lobe), left tip at 3T/4 moving down too
        // (counter-clockwise lobe).
        let (r, left) = (l.sample(l.period() / 4.0), l.sample(0.75 * l.period()));
        assert!((r.vel - Vector2::new(0.0, -1.0)).norm() < 1e-12);
        assert!((left.pos - Vector2::new(-2.0, 0.0)).norm() < 1e-12);
        assert!((left.vel - Vector2::new(0.0, -1.0)).norm() < 1e-12);
        assert!(r.turn_rate() < 0.0 && left.turn_rate() > 0.0);
    }

    #[test]
    fn rejects_bad_parameters() {
        let o = [0.0, 0.0];
        assert!(matches!(Lemniscate::new(0.0, 1.0, o), Err(Error::InvalidParameter { field: "a", .. })));
        assert!(matches!(Lemniscate::new(-2.0, 1.0, o), Err(Error::InvalidParameter { field: "a", .. })));
        assert!(matches!(Lemniscate::new(1.0, 0.0, o), Err(Error::InvalidParameter { field: "omega", .. })));
        assert!(matches!(Lemniscate::new(f64::NAN, 1.0, o), Err(Error::NonFinite { field: "a" })));
        assert!(matches!(Lemniscate::new(1.0, f64::INFINITY, o), Err(Error::NonFinite { field: "omega" })));
        assert!(matches!(
            Lemniscate::new(1.0, 1.0, [0.0, f64::NAN]),
            Err(Error::NonFinite { field: "center" })
        ));
    }

    #[test]
    fn runs_in_f32() {
        let l = Lemniscate::<f32>::new(2.0, 0.5, [0.0, 0.0]).unwrap();
        let tip = l.sample(l.period() / 4.0);
        assert!((tip.pos - Vector2::new(2.0f32, 0.0)).norm() < 1e-5);
        assert!((tip.speed() - 1.0).abs() < 1e-5);
    }
}
