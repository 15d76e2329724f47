//! The MPC + APF supervisor (spec `mpc-apf.md` §12) in closed loop on the default scenario of
//! §13 (exact-arc plant, `T = 0.02`, 25 s), its variants (§15 item 21), re-arming on the second
//! lap, and the per-sample laws recomputed by hand from the spec's formulas (§5, §7, §8.3).
//!
//! The TRACK law here is the unconstrained condensed MPC `u = F_∅ e` clipped to the input box
//! (`UnconstrainedMpc::with_box_clip(true)`), the stopgap until the explicit law is merged; the
//! spec's [PROTO] numbers were measured with the explicit law.

use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;

use nonholo::control::{Command, Context, ControlStatus, Controller, PidHeading, PidSettings};
use nonholo::error::Error;
use nonholo::math::{wrap_angle, Vector2, Vector3};
use nonholo::models::{Unicycle, UnicycleBounds};
use nonholo::obstacles::{Obstacle, ObstacleField, Shape};
use nonholo::reference::{Circle, RefSample, Reference};
use nonholo_mpc::condensed::{CondensedQp, MpcWeights};
use nonholo_mpc::error_model::{discretize, Discretization};
use nonholo_mpc::linalg::DVector;
use nonholo_mpc::supervisor::{
    Episode, EpisodeEnd, Obstacles, Supervisor, SupervisorSettings, TrackLaw, TrackOutput, TrackSource,
    UnconstrainedMpc, MODE_AVOID,
};

const DT: f64 = 0.02;
const V_R: f64 = 0.45;
const W_R: f64 = -0.3;
const R_S: f64 = 0.30;

fn plant() -> Unicycle<f64> {
    Unicycle::new(UnicycleBounds { v_min: 0.0, v_max: 0.6, omega_max: 1.2 }).unwrap()
}

/// `q_r(t) = (1.5 sin 0.3t, 1.5 cos 0.3t, −0.3t)` (§3).
fn reference() -> Circle<f64> {
    Circle::new(1.5, W_R, [0.0, 0.0], FRAC_PI_2).unwrap()
}

fn law(clip: bool) -> UnconstrainedMpc {
    UnconstrainedMpc::new(V_R, W_R, DT, Discretization::Euler, &MpcWeights::default())
        .unwrap()
        .with_box_clip(clip)
}

fn supervisor(
    clip: bool,
    settings: SupervisorSettings,
    obstacles: &[[f64; 2]],
) -> Supervisor<UnconstrainedMpc> {
    let points = obstacles.iter().map(|p| Vector2::new(p[0], p[1])).collect();
    Supervisor::new(law(clip), plant(), settings, Obstacles::Points(points)).unwrap()
}

/// A recorded closed loop: `x` has `K + 1` states, the others `K` samples.
struct Run {
    x: Vec<Vector3<f64>>,
    u: Vec<Vector2<f64>>,
    mode: Vec<u8>,
    status: Vec<ControlStatus>,
    episodes: Vec<Episode>,
}

fn run<L: TrackLaw>(sup: &mut Supervisor<L>, duration: f64) -> Run {
    let reference = reference();
    let steps = (duration / DT).round() as usize;
    let mut x = Vector3::new(-0.3, 1.2, 0.0);
    let mut out = Run { x: vec![x], u: vec![], mode: vec![], status: vec![], episodes: vec![] };
    for k in 0..steps {
        let t = k as f64 * DT;
        let Command { u, status } = sup.control(&Context::new(t, &x, &reference).with_dt(DT)).unwrap();
        x = Unicycle::arc_step(&x, &u, DT); // §2: the exact arc under a zero-order hold
        out.x.push(x);
        out.u.push(u);
        out.mode.push(sup.mode());
        out.status.push(status);
    }
    out.episodes = sup.episodes().to_vec();
    out
}

fn default_run(duration: f64) -> Run {
    run(&mut supervisor(true, SupervisorSettings::default(), &[[0.0, -1.5]]), duration)
}

