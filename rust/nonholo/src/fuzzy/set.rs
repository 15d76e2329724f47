//! Membership functions: the triangle and the trapezoid of spec `formation.md` §7.2
//! (`tri(a, b, c)`, `trap(a, b, c, d)`).

use crate::error::{Error, Result};
use crate::math::Real;

/// Where a piecewise-linear function is read at a point: its value, or a one-sided limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The limit from below.
    Left,
    /// The value.
    At,
    /// The limit from above.
    Right,
}

/// A fuzzy set on the real line, piecewise linear with compact support `[a, d]`.
///
/// `Trapezoid { a, b, c, d }` rises linearly on `[a, b]`, is 1 on `[b, c]` and falls on
/// `[c, d]`; `a = b` or `c = d` make a shoulder (1 up to the edge, as `trap(0, 0, 0.03, 0.10)`).
/// `Triangle { a, b, c }` is `Trapezoid { a, b, b, c }`. The same definition as scikit-fuzzy's
/// `trimf` / `trapmf`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields))]
pub enum FuzzySet<T> {
    /// `tri(a, b, c)`: 0 at `a`, 1 at `b`, 0 at `c`.
    Triangle {
        /// Left foot.
        a: T,
        /// Peak.
        b: T,
        /// Right foot.
        c: T,
    },
    /// `trap(a, b, c, d)`: 0 at `a`, 1 on `[b, c]`, 0 at `d`.
    Trapezoid {
        /// Left foot.
        a: T,
        /// Left shoulder.
        b: T,
        /// Right shoulder.
        c: T,
        /// Right foot.
        d: T,
    },
}

impl<T: Real> FuzzySet<T> {
    /// `tri(a, b, c)`.
    pub fn tri(a: f64, b: f64, c: f64) -> Self {
        Self::Triangle { a: T::c(a), b: T::c(b), c: T::c(c) }
    }

    /// `trap(a, b, c, d)`.
    pub fn trap(a: f64, b: f64, c: f64, d: f64) -> Self {
        Self::Trapezoid { a: T::c(a), b: T::c(b), c: T::c(c), d: T::c(d) }
    }

    /// The four corners `[a, b, c, d]` (a triangle's peak counted twice).
    #[inline]
    pub fn corners(&self) -> [T; 4] {
        match *self {
            Self::Triangle { a, b, c } => [a, b, b, c],
            Self::Trapezoid { a, b, c, d } => [a, b, c, d],
        }
    }

    /// Checks the corners: finite, `a ≤ b ≤ c ≤ d`, `a < d`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::InvalidParameter`] naming `field`.
    pub fn validate(&self, field: &'static str) -> Result<()> {
        let [a, b, c, d] = self.corners();
        if ![a, b, c, d].iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite { field });
        }
        if !(a <= b && b <= c && c <= d && a < d) {
            return Err(Error::InvalidParameter {
                field,
                reason: "corners must satisfy a <= b <= c <= d, a < d",
            });
        }
        Ok(())
    }

    /// The membership `μ(x) ∈ [0, 1]`.
    #[inline]
    pub fn membership(&self, x: T) -> T {
        let [a, b, c, d] = self.corners();
        if x < a || x > d {
            T::zero()
        } else if x < b {
            (x - a) / (b - a)
        } else if x <= c {
            T::one()
        } else {
            (d - x) / (d - c)
        }
    }

    /// The set clipped at `h` at `x`, `min(h, μ(x))` (`Side::At`), or its limit from the left or
    /// the right: it is linear between its [knots](FuzzySet::clipped_knots), and at a vertical
    /// edge (`a = b` or `c = d`) the limits differ from each other. The closed-form grid sums
    /// integrate each segment between its end limits.
    #[inline]
    pub fn clipped_at(&self, h: T, x: T, side: Side) -> T {
        let right = match side {
            Side::At => return h.min(self.membership(x)),
            Side::Left => false,
            Side::Right => true,
        };
        let [a, b, c, d] = self.corners();
        let [_, r, f, _] = self.clipped_knots(h);
        let rising = |x: T| h.min((x - a) / (b - a));
        let falling = |x: T| h.min((d - x) / (d - c));
        if right {
            if x < a || x >= d {
                T::zero()
            } else if x < r {
                rising(x)
            } else if x < f {
                h
            } else {
                falling(x)
            }
        } else if x <= a || x > d {
            T::zero()
        } else if x <= r {
            rising(x)
        } else if x <= f {
            h
        } else {
            falling(x)
        }
    }

    /// The set clipped at `h` (Mamdani's min implication), `min(h, μ(x))`, as its knots: the
    /// points `[a, r, f, d]` with `r = a + h (b − a)`, `f = d − h (d − c)` between which it is
    /// linear (0 outside `[a, d]`, `h` on `[r, f]`).
    #[inline]
    pub fn clipped_knots(&self, h: T) -> [T; 4] {
        let [a, b, c, d] = self.corners();
        [a, a + h * (b - a), d - h * (d - c), d]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memberships_of_triangles_trapezoids_and_shoulders() {
        let t = FuzzySet::<f64>::tri(-0.5, 0.0, 0.5);
        assert_eq!(
            [t.membership(-0.5), t.membership(-0.25), t.membership(0.0), t.membership(0.4)],
            [0.0, 0.5, 1.0, 0.19999999999999996]
        );
        let near = FuzzySet::<f64>::trap(0.0, 0.0, 0.03, 0.10);
        assert_eq!(near.membership(0.0), 1.0);
        assert_eq!(near.membership(-1e-12), 0.0);
        assert!((near.membership(0.065) - 0.5).abs() < 1e-12);
        let back = FuzzySet::<f64>::trap(-core::f64::consts::PI, -core::f64::consts::PI, -2.0, -1.2);
        assert_eq!(back.membership(-core::f64::consts::PI), 1.0);
        assert!((back.membership(-1.6) - 0.5).abs() < 1e-12);
        for bad in [
            FuzzySet::<f64>::tri(0.0, -1.0, 1.0),
            FuzzySet::tri(0.0, 0.0, 0.0),
            FuzzySet::trap(0.0, 1.0, 0.5, 2.0),
        ] {
            assert!(matches!(bad.validate("set"), Err(Error::InvalidParameter { field: "set", .. })));
        }
        assert_eq!(
            FuzzySet::<f64>::tri(0.0, f64::NAN, 1.0).validate("s"),
            Err(Error::NonFinite { field: "s" })
        );
    }
}
