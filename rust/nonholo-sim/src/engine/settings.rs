//! [`SimSettings`]: the step, the integrator, the start time, how the control is applied over
//! a step, and the schedule.

use nonholo::error::{check_finite, check_positive, Error, Result};
use nonholo::integrate::Integrator;
use serde::{Deserialize, Serialize};

/// How the control is applied over one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlApplication {
    /// `"held"` (default): the controller is evaluated once at the start of the step and its
    /// input is held over the step (zero-order hold; the control period is the step).
    #[default]
    Held,
    /// `"every_stage"`: the controller is evaluated inside every Runge–Kutta stage
    /// (continuous-time control, spec `spherical.md` §7); the recorded input, status and mode
    /// are those of the first stage (the start of the step). Needs a memoryless controller
    /// ([`nonholo::control::Controller::is_memoryless`]) and RK4 or Euler (with Euler it is
    /// the held input).
    EveryStage,
}

impl ControlApplication {
    /// `"held"` or `"every_stage"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Held => "held",
            Self::EveryStage => "every_stage",
        }
    }
}

/// Time step, integrator, start time, control application and schedule shared by every
/// environment of a simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSettings {
    /// Step `dt` \[s\] (> 0); the integration step, and the control period when the control is
    /// held.
    pub dt: f64,
    /// Integration method of the plant.
    pub integrator: Integrator,
    /// Start time \[s\].
    pub t0: f64,
    /// Run environments in parallel (rayon). Results are identical either way.
    pub parallel: bool,
    /// How the control is applied over a step (default: held).
    pub control: ControlApplication,
}

impl Default for SimSettings {
    /// `dt = 0.01 s`, RK4, `t0 = 0`, parallel, held control.
    fn default() -> Self {
        Self {
            dt: 0.01,
            integrator: Integrator::Rk4,
            t0: 0.0,
            parallel: true,
            control: ControlApplication::Held,
        }
    }
}

impl SimSettings {
    /// Checks `dt > 0` and finite, `t0` finite, and that every-stage control has stages
    /// (not the exact integrator, which has none).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming `dt`, `t0` or `control`.
    pub fn validate(&self) -> Result<()> {
        check_positive("dt", self.dt)?;
        check_finite("t0", self.t0)?;
        if self.control == ControlApplication::EveryStage && self.integrator == Integrator::Exact {
            return Err(Error::InvalidParameter {
                field: "control",
                reason: "\"every_stage\" needs integrator \"rk4\" or \"euler\" (exact arcs have no stages)",
            });
        }
        Ok(())
    }
}