/// Kanayama error (§8.1), written out here rather than taken from `error_model`.
fn error_at(x: &Vector3<f64>, t: f64) -> Vector3<f64> {
    let (xr, yr, thr) = (1.5 * (0.3 * t).sin(), 1.5 * (0.3 * t).cos(), -0.3 * t);
    let (dx, dy) = (xr - x[0], yr - x[1]);
    let (s, c) = x[2].sin_cos();
    Vector3::new(c * dx + s * dy, -s * dx + c * dy, wrap_angle(thr - x[2]))
}

fn exy(e: &Vector3<f64>) -> f64 {
    (e[0] * e[0] + e[1] * e[1]).sqrt()
}

fn d_min(run: &Run, p_o: [f64; 2]) -> f64 {
    run.x.iter().map(|x| (x[0] - p_o[0]).hypot(x[1] - p_o[1])).fold(f64::INFINITY, f64::min)
}

fn sample_of(t: f64) -> usize {
    (t / DT).round() as usize
}

#[test]
fn default_scenario_has_one_avoid_episode_ended_by_arrival() {
    let run = default_run(25.0);
    // §15 item 15: one episode, ended by arrival, at the reference times.
    assert_eq!(run.episodes.len(), 1, "{:?}", run.episodes);
    let ep = run.episodes[0];
    assert_eq!(ep.ended_by, Some(EpisodeEnd::Arrival));
    let t_arr = ep.t_end.unwrap();
    assert!((ep.t_detect - 8.84).abs() <= 0.1, "t_det = {}", ep.t_detect);
    assert!((t_arr - 12.06).abs() <= 0.3, "t_arr = {t_arr}");
    // §14 reference values: detection point, goal (scaled onto ρ* = 1.05), hand-over error, path.
    assert!((ep.p_detect - Vector2::new(0.723, -1.366)).norm() < 2e-3, "{:?}", ep.p_detect);
    assert!((ep.goal - Vector2::new(-0.529, -2.075)).norm() < 2e-3, "{:?}", ep.goal);
    assert!((ep.goal_rho - 1.05).abs() < 1e-12);
    let e = ep.e_handover.unwrap();
    assert!((e - Vector3::new(0.266, -0.742, -0.436)).norm() < 5e-3, "{e:?}");
    assert!((ep.duration().unwrap() - 3.22).abs() < 0.05);
    assert!((ep.path_length - 1.449).abs() < 0.01, "path {}", ep.path_length);
    assert_eq!(ep.samples, sample_of(t_arr) - sample_of(ep.t_detect));
    // Item 16: the safety region is never entered (reference 0.417 m).
    let dmin = d_min(&run, [0.0, -1.5]);
    assert!(dmin >= 0.35, "d_min = {dmin} (r_s = {R_S})");
    assert!((dmin - 0.4169).abs() < 2e-3 && (ep.min_distance - dmin).abs() < 0.01);
    // Item 17: converged again at T_end (reference 0.027 m, 0.023 rad).
    let e_end = error_at(run.x.last().unwrap(), 25.0);
    assert!(exy(&e_end) <= 0.05 && e_end[2].abs() <= 0.05, "e(25) = {e_end:?}");
    // ‖e_xy‖ at 5/8/15/20 s: 0.155 / 0.042 / 0.662 / 0.152 m [PROTO, explicit law].
    for (t, want) in [(5.0, 0.155), (8.0, 0.042), (15.0, 0.662), (20.0, 0.152)] {
        let got = exy(&error_at(&run.x[sample_of(t)], t));
        assert!((got - want).abs() < 5e-3, "|e_xy({t})| = {got}, spec {want}");
    }
    // Modes: AVOID exactly on [t_det, t_arr), the unconstrained TRACK law elsewhere.
    let (k_det, k_arr) = (sample_of(ep.t_detect), sample_of(t_arr));
    for (k, &m) in run.mode.iter().enumerate() {
        let want =
            if (k_det..k_arr).contains(&k) { MODE_AVOID } else { TrackSource::Unconstrained.mode_code() };
        assert_eq!(m, want, "sample {k}");
    }
    // Item 20: inputs within the physical limits; v = v_c on every AVOID sample.
    for (k, u) in run.u.iter().enumerate() {
        assert!((0.0..=0.6).contains(&u[0]) && u[1].abs() <= 1.2, "u[{k}] = {u:?}");
        if run.mode[k] == MODE_AVOID {
            assert_eq!(u[0], 0.45);
        }
    }
    // §14: TRACK v ∈ [0.394, 0.600], max |ω| = 0.585; AVOID max |ω| = 1.062, never saturated.
    let (avoid, track): (Vec<_>, Vec<_>) = run.u.iter().zip(&run.mode).partition(|(_, &m)| m == MODE_AVOID);
    let max_w = |s: &[(&Vector2<f64>, &u8)]| s.iter().map(|(u, _)| u[1].abs()).fold(0.0, f64::max);
    let v_lo = track.iter().map(|(u, _)| u[0]).fold(f64::INFINITY, f64::min);
    assert!((max_w(&avoid) - 1.062).abs() < 0.01 && max_w(&avoid) < 1.2);
    assert!((max_w(&track) - 0.585).abs() < 0.01 && (v_lo - 0.394).abs() < 0.005);
    assert!(avoid.len() == ep.samples && run.status.iter().all(|s| *s != ControlStatus::Fallback));
}

