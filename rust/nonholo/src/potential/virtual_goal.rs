//! The virtual goal of an avoidance episode (spec `mpc-apf.md` §6).

use super::{check_non_negative, ellipse_distance, MIN_CENTRE_DISTANCE};
use crate::error::{check_positive, Result};
use crate::math::{Matrix2, Real, Vector2};

/// Below this `|heading × d|` the obstacle counts as dead ahead and the robot passes on the left
/// (spec `mpc-apf.md` §6, step 2: ties go left).
const SIDE_TIE: f64 = 1e-9;

/// Settings of [`virtual_goal`]; defaults are the spec's `mpc-apf.md` §6 values (RECONSTRUCTED).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct VirtualGoalSettings<T> {
    /// Distance `d_f` \[m\] of the goal beyond the obstacle, along the obstacle vector (`> 0`, so
    /// the obstacle is behind the robot at the hand-over). Default 0.6 m.
    pub d_f: T,
    /// Sideways offset `d_l` \[m\] of the goal (`>= 0`). Default 0.45 m.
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
        // Within the world bound every potential and gradient stays finite.
        crate::error::check_magnitude("d_f", self.d_f.to_f64())?;
        crate::error::check_magnitude("d_l", self.d_l.to_f64())?;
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
    if rho <= T::zero() {
        offset = d_hat;
        rho = ellipse_distance(m_star, &offset, &Vector2::zeros());
    }
    if rho < settings.rho_g {
        p_o + offset * (settings.rho_g / rho)
    } else {
        p_o + offset
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;
    use crate::math::SplitMix64;
    use crate::potential::ellipse_matrix;

    /// The §6 rule written out independently: angles instead of vectors, and `ρ*` from the
    /// semi-axis projections `ρ² = a·along² + b·across²` instead of the matrix.
    /// Returns the goal and `ρ*(g₀)`.
    fn by_hand(
        p: [f64; 2],
        theta: f64,
        p_o: [f64; 2],
        a: f64,
        b: f64,
        s: &VirtualGoalSettings<f64>,
    ) -> ([f64; 2], f64) {
        let alpha = (p_o[1] - p[1]).atan2(p_o[0] - p[0]);
        let left = (alpha - theta).sin() > 0.0; // obstacle left of the heading
        let side = if left { -1.0 } else { 1.0 };
        let beta = alpha + side * core::f64::consts::FRAC_PI_2;
        let off = [s.d_f * alpha.cos() + s.d_l * beta.cos(), s.d_f * alpha.sin() + s.d_l * beta.sin()];
        let along = off[0] * theta.cos() + off[1] * theta.sin();
        let across = -off[0] * theta.sin() + off[1] * theta.cos();
        let rho = (a * along * along + b * across * across).sqrt();
        let k = if rho < s.rho_g { s.rho_g / rho } else { 1.0 };
        ([p_o[0] + k * off[0], p_o[1] + k * off[1]], rho)
    }

    #[test]
    fn goal_follows_the_rule_written_by_hand_and_stays_outside_rho_g() {
        let s = VirtualGoalSettings::<f64>::default();
        let (a, b) = (1.5625, 4.0);
        let mut rng = SplitMix64::new(0x9e37_79b9_7f4a_7c15);
        let mut scaled = 0;
        for _ in 0..2000 {
            let p = [rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)];
            let theta = rng.range(-3.1, 3.1);
            // An obstacle in the forward detection ellipse (the case the supervisor sees).
            let (along, across) = (rng.range(0.05, 0.8), rng.range(-0.5, 0.5));
            let p_o = [
                p[0] + along * theta.cos() - across * theta.sin(),
                p[1] + along * theta.sin() + across * theta.cos(),
            ];
            let m = ellipse_matrix(a, b, theta);
            let (pv, ov) = (Vector2::new(p[0], p[1]), Vector2::new(p_o[0], p_o[1]));
            let g = virtual_goal(&pv, theta, &ov, &m, &s);
            let (want, raw) = by_hand(p, theta, p_o, a, b, &s);
            assert!((g - Vector2::new(want[0], want[1])).norm() < 1e-12, "{g:?} vs {want:?}");
            // ρ*(g) >= ρ_g, with equality exactly when the scaling applied.
            let rho = ellipse_distance(&m, &g, &ov);
            assert!(rho >= s.rho_g - 1e-12, "rho*(g) = {rho}");
            if raw < s.rho_g {
                scaled += 1;
                assert!((rho - s.rho_g).abs() < 1e-12);
            }
            // Beyond the obstacle along d, and on the side of the rule.
            let d = ov - pv;
            let rel = g - ov;
            assert!(rel.dot(&d) > 0.0);
            let cross = d[0] * rel[1] - d[1] * rel[0]; // > 0: goal left of the line p → p_o
            assert_eq!(cross > 0.0, pass_side(theta, &d) > 0.0);
            // Deterministic, bit for bit.
            assert_eq!(virtual_goal(&pv, theta, &ov, &m, &s), g);
        }
        assert!(scaled > 100 && scaled < 1900, "both branches of step 4 are exercised ({scaled} scaled)");
    }

    #[test]
    fn side_rule_of_section_6() {
        // θ = 0: left is +y.
        assert_eq!(pass_side(0.0, &Vector2::new(0.5, 0.1)), -1.0); // left: pass on the right
        assert_eq!(pass_side(0.0, &Vector2::new(0.5, -0.1)), 1.0); // right: pass on the left
        assert_eq!(pass_side(0.0, &Vector2::new(0.5, 0.0)), 1.0); // dead ahead: left
        assert_eq!(pass_side(0.0, &Vector2::new(0.5, 5e-10)), 1.0); // within the tie band
                                                                    // Heading north: an obstacle at −x is on the left.
        assert_eq!(pass_side(core::f64::consts::FRAC_PI_2, &Vector2::new(-0.2, 0.6)), -1.0);
        // Dead ahead, θ = 0, p_o = (0.7, 0): g₀ = (1.3, 0.45), ρ*(g₀)² = 1.5625·0.36 + 4·0.2025.
        let m = ellipse_matrix(1.5625, 4.0, 0.0);
        let g = virtual_goal(
            &Vector2::zeros(),
            0.0,
            &Vector2::new(0.7, 0.0),
            &m,
            &VirtualGoalSettings::default(),
        );
        assert!((g - Vector2::new(1.3, 0.45)).norm() < 1e-15);
        // Obstacle left at 45°: the goal is right of the line and scaled onto ρ* = 1.05.
        let p_o = Vector2::new(0.3, 0.3);
        let g = virtual_goal(&Vector2::zeros(), 0.0, &p_o, &m, &VirtualGoalSettings::default());
        let h = core::f64::consts::FRAC_1_SQRT_2;
        let off = Vector2::new(0.6 * h + 0.45 * h, 0.6 * h - 0.45 * h); // d_f d̂ − d_l n̂
        let rho = (1.5625 * off[0] * off[0] + 4.0 * off[1] * off[1]).sqrt();
        assert!(rho < 1.05);
        assert!((g - (p_o + off * (1.05 / rho))).norm() < 1e-15);
    }

    #[test]
    fn degenerate_inputs_stay_finite() {
        let m = ellipse_matrix(1.5625, 4.0, 0.3);
        let p = Vector2::new(1.0, 2.0);
        let g: Vector2<f64> = virtual_goal(&p, 0.3, &p, &m, &VirtualGoalSettings::default());
        assert!(g.iter().all(|v| v.is_finite()));
        assert!((g - p).dot(&Vector2::new(0.3f64.cos(), 0.3f64.sin())) > 0.0); // along the heading
        let zero = VirtualGoalSettings { d_f: 0.0, d_l: 0.0, rho_g: 1.05 };
        let g: Vector2<f64> = virtual_goal(&Vector2::zeros(), 0.0, &Vector2::new(0.5, 0.0), &m, &zero);
        assert!(g.iter().all(|v| v.is_finite()));
        assert!(zero.validate().is_err());
    }

    #[test]
    fn validate_names_the_field() {
        let d = VirtualGoalSettings::<f64>::default();
        assert!(d.validate().is_ok());
        let field = |s: VirtualGoalSettings<f64>| match s.validate() {
            Err(Error::InvalidParameter { field, .. } | Error::NonFinite { field }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(field(VirtualGoalSettings { d_f: 0.0, ..d }), "d_f");
        assert_eq!(field(VirtualGoalSettings { d_l: -0.1, ..d }), "d_l");
        assert_eq!(field(VirtualGoalSettings { rho_g: f64::NAN, ..d }), "rho_g");
        assert!(VirtualGoalSettings::<f32>::default().validate().is_ok());
    }
}
