//! The virtual goal of an avoidance episode (spec `mpc-apf.md` §6).

use super::{check_non_negative, ellipse_distance, MIN_CENTRE_DISTANCE};
use crate::error::{check_positive, Result};
use crate::math::{Matrix2, Real, Vector2};

/// Below this `|heading × d|` the obstacle counts as dead ahead and the robot passes on the left
/// (spec `mpc-apf.md` §6, step 2: ties go left).
const SIDE_TIE: f64 = 1e-9;

/// Settings of [`virtual_goal`]; defaults are the spec's `mpc-apf.md` §6 values (RECONSTRUCTED).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualGoalSettings<T> {
    /// Distance `d_f` [m] of the goal beyond the obstacle, along the obstacle vector (`> 0`, so
    /// the obstacle is behind the robot at the hand-over). Default 0.6 m.
    pub d_f: T,
    /// Sideways offset `d_l` [m] of the goal (`>= 0`). Default 0.45 m.
    pub d_l: T,
    /// Smallest ellipse distance `ρ_g` of the goal from the obstacle in the frozen metric
    /// (`> 0`; the supervisor requires `ρ_g >= ρ₀`, outside the repulsive ellipse, so the
    /// minimum of the total potential is at the goal). Default 1.05.
    pub rho_g: T,
}

impl<T: Real> Default for VirtualGoalSettings<T> {
    fn default() -> Self {
        Self { d_f: T::c(0.6), d_l: T::c(0.45), rho_g: T::c(1.05) }
    }
}

impl<T: Real> VirtualGoalSettings<T> {
    /// Checks `d_f > 0`, `d_l >= 0`, `ρ_g > 0`, all finite.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::error::Error::InvalidParameter) /
    /// [`Error::NonFinite`](crate::error::Error::NonFinite) naming `d_f`, `d_l` or `rho_g`.
    pub fn validate(&self) -> Result<()> {
        check_positive("d_f", self.d_f)?;
        check_non_negative("d_l", self.d_l)?;
        check_positive("rho_g", self.rho_g)?;
        Ok(())
    }
}

/// The side the robot passes an obstacle on (spec `mpc-apf.md` §6, step 2): with
/// `c = cos θ d_y − sin θ d_x` the z-component of heading × `d`, `d = p_o − p`,
///
/// $$s = \begin{cases}-1 & c > 10^{-9}\ \text{(obstacle left of the heading: pass on the right)}\\
///   +1 & \text{otherwise (right or dead ahead: pass on the left)}\end{cases}$$
///
/// ```
/// use nonholo::math::Vector2;
/// use nonholo::potential::pass_side;
/// assert_eq!(pass_side(0.0, &Vector2::new(1.0, 0.2)), -1.0); // obstacle on the left
/// assert_eq!(pass_side(0.0, &Vector2::new(1.0, 0.0)), 1.0); // dead ahead: left
/// ```
#[inline]
pub fn pass_side<T: Real>(theta: T, d: &Vector2<T>) -> T {
    let (s, c) = theta.sincos();
    if c * d[1] - s * d[0] > T::c(SIDE_TIE) {
        -T::one()
    } else {
        T::one()
    }
}

/// The virtual goal of spec `mpc-apf.md` §6, evaluated once at the detection instant from the
/// robot position `p`, heading `θ`, obstacle `p_o` and the frozen ellipse matrix `M* = M(θ)`:
///
/// 1. `d = p_o − p`, `d̂ = d/‖d‖`, `n̂ = R(π/2) d̂` (left normal);
/// 2. the side `s` = [`pass_side`]`(θ, d)`;
/// 3. the raw goal `g₀ = p_o + d_f d̂ + s d_l n̂`;
/// 4. kept outside the repulsive ellipse: with `ρ*(g₀) = √((g₀ − p_o)ᵀ M* (g₀ − p_o))`,
///
/// $$g = \begin{cases} p_o + \dfrac{\rho_g}{\rho^*(g_0)}\,(g_0 - p_o) & \rho^*(g_0) < \rho_g\\
///   g_0 & \text{otherwise,}\end{cases}$$
///
/// so `ρ*(g) >= ρ_g` in every case. The rule is pure and deterministic.
///
/// Degenerate inputs (not in the spec): for `‖d‖ < 10⁻⁹` (the robot on the obstacle) `d̂` is the
/// heading `(cos θ, sin θ)`; settings that do not [validate](VirtualGoalSettings::validate)
/// with `g₀ = p_o` scale `d̂` instead of `g₀ − p_o`, so the result is always finite.
///
/// ```
/// use nonholo::math::Vector2;
/// use nonholo::potential::{ellipse_distance, virtual_goal, EllipseRepulsion, VirtualGoalSettings};
/// let (p, theta, p_o) = (Vector2::new(0.0, 0.0), 0.0, Vector2::new(0.7, 0.0));
/// let m = EllipseRepulsion::<f64>::default().matrix(theta);
/// let g = virtual_goal(&p, theta, &p_o, &m, &VirtualGoalSettings::default());
/// assert!((g - Vector2::new(1.3, 0.45)).norm() < 1e-12); // dead ahead: beyond it, on the left
/// assert!(ellipse_distance(&m, &g, &p_o) >= 1.05);
/// ```
pub fn virtual_goal<T: Real>(
    p: &Vector2<T>,
    theta: T,
    p_o: &Vector2<T>,
    m_star: &Matrix2<T>,
    settings: &VirtualGoalSettings<T>,
) -> Vector2<T> {
    let d = p_o - p;
    let norm = d.norm();
    let d_hat = if norm > T::c(MIN_CENTRE_DISTANCE) {
        d / norm
    } else {
        let (s, c) = theta.sincos();
        Vector2::new(c, s)
    };
    let n_hat = Vector2::new(-d_hat[1], d_hat[0]);
    let side = pass_side(theta, &d);
    let mut offset = d_hat * settings.d_f + n_hat * (side * settings.d_l);
    let mut rho = ellipse_distance(m_star, &offset, &Vector2::zeros());
    if !(rho > T::zero()) {
        offset = d_hat;
        rho = ellipse_distance(m_star, &offset, &Vector2::zeros());
    }
    if rho < settings.rho_g {
        p_o + offset * (settings.rho_g / rho)
    } else {
        p_o + offset
    }
}
