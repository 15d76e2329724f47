//! Controllers: the [`Controller`] trait, its [`Context`] and [`Command`], and the closed-form laws.
//!
//! Solver and saturation outcomes are data ([`ControlStatus`]); `Err` is reserved for broken
//! invariants (non-finite state, singular decoupling). Controllers settle their memory at
//! construction; `control` never allocates.

mod feedback_linearization;
#[cfg(feature = "alloc")]
mod fl_apf;
mod pid_heading;
mod spherical;

pub use feedback_linearization::{FeedbackLinearization, FlSettings};
#[cfg(feature = "alloc")]
pub use fl_apf::{FlApf, FlApfSettings};
pub use pid_heading::{PidHeading, PidSettings, PidState};
#[cfg(feature = "alloc")]
pub use spherical::Avoidance;
pub use spherical::{
    velocity_lyapunov, CascadeRecord, KinematicLaw, LawOutput, LevelCascade, LevelLaw, LevelMotion,
    ObstacleFeedback, SphericalFl, SphericalFlSettings, SphericalLaw, TaylorPredictive, TaylorSettings,
    TorqueCascade, TorqueSettings, TrackingPoint, FIELD_ACTIVE_THRESHOLD,
};

use crate::error::Result;
use crate::math::{Real, SVector, Vector2};
use crate::reference::Reference;

/// The outcome of one control evaluation, stored per step as a `u8` (see the array conventions).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum ControlStatus {
    /// The law was applied as computed.
    #[default]
    Ok = 0,
    /// The command was clipped to the input bounds.
    Saturated = 1,
    /// An iterative solver stopped at its iteration limit; its best iterate was used.
    SolverMaxIter = 2,
    /// The optimisation problem was infeasible; a fallback command was used.
    Infeasible = 3,
    /// The law could not be evaluated (e.g. solver failure, outside a region); a safe fallback
    /// command was used.
    Fallback = 4,
    /// The simulator halted this environment: the law hit a broken invariant (an `Err`) or the
    /// plant left its valid domain. The state is frozen and the input is zero from then on.
    Halted = 5,
}

impl ControlStatus {
    /// The status code as stored in trajectories.
    #[inline]
    pub fn code(self) -> u8 {
        self as u8
    }

    /// Lower-case name (`"ok"`, `"saturated"`, …).
    pub fn name(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Saturated => "saturated",
            Self::SolverMaxIter => "solver_max_iter",
            Self::Infeasible => "infeasible",
            Self::Fallback => "fallback",
            Self::Halted => "halted",
        }
    }
}

/// A control command: the input to apply and how it was obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command<T: Real, const NU: usize> {
    /// The input (already within the controller's model bounds).
    pub u: SVector<T, NU>,
    /// How the input was obtained.
    pub status: ControlStatus,
}

/// What a controller sees at one evaluation: the world it may sense.
///
/// In a simulation with `K` agents per environment every agent senses the same snapshot of its
/// environment at time `t` (all agents' states before any of them moves), then all decide, then
/// all plants advance: the order is synchronous, so no agent sees another's next state.
#[derive(Clone, Copy)]
pub struct Context<'a, T: Real, const NX: usize> {
    /// Time \[s\].
    pub t: T,
    /// Measured state.
    pub x: &'a SVector<T, NX>,
    /// The reference to track (controllers may sample it at other times, e.g. over a horizon).
    pub reference: &'a dyn Reference<T>,
    /// The control period \[s\] (used by discrete laws such as the PID integral).
    pub dt: T,
    /// This agent's index in its environment (`agents[agent]` is `x`); 0 alone.
    pub agent: usize,
    /// Every agent's state in the environment at `t` (own included); `[x]` alone.
    pub agents: &'a [SVector<T, NX>],
    /// The obstacles the controller may sense, queried at `t` (static and moving, as the
    /// simulation knows them); `None` when the world has none.
    #[cfg(feature = "alloc")]
    pub obstacles: Option<&'a crate::obstacles::ObstacleField>,
}

impl<'a, T: Real, const NX: usize> Context<'a, T, NX> {
    /// A context at time `t` with state `x` and `reference`, control period `dt = 0.01 s`, the
    /// only agent, no obstacles.
    pub fn new(t: T, x: &'a SVector<T, NX>, reference: &'a dyn Reference<T>) -> Self {
        Self {
            t,
            x,
            reference,
            dt: T::c(0.01),
            agent: 0,
            agents: core::slice::from_ref(x),
            #[cfg(feature = "alloc")]
            obstacles: None,
        }
    }

    /// The same context with control period `dt`.
    pub fn with_dt(mut self, dt: T) -> Self {
        self.dt = dt;
        self
    }

    /// The same context as agent `agent` among `agents` (`agents[agent]` should be `x`).
    pub fn with_agents(mut self, agent: usize, agents: &'a [SVector<T, NX>]) -> Self {
        self.agent = agent;
        self.agents = agents;
        self
    }

    /// The same context sensing `obstacles` (`None`: none).
    #[cfg(feature = "alloc")]
    pub fn with_obstacles(mut self, obstacles: Option<&'a crate::obstacles::ObstacleField>) -> Self {
        self.obstacles = obstacles;
        self
    }
}

/// A feedback law `u = κ(t, x)` for a plant with `NX` states and `NU` inputs.
pub trait Controller<T: Real, const NX: usize, const NU: usize> {
    /// Evaluates the law.
    ///
    /// # Errors
    /// Only for broken invariants (non-finite state, singular map); solver outcomes are
    /// reported in [`Command::status`].
    fn control(&mut self, ctx: &Context<'_, T, NX>) -> Result<Command<T, NU>>;

    /// Clears internal state (integrators, previous errors). Stateless laws do nothing.
    fn reset(&mut self) {}

    /// Which branch of a switching law produced the last command (e.g. a supervisor's
    /// TRACK / AVOID mode, or the explicit law vs its online-QP fallback), as a small code the
    /// simulator records per step (`Trajectory::mode`). Each controller documents its codes.
    /// Default: 0 (a single law).
    #[inline]
    fn mode(&self) -> u8 {
        0
    }

    /// True when [`Controller::control`] keeps no memory between calls that changes later
    /// commands (its result depends on the context only), so it may be evaluated several times
    /// per step, e.g. inside every Runge–Kutta stage. Default: false (integrators, warm starts
    /// and plans are memory).
    #[inline]
    fn is_memoryless(&self) -> bool {
        false
    }

    /// The point whose tracking error `e = r − p` this law drives to zero (default: the first
    /// two state components, the position). Metrics use it.
    #[inline]
    fn tracked_point(&self, x: &SVector<T, NX>) -> Vector2<T> {
        Vector2::new(x[0], x[1])
    }
}