#[test]
fn box_clip_stopgap_is_closer_to_the_explicit_law_than_the_plain_unconstrained_law() {
    // The explicit law equals F_∅ e only inside CR_∅; after the hand-over e leaves CR_∅ and
    // the explicit law holds u₁ at a bound. Clipping the first block moves the unconstrained
    // law toward it: the spec's [PROTO] ‖e_xy‖ at 15 / 20 s (0.662 / 0.152 m) are matched
    // better with the clip. Detection and hand-over are the same either way.
    let plain = run(&mut supervisor(false, SupervisorSettings::default(), &[[0.0, -1.5]]), 25.0);
    let clipped = default_run(25.0);
    let dev = |r: &Run| {
        [(15.0, 0.662), (20.0, 0.152)]
            .iter()
            .map(|&(t, w)| (exy(&error_at(&r.x[sample_of(t)], t)) - w).abs())
            .sum::<f64>()
    };
    assert!(dev(&clipped) < dev(&plain), "clip {} vs plain {}", dev(&clipped), dev(&plain));
    assert_eq!(plain.episodes.len(), 1);
    assert_eq!(plain.episodes[0].t_end, clipped.episodes[0].t_end);
    assert!((plain.episodes[0].t_detect - clipped.episodes[0].t_detect).abs() < 1e-9);
}

/// The spec's laws recomputed from the recorded states, independently of the supervisor:
/// TRACK `v = v_r cos e₃ − u₁`, `ω = ω_r − u₂` (§8.3); AVOID the FIRAS field in the frozen
/// ellipse (§5.1), the well (§5.2), `θ_d = atan2 f` (§5.3), the PID with reset and zero first
/// derivative (§7); then the physical clip.
#[test]
fn every_sample_is_the_spec_law_recomputed_by_hand() {
    // Two laps: the second episode checks the PID reset at re-detection.
    let run = default_run(40.0);
    assert_eq!(run.episodes.len(), 2);
    let gain = *law(true).gain();
    let (kp, ki, kd, i_max, v_c) = (4.0, 0.2, 0.05, 0.5, 0.45);
    let (a, b, eta, xi) = (1.5625, 4.0, 0.5, 1.0);
    let p_o = Vector2::new(0.0, -1.5);
    let (mut integral, mut prev, mut theta_d) = (0.0, None::<f64>, 0.0);
    let mut avoid_samples = 0;
    for k in 0..run.u.len() {
        let (x, t) = (run.x[k], k as f64 * DT);
        let episode = run
            .episodes
            .iter()
            .find(|ep| (sample_of(ep.t_detect)..ep.t_end.map_or(usize::MAX, sample_of)).contains(&k));
        let want = if let Some(ep) = episode {
            avoid_samples += 1;
            let first = k == sample_of(ep.t_detect);
            if first {
                (integral, prev, theta_d) = (0.0, None, ep.heading); // §7: reset on entering AVOID
            }
            let p = Vector2::new(x[0], x[1]);
            // M* = R(φ*) diag(a, b) R(φ*)ᵀ, written out.
            let (s, c) = ep.heading.sin_cos();
            let r = nonholo::math::Matrix2::new(c, -s, s, c);
            let m = r * nonholo::math::Matrix2::new(a, 0.0, 0.0, b) * r.transpose();
            let rho = ((p - p_o).dot(&(m * (p - p_o)))).sqrt().max(1e-3);
            let rep = if rho <= 1.0 {
                m * (p - p_o) * (eta * (1.0 / rho - 1.0) / rho.powi(3))
            } else {
                Vector2::zeros()
            };
            let f = (ep.goal - p) * xi + rep;
            if f.norm() >= 1e-9 {
                theta_d = f[1].atan2(f[0]);
            }
            let err = wrap_angle(theta_d - x[2]);
            integral = (integral + err * DT).clamp(-i_max, i_max);
            let deriv = prev.map_or(0.0, |p: f64| wrap_angle(err - p) / DT);
            assert!(!first || deriv == 0.0, "zero derivative on the first AVOID sample");
            prev = Some(err);
            Vector2::new(v_c, kp * err + ki * integral + kd * deriv)
        } else {
            let e = error_at(&x, t);
            let u = gain * e;
            let u = Vector2::new(u[0].clamp(-0.15, 0.45), u[1].clamp(-1.5, 0.9));
            Vector2::new(V_R * e[2].cos() - u[0], W_R - u[1])
        };
        let want = Vector2::new(want[0].clamp(0.0, 0.6), want[1].clamp(-1.2, 1.2));
        assert!((run.u[k] - want).norm() < 1e-9, "sample {k} (t = {t}): {:?} vs {want:?}", run.u[k]);
    }
    assert_eq!(avoid_samples, run.episodes.iter().map(|e| e.samples).sum::<usize>());
}

