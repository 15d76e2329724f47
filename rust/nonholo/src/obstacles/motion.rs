//! How an obstacle moves: pure functions of time for its pose and velocity.

use alloc::boxed::Box;
use alloc::vec::Vec;

use crate::error::{check_finite, check_magnitude, Error, Result};
use crate::math::{sin_cos_f64, Vector2};
use crate::reference::{AnyReference, Reference};

/// An obstacle's pose: position of its frame origin \[m\] and orientation \[rad\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position \[m\].
    pub position: Vector2<f64>,
    /// Orientation \[rad\] (rotates boxes, polygons and capsules).
    pub angle: f64,
}

/// The motion law of an obstacle. Every variant is a pure function of `t`; the orientation is
/// constant (`angle`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields))]
pub enum Motion {
    /// Fixed at `position`.
    Static {
        /// Position \[m\].
        position: [f64; 2],
        /// Orientation \[rad\].
        #[cfg_attr(feature = "serde", serde(default))]
        angle: f64,
    },
    /// `p(t) = origin + velocity · (t − t0)`.
    ConstantVelocity {
        /// Position at `t0` \[m\].
        origin: [f64; 2],
        /// Velocity [m/s].
        velocity: [f64; 2],
        /// Time at which the obstacle is at `origin` \[s\].
        #[cfg_attr(feature = "serde", serde(default))]
        t0: f64,
        /// Orientation \[rad\].
        #[cfg_attr(feature = "serde", serde(default))]
        angle: f64,
    },
    /// Piecewise-linear through `positions` at strictly increasing `times`; before the first
    /// time it waits at the first point, after the last at the last point, or — with `looping`
    /// — it repeats with period `times[last] − times[0]` (it jumps back if the path is open:
    /// close the loop by repeating the first point).
    Waypoints {
        /// Knot times \[s\], strictly increasing, at least 2.
        times: Vec<f64>,
        /// Positions at the knots \[m\].
        positions: Vec<[f64; 2]>,
        /// Repeat forever.
        #[cfg_attr(feature = "serde", serde(default))]
        looping: bool,
        /// Orientation \[rad\].
        #[cfg_attr(feature = "serde", serde(default))]
        angle: f64,
    },
    /// Uniform circular motion `p(t) = center + radius·[cos(ωt + φ), sin(ωt + φ)]`.
    Circular {
        /// Centre \[m\].
        center: [f64; 2],
        /// Radius \[m\], > 0.
        radius: f64,
        /// Angular rate [rad/s].
        omega: f64,
        /// Phase at `t = 0` \[rad\].
        #[cfg_attr(feature = "serde", serde(default))]
        phase: f64,
        /// Orientation \[rad\].
        #[cfg_attr(feature = "serde", serde(default))]
        angle: f64,
    },
    /// Harmonic oscillation `p(t) = center + amplitude · sin(ωt + φ)` (amplitude is a vector).
    Sinusoid {
        /// Centre of the oscillation \[m\].
        center: [f64; 2],
        /// Amplitude vector \[m\].
        amplitude: [f64; 2],
        /// Angular frequency [rad/s].
        omega: f64,
        /// Phase at `t = 0` \[rad\].
        #[cfg_attr(feature = "serde", serde(default))]
        phase: f64,
        /// Orientation \[rad\].
        #[cfg_attr(feature = "serde", serde(default))]
        angle: f64,
    },
    /// Moves along a reference trajectory with a time map: `p(t) = r(time_offset +
    /// time_scale · t) + offset`, so `time_scale = −1` drives it backwards (spec
    /// `spherical.md` §6: the diamond's moving obstacle is `r(40 − t) + (0.2, 0.2)`).
    AlongReference {
        /// The path (boxed: a waypoint reference is large).
        reference: Box<AnyReference<f64>>,
        /// Reference time at `t = 0` \[s\].
        #[cfg_attr(feature = "serde", serde(default))]
        time_offset: f64,
        /// Reference seconds per second (negative: backwards).
        #[cfg_attr(feature = "serde", serde(default = "crate::math::one_f64"))]
        time_scale: f64,
        /// Constant offset added to the reference position \[m\].
        #[cfg_attr(feature = "serde", serde(default))]
        offset: [f64; 2],
        /// Orientation \[rad\].
        #[cfg_attr(feature = "serde", serde(default))]
        angle: f64,
    },
}

