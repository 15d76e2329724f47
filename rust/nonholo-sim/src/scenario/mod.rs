//! Scenarios as data: a TOML file names a plant, a reference, one or more controllers, the
//! initial states of the robots, the step, duration and integrator. [`Scenario::run`] simulates
//! every controller on every robot and computes their [metrics](crate::metrics).
//!
//! The schema is documented field by field in `docs/scenarios.md`; the built-in scenarios
//! ([`builtin_scenarios`]) are TOML files shipped inside the crate and double as test fixtures.
//!
//! ```
//! use nonholo_sim::scenario::Scenario;
//! let sc = Scenario::from_toml_str(r#"
//!     name = "demo"
//!     description = "FL on a circle"
//!     dt = 0.01
//!     duration = 5.0
//!     [plant]
//!     model = "unicycle"
//!     [reference]
//!     kind = "circle"
//!     radius = 2.0
//!     omega = 0.5
//!     [[controllers]]
//!     name = "FL"
//!     kind = "feedback_linearization"
//!     [initial]
//!     states = [[2.5, 0.0, 1.0], [0.0, 0.0, 0.0]]
//! "#).unwrap();
//! let result = sc.run().unwrap();
//! assert_eq!(result.runs.len(), 2);
//! assert!(result.runs[0].metrics["final_error"] < 1e-3);
//!
//! let err = Scenario::from_toml_str(&sc_source().replace("radius = 2.0", "radius = -1.0")).unwrap_err();
//! assert_eq!(err.to_string(), "reference.radius: must be > 0");
//! # fn sc_source() -> String { String::from(r#"
//! #     name = "demo"
//! #     description = "FL on a circle"
//! #     dt = 0.01
//! #     duration = 5.0
//! #     [plant]
//! #     model = "unicycle"
//! #     [reference]
//! #     kind = "circle"
//! #     radius = 2.0
//! #     omega = 0.5
//! #     [[controllers]]
//! #     kind = "feedback_linearization"
//! #     [initial]
//! #     states = [[2.5, 0.0, 1.0]]
//! # "#) }
//! ```

mod builtin;
mod error;
mod obstacles;
mod parse;
mod run;
mod schema;
mod spherical;

use std::path::Path;
use std::sync::Arc;

use nonholo::error::check_positive;
use nonholo::integrate::Integrator;
use nonholo::math::SVector;
use nonholo::models::SphericalRobot;
use nonholo::obstacles::ObstacleField;

pub use builtin::builtin_scenarios;
pub use error::ScenarioError;
pub use obstacles::{MotionSpec, ObstacleSpec, ShapeSpec};
pub use run::{RunResult, ScenarioResult};
pub use schema::BuiltPlant;
pub use schema::{
    CircleSpec, ControllerEnv, ControllerLaw, ControllerSpec, DiamondSpec, DiffDriveSpec, DiscretizationSpec,
    FlSpec, InitialSpec, LemniscateSpec, MpcApfSpec, PidSpec, PlantSpec, ReferenceSpec, SpiralSpec,
    TimingSpec, TrackLawSpec, UnicycleSpec, WaypointsSpec,
};
pub use spherical::{
    FeedbackSpec, InputsSpec, RepulsionSpec, SphericalController, SphericalFlSpec, SphericalPlant,
    SphericalSpec, TaylorSpec, TorqueSpec, TrackingPointSpec, VariantSpec,
};

use crate::batch::SimSettings;
use crate::metrics::MetricSettings;

/// The most steps (`duration / dt`) a scenario may ask for; beyond it the recorded
/// trajectories would not fit in memory comfortably.
pub const MAX_STEPS: usize = 10_000_000;

