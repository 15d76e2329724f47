//! [`BatchSim`]: `N` independent environments stepped together, serially or with rayon.
//!
//! Determinism: every environment runs the same scalar code as [`crate::Simulator`], so a batch
//! equals a loop of single simulations bit for bit, and the parallel schedule equals the serial
//! one bit for bit (environments never interact; the split only changes who computes them).
//! Supported plant/controller/integrator combinations run a lane kernel instead (module
//! `kernels`): several environments per SIMD register, through the same generic maths, so the
//! bits are still those of the scalar step.

use std::any::Any;
use std::cell::Cell;

use nonholo::control::{Command, Context, ControlStatus, Controller};
use nonholo::error::{Error, Result};
use nonholo::integrate::Integrator;
use nonholo::math::{all_finite, SVector};
use nonholo::models::Dynamics;
use nonholo::reference::{RefSample, Reference};
use rayon::prelude::*;

// The lane kernels live in `src/kernels/`; they are declared here, the only module that runs
// them, so the crate root stays as it is.
#[path = "kernels/mod.rs"]
pub(crate) mod kernels;
use kernels::LaneKernel;

use std::sync::Arc;

use nonholo::math::Vector2;
use nonholo::obstacles::ObstacleField;

use crate::collision::ContactLog;
use crate::trajectory::{Halt, Trajectory};

/// Environments per rayon task: large enough to amortise scheduling, small enough to balance
/// (and to keep a lane kernel's structure-of-arrays copy of the chunk in L1).
pub(crate) const CHUNK: usize = 256;

/// Time step, integrator and start time shared by every environment of a simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSettings {
    /// Step `dt` [s] (> 0); the control period and the integration step.
    pub dt: f64,
    /// Integration method of the plant.
    pub integrator: Integrator,
    /// Start time [s].
    pub t0: f64,
    /// Run environments in parallel (rayon). Results are identical either way.
    pub parallel: bool,
}

impl Default for SimSettings {
    /// `dt = 0.01 s`, RK4, `t0 = 0`, parallel.
    fn default() -> Self {
        Self { dt: 0.01, integrator: Integrator::Rk4, t0: 0.0, parallel: true }
    }
}

impl SimSettings {
    /// Checks `dt > 0` and finite, `t0` finite.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming `dt` or `t0`.
    pub fn validate(&self) -> Result<()> {
        nonholo::error::check_positive("dt", self.dt)?;
        nonholo::error::check_finite("t0", self.t0)?;
        Ok(())
    }
}

/// One environment: controller, state, and whether it was halted.
#[derive(Debug, Clone)]
pub(crate) struct Env<C, const NX: usize> {
    pub(crate) controller: C,
    pub(crate) x: SVector<f64, NX>,
    pub(crate) halted: bool,
    /// Collision bookkeeping (used only when the batch has obstacles).
    pub(crate) contacts: ContactLog,
}

impl<C, const NX: usize> Env<C, NX> {
    /// A fresh environment at `x`.
    pub(crate) fn new(controller: C, x: SVector<f64, NX>) -> Self {
        Self { controller, x, halted: false, contacts: ContactLog::default() }
    }
}

/// The result of advancing one environment by one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOut<const NU: usize> {
    /// The input applied over the step (after the plant's saturation).
    pub u: SVector<f64, NU>,
    /// How the input was obtained.
    pub status: ControlStatus,
    /// The controller's branch code ([`Controller::mode`]) for this step (0 when halted).
    pub mode: u8,
    /// Set on the step at which the environment was halted.
    pub halt: Option<Error>,
}

