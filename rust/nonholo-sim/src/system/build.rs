//! [`SystemSpec::build`]: the one place a run is put together — validate the spec, build the
//! plant, the world and one controller per robot through the registry, choose the lane kernel,
//! and hand the engine a [`BuiltSystem`].

use std::sync::Arc;

use nonholo::math::SVector;
use nonholo::models::{Dynamics, SphericalDynamic, SphericalKinematic};
use nonholo::obstacles::{Obstacle, ObstacleField};

use super::controller::{PlanarController, SphericalTorqueController, SphericalVelocityController};
use super::error::{join, SpecError};
use super::plant::{BuiltPlant, PlanarPlant, SphericalPlant};
use super::registry::{factory, kernel_for, BuildCx, Factory};
use super::spec::{AgentReference, Batch, SystemSpec};
use crate::engine::{BatchSim, SimSettings, Trajectory, MAX_ROBOTS};

/// The planar batch of a system.
pub type PlanarSim = BatchSim<PlanarPlant, PlanarController, AgentReference, 3, 2>;
/// The spherical batch with velocity inputs.
pub type KinematicSim = BatchSim<SphericalKinematic<f64>, SphericalVelocityController, AgentReference, 5, 2>;
/// The spherical batch with torque inputs.
pub type TorqueSim = BatchSim<SphericalDynamic<f64>, SphericalTorqueController, AgentReference, 7, 2>;

/// A built system, by plant family (the one dispatch over the families: their state sizes
/// differ); each variant is the engine's [`BatchSim`].
#[derive(Debug)]
pub enum BuiltSystem {
    /// Unicycles / differential drives.
    Planar(Box<PlanarSim>),
    /// Spherical robots, velocity inputs.
    SphericalKinematic(Box<KinematicSim>),
    /// Spherical robots, torque inputs.
    SphericalTorque(Box<TorqueSim>),
}

/// Dispatches `$body` with `$s` bound to the family's batch.
macro_rules! with_sim {
    ($self:expr, |$s:ident| $body:expr) => {
        match $self {
            BuiltSystem::Planar($s) => $body,
            BuiltSystem::SphericalKinematic($s) => $body,
            BuiltSystem::SphericalTorque($s) => $body,
        }
    };
}

impl BuiltSystem {
    /// See [`BatchSim::rollout`].
    ///
    /// # Errors
    /// As [`BatchSim::rollout`].
    pub fn rollout(&mut self, steps: usize, stride: usize) -> nonholo::error::Result<Trajectory> {
        with_sim!(self, |s| s.rollout(steps, stride))
    }

    /// Number of environments `N`.
    pub fn n_envs(&self) -> usize {
        with_sim!(self, |s| s.n_envs())
    }

    /// Agents per environment `K`.
    pub fn n_agents(&self) -> usize {
        with_sim!(self, |s| s.n_agents())
    }

    /// State dimension.
    pub fn nx(&self) -> usize {
        match self {
            Self::Planar(_) => 3,
            Self::SphericalKinematic(_) => 5,
            Self::SphericalTorque(_) => 7,
        }
    }

    /// The current time.
    pub fn time(&self) -> f64 {
        with_sim!(self, |s| s.time())
    }

    /// The settings.
    pub fn settings(&self) -> &SimSettings {
        with_sim!(self, |s| s.settings())
    }

    /// True when rollouts run a lane kernel ([`BatchSim::uses_lanes`]).
    pub fn uses_lanes(&self) -> bool {
        with_sim!(self, |s| s.uses_lanes())
    }

    /// The current states, `N · K · nx` numbers (robot-major).
    pub fn states(&self) -> Vec<f64> {
        fn flat<P, C, R, const NX: usize, const NU: usize>(s: &BatchSim<P, C, R, NX, NU>) -> Vec<f64>
        where
            P: Dynamics<f64, NX, NU> + Sync,
            C: nonholo::control::Controller<f64, NX, NU> + Send,
            R: nonholo::reference::Reference<f64> + Sync,
        {
            let n = s.n_envs() * s.n_agents();
            (0..n).flat_map(|r| s.state(r).iter().copied().collect::<Vec<_>>()).collect()
        }
        with_sim!(self, |s| flat(s))
    }
}

