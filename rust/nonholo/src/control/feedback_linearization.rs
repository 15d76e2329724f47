//! Feedback-linearisation tracking of a look-ahead point (spec `spherical.md` §3.2, applied to
//! the unicycle where the input map of the axle centre is singular).

use crate::control::{Command, Context, ControlStatus, Controller};
use crate::error::{check_positive, Error, Result};
use crate::math::{all_finite, Lane, Real, Vector2, Vector3};
use crate::models::{Dynamics, Unicycle};

/// Settings of [`FeedbackLinearization`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct FlSettings<T> {
    /// Distance `ℓ` \[m\] of the controlled point ahead of the axle (> 0). Default 0.1 m.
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

    /// The controller's model (its bounds clip the command).
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The unsaturated law for a pose with precomputed `(sin θ, cos θ)` and reference
    /// position/velocity (the batch kernels call this to reuse `sin θ`, `cos θ`).
    #[inline]
    pub fn law(&self, x: &Vector3<T>, sin_cos: (T, T), r: &Vector2<T>, rdot: &Vector2<T>) -> Vector2<T> {
        let (v, w) = self.law_lanes(x[0], x[1], sin_cos, r, rdot);
        Vector2::new(v, w)
    }

    /// [`FeedbackLinearization::law`] over lanes: positions `x`, `y` and `(sin θ, cos θ)` of one
    /// robot per lane, against the same reference; returns `(v, ω)`. The one definition of the
    /// law (the scalar form calls it with one lane), so lane and scalar results agree bit for bit:
    ///
    /// $$\chi = \dot r + K\,(r - p),\qquad v = \cos\theta\,\chi_x + \sin\theta\,\chi_y,\qquad
    ///   \omega = (\cos\theta\,\chi_y - \sin\theta\,\chi_x)/\ell.$$
    #[inline(always)]
    pub fn law_lanes<L: Lane<T>>(
        &self,
        x: L,
        y: L,
        sin_cos: (L, L),
        r: &Vector2<T>,
        rdot: &Vector2<T>,
    ) -> (L, L) {
        self.law_with_force_lanes(x, y, sin_cos, r, rdot, None)
    }

    /// The law on the modified error `ē = (r − p) + F` of a potential field `F` (spec
    /// `spherical.md` §5, Eq. 37; `None`: `F = 0`, [`FeedbackLinearization::law_lanes`]):
    ///
    /// $$\chi = \dot r + K\,\big((r - p) + F\big),\qquad
    ///   [v, \omega]^\top = D(\theta)^{-1}\chi .$$
    #[inline(always)]
    pub fn law_with_force_lanes<L: Lane<T>>(
        &self,
        x: L,
        y: L,
        sin_cos: (L, L),
        r: &Vector2<T>,
        rdot: &Vector2<T>,
        force: Option<(L, L)>,
    ) -> (L, L) {
        let (s, c) = sin_cos;
        let l = L::splat(self.settings.lookahead);
        let (k1, k2) = (L::splat(self.settings.gains[0]), L::splat(self.settings.gains[1]));
        let (mut ex, mut ey) = (L::splat(r[0]) - (x + l * c), L::splat(r[1]) - (y + l * s));
        if let Some((fx, fy)) = force {
            (ex, ey) = (ex + fx, ey + fy);
        }
        let chi_x = L::splat(rdot[0]) + k1 * ex;
        let chi_y = L::splat(rdot[1]) + k2 * ey;
        (c * chi_x + s * chi_y, (c * chi_y - s * chi_x) * L::splat(self.inv_lookahead))
    }

    /// The command for an unsaturated law output `u` (what [`Controller::control`] returns after
    /// the law): checked finite, clipped to the model's bounds (status
    /// [`ControlStatus::Saturated`] when clipped). Batch kernels that evaluate the law over
    /// lanes finish each robot's command here.
    ///
    /// # Errors
    /// [`Error::NonFinite`] (`"reference"`) when `u` is not finite (the state is checked
    /// before the law, so only the reference can be at fault).
    #[inline]
    pub fn command(&self, u: &Vector2<T>) -> Result<Command<T, 2>> {
        if !all_finite(u) {
            return Err(Error::NonFinite { field: "reference" });
        }
        let (u, clipped) = self.model.saturate(u);
        Ok(Command { u, status: self.clip_status(clipped) })
    }

    /// The status of a command whose law output the model's bounds did (`Saturated`) or did not
    /// (`Ok`) clip; batch kernels that clip over lanes label each lane with it.
    #[inline]
    pub fn clip_status(&self, clipped: bool) -> ControlStatus {
        if clipped {
            ControlStatus::Saturated
        } else {
            ControlStatus::Ok
        }
    }
}

impl<T: Real, M: Dynamics<T, 3, 2>> Controller<T, 3, 2> for FeedbackLinearization<T, M> {
    fn control(&mut self, ctx: &Context<'_, T, 3>) -> Result<Command<T, 2>> {
        if !all_finite(ctx.x) {
            return Err(Error::NonFinite { field: "state" });
        }
        let r = ctx.reference.sample(ctx.t);
        let u = self.law(ctx.x, ctx.x[2].sincos(), &r.pos, &r.vel);
        self.command(&u)
    }

    /// Stateless.
    fn is_memoryless(&self) -> bool {
        true
    }

    /// The look-ahead point, [`FeedbackLinearization::lookahead_point`].
    #[inline]
    fn tracked_point(&self, x: &Vector3<T>) -> Vector2<T> {
        self.lookahead_point(x)
    }
}
