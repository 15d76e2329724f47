//! The constrained TRACK laws of the supervisor: the online clarabel QP ([`OnlineTrack`]) and
//! the explicit law with its online-QP fallback ([`ExplicitTrack`], spec `mpc-apf.md` §11).

use nonholo::control::{Context, ControlStatus};
use nonholo::error::{Error, Result};
use nonholo::explicit::format::ExplicitLawBuf;
use nonholo::explicit::{Fallback, OperatingPoint, PiecewiseAffineLaw};
use nonholo::math::{Vector2, Vector3};
use nonholo::reference::RefSample;

use super::track::{TrackLaw, TrackOutput, TrackSource};
use crate::explicit::ExplicitMpcLaw;
use crate::online::{LinearMpc, Linearization, MpcSettings};
use crate::qp::QpStatus;

/// How far the reference's `(v_r, ω_r)` may be from the explicit law's operating point before
/// the law is refused for that sample (§11.3: never silently reuse a law built for another
/// model). Absolute, in m/s and rad/s; far below any physical difference, far above rounding.
pub const OPERATING_POINT_TOL: f64 = 1e-9;

/// The status of a TRACK sample from an online solve (the first input is on its box, or the
/// solver stopped early / failed and the law fell back to `u = 0`).
fn qp_status(mpc: &LinearMpc, u: &[f64; 2]) -> ControlStatus {
    let sol = mpc.last_solution();
    if !sol.is_usable() {
        return if sol.status == QpStatus::Infeasible {
            ControlStatus::Infeasible
        } else {
            ControlStatus::Fallback
        };
    }
    if sol.status == QpStatus::MaxIterations && !sol.polished {
        return ControlStatus::SolverMaxIter;
    }
    let w = &mpc.settings().weights;
    let on_box = (0..2).any(|i| u[i] <= w.u_min[i] || u[i] >= w.u_max[i]);
    if on_box {
        ControlStatus::Saturated
    } else {
        ControlStatus::Ok
    }
}

/// Solves the MPC QP at `e` and returns its first input, or `u = 0` (pure feed-forward) when the
/// solve gave no usable answer: always finite.
fn solve_first(mpc: &mut LinearMpc, e: &Vector3<f64>) -> [f64; 2] {
    let sol = mpc.solve(e);
    if sol.is_usable() && sol.u[..2].iter().all(|v| v.is_finite()) {
        sol.first()
    } else {
        [0.0, 0.0]
    }
}

/// The online QP as the TRACK law: [`LinearMpc`] (clarabel + exact polish) re-linearised every
/// sample as its [`MpcSettings::linearization`] says, its first input `u*₀` (§9, §11.2).
/// Source [`TrackSource::Online`].
///
/// Not `Clone` (a solver cannot be copied): every environment builds its own from the spec
/// (`TrackPrototype::instance`); two laws are equal when their settings are.
#[derive(Debug)]
pub struct OnlineTrack {
    mpc: LinearMpc,
}

impl PartialEq for OnlineTrack {
    fn eq(&self, other: &Self) -> bool {
        self.mpc.settings() == other.mpc.settings()
    }
}

impl OnlineTrack {
    /// The law of `settings`.
    ///
    /// # Errors
    /// As [`LinearMpc::new`].
    pub fn new(settings: MpcSettings) -> Result<Self> {
        Ok(Self { mpc: LinearMpc::new(settings)? })
    }

    /// The MPC (settings, last solve).
    pub fn mpc(&self) -> &LinearMpc {
        &self.mpc
    }
}

impl TrackLaw for OnlineTrack {
    fn track(&mut self, e: &Vector3<f64>, sample: &RefSample<f64>, ctx: &Context<'_, f64, 3>) -> TrackOutput {
        let linearized = self.mpc.relinearize(ctx.reference, ctx.t, sample);
        let u = if linearized { solve_first(&mut self.mpc, e) } else { [0.0, 0.0] };
        let status = if linearized { qp_status(&self.mpc, &u) } else { ControlStatus::Fallback };
        TrackOutput { u: Vector2::new(u[0], u[1]), source: TrackSource::Online, status }
    }
}

