//! Formation §18 unit items 1–4 and 6, and closed-loop checks of the model.

use super::*;
use crate::models::DiffDrive;
use alloc::vec::Vec;

const STARTS: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [-1.4, 0.5, -0.3], [-1.3, -0.7, 0.4]];

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn item1_kinematics() {
    let model = FormationModel::corridor(FormationParams::spec(TtcKind::Npi)).unwrap();
    let (v, w) = model.body_speed([10.0, 10.0]);
    assert!(close(v, 0.25, 1e-15) && w == 0.0);
    // ω_D = −ω_L = 10: v = 0, ω = 20 r_w/(2b) = 4.1667.
    let (v, w) = model.body_speed([10.0, -10.0]);
    assert!(v == 0.0 && close(w, 20.0 * 0.025 / 0.12, 1e-12) && close(w, 4.1667, 1e-4));
    // The same map as the core's differential drive (wheels [ω_R, ω_L]).
    let dd = DiffDrive::new(0.025, 0.06, 27.0).unwrap();
    let back = dd.body_velocity(&crate::math::Vector2::new(7.0, -3.0));
    let (v, w) = model.body_speed([7.0, -3.0]);
    assert!(close(back[0], v, 1e-15) && close(back[1], w, 1e-12));
}

#[test]
fn item2_filter_step() {
    let g = filter_gain(0.01, 0.2);
    let mut w = 0.0;
    for _ in 0..20 {
        w += g * (10.0 - w);
        assert!(w <= 10.0);
    }
    assert!(close(w, 6.32, 0.05), "{w}");
    // Exactly 10(1 − e^{−1}).
    assert!(close(w, 10.0 * (1.0 - (-1.0f64).exp()), 1e-12));
    assert_eq!(filter_gain(0.01, 0.0), 1.0);
}

/// A history of a leader driven along `poses`.
fn history_of(poses: &[[f64; 3]]) -> PathHistory {
    let mut h = PathHistory::new(poses[0], 10.0, poses.len());
    for &p in &poses[1..] {
        h.push(p);
    }
    h
}

#[test]
fn item3_virtual_follower_on_a_line() {
    let th = 0.3f64;
    let poses: Vec<[f64; 3]> = (0..=300)
        .map(|k| {
            let s = 0.01 * k as f64;
            [1.0 + s * th.cos(), -2.0 + s * th.sin(), th]
        })
        .collect();
    let h = history_of(&poses);
    let (p, q) = (0.8, 0.4);
    let v = h.virtual_pose(p, q, 0.0);
    let last = poses[poses.len() - 1];
    let (hx, hy) = (th.cos(), th.sin());
    let expect = [last[0] - p * hx - q * hy, last[1] - p * hy + q * hx];
    assert!(close(v[0], expect[0], 1e-12) && close(v[1], expect[1], 1e-12), "{v:?} {expect:?}");
    assert!(close(v[2], th, 1e-12));
}

#[test]
fn item3_virtual_follower_on_a_circle() {
    // CCW circle of radius 1 about the origin, starting at (1, 0) heading +y.
    let poses: Vec<[f64; 3]> = (0..=4000)
        .map(|k| {
            let a = 0.001 * k as f64;
            [a.cos(), a.sin(), crate::math::wrap_angle(a + core::f64::consts::FRAC_PI_2)]
        })
        .collect();
    let h = history_of(&poses);
    let a_now = 4.0;
    for (q, radius) in [(0.4, 0.6), (-0.4, 1.4)] {
        let v = h.virtual_pose(0.8, q, 0.0);
        let r = v[0].hypot(v[1]);
        // The arc length is the chords' sum (1 − 4e-8 of the arc): the lag is 0.8 rad to 1e-6.
        let lag = a_now - v[1].atan2(v[0]).rem_euclid(core::f64::consts::TAU);
        assert!(close(r, radius, 1e-6), "{r}");
        assert!(close(lag, 0.8, 1e-6), "{lag}");
    }
}

