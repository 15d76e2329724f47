//! Feedback-linearisation tracking of a look-ahead point (spec `spherical.md` §3.2, applied to
//! the unicycle where the input map of the axle centre is singular).

use crate::control::{Command, Context, ControlStatus, Controller};
use crate::error::{check_positive, Error, Result};
use crate::math::{all_finite, Real, Vector2, Vector3};
use crate::models::{Dynamics, Unicycle};

/// Settings of [`FeedbackLinearization`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlSettings<T> {
    /// Distance `ℓ` [m] of the controlled point ahead of the axle (> 0). Default 0.1 m.
    pub lookahead: T,
    /// Per-axis gains `[k₁, k₂]` [1/s] of `ė + k e = 0` (> 0). Default `[2, 2]`
    /// (spec `spherical.md` §9).
    pub gains: [T; 2],
}

impl<T: Real> Default for FlSettings<T> {
    fn default() -> Self {
        Self { lookahead: T::c(0.1), gains: [T::c(2.0), T::c(2.0)] }
    }
}

impl<T: Real> FlSettings<T> {
    /// Checks that `ℓ` and both gains are positive and finite.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming `lookahead` or `gains`.
    pub fn validate(&self) -> Result<()> {
        check_positive("lookahead", self.lookahead)?;
        check_positive("gains", self.gains[0])?;
        check_positive("gains", self.gains[1])?;
        Ok(())
    }
}

/// Feedback linearisation of the point `p = [x + ℓ cos θ, y + ℓ sin θ]` a distance `ℓ` ahead
/// of the axle. Its velocity is `ṗ = D(θ) [v, ω]ᵀ` with
///
/// $$D(\theta) = \begin{bmatrix}\cos\theta & -\ell\sin\theta\\ \sin\theta & \ell\cos\theta\end{bmatrix},
///   \qquad \det D = \ell \neq 0,$$
///
/// so imposing `ė + K e = 0` on `e = r − p` (spec `spherical.md` §3.2, Eq. 39–42) gives
///
/// $$[v, \omega]^\top = D(\theta)^{-1}\big(\dot r + K (r - p)\big),\quad
///   D^{-1} = \begin{bmatrix}\cos\theta & \sin\theta\\ -\sin\theta/\ell & \cos\theta/\ell\end{bmatrix}.$$
///
/// With `V = ½|e|²`, `V̇ = −k₁e_x² − k₂e_y²`: the point's error decays as `e(t) = e(0)∘e^{−Kt}`
/// while the input stays within bounds. The command is then clipped to the model's bounds
/// (status [`ControlStatus::Saturated`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FeedbackLinearization<T: Real, M = Unicycle<T>> {
    model: M,
    settings: FlSettings<T>,
    /// `1/ℓ`, settled at construction (a division per call is the loop's longest latency).
    inv_lookahead: T,
}

impl<T: Real, M: Dynamics<T, 3, 2>> FeedbackLinearization<T, M> {
    /// A controller for `model` (used for its input bounds).
    ///
    /// # Errors
    /// When `settings` do not [validate](FlSettings::validate).
    pub fn new(model: M, settings: FlSettings<T>) -> Result<Self> {
        settings.validate()?;
        Ok(Self { model, settings, inv_lookahead: T::one() / settings.lookahead })
    }

    /// The settings.
    pub fn settings(&self) -> &FlSettings<T> {
        &self.settings
    }

    /// The controlled point `p = [x + ℓ cos θ, y + ℓ sin θ]` of pose `x`.
    #[inline]
    pub fn lookahead_point(&self, x: &Vector3<T>) -> Vector2<T> {
        let (s, c) = x[2].sincos();
        Vector2::new(x[0] + self.settings.lookahead * c, x[1] + self.settings.lookahead * s)
    }

    /// The unsaturated law for a pose with precomputed `(sin θ, cos θ)` and reference
    /// position/velocity (the batch kernels call this to reuse `sin θ`, `cos θ`).
    #[inline]
    pub fn law(&self, x: &Vector3<T>, sin_cos: (T, T), r: &Vector2<T>, rdot: &Vector2<T>) -> Vector2<T> {
        let (s, c) = sin_cos;
        let l = self.settings.lookahead;
        let [k1, k2] = self.settings.gains;
        let chi_x = rdot[0] + k1 * (r[0] - (x[0] + l * c));
        let chi_y = rdot[1] + k2 * (r[1] - (x[1] + l * s));
        Vector2::new(c * chi_x + s * chi_y, (c * chi_y - s * chi_x) * self.inv_lookahead)
    }
}

impl<T: Real, M: Dynamics<T, 3, 2>> Controller<T, 3, 2> for FeedbackLinearization<T, M> {
    fn control(&mut self, ctx: &Context<'_, T, 3>) -> Result<Command<T, 2>> {
        if !all_finite(ctx.x) {
            return Err(Error::NonFinite { field: "state" });
        }
        let r = ctx.reference.sample(ctx.t);
        let u = self.law(ctx.x, ctx.x[2].sincos(), &r.pos, &r.vel);
        if !all_finite(&u) {
            return Err(Error::NonFinite { field: "reference" });
        }
        let (u, clipped) = self.model.saturate(&u);
        let status = if clipped { ControlStatus::Saturated } else { ControlStatus::Ok };
        Ok(Command { u, status })
    }

    /// The look-ahead point, [`FeedbackLinearization::lookahead_point`].
    #[inline]
    fn tracked_point(&self, x: &Vector3<T>) -> Vector2<T> {
        self.lookahead_point(x)
    }
}
