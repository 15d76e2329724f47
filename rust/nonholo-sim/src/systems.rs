//! Closed sets of plants and controllers as enums, for the layers that choose them at run time
//! (scenario files, the Python bindings). Each enum dispatches to the typed implementation.

use nonholo::control::{
    Command, Context, Controller, FeedbackLinearization, FlSettings, PidHeading, PidSettings,
};
use nonholo::error::{Error, Result};
use nonholo::math::{Lane, SMatrix, Vector2, Vector3};
use nonholo::models::{DiffDrive, Dynamics, Linearize, ModelInfo, SaturateLanes, Unicycle};
use nonholo_mpc::online::{LinearMpc, MpcSettings};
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
    /// Online linear MPC of the tracking error (spec `mpc-apf.md` §8–§9, [`LinearMpc`]); boxed.
    /// Mode codes: [`nonholo_mpc::online::MODE_QP`], `MODE_POLISHED`, `MODE_FALLBACK`.
    LinearMpc(Box<LinearMpcController>),
}

/// [`LinearMpc`] as a value the simulator can clone per environment.
///
/// The clarabel solver inside [`LinearMpc`] cannot be cloned, so `clone` builds a **fresh**
/// controller from the same settings (memory reset: no previous plan, no `u_{−1}`), which is
/// what a new environment needs. Equality compares the settings. If that rebuild ever fails
/// (it cannot for settings that built once), `control` returns `Err` and the simulator halts
/// the environment: no panic.
#[derive(Debug)]
pub struct LinearMpcController {
    settings: MpcSettings,
    mpc: Option<LinearMpc>,
}

impl LinearMpcController {
    /// Builds the controller.
    ///
    /// # Errors
    /// As [`LinearMpc::new`].
    pub fn new(settings: MpcSettings) -> Result<Self> {
        let mpc = LinearMpc::new(settings.clone())?;
        Ok(Self { settings, mpc: Some(mpc) })
    }

    /// The settings.
    pub fn settings(&self) -> &MpcSettings {
        &self.settings
    }

    /// The controller (`None` only if a clone's rebuild failed).
    pub fn inner(&self) -> Option<&LinearMpc> {
        self.mpc.as_ref()
    }
}

impl Clone for LinearMpcController {
    fn clone(&self) -> Self {
        Self { settings: self.settings.clone(), mpc: LinearMpc::new(self.settings.clone()).ok() }
    }
}

impl PartialEq for LinearMpcController {
    fn eq(&self, other: &Self) -> bool {
        self.settings == other.settings
    }
}

impl Controller<f64, 3, 2> for LinearMpcController {
    fn control(&mut self, ctx: &Context<'_, f64, 3>) -> Result<Command<f64, 2>> {
        match self.mpc.as_mut() {
            Some(m) => m.control(ctx),
            None => Err(Error::Unsupported { what: "LinearMpc clone could not rebuild its solver" }),
        }
    }

    fn reset(&mut self) {
        if let Some(m) = self.mpc.as_mut() {
            m.reset();
        }
    }

    fn mode(&self) -> u8 {
        self.mpc.as_ref().map_or(nonholo_mpc::online::MODE_FALLBACK, |m| m.mode())
    }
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

    /// Online linear MPC with `settings`.
    ///
    /// # Errors
    /// Invalid settings.
    pub fn linear_mpc(settings: MpcSettings) -> Result<Self> {
        Ok(Self::LinearMpc(Box::new(LinearMpcController::new(settings)?)))
    }

    /// The controller kind as written in scenario files (`linear_mpc` is not a scenario kind
    /// yet: it comes from the bindings).
    pub fn kind(&self) -> &'static str {
        match self {
            Self::FeedbackLinearization(_) => "feedback_linearization",
            Self::PidHeading(_) => "pid_heading",
            Self::MpcApf(_) => "mpc_apf",
            Self::LinearMpc(_) => "linear_mpc",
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
            Self::LinearMpc(c) => c.control(ctx),
        }
    }

    fn reset(&mut self) {
        match self {
            Self::FeedbackLinearization(c) => c.reset(),
            Self::PidHeading(c) => c.reset(),
            Self::MpcApf(c) => c.reset(),
            Self::LinearMpc(c) => c.reset(),
        }
    }

    #[inline]
    fn mode(&self) -> u8 {
        match self {
            Self::FeedbackLinearization(c) => c.mode(),
            Self::PidHeading(c) => c.mode(),
            Self::MpcApf(c) => c.mode(),
            Self::LinearMpc(c) => c.mode(),
        }
    }

    #[inline]
    fn tracked_point(&self, x: &Vector3<f64>) -> Vector2<f64> {
        match self {
            Self::FeedbackLinearization(c) => c.tracked_point(x),
            Self::PidHeading(c) => c.tracked_point(x),
            Self::MpcApf(c) => c.tracked_point(x),
            Self::LinearMpc(c) => c.tracked_point(x),
        }
    }
}