#[test]
fn item3_start_up_extrapolation_and_jump_bound() {
    let start = [0.5, 0.2, 0.7];
    let h = history_of(&[start, [0.5 + 0.1 * 0.7f64.cos(), 0.2 + 0.1 * 0.7f64.sin(), 0.7]]);
    // s_L = 0.1 < p = 0.8: 0.7 m behind the start along its heading.
    let v = h.virtual_pose(0.8, 0.0, 0.0);
    assert!(close(v[0], 0.5 - 0.7 * 0.7f64.cos(), 1e-12) && close(v[1], 0.2 - 0.7 * 0.7f64.sin(), 1e-12));
    assert_eq!(v[2], 0.7);
    // Along a closed loop of the FLC leader, the virtual follower jumps by at most
    // v_max T_s + |q| |Δθ_L| per step (+1e-9).
    let model = FormationModel::corridor(FormationParams::spec(TtcKind::Flc)).unwrap();
    let mut state = model.start(&STARTS, 2000).unwrap();
    let mut out = [RobotStep::default(); 3];
    let mut prev: Option<[f64; 3]> = None;
    for _ in 0..2000 {
        model.step(&mut state, None, &mut out);
        let (v_max, _) = model.body_speed([15.0, 15.0]);
        if let Some(prev_target) = prev {
            let jump = (out[1].target[0] - prev_target[0]).hypot(out[1].target[1] - prev_target[1]);
            let dth = crate::math::wrap_angle(out[1].target[2] - prev_target[2]).abs();
            assert!(jump <= v_max * 0.01 + 0.4 * dth + 1e-9, "jump {jump}");
        }
        prev = Some(out[1].target);
    }
}

#[test]
fn item4_blend_weights() {
    let flc = RobotGains::spec(TtcKind::Flc, Role::Follower, NpiWeights::Consistent, 0.025).blend;
    let [k1, k2, k3] = blend_weights(&flc, 0.2, 1.0, false);
    assert!(close(k1, 0.7, 1e-12) && close(k2, 0.3, 1e-12) && k3 == 0.0, "{k1} {k2} {k3}");
    for blend in [flc, RobotGains::spec(TtcKind::Npi, Role::Follower, NpiWeights::Consistent, 0.025).blend] {
        let at = |d_to: f64, d_tv: f64| blend_weights(&blend, d_to, d_tv, false);
        assert!(close(at(0.0, 5.0)[0], blend.k1_min, 1e-15));
        assert!(close(at(5.0, 0.0)[0], blend.k1_min, 1e-15));
        assert_eq!(at(blend.d_ko, blend.d_kv)[0], 1.0);
        assert!(close(at(0.0, 5.0)[1], blend.k2_max, 1e-15) && at(blend.d_ko, 5.0)[1] == 0.0);
        assert!(close(at(5.0, 0.0)[2], blend.k3_max, 1e-15) && at(5.0, blend.d_kv)[2] == 0.0);
        // Continuous and monotonic on a fine grid.
        let mut last = at(0.0, 0.0);
        for k in 1..=2000 {
            let d = 1e-3 * k as f64;
            let w = at(d, d);
            assert!(w[0] >= last[0] && w[1] <= last[1] && w[2] <= last[2]);
            assert!((w[0] - last[0]).abs() < 0.01 && (w[1] - last[1]).abs() < 0.01);
            last = w;
        }
        // Negative clearances clamp to 0; infinite ones leave the TTC alone.
        assert_eq!(at(-1.0, -1.0), at(0.0, 0.0));
        assert_eq!(at(f64::INFINITY, f64::INFINITY), [1.0, 0.0, 0.0]);
    }
    // The leader: no vehicle term.
    assert_eq!(blend_weights(&flc, 5.0, 0.0, true), [1.0, 0.0, 0.0]);
}