/// A complete experiment: one plant, one reference, several controllers, several robots.
///
/// Built by [`Scenario::from_toml_str`] / [`Scenario::from_path`] / [`Scenario::builtin`], or
/// field by field (then call [`Scenario::validate`]). Field meanings, units and defaults:
/// `docs/scenarios.md`.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Short identifier (`name`), e.g. `"unicycle-circle"`. Non-empty, one line.
    pub name: String,
    /// One-line description (`description`), shown by `nonholo list`.
    pub description: String,
    /// Step `dt` \[s\] (> 0): control period and integration step.
    pub dt: f64,
    /// Simulated time \[s\] (> 0); the run has `round(duration / dt)` steps.
    pub duration: f64,
    /// Plant integrator (`integrator = "euler" | "rk4" | "exact"`, default `"rk4"`).
    pub integrator: Integrator,
    /// Seed (`seed`, default 0), reserved for noise and randomised starts; recorded in results.
    pub seed: u64,
    /// The simulated robot (`[plant]`).
    pub plant: PlantSpec,
    /// The trajectory to track (`[reference]`).
    pub reference: ReferenceSpec,
    /// The controllers compared (`[[controllers]]`), each run on every robot.
    pub controllers: Vec<ControllerSpec>,
    /// Start states (`[initial]`), one robot per row.
    pub initial: InitialSpec,
    /// Metric settings (`[metrics]`, optional).
    pub metrics: MetricSettings,
    /// Radius of the robot's disc footprint for collision checks \[m\] (≥ 0). Default 0.
    pub robot_radius: f64,
    /// Obstacles (`[[obstacles]]`, optional): shape + motion each.
    pub obstacles: Vec<ObstacleSpec>,
}

impl Scenario {
    /// Parses and [validates](Scenario::validate) a scenario written in TOML.
    ///
    /// # Errors
    /// [`ScenarioError::Parse`] for TOML syntax errors, unknown or missing fields, unknown
    /// kinds and wrong types; [`ScenarioError::Invalid`] / [`ScenarioError::Core`] for values
    /// out of range. Each names the field.
    pub fn from_toml_str(src: &str) -> Result<Self, ScenarioError> {
        let scenario = parse::parse(src)?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads, parses and validates a scenario file.
    ///
    /// # Errors
    /// [`ScenarioError::Io`] if the file cannot be read, otherwise as
    /// [`Scenario::from_toml_str`].
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let src = std::fs::read_to_string(path)
            .map_err(|source| ScenarioError::Io { file: path.to_owned(), source })?;
        Self::from_toml_str(&src)
    }

    /// The built-in scenario called `name` (see [`builtin_scenarios`]), or `None`.
    pub fn builtin(name: &str) -> Option<Self> {
        builtin::get(name).cloned()
    }

