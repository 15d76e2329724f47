//! Scenarios as data: a TOML file is metadata (name, description, seed, duration, metrics)
//! plus a system — the plant, the reference, the obstacles, the robot radius, the step, the
//! integrator, the control application, optional agents — and what is compared: several
//! controllers (`[[controllers]]`), each run on every start state (`[initial]`).
//! [`Scenario::systems`] turns each controller into a [`SystemSpec`], the one description the
//! registry builds, and [`Scenario::run`] simulates them and computes their
//! [metrics](crate::metrics).
//!
//! The schema is documented field by field in `docs/scenarios.md`; the built-in scenarios
//! ([`builtin_scenarios`]) are TOML files shipped inside the crate and double as test fixtures.
//!
//! ```
//! use nonholo_sim::scenario::Scenario;
//! let src = r#"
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
//! "#;
//! let sc = Scenario::from_toml_str(src).unwrap();
//! let result = sc.run().unwrap();
//! assert_eq!(result.runs.len(), 2);
//! assert!(result.runs[0].metrics["final_error"] < 1e-3);
//! // TOML → scenario → TOML → the same scenario.
//! assert_eq!(Scenario::from_toml_str(&sc.to_toml_string().unwrap()).unwrap(), sc);
//!
//! let err = Scenario::from_toml_str(&src.replace("radius = 2.0", "radius = -1.0")).unwrap_err();
//! assert_eq!(err.to_string(), "reference.radius: must be > 0");
//! ```

mod builtin;
mod campaign;
mod parse;
mod run;

use std::path::Path;

use nonholo::error::check_positive;
use nonholo::integrate::Integrator;
use nonholo::obstacles::Obstacle;
use nonholo::reference::AnyReference;
use serde::{Deserialize, Serialize};

pub use builtin::builtin_scenarios;
pub(crate) use builtin::parse_all;
pub use campaign::RandomStarts;
pub use run::{RunResult, ScenarioResult};

use crate::engine::{ControlApplication, Shift};
use crate::metrics::MetricSettings;
use crate::system::{AgentSpec, Batch, ControllerSpec, Paths, PlantSpec, SpecError, SystemSpec};

/// The error type of scenarios (the system layer's [`SpecError`]).
pub type ScenarioError = SpecError;

/// The most steps (`duration / dt`) a scenario may ask for; beyond it the recorded
/// trajectories would not fit in memory comfortably.
pub const MAX_STEPS: usize = 10_000_000;

/// A complete experiment: a system (one plant, one reference, obstacles, agents) and what is
/// compared (several controllers, several start states).
///
/// Built by [`Scenario::from_toml_str`] / [`Scenario::from_path`] / [`Scenario::builtin`], or
/// field by field (then call [`Scenario::validate`]). Field meanings, units and defaults:
/// `docs/scenarios.md`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short identifier, e.g. `"unicycle-circle"`. Non-empty, one line.
    pub name: String,
    /// One-line description, shown by `nonholo list`.
    pub description: String,
    /// Step `dt` \[s\] (> 0): integration step, and control period with held control.
    pub dt: f64,
    /// Simulated time \[s\] (> 0); the run has `round(duration / dt)` steps.
    pub duration: f64,
    /// Plant integrator (`"euler" | "rk4" | "exact"`, default `"rk4"`).
    #[serde(default)]
    pub integrator: Integrator,
    /// How the control is applied over a step (`"held"`, default, or `"every_stage"`).
    #[serde(default)]
    pub control: ControlApplication,
    /// Seed (default 0) of the seeded parts (random start states, `[initial] random`);
    /// recorded in results.
    #[serde(default)]
    pub seed: u64,
    /// Radius of the robot's disc footprint for collision checks and obstacle terms \[m\]
    /// (≥ 0). Default 0.
    #[serde(default)]
    pub robot_radius: f64,
    /// The simulated robot (`[plant]`).
    pub plant: PlantSpec,
    /// The trajectory to track (`[reference]`).
    pub reference: AnyReference<f64>,
    /// The controllers compared (`[[controllers]]`), each run on every start state.
    pub controllers: Vec<NamedController>,
    /// Start states (`[initial]`), one environment per row.
    pub initial: InitialSpec,
    /// The agents of each environment (`[[agents]]`, optional: one agent by default).
    #[serde(default)]
    pub agents: Vec<AgentTemplate>,
    /// Obstacles (`[[obstacles]]`, optional): shape + motion each.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Metric settings (`[metrics]`, optional).
    #[serde(default)]
    pub metrics: MetricSettings,
}

