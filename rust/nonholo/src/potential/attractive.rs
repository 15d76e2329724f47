//! The attractive well, the total potential and the steering direction (spec `mpc-apf.md`
//! §5.2–§5.3).

use super::{check_non_negative, EllipseRepulsion};
use crate::error::Result;
use crate::math::{wrap_angle, Matrix2, Real, Vector2};

/// Below this force norm [`steering_direction`] keeps the previous heading (spec `mpc-apf.md`
/// §5.3, degenerate case).
const MIN_STEERING_FORCE: f64 = 1e-9;

/// Khatib's parabolic well around a goal `g` (spec `mpc-apf.md` §5.2, eq. (10); gain
/// RECONSTRUCTED):
///
/// $$P_a(p) = \tfrac12\,\xi\,\lVert p - g\rVert^2,\qquad -\nabla P_a(p) = \xi\,(g - p).$$
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct AttractiveWell<T> {
    /// Gain `ξ` [1/s or N/m, by use] (`>= 0`). Default 1.0 (spec §5.2, RECONSTRUCTED).
    pub xi: T,
}

impl<T: Real> Default for AttractiveWell<T> {
    fn default() -> Self {
        Self { xi: T::one() }
    }
}

impl<T: Real> AttractiveWell<T> {
    /// Checks `ξ` finite and `>= 0`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::error::Error::InvalidParameter) /
    /// [`Error::NonFinite`](crate::error::Error::NonFinite) naming `xi`.
    pub fn validate(&self) -> Result<()> {
        check_non_negative("xi", self.xi)?;
        // Within the world bound every potential and gradient stays finite.
        crate::error::check_magnitude("xi", self.xi.to_f64())?;
        Ok(())
    }

    /// `P_a(p) = ½ ξ ‖p − g‖²`.
    #[inline]
    pub fn potential(&self, p: &Vector2<T>, goal: &Vector2<T>) -> T {
        T::c(0.5) * self.xi * (p - goal).norm_squared()
    }

    /// `−∇P_a(p) = ξ (g − p)`.
    #[inline]
    pub fn force(&self, p: &Vector2<T>, goal: &Vector2<T>) -> Vector2<T> {
        (goal - p) * self.xi
    }
}

/// The total potential of spec `mpc-apf.md` §5.3, eq. (11): `P(p) = P_a(p) + P_r(p)`, with the
/// repulsion of obstacle `p_o` in the frozen metric `m` ([`EllipseRepulsion::matrix`]).
#[inline]
pub fn total_potential<T: Real>(
    well: &AttractiveWell<T>,
    repulsion: &EllipseRepulsion<T>,
    m: &Matrix2<T>,
    p: &Vector2<T>,
    goal: &Vector2<T>,
    p_o: &Vector2<T>,
) -> T {
    well.potential(p, goal) + repulsion.potential(m, p, p_o)
}

/// The negative gradient of the total potential, spec `mpc-apf.md` §5.3, eq. (12):
///
/// $$f(p) = -\nabla P(p) = \xi\,(g - p) - \nabla P_r(p).$$
#[inline]
pub fn total_force<T: Real>(
    well: &AttractiveWell<T>,
    repulsion: &EllipseRepulsion<T>,
    m: &Matrix2<T>,
    p: &Vector2<T>,
    goal: &Vector2<T>,
    p_o: &Vector2<T>,
) -> Vector2<T> {
    well.force(p, goal) + repulsion.force(m, p, p_o)
}

/// The steering direction of spec `mpc-apf.md` §5.3, eq. (13), in (−π, π]:
///
/// $$\theta_d = \operatorname{atan2}(f_y, f_x),$$
///
/// or `previous` when `‖f‖ < 10⁻⁹` (a local minimum of `P`, where the direction is undefined;
/// the AVOID timeout of the supervisor ends such an episode).
///
/// ```
/// use nonholo::math::Vector2;
/// use nonholo::potential::steering_direction;
/// assert!((steering_direction(&Vector2::new(0.0, 2.0), 0.3) - core::f64::consts::FRAC_PI_2).abs() < 1e-15);
/// assert_eq!(steering_direction(&Vector2::new(1e-12, 0.0), 0.3), 0.3);
/// ```
#[inline]
pub fn steering_direction<T: Real>(f: &Vector2<T>, previous: T) -> T {
    if f.norm() < T::c(MIN_STEERING_FORCE) {
        previous
    } else {
        // atan2(−0, x < 0) = −π; wrap to the crate's (−π, π].
        wrap_angle(f[1].atan2(f[0]))
    }
}
