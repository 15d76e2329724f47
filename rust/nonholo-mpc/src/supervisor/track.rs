//! The TRACK-mode law of the supervisor: the [`TrackLaw`] trait, its output, and the laws that
//! implement it now ([`UnconstrainedMpc`]), gathered in [`AnyTrackLaw`] for run-time choice.

use nonholo::control::{Context, ControlStatus};
use nonholo::error::{check_finite, check_positive, Error, Result};
use nonholo::math::{clamp, SMatrix, Vector2, Vector3};
use nonholo::reference::RefSample;

use super::laws::{ExplicitTrack, OnlineTrack};
use crate::condensed::{CondensedQp, MpcWeights, NU, NX};
use crate::error_model::{discretize, Discretization};

/// Which path produced a TRACK sample (spec `mpc-apf.md` §11.1 item 3: report the path of every
/// control sample). [`TrackSource::mode_code`] is the code the supervisor reports through
/// [`Controller::mode`](nonholo::control::Controller::mode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TrackSource {
    /// The explicit (piecewise-affine) law, `u = F_i e + g_i` in its region (§11.1). Code 0.
    Explicit,
    /// The online QP solved because the explicit law could not be used (`e ∉ 𝒳`, off-grid
    /// `(v_r, ω_r)`; §11.1, §11.3). Code 1.
    FallbackQp,
    /// An online QP used as the primary law (no explicit law). Code 3.
    Online,
    /// The unconstrained law `u = F_∅ e` ([`UnconstrainedMpc`]). Code 4.
    Unconstrained,
}

impl TrackSource {
    /// The supervisor's mode code of a TRACK sample from this source: 0 explicit, 1 fallback
    /// QP, 3 online QP, 4 unconstrained (2 is AVOID, see
    /// [`MODE_AVOID`](super::MODE_AVOID)).
    #[inline]
    pub fn mode_code(self) -> u8 {
        match self {
            Self::Explicit => 0,
            Self::FallbackQp => 1,
            Self::Online => 3,
            Self::Unconstrained => 4,
        }
    }
}

/// What a [`TrackLaw`] returns for one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackOutput {
    /// The auxiliary input `u = (u₁, u₂)` of spec `mpc-apf.md` §8.3 (the first block `u₀*` of
    /// the optimal sequence); the supervisor maps it to `v = v_r cos e₃ − u₁`, `ω = ω_r − u₂`.
    pub u: Vector2<f64>,
    /// Which path produced `u`.
    pub source: TrackSource,
    /// How `u` was obtained (`Ok`, `Saturated`, `Fallback`, `SolverMaxIter`, …). A law that
    /// failed returns a safe `u` (e.g. zero: pure feedforward) with a non-`Ok` status, never NaN.
    pub status: ControlStatus,
}

