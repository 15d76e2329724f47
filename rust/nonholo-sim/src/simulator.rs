//! [`Simulator`]: one environment, stepped by hand or rolled out.

use nonholo::control::Controller;
use nonholo::error::{Error, Result};
use nonholo::math::{all_finite, SVector};
use nonholo::models::Dynamics;
use nonholo::reference::Reference;

use crate::batch::{step_env, Env, SampledAt, SimSettings, StepOut};

/// One environment: plant model, controller, reference, state.
///
/// The plant and the controller's internal model are separate values, so model mismatch is a
/// matter of passing different parameters.
#[derive(Debug, Clone)]
pub struct Simulator<P, C, R, const NX: usize, const NU: usize> {
    plant: P,
    reference: R,
    settings: SimSettings,
    env: Env<C, NX>,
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
    /// Invalid settings, non-finite `x0`, or an integrator the plant does not support.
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
        Ok(Self { plant, reference, settings, env: Env::new(controller, x0), step: 0 })
    }

    /// Current state.
    pub fn state(&self) -> &SVector<f64, NX> {
        &self.env.x
    }

    /// Current time `t0 + k·dt`.
    pub fn time(&self) -> f64 {
        self.settings.t0 + self.step as f64 * self.settings.dt
    }

    /// True once the environment was halted (broken invariant or non-finite state).
    pub fn is_halted(&self) -> bool {
        self.env.halted
    }

    /// The controller (e.g. to read its tracked point).
    pub fn controller(&self) -> &C {
        &self.env.controller
    }

    /// Advances one step and returns the applied input and status.
    pub fn step(&mut self) -> StepOut<NU> {
        let t = self.time();
        let cached = SampledAt::new(&self.reference, t);
        let out = step_env(&self.plant, &cached, &self.settings, t, &mut self.env);
        self.step += 1;
        out
    }
}
