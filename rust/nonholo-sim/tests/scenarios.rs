//! Scenario files: every built-in parses and runs, FL converges on the smooth references, the
//! JSON report is stable, and bad files are refused with the field named.

use std::collections::BTreeSet;

use nonholo::control::FlSettings;
use nonholo::integrate::Integrator;
use nonholo::math::Vector2;
use nonholo::models::UnicycleBounds;
use nonholo::reference::AnyReference;
use nonholo_sim::metrics::MetricSettings;
use nonholo_sim::scenario::{builtin_scenarios, RunResult, Scenario, ScenarioError, ScenarioResult};
use nonholo_sim::system::{ControllerSpec, Planar, PlantSpec};

const MINIMAL: &str = r#"
name = "minimal"
description = "smallest valid file"
dt = 0.01
duration = 2.0

[plant]
model = "unicycle"

[reference]
kind = "circle"
radius = 2
omega = 0.5

[[controllers]]
kind = "feedback_linearization"

[initial]
states = [[2.5, 0.0, 1.0], [0.0, 0.0, 0.0]]
"#;

fn metric_keys(inputs: &[String]) -> BTreeSet<String> {
    let mut keys: BTreeSet<String> = [
        "rms_ex",
        "rms_ey",
        "mae_ex",
        "mae_ey",
        "mse_ex",
        "mse_ey",
        "max_ex",
        "max_ey",
        "final_error",
        "max_error",
        "settling_time",
        "reach_time",
        "control_effort",
        "delta_u_rms",
        "halted",
        "min_clearance",
        "collisions",
        "time_in_collision",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for n in inputs {
        for s in ["rms", "mae", "mse", "max"] {
            keys.insert(format!("{s}_{n}"));
        }
    }
    keys
}

#[test]
fn builtins_are_listed_parse_and_run() {
    let list = builtin_scenarios();
    let names: Vec<&str> = list.iter().map(|(n, _)| *n).collect();
    assert_eq!(
        names,
        [
            "unicycle-circle",
            "unicycle-lemniscate",
            "unicycle-spiral",
            "unicycle-diamond",
            "diffdrive-waypoints",
            "unicycle-obstacles",
            "unicycle-fleet-circle",
            "mpc-apf-circle",
            "unicycle-nmpc-course",
            "spherical-diamond-static",
            "spherical-spiral-static",
            "spherical-diamond-moving",
            "spherical-spiral-moving",
            "spherical-spiral-moving-nmpc",
            "spherical-lean-diamond-static",
            "spherical-lean-spiral-static",
            "spherical-lean-diamond-moving",
            "spherical-lean-spiral-moving",
        ]
    );
    for (name, description) in list {
        assert!(
            name.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-'),
            "{name} is not kebab-case"
        );
        assert!(!description.is_empty() && !description.contains('\n'));
        let sc = Scenario::builtin(name).unwrap();
        assert_eq!(sc.name, name, "registry key and file name differ");
        assert_eq!(sc.description, description);
        assert_eq!(Scenario::from_toml_str(Scenario::builtin_source(name).unwrap()).unwrap(), sc);
        let robots = sc.initial.states.len();
        assert_eq!(robots, 3, "{name}: three start poses");
        let k = sc.n_agents();
        let result = sc.run().unwrap();
        assert_eq!(result.runs.len(), sc.controllers.len() * robots * k);
        assert_eq!(result.n_agents, k);
        assert_eq!(result.trajectories.len(), sc.controllers.len());
        let inputs = result.trajectories[0].1.input_names.clone();
        for (label, traj) in &result.trajectories {
            assert_eq!(traj.n_envs, robots);
            assert_eq!(traj.steps(), sc.steps());
            assert!(traj.halts.is_empty(), "{name}/{label}: {:?}", traj.halts);
        }
        for run in &result.runs {
            let mut keys = metric_keys(&inputs);
            if k > 1 {
                keys.extend(
                    ["min_robot_clearance", "robot_collisions", "time_in_robot_collision"].map(String::from),
                );
            }
            assert_eq!(run.agent.is_some(), k > 1);
            assert_eq!(run.metrics.keys().cloned().collect::<BTreeSet<_>>(), keys);
            assert_eq!(run.metrics["halted"], 0.0);
            assert!(run.metrics["rms_ex"].is_finite() && run.metrics["control_effort"].is_finite());
        }
    }
    assert!(Scenario::builtin("no-such-scenario").is_none());
    assert!(Scenario::builtin_source("no-such-scenario").is_none());
}

#[test]
fn feedback_linearization_converges_on_smooth_references() {
    for name in ["unicycle-circle", "unicycle-lemniscate", "unicycle-spiral"] {
        let result = Scenario::builtin(name).unwrap().run().unwrap();
        let fl: Vec<&RunResult> = result.runs.iter().filter(|r| r.kind == "feedback_linearization").collect();
        assert_eq!(fl.len(), 3);
        for run in fl {
            let e = run.metrics["final_error"];
            assert!(e < 1e-3, "{name}, robot {}: final error {e} m", run.robot);
            assert!(run.metrics["settling_time"] < 10.0);
        }
    }
    // The diamond is at rest at its vertices (the start and the end): loosely converged too.
    let result = Scenario::builtin("unicycle-diamond").unwrap().run().unwrap();
    assert!(result.runs.iter().all(|r| r.metrics["final_error"] < 1e-2));
}

#[test]
fn runs_are_deterministic_and_labelled() {
    let sc = Scenario::builtin("unicycle-circle").unwrap();
    let a = sc.run().unwrap();
    assert_eq!(a, sc.run().unwrap());
    let labels: Vec<(&str, &str, usize)> =
        a.runs.iter().map(|r| (r.controller.as_str(), r.kind.as_str(), r.robot)).collect();
    assert_eq!(
        labels,
        [
            ("FL", "feedback_linearization", 0),
            ("FL", "feedback_linearization", 1),
            ("FL", "feedback_linearization", 2),
            ("PID", "pid_heading", 0),
            ("PID", "pid_heading", 1),
            ("PID", "pid_heading", 2),
        ]
    );
    assert!(a.trajectory("PID").is_some() && a.trajectory("nope").is_none());
    assert_eq!(a.metrics("FL", 2), Some(&a.runs[2].metrics));
}

#[test]
fn json_report_has_stable_keys() {
    let result = Scenario::builtin("diffdrive-waypoints").unwrap().run().unwrap();
    let v: serde_json::Value = serde_json::from_str(&result.to_json()).unwrap();
    let obj = v.as_object().unwrap();
    assert_eq!(
        obj.keys().map(String::as_str).collect::<BTreeSet<_>>(),
        BTreeSet::from(["scenario", "description", "seed", "runs"])
    );
    assert_eq!(v["scenario"], "diffdrive-waypoints");
    assert_eq!(v["seed"], 0);
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 6);
    for (run, rust) in runs.iter().zip(&result.runs) {
        assert_eq!(
            run.as_object().unwrap().keys().map(String::as_str).collect::<BTreeSet<_>>(),
            BTreeSet::from(["controller", "kind", "robot", "metrics"])
        );
        assert_eq!(run["controller"], rust.controller.as_str());
        assert_eq!(run["robot"], rust.robot);
        let metrics = run["metrics"].as_object().unwrap();
        assert_eq!(
            metrics.keys().cloned().collect::<BTreeSet<_>>(),
            metric_keys(&["v".into(), "omega".into()])
        );
        // serde_json's default float parser is not correctly rounded; the writer is (ryu).
        let back = metrics["rms_ex"].as_f64().unwrap();
        assert!((back - rust.metrics["rms_ex"]).abs() <= 1e-15 * back.abs());
    }
}

