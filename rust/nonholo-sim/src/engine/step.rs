//! The scalar step of one environment — every agent senses, then every agent decides, then the
//! plants advance — the single definition of a step: [`super::Simulator`], [`super::BatchSim`]
//! and the lane kernels' fallback all call [`step_env`], which is what makes batch == single
//! bit for bit.

use nonholo::control::{Command, Context, ControlStatus, Controller};
use nonholo::error::{Error, Result};
use nonholo::integrate::Integrator;
use nonholo::math::{all_finite, wrap_angle, SVector};
use nonholo::models::Dynamics;
use nonholo::obstacles::ObstacleField;
use nonholo::reference::Reference;

use super::agent::{Agent, StepOut};
use super::references::{SampledAt, Shift, Shifted};
use super::settings::{ControlApplication, SimSettings};

/// What every environment of one step shares: the plant, the settings, the time and the world.
pub(crate) struct Frame<'a, P> {
    pub(crate) plant: &'a P,
    pub(crate) settings: &'a SimSettings,
    pub(crate) t: f64,
    /// The obstacles the controllers sense (`None` without obstacles).
    pub(crate) obstacles: Option<&'a ObstacleField>,
}

/// The agents' references of one environment at one step: the memoised samples of each
/// agent's reference, and the environment's shift (`None`: unshifted).
pub(crate) struct EnvRefs<'a, 'r, R> {
    pub(crate) cached: &'a [SampledAt<'r, R>],
    pub(crate) shift: Option<Shift>,
}

impl<R: Reference<f64>> EnvRefs<'_, '_, R> {
    /// Calls `f` with agent `a`'s reference (shifted on the stack when the environment is).
    #[inline]
    fn with<T>(&self, a: usize, f: impl FnOnce(&dyn Reference<f64>) -> T) -> T {
        match self.shift {
            None => f(&self.cached[a]),
            Some(shift) => f(&Shifted { inner: &self.cached[a], shift }),
        }
    }
}

/// Buffers of one environment's step, sized for its `K` agents once (per chunk of a batch).
#[derive(Debug)]
pub(crate) struct Scratch<const NX: usize, const NU: usize> {
    /// The snapshot every agent senses (the states at the start of the step).
    x: Vec<SVector<f64, NX>>,
    /// Stage states of every-stage control.
    stage: Vec<SVector<f64, NX>>,
    /// Stage derivatives `k₁ … k₄` of every-stage control.
    k: [Vec<SVector<f64, NX>>; 4],
    /// Agents still stepping this step.
    live: Vec<bool>,
}

impl<const NX: usize, const NU: usize> Scratch<NX, NU> {
    /// Buffers for `k` agents.
    pub(crate) fn new(k: usize) -> Self {
        let v = || vec![SVector::zeros(); k];
        Self { x: v(), stage: v(), k: [v(), v(), v(), v()], live: vec![false; k] }
    }
}

/// Advances the agents of one environment by one step and writes each agent's [`StepOut`].
///
/// Order: every agent senses the same snapshot (all states at `t`, the obstacles at `t`),
/// then each decides ([`Controller::control`], then the plant's saturation), then every plant
/// advances. An `Err` from a controller, a non-finite next state or a state outside the
/// plant's domain halts that agent (state frozen, zero input) — never a NaN, never a panic.
/// With [`ControlApplication::EveryStage`] and RK4 the agents decide again inside every stage
/// (on the stage states) and the plants advance by the RK4 combination of the four stages.
pub(crate) fn step_env<P, C, R, const NX: usize, const NU: usize>(
    frame: &Frame<'_, P>,
    refs: &EnvRefs<'_, '_, R>,
    agents: &mut [Agent<C, NX>],
    scratch: &mut Scratch<NX, NU>,
    out: &mut [StepOut<NU>],
) where
    P: Dynamics<f64, NX, NU>,
    C: Controller<f64, NX, NU>,
    R: Reference<f64>,
{
    for (a, agent) in agents.iter().enumerate() {
        scratch.x[a] = agent.x;
    }
    // Stage 1 (and the only one when held): decide on the snapshot.
    for (a, agent) in agents.iter_mut().enumerate() {
        scratch.live[a] = !agent.halted;
        if agent.halted {
            out[a] = StepOut::halted(None);
            continue;
        }
        match refs.with(a, |r| decide(frame, frame.t, r, a, &scratch.x, &mut agent.controller)) {
            Ok((u, status, mode)) => out[a] = StepOut { u, status, mode, halt: None },
            Err(e) => halt(agent, &mut scratch.live[a], &mut out[a], e),
        }
    }
    let staged = frame.settings.control == ControlApplication::EveryStage
        && frame.settings.integrator == Integrator::Rk4;
    if staged {
        every_stage(frame, refs, agents, scratch, out);
        return;
    }
    let s = frame.settings;
    for (a, agent) in agents.iter_mut().enumerate() {
        if scratch.live[a] {
            let next = s.integrator.step_unchecked(frame.plant, frame.t, &scratch.x[a], &out[a].u, s.dt);
            finish(frame.plant, agent, next, &mut out[a]);
        }
    }
}

