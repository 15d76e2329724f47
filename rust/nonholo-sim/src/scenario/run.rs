//! The runner: one batch per controller over every start state, then metrics per robot.

use std::collections::BTreeMap;

use nonholo::obstacles::ObstacleField;
use serde::Serialize;

use crate::engine::Trajectory;
use crate::metrics::batch_metrics;
use crate::scenario::Scenario;
use crate::system::{build_field, registry, SpecError};

/// The metrics of one controller on one robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunResult {
    /// The controller's label (`name` in the file).
    pub controller: String,
    /// The kind of the robot's control law (`"feedback_linearization"`, `"pid_heading"`, …;
    /// for a wrapped law, the law's: [`crate::system::ControllerSpec::law_kind`]).
    pub kind: String,
    /// The wrappers around the law, outermost first (`["torque_cascade"]`; omitted when none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub wrappers: Vec<String>,
    /// Environment index: the row of `initial.states`.
    pub robot: usize,
    /// Agent index in the environment (only with several agents per environment).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub agent: Option<usize>,
    /// [`crate::metrics::trajectory_metrics`] of this robot, under their stable keys.
    pub metrics: BTreeMap<String, f64>,
}

/// Everything a scenario run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioResult {
    /// The scenario's name.
    pub name: String,
    /// The scenario's description.
    pub description: String,
    /// The scenario's seed.
    pub seed: u64,
    /// How the control was applied (`"held"` or `"every_stage"`).
    pub control: &'static str,
    /// Agents per environment.
    pub n_agents: usize,
    /// One entry per (controller, robot), controllers in file order, robots in row order
    /// (then agents).
    pub runs: Vec<RunResult>,
    /// One batch trajectory per controller (label, trajectory), robots along the batch axis.
    pub trajectories: Vec<(String, Trajectory)>,
    /// The obstacles of the scenario (empty field when there are none), e.g. for plots.
    pub obstacles: ObstacleField,
    /// The robot footprint radius used for collision checks \[m\].
    pub robot_radius: f64,
    /// The mode names of each controller label's kind (from the registry), for reports.
    pub mode_names: BTreeMap<String, Vec<String>>,
}

/// The JSON view of a result (no trajectories).
#[derive(Serialize)]
struct Report<'a> {
    scenario: &'a str,
    description: &'a str,
    seed: u64,
    runs: &'a [RunResult],
}

impl ScenarioResult {
    /// The result as pretty-printed JSON:
    /// `{"scenario", "description", "seed", "runs": [{"controller", "kind", "robot", ["agent",]
    /// "metrics": {…}}]}` with metric keys sorted. Non-finite metrics (a `settling_time` of
    /// `inf`, a `NaN` statistic) are written as `null`. Trajectories are not included.
    pub fn to_json(&self) -> String {
        let report = Report {
            scenario: &self.name,
            description: &self.description,
            seed: self.seed,
            runs: &self.runs,
        };
        // Serialising plain strings, integers and floats into a String cannot fail.
        serde_json::to_string_pretty(&report).unwrap_or_default()
    }

    /// The trajectory of the controller labelled `controller`, if any.
    pub fn trajectory(&self, controller: &str) -> Option<&Trajectory> {
        self.trajectories.iter().find(|(name, _)| name == controller).map(|(_, t)| t)
    }

    /// The metrics of `controller` on environment `robot` (agent 0), if that run exists.
    pub fn metrics(&self, controller: &str, robot: usize) -> Option<&BTreeMap<String, f64>> {
        self.runs
            .iter()
            .find(|r| r.controller == controller && r.robot == robot && r.agent.unwrap_or(0) == 0)
            .map(|r| &r.metrics)
    }
}

impl Scenario {
    /// Validates the scenario, then for each controller builds its system over every start
    /// state, rolls it out (`round(duration / dt)` steps, every step recorded) and computes the
    /// metrics of each robot with the scenario's [`crate::metrics::MetricSettings`].
    ///
    /// A robot the simulator halts is not an error: its metrics carry `halted = 1`.
    ///
    /// # Errors
    /// Any validation error ([`Scenario::validate`]), or a core error from the simulator.
    pub fn run(&self) -> Result<ScenarioResult, SpecError> {
        self.check_metadata()?;
        let steps = self.steps();
        let k = self.n_agents();
        let mut runs = Vec::new();
        let mut trajectories = Vec::with_capacity(self.controllers.len());
        let mut mode_names = BTreeMap::new();
        for (i, c) in self.controllers.iter().enumerate() {
            let mut sim = self.build(i)?;
            let traj = sim.rollout(steps, 1).map_err(SpecError::core(""))?;
            let system = self.system(i);
            for (r, metrics) in batch_metrics(&traj, &self.metrics).into_iter().enumerate() {
                let (env, agent) = (r / k, r % k);
                let spec = &system.agents[agent].controller;
                runs.push(RunResult {
                    controller: c.label().to_owned(),
                    kind: spec.law_kind().to_owned(),
                    wrappers: spec.wrappers().into_iter().map(str::to_owned).collect(),
                    robot: env,
                    agent: (k > 1).then_some(agent),
                    metrics,
                });
            }
            let names = registry::controller_kind(c.law.kind())
                .map(|kind| kind.modes.iter().map(|s| s.to_string()).collect())
                .unwrap_or_default();
            mode_names.insert(c.label().to_owned(), names);
            trajectories.push((c.label().to_owned(), traj));
        }
        Ok(ScenarioResult {
            name: self.name.clone(),
            description: self.description.clone(),
            seed: self.seed,
            control: self.control.name(),
            n_agents: k,
            runs,
            trajectories,
            obstacles: build_field(&self.obstacles)?,
            robot_radius: self.robot_radius,
            mode_names,
        })
    }
}