#[test]
fn json_writes_non_finite_metrics_as_null() {
    let result = ScenarioResult {
        name: "n".into(),
        description: "d".into(),
        seed: 7,
        control: "held",
        n_agents: 1,
        runs: vec![RunResult {
            controller: "FL".into(),
            kind: "feedback_linearization".into(),
            wrappers: Vec::new(),
            robot: 0,
            agent: None,
            metrics: [("settling_time".to_string(), f64::INFINITY), ("rms_ex".to_string(), f64::NAN)]
                .into_iter()
                .collect(),
        }],
        trajectories: Vec::new(),
        obstacles: nonholo::obstacles::ObstacleField::empty(),
        robot_radius: 0.0,
        mode_names: Default::default(),
    };
    let v: serde_json::Value = serde_json::from_str(&result.to_json()).unwrap();
    assert!(v["runs"][0]["metrics"]["settling_time"].is_null());
    assert!(v["runs"][0]["metrics"]["rms_ex"].is_null());
    assert_eq!(v["seed"], 7);
}

#[test]
fn defaults_are_the_core_defaults() {
    let sc = Scenario::from_toml_str(MINIMAL).unwrap();
    assert_eq!(sc.integrator, Integrator::Rk4);
    assert_eq!(sc.seed, 0);
    assert_eq!(sc.steps(), 200);
    assert_eq!(sc.metrics, MetricSettings::default());
    assert_eq!(sc.plant, PlantSpec::Unicycle(UnicycleBounds::default()));
    let PlantSpec::Unicycle(u) = sc.plant else { unreachable!() };
    assert!(u.v_max == f64::INFINITY && u.v_min == f64::NEG_INFINITY && u.omega_max == f64::INFINITY);
    assert_eq!(sc.controllers[0].label(), "feedback_linearization");
    assert_eq!(sc.controllers[0].law, ControllerSpec::FeedbackLinearization(Planar::default()));
    assert_eq!(FlSettings::<f64>::default().lookahead, 0.1);
    let AnyReference::Circle(c) = &sc.reference else { panic!("not a circle") };
    assert_eq!((c.radius, c.center, c.phase), (2.0, Vector2::zeros(), 0.0));
    assert_eq!(sc.run().unwrap().runs.len(), 2);
}

