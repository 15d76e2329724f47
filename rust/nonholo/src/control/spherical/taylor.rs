//! The Taylor-series predictive law, the paper's "MPC" (spec `spherical.md` §3.1, Eq. 19–25,
//! with obstacles Eq. 38).

#[cfg(feature = "alloc")]
use super::Avoidance;
use super::{kinematic_command, KinematicLaw, LawOutput, LevelLaw, Tracker, TrackingPoint};
use crate::control::{Command, Context, Controller};
use crate::error::{check_finite, check_positive, Error, Result};
use crate::math::{Matrix2, Real, SVector, Vector2};
use crate::models::{SphericalModel, SphericalRobot};
use crate::reference::Reference;

/// Settings of [`TaylorPredictive`] (spec §3.1, §9).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct TaylorSettings<T> {
    /// Prediction horizon `h` \[s\] (> 0). Default 0.5 s (RECONSTRUCTED). Without input
    /// weight the closed loop is `ė = −e/h`.
    pub horizon: T,
    /// Input weight `w_u` of the cost (≥ 0). Default 0, the paper's reading "inputs unweighted"
    /// (SOURCED). `w_u > 0` leaves the lag `e_ss = (w_u/(hR²)) ṙ` (Model O): keep it ≲ 1e-3.
    pub control_weight: T,
}

impl<T: Real> Default for TaylorSettings<T> {
    fn default() -> Self {
        Self { horizon: T::c(0.5), control_weight: T::zero() }
    }
}

impl<T: Real> TaylorSettings<T> {
    /// Checks `horizon > 0` and `control_weight ≥ 0`, both finite.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field.
    pub fn validate(&self) -> Result<()> {
        check_positive("horizon", self.horizon)?;
        check_finite("control_weight", self.control_weight)?;
        if self.control_weight < T::zero() {
            return Err(Error::InvalidParameter { field: "control_weight", reason: "must be >= 0" });
        }
        Ok(())
    }
}

/// The Taylor-series predictive law (the paper's "MPC"; spec §3.1, after P. Lu's continuous
/// nonlinear predictive control). The tracking error `e = r − p` is predicted one horizon ahead
/// to first order (Eq. 19–21), with `ṗ = G(q) u`:
///
/// $$e(t+h) \approx e + h\dot e = \bar E - h\,G(q)\,u,\qquad \bar E = e + h\dot r,$$
///
/// and `u = v_d` minimises (Eq. 22, error weights ½ SOURCED, `w_u` RECONSTRUCTED)
///
/// $$J(u) = \tfrac12|e(t+h)|^2 + \tfrac12 w_u |u|^2,\qquad
///   \frac{\partial J}{\partial u} = -hG^\top e(t+h) + w_u u = 0$$
///
/// in closed form (Eq. 23–25):
///
/// $$u = (h^2 G^\top G + w_u I_2)^{-1}\, h\, G^\top \bar E.$$
///
/// With `w_u = 0` this is `u = G⁻¹(ṙ + e/h)`, so `ė = −e/h` and the law equals
/// [`SphericalFl`](super::SphericalFl) with gains `k₁ = k₂ = 1/h`. With an [`Avoidance`] term
/// (Eq. 38) `e` becomes the modified error `ē = e + F`, `F` frozen over the horizon. With
/// [`TrackingPoint::LeanAware`], `p`, `r`, `G` are those of the point ahead.
///
/// ```
/// use nonholo::prelude::*;
/// use nonholo::control::{KinematicLaw, TaylorPredictive, TaylorSettings};
/// use nonholo::models::SphericalRobot;
/// use nonholo::math::SVector;
/// let law = TaylorPredictive::new(SphericalRobot::<f64>::default(), TaylorSettings::default()).unwrap();
/// let line = Waypoints::new(&[[1.0, 0.0], [2.0, 0.0]], &[0.0, 10.0], false).unwrap();
/// let u = law.desired_velocity(0.0, &SVector::zeros(), &line).unwrap();
/// // Model O, ψ₀ = 0: ẋ = Rβ̇ = ṙ_x + e_x/h = 0.1 + 1/0.5.
/// assert!((0.15 * u[0] - 2.1).abs() < 1e-12 && u[1].abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TaylorPredictive<T: Real> {
    tracker: Tracker<T>,
    settings: TaylorSettings<T>,
    /// Model O's law as constants (`G` is constant there), settled at construction; used while
    /// the law tracks the centre without obstacles ([`KinematicLaw::level_law`]).
    level: Option<LevelLaw<T>>,
    last_mode: u8,
}

