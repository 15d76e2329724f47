//! `kind = "mpc_apf"` in scenario files and the built-in `mpc-apf-circle` (spec `mpc-apf.md`
//! §13): it parses, runs through the simulator without collision, reproduces the supervisor's
//! episode, and bad fields are refused with the field named.

use std::sync::Arc;

use nonholo::control::Controller;
use nonholo::math::Vector3;
use nonholo::obstacles::{Obstacle, ObstacleField, Shape};
use nonholo_mpc::condensed::MpcWeights;
use nonholo_mpc::supervisor::{EpisodeEnd, MpcApfSettings, SupervisorSettings, TrackLawKind, MODE_AVOID};
use nonholo_sim::scenario::Scenario;
use nonholo_sim::system::{BuiltController, BuiltPlant, ControllerSpec, PlanarController};
use nonholo_sim::Simulator;

/// The spec's scenario with every `mpc_apf` field left at its default.
const MINIMAL: &str = r#"
name = "mpc-apf-minimal"
description = "defaults"
dt = 0.02
duration = 25.0
integrator = "exact"
robot_radius = 0.15

[plant]
model = "unicycle"
v_min = 0.0
v_max = 0.6
omega_max = 1.2

[reference]
kind = "circle"
radius = 1.5
omega = -0.3
phase = 1.5707963267948966

[[controllers]]
kind = "mpc_apf"

[initial]
states = [[-0.3, 1.2, 0.0]]

[[obstacles]]
shape = { kind = "circle", radius = 0.15 }
motion = { kind = "static", position = [0.0, -1.5] }
"#;

#[test]
fn builtin_runs_without_collision_and_converges() {
    let sc = Scenario::builtin("mpc-apf-circle").unwrap();
    assert_eq!((sc.dt, sc.duration, sc.integrator.name()), (0.02, 25.0, "exact"));
    let result = sc.run().unwrap();
    assert_eq!(result.runs.len(), 3);
    for run in &result.runs {
        let m = &run.metrics;
        assert_eq!(run.kind, "mpc_apf");
        assert_eq!(m["collisions"], 0.0, "robot {}", run.robot);
        assert_eq!(m["halted"], 0.0);
        // Clearance = ‖p − p_o‖ − r_s: d_min ≥ 0.35 m (the spec's start: 0.417 m, §14).
        assert!(m["min_clearance"] >= 0.05, "robot {}: {}", run.robot, m["min_clearance"]);
        assert!(m["max_v"] <= 0.6 && m["max_omega"] <= 1.2);
        assert!(m["final_error"] <= 0.05, "robot {}: {}", run.robot, m["final_error"]);
    }
    let m0 = &result.runs[0].metrics;
    assert!((m0["min_clearance"] + 0.30 - 0.4169).abs() < 2e-3, "{}", m0["min_clearance"]);
    // The second start is the §14 sensitivity case q(0) = (0.2, 1.0, −0.5): d_min = 0.409.
    assert!((result.runs[1].metrics["min_clearance"] + 0.30 - 0.409).abs() < 5e-3);
}

/// The scenario's controller, built and stepped through [`Simulator`] by hand so its episode
/// log and modes can be read; the states equal those of the scenario run bit for bit.
#[test]
fn simulator_run_reproduces_the_default_episode() {
    let sc = Scenario::builtin("mpc-apf-circle").unwrap();
    let BuiltPlant::Planar(plant) = sc.plant.build().unwrap() else { panic!("a planar plant") };
    let reference = sc.reference.clone().validated().unwrap();
    let field = Arc::new(
        ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 0.15 }, [0.0, -1.5])]).unwrap(),
    );
    let system = sc.system(0);
    let BuiltController::Planar(ctrl) = system.build_controller(0).unwrap() else { panic!("planar") };
    assert_eq!(ctrl.kind(), "mpc_apf");
    let x0 = Vector3::new(-0.3, 1.2, 0.0);
    let mut sim =
        Simulator::new(plant, ctrl, reference, x0, system.sim_settings(false)).unwrap().with_obstacles(field);
    let traj = &sc.run().unwrap().trajectories[0].1;
    for k in 0..sc.steps() {
        let out = sim.step();
        if sim.controller().mode() == MODE_AVOID {
            assert_eq!(out.u[0], 0.45, "v = v_c on AVOID samples");
        }
        let x = sim.state();
        for i in 0..3 {
            assert_eq!(x[i].to_bits(), traj.x[((k + 1) * traj.n_envs) * 3 + i].to_bits(), "step {k}");
        }
    }
    let PlanarController::MpcApf(sup) = sim.controller() else { panic!("not mpc_apf") };
    let eps = sup.episodes();
    assert_eq!(eps.len(), 1);
    assert_eq!(eps[0].ended_by, Some(EpisodeEnd::Arrival));
    assert!((eps[0].t_detect - 8.84).abs() <= 0.1 && (eps[0].t_end.unwrap() - 12.06).abs() <= 0.3);
}