#[test]
fn from_path_reads_files() {
    let dir = std::env::temp_dir().join(format!("nonholo-scenarios-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("spiral.toml");
    std::fs::write(&file, Scenario::builtin_source("unicycle-spiral").unwrap()).unwrap();
    assert_eq!(Scenario::from_path(&file).unwrap(), Scenario::builtin("unicycle-spiral").unwrap());
    let missing = Scenario::from_path(dir.join("missing.toml")).unwrap_err();
    assert!(matches!(missing, ScenarioError::Io { .. }));
    assert!(missing.to_string().contains("missing.toml"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The error of `MINIMAL` with `from` replaced by `to` (which must change the text).
fn error_of(from: &str, to: &str) -> ScenarioError {
    assert!(MINIMAL.contains(from), "fixture lacks {from:?}");
    let src = MINIMAL.replacen(from, to, 1);
    match Scenario::from_toml_str(&src) {
        Ok(_) => panic!("accepted:\n{src}"),
        Err(e) => e,
    }
}

#[track_caller]
fn assert_names(e: &ScenarioError, path: &str, text: &str) {
    let shown = e.to_string();
    assert_eq!(e.path(), path, "{shown}");
    assert!(shown.starts_with(&format!("{path}: ")), "{shown}");
    assert!(shown.contains(text), "{shown:?} lacks {text:?}");
    let _: &dyn std::error::Error = e;
}

#[test]
fn bad_files_name_the_field() {
    // unknown fields, at the top and inside tables
    let e = error_of("radius = 2", "radus = 2");
    assert_names(&e, "reference.radus", "unknown field");
    assert!(matches!(e, ScenarioError::Parse { .. }));
    assert_names(&error_of("dt = 0.01", "dt = 0.01\nsteps = 3"), "steps", "unknown field");
    assert_names(
        &error_of("model = \"unicycle\"", "model = \"unicycle\"\nvmax = 1"),
        "plant.vmax",
        "unknown field",
    );
    assert_names(
        &error_of("kind = \"feedback_linearization\"", "kind = \"feedback_linearization\"\nkp = 1"),
        "controllers[0].kp",
        "unknown field",
    );
    assert_names(&error_of("states =", "start = [[0, 0, 0]]\nstates ="), "initial.start", "unknown field");
    // unknown kinds and names
    assert_names(
        &error_of("kind = \"circle\"", "kind = \"squircle\""),
        "reference.kind",
        "unknown kind `squircle`",
    );
    assert_names(&error_of("model = \"unicycle\"", "model = \"tricycle\""), "plant.model", "`tricycle`");
    assert_names(&error_of("\"feedback_linearization\"", "\"mpc\""), "controllers[0].kind", "`mpc`");
    assert_names(&error_of("duration = 2.0", "duration = 2.0\nintegrator = \"rk5\""), "integrator", "`rk5`");
    assert_names(&error_of("omega = 0.5", "omega = 0.5\ncenter = [0, 0, 0]"), "reference.center", "length");
    // missing fields
    assert_names(&error_of("kind = \"circle\"\n", ""), "reference.kind", "missing");
    assert_names(&error_of("radius = 2\n", ""), "reference.radius", "missing");
    assert_names(&error_of("dt = 0.01\n", ""), "dt", "missing");
    let no_controllers = error_of("[[controllers]]\nkind = \"feedback_linearization\"\n", "");
    assert_names(&no_controllers, "controllers", "missing");
    // out-of-range values, checked by the core constructors or here
    assert_names(&error_of("dt = 0.01", "dt = -0.01"), "dt", "must be > 0");
    assert!(matches!(error_of("dt = 0.01", "dt = -0.01"), ScenarioError::Core { .. }));
    assert_names(&error_of("duration = 2.0", "duration = 0.001"), "duration", "half a step");
    assert_names(&error_of("duration = 2.0", "duration = 1e9"), "duration", "limit");
    assert_names(&error_of("radius = 2", "radius = -2"), "reference.radius", "must be > 0");
    assert_names(&error_of("radius = 2", "radius = nan"), "reference.radius", "finite");
    assert_names(&error_of("dt = 0.01", "dt = inf"), "dt", "finite");
    assert_names(
        &error_of("model = \"unicycle\"", "model = \"unicycle\"\nomega_max = -1"),
        "plant.omega_max",
        "> 0",
    );
    assert_names(
        &error_of("kind = \"feedback_linearization\"", "kind = \"feedback_linearization\"\ngains = [2, 0]"),
        "controllers[0].gains",
        "> 0",
    );
    assert_names(&error_of("name = \"minimal\"", "name = \"\""), "name", "empty");
    // initial states
    assert_names(&error_of("[0.0, 0.0, 0.0]]", "[0.0, 0.0]]"), "initial.states[1]", "expected 3 values");
    assert_names(&error_of("[0.0, 0.0, 0.0]]", "[0.0, nan, 0.0]]"), "initial.states[1][1]", "finite");
    assert_names(&error_of("[[2.5, 0.0, 1.0], [0.0, 0.0, 0.0]]", "[]"), "initial.states", "at least one");
    // wrong types and syntax
    assert_names(&error_of("dt = 0.01", "dt = \"fast\""), "dt", "invalid type");
    assert_names(&error_of("duration = 2.0", "duration = 2.0\nseed = -3"), "seed", "u64");
    assert_names(&error_of("radius = 2", "radius = 2 x"), "reference.radius", "TOML parse error");
}

#[test]
fn controllers_need_unique_labels_and_empty_lists_are_refused() {
    let two = MINIMAL.replace(
        "[[controllers]]\nkind = \"feedback_linearization\"\n",
        "[[controllers]]\nname = \"A\"\nkind = \"feedback_linearization\"\n\
         [[controllers]]\nname = \"A\"\nkind = \"pid_heading\"\n",
    );
    let e = Scenario::from_toml_str(&two).unwrap_err();
    assert_names(&e, "controllers[1].name", "duplicate label `A`");
    let bad_name = two.replacen("name = \"A\"", "name = 3", 1);
    assert_names(&Scenario::from_toml_str(&bad_name).unwrap_err(), "controllers[0].name", "string");
    let mut sc = Scenario::from_toml_str(MINIMAL).unwrap();
    sc.controllers.clear();
    assert_names(&sc.validate().unwrap_err(), "controllers", "at least one controller");
}

#[test]
fn diamond_timing_and_waypoints_map_to_the_core() {
    let diamond = MINIMAL.replace(
        "kind = \"circle\"\nradius = 2\nomega = 0.5",
        "kind = \"diamond\"\na = 3\nomega = 0.4\ntiming = \"constant_speed\"",
    );
    let sc = Scenario::from_toml_str(&diamond).unwrap();
    assert_eq!(sc.reference.kind(), "diamond");
    assert!(sc.run().is_ok());
    let e = Scenario::from_toml_str(&diamond.replace("constant_speed", "fast")).unwrap_err();
    assert_names(&e, "reference.timing", "unknown variant `fast`");
    let e = Scenario::from_toml_str(&diamond.replace("omega = 0.4", "omega = 0.0")).unwrap_err();
    assert_names(&e, "reference.omega", "nonzero");
    let waypoints = MINIMAL.replace(
        "kind = \"circle\"\nradius = 2\nomega = 0.5",
        "kind = \"waypoints\"\npoints = [[0, 0], [1, 1]]\ntimes = [0, 1, 2]",
    );
    assert_names(&Scenario::from_toml_str(&waypoints).unwrap_err(), "reference.times", "");
}

/// The K-agent built-in: five unicycles a fifth of a lap apart on one circle with two obstacles
/// on it. FL + APF passes both obstacles without contact; plain FL drives through them (the
/// monitor counts it). Robot–robot clearance is reported per agent and equals the distance of
/// the recorded positions recomputed here (minus both radii).
#[test]
fn the_fleet_scenario_reports_clearances_per_agent() {
    let sc = Scenario::builtin("unicycle-fleet-circle").unwrap();
    assert_eq!(sc.n_agents(), 5);
    let res = sc.run().unwrap();
    assert_eq!(res.runs.len(), 2 * 3 * 5);
    let r = sc.robot_radius;
    for (label, traj) in &res.trajectories {
        assert_eq!((traj.n_envs, traj.n_agents), (3, 5));
        let contacts = traj.robot_contacts.as_ref().expect("robot-robot monitor");
        for env in 0..3 {
            for a in 0..5 {
                let me = traj.robot(env, a);
                // Independent: min over samples and other agents of |p_a - p_b| - 2r.
                let mut want = f64::INFINITY;
                for k in 0..traj.t.len() {
                    let p = |robot: usize| {
                        let i = (k * traj.n_robots() + robot) * traj.nx;
                        (traj.x[i], traj.x[i + 1])
                    };
                    let (xa, ya) = p(me);
                    for b in (0..5).filter(|&b| b != a) {
                        let (xb, yb) = p(traj.robot(env, b));
                        want = want.min((xa - xb).hypot(ya - yb) - 2.0 * r);
                    }
                }
                let got = contacts.min_clearance[me];
                assert!((got - want).abs() < 1e-12, "{label} env {env} agent {a}: {got} vs {want}");
                let run =
                    res.runs.iter().find(|x| x.controller == *label && x.robot == env && x.agent == Some(a));
                assert_eq!(run.unwrap().metrics["min_robot_clearance"], got);
            }
        }
    }
    for run in &res.runs {
        let m = &run.metrics;
        assert!(m["min_robot_clearance"] > 0.5 && m["robot_collisions"] == 0.0, "{run:?}");
        if run.controller == "FL+APF" {
            assert_eq!(m["collisions"], 0.0, "{run:?}");
            assert!(m["min_clearance"] > 0.0, "{run:?}");
        }
    }
    // Between obstacles FL + APF returns to its phase point: the median error is under 5 cm
    // (the field pushes each robot up to ~1 m off around an obstacle; it catches up after).
    let (_, apf) = &res.trajectories[0];
    for robot in 0..apf.n_robots() {
        let (ex, ey) = (apf.error_series(robot, 0), apf.error_series(robot, 1));
        let mut norm: Vec<f64> = ex.iter().zip(&ey).map(|(x, y)| x.hypot(*y)).collect();
        norm.sort_by(f64::total_cmp);
        let median = norm[norm.len() / 2];
        assert!(median < 0.05, "robot {robot}: median error {median} m");
    }
    let fl_contacts: f64 =
        res.runs.iter().filter(|x| x.controller == "FL").map(|x| x.metrics["collisions"]).sum();
    assert!(fl_contacts > 0.0, "plain FL drives through the obstacles on its circle");
}