impl Motion {
    /// A static pose.
    pub fn fixed(position: [f64; 2]) -> Self {
        Motion::Static { position, angle: 0.0 }
    }

    /// Checks every parameter: finite angles and phases; positions, speeds, rates, radii and times
    /// within [`crate::error::MAX_MAGNITUDE`]; increasing waypoint times; a positive radius.
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<()> {
        // Positions, speeds, rates and times within the world bound; angles and phases finite.
        let finite2 =
            |field, v: [f64; 2]| check_magnitude(field, v[0]).and_then(|_| check_magnitude(field, v[1]));
        match self {
            Motion::Static { position, angle } => {
                finite2("position", *position)?;
                check_finite("angle", *angle)?;
            }
            Motion::ConstantVelocity { origin, velocity, t0, angle } => {
                finite2("origin", *origin)?;
                finite2("velocity", *velocity)?;
                check_magnitude("t0", *t0)?;
                check_finite("angle", *angle)?;
            }
            Motion::Waypoints { times, positions, angle, .. } => {
                if times.len() < 2 {
                    return Err(Error::InvalidParameter {
                        field: "times",
                        reason: "at least 2 waypoints are needed",
                    });
                }
                if times.len() != positions.len() {
                    return Err(Error::InvalidParameter {
                        field: "times",
                        reason: "must have one time per position",
                    });
                }
                for t in times {
                    check_magnitude("times", *t)?;
                }
                for p in positions {
                    finite2("positions", *p)?;
                }
                if times.windows(2).any(|w| w[1] <= w[0]) {
                    return Err(Error::InvalidParameter {
                        field: "times",
                        reason: "must be strictly increasing",
                    });
                }
                check_finite("angle", *angle)?;
            }
            Motion::Circular { center, radius, omega, phase, angle } => {
                finite2("center", *center)?;
                crate::error::check_positive("radius", *radius)?;
                check_magnitude("radius", *radius)?;
                check_magnitude("omega", *omega)?;
                check_finite("phase", *phase)?;
                check_finite("angle", *angle)?;
            }
            Motion::Sinusoid { center, amplitude, omega, phase, angle } => {
                finite2("center", *center)?;
                finite2("amplitude", *amplitude)?;
                check_magnitude("omega", *omega)?;
                check_finite("phase", *phase)?;
                check_finite("angle", *angle)?;
            }
            Motion::AlongReference { time_offset, time_scale, offset, angle, .. } => {
                check_magnitude("time_offset", *time_offset)?;
                check_magnitude("time_scale", *time_scale)?;
                finite2("offset", *offset)?;
                check_finite("angle", *angle)?;
            }
        }
        Ok(())
    }

    /// True for [`Motion::Static`] (such obstacles go into the static broad phase).
    pub fn is_static(&self) -> bool {
        matches!(self, Motion::Static { .. })
    }

    /// The pose at time `t`.
    pub fn pose_at(&self, t: f64) -> Pose {
        self.state_at(t).0
    }

    /// The velocity at time `t` [m/s] (right derivative at waypoint knots).
    pub fn velocity_at(&self, t: f64) -> Vector2<f64> {
        self.state_at(t).1
    }

