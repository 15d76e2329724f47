//! [`BatchSim`]: `N` independent environments of `K` agents each, stepped together, serially or
//! with rayon.
//!
//! Determinism: every environment runs the same scalar step ([`super::step::step_env`]) as
//! [`super::Simulator`], so a batch equals a loop of single simulations bit for bit, and the
//! parallel schedule equals the serial one bit for bit (environments never interact; the split
//! only changes who computes them). Inside an environment the agents interact only through what
//! they sense: the snapshot of every agent's state at the start of the step. Supported
//! plant/controller/integrator combinations run a lane kernel instead (module `kernels`,
//! chosen by the system registry): several environments per SIMD register, through the same
//! generic maths, so the bits are still those of the scalar step.

use std::sync::Arc;

use nonholo::control::Controller;
use nonholo::error::{Error, Result};
use nonholo::math::{all_finite, SVector, Vector2};
use nonholo::models::Dynamics;
use nonholo::obstacles::ObstacleField;
use nonholo::reference::Reference;
use rayon::prelude::*;

use super::agent::{Agent, StepOut};
use super::kernels::{self, LaneKernel};
use super::monitor::{nearest_robot, Collider, ContactLog};
use super::references::{SampledAt, Shift, Shifted};
use super::settings::{ControlApplication, SimSettings};
use super::step::{step_env, EnvRefs, Frame, Scratch};
use super::trajectory::{Contacts, Halt, Trajectory};

mod stepping;
pub use stepping::InputStep;

/// Robots per rayon task (whole environments): large enough to amortise scheduling, small
/// enough to balance (and to keep a lane kernel's structure-of-arrays copy of the chunk in L1).
pub(crate) const CHUNK: usize = 256;

/// The most robots (`N · K`) a batch accepts.
pub const MAX_ROBOTS: usize = 1 << 26;

/// The most `(recorded samples) × robots` one rollout may record (about 7 GB of arrays for a
/// 3-state plant); larger requests are refused before anything is allocated.
pub const MAX_RECORDED: usize = 1 << 27;

/// `N` environments of `K` agents sharing a plant model, per-agent references and settings;
/// each agent has its own controller (with its own memory) and state.
#[derive(Debug)]
pub struct BatchSim<P, C, R, const NX: usize, const NU: usize> {
    plant: P,
    /// One reference per agent (`K`).
    refs: Vec<R>,
    /// One shift of the references per environment (`N`), when given.
    shifts: Option<Vec<Shift>>,
    settings: SimSettings,
    /// Agents per environment `K`.
    k: usize,
    /// `N · K` agents, environment-major.
    agents: Vec<Agent<C, NX>>,
    /// The start states (`N · K`), for [`BatchSim::reset`].
    initial: Vec<SVector<f64, NX>>,
    step: usize,
    /// The lane kernel chosen by the registry, when the system has one.
    lanes: Option<LaneKernel>,
    /// Obstacles sensed by the controllers and checked every step (none when empty).
    obstacles: Option<Arc<ObstacleField>>,
    /// The robot disc radius of the collision monitors \[m\].
    robot_radius: f64,
}

