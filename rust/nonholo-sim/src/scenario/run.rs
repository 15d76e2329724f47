//! The runner: one [`BatchSim`] per controller over all robots, then metrics per robot.

use std::collections::BTreeMap;
use std::sync::Arc;

use nonholo::control::{Controller, SphericalLaw, TorqueCascade};
use nonholo::math::{SVector, Vector3};
use nonholo::models::{Dynamics, SphericalDynamic, SphericalKinematic};
use nonholo::obstacles::ObstacleField;
use nonholo::reference::AnyReference;
use serde::Serialize;

use crate::batch::{BatchSim, SimSettings};
use crate::metrics::batch_metrics;
use crate::scenario::{Scenario, ScenarioError};
use crate::systems::{PlanarController, PlanarPlant};
use crate::trajectory::Trajectory;

/// The core objects of a validated scenario.
pub(crate) struct Built {
    pub(crate) system: System,
    pub(crate) reference: AnyReference<f64>,
    pub(crate) steps: usize,
    pub(crate) obstacles: std::sync::Arc<ObstacleField>,
}

/// The simulated plant, one controller per `[[controllers]]` entry and the start states, for
/// each family of plants (their state and input sizes differ).
pub(crate) enum System {
    /// Unicycle / differential drive: state `[x, y, θ]`, input `[v, ω]`.
    Planar { plant: PlanarPlant, controllers: Vec<PlanarController>, x0: Vec<Vector3<f64>> },
    /// Spherical robot, velocity inputs: state `[x, y, ψ, β, φ]`, input `[β̇, φ̇]`.
    SphericalKinematic {
        plant: SphericalKinematic<f64>,
        controllers: Vec<SphericalLaw<f64>>,
        x0: Vec<SVector<f64, 5>>,
    },
    /// Spherical robot, torque inputs: state `[x, y, ψ, β, φ, β̇, φ̇]`, input `[τ_β, τ_φ]`.
    SphericalDynamic {
        plant: SphericalDynamic<f64>,
        controllers: Vec<TorqueCascade<SphericalLaw<f64>>>,
        x0: Vec<SVector<f64, 7>>,
    },
}

impl System {
    /// Number of robots.
    fn robots(&self) -> usize {
        match self {
            Self::Planar { x0, .. } => x0.len(),
            Self::SphericalKinematic { x0, .. } => x0.len(),
            Self::SphericalDynamic { x0, .. } => x0.len(),
        }
    }
}

/// One [`BatchSim`] rollout per controller over all start states, with the obstacle monitor.
fn rollout_each<P, C, const NX: usize, const NU: usize>(
    plant: P,
    controllers: Vec<C>,
    x0: &[SVector<f64, NX>],
    reference: &AnyReference<f64>,
    settings: SimSettings,
    monitor: (&Arc<ObstacleField>, f64),
    steps: usize,
) -> nonholo::error::Result<Vec<Trajectory>>
where
    P: Dynamics<f64, NX, NU> + Clone + Sync + 'static,
    C: Controller<f64, NX, NU> + Clone + Send + 'static,
{
    controllers
        .into_iter()
        .map(|controller| {
            BatchSim::new(plant.clone(), controller, reference.clone(), x0, settings)
                .and_then(|sim| sim.with_obstacles(monitor.0.clone(), monitor.1))
                .and_then(|mut sim| sim.rollout(steps, 1))
        })
        .collect()
}

/// The metrics of one controller on one robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunResult {
    /// The controller's label (`name` in the file).
    pub controller: String,
    /// The controller's kind (`"feedback_linearization"`, `"pid_heading"`, …).
    pub kind: String,
    /// Robot index: the row of `initial.states`.
    pub robot: usize,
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
    /// One entry per (controller, robot), controllers in file order, robots in row order.
    pub runs: Vec<RunResult>,
    /// One batch trajectory per controller (label, trajectory), robots along the batch axis.
    pub trajectories: Vec<(String, Trajectory)>,
    /// The obstacles of the scenario (empty field when there are none), e.g. for plots.
    pub obstacles: ObstacleField,
    /// The robot footprint radius used for collision checks \[m\].
    pub robot_radius: f64,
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
    /// `{"scenario", "description", "seed", "runs": [{"controller", "kind", "robot", "metrics": {…}}]}`
    /// with metric keys sorted. Non-finite metrics (a `settling_time` of `inf`, a `NaN`
    /// statistic) are written as `null`. Trajectories are not included.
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

    /// The metrics of `controller` on `robot`, if that run exists.
    pub fn metrics(&self, controller: &str, robot: usize) -> Option<&BTreeMap<String, f64>> {
        self.runs.iter().find(|r| r.controller == controller && r.robot == robot).map(|r| &r.metrics)
    }
}

impl Scenario {
    /// Validates the scenario, then for each controller rolls out one [`BatchSim`] over all
    /// initial states (`round(duration / dt)` steps, every step recorded) and computes the
    /// metrics of each robot with the scenario's [`crate::metrics::MetricSettings`].
    ///
    /// A robot the simulator halts is not an error: its metrics carry `halted = 1`.
    ///
    /// # Errors
    /// Any validation error ([`Scenario::validate`]), or a core error from the simulator.
    pub fn run(&self) -> Result<ScenarioResult, ScenarioError> {
        let built = self.build()?;
        let settings = self.sim_settings();
        let monitor = (&built.obstacles, self.robot_radius);
        let (reference, steps) = (&built.reference, built.steps);
        let robots = built.system.robots();
        let trajs = match built.system {
            System::Planar { plant, controllers, ref x0 } => {
                rollout_each(plant, controllers, x0, reference, settings, monitor, steps)
            }
            System::SphericalKinematic { plant, controllers, ref x0 } => {
                rollout_each(plant, controllers, x0, reference, settings, monitor, steps)
            }
            System::SphericalDynamic { plant, controllers, ref x0 } => {
                rollout_each(plant, controllers, x0, reference, settings, monitor, steps)
            }
        }
        .map_err(ScenarioError::core(""))?;
        let mut runs = Vec::with_capacity(self.controllers.len() * robots);
        let mut trajectories = Vec::with_capacity(self.controllers.len());
        for (spec, traj) in self.controllers.iter().zip(trajs) {
            for (robot, metrics) in batch_metrics(&traj, &self.metrics).into_iter().enumerate() {
                runs.push(RunResult {
                    controller: spec.name.clone(),
                    kind: spec.law.kind().to_owned(),
                    robot,
                    metrics,
                });
            }
            trajectories.push((spec.name.clone(), traj));
        }
        Ok(ScenarioResult {
            name: self.name.clone(),
            description: self.description.clone(),
            seed: self.seed,
            runs,
            trajectories,
            obstacles: (*built.obstacles).clone(),
            robot_radius: self.robot_radius,
        })
    }
}
