//! Obstacles in scenario files and the simulator's collision monitoring.

use nonholo_sim::scenario::Scenario;

const BASE: &str = r#"
name = "t"
description = "d"
dt = 0.01
duration = 12.0
robot_radius = 0.1
[plant]
model = "unicycle"
[reference]
kind = "circle"
radius = 2.0
omega = 0.5
[[controllers]]
name = "FL"
kind = "feedback_linearization"
[initial]
states = [[2.0, 0.0, 1.57], [0.0, 0.0, 0.0]]
"#;

fn with(obstacles: &str) -> String {
    format!("{BASE}\n{obstacles}")
}

fn error_of(obstacles: &str) -> String {
    Scenario::from_toml_str(&with(obstacles)).unwrap_err().to_string()
}

#[test]
fn bad_obstacles_are_reported_under_their_path() {
    let circle = |r: &str| {
        format!("[[obstacles]]\nshape = {{ kind = \"circle\", radius = {r} }}\nmotion = {{ kind = \"static\", position = [5.0, 5.0] }}")
    };
    assert_eq!(error_of(&circle("-1.0")), "obstacles[0].shape.radius: must be > 0");
    assert_eq!(error_of(&circle("nan")), "obstacles[0].shape.radius: must be finite (got NaN or infinity)");
    let e = error_of(
        "[[obstacles]]\nshape = { kind = \"polygon\", vertices = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 2.0], [0.0, 2.0]] }\nmotion = { kind = \"static\", position = [5.0, 5.0] }",
    );
    assert!(e.starts_with("obstacles[0].shape.vertices: the polygon is not convex"), "{e}");
    let e = error_of("[[obstacles]]\nshape = { kind = \"polygon\", vertices = [[0.0, 0.0], [1.0, 0.0]] }\nmotion = { kind = \"static\", position = [5.0, 5.0] }");
    assert!(e.starts_with("obstacles[0].shape.vertices: a polygon needs at least 3 points"), "{e}");
    let e = error_of("[[obstacles]]\nshape = { kind = \"circle\", radius = 1.0 }\nmotion = { kind = \"waypoints\", times = [0.0, 2.0, 1.0], positions = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]] }");
    assert_eq!(e, "obstacles[0].motion.times: must be strictly increasing");
    let e = error_of("[[obstacles]]\nshape = { kind = \"circle\", radius = 1.0 }");
    assert_eq!(e, "obstacles[0].motion: required field is missing");
    let e = error_of("[[obstacles]]\nshape = { kind = \"hexagon\", radius = 1.0 }\nmotion = { kind = \"static\", position = [5.0, 5.0] }");
    assert!(e.starts_with("obstacles[0].shape.kind"), "{e}");
    let e = error_of("[[obstacles]]\nshape = { kind = \"circle\", radius = 1.0 }\nmotion = { kind = \"static\", position = [5.0, 5.0] }\ncolour = \"red\"");
    assert!(e.starts_with("obstacles[0].colour"), "{e}");
    let e = error_of("[[obstacles]]\nshape = { kind = \"circle\", radius = 1.0 }\nmotion = { kind = \"along_reference\", reference = { kind = \"circle\", radius = -2.0, omega = 1.0 } }");
    assert_eq!(e, "obstacles[0].motion.reference.radius: must be > 0");
    let bad_radius = BASE.replace("robot_radius = 0.1", "robot_radius = -0.1");
    assert_eq!(Scenario::from_toml_str(&bad_radius).unwrap_err().to_string(), "robot_radius: must be >= 0");
}

