//! Feedback linearisation of the spherical robot's position (spec `spherical.md` §3.2,
//! Eq. 39–46; with obstacles §5, Eq. 47–51).

#[cfg(feature = "alloc")]
use super::Avoidance;
use super::{kinematic_command, KinematicLaw, LawOutput, Tracker, TrackingPoint};
use crate::control::{Command, Context, Controller};
use crate::error::{check_positive, Result};
use crate::math::{Real, SVector, Vector2};
use crate::models::SphericalRobot;
use crate::reference::Reference;

/// How [`SphericalFl`] feeds back the modified error when an obstacle term is attached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum ObstacleFeedback {
    /// `k tanh(ē)` (Eq. 47, RECONSTRUCTED from the paper's `x·tanh x > 0` remark; default).
    #[default]
    Tanh,
    /// `k ē` (the same law as without obstacles, with `e → ē`).
    Linear,
}

/// Settings of [`SphericalFl`] (spec §3.2, §9).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct SphericalFlSettings<T> {
    /// Per-axis gains `[k₁, k₂]` \[1/s\] of `ė + k e = 0` (> 0). Default `[2, 2]`
    /// (RECONSTRUCTED; 2.0 survives in Table 2). With `k = 1/h` the law equals
    /// [`TaylorPredictive`](super::TaylorPredictive) without input weight.
    pub gains: [T; 2],
    /// The feedback of the modified error with obstacles. Default [`ObstacleFeedback::Tanh`].
    pub obstacle_feedback: ObstacleFeedback,
}

impl<T: Real> Default for SphericalFlSettings<T> {
    fn default() -> Self {
        Self { gains: [T::c(2.0), T::c(2.0)], obstacle_feedback: ObstacleFeedback::Tanh }
    }
}

impl<T: Real> SphericalFlSettings<T> {
    /// Checks both gains finite and > 0.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::error::Error::InvalidParameter) /
    /// [`Error::NonFinite`](crate::error::Error::NonFinite) naming `gains`.
    pub fn validate(&self) -> Result<()> {
        check_positive("gains", self.gains[0])?;
        check_positive("gains", self.gains[1])?;
        Ok(())
    }
}

/// Feedback linearisation of the position (spec §3.2): imposing `ė_x + k₁e_x = 0`,
/// `ė_y + k₂e_y = 0` on `e = r − p` with `ṗ = G(q)u` gives (Eq. 39–42)
///
/// $$u = G(q)^{-1}\chi,\qquad \chi = \begin{bmatrix}\dot x_r + k_1 e_x\\ \dot y_r + k_2 e_y\end{bmatrix},$$
///
/// and with `V₁ = ½|e|²`, `V̇₁ = −k₁e_x² − k₂e_y²` (Eq. 43–46): `e(t) = e(0)∘e^{−kt}`.
///
/// With an [`Avoidance`] term (Eq. 47, RECONSTRUCTED) the modified error `ē = e + F` enters as
/// `χ = ṙ + k∘tanh(ē)` ([`ObstacleFeedback::Tanh`], default) or `ṙ + k∘ē` (`Linear`); then
/// `V̇₃ = −Σ k_i ē_i tanh ē_i + ēᵀḞ` (Eq. 48–51), negative wherever the field is constant.
/// Without an obstacle term the feedback is always linear (Eq. 41). With
/// [`TrackingPoint::LeanAware`], `p`, `r`, `G` are those of the point ahead.
///
/// ```
/// use nonholo::prelude::*;
/// use nonholo::control::{KinematicLaw, SphericalFl, SphericalFlSettings};
/// use nonholo::models::SphericalRobot;
/// use nonholo::math::SVector;
/// let law = SphericalFl::new(SphericalRobot::<f64>::default(), SphericalFlSettings::default()).unwrap();
/// let line = Waypoints::new(&[[1.0, 0.0], [2.0, 0.0]], &[0.0, 10.0], false).unwrap();
/// let u = law.desired_velocity(0.0, &SVector::zeros(), &line).unwrap();
/// // Model O, ψ₀ = 0: ẋ = Rβ̇ = ṙ_x + k₁e_x = 0.1 + 2·1.
/// assert!((0.15 * u[0] - 2.1).abs() < 1e-12 && u[1].abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SphericalFl<T: Real> {
    tracker: Tracker<T>,
    settings: SphericalFlSettings<T>,
    last_mode: u8,
}

impl<T: Real> SphericalFl<T> {
    /// The law for `robot` (its internal model), tracking the centre, without obstacles.
    ///
    /// # Errors
    /// When `settings` do not [validate](SphericalFlSettings::validate).
    pub fn new(robot: SphericalRobot<T>, settings: SphericalFlSettings<T>) -> Result<Self> {
        settings.validate()?;
        Ok(Self { tracker: Tracker::new(robot), settings, last_mode: 0 })
    }

    /// The same law tracking `point`.
    ///
    /// # Errors
    /// When `point` does not [validate](TrackingPoint::validate);
    /// [`Error::Unsupported`](crate::error::Error::Unsupported) for
    /// [`TrackingPoint::LeanAware`] with Model O.
    pub fn with_tracking_point(mut self, point: TrackingPoint<T>) -> Result<Self> {
        self.tracker.set_point(point)?;
        Ok(self)
    }

    /// The same law with the obstacle modification of Eq. 47.
    #[cfg(feature = "alloc")]
    pub fn with_avoidance(mut self, avoidance: Avoidance) -> Self {
        self.tracker.avoidance = Some(avoidance);
        self
    }

    /// The settings.
    pub fn settings(&self) -> &SphericalFlSettings<T> {
        &self.settings
    }

    /// The tracking point.
    pub fn tracking_point(&self) -> TrackingPoint<T> {
        self.tracker.point
    }

    /// The obstacle term, if any.
    #[cfg(feature = "alloc")]
    pub fn avoidance(&self) -> Option<&Avoidance> {
        self.tracker.avoidance.as_ref()
    }
}

impl<T: Real> KinematicLaw<T> for SphericalFl<T> {
    fn evaluate(&self, t: T, q: &SVector<T, 5>, reference: &dyn Reference<T>) -> Result<LawOutput<T>> {
        let f = self.tracker.frame(t, q, reference)?;
        let [k1, k2] = self.settings.gains;
        let e = f.error + f.force;
        let fb = if self.tracker.has_avoidance() && self.settings.obstacle_feedback == ObstacleFeedback::Tanh
        {
            Vector2::new(e[0].tanh(), e[1].tanh())
        } else {
            e
        };
        let chi = self.tracker.limit_demand(q, f.rdot + Vector2::new(k1 * fb[0], k2 * fb[1]));
        let velocity = self.tracker.inverse_map(&f) * chi;
        self.tracker.output(velocity, f.force)
    }

    fn robot(&self) -> &SphericalRobot<T> {
        &self.tracker.robot
    }
}

impl<T: Real> Controller<T, 5, 2> for SphericalFl<T> {
    /// Evaluates the law for the velocity-driven plant; status always `Ok` (no input bounds).
    fn control(&mut self, ctx: &Context<'_, T, 5>) -> Result<Command<T, 2>> {
        let out = self.evaluate(ctx.t, ctx.x, ctx.reference)?;
        self.last_mode = out.mode();
        kinematic_command(&out)
    }

    fn reset(&mut self) {
        self.last_mode = 0;
    }

    /// The law is a function of the context; the remembered mode is only reported.
    fn is_memoryless(&self) -> bool {
        true
    }

    /// 0: no obstacle force; 1: the repulsive field is active (`|F| > 1e-3`).
    fn mode(&self) -> u8 {
        self.last_mode
    }
}
