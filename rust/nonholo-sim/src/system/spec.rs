//! [`SystemSpec`]: the one description of a run — the plant, the agents of an environment with
//! their controllers, start states and references, the obstacles, the monitors' robot radius
//! and the simulation settings — as serde data (TOML, JSON, Python dicts, pickles).

use nonholo::integrate::Integrator;
use nonholo::obstacles::Obstacle;
use nonholo::reference::{AnyReference, RefSample, Reference};
use serde::{Deserialize, Serialize};

use super::controller::ControllerSpec;
use super::plant::PlantSpec;
use crate::engine::{ControlApplication, Shift, Shifted, SimSettings};

/// One environment: a plant model shared by `K ≥ 1` agents, their controllers and starts, the
/// reference, the world and the settings. [`SystemSpec::build`] turns it (and `N` start states
/// per agent) into a batch.
///
/// ```
/// use nonholo_sim::system::SystemSpec;
/// let spec: SystemSpec = toml::from_str(r#"
///     dt = 0.01
///     plant = { model = "unicycle", v_max = 1.5, omega_max = 4.0 }
///     reference = { kind = "circle", radius = 2.0, omega = 0.5 }
///     agents = [{ controller = { kind = "feedback_linearization" }, x0 = [2.5, 0.0, 1.0] }]
/// "#).unwrap();
/// let mut sim = spec.build(&Default::default()).unwrap();
/// let traj = sim.rollout(2000, 1).unwrap();
/// assert!(traj.err.iter().rev().take(2).all(|e| e.abs() < 1e-3));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SystemSpec {
    /// The simulated robot model (every agent's plant).
    pub plant: PlantSpec,
    /// The reference every agent tracks unless it names its own.
    pub reference: AnyReference<f64>,
    /// The agents of the environment, leader first (`K ≥ 1`).
    pub agents: Vec<AgentSpec>,
    /// The obstacles: sensed by the controllers, checked by the monitor every step.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// The robot disc radius of the monitors and of the obstacle terms \[m\] (≥ 0). Default 0.
    #[serde(default)]
    pub robot_radius: f64,
    /// The step \[s\] (> 0): integration step, and control period with held control.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// The plant's integrator. Default `"rk4"`.
    #[serde(default)]
    pub integrator: Integrator,
    /// How the control is applied over a step: `"held"` (default) or `"every_stage"`.
    #[serde(default)]
    pub control: ControlApplication,
}

fn default_dt() -> f64 {
    0.01
}

/// One agent of a [`SystemSpec`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentSpec {
    /// A label (reports, plots). Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The agent's controller.
    pub controller: ControllerSpec,
    /// The start state (the plant's state order; overridden by the start states of a batch).
    #[serde(default)]
    pub x0: Vec<f64>,
    /// The agent's own reference; default the system's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<AnyReference<f64>>,
    /// The agent's shift of its reference, `r(t + time_offset) + offset` (flat:
    /// `time_offset`, `offset`).
    #[serde(default, flatten)]
    pub shift: Shift,
}

/// What a batch adds to a [`SystemSpec`]: `N` environments' start states and shifts.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Batch {
    /// Start states, `N · K · nx` numbers (environment-major, then agent): `None` is one
    /// environment at the agents' `x0`.
    pub starts: Option<Vec<f64>>,
    /// One shift of every reference per environment (`None`: unshifted).
    pub shifts: Option<Vec<Shift>>,
    /// Spread the environments over threads (the results are the same bits). Default off;
    /// [`Batch::parallel`] turns it on.
    pub parallel: bool,
    /// Step every environment through the scalar step even where the registry has a lane
    /// kernel (the results are the same bits; for comparisons and profiling). Default off.
    pub scalar_only: bool,
}

impl Batch {
    /// `N` environments from `starts` (`N · K · nx` numbers), in parallel.
    pub fn from_starts(starts: Vec<f64>) -> Self {
        Self { starts: Some(starts), shifts: None, parallel: true, scalar_only: false }
    }

    /// The same batch spread over threads.
    pub fn parallel(mut self) -> Self {
        self.parallel = true;
        self
    }
}

impl SystemSpec {
    /// A system of one agent running `controller` from `x0`.
    pub fn single(
        plant: PlantSpec,
        controller: ControllerSpec,
        reference: AnyReference<f64>,
        x0: Vec<f64>,
    ) -> Self {
        Self {
            plant,
            reference,
            agents: vec![AgentSpec { name: None, controller, x0, reference: None, shift: Shift::default() }],
            obstacles: Vec::new(),
            robot_radius: 0.0,
            dt: default_dt(),
            integrator: Integrator::default(),
            control: ControlApplication::default(),
        }
    }

    /// The simulation settings (`t0 = 0`).
    pub fn sim_settings(&self, parallel: bool) -> SimSettings {
        SimSettings { dt: self.dt, integrator: self.integrator, t0: 0.0, parallel, control: self.control }
    }

    /// Agent `a`'s reference: its own or the system's, with its shift.
    pub fn agent_reference(&self, a: usize) -> AgentReference {
        let agent = &self.agents[a];
        AgentReference {
            base: agent.reference.clone().unwrap_or_else(|| self.reference.clone()),
            shift: agent.shift,
        }
    }
}

/// An agent's reference: a reference and a shift of it (identity: sampled as is, bit for bit).
#[derive(Debug, Clone, PartialEq)]
pub struct AgentReference {
    /// The reference.
    pub base: AnyReference<f64>,
    /// Its shift.
    pub shift: Shift,
}

impl Reference<f64> for AgentReference {
    #[inline]
    fn sample(&self, t: f64) -> RefSample<f64> {
        if self.shift.is_identity() {
            self.base.sample(t)
        } else {
            Shifted { inner: &self.base, shift: self.shift }.sample(t)
        }
    }
}