#[test]
fn detection_fires_at_the_first_sample_with_the_obstacle_ahead_inside_the_ellipse() {
    let run = default_run(25.0);
    let ep = run.episodes[0];
    let (k_det, k_arr) = (sample_of(ep.t_detect), sample_of(ep.t_end.unwrap()));
    // The sensor ellipse by its semi-axes: 0.8 m along the heading, 0.5 m across.
    let sees = |x: &Vector3<f64>| {
        let (dx, dy) = (0.0 - x[0], -1.5 - x[1]);
        let (s, c) = x[2].sin_cos();
        let (along, across) = (c * dx + s * dy, -s * dx + c * dy);
        along > 0.0 && (along / 0.8).powi(2) + (across / 0.5).powi(2) <= 1.0
    };
    assert!(sees(&run.x[k_det]));
    assert!((0..k_det).all(|k| !sees(&run.x[k])), "seen before t_det");
    assert_eq!(ep.heading, run.x[k_det][2]);
    // At the hand-over the obstacle is behind (d_f > 0), so the half-plane test keeps it from
    // being re-detected; it is not seen again during the rest of the lap.
    let x = run.x[k_arr];
    assert!((0.0 - x[0]) * x[2].cos() + (-1.5 - x[1]) * x[2].sin() < 0.0);
    assert!((k_arr..run.u.len()).all(|k| !sees(&run.x[k])));
}

#[test]
fn rearms_on_the_second_lap_without_collision() {
    // 40 s, two laps: no permanent "cleared" flag, the obstacle is detected again.
    let run = default_run(40.0);
    assert_eq!(run.episodes.len(), 2, "{:?}", run.episodes);
    for ep in &run.episodes {
        assert_eq!(ep.ended_by, Some(EpisodeEnd::Arrival));
        assert!(ep.goal_rho >= 1.05 - 1e-12);
    }
    // The next-lap encounter starts at ≈ 29.7 s (§13), one reference period after the first.
    let t2 = run.episodes[1].t_detect;
    assert!((t2 - 29.7).abs() < 0.3, "second detection at {t2}");
    assert!((t2 - run.episodes[0].t_detect - 2.0 * PI / 0.3).abs() < 0.3);
    let dmin = d_min(&run, [0.0, -1.5]);
    assert!(dmin >= 0.35, "d_min over two laps = {dmin} (r_s = {R_S})");
}

