//! Closed sets of plants and controllers as enums, for the layers that choose them at run time
//! (scenario files, the Python bindings). Each enum dispatches to the typed implementation.

use nonholo::control::{
    Command, Context, Controller, FeedbackLinearization, FlSettings, PidHeading, PidSettings,
};
use nonholo::error::Result;
use nonholo::math::{Lane, SMatrix, Vector2, Vector3};
use nonholo::models::{DiffDrive, Dynamics, Linearize, ModelInfo, SaturateLanes, Unicycle};
use nonholo_mpc::supervisor::{AnyTrackLaw, Obstacles, Supervisor, SupervisorSettings};

/// A planar robot with state `[x, y, θ]` and input `[v, ω]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlanarPlant {
    /// [`Unicycle`].
    Unicycle(Unicycle<f64>),
    /// [`DiffDrive`].
    DiffDrive(DiffDrive<f64>),
}

impl Dynamics<f64, 3, 2> for PlanarPlant {
    #[inline]
    fn derivative(&self, t: f64, x: &Vector3<f64>, u: &Vector2<f64>) -> Vector3<f64> {
        match self {
            Self::Unicycle(m) => m.derivative(t, x, u),
            Self::DiffDrive(m) => m.derivative(t, x, u),
        }
    }

    fn info(&self) -> ModelInfo<3, 2> {
        match self {
            Self::Unicycle(m) => m.info(),
            Self::DiffDrive(m) => m.info(),
        }
    }

    #[inline]
    fn saturate(&self, u: &Vector2<f64>) -> (Vector2<f64>, bool) {
        match self {
            Self::Unicycle(m) => m.saturate(u),
            Self::DiffDrive(m) => m.saturate(u),
        }
    }

    #[inline]
    fn exact_step(&self, t: f64, x: &Vector3<f64>, u: &Vector2<f64>, dt: f64) -> Option<Vector3<f64>> {
        match self {
            Self::Unicycle(m) => m.exact_step(t, x, u, dt),
            Self::DiffDrive(m) => m.exact_step(t, x, u, dt),
        }
    }

    /// The variant's fused RK4 (bitwise equal to the generic form, one sin/cos pair fewer).
    #[inline]
    fn rk4_step(&self, t: f64, x: &Vector3<f64>, u: &Vector2<f64>, dt: f64) -> Vector3<f64> {
        match self {
            Self::Unicycle(m) => m.rk4_step(t, x, u, dt),
            Self::DiffDrive(m) => m.rk4_step(t, x, u, dt),
        }
    }
}

impl SaturateLanes<f64, 2> for PlanarPlant {
    #[inline(always)]
    fn saturate_lanes<L: Lane<f64>>(&self, u: [L; 2]) -> ([L; 2], L::Mask) {
        match self {
            Self::Unicycle(m) => m.saturate_lanes(u),
            Self::DiffDrive(m) => m.saturate_lanes(u),
        }
    }
}

impl Linearize<f64, 3, 2> for PlanarPlant {
    fn jacobians(
        &self,
        t: f64,
        x: &Vector3<f64>,
        u: &Vector2<f64>,
    ) -> (SMatrix<f64, 3, 3>, SMatrix<f64, 3, 2>) {
        match self {
            Self::Unicycle(m) => m.jacobians(t, x, u),
            Self::DiffDrive(m) => m.jacobians(t, x, u),
        }
    }
}

/// A controller for a [`PlanarPlant`].
#[derive(Debug, Clone, PartialEq)]
pub enum PlanarController {
    /// [`FeedbackLinearization`] of the look-ahead point.
    FeedbackLinearization(FeedbackLinearization<f64, PlanarPlant>),
    /// [`PidHeading`] pursuit of the reference point.
    PidHeading(PidHeading<f64, PlanarPlant>),
    /// The MPC + APF avoidance [`Supervisor`] (spec `mpc-apf.md` §12); boxed, it is much larger
    /// than the closed-form laws. Mode codes: see [`Supervisor`].
    MpcApf(Box<Supervisor<AnyTrackLaw, PlanarPlant>>),
}

impl PlanarController {
    /// Feedback linearisation for `model`.
    ///
    /// # Errors
    /// Invalid settings.
    pub fn feedback_linearization(model: PlanarPlant, settings: FlSettings<f64>) -> Result<Self> {
        Ok(Self::FeedbackLinearization(FeedbackLinearization::new(model, settings)?))
    }

    /// PID heading control for `model`.
    ///
    /// # Errors
    /// Invalid settings.
    pub fn pid_heading(model: PlanarPlant, settings: PidSettings<f64>) -> Result<Self> {
        Ok(Self::PidHeading(PidHeading::new(model, settings)?))
    }

    /// The MPC + APF supervisor for `model` with TRACK law `law`, `settings` and point
    /// `obstacles`.
    ///
    /// # Errors
    /// Invalid settings or obstacle points.
    pub fn mpc_apf(
        model: PlanarPlant,
        law: AnyTrackLaw,
        settings: SupervisorSettings,
        obstacles: Obstacles,
    ) -> Result<Self> {
        Ok(Self::MpcApf(Box::new(Supervisor::new(law, model, settings, obstacles)?)))
    }

    /// The controller kind as written in scenario files.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::FeedbackLinearization(_) => "feedback_linearization",
            Self::PidHeading(_) => "pid_heading",
            Self::MpcApf(_) => "mpc_apf",
        }
    }
}

impl Controller<f64, 3, 2> for PlanarController {
    #[inline]
    fn control(&mut self, ctx: &Context<'_, f64, 3>) -> Result<Command<f64, 2>> {
        match self {
            Self::FeedbackLinearization(c) => c.control(ctx),
            Self::PidHeading(c) => c.control(ctx),
            Self::MpcApf(c) => c.control(ctx),
        }
    }

    fn reset(&mut self) {
        match self {
            Self::FeedbackLinearization(c) => c.reset(),
            Self::PidHeading(c) => c.reset(),
            Self::MpcApf(c) => c.reset(),
        }
    }

    #[inline]
    fn mode(&self) -> u8 {
        match self {
            Self::FeedbackLinearization(c) => c.mode(),
            Self::PidHeading(c) => c.mode(),
            Self::MpcApf(c) => c.mode(),
        }
    }

    #[inline]
    fn tracked_point(&self, x: &Vector3<f64>) -> Vector2<f64> {
        match self {
            Self::FeedbackLinearization(c) => c.tracked_point(x),
            Self::PidHeading(c) => c.tracked_point(x),
            Self::MpcApf(c) => c.tracked_point(x),
        }
    }
}
