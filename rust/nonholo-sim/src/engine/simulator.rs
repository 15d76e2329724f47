//! [`Simulator`]: one robot, stepped by hand.

use std::sync::Arc;

use nonholo::control::Controller;
use nonholo::error::{Error, Result};
use nonholo::math::{all_finite, SVector};
use nonholo::models::Dynamics;
use nonholo::obstacles::ObstacleField;
use nonholo::reference::Reference;

use super::agent::{Agent, StepOut};
use super::references::SampledAt;
use super::settings::{ControlApplication, SimSettings};
use super::step::{step_env, EnvRefs, Frame, Scratch};

/// One robot: plant model, controller, reference, state, and the obstacles its controller
/// senses. The same step as every environment of a [`super::BatchSim`].
///
/// The plant and the controller's internal model are separate values, so model mismatch is a
/// matter of passing different parameters.
#[derive(Debug)]
pub struct Simulator<P, C, R, const NX: usize, const NU: usize> {
    plant: P,
    reference: R,
    settings: SimSettings,
    agent: Agent<C, NX>,
    obstacles: Option<Arc<ObstacleField>>,
    scratch: Scratch<NX, NU>,
    step: usize,
}

impl<P, C, R, const NX: usize, const NU: usize> Simulator<P, C, R, NX, NU>
where
    P: Dynamics<f64, NX, NU>,
    C: Controller<f64, NX, NU>,
    R: Reference<f64>,
{
    /// A simulator starting at `x0`.
    ///
    /// # Errors
    /// Invalid settings, non-finite `x0`, an integrator the plant does not support, or
    /// every-stage control with a controller that keeps memory.
    pub fn new(
        plant: P,
        controller: C,
        reference: R,
        x0: SVector<f64, NX>,
        settings: SimSettings,
    ) -> Result<Self> {
        settings.validate()?;
        settings.integrator.check_model(&plant)?;
        if !all_finite(&x0) {
            return Err(Error::NonFinite { field: "x0" });
        }
        if settings.control == ControlApplication::EveryStage && !controller.is_memoryless() {
            return Err(Error::Unsupported {
                what: "control = \"every_stage\" with a controller that keeps memory",
            });
        }
        Ok(Self {
            plant,
            reference,
            settings,
            agent: Agent::new(controller, x0),
            obstacles: None,
            scratch: Scratch::new(1),
            step: 0,
        })
    }

    /// The controller senses `field` (an empty field: nothing).
    pub fn with_obstacles(mut self, field: Arc<ObstacleField>) -> Self {
        self.obstacles = (!field.is_empty()).then_some(field);
        self
    }

    /// Current state.
    pub fn state(&self) -> &SVector<f64, NX> {
        &self.agent.x
    }

    /// Current time `t0 + k·dt`.
    pub fn time(&self) -> f64 {
        self.settings.t0 + self.step as f64 * self.settings.dt
    }

    /// True once the robot was halted (broken invariant or non-finite state).
    pub fn is_halted(&self) -> bool {
        self.agent.halted
    }

    /// The controller (e.g. to read its tracked point).
    pub fn controller(&self) -> &C {
        &self.agent.controller
    }

    /// Advances one step and returns the applied input and status.
    pub fn step(&mut self) -> StepOut<NU> {
        let t = self.time();
        let cached = [SampledAt::new(&self.reference, t)];
        let frame =
            Frame { plant: &self.plant, settings: &self.settings, t, obstacles: self.obstacles.as_deref() };
        let mut out = [StepOut::halted(None)];
        let refs = EnvRefs { cached: &cached, shift: None };
        step_env(&frame, &refs, core::slice::from_mut(&mut self.agent), &mut self.scratch, &mut out);
        self.step += 1;
        out[0]
    }
}
