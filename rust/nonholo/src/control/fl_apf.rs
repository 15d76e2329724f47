//! Feedback linearisation with an artificial potential field (FL + APF) for planar robots: the
//! look-ahead-point law of spec `spherical.md` §3.2 on the error modified by a repulsive field
//! (§5, Eq. 37), the classic obstacle-avoiding tracking workload, sensing its obstacles through
//! the [`Context`].

use crate::control::{
    Command, Context, Controller, FeedbackLinearization, FlSettings, FIELD_ACTIVE_THRESHOLD,
};
use crate::error::{check_finite, Error, Result};
use crate::math::{all_finite, Vector2, Vector3};
use crate::models::{Dynamics, Unicycle};
use crate::obstacles::ObstacleField;
use crate::potential::Potential;

/// Settings of [`FlApf`]: the feedback-linearisation settings and the repulsion profile.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct FlApfSettings {
    /// Look-ahead distance and gains ([`FlSettings`]; defaults `ℓ = 0.1 m`, `K = diag(2, 2)`).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub fl: FlSettings<f64>,
    /// The repulsion profile (default: the tanh field of spec `spherical.md` §5, `η = 4 m`,
    /// `σ = 2 1/m`).
    pub potential: Potential<f64>,
}

impl FlApfSettings {
    /// Checks both parts.
    ///
    /// # Errors
    /// As [`FlSettings::validate`] and [`Potential::validate`].
    pub fn validate(&self) -> Result<()> {
        self.fl.validate()?;
        self.potential.validate()
    }
}

/// FL + APF: feedback linearisation of the look-ahead point `p = [x + ℓ cos θ, y + ℓ sin θ]`
/// (see [`FeedbackLinearization`]) on the modified error of spec `spherical.md` §5, Eq. 37,
///
/// $$\bar e = (r - p) + F,\qquad F = \sum_i m(s_i)\, n_i,\qquad
///   [v, \omega]^\top = D(\theta)^{-1}\big(\dot r + K \bar e\big),$$
///
/// where `s_i` is the signed distance of the robot disc (radius `robot_radius`, centred on the
/// axle `[x, y]`) to obstacle `i` at time `t`, `n_i` its outward normal and `m` the
/// [`Potential`] profile (tanh, Eq. 35, or FIRAS). The obstacles are those the
/// [`Context`] senses (none: plain feedback linearisation, bit for bit). The robot tracks the
/// reference pushed away from nearby obstacles, `r + F`; as with every potential field, an
/// obstacle centred on the path can trap it (spec §5, "Guidance").
///
/// Mode codes ([`Controller::mode`]): 0 no repulsion, 1 repulsion active (`|F| > 10⁻³ m`).
#[derive(Debug, Clone, PartialEq)]
pub struct FlApf<M = Unicycle<f64>> {
    fl: FeedbackLinearization<f64, M>,
    potential: Potential<f64>,
    robot_radius: f64,
    last_mode: u8,
}

impl<M: Dynamics<f64, 3, 2>> FlApf<M> {
    /// The law for `model` (its bounds clip the command) and a robot disc of `robot_radius`.
    ///
    /// # Errors
    /// Invalid settings, or a `robot_radius` that is not finite and ≥ 0.
    pub fn new(model: M, settings: FlApfSettings, robot_radius: f64) -> Result<Self> {
        settings.validate()?;
        check_finite("robot_radius", robot_radius)?;
        if robot_radius < 0.0 {
            return Err(Error::InvalidParameter { field: "robot_radius", reason: "must be >= 0" });
        }
        Ok(Self {
            fl: FeedbackLinearization::new(model, settings.fl)?,
            potential: settings.potential,
            robot_radius,
            last_mode: 0,
        })
    }

    /// The settings.
    pub fn settings(&self) -> FlApfSettings {
        FlApfSettings { fl: *self.fl.settings(), potential: self.potential }
    }

    /// The feedback-linearisation part (look-ahead point, clip).
    pub fn fl(&self) -> &FeedbackLinearization<f64, M> {
        &self.fl
    }

    /// The repulsion profile.
    pub fn potential(&self) -> &Potential<f64> {
        &self.potential
    }

    /// The robot disc radius \[m\].
    pub fn robot_radius(&self) -> f64 {
        self.robot_radius
    }

    /// The repulsive force `F` on the robot disc at the axle of pose `x`, time `t`, from
    /// `obstacles` ([`Potential::field_force`]; zero without obstacles).
    pub fn force(&self, x: &Vector3<f64>, t: f64, obstacles: Option<&ObstacleField>) -> Vector2<f64> {
        match obstacles {
            Some(field) if !field.is_empty() => {
                self.potential.field_force(field, &Vector2::new(x[0], x[1]), self.robot_radius, t)
            }
            _ => Vector2::zeros(),
        }
    }

    /// The unsaturated law for pose `x` with `(sin θ, cos θ)`, reference position and velocity
    /// `r`, `ṙ` and force `F` (`None` without obstacles).
    #[inline]
    pub fn law(
        &self,
        x: &Vector3<f64>,
        sin_cos: (f64, f64),
        r: &Vector2<f64>,
        rdot: &Vector2<f64>,
        force: Option<Vector2<f64>>,
    ) -> Vector2<f64> {
        let f = force.map(|f| (f[0], f[1]));
        let (v, w) = self.fl.law_with_force_lanes(x[0], x[1], sin_cos, r, rdot, f);
        Vector2::new(v, w)
    }

    /// The mode of a force: 1 when `|F| > 10⁻³ m`.
    #[inline]
    pub fn mode_of(force: &Vector2<f64>) -> u8 {
        u8::from(force.norm() > FIELD_ACTIVE_THRESHOLD)
    }
}

impl<M: Dynamics<f64, 3, 2>> Controller<f64, 3, 2> for FlApf<M> {
    fn control(&mut self, ctx: &Context<'_, f64, 3>) -> Result<Command<f64, 2>> {
        if !all_finite(ctx.x) {
            return Err(Error::NonFinite { field: "state" });
        }
        let r = ctx.reference.sample(ctx.t);
        let sensed = ctx.obstacles.filter(|f| !f.is_empty());
        let force = sensed.map(|_| self.force(ctx.x, ctx.t, sensed));
        self.last_mode = force.map_or(0, |f| Self::mode_of(&f));
        let u = self.law(ctx.x, crate::math::sin_cos_f64(ctx.x[2]), &r.pos, &r.vel, force);
        self.fl.command(&u)
    }

    fn reset(&mut self) {
        self.last_mode = 0;
    }

    /// 0: no repulsion; 1: the repulsive field is active (`|F| > 10⁻³ m`).
    fn mode(&self) -> u8 {
        self.last_mode
    }

    /// The law is a function of the context; the remembered mode is only reported.
    fn is_memoryless(&self) -> bool {
        true
    }

    /// The look-ahead point.
    #[inline]
    fn tracked_point(&self, x: &Vector3<f64>) -> Vector2<f64> {
        self.fl.lookahead_point(x)
    }
}