/// What [`BuiltSystem::step_inputs`] reports, flat over the `N · K` robots (robot-major).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepReport {
    /// The inputs applied after the plant's saturation (`N · K · nu`; zero for halted robots).
    pub u: Vec<f64>,
    /// Status codes ([`nonholo::control::ControlStatus::code`]) per robot.
    pub status: Vec<u8>,
    /// Whether each robot is halted after the step.
    pub halted: Vec<bool>,
    /// Whether each robot touches an obstacle or another agent after the step.
    pub in_contact: Vec<bool>,
    /// Clearance to the nearest obstacle per robot \[m\] (`+∞` without obstacles).
    pub clearance: Vec<f64>,
    /// Clearance to the nearest other agent per robot \[m\] (`+∞` with one agent).
    pub robot_clearance: Vec<f64>,
    /// Robots halted at this step and why.
    pub halts: Vec<(usize, String)>,
}

/// `flat` (a multiple of `N`) as fixed-size vectors.
fn vectors<const N: usize>(
    flat: &[f64],
    field: &'static str,
) -> nonholo::error::Result<Vec<SVector<f64, N>>> {
    if !flat.len().is_multiple_of(N) {
        return Err(nonholo::error::Error::InvalidParameter { field, reason: "wrong number of components" });
    }
    Ok(flat.chunks_exact(N).map(SVector::<f64, N>::from_column_slice).collect())
}

impl BuiltSystem {
    /// Input dimension.
    pub fn nu(&self) -> usize {
        2
    }

    /// The start states, `N · K · nx` numbers (robot-major).
    pub fn start_states(&self) -> Vec<f64> {
        with_sim!(self, |s| s.start_states().iter().flat_map(|x| x.iter().copied()).collect())
    }

    /// See [`BatchSim::reset`]; `noise` holds `nx` deviations.
    ///
    /// # Errors
    /// As [`BatchSim::reset`], and for a `noise` of the wrong length.
    pub fn reset(&mut self, seed: u64, noise: Option<&[f64]>) -> nonholo::error::Result<()> {
        let nx = self.nx();
        if noise.is_some_and(|n| n.len() != nx) {
            return Err(nonholo::error::Error::InvalidParameter {
                field: "noise",
                reason: "need one deviation per state component",
            });
        }
        with_sim!(self, |s| {
            let sigma = noise.map(|n| vectors(n, "noise")).transpose()?;
            s.reset(seed, sigma.as_ref().and_then(|v| v.first()))
        })
    }

    /// See [`BatchSim::set_states`]; `states` holds `N · K · nx` numbers.
    ///
    /// # Errors
    /// As [`BatchSim::set_states`].
    pub fn set_states(&mut self, states: &[f64]) -> nonholo::error::Result<()> {
        with_sim!(self, |s| s.set_states(&vectors(states, "states")?))
    }

    /// See [`BatchSim::check_states`]; `states` holds `N · K · nx` numbers.
    ///
    /// # Errors
    /// As [`BatchSim::set_states`].
    pub fn check_states(&self, states: &[f64]) -> nonholo::error::Result<()> {
        with_sim!(self, |s| s.check_states(&vectors(states, "states")?))
    }

    /// See [`BatchSim::step_inputs`]; `inputs` holds `N · K · nu` numbers.
    ///
    /// # Errors
    /// As [`BatchSim::step_inputs`].
    pub fn step_inputs(&mut self, inputs: &[f64]) -> nonholo::error::Result<StepReport> {
        with_sim!(self, |s| {
            let steps = s.step_inputs(&vectors(inputs, "actions")?)?;
            let mut r = StepReport::default();
            for (robot, st) in steps.iter().enumerate() {
                r.u.extend(st.out.u.iter().copied());
                r.status.push(st.out.status.code());
                r.halted.push(s.is_halted(robot));
                r.in_contact.push(s.in_contact(robot));
                r.clearance.push(st.clearance);
                r.robot_clearance.push(st.robot_clearance);
                if let Some(e) = &st.out.halt {
                    r.halts.push((robot, e.to_string()));
                }
            }
            Ok(r)
        })
    }

