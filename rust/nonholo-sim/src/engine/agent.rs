//! [`Agent`]: one robot of an environment (its controller, state, halt flag and monitors), and
//! [`StepOut`], what one step of it produced.

use nonholo::control::ControlStatus;
use nonholo::error::Error;
use nonholo::math::SVector;

use super::monitor::ContactLog;

/// One robot of an environment.
#[derive(Debug, Clone)]
pub(crate) struct Agent<C, const NX: usize> {
    pub(crate) controller: C,
    pub(crate) x: SVector<f64, NX>,
    pub(crate) halted: bool,
    /// Clearance to the obstacles (used only when the world has obstacles).
    pub(crate) contacts: ContactLog,
    /// Clearance to the other agents of the environment (used only with several agents).
    pub(crate) robots: ContactLog,
}

impl<C, const NX: usize> Agent<C, NX> {
    /// A fresh agent at `x`.
    pub(crate) fn new(controller: C, x: SVector<f64, NX>) -> Self {
        Self { controller, x, halted: false, contacts: ContactLog::default(), robots: ContactLog::default() }
    }
}

/// The result of advancing one agent by one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOut<const NU: usize> {
    /// The input applied over the step (after the plant's saturation; with every-stage
    /// control, the first stage's).
    pub u: SVector<f64, NU>,
    /// How the input was obtained.
    pub status: ControlStatus,
    /// The controller's branch code ([`nonholo::control::Controller::mode`]) for this step (0
    /// when halted).
    pub mode: u8,
    /// Set on the step at which the agent was halted.
    pub halt: Option<Error>,
}

impl<const NU: usize> StepOut<NU> {
    /// The output of a halted agent (zero input), with the error that halted it, if new.
    pub(crate) fn halted(halt: Option<Error>) -> Self {
        Self { u: SVector::zeros(), status: ControlStatus::Halted, mode: 0, halt }
    }
}