#[test]
fn item6_priority_geometry() {
    let rule = PriorityParams::default();
    let a = [0.0, 0.0, 0.0];
    let bb = [0.4, -0.2, core::f64::consts::FRAC_PI_2];
    let hi = [1.0, 0.0];
    let hj = [bb[2].cos(), bb[2].sin()];
    let (si, sj) = heading_crossing(hi, [0.0, 0.0], hj, [0.4, -0.2]).unwrap();
    assert!(close(si, 0.4, 1e-12) && close(sj, 0.2, 1e-12));
    let clearance = 0.4f64.hypot(0.2) - 0.12;
    assert!(close(clearance, 0.327, 1e-3));
    // B is closer to the crossing: A (robot 1) yields, B (robot 2) does not.
    assert!(yields_to(&rule, 0.06, 1, a, 2, bb, false));
    assert!(!yields_to(&rule, 0.06, 2, bb, 1, a, false));
    // Headings swapped: A's line (now π/2 from the origin) and B's (0 from (0.4, −0.2)) cross
    // behind B: no conflict.
    let a2 = [0.0, 0.0, core::f64::consts::FRAC_PI_2];
    let b2 = [0.4, -0.2, 0.0];
    assert!(!yields_to(&rule, 0.06, 1, a2, 2, b2, false) && !yields_to(&rule, 0.06, 2, b2, 1, a2, false));
    // Parallel headings: no stop.
    assert!(!yields_to(&rule, 0.06, 1, a, 2, [0.4, -0.2, 0.0], false));
    // The leader never yields: in the model only followers are tested, so a follower in
    // conflict with the leader yields only when farther.
    let model = FormationModel::corridor(FormationParams::spec(TtcKind::Flc)).unwrap();
    let mut state = model.start(&[a, bb, [5.0, 5.0, 0.0]], 10).unwrap();
    let mut out = [RobotStep::default(); 3];
    model.step(&mut state, None, &mut out);
    assert!(!out[0].stopped && !out[1].stopped);
    let mut state = model.start(&[bb, a, [5.0, 5.0, 0.0]], 10).unwrap();
    model.step(&mut state, None, &mut out);
    assert!(!out[0].stopped && out[1].stopped && out[1].command == [0.0, 0.0]);
}

#[test]
fn plan_is_the_spec_course() {
    let plan = ArcPlan::corridor_course();
    let knots = [
        (6.0, [1.5, 0.0, 0.0]),
        (10.0, [2.3967, -0.3791, -0.8]),
        (14.0, [3.0934, -1.0965, -0.8]),
        (18.0, [3.9901, -1.4756, 0.0]),
        (26.0, [5.9901, -1.4756, 0.0]),
        (30.0, [6.8868, -1.0965, 0.8]),
        (33.0, [7.4093, -0.5585, 0.8]),
        (37.0, [8.3060, -0.1793, 0.0]),
        (40.0, [9.0560, -0.1793, 0.0]),
    ];
    for (t, [x, y, th]) in knots {
        let p = plan.pose(t);
        assert!(close(p[0], x, 1e-4) && close(p[1], y, 1e-4) && close(p[2], th, 1e-12), "{t}: {p:?}");
    }
    // The velocity is the derivative of the pose (central differences).
    for k in 1..400 {
        let t = 0.1 * k as f64 + 0.03;
        let (a, b) = (plan.pose(t - 1e-6), plan.pose(t + 1e-6));
        let s = crate::reference::Reference::sample(&plan, t);
        assert!(close((b[0] - a[0]) / 2e-6, s.vel[0], 1e-6) && close((b[1] - a[1]) / 2e-6, s.vel[1], 1e-6));
    }
    assert!(ArcPlan::new([0.0; 3], 0.25, &[(0.0, 0.1)]).is_err());
    assert!(ArcPlan::new([0.0; 3], -1.0, &[]).is_err());
    assert!(ArcPlan::new([0.0; 3], 0.25, &[(1.0, 0.1); 33]).is_err());
}

#[test]
fn params_are_validated() {
    let mut p = FormationParams::spec(TtcKind::Npi);
    assert!(p.validate().is_ok());
    p.followers.pop();
    assert!(FormationModel::corridor(p).is_err());
    let mut p = FormationParams::spec(TtcKind::Pn);
    p.dt = f64::NAN;
    assert!(FormationModel::corridor(p).is_err());
    let mut p = FormationParams::spec(TtcKind::Flc);
    p.robots[1].blend.k1_min = 1.5;
    assert!(FormationModel::corridor(p).is_err());
    let model = FormationModel::corridor(FormationParams::spec(TtcKind::Flc)).unwrap();
    assert!(model.start(&STARTS[..2], 10).is_err());
    assert!(model.start(&[[f64::NAN, 0.0, 0.0], STARTS[1], STARTS[2]], 10).is_err());
}