/// The explicit MPC as the TRACK law (spec `mpc-apf.md` §11): the piecewise-affine law
/// `u = F_i e + g_i`, evaluated by the `no_std` core from the law's compact binary
/// ([`nonholo::explicit::ExplicitLaw`], point location starting at the last region), with the
/// online QP of the same problem as the fallback (§11.1 FALLBACK): when `e` leaves the
/// explored box, lies in no region, or the reference's `(v_r, ω_r)` differs from the law's
/// operating point by more than [`OPERATING_POINT_TOL`] (§11.3; the fallback QP is then
/// linearised at the reference). The fallback is counted, never hidden: source
/// [`TrackSource::FallbackQp`] (mode 1).
///
/// Not `Clone` (the fallback solver cannot be copied): every environment builds its own from
/// the spec (`TrackPrototype::instance`); two laws are equal when their law bytes are.
#[derive(Debug)]
pub struct ExplicitTrack {
    law: ExplicitLawBuf,
    fallback: LinearMpc,
    last_region: Option<usize>,
    visited: Vec<bool>,
    fallbacks: usize,
    last_fallback: Option<Fallback>,
}

impl PartialEq for ExplicitTrack {
    fn eq(&self, other: &Self) -> bool {
        self.law.view().as_bytes() == other.law.view().as_bytes()
    }
}

impl ExplicitTrack {
    /// The law `law` (encoded once into the core's binary format) with a fallback [`LinearMpc`]
    /// of the same problem: the law's weights, bounds, period and discretisation, linearised at
    /// the reference each sample ([`Linearization::AtTime`]), which on the law's own operating
    /// point is exactly the QP the law solves.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`"law"`) if the law does not encode or decode, or the
    /// fallback's settings do not validate.
    pub fn new(law: &ExplicitMpcLaw) -> Result<Self> {
        let bytes = law.to_binary().map_err(|_| Error::InvalidParameter {
            field: "law",
            reason: "the explicit law could not be encoded",
        })?;
        let buf = ExplicitLawBuf::from_vec(bytes)?;
        let problem = law.meta.problem().map_err(|_| Error::InvalidParameter {
            field: "law",
            reason: "the explicit law's stored problem is invalid",
        })?;
        let settings = MpcSettings {
            weights: problem.weights.clone(),
            period: problem.period,
            discretization: problem.discretization,
            linearization: Linearization::AtTime,
            nominal: [problem.v_r, problem.omega_r],
            ..MpcSettings::default()
        };
        let n = buf.view().n_regions();
        Ok(Self {
            law: buf,
            fallback: LinearMpc::new(settings)?,
            last_region: None,
            visited: vec![false; n],
            fallbacks: 0,
            last_fallback: None,
        })
    }

    /// Number of samples that used the fallback QP.
    pub fn fallbacks(&self) -> usize {
        self.fallbacks
    }

    /// Why the last fallback happened (`None` if there was none).
    pub fn last_fallback(&self) -> Option<Fallback> {
        self.last_fallback
    }

    /// Number of distinct regions the law was evaluated in (spec §14).
    pub fn regions_visited(&self) -> usize {
        self.visited.iter().filter(|&&v| v).count()
    }

    /// The core view of the law.
    pub fn law(&self) -> nonholo::explicit::ExplicitLaw<'_> {
        self.law.view()
    }
}

impl TrackLaw for ExplicitTrack {
    fn track(&mut self, e: &Vector3<f64>, sample: &RefSample<f64>, ctx: &Context<'_, f64, 3>) -> TrackOutput {
        let view = self.law.view();
        let (v_op, w_op) = view.operating_point();
        let same_model = (sample.speed() - v_op).abs() <= OPERATING_POINT_TOL
            && (sample.turn_rate() - w_op).abs() <= OPERATING_POINT_TOL;
        let answer = if same_model {
            view.evaluate_from(&[e[0], e[1], e[2]], self.last_region)
        } else {
            Err(Fallback::OffGrid)
        };
        match answer {
            Ok(ev) => {
                self.last_region = Some(ev.region);
                self.visited[ev.region] = true;
                let w = &self.fallback.settings().weights;
                let on_box = (0..2).any(|i| ev.u[i] <= w.u_min[i] || ev.u[i] >= w.u_max[i]);
                let status = if on_box { ControlStatus::Saturated } else { ControlStatus::Ok };
                TrackOutput { u: Vector2::new(ev.u[0], ev.u[1]), source: TrackSource::Explicit, status }
            }
            Err(why) => {
                self.fallbacks += 1;
                self.last_fallback = Some(why);
                let linearized = self.fallback.relinearize(ctx.reference, ctx.t, sample);
                let u = if linearized { solve_first(&mut self.fallback, e) } else { [0.0, 0.0] };
                let status = if linearized { qp_status(&self.fallback, &u) } else { ControlStatus::Fallback };
                TrackOutput { u: Vector2::new(u[0], u[1]), source: TrackSource::FallbackQp, status }
            }
        }
    }

    fn reset(&mut self) {
        self.last_region = None;
    }
}
