//! [`MpcApfSettings`]: everything that defines an MPC + APF supervisor (spec `mpc-apf.md`
//! §9–§13) as one serde-able value, and the one place that turns it into a TRACK law.

use std::sync::Arc;

use nonholo::error::{Error, Result};
use nonholo::models::UnicycleBounds;
use nonholo::reference::Reference;
use serde::{Deserialize, Serialize};

use super::{AnyTrackLaw, ExplicitTrack, OnlineTrack, SupervisorSettings, UnconstrainedMpc};
use crate::condensed::MpcWeights;
use crate::error_model::{aux_bounds, Discretization};
use crate::explicit::{self, BuildError, BuildSettings, ExplicitMpcLaw, ExplicitProblem};
use crate::online::MpcSettings;

/// The TRACK-mode law of the supervisor (`track_law`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackLawKind {
    /// `"explicit"` (default, the spec's method): the explicit MPC built for the model over the
    /// parameter box `box_lo … box_hi` ([`ExplicitTrack`], §10–§11), the online QP as fallback.
    #[default]
    Explicit,
    /// `"online"`: the clarabel QP every sample ([`OnlineTrack`], §9).
    Online,
    /// `"unconstrained"`: [`UnconstrainedMpc`], `u = F_∅ e`, the first block of `−H⁻¹Fᵀe`
    /// (optionally clipped to the input box, `box_clip`): equal to the MPC only inside `CR_∅`.
    Unconstrained,
}

/// The supervisor's MPC (TRACK law, model, weights, box) and its avoidance settings. Every
/// default is the spec's `mpc-apf.md` §13 value; the MPC period is the simulation step.
///
/// In serialized data the supervisor settings are flat: `repulsion = { a, b, eta, rho0,
/// rho_min }`, `attraction = { xi }`,
/// `goal = { d_f, d_l, rho_g }`, `pid = { kp, ki, kd, i_max, speed }` (`speed` is the AVOID
/// speed `v_c`), `arrival_tolerance`, `avoid_timeout`, `safety_radius`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MpcApfSettings {
    /// TRACK law. Default `"explicit"`.
    pub track_law: TrackLawKind,
    /// `track_law = "unconstrained"` only: clip its `u` to `[u_min, u_max]`. Default `true`.
    pub box_clip: bool,
    /// `track_law = "explicit"`: lower corner of the explored error box \[m, m, rad\].
    /// Default `[-1.5, -1.5, -π/2]` (§10.1).
    pub box_lo: [f64; 3],
    /// `track_law = "explicit"`: upper corner. Default `[1.5, 1.5, π/2]`.
    pub box_hi: [f64; 3],
    /// Reference speed `v_r` \[m/s\] of the MPC model. Default: the reference's speed at `t = 0`.
    pub v_r: Option<f64>,
    /// Reference turn rate `ω_r` \[rad/s\] of the MPC model. Default: the reference's turn rate
    /// at `t = 0`.
    pub omega_r: Option<f64>,
    /// Discretisation of the error model. Default `"euler"`.
    pub discretization: Discretization,
    /// Horizon `N` (≥ 1). Default: [`MpcWeights::default`] (10).
    pub horizon: usize,
    /// Diagonal of `Q` (≥ 0). Default `[1, 1, 0.5]`.
    pub q: [f64; 3],
    /// Diagonal of `R` (> 0). Default `[1, 1]`.
    pub r: [f64; 2],
    /// Diagonal of the terminal weight `P` (≥ 0). Default `[20, 100, 15]`.
    pub p: [f64; 3],
    /// Lower bound `u̲` of the auxiliary input. Default: the plant's limits mapped at
    /// `(v_r, ω_r)` (§9.1, [`aux_bounds`]; for a differential drive the box inscribed in its
    /// wheel-speed limit, `DiffDrive::inscribed_bounds`).
    pub u_min: Option<[f64; 2]>,
    /// Upper bound `ū`. Default: as `u_min`.
    pub u_max: Option<[f64; 2]>,
    /// The supervisor: detection ellipse and repulsion, attraction, virtual goal, PID, timeouts.
    #[serde(flatten)]
    pub supervisor: SupervisorSettings,
}

impl Default for MpcApfSettings {
    fn default() -> Self {
        let problem = ExplicitProblem::default();
        let weights = MpcWeights::default();
        Self {
            track_law: TrackLawKind::default(),
            box_clip: true,
            box_lo: problem.box_lo,
            box_hi: problem.box_hi,
            v_r: None,
            omega_r: None,
            discretization: Discretization::default(),
            horizon: weights.horizon,
            q: weights.q,
            r: weights.r,
            p: weights.p,
            u_min: None,
            u_max: None,
            supervisor: SupervisorSettings::default(),
        }
    }
}

impl MpcApfSettings {
    /// The MPC model's operating point `(v_r, ω_r)`: the given values, else the reference's
    /// speed and turn rate at `t = 0`.
    pub fn operating_point(&self, reference: &dyn Reference<f64>) -> (f64, f64) {
        let at0 = reference.sample(0.0);
        (self.v_r.unwrap_or_else(|| at0.speed()), self.omega_r.unwrap_or_else(|| at0.turn_rate()))
    }