    /// The TOML source of the built-in scenario called `name`, or `None`.
    pub fn builtin_source(name: &str) -> Option<&'static str> {
        builtin::source(name)
    }

    /// Number of simulation steps, `round(duration / dt)`.
    pub fn steps(&self) -> usize {
        let s = (self.duration / self.dt).round();
        if s.is_finite() && s > 0.0 {
            s as usize
        } else {
            0
        }
    }

    /// The simulator settings: `dt`, integrator, `t0 = 0`, parallel over robots.
    pub fn sim_settings(&self) -> SimSettings {
        SimSettings { dt: self.dt, integrator: self.integrator, t0: 0.0, parallel: true }
    }

    /// Checks every field: builds the plant, the reference and each controller with the core
    /// constructors (which check ranges), and checks the steps, labels and initial states.
    ///
    /// # Errors
    /// The first problem found, as a [`ScenarioError`] naming the field.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.build().map(drop)
    }

    /// Validates and builds the core objects.
    fn build(&self) -> Result<run::Built, ScenarioError> {
        one_line("name", &self.name)?;
        one_line("description", &self.description)?;
        check_positive("dt", self.dt).map_err(ScenarioError::core(""))?;
        check_positive("duration", self.duration).map_err(ScenarioError::core(""))?;
        let steps = self.steps();
        if steps == 0 {
            return Err(ScenarioError::invalid("duration", "must be at least half a step (dt / 2)"));
        }
        if steps > MAX_STEPS {
            return Err(ScenarioError::invalid(
                "duration",
                format!("duration / dt = {steps} steps exceeds the limit of {MAX_STEPS}"),
            ));
        }
        let plant = self.plant.build()?;
        let reference = self.reference.build()?;
        if self.controllers.is_empty() {
            return Err(ScenarioError::invalid("controllers", "at least one controller is required"));
        }
        for (i, c) in self.controllers.iter().enumerate() {
            let path = format!("controllers[{i}].name");
            one_line(&path, &c.name)?;
            if self.controllers[..i].iter().any(|o| o.name == c.name) {
                return Err(ScenarioError::invalid(path, format!("duplicate label `{}`", c.name)));
            }
        }
        self.metrics.validate().map_err(ScenarioError::core("metrics"))?;
        nonholo::error::check_finite("robot_radius", self.robot_radius).map_err(ScenarioError::core(""))?;
        if self.robot_radius < 0.0 {
            return Err(ScenarioError::invalid("robot_radius", "must be >= 0"));
        }
        let obstacles = Arc::new(obstacles::build_field(&self.obstacles)?);
        let env = ControllerEnv { reference: &reference, dt: self.dt, obstacles: &obstacles };
        let paths = (0..self.controllers.len()).map(|i| format!("controllers[{i}]"));
        let laws = || self.controllers.iter().zip(paths.clone());
        let integrator = ScenarioError::core("integrator");
        let system = match plant {
            BuiltPlant::Planar(plant) => {
                self.integrator.check_model(&plant).map_err(integrator)?;
                let controllers =
                    laws().map(|(c, path)| c.law.build(plant, &env, &path)).collect::<Result<_, _>>()?;
                run::System::Planar { plant, controllers, x0: self.initial_states()? }
            }
            BuiltPlant::Spherical(SphericalPlant::Kinematic(plant)) => {
                self.integrator.check_model(&plant).map_err(integrator)?;
                let cx = self.law_context(plant.robot, &obstacles, false);
                let controllers = laws()
                    .map(|(c, path)| match c.law.build_spherical(&cx, &path)? {
                        SphericalController::Kinematic(law) => Ok(law),
                        SphericalController::Torque(_) => unreachable_law(&path),
                    })
                    .collect::<Result<_, _>>()?;
                run::System::SphericalKinematic { plant, controllers, x0: self.initial_states()? }
            }
            BuiltPlant::Spherical(SphericalPlant::Dynamic(plant)) => {
                self.integrator.check_model(&plant).map_err(integrator)?;
                let cx = self.law_context(*plant.robot(), &obstacles, true);
                let controllers = laws()
                    .map(|(c, path)| match c.law.build_spherical(&cx, &path)? {
                        SphericalController::Torque(law) => Ok(law),
                        SphericalController::Kinematic(_) => unreachable_law(&path),
                    })
                    .collect::<Result<_, _>>()?;
                run::System::SphericalDynamic { plant, controllers, x0: self.initial_states()? }
            }
        };
        Ok(run::Built { system, reference, steps, obstacles })
    }

    /// What a spherical law is built against: the robot, the obstacles and the robot radius,
    /// and whether the torque layer wraps it.
    fn law_context<'a>(
        &self,
        robot: SphericalRobot<f64>,
        obstacles: &'a Arc<ObstacleField>,
        torque: bool,
    ) -> spherical::LawContext<'a> {
        spherical::LawContext { robot, field: obstacles, robot_radius: self.robot_radius, torque }
    }

    /// The rows of `initial.states` as plant states of `NX` components, checked for length
    /// (the plant's [`PlantSpec::state_names`]) and finiteness.
    fn initial_states<const NX: usize>(&self) -> Result<Vec<SVector<f64, NX>>, ScenarioError> {
        let names = self.plant.state_names();
        debug_assert_eq!(names.len(), NX, "state_names must match the plant's state size");
        if self.initial.states.is_empty() {
            return Err(ScenarioError::invalid("initial.states", "at least one start state is required"));
        }
        self.initial
            .states
            .iter()
            .enumerate()
            .map(|(i, row)| {
                if row.len() != NX {
                    return Err(ScenarioError::invalid(
                        format!("initial.states[{i}]"),
                        format!(
                            "expected {} values [{}] for model `{}`, got {}",
                            names.len(),
                            names.join(", "),
                            self.plant.model(),
                            row.len()
                        ),
                    ));
                }
                if let Some(j) = row.iter().position(|v| !v.is_finite()) {
                    return Err(ScenarioError::invalid(
                        format!("initial.states[{i}][{j}]"),
                        "must be finite (got NaN or infinity)",
                    ));
                }
                Ok(SVector::from_column_slice(row))
            })
            .collect()
    }
}

/// A law built for the wrong spherical plant: `build_spherical` wraps exactly when `torque`
/// is set, so this is a broken invariant of this module, reported rather than panicking.
fn unreachable_law<T>(path: &str) -> Result<T, ScenarioError> {
    Err(ScenarioError::invalid(path, "internal error: controller built for the other spherical plant"))
}

/// Non-empty and without line breaks.
fn one_line(path: &str, s: &str) -> Result<(), ScenarioError> {
    if s.trim().is_empty() {
        Err(ScenarioError::invalid(path, "must not be empty"))
    } else if s.contains(['\n', '\r']) {
        Err(ScenarioError::invalid(path, "must be a single line"))
    } else {
        Ok(())
    }
}
