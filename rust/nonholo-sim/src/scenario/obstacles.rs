//! The `[[obstacles]]` tables: a shape and a motion each (`docs/scenarios.md`).

use nonholo::obstacles::{Motion, Obstacle, ObstacleField, Shape};
use serde::Deserialize;

use crate::scenario::error::ScenarioError;
use crate::scenario::schema::ReferenceSpec;

/// One `[[obstacles]]` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleSpec {
    /// `shape = { kind = …, … }`.
    pub shape: ShapeSpec,
    /// `motion = { kind = …, … }` (required).
    pub motion: MotionSpec,
}

/// `shape`, tagged by `kind`; sizes in m.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// `kind = "circle", radius`.
    Circle {
        /// Radius \[m\] (> 0).
        radius: f64,
    },
    /// `kind = "box", half_extents = [hx, hy]`.
    Box {
        /// Half extents \[m\] (> 0).
        half_extents: [f64; 2],
    },
    /// `kind = "polygon", vertices = [[x, y], …]` (convex; either orientation).
    Polygon {
        /// Vertices in the obstacle frame \[m\].
        vertices: Vec<[f64; 2]>,
    },
    /// `kind = "capsule", half_length, radius`.
    Capsule {
        /// Half segment length \[m\] (≥ 0).
        half_length: f64,
        /// Radius \[m\] (> 0).
        radius: f64,
    },
}

/// `motion`, tagged by `kind`; positions in m, times in s, angles in rad (`angle` is the
/// constant orientation, default 0).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionSpec {
    /// `kind = "static", position`.
    Static {
        /// Position \[m\].
        position: [f64; 2],
        /// Orientation \[rad\].
        #[serde(default)]
        angle: f64,
    },
    /// `kind = "constant_velocity", origin, velocity, t0 = 0`.
    ConstantVelocity {
        /// Position at `t0` \[m\].
        origin: [f64; 2],
        /// Velocity \[m/s\].
        velocity: [f64; 2],
        /// Time at `origin` \[s\].
        #[serde(default)]
        t0: f64,
        /// Orientation \[rad\].
        #[serde(default)]
        angle: f64,
    },
    /// `kind = "waypoints", times, positions, looping = false`.
    Waypoints {
        /// Strictly increasing times \[s\].
        times: Vec<f64>,
        /// Positions \[m\], one per time.
        positions: Vec<[f64; 2]>,
        /// Repeat with period `times[last] − times[0]`.
        #[serde(default)]
        looping: bool,
        /// Orientation \[rad\].
        #[serde(default)]
        angle: f64,
    },
    /// `kind = "circular", center, radius, omega, phase = 0`.
    Circular {
        /// Centre \[m\].
        center: [f64; 2],
        /// Radius \[m\] (> 0).
        radius: f64,
        /// Angular rate \[rad/s\].
        omega: f64,
        /// Phase \[rad\].
        #[serde(default)]
        phase: f64,
        /// Orientation \[rad\].
        #[serde(default)]
        angle: f64,
    },
    /// `kind = "sinusoid", center, amplitude, omega, phase = 0`.
    Sinusoid {
        /// Centre \[m\].
        center: [f64; 2],
        /// Amplitude vector \[m\].
        amplitude: [f64; 2],
        /// Angular frequency \[rad/s\].
        omega: f64,
        /// Phase \[rad\].
        #[serde(default)]
        phase: f64,
        /// Orientation \[rad\].
        #[serde(default)]
        angle: f64,
    },
    /// `kind = "along_reference", reference = { kind = …, … }, time_offset = 0, time_scale = 1,
    /// offset = [0, 0]`: `p(t) = r(time_offset + time_scale·t) + offset`.
    AlongReference {
        /// The path, a reference table as in `[reference]`.
        reference: ReferenceSpec,
        /// Reference time at `t = 0` \[s\].
        #[serde(default)]
        time_offset: f64,
        /// Reference seconds per second (−1: backwards).
        #[serde(default = "one")]
        time_scale: f64,
        /// Offset added to the reference position \[m\].
        #[serde(default)]
        offset: [f64; 2],
        /// Orientation \[rad\].
        #[serde(default)]
        angle: f64,
    },
}

fn one() -> f64 {
    1.0
}

impl ShapeSpec {
    fn build(&self) -> Shape {
        match self {
            Self::Circle { radius } => Shape::Circle { radius: *radius },
            Self::Box { half_extents } => Shape::Box { half_extents: *half_extents },
            Self::Polygon { vertices } => Shape::ConvexPolygon { vertices: vertices.clone() },
            Self::Capsule { half_length, radius } => {
                Shape::Capsule { half_length: *half_length, radius: *radius }
            }
        }
    }
}

impl MotionSpec {
    fn build(&self, path: &str) -> Result<Motion, ScenarioError> {
        Ok(match self {
            Self::Static { position, angle } => Motion::Static { position: *position, angle: *angle },
            Self::ConstantVelocity { origin, velocity, t0, angle } => {
                Motion::ConstantVelocity { origin: *origin, velocity: *velocity, t0: *t0, angle: *angle }
            }
            Self::Waypoints { times, positions, looping, angle } => Motion::Waypoints {
                times: times.clone(),
                positions: positions.clone(),
                looping: *looping,
                angle: *angle,
            },
            Self::Circular { center, radius, omega, phase, angle } => Motion::Circular {
                center: *center,
                radius: *radius,
                omega: *omega,
                phase: *phase,
                angle: *angle,
            },
            Self::Sinusoid { center, amplitude, omega, phase, angle } => Motion::Sinusoid {
                center: *center,
                amplitude: *amplitude,
                omega: *omega,
                phase: *phase,
                angle: *angle,
            },
            Self::AlongReference { reference, time_offset, time_scale, offset, angle } => {
                let reference = reference.build().map_err(|e| e.under(&format!("{path}.motion")))?;
                Motion::AlongReference {
                    reference: Box::new(reference),
                    time_offset: *time_offset,
                    time_scale: *time_scale,
                    offset: *offset,
                    angle: *angle,
                }
            }
        })
    }
}

/// Builds the field, reporting the first bad obstacle under `obstacles[i].shape` /
/// `obstacles[i].motion`.
pub(crate) fn build_field(specs: &[ObstacleSpec]) -> Result<ObstacleField, ScenarioError> {
    let mut obstacles = Vec::with_capacity(specs.len());
    for (i, spec) in specs.iter().enumerate() {
        let path = format!("obstacles[{i}]");
        let shape = spec.shape.build().validated().map_err(ScenarioError::core(&format!("{path}.shape")))?;
        let motion = spec.motion.build(&path)?;
        motion.validate().map_err(ScenarioError::core(&format!("{path}.motion")))?;
        obstacles.push(Obstacle { shape, motion });
    }
    ObstacleField::new(obstacles).map_err(ScenarioError::core("obstacles"))
}
