//! The step-by-step loop of a [`BatchSim`] (a Gymnasium-style interface): [`BatchSim::reset`]
//! to the start states (optionally perturbed, seeded), [`BatchSim::set_states`], and
//! [`BatchSim::step_inputs`], which advances every environment one step with inputs given from
//! outside (a Python policy, an RL agent) in place of the controllers.
//!
//! A step with given inputs is the closed-loop step with the decision replaced: the plant's
//! saturation, the same integrator call, the same halting rule and the same monitors
//! ([`super::super::step`]), so feeding the inputs a controller would have chosen reproduces
//! [`BatchSim::rollout`] bit for bit.

use nonholo::control::{ControlStatus, Controller};
use nonholo::error::{Error, Result, MAX_MAGNITUDE};
use nonholo::math::{all_finite, wrap_angle, SVector, SplitMix64, Vector2};
use nonholo::models::Dynamics;
use nonholo::reference::Reference;

use super::{observe_env, observe_env_with, BatchSim};
use crate::engine::agent::StepOut;
use crate::engine::monitor::ContactLog;
use crate::engine::step::{apply_plant_limits, finish};

/// What one robot reports after [`BatchSim::step_inputs`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputStep<const NU: usize> {
    /// The step's result: the input applied after the plant's saturation (zero when halted),
    /// the status (`ok`, `saturated` or `halted`), and the error that halted the robot at this
    /// step, if it did.
    pub out: StepOut<NU>,
    /// The robot disc's clearance to the nearest obstacle after the step \[m\] (`+∞` without
    /// obstacles).
    pub clearance: f64,
    /// Its clearance to the nearest other agent of its environment \[m\] (`+∞` with one agent).
    pub robot_clearance: f64,
}

