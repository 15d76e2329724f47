//! Crossing traffic (\[N\], beyond the report, formation §16 "avoidance of moving obstacles
//! that uses their velocities"): a rule that lets a moving obstacle pass, using its known
//! velocity.
//!
//! The obstacle sweeps a band of half-width `w = r_O + b + margin` along its velocity (`r_O`
//! the radius of its bounding disc seen from the robot). For an obstacle still approaching the
//! robot's position (arriving within `horizon`):
//! - a robot **outside** the band whose heading takes it into the band within `reach` metres,
//!   before the obstacle has left, **yields**: it stops until the obstacle has passed (a robot at
//!   rest outside the band cannot be hit by an obstacle moving straight);
//! - a robot **inside** the band **escapes**: it drives straight (forwards or backwards, the
//!   shorter way) out of the band at `escape` × its wheel limit.
//!
//! The report's OAC sees a moving obstacle only where it is now; it reacts by turning, which
//! cannot outrun an obstacle arriving from the side (the built-in `formation-moving` shows
//! contacts for every TTC without this rule).

use super::geometry::norm;
use crate::error::{check_finite, Error, Result};

/// The crossing rule's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct CrossingParams {
    /// Apply the rule (default on; the report preset turns it off).
    pub enabled: bool,
    /// Only obstacles arriving within this time are considered \[s\] (3).
    pub horizon: f64,
    /// Extra half-width of the swept band \[m\] (0.05).
    pub margin: f64,
    /// A robot yields when its heading enters the band within this distance \[m\] (0.3).
    pub reach: f64,
    /// Escape speed as a fraction of the wheel limit (0.8).
    pub escape: f64,
}

impl Default for CrossingParams {
    fn default() -> Self {
        Self { enabled: true, horizon: 3.0, margin: 0.05, reach: 0.3, escape: 0.8 }
    }
}

impl CrossingParams {
    /// Checks every number.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field.
    pub fn validate(&self) -> Result<()> {
        for (field, v, hi) in [
            ("crossing.horizon", self.horizon, 1e3),
            ("crossing.margin", self.margin, 1e3),
            ("crossing.reach", self.reach, 1e3),
            ("crossing.escape", self.escape, 1.0),
        ] {
            check_finite(field, v)?;
            if !(0.0..=hi).contains(&v) {
                return Err(Error::InvalidParameter {
                    field,
                    reason: "out of range (escape in [0, 1], others in [0, 1000])",
                });
            }
        }
        Ok(())
    }
}

/// What the crossing rule asks of a robot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Crossing {
    /// No conflict.
    #[default]
    Clear,
    /// Stop and let the obstacle pass.
    Yield,
    /// Drive straight out of the band: `+1` forwards, `−1` backwards.
    Escape(f64),
}

/// The rule for a robot at `pose` and an obstacle at `centre` moving with `velocity`, whose
/// bounding disc seen from the robot has radius `radius` (`b` the robot's).
pub fn crossing(
    rule: &CrossingParams,
    pose: [f64; 3],
    b: f64,
    centre: [f64; 2],
    velocity: [f64; 2],
    radius: f64,
) -> Crossing {
    let speed = norm(velocity);
    if speed < 1e-6 {
        return Crossing::Clear;
    }
    let u = [velocity[0] / speed, velocity[1] / speed];
    let rel = [pose[0] - centre[0], pose[1] - centre[1]];
    let along = rel[0] * u[0] + rel[1] * u[1];
    let lateral = u[0] * rel[1] - u[1] * rel[0];
    let w = radius + b + rule.margin;
    // Already past the robot, or too far to matter.
    if along < -w || (along - w) / speed > rule.horizon {
        return Crossing::Clear;
    }
    let leave = (along + w) / speed;
    let (s, c) = crate::math::Real::sincos(pose[2]);
    // d(lateral)/d(forward distance).
    let slope = u[0] * s - u[1] * c;
    if lateral.abs() < w {
        if slope.abs() < 0.2 {
            return Crossing::Clear;
        }
        // Distances along the heading to either edge of the band; take the shorter.
        let to_plus = (w - lateral) / slope;
        let to_minus = (-w - lateral) / slope;
        let go = if to_plus.abs() < to_minus.abs() { to_plus } else { to_minus };
        return Crossing::Escape(if go >= 0.0 { 1.0 } else { -1.0 });
    }
    // Outside: does going forwards enter the band soon, while the obstacle is still there?
    let closing = -lateral.signum() * slope;
    if closing <= 0.0 {
        return Crossing::Clear;
    }
    let entry = (lateral.abs() - w) / closing;
    if entry < rule.reach && leave > 0.0 {
        Crossing::Yield
    } else {
        Crossing::Clear
    }
}
