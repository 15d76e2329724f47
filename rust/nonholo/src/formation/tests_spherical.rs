//! The spherical-robot formation (\[N\]): no contact on the corridor course, the sanity check
//! that it needs its avoidance, the supervisor's convoy, the reference governor, determinism
//! and the typed errors.

use super::*;
use crate::models::{SphericalModel, SphericalParams, SphericalRobot};
use crate::obstacles::{Obstacle, ObstacleField, Shape};
use alloc::sync::Arc;
use alloc::vec::Vec;

const STARTS: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [-1.4, 0.5, -0.3], [-1.3, -0.7, 0.4]];
const STEPS: usize = 4000;

/// Obstacles 1–3 of formation §14 (the corridor course).
fn corridor() -> Arc<ObstacleField> {
    let c = |r: f64, x: f64, y: f64| Obstacle::fixed(Shape::Circle { radius: r }, [x, y]);
    Arc::new(
        ObstacleField::new([c(0.25, 1.75, -1.0), c(0.3, 5.4, -2.1), c(0.3, 5.4, -0.85)].to_vec()).unwrap(),
    )
}

fn model(params: SphericalFormationParams) -> SphericalFormationModel {
    SphericalFormationModel::new(params, ArcPlan::corridor_course(), corridor()).unwrap()
}

/// What a run shows, per robot.
#[derive(Debug, Default, Clone, Copy)]
struct Seen {
    /// Minimum clearance to another robot, from the poses (`‖Δp‖ − 2R`).
    robot: f64,
    /// Minimum clearance to an obstacle (signed distance of the disc).
    obstacle: f64,
    /// Max `‖target − p‖` after 10 s.
    settled: f64,
    /// Max centre speed.
    speed: f64,
    /// Steps held by the priority rule.
    stops: u32,
}

fn run(model: &SphericalFormationModel) -> (Vec<Seen>, Vec<Slot>, SphericalFormationState) {
    let radius = model.radius();
    let mut state = model.start(&STARTS, STEPS).unwrap();
    let mut out = [RobotStep::default(); 3];
    let mut seen = [Seen { robot: f64::INFINITY, obstacle: f64::INFINITY, ..Seen::default() }; 3];
    let mut convoy = Vec::new();
    for k in 0..STEPS {
        let poses: Vec<[f64; 3]> = (0..3).map(|i| model.pose(&state, i)).collect();
        let t = model.time(k as u64);
        model.step(&mut state, &mut out);
        for i in 0..3 {
            let s = &mut seen[i];
            for (_, o) in poses.iter().enumerate().filter(|&(j, _)| j != i) {
                let d = ((o[0] - poses[i][0]).powi(2) + (o[1] - poses[i][1]).powi(2)).sqrt() - 2.0 * radius;
                s.robot = s.robot.min(d);
            }
            let p = crate::math::Vector2::new(poses[i][0], poses[i][1]);
            s.obstacle = s.obstacle.min(model.field().signed_distance(&p, radius, t));
            if t >= 10.0 {
                let e = ((out[i].target[0] - poses[i][0]).powi(2) + (out[i].target[1] - poses[i][1]).powi(2))
                    .sqrt();
                s.settled = s.settled.max(e);
            }
            let z = &state.robots[i].z;
            s.speed = s.speed.max(radius * z[5].hypot(z[6]));
            s.stops += u32::from(out[i].stopped);
        }
        if k % 50 == 0 {
            convoy.extend(state.slots.iter().copied());
        }
    }
    (seen.to_vec(), convoy, state)
}

#[test]
fn corridor_course_without_contact() {
    let m = model(SphericalFormationParams::default());
    let (seen, slots, _) = run(&m);
    for (i, s) in seen.iter().enumerate() {
        assert!(s.robot > 0.05, "robot {i} touched another robot: {s:?}");
        assert!(s.obstacle > 0.05, "robot {i} touched an obstacle: {s:?}");
        // Settled: leader within 3 cm of the plan, followers within 10 cm of their slots.
        let bound = if i == 0 { 0.03 } else { 0.1 };
        assert!(s.settled < bound, "robot {i}: {s:?}");
        // The governor: demand ≤ max_error/h + v_ref (+ the repulsions) = 0.75 m/s.
        assert!(s.speed < 0.9, "robot {i}: {s:?}");
    }
    // The followers' start-up paths cross: the priority rule holds one of them.
    assert!(seen[1].stops + seen[2].stops > 0);
    // Both followers close into the convoy in the corridor (t ≈ 25–30 s) and are back in
    // formation by 35 s.
    let at = |t: f64| &slots[(t / 0.5) as usize * 2..][..2];
    assert!(at(27.5).iter().all(|s| s.q.abs() <= 1e-9 && s.convoy), "{:?}", at(27.5));
    assert!(at(35.0).iter().all(|s| s.q == s.q0 && s.p == s.p0 && !s.convoy), "{:?}", at(35.0));
}

#[test]
fn without_vehicle_avoidance_the_followers_collide() {
    let mut p = SphericalFormationParams { vac: false, ..Default::default() };
    p.priority.enabled = false;
    let (seen, _, _) = run(&model(p));
    assert!(seen[1].robot < 0.0 && seen[2].robot < 0.0, "{seen:?}");
}

#[test]
fn runs_are_bit_identical() {
    let m = model(SphericalFormationParams::default());
    let (_, _, a) = run(&m);
    let (_, _, b) = run(&m);
    assert_eq!(a, b);
}

#[test]
fn open_course_settles_on_the_slots() {
    let m = SphericalFormationModel::new(
        SphericalFormationParams::default(),
        ArcPlan::corridor_course(),
        Arc::new(ObstacleField::new(Vec::new()).unwrap()),
    )
    .unwrap();
    let (seen, _, _) = run(&m);
    for s in &seen {
        assert!(s.robot > 0.05 && s.obstacle == f64::INFINITY, "{s:?}");
        assert!(s.settled < 0.02, "{s:?}");
    }
}

#[test]
fn bad_parameters_are_typed_errors() {
    let field = corridor();
    let build = |p: SphericalFormationParams| {
        SphericalFormationModel::new(p, ArcPlan::corridor_course(), field.clone())
    };
    let p = SphericalFormationParams {
        robot: SphericalRobot::new(SphericalModel::Lean, SphericalParams::default()).unwrap(),
        ..Default::default()
    };
    assert!(matches!(build(p), Err(crate::error::Error::Unsupported { .. })));
    for (field, edit) in [
        (
            "max_error",
            (|p: &mut SphericalFormationParams| p.max_error = 0.0) as fn(&mut SphericalFormationParams),
        ),
        ("max_error", |p| p.max_error = f64::NAN),
        ("dt", |p| p.dt = 2.0),
        ("followers", |p| p.followers[0][0] = -1.0),
        ("horizon", |p| p.law.horizon = 0.0),
        ("gains", |p| p.torque.gains[0] = -1.0),
        ("sigma", |p| p.vehicle_repulsion.sigma = 0.0),
    ] {
        let mut p = SphericalFormationParams::default();
        edit(&mut p);
        match build(p) {
            Err(
                crate::error::Error::InvalidParameter { field: f, .. }
                | crate::error::Error::NonFinite { field: f },
            ) => {
                assert_eq!(f, field)
            }
            other => panic!("{field}: {other:?}"),
        }
    }
    let m = model(SphericalFormationParams::default());
    assert!(m.start(&STARTS[..2], 10).is_err());
    assert!(m.start(&[[0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0], [1.0, 1.0, 0.0]], 10).is_err());
}