impl<P, C, R, const NX: usize, const NU: usize> BatchSim<P, C, R, NX, NU>
where
    P: Dynamics<f64, NX, NU> + Sync,
    C: Controller<f64, NX, NU> + Send,
    R: Reference<f64> + Sync,
{
    /// The start states the batch was built with (`N · K`, robot-major).
    pub fn start_states(&self) -> &[SVector<f64, NX>] {
        &self.initial
    }

    /// Back to time `t0`: every robot at its start state — plus, with `noise`, a normal
    /// perturbation of standard deviation `noise[i]` on state component `i`, drawn from
    /// [`SplitMix64::stream`]`(seed, robot)` (angle components wrapped) — with fresh controller
    /// memory, no halt and fresh monitors (the clearances observed at the new states).
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::InvalidParameter`] (field `noise`) for a non-finite or
    /// negative deviation, or a perturbed state outside the plant's domain; nothing changes.
    pub fn reset(&mut self, seed: u64, noise: Option<&SVector<f64, NX>>) -> Result<()> {
        let mut states = self.initial.clone();
        if let Some(sigma) = noise {
            if !all_finite(sigma) {
                return Err(Error::NonFinite { field: "noise" });
            }
            if sigma.iter().any(|s| *s < 0.0) {
                return Err(Error::InvalidParameter { field: "noise", reason: "deviations must be >= 0" });
            }
            let angles = self.plant.info().angle_states;
            for (robot, x) in states.iter_mut().enumerate() {
                let mut g = SplitMix64::stream(seed, robot as u64);
                for i in 0..NX {
                    if sigma[i] > 0.0 {
                        x[i] += sigma[i] * g.normal();
                    }
                }
                for &i in angles {
                    x[i] = wrap_angle(x[i]);
                }
                if !all_finite(x) {
                    return Err(Error::NonFinite { field: "noise" });
                }
                self.plant.check_state(x).map_err(|_| Error::InvalidParameter {
                    field: "noise",
                    reason: "a perturbed start state leaves the plant's domain",
                })?;
            }
        }
        for (agent, x) in self.agents.iter_mut().zip(states) {
            agent.controller.reset();
            agent.x = x;
            agent.halted = false;
            agent.contacts = ContactLog::default();
            agent.robots = ContactLog::default();
        }
        self.step = 0;
        self.observe_all();
        Ok(())
    }

    /// Sets every robot's state (`N · K`, robot-major) and clears its halt; time, controller
    /// memory and the monitors' statistics are kept (the clearances are observed again).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (field `states`) for the wrong count or a state outside the
    /// plant's domain, [`Error::NonFinite`] for NaN or infinity; nothing changes.
    pub fn set_states(&mut self, states: &[SVector<f64, NX>]) -> Result<()> {
        self.check_states(states)?;
        for (agent, x) in self.agents.iter_mut().zip(states) {
            agent.x = *x;
            agent.halted = false;
        }
        self.observe_all();
        Ok(())
    }

    /// The checks of [`BatchSim::set_states`], without setting anything.
    ///
    /// # Errors
    /// As [`BatchSim::set_states`].
    pub fn check_states(&self, states: &[SVector<f64, NX>]) -> Result<()> {
        if states.len() != self.agents.len() {
            return Err(Error::InvalidParameter {
                field: "states",
                reason: "need one state per robot (N x K)",
            });
        }
        for x in states {
            if !all_finite(x) {
                return Err(Error::NonFinite { field: "states" });
            }
            self.plant.check_state(x).map_err(|_| Error::InvalidParameter {
                field: "states",
                reason: "a state is outside the plant's domain",
            })?;
        }
        Ok(())
    }

    /// Advances every environment one step holding `inputs[r]` on robot `r` (`N · K`,
    /// robot-major) over the step instead of its controller's command: the plant's saturation
    /// (status `saturated` when it clips), the integrator, the halting rule (a non-finite or
    /// out-of-domain next state halts the robot, which keeps its last state) and the monitors,
    /// exactly as in [`BatchSim::rollout`]. Halted robots stay where they are. The controllers
    /// are not called (their memory is untouched).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (field `actions`) for the wrong count or a value beyond
    /// [`MAX_MAGNITUDE`], [`Error::NonFinite`] for NaN or infinity; nothing changes.
    pub fn step_inputs(&mut self, inputs: &[SVector<f64, NU>]) -> Result<Vec<InputStep<NU>>> {
        if inputs.len() != self.agents.len() {
            return Err(Error::InvalidParameter {
                field: "actions",
                reason: "need one input per robot (N x K)",
            });
        }
        if inputs.iter().any(|u| !all_finite(u)) {
            return Err(Error::NonFinite { field: "actions" });
        }
        // Actions are speeds, rates or torques: within the world bound a step stays finite.
        if inputs.iter().any(|u| u.iter().any(|v| v.abs() > MAX_MAGNITUDE)) {
            return Err(Error::InvalidParameter {
                field: "actions",
                reason: "magnitude above 1e9 (the world bound)",
            });
        }
        self.check_end_time(1)?;
        let (k, t) = (self.step, self.time());
        let (plant, settings, kk) = (&self.plant, &self.settings, self.k);
        let (field, radius) = (self.obstacles.as_deref(), self.robot_radius);
        let mut outs = Vec::with_capacity(inputs.len());
        let mut positions = vec![Vector2::zeros(); kk];
        for (e, (env, us)) in self.agents.chunks_mut(kk).zip(inputs.chunks(kk)).enumerate() {
            for (agent, u) in env.iter_mut().zip(us) {
                if agent.halted {
                    outs.push(StepOut::halted(None));
                    continue;
                }
                let (u, status) = apply_plant_limits(
                    plant,
                    &nonholo::control::Command { u: *u, status: ControlStatus::Ok },
                );
                let mut out = StepOut { u, status, mode: 0, halt: None };
                let next = settings.integrator.step_unchecked(plant, t, &agent.x, &u, settings.dt);
                finish(plant, agent, next, &mut out);
                outs.push(out);
            }
            observe_env_with(env, e, field, radius, k + 1, t + settings.dt, &mut positions);
        }
        self.step += 1;
        Ok(outs
            .into_iter()
            .zip(&self.agents)
            .map(|(out, a)| InputStep {
                out,
                clearance: if field.is_some() { a.contacts.last_clearance } else { f64::INFINITY },
                robot_clearance: if kk > 1 { a.robots.last_clearance } else { f64::INFINITY },
            })
            .collect())
    }

    /// True when robot `robot` touches an obstacle or another agent at its current state.
    pub fn in_contact(&self, robot: usize) -> bool {
        let a = &self.agents[robot];
        (self.obstacles.is_some() && a.contacts.last_clearance <= 0.0)
            || (self.k > 1 && a.robots.last_clearance <= 0.0)
    }

    /// The clearances of robot `robot` at its last observed state: to the nearest obstacle and
    /// to the nearest other agent \[m\] (`+∞` where there is none).
    pub fn clearances(&self, robot: usize) -> (f64, f64) {
        let a = &self.agents[robot];
        (
            if self.obstacles.is_some() { a.contacts.last_clearance } else { f64::INFINITY },
            if self.k > 1 { a.robots.last_clearance } else { f64::INFINITY },
        )
    }

    /// The monitors observe every environment's current states (a window is not opened).
    fn observe_all(&mut self) {
        let (k, t, kk, radius) = (self.step, self.time(), self.k, self.robot_radius);
        let field = self.obstacles.clone();
        for (e, env) in self.agents.chunks_mut(kk).enumerate() {
            observe_env(env, e, field.as_deref(), radius, k, t, false);
        }
    }
}
