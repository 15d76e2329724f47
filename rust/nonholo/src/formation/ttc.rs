//! The five trajectory-tracking controllers (formation §7): each maps the robot's pose and its
//! virtual robot to wheel speeds `[ω_R, ω_L]` (right first, as [`crate::models::DiffDrive`]).

use super::geometry::{norm_lanes, relative_bearing_lanes};
use super::params::{Scalarisation, Ttc};
use crate::fuzzy::TabulatedMamdani;
use crate::math::{wrap_angle_lanes, F64Lanes, Lane, LaneMask, Mask};

/// What a tracking controller sees at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackInput {
    /// The robot's pose `(x, y, θ)`.
    pub pose: [f64; 3],
    /// Its heading `[cos θ, sin θ]` (computed once per step by the caller).
    pub heading: [f64; 2],
    /// Its virtual robot's pose `(x*, y*, θ*)`.
    pub target: [f64; 3],
    /// The virtual robot's velocity `ṗ*` (world frame) [m/s].
    pub target_vel: [f64; 2],
    /// The robot's own speed from its filtered wheels [m/s] (PN's `V_c`).
    pub speed: f64,
    /// The clearance to the closest obstacle or robot `d_min` \[m\] (≥ 0; `∞` when none).
    pub d_min: f64,
    /// The control period `T_s` \[s\].
    pub dt: f64,
}

/// The memory of a tracking controller (the nPI's integral and its freeze flags).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackState {
    /// The nPI's world-frame integral `e_zi` [m·s].
    pub integral: [f64; 2],
    /// A wheel saturated at the previous step (the nPI's anti-windup freezes the integral).
    pub saturated: bool,
    /// The priority rule stopped the robot at the previous step (the integral freezes).
    pub stopped: bool,
}

/// The wheel speeds `[ω_R, ω_L]` of `ttc` for `input` (formation §7; `flc` is the §7.2
/// engine). Updates the nPI's integral in `state`.
///
/// The line of sight enters every law as its angle to the heading, `wrap(λ − θ)` with
/// `λ = atan2(e_y, e_x)`; it is computed as [`relative_bearing`](super::relative_bearing)`(h, e)` (the same angle, no
/// rounding of `θ`, no wrap), and only where the law uses it.
///
/// One lane of `track_lanes`, the single definition of the laws (the formation step runs it
/// on eight formations at once).
pub fn track(ttc: &Ttc, flc: &TabulatedMamdani<f64>, input: &TrackInput, state: &mut TrackState) -> [f64; 2] {
    let one = |v: f64| F64Lanes([v]);
    let lanes = TrackLanes {
        pose: input.pose.map(one),
        heading: input.heading.map(one),
        target: input.target.map(one),
        target_vel: input.target_vel.map(one),
        speed: one(input.speed),
        d_min: one(input.d_min),
        dt: input.dt,
    };
    let mut integral = state.integral.map(one);
    let frozen = LaneMask([0u64.wrapping_sub(u64::from(state.saturated || state.stopped))]);
    let out = track_lanes(ttc, flc, &lanes, &mut integral, frozen);
    state.integral = integral.map(|v| v.0[0]);
    out.map(|v| v.0[0])
}

/// [`TrackInput`] of `W` robots, one per lane (the formation step runs `W` formations at once).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TrackLanes<const W: usize> {
    pub(crate) pose: [F64Lanes<W>; 3],
    pub(crate) heading: [F64Lanes<W>; 2],
    pub(crate) target: [F64Lanes<W>; 3],
    pub(crate) target_vel: [F64Lanes<W>; 2],
    pub(crate) speed: F64Lanes<W>,
    pub(crate) d_min: F64Lanes<W>,
    pub(crate) dt: f64,
}