impl<P, C, R, const NX: usize, const NU: usize> BatchSim<P, C, R, NX, NU>
where
    P: Dynamics<f64, NX, NU> + Sync,
    C: Controller<f64, NX, NU> + Send,
    R: Reference<f64> + Sync,
{
    /// A batch with one environment (of one agent) per initial state, each with a clone of
    /// `controller`.
    ///
    /// # Errors
    /// Invalid settings, a non-finite initial state (`x0`), an integrator the plant does not
    /// support, or every-stage control with a controller that keeps memory. Nothing is built on
    /// error.
    pub fn new(
        plant: P,
        controller: C,
        reference: R,
        x0: &[SVector<f64, NX>],
        settings: SimSettings,
    ) -> Result<Self>
    where
        C: Clone,
    {
        let controllers = vec![controller; x0.len()];
        Self::with_agents(plant, vec![reference], controllers, x0.to_vec(), settings)
    }

    /// A batch of `N = x0.len() / K` environments of `K = references.len()` agents: agent `a`
    /// of environment `e` is robot `e · K + a`, starts at `x0[e · K + a]` with controller
    /// `controllers[e · K + a]` and tracks `references[a]`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for no reference, mismatched lengths or too many robots
    /// (field `x0`), and as [`BatchSim::new`].
    pub fn with_agents(
        plant: P,
        references: Vec<R>,
        controllers: Vec<C>,
        x0: Vec<SVector<f64, NX>>,
        settings: SimSettings,
    ) -> Result<Self> {
        settings.validate()?;
        settings.integrator.check_model(&plant)?;
        let k = references.len();
        if k == 0 {
            return Err(Error::InvalidParameter { field: "references", reason: "need one per agent (>= 1)" });
        }
        if controllers.len() != x0.len() || !x0.len().is_multiple_of(k) {
            return Err(Error::InvalidParameter {
                field: "x0",
                reason: "need one start state and one controller per agent of every environment",
            });
        }
        if x0.len() > MAX_ROBOTS {
            return Err(Error::InvalidParameter { field: "x0", reason: "too many robots (limit 2^26)" });
        }
        if x0.iter().any(|x| !all_finite(x)) {
            return Err(Error::NonFinite { field: "x0" });
        }
        if settings.control == ControlApplication::EveryStage
            && controllers.iter().any(|c| !c.is_memoryless())
        {
            return Err(Error::Unsupported {
                what: "control = \"every_stage\" with a controller that keeps memory (PID, MPC, supervisor)",
            });
        }
        let initial = x0.clone();
        let agents = controllers.into_iter().zip(x0).map(|(c, x)| Agent::new(c, x)).collect();
        Ok(Self {
            plant,
            refs: references,
            shifts: None,
            settings,
            k,
            agents,
            initial,
            step: 0,
            lanes: None,
            obstacles: None,
            robot_radius: 0.0,
        })
    }

    /// The controllers sense `field` and the monitors check every robot — a disc of
    /// `robot_radius` at the first two state components — against it and against the other
    /// agents of its environment at every step: clearance, contact onsets and time in contact go
    /// into [`Trajectory::contacts`] and [`Trajectory::robot_contacts`]. An empty field senses
    /// and checks nothing.
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::InvalidParameter`] for a bad `robot_radius`.
    pub fn with_obstacles(mut self, field: Arc<ObstacleField>, robot_radius: f64) -> Result<Self> {
        self = self.with_robot_radius(robot_radius)?;
        self.obstacles = if field.is_empty() { None } else { Some(field) };
        Ok(self)
    }

    /// The robot disc radius of the monitors (obstacles and other agents) \[m\].
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::InvalidParameter`] unless finite and ≥ 0.
    pub fn with_robot_radius(mut self, robot_radius: f64) -> Result<Self> {
        nonholo::error::check_finite("robot_radius", robot_radius)?;
        if robot_radius < 0.0 {
            return Err(Error::InvalidParameter { field: "robot_radius", reason: "must be >= 0" });
        }
        self.robot_radius = robot_radius;
        Ok(self)
    }

    /// Shifts every reference of environment `e` by `shifts[e]` (a phase and an offset per
    /// environment).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless there is one shift per environment; non-finite shifts.
    pub fn with_env_shifts(mut self, shifts: Vec<Shift>) -> Result<Self> {
        if shifts.len() != self.n_envs() {
            return Err(Error::InvalidParameter { field: "shifts", reason: "need one per environment" });
        }
        for s in &shifts {
            s.validate()?;
        }
        self.shifts = if shifts.iter().all(Shift::is_identity) { None } else { Some(shifts) };
        Ok(self)
    }

    /// Uses `kernel` for rollouts when its conditions hold (the registry's choice).
    pub(crate) fn with_lanes(mut self, kernel: Option<LaneKernel>) -> Self {
        self.lanes = kernel;
        self
    }

    /// True when [`BatchSim::rollout`] runs a lane kernel (several environments per SIMD
    /// register) rather than one environment at a time. The registry chooses the kernel for
    /// the plant, controller and integrator (`system::kernel_for`); a kernel runs one agent per
    /// environment, unshifted references and held control. The results are the same bits
    /// either way.
    pub fn uses_lanes(&self) -> bool {
        self.active_kernel().is_some()
    }

    fn active_kernel(&self) -> Option<&LaneKernel> {
        let plain = self.k == 1 && self.shifts.is_none() && self.settings.control == ControlApplication::Held;
        self.lanes.as_ref().filter(|k| plain && k.handles(self.obstacles.as_deref()))
    }

    /// Number of environments `N`.
    pub fn n_envs(&self) -> usize {
        self.agents.len() / self.k
    }

    /// Agents per environment `K`.
    pub fn n_agents(&self) -> usize {
        self.k
    }

    /// The current simulation time.
    pub fn time(&self) -> f64 {
        self.time_at(self.step)
    }

    /// The settings.
    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The current state of robot `robot` (`env · K + agent`).
    ///
    /// # Panics
    /// When `robot >= N · K`.
    pub fn state(&self, robot: usize) -> &SVector<f64, NX> {
        &self.agents[robot].x
    }

    /// True when robot `robot` was halted.
    pub fn is_halted(&self, robot: usize) -> bool {
        self.agents[robot].halted
    }

    /// Refuses a run whose end time `t0 + (step + steps)·dt` leaves the world bound
    /// ([`nonholo::error::MAX_MAGNITUDE`] s): the recorded times would overflow.
    fn check_end_time(&self, steps: usize) -> Result<()> {
        let end = self.time_at(self.step.saturating_add(steps));
        if end.is_finite() && end.abs() <= nonholo::error::MAX_MAGNITUDE {
            Ok(())
        } else {
            Err(Error::InvalidParameter {
                field: "dt",
                reason: "t0 + steps x dt beyond 1e9 s (the world bound)",
            })
        }
    }

    /// Time of step `k`, `t0 + k·dt` (no accumulated rounding).
    fn time_at(&self, k: usize) -> f64 {
        self.settings.t0 + k as f64 * self.settings.dt
    }

    /// Advances every environment `steps` steps, recording every `stride`-th state
    /// (`stride ≥ 1`; the final state is always recorded when `steps` is a multiple of it).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `stride == 0` or a recording too large for memory.
    /// Failures of single robots are not errors: they are halted and listed in
    /// [`Trajectory::halts`].
    pub fn rollout(&mut self, steps: usize, stride: usize) -> Result<Trajectory> {
        if stride == 0 {
            return Err(Error::InvalidParameter { field: "stride", reason: "must be >= 1" });
        }
        self.check_end_time(steps)?;
        let n = self.agents.len();
        let recorded = steps / stride;
        if (recorded + 1).saturating_mul(n) > MAX_RECORDED {
            return Err(Error::InvalidParameter {
                field: "steps",
                reason: "(steps / stride + 1) x robots exceeds 2^27 recorded samples: use a larger stride",
            });
        }
        let info = self.plant.info();
        let per_robot = self.per_robot_reference();
        let names = |s: &[&str]| s.iter().map(|v| v.to_string()).collect::<Vec<_>>();
        let mut traj = Trajectory {
            n_envs: self.n_envs(),
            n_agents: self.k,
            nx: NX,
            nu: NU,
            dt: self.settings.dt * stride as f64,
            t: Vec::with_capacity(recorded + 1),
            x: Vec::with_capacity((recorded + 1) * n * NX),
            u: vec![0.0; recorded * n * NU],
            status: vec![0; recorded * n],
            mode: vec![0; recorded * n],
            err: Vec::with_capacity((recorded + 1) * n * 2),
            reference: Vec::with_capacity((recorded + 1) * if per_robot { n * 2 } else { 2 }),
            per_robot_reference: per_robot,
            state_names: names(&info.state_names),
            state_units: names(&info.state_units),
            input_names: names(&info.input_names),
            input_units: names(&info.input_units),
            contacts: None,
            robot_contacts: None,
            halts: Vec::new(),
        };
        self.begin_contact_window();
        self.record_state(&mut traj);
        // Scratch reused across blocks: last inputs, statuses, modes and new halts of a block.
        let mut u_buf = vec![0.0; n * NU];
        let mut s_buf = vec![0u8; n];
        let mut m_buf = vec![0u8; n];
        let mut halts: Vec<Option<(usize, Error)>> = vec![None; n];
        let mut done = 0;
        while done < steps {
            let block = stride.min(steps - done);
            self.advance(block, &mut u_buf, &mut s_buf, &mut m_buf, &mut halts);
            for (robot, h) in halts.iter_mut().enumerate() {
                if let Some((step, e)) = h.take() {
                    let (env, agent) = (robot / self.k, robot % self.k);
                    traj.halts.push(Halt { env, agent, step, reason: e.to_string() });
                }
            }
            done += block;
            if block == stride {
                let row = done / stride - 1;
                traj.u[row * n * NU..(row + 1) * n * NU].copy_from_slice(&u_buf);
                traj.status[row * n..(row + 1) * n].copy_from_slice(&s_buf);
                traj.mode[row * n..(row + 1) * n].copy_from_slice(&m_buf);
                self.record_state(&mut traj);
            }
        }
        self.finish_contacts(&mut traj);
        Ok(traj)
    }

    /// True when the robots track different references (several agents, or shifted
    /// environments).
    fn per_robot_reference(&self) -> bool {
        self.k > 1 || self.shifts.is_some()
    }

    /// Opens the contact window of a rollout and observes the current states.
    fn begin_contact_window(&mut self) {
        let (k, t, kk, radius) = (self.step, self.time(), self.k, self.robot_radius);
        let field = self.obstacles.clone();
        for (e, env) in self.agents.chunks_mut(kk).enumerate() {
            observe_env(env, e, field.as_deref(), radius, k, t, true);
        }
    }

    /// Moves the rollout's contact statistics and events into the trajectory.
    fn finish_contacts(&mut self, traj: &mut Trajectory) {
        let dt = self.settings.dt;
        let collect = |contacts: &mut Contacts, log: &mut ContactLog| {
            contacts.min_clearance.push(log.min_clearance);
            contacts.collisions.push(log.collisions);
            contacts.time_in_collision.push(log.samples_in_contact as f64 * dt);
            contacts.events.append(&mut log.events);
        };
        if self.obstacles.is_some() {
            let c = traj.contacts.get_or_insert_with(Default::default);
            c.robot_radius = self.robot_radius;
            self.agents.iter_mut().for_each(|a| collect(c, &mut a.contacts));
        }
        if self.k > 1 {
            let c = traj.robot_contacts.get_or_insert_with(Default::default);
            c.robot_radius = self.robot_radius;
            self.agents.iter_mut().for_each(|a| collect(c, &mut a.robots));
        }
    }

    /// Appends the current time, states, tracking errors and reference positions.
    fn record_state(&self, traj: &mut Trajectory) {
        let t = self.time();
        traj.t.push(t);
        let shared = (!traj.per_robot_reference).then(|| self.refs[0].sample(t).pos);
        if let Some(r) = shared {
            traj.reference.extend_from_slice(&[r[0], r[1]]);
        }
        for (robot, agent) in self.agents.iter().enumerate() {
            traj.x.extend_from_slice(agent.x.as_slice());
            let r = shared.unwrap_or_else(|| {
                let (e, a) = (robot / self.k, robot % self.k);
                let r = match self.shifts.as_ref().map(|s| s[e]) {
                    Some(shift) => Shifted { inner: &self.refs[a], shift }.sample(t).pos,
                    None => self.refs[a].sample(t).pos,
                };
                traj.reference.extend_from_slice(&[r[0], r[1]]);
                r
            });
            let p = agent.controller.tracked_point(&agent.x);
            traj.err.extend_from_slice(&[r[0] - p[0], r[1] - p[1]]);
        }
        // The monitors observed exactly these states last: reuse their clearances.
        if self.obstacles.is_some() {
            let c = traj.contacts.get_or_insert_with(Default::default);
            c.clearance.extend(self.agents.iter().map(|a| a.contacts.last_clearance));
        }
        if self.k > 1 {
            let c = traj.robot_contacts.get_or_insert_with(Default::default);
            c.clearance.extend(self.agents.iter().map(|a| a.robots.last_clearance));
        }
    }

    /// Advances every environment `block` steps; writes the inputs, statuses and modes of the
    /// last step, and `(step, error)` for robots halted in the block.
    ///
    /// Each rayon task owns a chunk of whole environments for the whole block (no
    /// synchronisation between steps); inside a chunk the loop runs step-major so each
    /// reference is sampled once per step and chunk. The lane kernel, when there is one, is
    /// chosen here once per call.
    fn advance(
        &mut self,
        block: usize,
        u_buf: &mut [f64],
        s_buf: &mut [u8],
        m_buf: &mut [u8],
        halts: &mut [Option<(usize, Error)>],
    ) {
        let k0 = self.step;
        let kk = self.k;
        let envs_per_chunk = (CHUNK / kk).max(1);
        let chunk = envs_per_chunk * kk;
        let lanes = self.active_kernel().cloned();
        let (plant, refs, settings) = (&self.plant, &self.refs, &self.settings);
        let (shifts, field, radius) = (self.shifts.as_deref(), self.obstacles.as_deref(), self.robot_radius);
        type Chunk<'c, C, const NX: usize> = (
            usize,
            (
                (((&'c mut [Agent<C, NX>], &'c mut [f64]), &'c mut [u8]), &'c mut [u8]),
                &'c mut [Option<(usize, Error)>],
            ),
        );
        let work = |(c, ((((agents, us), ss), ms), hs)): Chunk<'_, C, NX>| {
            let env0 = c * envs_per_chunk;
            if let Some(kernel) = &lanes {
                let out = kernels::ChunkOut { u: us, status: ss, mode: ms, halts: hs };
                let world = kernels::World { obstacles: field, robot_radius: radius };
                kernel.run_chunk::<P, C, R, NX, NU>(kernels::ChunkJob {
                    plant,
                    reference: &refs[0],
                    settings,
                    world,
                    env0,
                    k0,
                    block,
                    envs: agents,
                    out,
                });
                return;
            }
            let mut scratch = Scratch::<NX, NU>::new(kk);
            let mut outs = vec![StepOut::<NU>::halted(None); kk];
            let mut positions = vec![Vector2::zeros(); kk];
            let mut cached: Vec<SampledAt<'_, R>> = Vec::with_capacity(kk);
            for j in 0..block {
                let k = k0 + j;
                let t = settings.t0 + k as f64 * settings.dt;
                cached.clear();
                cached.extend(refs.iter().map(|r| SampledAt::new(r, t)));
                let frame = Frame { plant, settings, t, obstacles: field };
                let last = j + 1 == block;
                for (i, env) in agents.chunks_mut(kk).enumerate() {
                    let e = env0 + i;
                    let shift = shifts.map(|s| s[e]);
                    step_env(&frame, &EnvRefs { cached: &cached, shift }, env, &mut scratch, &mut outs);
                    for (a, out) in outs.iter().enumerate() {
                        let r = i * kk + a;
                        if let Some(err) = out.halt {
                            hs[r] = Some((k, err));
                        }
                        if last {
                            us[r * NU..(r + 1) * NU].copy_from_slice(out.u.as_slice());
                            ss[r] = out.status.code();
                            ms[r] = out.mode;
                        }
                    }
                    observe_env_with(env, e, field, radius, k + 1, t + settings.dt, &mut positions);
                }
            }
        };
        let n = self.agents.len();
        debug_assert!(u_buf.len() == n * NU && s_buf.len() == n && m_buf.len() == n);
        if self.settings.parallel {
            self.agents
                .par_chunks_mut(chunk)
                .zip(u_buf.par_chunks_mut(chunk * NU))
                .zip(s_buf.par_chunks_mut(chunk))
                .zip(m_buf.par_chunks_mut(chunk))
                .zip(halts.par_chunks_mut(chunk))
                .enumerate()
                .for_each(work);
        } else {
            self.agents
                .chunks_mut(chunk)
                .zip(u_buf.chunks_mut(chunk * NU))
                .zip(s_buf.chunks_mut(chunk))
                .zip(m_buf.chunks_mut(chunk))
                .zip(halts.chunks_mut(chunk))
                .enumerate()
                .for_each(work);
        }
        self.step += block;
    }
}

