//! Khatib's FIRAS repulsion in the signed clearance (Khatib 1986).

use super::{centre_distance, check_non_negative};
use crate::error::{check_positive, Error, Result};
use crate::math::{Lane, Real, Vector2};
#[cfg(feature = "alloc")]
use crate::obstacles::ObstacleField;

/// FIRAS ("force inducing an artificial repulsion from the surface", Khatib 1986) in the
/// signed clearance `ρ` between the robot disc and an obstacle:
///
/// $$U(\rho) = \begin{cases}\tfrac12\,\eta\left(\dfrac1{\rho^*} - \dfrac1{\rho_0}\right)^2,
///   & \rho^* \le \rho_0\\ 0, & \text{otherwise}\end{cases}\qquad
///   \rho^* = \max(\rho, \rho_{\min}),$$
///
/// $$F = -\nabla U = \eta\left(\frac1{\rho^*} - \frac1{\rho_0}\right)\frac{1}{(\rho^*)^2}\, n
///   \quad(\rho^* \le \rho_0),\qquad 0\ \text{otherwise},$$
///
/// with `n = ∇ρ` the unit outward normal. `U` and `F` vanish continuously at the influence
/// distance `ρ = ρ₀`. Below the guard (`ρ < ρ_min`, touching or penetrating) `U` is flat and
/// `F` keeps its largest value `η(1/ρ_min − 1/ρ₀)/ρ_min²` along `n`, pushing the robot out;
/// there `F` is a saturated extension, not a gradient. The same law in the metric of an
/// ellipse is [`EllipseRepulsion`](super::EllipseRepulsion) (spec `mpc-apf.md` §5.1).
///
/// ```
/// use nonholo::potential::Firas;
/// let firas = Firas::<f64>::default(); // η = 0.5, ρ₀ = 1 m
/// assert_eq!(firas.potential(1.5), 0.0);
/// assert!((firas.potential(0.5) - 0.25).abs() < 1e-15); // ½·0.5·(2 − 1)²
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
pub struct Firas<T> {
    /// Gain `η` (`>= 0`). Default 0.5 (the value of spec `mpc-apf.md` §5.1, NEW here).
    pub eta: T,
    /// Influence distance `ρ₀` \[m\] (`> 0`): no force beyond it. Default 1.0 m (NEW).
    pub rho0: T,
    /// Guard `ρ_min` \[m\] (`0 < ρ_min < ρ₀`) on the clearance. Default 10⁻³ m (as spec
    /// `mpc-apf.md` §5.1).
    pub rho_min: T,
}

impl<T: Real> Default for Firas<T> {
    fn default() -> Self {
        Self { eta: T::c(0.5), rho0: T::c(1.0), rho_min: T::c(1e-3) }
    }
}

impl<T: Real> Firas<T> {
    /// Checks `η >= 0`, `ρ₀ > 0`, `0 < ρ_min < ρ₀`, all finite.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming `eta`, `rho0` or `rho_min`.
    pub fn validate(&self) -> Result<()> {
        check_non_negative("eta", self.eta)?;
        check_positive("rho0", self.rho0)?;
        check_positive("rho_min", self.rho_min)?;
        if self.rho_min >= self.rho0 {
            return Err(Error::InvalidParameter { field: "rho_min", reason: "must be < rho0" });
        }
        // Within the world bound every potential and gradient stays finite.
        crate::error::check_magnitude("eta", self.eta.to_f64())?;
        crate::error::check_magnitude("rho0", self.rho0.to_f64())?;
        crate::error::check_scale("rho_min", self.rho_min)?;
        Ok(())
    }

    /// The potential `U(ρ)` of the clearance `ρ`.
    #[inline]
    pub fn potential(&self, rho: T) -> T {
        let rho = rho.max(self.rho_min);
        if rho > self.rho0 {
            return T::zero();
        }
        let k = T::one() / rho - T::one() / self.rho0;
        T::c(0.5) * self.eta * k * k
    }

    /// The force magnitude `−U'(ρ) = η(1/ρ* − 1/ρ₀)/ρ*²` (0 beyond `ρ₀`).
    #[inline]
    pub fn magnitude(&self, rho: T) -> T {
        self.magnitude_lanes(rho)
    }

    /// [`Firas::magnitude`] per lane (the one definition; branch-free: the value beyond `ρ₀`
    /// is computed and discarded).
    #[inline(always)]
    pub fn magnitude_lanes<L: Lane<T>>(&self, rho: L) -> L {
        let rho = rho.max(L::splat(self.rho_min));
        let (one, rho0) = (L::splat(T::one()), L::splat(self.rho0));
        let m = L::splat(self.eta) * (one / rho - one / rho0) / (rho * rho);
        L::select(rho.gt(rho0), L::splat(T::zero()), m)
    }

    /// The force `F = −U'(ρ) n` for clearance `ρ` and unit outward normal `n`, e.g.
    /// [`Contact::normal`](crate::obstacles::Contact::normal).
    #[inline]
    pub fn force(&self, rho: T, normal: &Vector2<T>) -> Vector2<T> {
        normal * self.magnitude(rho)
    }

    /// `U(d − D)` of a circle obstacle of inflated size `size = D` (obstacle radius plus robot
    /// radius) centred at `centre`; `d = max(‖p − centre‖, 10⁻⁹)`.
    #[inline]
    pub fn circle_potential(&self, p: &Vector2<T>, centre: &Vector2<T>, size: T) -> T {
        let (d, _) = centre_distance(p, centre);
        self.potential(d - size)
    }

    /// Force of a circle obstacle: `−U'(d − D) (p − centre)/d`.
    #[inline]
    pub fn circle_force(&self, p: &Vector2<T>, centre: &Vector2<T>, size: T) -> Vector2<T> {
        let (d, n) = centre_distance(p, centre);
        self.force(d - size, &n)
    }
}

#[cfg(feature = "alloc")]
impl Firas<f64> {
    /// `Σ_i F(ρ_i)` over the obstacles whose signed distance `ρ_i` to the robot disc (radius
    /// `r`, at `p`, time `t`) is within `ρ₀` ([`ObstacleField::for_each_within`]); exact, since
    /// the others contribute nothing.
    pub fn field_force(&self, field: &ObstacleField, p: &Vector2<f64>, r: f64, t: f64) -> Vector2<f64> {
        let mut f = Vector2::zeros();
        field.for_each_within(p, r, t, self.rho0, |_, c| f += self.force(c.distance, &c.normal));
        f
    }

    /// `Σ_i U(ρ_i)` over the obstacles within `ρ₀`.
    pub fn field_potential(&self, field: &ObstacleField, p: &Vector2<f64>, r: f64, t: f64) -> f64 {
        let mut u = 0.0;
        field.for_each_within(p, r, t, self.rho0, |_, c| u += self.potential(c.distance));
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vanishes_at_the_influence_distance_and_saturates_inside() {
        let f = Firas::<f64>::default();
        assert_eq!(f.potential(f.rho0), 0.0);
        assert_eq!(f.magnitude(f.rho0), 0.0);
        assert_eq!(f.magnitude(2.0), 0.0);
        assert_eq!(f.magnitude(-0.3), f.magnitude(f.rho_min));
        assert!(f.magnitude(f.rho_min) > f.magnitude(0.01));
    }

    #[test]
    fn validate_names_the_field() {
        let bad = Firas { eta: 0.5, rho0: 1.0, rho_min: 1.0 };
        assert!(matches!(bad.validate(), Err(Error::InvalidParameter { field: "rho_min", .. })));
        assert!(Firas::<f32>::default().validate().is_ok());
    }
}
