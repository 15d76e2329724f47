//! The planned leader trajectory of formation §14: a unicycle at constant speed with
//! piecewise-constant turn rate, integrated in closed form (straight segments and arcs).

use crate::error::{check_finite, check_positive, Error, Result};
use crate::math::{sin_cos_f64, Real, Vector2};
use crate::reference::{RefSample, Reference};

/// The most segments an [`ArcPlan`] holds (stored inline: no allocator).
pub const MAX_SEGMENTS: usize = 32;

/// A planned path: from `start = (x, y, θ)` at speed `speed`, segment `i` lasts
/// `durations[i]` seconds at turn rate `omegas[i]`; after the last segment the plan goes on
/// straight. Poses are exact (closed-form arcs, no integration error). Before `t = 0` the plan
/// stands at its start.
///
/// ```
/// use nonholo::formation::ArcPlan;
/// let plan = ArcPlan::corridor_course();
/// let [x, y, th] = plan.pose(40.0);
/// assert!((x - 9.0560).abs() < 1e-4 && (y + 0.1793).abs() < 1e-4 && th.abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArcPlan {
    start: [f64; 3],
    speed: f64,
    n: usize,
    durations: [f64; MAX_SEGMENTS],
    omegas: [f64; MAX_SEGMENTS],
    /// Pose at the start of each segment (and after the last one, at `n`).
    knots: [[f64; 3]; MAX_SEGMENTS + 1],
    /// Start time of each segment (and the end of the last one, at `n`).
    times: [f64; MAX_SEGMENTS + 1],
}

impl ArcPlan {
    /// A plan from `start` at `speed` through the `(duration, ω)` segments.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for more than [`MAX_SEGMENTS`] segments, a negative speed
    /// or a non-positive duration; [`Error::NonFinite`] for a non-finite number.
    pub fn new(start: [f64; 3], speed: f64, segments: &[(f64, f64)]) -> Result<Self> {
        if segments.len() > MAX_SEGMENTS {
            return Err(Error::InvalidParameter { field: "segments", reason: "at most 32 segments" });
        }
        for v in start {
            check_finite("start", v)?;
        }
        check_finite("speed", speed)?;
        if speed < 0.0 {
            return Err(Error::InvalidParameter { field: "speed", reason: "must be >= 0" });
        }
        let mut plan = Self {
            start,
            speed,
            n: segments.len(),
            durations: [0.0; MAX_SEGMENTS],
            omegas: [0.0; MAX_SEGMENTS],
            knots: [start; MAX_SEGMENTS + 1],
            times: [0.0; MAX_SEGMENTS + 1],
        };
        for (i, &(d, w)) in segments.iter().enumerate() {
            check_positive("segments.duration", d)?;
            check_finite("segments.omega", w)?;
            if d > 1e6 || w.abs() > 1e3 {
                return Err(Error::InvalidParameter {
                    field: "segments",
                    reason: "durations at most 1e6 s, turn rates at most 1e3 rad/s",
                });
            }
            plan.durations[i] = d;
            plan.omegas[i] = w;
            plan.knots[i + 1] = advance(plan.knots[i], speed, w, d);
            plan.times[i + 1] = plan.times[i] + d;
        }
        Ok(plan)
    }

    /// The spec's §14 course: 0.25 m/s from `(0, 0, 0)`, nine segments over 40 s (straight,
    /// right arc of radius 1.25 m, straight, left arc, the corridor straight, left arc,
    /// straight, right arc, straight), 10 m long.
    pub fn corridor_course() -> Self {
        const SEGMENTS: [(f64, f64); 9] = [
            (6.0, 0.0),
            (4.0, -0.2),
            (4.0, 0.0),
            (4.0, 0.2),
            (8.0, 0.0),
            (4.0, 0.2),
            (3.0, 0.0),
            (4.0, -0.2),
            (3.0, 0.0),
        ];
        Self::new([0.0; 3], 0.25, &SEGMENTS).expect("the course's constants are valid")
    }

    /// The start pose.
    pub fn start(&self) -> [f64; 3] {
        self.start
    }

    /// The speed [m/s].
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// The `(duration, ω)` segments.
    pub fn segments(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.durations[..self.n].iter().copied().zip(self.omegas[..self.n].iter().copied())
    }

    /// The segment index at `t` (`n` after the last) and its start time and pose.
    fn segment(&self, t: f64) -> (usize, f64, [f64; 3], f64) {
        let i = self.times[1..=self.n].partition_point(|&end| end <= t);
        let w = if i < self.n { self.omegas[i] } else { 0.0 };
        (i, self.times[i], self.knots[i], w)
    }

    /// The planned pose `(x, y, θ)` at `t` (θ wrapped to (−π, π]).
    pub fn pose(&self, t: f64) -> [f64; 3] {
        if t <= 0.0 {
            return self.start;
        }
        let (_, t0, knot, w) = self.segment(t);
        let mut p = advance(knot, self.speed, w, t - t0);
        p[2] = crate::math::wrap_angle(p[2]);
        p
    }

    /// The planned turn rate at `t` [rad/s].
    pub fn omega(&self, t: f64) -> f64 {
        if t < 0.0 {
            return 0.0;
        }
        self.segment(t).3
    }
}

/// The unicycle pose after `dt` at speed `v` and turn rate `w` from `p` (exact; the chord
/// form `sin(wΔ/2)/(w/2)` keeps small turn rates accurate).
fn advance(p: [f64; 3], v: f64, w: f64, dt: f64) -> [f64; 3] {
    let half = 0.5 * w * dt;
    let chord = if half.abs() < 1e-9 { v * dt } else { v * sin_cos_f64(half).0 / (0.5 * w) };
    let (s, c) = sin_cos_f64(p[2] + half);
    [p[0] + chord * c, p[1] + chord * s, p[2] + w * dt]
}

impl Reference<f64> for ArcPlan {
    fn sample(&self, t: f64) -> RefSample<f64> {
        let [x, y, th] = self.pose(t);
        let moving = if t < 0.0 { 0.0 } else { self.speed };
        let (s, c) = th.sincos();
        let w = self.omega(t);
        RefSample {
            pos: Vector2::new(x, y),
            vel: Vector2::new(moving * c, moving * s),
            acc: Vector2::new(-moving * w * s, moving * w * c),
        }
    }
}

/// The leader's plan at one step: its sample and the sample's heading. Every formation of a
/// batch tracks the same plan at the same times, so a batch computes these once per step and
/// hands them to each formation ([`FormationDynamics::step_planned`](super::FormationDynamics::step_planned)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanPoint {
    /// Position, velocity and acceleration of the plan.
    pub sample: RefSample<f64>,
    /// `atan2(ẏ, ẋ)` of the sample.
    pub heading: f64,
}

impl PlanPoint {
    /// `plan` at time `t`.
    #[inline]
    pub fn of<R: Reference<f64>>(plan: &R, t: f64) -> Self {
        let sample = plan.sample(t);
        Self { heading: sample.heading(), sample }
    }
}