    /// Pose and velocity at `t`, from one evaluation.
    pub fn state_at(&self, t: f64) -> (Pose, Vector2<f64>) {
        let pose = |p: Vector2<f64>, angle: f64| Pose { position: p, angle };
        let v2 = |a: [f64; 2]| Vector2::new(a[0], a[1]);
        match self {
            Motion::Static { position, angle } => (pose(v2(*position), *angle), Vector2::zeros()),
            Motion::ConstantVelocity { origin, velocity, t0, angle } => {
                (pose(v2(*origin) + v2(*velocity) * (t - t0), *angle), v2(*velocity))
            }
            Motion::Waypoints { times, positions, looping, angle } => {
                let (p, v) = waypoint_state(times, positions, *looping, t);
                (pose(p, *angle), v)
            }
            Motion::Circular { center, radius, omega, phase, angle } => {
                let (s, c) = sin_cos_f64(omega * t + phase);
                (
                    pose(v2(*center) + Vector2::new(c, s) * *radius, *angle),
                    Vector2::new(-s, c) * (radius * omega),
                )
            }
            Motion::Sinusoid { center, amplitude, omega, phase, angle } => {
                let (s, c) = sin_cos_f64(omega * t + phase);
                (pose(v2(*center) + v2(*amplitude) * s, *angle), v2(*amplitude) * (c * omega))
            }
            Motion::AlongReference { reference, time_offset, time_scale, offset, angle } => {
                let r = reference.sample(time_offset + time_scale * t);
                (pose(r.pos + v2(*offset), *angle), r.vel * *time_scale)
            }
        }
    }
}