/// The monitors of one environment at `(step, time)`: each agent against the obstacles and
/// (several agents) against the others. `begin` opens a new reporting window first.
fn observe_env<C, const NX: usize>(
    env: &mut [Agent<C, NX>],
    e: usize,
    field: Option<&ObstacleField>,
    radius: f64,
    step: usize,
    time: f64,
    begin: bool,
) {
    if begin {
        for agent in env.iter_mut() {
            agent.contacts.begin_window();
            agent.robots.begin_window();
        }
    }
    if field.is_none() && env.len() < 2 {
        return;
    }
    let mut positions = vec![Vector2::zeros(); env.len()];
    observe_env_with(env, e, field, radius, step, time, &mut positions);
}

/// [`observe_env`] with a positions buffer of the environment's size (no allocation).
pub(crate) fn observe_env_with<C, const NX: usize>(
    env: &mut [Agent<C, NX>],
    e: usize,
    field: Option<&ObstacleField>,
    radius: f64,
    step: usize,
    time: f64,
    positions: &mut [Vector2<f64>],
) {
    if let Some(field) = field {
        for (a, agent) in env.iter_mut().enumerate() {
            let p = Vector2::new(agent.x[0], agent.x[1]);
            agent.contacts.observe(field, (e, a), &p, radius, step, time);
        }
    }
    if env.len() > 1 {
        for (p, agent) in positions.iter_mut().zip(env.iter()) {
            *p = Vector2::new(agent.x[0], agent.x[1]);
        }
        for (a, agent) in env.iter_mut().enumerate() {
            if let Some((c, b)) = nearest_robot(positions, a, radius) {
                agent.robots.record((e, a), c, Some(Collider::Robot(b)), step, time);
            }
        }
    }
}