    /// Robot `robot`'s clearances to the nearest obstacle and the nearest other agent at its
    /// last observed state ([`BatchSim::clearances`]).
    pub fn clearances(&self, robot: usize) -> (f64, f64) {
        with_sim!(self, |s| s.clearances(robot))
    }

    /// Whether robot `robot` is halted / touches something at its current state.
    pub fn robot_flags(&self, robot: usize) -> (bool, bool) {
        with_sim!(self, |s| (s.is_halted(robot), s.in_contact(robot)))
    }
}

/// A controller built from a system, by plant family ([`SystemSpec::build_controller`]).
#[derive(Debug)]
#[allow(
    clippy::large_enum_variant,
    reason = "built once per run and moved into the engine; boxing the cascade buys nothing"
)]
pub enum BuiltController {
    /// A planar controller.
    Planar(PlanarController),
    /// A spherical controller for velocity inputs (a paper's law or the NMPC).
    Kinematic(SphericalVelocityController),
    /// A spherical controller for torque inputs (a torque cascade).
    Torque(SphericalTorqueController),
}

/// What [`SystemSpec::prepare`] settles before any robot is built.
struct Prepared {
    plant: BuiltPlant,
    obstacles: Arc<ObstacleField>,
    refs: Vec<AgentReference>,
    factories: Vec<Factory>,
}

/// How a system's parts are named in errors: a scenario names its controllers
/// `controllers[i]` and its starts `initial.states[j]`, a plain system `agents[a].controller`
/// and `starts[e]`.
pub struct Paths<'a> {
    /// The table of agent `a`'s controller.
    pub controller: &'a dyn Fn(usize) -> String,
    /// The start state of environment `e` (all its agents).
    pub start: &'a dyn Fn(usize) -> String,
}

impl Default for Paths<'_> {
    fn default() -> Self {
        Self { controller: &|a| format!("agents[{a}].controller"), start: &|e| format!("starts[{e}]") }
    }
}

impl SystemSpec {
    /// Builds the system for `batch` (its start states and shifts; by default one environment
    /// at the agents' `x0`), naming fields as [`Paths::default`] does.
    ///
    /// # Errors
    /// The first invalid field, as a [`SpecError`] naming it.
    pub fn build(&self, batch: &Batch) -> Result<BuiltSystem, SpecError> {
        self.build_with(batch, &Paths::default())
    }

    /// [`SystemSpec::build`] with the caller's field names.
    ///
    /// # Errors
    /// As [`SystemSpec::build`].
    pub fn build_with(&self, batch: &Batch, paths: &Paths<'_>) -> Result<BuiltSystem, SpecError> {
        let settings = self.sim_settings(batch.parallel);
        let Prepared { plant, obstacles, refs, factories } = self.prepare(paths)?;
        let k = self.agents.len();
        let nx = plant_nx(&plant);
        let starts = self.starts(batch, nx, paths)?;
        let world = (!obstacles.is_empty()).then_some(&*obstacles);
        let kernel = if k == 1 && !batch.scalar_only {
            kernel_for(&plant, &factories[0], settings.integrator, world)
        } else {
            None
        };
        let n = starts.len() / (k * nx);
        let core = SpecError::core("");
        let sim = match plant {
            BuiltPlant::Planar(p) => {
                let controllers = instances(&factories, n, |f| {
                    f.make().map(|c| match c {
                        BuiltController::Planar(c) => c,
                        _ => unreachable!("a planar system builds planar controllers"),
                    })
                })?;
                BuiltSystem::Planar(Box::new(
                    finish(
                        BatchSim::with_agents(p, refs, controllers, rows(&starts), settings),
                        self,
                        batch,
                        &obstacles,
                    )
                    .map_err(core)?
                    .with_lanes(kernel),
                ))
            }
            BuiltPlant::Spherical(SphericalPlant::Kinematic(p)) => {
                let controllers = instances(&factories, n, |f| {
                    f.make().map(|c| match c {
                        BuiltController::Kinematic(c) => c,
                        _ => unreachable!("a velocity plant builds kinematic laws"),
                    })
                })?;
                BuiltSystem::SphericalKinematic(Box::new(
                    finish(
                        BatchSim::with_agents(p, refs, controllers, rows(&starts), settings),
                        self,
                        batch,
                        &obstacles,
                    )
                    .map_err(core)?
                    .with_lanes(kernel),
                ))
            }
            BuiltPlant::Spherical(SphericalPlant::Dynamic(p)) => {
                let controllers = instances(&factories, n, |f| {
                    f.make().map(|c| match c {
                        BuiltController::Torque(c) => c,
                        _ => unreachable!("a torque plant builds torque cascades"),
                    })
                })?;
                BuiltSystem::SphericalTorque(Box::new(
                    finish(
                        BatchSim::with_agents(p, refs, controllers, rows(&starts), settings),
                        self,
                        batch,
                        &obstacles,
                    )
                    .map_err(core)?
                    .with_lanes(kernel),
                ))
            }
        };
        Ok(sim)
    }