#[test]
fn variants_of_section_15_item_21_stay_out_of_the_safety_region() {
    // The four other circle points (§14: d_min ∈ [0.415, 0.44]) …
    for p_o in [[1.5, 0.0], [-1.5, 0.0], [1.06, -1.06], [1.06, 1.06]] {
        let run = run(&mut supervisor(true, SupervisorSettings::default(), &[p_o]), 25.0);
        let dmin = d_min(&run, p_o);
        assert!(!run.episodes.is_empty(), "{p_o:?} never detected");
        assert!(dmin > R_S && (0.405..0.45).contains(&dmin), "{p_o:?}: d_min = {dmin}");
        assert!(run.u.iter().all(|u| (0.0..=0.6).contains(&u[0]) && u[1].abs() <= 1.2));
    }
    // … and η = 0.2 / 2.0 (§14: d_min = 0.355 / 0.485): a stronger field keeps further away.
    let mut last = 0.0;
    for (eta, want) in [(0.2, 0.355), (0.5, 0.417), (2.0, 0.485)] {
        let mut s = SupervisorSettings::default();
        s.repulsion.eta = eta;
        let dmin = d_min(&run(&mut supervisor(true, s, &[[0.0, -1.5]]), 25.0), [0.0, -1.5]);
        assert!(dmin > R_S && (dmin - want).abs() < 5e-3, "eta = {eta}: d_min = {dmin}");
        assert!(dmin > last);
        last = dmin;
    }
}

#[test]
fn timeout_ends_an_episode_after_t_apf_max() {
    let s = SupervisorSettings { avoid_timeout: 1.0, ..SupervisorSettings::default() };
    let run = run(&mut supervisor(true, s, &[[0.0, -1.5]]), 25.0);
    let ep = run.episodes[0];
    assert_eq!(ep.ended_by, Some(EpisodeEnd::Timeout));
    assert!((ep.duration().unwrap() - 1.0).abs() < 1e-9);
    assert_eq!(ep.samples, 50);
    // Back to TRACK at the timeout sample (the new mode's command at the switch sample).
    assert_ne!(run.mode[sample_of(ep.t_end.unwrap())], MODE_AVOID);
    assert!(run.episodes.iter().all(|e| e.ended_by.is_some() || e.t_detect > 23.0));
}

#[test]
fn pid_heading_error_is_wrapped_and_the_avoid_turn_rate_is_clipped() {
    // §15 item 6: θ_d = 3.1, θ = −3.1 → θ̃ = wrap(6.2) ≈ −0.083.
    let p_only = PidSettings { kp: 1.0, ki: 0.0, kd: 0.0, ..PidSettings::default() };
    let mut pid = PidHeading::<f64>::new(Unicycle::default(), p_only).unwrap();
    let w: f64 = pid.heading_command(3.1, -3.1, DT);
    assert!((w - (6.2 - 2.0 * PI)).abs() < 1e-12 && (w + 0.083).abs() < 1e-3);
    // Obstacle dead ahead at 0.5 m: the field points almost sideways, the PID asks for
    // K_p·θ̃ ≈ 5 rad/s, the physical clip gives 1.2 rad/s (status Saturated).
    let mut sup = supervisor(true, SupervisorSettings::default(), &[[0.5, 0.0]]);
    let x = Vector3::new(0.0, 0.0, 0.0);
    let cmd = sup.control(&Context::new(0.0, &x, &reference()).with_dt(DT)).unwrap();
    assert_eq!(sup.mode(), MODE_AVOID);
    let theta_d = sup.desired_heading();
    let unclipped = 4.0 * theta_d + 0.2 * theta_d * DT; // first sample: no derivative term
    assert!(unclipped > 1.2, "{unclipped}");
    assert_eq!(cmd.u, Vector2::new(0.45, 1.2));
    assert_eq!(cmd.status, ControlStatus::Saturated);
}

#[test]
fn the_nearest_detected_obstacle_starts_the_episode() {
    // Both ahead inside the ellipse: ρ_E = 0.875 for (0.7, 0), 0.539 for (0.4, 0.1).
    let mut sup = supervisor(true, SupervisorSettings::default(), &[[0.7, 0.0], [0.4, 0.1], [-0.3, 0.0]]);
    let x = Vector3::new(0.0, 0.0, 0.0);
    sup.control(&Context::new(0.0, &x, &reference()).with_dt(DT)).unwrap();
    assert_eq!(sup.episodes()[0].obstacle_index, 1);
    assert_eq!(sup.episodes()[0].obstacle, Vector2::new(0.4, 0.1));
}