/// [`track`] on `W` robots at once (the same gains, one robot per lane): each lane's answer is
/// [`track`]'s bit for bit, since every operation is the scalar one lane by lane. `integral`:
/// the nPI's integrals, updated where `frozen` (a wheel saturated or the robot was stopped at
/// the previous step) is not set.
#[inline(always)]
pub(crate) fn track_lanes<const W: usize>(
    ttc: &Ttc,
    flc: &TabulatedMamdani<f64>,
    input: &TrackLanes<W>,
    integral: &mut [F64Lanes<W>; 2],
    frozen: LaneMask<W>,
) -> [F64Lanes<W>; 2] {
    let sp = F64Lanes::<W>::splat;
    let [x, y, th] = input.pose;
    let [xs, ys, ths] = input.target;
    let e = [xs - x, ys - y];
    let dist = norm_lanes(e);
    let v_star = norm_lanes(input.target_vel);
    let [cos_th, sin_th] = input.heading;
    let dt = sp(input.dt);
    let wheels = |a_v: f64, a_w: f64, v: F64Lanes<W>, w: F64Lanes<W>| {
        [sp(a_v) * v + sp(a_w) * w, sp(a_v) * v - sp(a_w) * w]
    };
    let wrap = wrap_angle_lanes::<f64, F64Lanes<W>>;
    match *ttc {
        Ttc::Npi { kp, variable_kp, ti, k, d0, a_v, a_w, scalarisation } => {
            // §7.1 Eq. (2)–(4), (16): the integral freezes while a wheel saturated or the robot
            // was stopped at the previous step.
            for (acc, &e) in integral.iter_mut().zip(&e) {
                *acc = F64Lanes::select(frozen, *acc, *acc + e * dt);
            }
            let kp = match variable_kp {
                Some([d1, d2]) => sp(d2 - d1) / input.d_min.map(|d| d.clamp(d1, d2)),
                None => sp(kp),
            };
            let dead = sp(d0) - sp(d0).zip(v_star / sp(k), f64::min);
            // Each branch only where some lane takes it, then each lane's own.
            let outside = dist.gt(dead);
            let (v_out, w_out) = if outside.any() {
                let u = [e[0] + integral[0] / sp(ti), e[1] + integral[1] / sp(ti)];
                let phi = match scalarisation {
                    Scalarisation::Projection => u[0] * cos_th + u[1] * sin_th,
                    Scalarisation::Norm => norm_lanes(u),
                };
                (v_star + kp * phi, relative_bearing_lanes(input.heading, e) / dt)
            } else {
                (v_star, v_star)
            };
            let w_dead = if (!outside).any() { wrap(ths - th) / dt } else { w_out };
            let (v, w) = (F64Lanes::select(outside, v_out, v_star), F64Lanes::select(outside, w_out, w_dead));
            wheels(a_v, a_w, v, w)
        }
        Ttc::Flc { k_v, k_w } => {
            // §7.2 Eq. (5)–(6).
            let alpha = relative_bearing_lanes(input.heading, e);
            let (mut v, mut w) = (sp(0.0), sp(0.0));
            for l in 0..W {
                let out = flc.infer(&[dist.0[l], alpha.0[l]]).unwrap_or([0.0; crate::fuzzy::MAX_OUTPUTS]);
                (v.0[l], w.0[l]) = (out[0], out[1]);
            }
            wheels(k_v, k_w, v, w)
        }
        Ttc::Pursuit { k, a_v, a_w, delta, delta_follows_los, feedforward } => {
            // §7.3–7.4: heading to the line of sight (plus the lead δ), speed K‖e_z‖.
            let lead = if delta_follows_los {
                let lam_dot = los_rate(e, input, cos_th, sin_th);
                F64Lanes::select(lam_dot.lt(sp(0.0)), sp(-delta), sp(delta))
            } else {
                sp(delta)
            };
            let v = sp(k) * dist + if feedforward { v_star } else { sp(0.0) };
            wheels(a_v, a_w, v, wrap(relative_bearing_lanes(input.heading, e) + lead) / dt)
        }
        Ttc::Pn { k, n, a_v, a_w, fix, k_eps } => {
            // §7.5 Eq. (8)–(11), and the \[N\] fix.
            let lam_dot = los_rate(e, input, cos_th, sin_th);
            if fix {
                // `v = K‖e‖ max(cos ε, 0)`, and `‖e‖ cos ε = e · h`.
                let eps = relative_bearing_lanes(input.heading, e);
                let v = sp(k) * (e[0] * cos_th + e[1] * sin_th).max(sp(0.0));
                wheels(a_v, a_w, v, sp(n) * lam_dot + sp(k_eps) * eps)
            } else {
                wheels(a_v, a_w, sp(k) * dist, sp(n) * lam_dot)
            }
        }
    }
}

/// The line of sight's rotation rate `λ̇ = (v_cy r_x − v_cx r_y)/max(r², 10⁻⁶)` with
/// `V_c = ṗ* − v[cos θ, sin θ]` (§7.5 Eq. 9, 11; `v` from the filtered wheels).
#[inline(always)]
fn los_rate<const W: usize>(
    r: [F64Lanes<W>; 2],
    input: &TrackLanes<W>,
    cos_th: F64Lanes<W>,
    sin_th: F64Lanes<W>,
) -> F64Lanes<W> {
    let vc = [input.target_vel[0] - input.speed * cos_th, input.target_vel[1] - input.speed * sin_th];
    (vc[1] * r[0] - vc[0] * r[1]) / (r[0] * r[0] + r[1] * r[1]).max(F64Lanes::splat(1e-6))
}