#[test]
fn min_clearance_matches_an_independent_computation_and_collisions_are_counted() {
    // A static circle of radius 0.5 at (0, 2.3): the robots pass through it on their way round.
    let src = with("[[obstacles]]\nshape = { kind = \"circle\", radius = 0.5 }\nmotion = { kind = \"static\", position = [0.0, 2.3] }");
    let result = Scenario::from_toml_str(&src).unwrap().run().unwrap();
    let traj = result.trajectory("FL").unwrap();
    for robot in 0..2 {
        let m = result.metrics("FL", robot).unwrap();
        let (x, y) = (traj.state_series(robot, 0), traj.state_series(robot, 1));
        let gaps: Vec<f64> =
            x.iter().zip(&y).map(|(x, y)| (x * x + (y - 2.3) * (y - 2.3)).sqrt() - 0.5 - 0.1).collect();
        let want_min = gaps.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            (m["min_clearance"] - want_min).abs() < 1e-12,
            "robot {robot}: {} vs {want_min}",
            m["min_clearance"]
        );
        // Onsets: samples where the gap drops to ≤ 0 from > 0 (or starts there).
        let onsets = (0..gaps.len()).filter(|&k| gaps[k] <= 0.0 && (k == 0 || gaps[k - 1] > 0.0)).count();
        let in_contact = gaps.iter().filter(|g| **g <= 0.0).count();
        assert!(onsets >= 1, "robot {robot} should hit the obstacle on the path");
        assert_eq!(m["collisions"], onsets as f64);
        assert!((m["time_in_collision"] - in_contact as f64 * 0.01).abs() < 1e-12);
    }
    let contacts = traj.contacts.as_ref().unwrap();
    assert!(!contacts.events.is_empty());
    // Every step is recorded here (stride 1), so event steps index the samples.
    assert!(contacts.events.iter().all(|e| e.step < traj.t.len() && (e.time - traj.t[e.step]).abs() < 1e-12));
    assert_eq!(contacts.clearance.len(), traj.t.len() * 2);
    for robot in 0..2 {
        let recorded =
            (0..traj.t.len()).map(|k| contacts.clearance[k * 2 + robot]).fold(f64::INFINITY, f64::min);
        assert_eq!(recorded, contacts.min_clearance[robot]);
    }
}

#[test]
fn obstacle_free_runs_report_infinite_clearance_and_no_collisions() {
    let result = Scenario::from_toml_str(BASE).unwrap().run().unwrap();
    let m = result.metrics("FL", 0).unwrap();
    assert_eq!(m["min_clearance"], f64::INFINITY);
    assert_eq!(m["collisions"], 0.0);
    assert_eq!(m["time_in_collision"], 0.0);
}

#[test]
fn the_builtin_obstacle_course_is_collision_free() {
    let result = Scenario::builtin("unicycle-obstacles").unwrap().run().unwrap();
    assert_eq!(result.obstacles.len(), 6);
    let events = &result.trajectory("FL").unwrap().contacts.as_ref().unwrap().events;
    for run in &result.runs {
        assert_eq!(run.metrics["collisions"], 0.0, "robot {}: {events:?}", run.robot);
        assert!(run.metrics["min_clearance"] > 0.05, "robot {}: {}", run.robot, run.metrics["min_clearance"]);
        assert!(run.metrics["final_error"] < 1e-3);
    }
}

/// The NMPC benchmark course as a scenario (`unicycle-nmpc-course`): the NMPC and its
/// real-time iteration keep the disc's 0.1 m margin from every start, no fallback step.
#[test]
fn the_nmpc_course_scenario_keeps_the_margin_from_every_start() {
    let res = Scenario::builtin("unicycle-nmpc-course").unwrap().run().unwrap();
    for r in res.runs.iter().filter(|r| r.controller.starts_with("NMPC")) {
        let m = &r.metrics;
        assert_eq!(m["collisions"], 0.0, "{}/{}", r.controller, r.robot);
        assert!(m["min_clearance"] >= 0.1 - 1e-3, "{}/{}: {}", r.controller, r.robot, m["min_clearance"]);
    }
    for (label, traj) in res.trajectories.iter().filter(|(l, _)| l.starts_with("NMPC")) {
        assert!(traj.status.iter().all(|&s| s <= 1), "{label}: a fallback or softened step");
    }
}