#[test]
fn unconstrained_law_is_the_first_block_of_the_condensed_minimiser() {
    let law = law(false);
    // §10.3: F_∅ to the spec's five digits.
    let want = [[-0.54029, -0.07976, -0.00821], [-0.00843, -0.16236, -0.38150]];
    for (i, row) in want.iter().enumerate() {
        for (j, w) in row.iter().enumerate() {
            assert!((law.gain()[(i, j)] - w).abs() < 1e-5, "F[{i}{j}] = {}", law.gain()[(i, j)]);
        }
    }
    // The first block of −H⁻¹Fᵀx, for random x.
    let (a, b) = discretize(V_R, W_R, DT, Discretization::Euler);
    let qp = CondensedQp::new(&a, &b, &MpcWeights::default()).unwrap();
    for s in 0..50 {
        let x = Vector3::new((s as f64 * 0.7).sin(), (s as f64 * 1.3).cos(), (s as f64 * 0.4).sin());
        let full = qp.unconstrained_minimizer(&DVector::from_column_slice(x.as_slice())).unwrap();
        let (u, clipped) = law.evaluate(&x);
        assert!(!clipped && (u - Vector2::new(full[0], full[1])).norm() < 1e-12);
    }
    // §15 item 7: the linearised closed loop A + B F_∅ has moduli 0.99103, 0.99529, 0.99529.
    let cl = a + b * law.gain();
    let mut moduli: Vec<f64> = cl.complex_eigenvalues().iter().map(|z| z.norm()).collect();
    moduli.sort_by(f64::total_cmp);
    for (m, w) in moduli.iter().zip([0.99103, 0.99529, 0.99529]) {
        assert!((m - w).abs() < 1e-4, "moduli {moduli:?}");
    }
    // At e(0) = (0.3, 0.3, 0) u₁ is below its bound −0.15 (the explicit law saturates it).
    let e0 = Vector3::new(0.3, 0.3, 0.0);
    assert!(law.evaluate(&e0).0[0] < -0.15);
    let clip = law.clone().with_box_clip(true);
    let (u, clipped) = clip.evaluate(&e0);
    assert!(clipped && u[0] == -0.15 && (u[1] + 0.05125).abs() < 1e-4);
    let out = clip.clone().track(&e0, &reference().sample(0.0), &Context::new(0.0, &e0, &reference()));
    assert_eq!((out.source, out.status), (TrackSource::Unconstrained, ControlStatus::Saturated));
    // The ZOH model gives nearly the same gain.
    let zoh =
        UnconstrainedMpc::new(V_R, W_R, DT, Discretization::ZeroOrderHold, &MpcWeights::default()).unwrap();
    assert!((zoh.gain() - law.gain()).abs().max() < 1e-2);
    assert_eq!(zoh.model(), (V_R, W_R, DT));
}

#[test]
fn an_obstacle_field_gives_the_same_run_as_its_centre_points() {
    let field =
        ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 0.15 }, [0.0, -1.5])]).unwrap();
    let mut sup =
        Supervisor::new(law(true), plant(), SupervisorSettings::default(), Obstacles::Field(Arc::new(field)))
            .unwrap();
    let a = run(&mut sup, 25.0);
    let b = default_run(25.0);
    assert_eq!(a.x, b.x);
    assert_eq!(a.episodes, b.episodes);
}

#[test]
fn reset_returns_to_track_and_replays_the_same_run() {
    let mut sup = supervisor(true, SupervisorSettings::default(), &[[0.0, -1.5]]);
    let first = run(&mut sup, 25.0);
    sup.reset();
    assert!(sup.episodes().is_empty() && !sup.is_avoiding() && sup.mode() == 0);
    let second = run(&mut sup, 25.0);
    assert_eq!(first.x, second.x);
    assert_eq!(first.episodes, second.episodes);
}