    /// Agent `a`'s controller, built as a batch would build it (fresh memory): for stepping a
    /// controller by hand or evaluating it outside a simulation.
    ///
    /// # Errors
    /// As [`SystemSpec::build`], but the fields of agent `a`'s controller are named relative to
    /// its table (`lookahead`, not `agents[0].controller.lookahead`).
    ///
    /// # Panics
    /// When `a` is not an agent index.
    pub fn build_controller(&self, a: usize) -> Result<BuiltController, SpecError> {
        let controller = |b: usize| if b == a { String::new() } else { format!("agents[{b}].controller") };
        let paths = Paths { controller: &controller, ..Paths::default() };
        let prepared = self.prepare(&paths)?;
        prepared.factories[a].make().map_err(SpecError::core(""))
    }

    /// The plant, the world, the agents' references and their controllers' factories, checked.
    fn prepare(&self, paths: &Paths<'_>) -> Result<Prepared, SpecError> {
        let settings = self.sim_settings(false);
        settings.validate().map_err(SpecError::core(""))?;
        let plant = self.plant.build().map_err(SpecError::core("plant"))?;
        match &plant {
            BuiltPlant::Planar(p) => settings.integrator.check_model(p),
            BuiltPlant::Spherical(SphericalPlant::Kinematic(p)) => settings.integrator.check_model(p),
            BuiltPlant::Spherical(SphericalPlant::Dynamic(p)) => settings.integrator.check_model(p),
        }
        .map_err(SpecError::core("integrator"))?;
        nonholo::error::check_finite("robot_radius", self.robot_radius).map_err(SpecError::core(""))?;
        if self.robot_radius < 0.0 {
            return Err(SpecError::invalid("robot_radius", "must be >= 0"));
        }
        let k = self.agents.len();
        if k == 0 {
            return Err(SpecError::invalid("agents", "at least one agent is required"));
        }
        let obstacles = Arc::new(build_field(&self.obstacles)?);
        let reference = self.reference.clone().validated().map_err(SpecError::core("reference"))?;
        let mut refs = Vec::with_capacity(k);
        let mut factories = Vec::with_capacity(k);
        for (a, agent) in self.agents.iter().enumerate() {
            let base = match &agent.reference {
                None => reference.clone(),
                Some(r) => {
                    r.clone().validated().map_err(SpecError::core(&format!("agents[{a}].reference")))?
                }
            };
            agent.shift.validate().map_err(SpecError::core(&format!("agents[{a}]")))?;
            let r = AgentReference { base, shift: agent.shift };
            let cx = BuildCx {
                plant: &plant,
                reference: &r,
                dt: self.dt,
                obstacles: &obstacles,
                robot_radius: self.robot_radius,
            };
            factories.push(factory(&agent.controller, &cx, &(paths.controller)(a))?);
            refs.push(r);
        }
        Ok(Prepared { plant, obstacles, refs, factories })
    }