/// One `[[controllers]]` entry: a label and a control law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NamedController {
    /// Label used in reports (`name`; default: the `kind`). Unique within a scenario.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The law and its parameters (`kind` and the remaining fields).
    #[serde(flatten)]
    pub law: ControllerSpec,
}

impl NamedController {
    /// The label: `name`, else the kind.
    pub fn label(&self) -> &str {
        self.name.as_deref().unwrap_or(self.law.kind())
    }
}

/// One `[[agents]]` entry: an agent of every environment. Its controller is the compared
/// controller unless it names its own (e.g. a leader).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct AgentTemplate {
    /// A label. Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The agent's own controller (default: the compared one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerSpec>,
    /// The agent's own reference (default: `[reference]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<AnyReference<f64>>,
    /// The agent's shift of its reference (flat: `time_offset`, `offset`).
    #[serde(default, flatten)]
    pub shift: Shift,
}

/// The `[initial]` table: where the robots start, one environment per row.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// One row per environment: the state of its one agent, or (with `[[agents]]`) one state
    /// per agent (`[[x, y, θ], [x, y, θ]]`) or all of them in one flat row.
    #[serde(default)]
    pub states: Vec<StartRow>,
    /// Random start states drawn from the scenario's `seed`, appended after `states`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random: Option<RandomStarts>,
    /// One shift of every reference per environment (a phase per environment; optional).
    #[serde(default)]
    pub shifts: Vec<Shift>,
}

/// One environment's start: one state, or one per agent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum StartRow {
    /// The states of the environment's agents, concatenated.
    Flat(Vec<f64>),
    /// One state per agent.
    PerAgent(Vec<Vec<f64>>),
}

impl StartRow {
    fn values(&self) -> Vec<f64> {
        match self {
            Self::Flat(v) => v.clone(),
            Self::PerAgent(rows) => rows.concat(),
        }
    }
}