/// Piecewise-linear interpolation with hold or loop outside the knot span.
fn waypoint_state(
    times: &[f64],
    positions: &[[f64; 2]],
    looping: bool,
    t: f64,
) -> (Vector2<f64>, Vector2<f64>) {
    let (first, last) = (times[0], times[times.len() - 1]);
    let t = if looping {
        let period = last - first;
        let k = super::floor((t - first) / period);
        first + ((t - first) - k * period).max(0.0)
    } else {
        t
    };
    let at = |i: usize| Vector2::new(positions[i][0], positions[i][1]);
    if t < first {
        return (at(0), Vector2::zeros());
    }
    if t >= last {
        return (at(times.len() - 1), Vector2::zeros());
    }
    // Segment i with times[i] <= t < times[i+1].
    let i = times.partition_point(|&tk| tk <= t) - 1;
    let (t0, t1) = (times[i], times[i + 1]);
    let v = (at(i + 1) - at(i)) / (t1 - t0);
    (at(i) + v * (t - t0), v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::{Diamond, DiamondTiming};
    use alloc::vec;

    fn assert_velocity_is_derivative(m: &Motion, ts: impl IntoIterator<Item = f64>) {
        let h = 1e-6;
        for t in ts {
            let fd = (m.pose_at(t + h).position - m.pose_at(t - h).position) / (2.0 * h);
            assert!(
                (fd - m.velocity_at(t)).norm() < 1e-6 * (1.0 + fd.norm()),
                "t={t}: {fd} vs {}",
                m.velocity_at(t)
            );
        }
    }

    fn assert_continuous(m: &Motion, t_end: f64) {
        let mut t = 0.0;
        let mut prev = m.pose_at(0.0).position;
        while t < t_end {
            t += 1e-4;
            let p = m.pose_at(t).position;
            assert!((p - prev).norm() < 1e-2, "jump at t={t}");
            prev = p;
        }
    }

    #[test]
    fn each_motion_matches_its_definition_and_velocity() {
        let cv = Motion::ConstantVelocity { origin: [1.0, 2.0], velocity: [0.4, -0.3], t0: 12.0, angle: 0.0 };
        assert!((cv.pose_at(14.0).position - Vector2::new(1.8, 1.4)).norm() < 1e-15);
        let circ = Motion::Circular { center: [1.0, 0.0], radius: 2.0, omega: 0.5, phase: 0.3, angle: 0.0 };
        let p = circ.pose_at(3.0).position;
        assert!(((p - Vector2::new(1.0, 0.0)).norm() - 2.0).abs() < 1e-14);
        assert!((p[0] - (1.0 + 2.0 * (1.8f64).cos())).abs() < 1e-14);
        let sin = Motion::Sinusoid {
            center: [0.0, 1.0],
            amplitude: [0.5, 0.0],
            omega: 2.0,
            phase: 0.0,
            angle: 0.0,
        };
        assert!((sin.pose_at(0.25).position[0] - 0.5 * (0.5f64).sin()).abs() < 1e-15);
        for m in [&cv, &circ, &sin] {
            assert_velocity_is_derivative(m, (0..40).map(|k| k as f64 * 0.37));
            assert_continuous(m, 10.0);
            m.validate().unwrap();
        }
    }

    #[test]
    fn waypoints_interpolate_hold_and_loop() {
        let wp = Motion::Waypoints {
            times: vec![1.0, 2.0, 4.0],
            positions: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]],
            looping: false,
            angle: 0.0,
        };
        assert_eq!(wp.pose_at(0.0).position, Vector2::new(0.0, 0.0));
        assert_eq!(wp.pose_at(1.5).position, Vector2::new(0.5, 0.0));
        assert_eq!(wp.pose_at(3.0).position, Vector2::new(1.0, 1.0));
        assert_eq!(wp.pose_at(9.0).position, Vector2::new(1.0, 2.0));
        assert_eq!(wp.velocity_at(3.0), Vector2::new(0.0, 1.0));
        assert_continuous(&wp, 6.0);
        assert_velocity_is_derivative(&wp, [1.3, 1.7, 2.5, 3.9]);
        let looped = Motion::Waypoints {
            times: vec![0.0, 1.0, 2.0],
            positions: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]],
            looping: true,
            angle: 0.0,
        };
        assert!((looped.pose_at(5.5).position - looped.pose_at(1.5).position).norm() < 1e-15);
        assert_continuous(&looped, 7.0);
    }

    #[test]
    fn along_reference_runs_the_diamond_backwards() {
        // spec spherical.md §6: p_o(t) = r_diamond(40 − t) + (0.2, 0.2), starts at (−9.8, 0.2).
        let d = Diamond::new(10.0, core::f64::consts::TAU / 80.0, [0.0, 0.0], DiamondTiming::Smooth).unwrap();
        let m = Motion::AlongReference {
            reference: Box::new(AnyReference::Diamond(d)),
            time_offset: 40.0,
            time_scale: -1.0,
            offset: [0.2, 0.2],
            angle: 0.0,
        };
        assert!((m.pose_at(0.0).position - Vector2::new(-9.8, 0.2)).norm() < 1e-12);
        for t in [0.0, 3.0, 17.0, 33.0] {
            assert!(
                (m.pose_at(t).position - (d.sample(40.0 - t).pos + Vector2::new(0.2, 0.2))).norm() < 1e-15
            );
        }
        assert_velocity_is_derivative(&m, [1.0, 5.5, 12.25, 27.0, 39.0]);
        assert_continuous(&m, 80.0);
    }

    #[test]
    fn bad_motion_parameters_are_refused() {
        let unsorted = Motion::Waypoints {
            times: vec![0.0, 2.0, 1.0],
            positions: vec![[0.0, 0.0]; 3],
            looping: false,
            angle: 0.0,
        };
        assert!(matches!(unsorted.validate(), Err(Error::InvalidParameter { field: "times", .. })));
        let short =
            Motion::Waypoints { times: vec![0.0], positions: vec![[0.0, 0.0]], looping: false, angle: 0.0 };
        assert!(matches!(short.validate(), Err(Error::InvalidParameter { field: "times", .. })));
        let nan =
            Motion::ConstantVelocity { origin: [0.0, 0.0], velocity: [f64::NAN, 0.0], t0: 0.0, angle: 0.0 };
        assert_eq!(nan.validate(), Err(Error::NonFinite { field: "velocity" }));
        let r0 = Motion::Circular { center: [0.0, 0.0], radius: 0.0, omega: 1.0, phase: 0.0, angle: 0.0 };
        assert!(matches!(r0.validate(), Err(Error::InvalidParameter { field: "radius", .. })));
    }
}