    /// The start states of the batch (`N · K · nx`), checked for shape and finiteness.
    fn starts(&self, batch: &Batch, nx: usize, paths: &Paths<'_>) -> Result<Vec<f64>, SpecError> {
        let k = self.agents.len();
        let per_env = k * nx;
        let starts = match &batch.starts {
            Some(s) => s.clone(),
            None => {
                let mut out = Vec::with_capacity(per_env);
                for (a, agent) in self.agents.iter().enumerate() {
                    if agent.x0.len() != nx {
                        return Err(SpecError::invalid(
                            format!("agents[{a}].x0"),
                            format!("expected {nx} values for the plant's state, got {}", agent.x0.len()),
                        ));
                    }
                    out.extend_from_slice(&agent.x0);
                }
                out
            }
        };
        if starts.is_empty() || starts.len() % per_env != 0 {
            return Err(SpecError::invalid(
                (paths.start)(0),
                format!(
                    "expected {k} agent(s) x {nx} state values per environment, got {} values",
                    starts.len()
                ),
            ));
        }
        if starts.len() / nx > MAX_ROBOTS {
            return Err(SpecError::invalid((paths.start)(0), format!("more than {MAX_ROBOTS} robots")));
        }
        if let Some(i) = starts.iter().position(|v| !v.is_finite()) {
            return Err(SpecError::invalid(
                (paths.start)(i / per_env),
                "must be finite (got NaN or infinity)",
            ));
        }
        if let Some(shifts) = &batch.shifts {
            if shifts.len() != starts.len() / per_env {
                return Err(SpecError::invalid("shifts", "need one shift per environment"));
            }
        }
        Ok(starts)
    }
}

/// The state size of the plant family.
fn plant_nx(plant: &BuiltPlant) -> usize {
    match plant {
        BuiltPlant::Planar(_) => 3,
        BuiltPlant::Spherical(SphericalPlant::Kinematic(_)) => 5,
        BuiltPlant::Spherical(SphericalPlant::Dynamic(_)) => 7,
    }
}

/// `starts` as state vectors.
fn rows<const NX: usize>(starts: &[f64]) -> Vec<SVector<f64, NX>> {
    starts.chunks_exact(NX).map(SVector::from_column_slice).collect()
}

/// One controller per robot: environment `e`'s agent `a` from `factories[a]`.
fn instances<C>(
    factories: &[Factory],
    n: usize,
    make: impl Fn(&Factory) -> nonholo::error::Result<C>,
) -> Result<Vec<C>, SpecError> {
    let mut out = Vec::with_capacity(n * factories.len());
    for _ in 0..n {
        for f in factories {
            out.push(make(f).map_err(SpecError::core(""))?);
        }
    }
    Ok(out)
}

/// The world and the shifts on a new batch.
fn finish<P, C, const NX: usize, const NU: usize>(
    sim: nonholo::error::Result<BatchSim<P, C, AgentReference, NX, NU>>,
    spec: &SystemSpec,
    batch: &Batch,
    obstacles: &Arc<ObstacleField>,
) -> nonholo::error::Result<BatchSim<P, C, AgentReference, NX, NU>>
where
    P: Dynamics<f64, NX, NU> + Sync,
    C: nonholo::control::Controller<f64, NX, NU> + Send,
{
    let mut sim = sim?.with_obstacles(obstacles.clone(), spec.robot_radius)?;
    if let Some(shifts) = &batch.shifts {
        sim = sim.with_env_shifts(shifts.clone())?;
    }
    Ok(sim)
}

/// The field of `obstacles`, reporting the first bad obstacle under `obstacles[i].shape` /
/// `obstacles[i].motion`.
pub(crate) fn build_field(obstacles: &[Obstacle]) -> Result<ObstacleField, SpecError> {
    let mut out = Vec::with_capacity(obstacles.len());
    for (i, o) in obstacles.iter().enumerate() {
        let path = format!("obstacles[{i}]");
        let shape = o.shape.clone().validated().map_err(SpecError::core(&join(&path, "shape")))?;
        if let nonholo::obstacles::Motion::AlongReference { reference, .. } = &o.motion {
            (**reference).clone().validated().map_err(SpecError::core(&join(&path, "motion.reference")))?;
        }
        o.motion.validate().map_err(SpecError::core(&join(&path, "motion")))?;
        out.push(Obstacle { shape, motion: o.motion.clone() });
    }
    ObstacleField::new(out).map_err(SpecError::core("obstacles"))
}