/// One decision of agent `a` at time `t` on `states`: the controller's command clipped by the
/// plant, its status after the clip, and the controller's mode.
#[inline]
fn decide<P, C, const NX: usize, const NU: usize>(
    frame: &Frame<'_, P>,
    t: f64,
    reference: &dyn Reference<f64>,
    a: usize,
    states: &[SVector<f64, NX>],
    controller: &mut C,
) -> Result<(SVector<f64, NU>, ControlStatus, u8)>
where
    P: Dynamics<f64, NX, NU>,
    C: Controller<f64, NX, NU>,
{
    let ctx = Context {
        t,
        x: &states[a],
        reference,
        dt: frame.settings.dt,
        agent: a,
        agents: states,
        obstacles: frame.obstacles,
    };
    let cmd = controller.control(&ctx)?;
    let (u, status) = apply_plant_limits(frame.plant, &cmd);
    Ok((u, status, controller.mode()))
}

/// Halts `agent` for error `e` at this step.
fn halt<C, const NX: usize, const NU: usize>(
    agent: &mut Agent<C, NX>,
    live: &mut bool,
    out: &mut StepOut<NU>,
    e: Error,
) {
    agent.halted = true;
    *live = false;
    *out = StepOut::halted(Some(e));
}

/// Commits `next` as the agent's state, or halts it (keeping the last valid state) when
/// `next` is not finite or leaves the plant's valid domain.
#[inline]
pub(crate) fn finish<P, C, const NX: usize, const NU: usize>(
    plant: &P,
    agent: &mut Agent<C, NX>,
    next: SVector<f64, NX>,
    out: &mut StepOut<NU>,
) where
    P: Dynamics<f64, NX, NU>,
{
    let failure = if !all_finite(&next) {
        Some(Error::NonFinite { field: "next state" })
    } else {
        plant.check_state(&next).err()
    };
    match failure {
        None => agent.x = next,
        Some(e) => {
            agent.halted = true;
            out.status = ControlStatus::Halted;
            out.halt = Some(e);
        }
    }
}

/// Stages 2–4 of every-stage control and the RK4 combination (stage 1 decided the outputs):
/// `k₁ = f(t, x, κ(t, x))`, `k₂ = f(t + h/2, x + h/2 k₁, κ(·))`, `k₃` likewise from `k₂`,
/// `k₄ = f(t + h, x + h k₃, κ(·))`, `x⁺ = x + (k₁ + 2(k₂ + k₃) + k₄) h/6` (the form of
/// [`nonholo::integrate::rk4`]), angles wrapped. Halted agents stay frozen (`k = 0`) and the
/// others sense them there.
fn every_stage<P, C, R, const NX: usize, const NU: usize>(
    frame: &Frame<'_, P>,
    refs: &EnvRefs<'_, '_, R>,
    agents: &mut [Agent<C, NX>],
    scratch: &mut Scratch<NX, NU>,
    out: &mut [StepOut<NU>],
) where
    P: Dynamics<f64, NX, NU>,
    C: Controller<f64, NX, NU>,
    R: Reference<f64>,
{
    let (t, dt) = (frame.t, frame.settings.dt);
    let half = dt * 0.5;
    let Scratch { x, stage, k, live } = scratch;
    for a in 0..agents.len() {
        k[0][a] = if live[a] { frame.plant.derivative(t, &x[a], &out[a].u) } else { SVector::zeros() };
    }
    for (s, (ts, h)) in [(t + half, half), (t + half, half), (t + dt, dt)].into_iter().enumerate() {
        for a in 0..agents.len() {
            stage[a] = if live[a] { x[a] + k[s][a] * h } else { x[a] };
        }
        for (a, agent) in agents.iter_mut().enumerate() {
            if !live[a] {
                k[s + 1][a] = SVector::zeros();
                continue;
            }
            match refs.with(a, |r| decide(frame, ts, r, a, stage, &mut agent.controller)) {
                Ok((u, _, _)) => k[s + 1][a] = frame.plant.derivative(ts, &stage[a], &u),
                Err(e) => {
                    halt(agent, &mut live[a], &mut out[a], e);
                    k[s + 1][a] = SVector::zeros();
                }
            }
        }
    }
    for (a, agent) in agents.iter_mut().enumerate() {
        if !live[a] {
            continue;
        }
        let mut next = x[a] + (k[0][a] + (k[1][a] + k[2][a]) * 2.0 + k[3][a]) * (dt / 6.0);
        for &i in frame.plant.info().angle_states {
            next[i] = wrap_angle(next[i]);
        }
        finish(frame.plant, agent, next, &mut out[a]);
    }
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