#[test]
fn omitted_fields_take_the_spec_defaults() {
    let sc = Scenario::from_toml_str(MINIMAL).unwrap();
    let ControllerSpec::MpcApf(spec) = &sc.controllers[0].law else { panic!("not mpc_apf") };
    assert_eq!(sc.controllers[0].label(), "mpc_apf");
    assert!(spec.model.is_none());
    let spec = &spec.settings;
    assert_eq!(*spec, MpcApfSettings::default());
    assert_eq!(spec.track_law, TrackLawKind::Explicit);
    assert!(spec.box_clip);
    assert_eq!(spec.supervisor, SupervisorSettings::default());
    // §9.1: the input box derived from the plant, (v_r − v_max, ω_r − ω_max) … (v_r − v_min, ω_r + ω_max).
    let BuiltPlant::Planar(plant) = sc.plant.build().unwrap() else { panic!("a planar plant") };
    let w = spec.weights_at(&plant.limits(), 0.45, -0.3);
    let d = MpcWeights::default();
    assert_eq!((w.horizon, w.q, w.r, w.p), (d.horizon, d.q, d.r, d.p));
    for i in 0..2 {
        assert!((w.u_min[i] - d.u_min[i]).abs() < 1e-15 && (w.u_max[i] - d.u_max[i]).abs() < 1e-15);
    }
    // Same run as the built-in's first robot (whose file spells the defaults out).
    let a = sc.run().unwrap();
    let b = Scenario::builtin("mpc-apf-circle").unwrap().run().unwrap();
    assert_eq!(a.runs[0].metrics, b.runs[0].metrics);
}

#[track_caller]
fn assert_error(from: &str, to: &str, path: &str, text: &str) {
    assert!(MINIMAL.contains(from), "fixture lacks {from:?}");
    let src = MINIMAL.replacen(from, to, 1);
    let e = Scenario::from_toml_str(&src).unwrap_err();
    let shown = e.to_string();
    assert_eq!(e.path(), path, "{shown}");
    assert!(shown.starts_with(&format!("{path}: ")) && shown.contains(text), "{shown:?} lacks {text:?}");
}

#[test]
fn bad_fields_name_the_field() {
    let k = "kind = \"mpc_apf\"";
    let with = |field: &str| format!("{k}\n{field}");
    assert_error(k, &with("repulsion = { eta = -1.0 }"), "controllers[0].repulsion.eta", "must be >= 0");
    assert_error(k, &with("pid = { speed = 0.0 }"), "controllers[0].pid.speed", "must be > 0");
    assert_error(k, &with("goal = { rho_g = 0.9 }"), "controllers[0].goal.rho_g", "must be >= rho0");
    assert_error(k, &with("horizon = 0"), "controllers[0].horizon", "must be >= 1");
    assert_error(k, &with("r = [0.0, 1.0]"), "controllers[0].r", "weights");
    assert_error(k, &with("u_min = [1.0, -1.5]"), "controllers[0].u_min", "u_max");
    assert_error(k, &with("arrival_tolerance = -0.1"), "controllers[0].arrival_tolerance", "must be > 0");
    assert_error(k, &with("avoid_timeout = nan"), "controllers[0].avoid_timeout", "finite");
    assert_error(k, &with("pid = { kp = -4.0 }"), "controllers[0].pid.kp", "must be >= 0");
    assert_error(k, &with("repulsion = { a = 0.0 }"), "controllers[0].repulsion.a", "must be > 0");
    assert_error(k, &with("goal = { d_f = 0.0 }"), "controllers[0].goal.d_f", "must be > 0");
    assert_error(k, &with("goal = { d_ff = 0.0 }"), "controllers[0].goal.d_ff", "unknown field");
    assert_error(k, &with("v_c = 0.45"), "controllers[0].v_c", "unknown field");
    assert_error(k, &with("v_r = inf"), "controllers[0].v_r", "finite");
    assert_error(k, &with("etta = 0.5"), "controllers[0].etta", "unknown field");
    assert_error(
        k,
        &with("track_law = \"implicit\""),
        "controllers[0].track_law",
        "unknown variant `implicit`",
    );
    assert_error(k, &with("discretization = \"rk4\""), "controllers[0].discretization", "`euler`");
    assert_error(k, &with("box_lo = [2.0, -1.5, -1.0]"), "controllers[0].box_lo", "");
    assert_error(k, &with("box_clip = 1"), "controllers[0].box_clip", "");
}

#[test]
fn zoh_and_the_plain_unconstrained_law_run_too() {
    for extra in [
        "discretization = \"zoh\"",
        "track_law = \"unconstrained\"\nbox_clip = false",
        "track_law = \"online\"",
        "v_r = 0.45\nomega_r = -0.3",
    ] {
        let src = MINIMAL.replacen("kind = \"mpc_apf\"", &format!("kind = \"mpc_apf\"\n{extra}"), 1);
        let result = Scenario::from_toml_str(&src).unwrap().run().unwrap();
        let m = &result.runs[0].metrics;
        assert!(m["collisions"] == 0.0 && m["min_clearance"] >= 0.05 && m["final_error"] <= 0.05, "{extra}");
    }
}

/// Horizons beyond the condensed QP's bound are refused before anything is allocated, for
/// every TRACK law (they used to abort the process: a 480 GB allocation at N = 100000, a
/// capacity overflow at N = 2^63 - 1).
#[test]
fn huge_horizons_are_a_named_error_not_an_abort() {
    for law in ["explicit", "online", "unconstrained"] {
        for horizon in ["1001", "100000", "4294967296", "9223372036854775807"] {
            let src = MINIMAL.replace(
                "kind = \"mpc_apf\"",
                &format!("kind = \"mpc_apf\"\ntrack_law = \"{law}\"\nhorizon = {horizon}"),
            );
            let outcome = Scenario::from_toml_str(&src).and_then(|sc| sc.run().map(|_| ()));
            let e = outcome.expect_err(&format!("{law} N = {horizon}"));
            assert!(e.to_string().contains("horizon"), "{law} N = {horizon}: {e}");
        }
    }
}