/// The tracking law of the supervisor's TRACK mode (spec `mpc-apf.md` §12, line 11): the
/// auxiliary input `u*` for the tracking error `e` (§8.1).
///
/// Implemented now by [`UnconstrainedMpc`]; the explicit MPC (§10–§11) and the online
/// clarabel QP plug in by implementing this trait and adding a variant to [`AnyTrackLaw`].
pub trait TrackLaw {
    /// The auxiliary input for the Kanayama error `e` (already wrapped), the reference sample
    /// `sample = r(ctx.t)` and the full context (time, state, reference for horizon
    /// look-ahead, period). Must not allocate and must return finite values.
    fn track(&mut self, e: &Vector3<f64>, sample: &RefSample<f64>, ctx: &Context<'_, f64, 3>) -> TrackOutput;

    /// Clears internal state (warm starts, last region). Stateless laws do nothing.
    fn reset(&mut self) {}
}

/// The **unconstrained** condensed-MPC law: the first block of `U*(x) = −H⁻¹Fᵀx`
/// (spec `mpc-apf.md` §9.2), i.e. the linear feedback
///
/// $$u = F_\emptyset\,e,\qquad F_\emptyset = -\big[I_2\ 0\ \cdots\ 0\big]\,H^{-1}F^\top,$$
///
/// built once from [`CondensedQp`] for one model `(v_r, ω_r, T)`. It equals the explicit law
/// only inside the unconstrained region `CR_∅` (§10.1): where input bounds are active over the
/// horizon (e.g. at `e(0) = (0.3, 0.3, 0)`, where `u₁` is at its lower bound for steps 0–3)
/// the explicit law differs. With [`UnconstrainedMpc::with_box_clip`] the first block is clipped
/// to `[u̲, ū]` (a stopgap, not the constrained optimum; status `Saturated` when it clips).
///
/// The model is the one given at construction; the law does not check that the reference's
/// `(v_r, ω_r)` match it (§11.3 asks that of the explicit scheduler).
///
/// ```
/// use nonholo_mpc::condensed::MpcWeights;
/// use nonholo_mpc::error_model::Discretization;
/// use nonholo_mpc::supervisor::UnconstrainedMpc;
/// let law = UnconstrainedMpc::new(0.45, -0.3, 0.02, Discretization::Euler, &MpcWeights::default()).unwrap();
/// // Spec §10.3: F_∅ = [[−0.54029, −0.07976, −0.00821], [−0.00843, −0.16236, −0.38150]].
/// assert!((law.gain()[(0, 0)] + 0.54029).abs() < 1e-4 && (law.gain()[(1, 2)] + 0.38150).abs() < 1e-4);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct UnconstrainedMpc {
    gain: SMatrix<f64, NU, NX>,
    u_min: [f64; NU],
    u_max: [f64; NU],
    box_clip: bool,
    model: (f64, f64, f64),
}

impl UnconstrainedMpc {
    /// The law for the error model linearised at `(v_r, ω_r)`, discretised with `period` by
    /// `method` (§8.4–§8.5), and the weights/horizon/bounds `weights` (§9.1).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite `v_r` / `omega_r`, [`Error::InvalidParameter`] for
    /// `period <= 0` or bad weights (`horizon`, `q`, `r`, `p`, `u_min`), [`Error::Singular`] if
    /// `H` is not positive definite.
    pub fn new(
        v_r: f64,
        w_r: f64,
        period: f64,
        method: Discretization,
        weights: &MpcWeights,
    ) -> Result<Self> {
        check_finite("v_r", v_r)?;
        check_finite("omega_r", w_r)?;
        check_positive("period", period)?;
        let (a, b) = discretize(v_r, w_r, period, method);
        let qp = CondensedQp::new(&a, &b, weights).map_err(Error::from)?;
        let mut law = Self::from_qp(&qp, weights)?;
        law.model = (v_r, w_r, period);
        Ok(law)
    }

    /// The law of an already condensed problem `qp` (whose bounds are `weights.u_min/u_max`).
    ///
    /// # Errors
    /// [`Error::Singular`] if `H` is not positive definite; [`Error::NonFinite`] for a NaN
    /// bound.
    pub fn from_qp(qp: &CondensedQp, weights: &MpcWeights) -> Result<Self> {
        for i in 0..NU {
            if weights.u_min[i].is_nan() || weights.u_max[i].is_nan() {
                return Err(Error::NonFinite {
                    field: if weights.u_min[i].is_nan() { "u_min" } else { "u_max" },
                });
            }
        }
        let chol = qp.h.clone().cholesky().ok_or(Error::Singular { what: "MPC Hessian H" })?;
        let k = -chol.solve(&qp.f.transpose());
        let gain = SMatrix::<f64, NU, NX>::from_fn(|i, j| k[(i, j)]);
        if !gain.iter().all(|v| v.is_finite()) {
            return Err(Error::Singular { what: "MPC Hessian H" });
        }
        Ok(Self {
            gain,
            u_min: weights.u_min,
            u_max: weights.u_max,
            box_clip: false,
            model: (f64::NAN, f64::NAN, f64::NAN),
        })
    }

