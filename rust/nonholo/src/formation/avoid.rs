//! The fuzzy avoidance controllers' evaluation rules (formation §8–§9): when each runs, and
//! its normalised output.

use crate::fuzzy::TabulatedMamdani;

/// The OAC's normalised turn `ω'_OAC` (formation §8) for the nearest obstacle at clearance
/// `d_to` and bearing `theta_to`: 0 beyond `d_ko` or behind the robot (`|θ_TO| > 2`),
/// otherwise the Table 2 engine's output (distance clamped to its universe, the bearing not).
pub fn obstacle_turn(oac: &TabulatedMamdani<f64>, d_to: f64, theta_to: f64, d_ko: f64) -> f64 {
    if d_to >= d_ko || theta_to.abs() > 2.0 {
        return 0.0;
    }
    oac.infer(&[d_to.max(0.0), theta_to]).map_or(0.0, |y| y[0])
}

/// The VAC's normalised turn `ω'_VAC` (formation §9) for the nearest robot at clearance
/// `d_tv`, approach speed `v_ap` and bearing `theta_tv`: evaluated only below 1 m (0
/// otherwise), inputs clamped to their universes.
pub fn vehicle_turn(vac: &TabulatedMamdani<f64>, d_tv: f64, v_ap: f64, theta_tv: f64) -> f64 {
    if d_tv >= 1.0 {
        return 0.0;
    }
    vac.infer(&[d_tv.max(0.0), v_ap, theta_tv]).map_or(0.0, |y| y[0])
}

/// The dead-ahead tie of the OAC (formation §8 \[N\]): a symmetric rule base answers 0 for an
/// obstacle dead ahead. With the tie broken, a bearing within `±width` of 0 is moved to
/// `∓width` on the side that makes the OAC turn the way the tracking controller already turns
/// (`ttc_turn > 0`: left, so the obstacle is treated as on the right).
pub fn break_tie(theta_to: f64, ttc_turn: f64, width: f64) -> f64 {
    if theta_to.abs() >= width {
        return theta_to;
    }
    if ttc_turn >= 0.0 {
        -width
    } else {
        width
    }
}