#[test]
fn without_obstacles_the_supervisor_only_tracks() {
    let run = run(&mut supervisor(true, SupervisorSettings::default(), &[]), 25.0);
    assert!(run.episodes.is_empty());
    assert!(run.mode.iter().all(|&m| m == TrackSource::Unconstrained.mode_code()));
    // The tracking error decays (slow closed loop, moduli ≈ 0.995 per step: τ ≈ 4–5 s).
    let e = |t: f64| exy(&error_at(&run.x[sample_of(t)], t));
    assert!(e(25.0) < 0.01 && e(25.0) < e(15.0) && e(15.0) < e(5.0), "{} {} {}", e(5.0), e(15.0), e(25.0));
}

/// A law that fails: returns NaN.
struct Broken;
impl TrackLaw for Broken {
    fn track(&mut self, _: &Vector3<f64>, _: &RefSample<f64>, _: &Context<'_, f64, 3>) -> TrackOutput {
        TrackOutput {
            u: Vector2::new(f64::NAN, 0.0),
            source: TrackSource::FallbackQp,
            status: ControlStatus::Ok,
        }
    }
}

#[test]
fn a_failing_law_gives_the_feedforward_command_never_nan() {
    let mut sup =
        Supervisor::new(Broken, plant(), SupervisorSettings::default(), Obstacles::Points(vec![])).unwrap();
    let x = Vector3::new(-0.3, 1.2, 0.0);
    let cmd = sup.control(&Context::new(0.0, &x, &reference()).with_dt(DT)).unwrap();
    // u = 0: v = v_r cos e₃, ω = ω_r.
    assert!((cmd.u - Vector2::new(V_R, W_R)).norm() < 1e-12, "{:?}", cmd.u);
    assert_eq!(cmd.status, ControlStatus::Fallback);
    assert_eq!(sup.mode(), 1);
}

#[test]
fn bad_settings_and_states_are_typed_errors_naming_the_field() {
    let field = |r: nonholo::error::Result<Supervisor<UnconstrainedMpc>>| match r {
        Err(Error::InvalidParameter { field, .. } | Error::NonFinite { field }) => field,
        Err(e) => panic!("{e:?}"),
        Ok(_) => panic!("accepted"),
    };
    let make = |s: SupervisorSettings| Supervisor::new(law(true), plant(), s, Obstacles::Points(vec![]));
    let d = SupervisorSettings::default();
    let mut s = d;
    s.goal.rho_g = 0.9;
    assert_eq!(field(make(s)), "rho_g");
    assert_eq!(field(make(SupervisorSettings { arrival_tolerance: 0.0, ..d })), "arrival_tolerance");
    assert_eq!(field(make(SupervisorSettings { avoid_timeout: f64::NAN, ..d })), "avoid_timeout");
    assert_eq!(field(make(SupervisorSettings { safety_radius: -0.1, ..d })), "safety_radius");
    let mut s = d;
    s.pid.speed = 0.0;
    assert_eq!(field(make(s)), "speed");
    let mut s = d;
    s.repulsion.eta = -1.0;
    assert_eq!(field(make(s)), "eta");
    let nan = Obstacles::Points(vec![Vector2::new(f64::NAN, 0.0)]);
    assert_eq!(field(Supervisor::new(law(true), plant(), d, nan)), "obstacles");
    // Laws.
    let w = MpcWeights { horizon: 0, ..MpcWeights::default() };
    let e = UnconstrainedMpc::new(V_R, W_R, DT, Discretization::Euler, &w).unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { field: "horizon", .. }));
    let e = UnconstrainedMpc::new(V_R, W_R, 0.0, Discretization::Euler, &MpcWeights::default()).unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { field: "period", .. }));
    let e =
        UnconstrainedMpc::new(f64::NAN, W_R, DT, Discretization::Euler, &MpcWeights::default()).unwrap_err();
    assert_eq!(e, Error::NonFinite { field: "v_r" });
    // States and periods.
    let mut sup = make(d).unwrap();
    let bad = Vector3::new(f64::NAN, 0.0, 0.0);
    let r = sup.control(&Context::new(0.0, &bad, &reference()).with_dt(DT));
    assert_eq!(r.unwrap_err(), Error::NonFinite { field: "state" });
    let ok = Vector3::new(0.0, 1.0, 0.0);
    let r = sup.control(&Context::new(0.0, &ok, &reference()).with_dt(0.0));
    assert!(matches!(r, Err(Error::InvalidParameter { field: "dt", .. })));
}