/// `N` environments sharing a plant model, a reference and settings; each has its own
/// controller (with its own memory) and state.
#[derive(Debug, Clone)]
pub struct BatchSim<P, C, R, const NX: usize, const NU: usize> {
    plant: P,
    reference: R,
    settings: SimSettings,
    envs: Vec<Env<C, NX>>,
    step: usize,
    /// The lane kernel for this plant, controller and integrator, when there is one (chosen
    /// once, at construction: none of them can change afterwards).
    lanes: Option<LaneKernel>,
    /// Obstacles checked every step, and the robot disc radius (see [`BatchSim::with_obstacles`]).
    obstacles: Option<(Arc<ObstacleField>, f64)>,
}

impl<P, C, R, const NX: usize, const NU: usize> BatchSim<P, C, R, NX, NU>
where
    P: Dynamics<f64, NX, NU> + Sync + 'static,
    C: Controller<f64, NX, NU> + Clone + Send + 'static,
    R: Reference<f64> + Sync,
{
    /// A batch with one environment per initial state, each with a clone of `controller`.
    ///
    /// # Errors
    /// Invalid settings, a non-finite initial state (`x0`), or an integrator the plant
    /// does not support. Nothing is built on error.
    pub fn new(
        plant: P,
        controller: C,
        reference: R,
        x0: &[SVector<f64, NX>],
        settings: SimSettings,
    ) -> Result<Self> {
        settings.validate()?;
        settings.integrator.check_model(&plant)?;
        if x0.iter().any(|x| !all_finite(x)) {
            return Err(Error::NonFinite { field: "x0" });
        }
        let lanes =
            LaneKernel::detect::<NX, NU>(&plant as &dyn Any, &controller as &dyn Any, settings.integrator);
        let envs = x0.iter().map(|&x| Env::new(controller.clone(), x)).collect();
        Ok(Self { plant, reference, settings, envs, step: 0, lanes, obstacles: None })
    }

    /// Checks every robot — a disc of `robot_radius` at the first two state components — against
    /// `field` at every step: clearance, contact onsets and time in contact go into
    /// [`Trajectory::contacts`]. An empty field changes nothing. Obstacle checks run on the
    /// scalar step (no lane kernel); the dynamics are unchanged either way.
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::InvalidParameter`] for a bad `robot_radius`.
    pub fn with_obstacles(mut self, field: Arc<ObstacleField>, robot_radius: f64) -> Result<Self> {
        nonholo::error::check_finite("robot_radius", robot_radius)?;
        if robot_radius < 0.0 {
            return Err(Error::InvalidParameter { field: "robot_radius", reason: "must be >= 0" });
        }
        self.obstacles = if field.is_empty() { None } else { Some((field, robot_radius)) };
        Ok(self)
    }

    /// True when [`BatchSim::rollout`] runs a lane kernel (several environments per SIMD
    /// register: planar plants under feedback linearisation with RK4 or Euler, the spherical
    /// robot's Model O torque plant under its torque cascade with RK4) rather than one
    /// environment at a time (also the case with obstacles, which are checked on the scalar
    /// step); the results are the same bits either way.
    pub fn uses_lanes(&self) -> bool {
        self.lanes.is_some() && self.obstacles.is_none()
    }

    /// Number of environments.
    pub fn n_envs(&self) -> usize {
        self.envs.len()
    }

    /// The current simulation time.
    pub fn time(&self) -> f64 {
        self.time_at(self.step)
    }

    /// The settings.
    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// The current state of environment `i`.
    pub fn state(&self, i: usize) -> &SVector<f64, NX> {
        &self.envs[i].x
    }

    /// Time of step `k`, `t0 + k·dt` (no accumulated rounding).
    fn time_at(&self, k: usize) -> f64 {
        self.settings.t0 + k as f64 * self.settings.dt
    }

    /// Advances every environment `steps` steps, recording every `stride`-th state
    /// (`stride ≥ 1`; the final state is always recorded when `steps` is a multiple of it).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `stride == 0`. Failures of single environments are not
    /// errors: they are halted and listed in [`Trajectory::halts`].
    pub fn rollout(&mut self, steps: usize, stride: usize) -> Result<Trajectory> {
        if stride == 0 {
            return Err(Error::InvalidParameter { field: "stride", reason: "must be >= 1" });
        }
        let n = self.envs.len();
        let recorded = steps / stride;
        let info = self.plant.info();
        let mut traj = Trajectory {
            n_envs: n,
            nx: NX,
            nu: NU,
            dt: self.settings.dt * stride as f64,
            t: Vec::with_capacity(recorded + 1),
            x: Vec::with_capacity((recorded + 1) * n * NX),
            u: vec![0.0; recorded * n * NU],
            status: vec![0; recorded * n],
            mode: vec![0; recorded * n],
            err: Vec::with_capacity((recorded + 1) * n * 2),
            reference: Vec::with_capacity((recorded + 1) * 2),
            state_names: info.state_names.iter().map(|s| s.to_string()).collect(),
            input_names: info.input_names.iter().map(|s| s.to_string()).collect(),
            contacts: None,
            halts: Vec::new(),
        };
        self.begin_contact_window();
        self.record_state(&mut traj);
        // Scratch reused across blocks: last inputs, statuses and new halts of a block.
        let mut u_buf = vec![0.0; n * NU];
        let mut s_buf = vec![0u8; n];
        // Lane kernels never write modes: they run laws whose mode is 0 (feedback linearisation;
        // the spherical cascade without obstacles).
        let mut m_buf = vec![0u8; n];
        let mut halts: Vec<Option<(usize, Error)>> = vec![None; n];
        let mut done = 0;
        while done < steps {
            let block = stride.min(steps - done);
            self.advance(block, &mut u_buf, &mut s_buf, &mut m_buf, &mut halts);
            for (env, h) in halts.iter_mut().enumerate() {
                if let Some((step, e)) = h.take() {
                    traj.halts.push(Halt { env, step, reason: e.to_string() });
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

    /// Opens the contact window of a rollout and observes the current states.
    fn begin_contact_window(&mut self) {
        let Some((field, radius)) = &self.obstacles else { return };
        let (k, t) = (self.step, self.time());
        for (i, env) in self.envs.iter_mut().enumerate() {
            env.contacts.begin_window();
            env.contacts.observe(field, i, &Vector2::new(env.x[0], env.x[1]), *radius, k, t);
        }
    }

    /// Moves the rollout's contact statistics and events into the trajectory.
    fn finish_contacts(&mut self, traj: &mut Trajectory) {
        let Some((_, radius)) = &self.obstacles else { return };
        let contacts = traj.contacts.get_or_insert_with(Default::default);
        contacts.robot_radius = *radius;
        for env in &mut self.envs {
            let log = &mut env.contacts;
            contacts.min_clearance.push(log.min_clearance);
            contacts.collisions.push(log.collisions);
            contacts.time_in_collision.push(log.samples_in_contact as f64 * self.settings.dt);
            contacts.events.append(&mut log.events);
        }
    }

    /// Appends the current time, states, tracking errors and reference position.
    fn record_state(&self, traj: &mut Trajectory) {
        let t = self.time();
        let r = self.reference.sample(t).pos;
        traj.t.push(t);
        traj.reference.extend_from_slice(&[r[0], r[1]]);
        for env in &self.envs {
            traj.x.extend_from_slice(env.x.as_slice());
            let p = env.controller.tracked_point(&env.x);
            traj.err.extend_from_slice(&[r[0] - p[0], r[1] - p[1]]);
        }
        if self.obstacles.is_some() {
            // The monitor observed exactly this state last: reuse its clearance.
            let contacts = traj.contacts.get_or_insert_with(Default::default);
            contacts.clearance.extend(self.envs.iter().map(|env| env.contacts.last_clearance));
        }
    }

    /// Advances every environment `block` steps; writes the inputs and statuses of the last
    /// step, and `(step, error)` for environments halted in the block.
    ///
    /// Each rayon task owns a chunk of environments for the whole block (no synchronisation
    /// between steps); inside a chunk the loop runs step-major so the reference is sampled once
    /// per step and chunk. The lane kernel, when there is one, is chosen here once per call.
    fn advance(
        &mut self,
        block: usize,
        u_buf: &mut [f64],
        s_buf: &mut [u8],
        m_buf: &mut [u8],
        halts: &mut [Option<(usize, Error)>],
    ) {
        let k0 = self.step;
        let (plant, reference, settings) = (&self.plant, &self.reference, &self.settings);
        // Obstacle checks need every step of every environment: they run on the scalar path.
        let obstacles = self.obstacles.as_ref().map(|(f, r)| (&**f, *r));
        let lanes = if obstacles.is_some() { None } else { self.lanes.as_ref() };
        type Chunk<'c, C, const NX: usize> = (
            usize,
            (
                (((&'c mut [Env<C, NX>], &'c mut [f64]), &'c mut [u8]), &'c mut [u8]),
                &'c mut [Option<(usize, Error)>],
            ),
        );
        let work = |(chunk, ((((envs, us), ss), ms), hs)): Chunk<'_, C, NX>| {
            if let Some(kernel) = lanes {
                let out = kernels::ChunkOut { u: us, status: ss, halts: hs };
                kernel.run_chunk::<P, C, R, NX, NU>(kernels::ChunkJob {
                    plant,
                    reference,
                    settings,
                    k0,
                    block,
                    envs,
                    out,
                });
                return;
            }
            for j in 0..block {
                let k = k0 + j;
                let t = settings.t0 + k as f64 * settings.dt;
                let cached = SampledAt::new(reference, t);
                let last = j + 1 == block;
                for (i, env) in envs.iter_mut().enumerate() {
                    let out = step_env(plant, &cached, settings, t, env);
                    if let Some(e) = out.halt {
                        hs[i] = Some((k, e));
                    }
                    if let Some((field, radius)) = obstacles {
                        let p = Vector2::new(env.x[0], env.x[1]);
                        env.contacts.observe(field, chunk * CHUNK + i, &p, radius, k + 1, t + settings.dt);
                    }
                    if last {
                        us[i * NU..(i + 1) * NU].copy_from_slice(out.u.as_slice());
                        ss[i] = out.status.code();
                        ms[i] = out.mode;
                    }
                }
            }
        };
        if self.settings.parallel {
            self.envs
                .par_chunks_mut(CHUNK)
                .zip(u_buf.par_chunks_mut(CHUNK * NU))
                .zip(s_buf.par_chunks_mut(CHUNK))
                .zip(m_buf.par_chunks_mut(CHUNK))
                .zip(halts.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(work);
        } else {
            self.envs
                .chunks_mut(CHUNK)
                .zip(u_buf.chunks_mut(CHUNK * NU))
                .zip(s_buf.chunks_mut(CHUNK))
                .zip(m_buf.chunks_mut(CHUNK))
                .zip(halts.chunks_mut(CHUNK))
                .enumerate()
                .for_each(work);
        }
        self.step += block;
    }
}

/// One memoised `(time bits, sample)` of [`SampledAt`], empty until asked for.
type Memo = Cell<Option<(u64, RefSample<f64>)>>;

/// How many times besides the step time [`SampledAt`] remembers: the torque cascade's central
/// difference asks for `r(t ± ε)` (two), the lean-aware chord for four more.
const EXTRA_TIMES: usize = 6;

/// A reference with its samples memoised for one step: every environment of a step asks for
/// `r(t)`, and controllers that differentiate numerically also for a few other times that are
/// the same for every environment (`t ± ε`), so the batch samples each of them once per step
/// and chunk instead of once per environment. The sample at the step time `t` is taken at
/// construction; up to [`EXTRA_TIMES`] other times (keyed by their bits) are remembered as they
/// are first asked for, later ones are delegated. A memoised value is the number the reference
/// returned for exactly that time, so results are unchanged. Single-threaded (one per chunk
/// and step): the memo is a set of [`Cell`]s.
pub(crate) struct SampledAt<'a, R> {
    inner: &'a R,
    t: f64,
    sample: RefSample<f64>,
    /// `(time bits, sample)` of the other times asked for, in order of first request.
    extra: [Memo; EXTRA_TIMES],
}

impl<'a, R: Reference<f64>> SampledAt<'a, R> {
    pub(crate) fn new(inner: &'a R, t: f64) -> Self {
        Self { inner, t, sample: inner.sample(t), extra: Default::default() }
    }

    /// The cached sample `r(t)`.
    pub(crate) fn cached(&self) -> &RefSample<f64> {
        &self.sample
    }
}

impl<R: Reference<f64>> Reference<f64> for SampledAt<'_, R> {
    #[inline]
    fn sample(&self, t: f64) -> RefSample<f64> {
        let bits = t.to_bits();
        if bits == self.t.to_bits() {
            return self.sample;
        }
        for slot in &self.extra {
            match slot.get() {
                Some((b, s)) if b == bits => return s,
                Some(_) => {}
                None => {
                    let s = self.inner.sample(t);
                    slot.set(Some((bits, s)));
                    return s;
                }
            }
        }
        self.inner.sample(t)
    }
}

/// Advances one environment by one step: control, plant saturation, integration, checks.
///
/// This is the single definition of a step: [`crate::Simulator`] and [`BatchSim`] both call it,
/// which is what makes batch == single bit for bit.
#[inline]
pub(crate) fn step_env<P, C, R, const NX: usize, const NU: usize>(
    plant: &P,
    reference: &R,
    settings: &SimSettings,
    t: f64,
    env: &mut Env<C, NX>,
) -> StepOut<NU>
where
    P: Dynamics<f64, NX, NU>,
    C: Controller<f64, NX, NU>,
    R: Reference<f64>,
{
    let halted = StepOut { u: SVector::zeros(), status: ControlStatus::Halted, mode: 0, halt: None };
    if env.halted {
        return halted;
    }
    let ctx = Context { t, x: &env.x, reference, dt: settings.dt };
    let cmd = match env.controller.control(&ctx) {
        Ok(c) => c,
        Err(e) => {
            env.halted = true;
            return StepOut { halt: Some(e), ..halted };
        }
    };
    let (u, status) = apply_plant_limits(plant, &cmd);
    let mode = env.controller.mode();
    let next = settings.integrator.step_unchecked(plant, t, &env.x, &u, settings.dt);
    if !all_finite(&next) {
        env.halted = true;
        return StepOut {
            u,
            status: ControlStatus::Halted,
            mode,
            halt: Some(Error::NonFinite { field: "next state" }),
        };
    }
    if let Err(e) = plant.check_state(&next) {
        // The state left the plant's valid domain: freeze the last valid state.
        env.halted = true;
        return StepOut { u, status: ControlStatus::Halted, mode, halt: Some(e) };
    }
    env.x = next;
    StepOut { u, status, mode, halt: None }
}

/// The plant's own saturation of a command: the clipped input, and its status
/// ([`plant_status`]).
#[inline]
pub(crate) fn apply_plant_limits<P, const NX: usize, const NU: usize>(
    plant: &P,
    cmd: &Command<f64, NU>,
) -> (SVector<f64, NU>, ControlStatus)
where
    P: Dynamics<f64, NX, NU>,
{
    let (u, clipped) = plant.saturate(&cmd.u);
    (u, plant_status(cmd.status, clipped))
}

/// The status after the plant's saturation: a clip turns [`ControlStatus::Ok`] into
/// [`ControlStatus::Saturated`]; other outcomes are kept.
#[inline]
pub(crate) fn plant_status(status: ControlStatus, clipped: bool) -> ControlStatus {
    if clipped && status == ControlStatus::Ok {
        ControlStatus::Saturated
    } else {
        status
    }
}
