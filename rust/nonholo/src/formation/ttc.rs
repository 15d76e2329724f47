//! The five trajectory-tracking controllers (formation §7): each maps the robot's pose and its
//! virtual robot to wheel speeds `[ω_R, ω_L]` (right first, as [`crate::models::DiffDrive`]).

use super::geometry::{norm, relative_bearing};
use super::params::{Scalarisation, Ttc};
use crate::fuzzy::TabulatedMamdani;
use crate::math::wrap_angle;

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
/// `λ = atan2(e_y, e_x)`; it is computed as [`relative_bearing`]`(h, e)` (the same angle, no
/// rounding of `θ`, no wrap), and only where the law uses it.
pub fn track(ttc: &Ttc, flc: &TabulatedMamdani<f64>, input: &TrackInput, state: &mut TrackState) -> [f64; 2] {
    let [x, y, th] = input.pose;
    let [xs, ys, ths] = input.target;
    let e = [xs - x, ys - y];
    let dist = norm(e);
    let los_angle = || relative_bearing(input.heading, e);
    let v_star = norm(input.target_vel);
    let [cos_th, sin_th] = input.heading;
    let wheels = |a_v: f64, a_w: f64, v: f64, w: f64| [a_v * v + a_w * w, a_v * v - a_w * w];
    match *ttc {
        Ttc::Npi { kp, variable_kp, ti, k, d0, a_v, a_w, scalarisation } => {
            // §7.1 Eq. (2)–(4), (16): the integral freezes while a wheel saturated or the robot
            // was stopped at the previous step.
            if !state.saturated && !state.stopped {
                state.integral[0] += e[0] * input.dt;
                state.integral[1] += e[1] * input.dt;
            }
            let kp = match variable_kp {
                Some([d1, d2]) => (d2 - d1) / input.d_min.clamp(d1, d2),
                None => kp,
            };
            let dead = d0 - d0.min(v_star / k);
            let (v, w) = if dist > dead {
                let u = [e[0] + state.integral[0] / ti, e[1] + state.integral[1] / ti];
                let phi = match scalarisation {
                    Scalarisation::Projection => u[0] * cos_th + u[1] * sin_th,
                    Scalarisation::Norm => norm(u),
                };
                (v_star + kp * phi, los_angle() / input.dt)
            } else {
                (v_star, wrap_angle(ths - th) / input.dt)
            };
            wheels(a_v, a_w, v, w)
        }
        Ttc::Flc { k_v, k_w } => {
            // §7.2 Eq. (5)–(6).
            let alpha = los_angle();
            let out = flc.infer(&[dist, alpha]).unwrap_or([0.0; crate::fuzzy::MAX_OUTPUTS]);
            wheels(k_v, k_w, out[0], out[1])
        }
        Ttc::Pursuit { k, a_v, a_w, delta, delta_follows_los, feedforward } => {
            // §7.3–7.4: heading to the line of sight (plus the lead δ), speed K‖e_z‖.
            let lead = if delta_follows_los {
                let lam_dot = los_rate(e, input, cos_th, sin_th);
                if lam_dot < 0.0 {
                    -delta
                } else {
                    delta
                }
            } else {
                delta
            };
            let v = k * dist + if feedforward { v_star } else { 0.0 };
            wheels(a_v, a_w, v, wrap_angle(los_angle() + lead) / input.dt)
        }
        Ttc::Pn { k, n, a_v, a_w, fix, k_eps } => {
            // §7.5 Eq. (8)–(11), and the \[N\] fix.
            let lam_dot = los_rate(e, input, cos_th, sin_th);
            if fix {
                // `v = K‖e‖ max(cos ε, 0)`, and `‖e‖ cos ε = e · h`.
                let eps = los_angle();
                let v = k * (e[0] * cos_th + e[1] * sin_th).max(0.0);
                wheels(a_v, a_w, v, n * lam_dot + k_eps * eps)
            } else {
                wheels(a_v, a_w, k * dist, n * lam_dot)
            }
        }
    }
}

/// The line of sight's rotation rate `λ̇ = (v_cy r_x − v_cx r_y)/max(r², 10⁻⁶)` with
/// `V_c = ṗ* − v[cos θ, sin θ]` (§7.5 Eq. 9, 11; `v` from the filtered wheels).
fn los_rate(r: [f64; 2], input: &TrackInput, cos_th: f64, sin_th: f64) -> f64 {
    let vc = [input.target_vel[0] - input.speed * cos_th, input.target_vel[1] - input.speed * sin_th];
    (vc[1] * r[0] - vc[0] * r[1]) / (r[0] * r[0] + r[1] * r[1]).max(1e-6)
}