impl<T: Real> TaylorPredictive<T> {
    /// The law for `robot` (its internal model), tracking the centre, without obstacles.
    ///
    /// # Errors
    /// When `settings` do not [validate](TaylorSettings::validate).
    pub fn new(robot: SphericalRobot<T>, settings: TaylorSettings<T>) -> Result<Self> {
        settings.validate()?;
        let tracker = Tracker::new(robot);
        let level = (robot.model() == SphericalModel::Level).then(|| {
            // Model O ignores q in its maps.
            let g = robot.position_map(&SVector::zeros());
            let (h, w) = (settings.horizon, settings.control_weight);
            if w == T::zero() {
                LevelLaw::inverse(&tracker, h, g)
            } else {
                LevelLaw::normal(h, w, g)
            }
        });
        Ok(Self { tracker, settings, level, last_mode: 0 })
    }

    /// The same law tracking `point`.
    ///
    /// # Errors
    /// When `point` does not [validate](TrackingPoint::validate);
    /// [`Error::Unsupported`] for [`TrackingPoint::LeanAware`] with Model O.
    pub fn with_tracking_point(mut self, point: TrackingPoint<T>) -> Result<Self> {
        self.tracker.set_point(point)?;
        Ok(self)
    }

    /// The same law with the obstacle modification of Eq. 38.
    #[cfg(feature = "alloc")]
    pub fn with_avoidance(mut self, avoidance: Avoidance) -> Self {
        self.tracker.avoidance = Some(avoidance);
        self
    }

    /// The settings.
    pub fn settings(&self) -> &TaylorSettings<T> {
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

impl<T: Real> TaylorPredictive<T> {
    /// [`KinematicLaw::evaluate`] through the frame (every model, point and obstacle term).
    pub(crate) fn evaluate_general(
        &self,
        t: T,
        q: &SVector<T, 5>,
        reference: &dyn Reference<T>,
    ) -> Result<LawOutput<T>> {
        let f = self.tracker.frame(t, q, reference)?;
        let h = self.settings.horizon;
        // The demanded velocity Ē/h (limited to the forward cone for the lean-aware point).
        let chi = self.tracker.limit_demand(q, (f.error + f.force) / h + f.rdot);
        let w = self.settings.control_weight;
        let velocity = if w == T::zero() {
            // (h²GᵀG)⁻¹hGᵀĒ = G⁻¹Ē/h: the same formula, without squaring the condition number.
            self.tracker.inverse_map(&f) * chi
        } else {
            let g = f.map;
            let normal = g.transpose() * g * (h * h) + Matrix2::identity() * w;
            let rhs = g.transpose() * chi * (h * h);
            // Symmetric positive definite (w > 0): the explicit 2×2 inverse.
            let det = normal[(0, 0)] * normal[(1, 1)] - normal[(0, 1)] * normal[(1, 0)];
            Matrix2::new(normal[(1, 1)], -normal[(0, 1)], -normal[(1, 0)], normal[(0, 0)]) * rhs / det
        };
        self.tracker.output(velocity, f.force)
    }
}

impl<T: Real> KinematicLaw<T> for TaylorPredictive<T> {
    /// Model O tracking the centre without obstacles evaluates [`LevelLaw`] (the same numbers
    /// as the general path, without forming the frame); everything else the general path.
    #[inline]
    fn evaluate(&self, t: T, q: &SVector<T, 5>, reference: &dyn Reference<T>) -> Result<LawOutput<T>> {
        match self.level_law() {
            Some(level) => {
                let r = self.tracker.checked_sample(t, q, reference)?;
                Ok(LawOutput { velocity: level.evaluate(q, &r)?, force: Vector2::zeros() })
            }
            None => self.evaluate_general(t, q, reference),
        }
    }

    fn robot(&self) -> &SphericalRobot<T> {
        &self.tracker.robot
    }

    #[inline]
    fn level_law(&self) -> Option<LevelLaw<T>> {
        match self.tracker.point {
            TrackingPoint::Centre if !self.tracker.has_avoidance() => self.level,
            _ => None,
        }
    }
}

impl<T: Real> Controller<T, 5, 2> for TaylorPredictive<T> {
    /// Evaluates the law for the velocity-driven plant ([`SphericalKinematic`]); status always
    /// `Ok` (no input bounds).
    ///
    /// [`SphericalKinematic`]: crate::models::SphericalKinematic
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