/// Runs a spec formation for `steps` and returns per robot the max error for t ≥ 10 s.
fn settled_error(kind: TtcKind, steps: usize) -> [f64; 3] {
    let model = FormationModel::corridor(FormationParams::spec(kind)).unwrap();
    let mut state = model.start(&STARTS, steps).unwrap();
    let mut out = [RobotStep::default(); 3];
    let mut worst = [0.0f64; 3];
    for k in 0..steps {
        let poses: Vec<[f64; 3]> = state.robots.iter().map(|r| r.pose).collect();
        model.step(&mut state, None, &mut out);
        if k >= 1000 {
            for i in 0..3 {
                let e = (out[i].target[0] - poses[i][0]).hypot(out[i].target[1] - poses[i][1]);
                worst[i] = worst[i].max(e);
            }
        }
        for r in &out {
            assert!(r.command.iter().all(|w| w.is_finite()));
        }
    }
    worst
}

#[test]
fn every_ttc_settles_without_obstacles() {
    for kind in TtcKind::ALL {
        let worst = settled_error(kind, 4000);
        let bound = if kind == TtcKind::Flc { 0.15 } else { 0.5 };
        assert!(worst.iter().all(|&e| e <= bound), "{kind:?}: {worst:?}");
    }
}

#[test]
fn crossing_rule_geometry() {
    let rule = CrossingParams::default();
    let b = 0.06;
    // An obstacle (r = 0.2) at (0, −0.8) moving +y at 0.2 m/s (its front reaches y = 0 in
    // 2.45 s, within the 3 s horizon): its band is |x| < 0.31.
    let (centre, v, r) = ([0.0, -0.8], [0.0, 0.2], 0.2);
    // A robot at (−0.5, 0) heading +x enters the band 0.19 m ahead: it yields.
    assert_eq!(crossing(&rule, [-0.5, 0.0, 0.0], b, centre, v, r), Crossing::Yield);
    // Far from the band (entry 0.69 m > reach 0.3): clear.
    assert_eq!(crossing(&rule, [-1.0, 0.0, 0.0], b, centre, v, r), Crossing::Clear);
    // Heading away from the band: clear.
    assert_eq!(crossing(&rule, [-0.5, 0.0, core::f64::consts::PI], b, centre, v, r), Crossing::Clear);
    // Inside the band, nearer its +x edge: drive forwards (heading +x) or backwards (−x).
    assert_eq!(crossing(&rule, [0.1, 0.0, 0.0], b, centre, v, r), Crossing::Escape(1.0));
    assert_eq!(crossing(&rule, [0.1, 0.0, core::f64::consts::PI], b, centre, v, r), Crossing::Escape(-1.0));
    // Inside but moving along the obstacle's line (cannot leave by driving): clear.
    assert_eq!(crossing(&rule, [0.1, 0.0, core::f64::consts::FRAC_PI_2], b, centre, v, r), Crossing::Clear);
    // The obstacle already past the robot, or static, or too far in time: clear.
    assert_eq!(crossing(&rule, [0.1, -2.0, 0.0], b, centre, v, r), Crossing::Clear);
    assert_eq!(crossing(&rule, [0.1, 0.0, 0.0], b, centre, [0.0, 0.0], r), Crossing::Clear);
    assert_eq!(crossing(&rule, [0.1, 0.0, 0.0], b, [0.0, -3.0], v, r), Crossing::Clear);
    assert!(CrossingParams { escape: 2.0, ..rule }.validate().is_err());
}

#[test]
fn the_relative_bearing_is_the_wrapped_line_of_sight_angle() {
    use crate::math::{wrap_angle, Real, SplitMix64};
    let mut g = SplitMix64::new(23);
    for _ in 0..100_000 {
        let th = g.range(-10.0, 10.0);
        let d = [g.range(-5.0, 5.0), g.range(-5.0, 5.0)];
        let (s, c) = th.sincos();
        let ours = relative_bearing([c, s], d);
        let spec = wrap_angle(d[1].atan2(d[0]) - th);
        assert!(ours > -core::f64::consts::PI && ours <= core::f64::consts::PI);
        // The same angle; near ±π the two may sit on either side of the cut.
        let gap = wrap_angle(ours - spec).abs();
        assert!(gap < 1e-14, "θ {th}, d {d:?}: {ours} vs {spec}");
        assert_eq!(bearing([0.0, 0.0, th], d), ours);
    }
    // Behind on the cut, and no direction at all.
    assert_eq!(relative_bearing([1.0, 0.0], [-1.0, -0.0]), core::f64::consts::PI);
    assert_eq!(relative_bearing([1.0, 0.0], [-1.0, 0.0]), core::f64::consts::PI);
    assert_eq!(relative_bearing([0.6, 0.8], [0.0, 0.0]), 0.0);
}