impl Scenario {
    /// Parses and [validates](Scenario::validate) a scenario written in TOML.
    ///
    /// # Errors
    /// [`SpecError::Parse`] for TOML syntax errors, unknown or missing fields, unknown kinds
    /// and wrong types; [`SpecError::Invalid`] / [`SpecError::Core`] for values out of range.
    /// Each names the field.
    pub fn from_toml_str(src: &str) -> Result<Self, SpecError> {
        let scenario = parse::parse(src)?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads, parses and validates a scenario file.
    ///
    /// # Errors
    /// [`SpecError::Io`] if the file cannot be read, otherwise as [`Scenario::from_toml_str`]
    /// (the message then starts with the file name).
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, SpecError> {
        let path = path.as_ref();
        let src = std::fs::read_to_string(path)
            .map_err(|source| SpecError::Io { file: path.to_owned(), source })?;
        Self::from_toml_str(&src)
    }

    /// Parses and validates a scenario from a TOML value (a Python dict, a JSON document
    /// converted), with the same checks and paths as [`Scenario::from_toml_str`].
    ///
    /// # Errors
    /// As [`Scenario::from_toml_str`].
    pub fn from_value(value: toml::Value) -> Result<Self, SpecError> {
        let scenario: Self = crate::system::checked::from_value(value, "", "")?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// The scenario as a TOML value (what [`Scenario::from_value`] reads back).
    ///
    /// # Errors
    /// [`SpecError::Parse`] when a value has no TOML form (not expected).
    pub fn to_value(&self) -> Result<toml::Value, SpecError> {
        toml::Value::try_from(self)
            .map_err(|e| SpecError::Parse { path: String::new(), message: format!("cannot write TOML: {e}") })
    }

    /// The scenario as TOML text (what [`Scenario::from_toml_str`] reads back: TOML → scenario
    /// → TOML round-trips).
    ///
    /// # Errors
    /// As [`Scenario::to_value`].
    pub fn to_toml_string(&self) -> Result<String, SpecError> {
        toml::to_string(&self.to_value()?)
            .map_err(|e| SpecError::Parse { path: String::new(), message: format!("cannot write TOML: {e}") })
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

    /// Agents per environment (`K`).
    pub fn n_agents(&self) -> usize {
        self.agents.len().max(1)
    }

    /// The system of controller `i` (its agents run it unless they name their own), with the
    /// scenario's plant, reference, obstacles and settings; the agents' `x0` are those of the
    /// first start (the batch of [`Scenario::batch`] gives every environment's).
    ///
    /// # Panics
    /// When `i` is not a controller index.
    pub fn system(&self, i: usize) -> SystemSpec {
        let law = &self.controllers[i].law;
        let templates = if self.agents.is_empty() {
            std::slice::from_ref(&AgentTemplate::default()).to_vec()
        } else {
            self.agents.clone()
        };
        let first = self.start_values().ok().and_then(|s| s.into_iter().next()).unwrap_or_default();
        let nx = first.len() / templates.len().max(1);
        let agents = templates
            .into_iter()
            .enumerate()
            .map(|(a, t)| AgentSpec {
                name: t.name,
                controller: t.controller.unwrap_or_else(|| law.clone()),
                x0: first.get(a * nx..(a + 1) * nx).map(<[f64]>::to_vec).unwrap_or_default(),
                reference: t.reference,
                shift: t.shift,
            })
            .collect();
        SystemSpec {
            plant: self.plant,
            reference: self.reference.clone(),
            agents,
            obstacles: self.obstacles.clone(),
            robot_radius: self.robot_radius,
            dt: self.dt,
            integrator: self.integrator,
            control: self.control,
        }
    }

    /// Every controller's system, in file order, with its label.
    pub fn systems(&self) -> Vec<(String, SystemSpec)> {
        (0..self.controllers.len())
            .map(|i| (self.controllers[i].label().to_owned(), self.system(i)))
            .collect()
    }

    /// The start states of every environment (the rows of `initial.states`, then the random
    /// ones), as flat rows.
    fn start_values(&self) -> Result<Vec<Vec<f64>>, SpecError> {
        let mut rows: Vec<Vec<f64>> = self.initial.states.iter().map(StartRow::values).collect();
        if let Some(random) = &self.initial.random {
            rows.extend(random.draw(self.seed, self.n_agents()).map_err(SpecError::core("initial.random"))?);
        }
        Ok(rows)
    }

    /// The batch of every environment: start states and shifts.
    ///
    /// # Errors
    /// [`SpecError::Invalid`] for no start state or bad random starts.
    pub fn batch(&self) -> Result<Batch, SpecError> {
        let rows = self.start_values()?;
        if rows.is_empty() {
            return Err(SpecError::invalid("initial.states", "at least one start state is required"));
        }
        let names = state_names(&self.plant);
        let k = self.n_agents();
        for (e, row) in rows.iter().enumerate() {
            let path = if e < self.initial.states.len() {
                format!("initial.states[{e}]")
            } else {
                "initial.random".into()
            };
            if row.len() != names.len() * k {
                let per = if k > 1 { format!(" for each of {k} agents") } else { String::new() };
                return Err(SpecError::invalid(
                    path,
                    format!(
                        "expected {} values [{}]{per} for model `{}`, got {}",
                        names.len(),
                        names.join(", "),
                        self.plant.model(),
                        row.len()
                    ),
                ));
            }
            if let Some(j) = row.iter().position(|v| !v.is_finite()) {
                return Err(SpecError::invalid(
                    format!("{path}[{j}]"),
                    "must be finite (got NaN or infinity)",
                ));
            }
        }
        let shifts = (!self.initial.shifts.is_empty()).then(|| self.initial.shifts.clone());
        Ok(Batch { starts: Some(rows.concat()), shifts, parallel: true, scalar_only: false })
    }

    /// Checks every field: builds every controller's system (the core constructors check the
    /// ranges) and checks the steps, labels and start states.
    ///
    /// # Errors
    /// The first problem found, as a [`SpecError`] naming the field.
    pub fn validate(&self) -> Result<(), SpecError> {
        self.check_metadata()?;
        for i in 0..self.controllers.len() {
            self.build(i)?;
        }
        Ok(())
    }

    /// The checks that need no build.
    fn check_metadata(&self) -> Result<(), SpecError> {
        one_line("name", &self.name)?;
        one_line("description", &self.description)?;
        check_positive("dt", self.dt).map_err(SpecError::core(""))?;
        check_positive("duration", self.duration).map_err(SpecError::core(""))?;
        let steps = self.steps();
        if steps == 0 {
            return Err(SpecError::invalid("duration", "must be at least half a step (dt / 2)"));
        }
        if steps > MAX_STEPS {
            return Err(SpecError::invalid(
                "duration",
                format!("duration / dt = {steps} steps exceeds the limit of {MAX_STEPS}"),
            ));
        }
        if self.controllers.is_empty() {
            return Err(SpecError::invalid("controllers", "at least one controller is required"));
        }
        for (i, c) in self.controllers.iter().enumerate() {
            let path = format!("controllers[{i}].name");
            one_line(&path, c.label())?;
            if self.controllers[..i].iter().any(|o| o.label() == c.label()) {
                return Err(SpecError::invalid(path, format!("duplicate label `{}`", c.label())));
            }
        }
        self.metrics.validate().map_err(SpecError::core("metrics"))?;
        Ok(())
    }

    /// Builds controller `i`'s system over every start state, naming fields as the file does.
    pub(crate) fn build(&self, i: usize) -> Result<crate::system::BuiltSystem, SpecError> {
        let batch = self.batch()?;
        let own: Vec<bool> = self.agents.iter().map(|t| t.controller.is_some()).collect();
        let controller = |a: usize| {
            if own.get(a).copied().unwrap_or(false) {
                format!("agents[{a}].controller")
            } else {
                format!("controllers[{i}]")
            }
        };
        let explicit_rows = self.initial.states.len();
        let start = |e: usize| {
            if e < explicit_rows {
                format!("initial.states[{e}]")
            } else {
                "initial.random".to_owned()
            }
        };
        let paths = Paths { controller: &controller, start: &start };
        self.system(i).build_with(&batch, &paths)
    }
}

/// The state component names of a plant spec, in the order of a row of `initial.states`.
pub fn state_names(plant: &PlantSpec) -> &'static [&'static str] {
    match plant {
        PlantSpec::Unicycle(_) | PlantSpec::DiffDrive(_) => &["x", "y", "theta"],
        PlantSpec::Spherical(s) => match s.inputs {
            crate::system::SphericalInputs::Torque => {
                &["x", "y", "psi", "beta", "phi", "beta_dot", "phi_dot"]
            }
            crate::system::SphericalInputs::Velocity => &["x", "y", "psi", "beta", "phi"],
        },
    }
}

/// Non-empty and without line breaks.
fn one_line(path: &str, s: &str) -> Result<(), SpecError> {
    if s.trim().is_empty() {
        Err(SpecError::invalid(path, "must not be empty"))
    } else if s.contains(['\n', '\r']) {
        Err(SpecError::invalid(path, "must be a single line"))
    } else {
        Ok(())
    }
}
