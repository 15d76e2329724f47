//! PID heading loop with anti-windup (spec `mpc-apf.md` §7).

use crate::control::{Command, Context, ControlStatus, Controller};
use crate::error::{check_finite, check_positive, Error, Result};
use crate::math::{all_finite, clamp, wrap_angle, Real, Vector2};
use crate::models::{Dynamics, Unicycle};

/// Settings of [`PidHeading`]; defaults are the spec's `mpc-apf.md` §7 values.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct PidSettings<T> {
    /// Proportional gain `K_p` [1/s]. Default 4.0.
    pub kp: T,
    /// Integral gain `K_i` [1/s²]. Default 0.2.
    pub ki: T,
    /// Derivative gain `K_d` [–]. Default 0.05.
    pub kd: T,
    /// Anti-windup clamp `I_max` on the integral of the heading error [rad·s]. Default 0.5.
    pub i_max: T,
    /// Constant linear speed `v_c` [m/s]. Default 0.45.
    pub speed: T,
}

impl<T: Real> Default for PidSettings<T> {
    fn default() -> Self {
        Self { kp: T::c(4.0), ki: T::c(0.2), kd: T::c(0.05), i_max: T::c(0.5), speed: T::c(0.45) }
    }
}

impl<T: Real> PidSettings<T> {
    /// Checks that gains are finite and non-negative, `i_max > 0`, `speed` finite.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field.
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [("kp", self.kp), ("ki", self.ki), ("kd", self.kd)] {
            check_finite(field, v)?;
            if v < T::zero() {
                return Err(Error::InvalidParameter { field, reason: "must be >= 0" });
            }
        }
        check_positive("i_max", self.i_max)?;
        check_finite("speed", self.speed)?;
        Ok(())
    }
}

/// The loop's memory: integral `I`, previous error, and whether a previous error exists.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PidState<T> {
    /// Clamped integral of the heading error [rad·s].
    pub integral: T,
    /// Heading error at the previous sample \[rad\].
    pub prev_error: T,
    /// False until the first sample (the derivative term is zero there).
    pub has_prev: bool,
}

/// PID control of the heading at constant speed:
///
/// $$\tilde\theta_k = \operatorname{wrap}(\theta_{d,k} - \theta_k),\quad
///   I_k = \operatorname{clip}(I_{k-1} + \tilde\theta_k T, \pm I_{\max}),$$
/// $$\omega_k = K_p\tilde\theta_k + K_i I_k + K_d\,\operatorname{wrap}(\tilde\theta_k - \tilde\theta_{k-1})/T,
///   \quad v_k = v_c$$
///
/// (spec `mpc-apf.md` §7; clamping the integral is the anti-windup). As a [`Controller`] the
/// desired heading points from the robot to the reference position (pursuit),
/// `θ_d = atan2(y_r − y, x_r − x)`; [`PidHeading::heading_command`] takes any `θ_d` (the
/// potential-field mode of the supervisor uses it with the field direction).
#[derive(Debug, Clone, PartialEq)]
pub struct PidHeading<T: Real, M = Unicycle<T>> {
    model: M,
    settings: PidSettings<T>,
    state: PidState<T>,
}

impl<T: Real, M: Dynamics<T, 3, 2>> PidHeading<T, M> {
    /// A PID heading controller for `model` (used for its input bounds).
    ///
    /// # Errors
    /// When `settings` do not [validate](PidSettings::validate).
    pub fn new(model: M, settings: PidSettings<T>) -> Result<Self> {
        settings.validate()?;
        Ok(Self { model, settings, state: PidState::default() })
    }

    /// The loop's memory.
    pub fn state(&self) -> &PidState<T> {
        &self.state
    }

    /// One PID update toward heading `theta_d` from heading `theta` with period `dt`;
    /// returns the (unsaturated) turn rate.
    pub fn heading_command(&mut self, theta_d: T, theta: T, dt: T) -> T {
        let s = &self.settings;
        let err = wrap_angle(theta_d - theta);
        let (integral, _) = clamp(self.state.integral + err * dt, -s.i_max, s.i_max);
        let deriv =
            if self.state.has_prev { wrap_angle(err - self.state.prev_error) / dt } else { T::zero() };
        self.state = PidState { integral, prev_error: err, has_prev: true };
        s.kp * err + s.ki * integral + s.kd * deriv
    }
}

impl<T: Real, M: Dynamics<T, 3, 2>> Controller<T, 3, 2> for PidHeading<T, M> {
    fn control(&mut self, ctx: &Context<'_, T, 3>) -> Result<Command<T, 2>> {
        if !all_finite(ctx.x) {
            return Err(Error::NonFinite { field: "state" });
        }
        check_positive("dt", ctx.dt)?;
        let r = ctx.reference.sample(ctx.t);
        let theta_d = (r.pos[1] - ctx.x[1]).atan2(r.pos[0] - ctx.x[0]);
        let omega = self.heading_command(theta_d, ctx.x[2], ctx.dt);
        let (u, clipped) = self.model.saturate(&Vector2::new(self.settings.speed, omega));
        let status = if clipped { ControlStatus::Saturated } else { ControlStatus::Ok };
        Ok(Command { u, status })
    }

    fn reset(&mut self) {
        self.state = PidState::default();
    }
}