    /// The weights with the input box at `(v_r, ω_r)` for a plant with `limits`.
    pub fn weights_at(&self, limits: &UnicycleBounds<f64>, v_r: f64, omega_r: f64) -> MpcWeights {
        let (lo, hi) = aux_bounds(limits, v_r, omega_r);
        MpcWeights {
            horizon: self.horizon,
            q: self.q,
            r: self.r,
            p: self.p,
            u_min: self.u_min.unwrap_or(lo),
            u_max: self.u_max.unwrap_or(hi),
        }
    }

    /// The TRACK law for a plant with input `limits` (unbounded for a differential drive),
    /// tracking `reference`, sampled every `period` seconds: [`MpcApfSettings::prepare`], then
    /// [`TrackPrototype::instance`].
    ///
    /// # Errors
    /// As [`MpcApfSettings::prepare`].
    pub fn track_law(
        &self,
        limits: &UnicycleBounds<f64>,
        reference: &dyn Reference<f64>,
        period: f64,
    ) -> Result<AnyTrackLaw> {
        self.prepare(limits, reference, period)?.instance()
    }

    /// What every instance of the TRACK law shares, settled once: the unconstrained gain, the
    /// online QP's settings, or the explicit law (built here, milliseconds for the spec's 66
    /// regions), for a plant with input `limits` tracking `reference` every `period` seconds.
    ///
    /// # Errors
    /// [`Error`] naming the field: the supervisor settings, the weights, the box (`box_lo`),
    /// the operating point, the explicit build.
    pub fn prepare(
        &self,
        limits: &UnicycleBounds<f64>,
        reference: &dyn Reference<f64>,
        period: f64,
    ) -> Result<TrackPrototype> {
        self.supervisor.validate()?;
        let (v_r, omega_r) = self.operating_point(reference);
        let weights = self.weights_at(limits, v_r, omega_r);
        let method = self.discretization;
        Ok(match self.track_law {
            TrackLawKind::Unconstrained => TrackPrototype::Unconstrained(
                UnconstrainedMpc::new(v_r, omega_r, period, method, &weights)?.with_box_clip(self.box_clip),
            ),
            TrackLawKind::Online => {
                let settings = MpcSettings {
                    weights,
                    period,
                    discretization: method,
                    nominal: [v_r, omega_r],
                    limits: *limits,
                    ..MpcSettings::default()
                };
                settings.validate()?;
                TrackPrototype::Online(Box::new(settings))
            }
            TrackLawKind::Explicit => {
                // The explicit law partitions a bounded problem; an unbounded input box would
                // otherwise surface as an unreadable law buffer. (A non-finite operating point
                // is the problem's own error, naming `v_r` / `omega_r`.)
                let point_finite = v_r.is_finite() && omega_r.is_finite();
                for (field, bound) in [("u_min", weights.u_min), ("u_max", weights.u_max)] {
                    if point_finite && !bound.iter().all(|b| b.is_finite()) {
                        return Err(Error::InvalidParameter {
                            field,
                            reason: "must be finite for track_law = \"explicit\" (give u_min / u_max, or a plant with finite limits)",
                        });
                    }
                }
                let problem = ExplicitProblem {
                    v_r,
                    omega_r,
                    period,
                    discretization: method,
                    weights,
                    box_lo: self.box_lo,
                    box_hi: self.box_hi,
                };
                let law =
                    explicit::build(&problem, &BuildSettings::default(), |_| {}).map_err(build_error)?.law;
                TrackPrototype::Explicit(Arc::new(law))
            }
        })
    }
}

/// The shared, immutable part of a TRACK law ([`MpcApfSettings::prepare`]); each controller
/// gets its own [`TrackPrototype::instance`] (with its own solver memory).
#[derive(Debug, Clone)]
pub enum TrackPrototype {
    /// The unconstrained gain (a plain value).
    Unconstrained(UnconstrainedMpc),
    /// The online QP's settings (each instance builds its clarabel solver).
    Online(Box<MpcSettings>),
    /// The explicit law (each instance gets its evaluator and online fallback).
    Explicit(Arc<ExplicitMpcLaw>),
}

impl TrackPrototype {
    /// A fresh TRACK law.
    ///
    /// # Errors
    /// The solver construction's error (not expected for a prepared prototype).
    pub fn instance(&self) -> Result<AnyTrackLaw> {
        Ok(match self {
            Self::Unconstrained(l) => l.clone().into(),
            Self::Online(s) => OnlineTrack::new((**s).clone())?.into(),
            Self::Explicit(law) => ExplicitTrack::new(law)?.into(),
        })
    }
}

/// An explicit-MPC build failure as the core error naming the field.
fn build_error(e: BuildError) -> Error {
    match e {
        // The builder calls the box `box`; the settings spell its corners `box_lo` / `box_hi`.
        BuildError::InvalidParameter { field: "box", reason } => {
            Error::InvalidParameter { field: "box_lo", reason }
        }
        BuildError::InvalidParameter { field, reason } => Error::InvalidParameter { field, reason },
        BuildError::Condensed(e) => e.into(),
        BuildError::Oracle { .. } => Error::Singular { what: "explicit MPC build: the QP oracle failed" },
        BuildError::TooManyRegions(_) => Error::Unsupported { what: "explicit MPC build: too many regions" },
    }
}