    /// The same law, with the first block clipped to the input box `[u̲, ū]` (`true`) or not.
    pub fn with_box_clip(mut self, clip: bool) -> Self {
        self.box_clip = clip;
        self
    }

    /// Whether the first block is clipped to the input box.
    pub fn box_clip(&self) -> bool {
        self.box_clip
    }

    /// The gain `F_∅` (2 × 3).
    pub fn gain(&self) -> &SMatrix<f64, NU, NX> {
        &self.gain
    }

    /// The model `(v_r, ω_r, T)` the law was built for (`NaN`s when built by
    /// [`UnconstrainedMpc::from_qp`]).
    pub fn model(&self) -> (f64, f64, f64) {
        self.model
    }

    /// The law at error `e`: `F_∅ e`, clipped to the box if [`UnconstrainedMpc::box_clip`];
    /// the flag says whether the clip changed it.
    #[inline]
    pub fn evaluate(&self, e: &Vector3<f64>) -> (Vector2<f64>, bool) {
        let u = self.gain * e;
        if !self.box_clip {
            return (u, false);
        }
        let (u1, c1) = clamp(u[0], self.u_min[0], self.u_max[0]);
        let (u2, c2) = clamp(u[1], self.u_min[1], self.u_max[1]);
        (Vector2::new(u1, u2), c1 || c2)
    }
}

impl TrackLaw for UnconstrainedMpc {
    #[inline]
    fn track(
        &mut self,
        e: &Vector3<f64>,
        _sample: &RefSample<f64>,
        _ctx: &Context<'_, f64, 3>,
    ) -> TrackOutput {
        let (u, clipped) = self.evaluate(e);
        let status = if clipped { ControlStatus::Saturated } else { ControlStatus::Ok };
        TrackOutput { u, source: TrackSource::Unconstrained, status }
    }
}

/// The TRACK laws available at run time (scenario files, bindings), dispatched once per call.
///
/// The explicit MPC and the online clarabel QP join as new variants (and a `track_law` option
/// in the scenario schema).
#[derive(Debug, PartialEq)]
#[non_exhaustive]
pub enum AnyTrackLaw {
    /// [`UnconstrainedMpc`].
    Unconstrained(UnconstrainedMpc),
    /// [`OnlineTrack`]: the clarabel QP every sample.
    Online(Box<OnlineTrack>),
    /// [`ExplicitTrack`]: the explicit law, online QP as fallback.
    Explicit(Box<ExplicitTrack>),
}

impl AnyTrackLaw {
    /// The law's name as written in scenario files (`track_law = "unconstrained"`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Unconstrained(_) => "unconstrained",
            Self::Online(_) => "online",
            Self::Explicit(_) => "explicit",
        }
    }
}

impl From<UnconstrainedMpc> for AnyTrackLaw {
    fn from(law: UnconstrainedMpc) -> Self {
        Self::Unconstrained(law)
    }
}

impl From<OnlineTrack> for AnyTrackLaw {
    fn from(law: OnlineTrack) -> Self {
        Self::Online(Box::new(law))
    }
}

impl From<ExplicitTrack> for AnyTrackLaw {
    fn from(law: ExplicitTrack) -> Self {
        Self::Explicit(Box::new(law))
    }
}

impl TrackLaw for AnyTrackLaw {
    #[inline]
    fn track(&mut self, e: &Vector3<f64>, sample: &RefSample<f64>, ctx: &Context<'_, f64, 3>) -> TrackOutput {
        match self {
            Self::Unconstrained(l) => l.track(e, sample, ctx),
            Self::Online(l) => l.track(e, sample, ctx),
            Self::Explicit(l) => l.track(e, sample, ctx),
        }
    }

    fn reset(&mut self) {
        match self {
            Self::Unconstrained(l) => l.reset(),
            Self::Online(l) => l.reset(),
            Self::Explicit(l) => l.reset(),
        }
    }
}
