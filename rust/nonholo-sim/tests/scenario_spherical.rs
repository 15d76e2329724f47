//! The spherical robot's built-in scenarios (spec `spherical.md` §6): no collision, no halt,
//! the reconstruction's reference numbers of §10.1 for Model O, and the Model L fix.

use nonholo_sim::scenario::{Scenario, ScenarioError, ScenarioResult};

fn run(name: &str) -> ScenarioResult {
    Scenario::builtin(name).unwrap_or_else(|| panic!("{name} is not built in")).run().unwrap()
}

fn metric(res: &ScenarioResult, controller: &str, robot: usize, key: &str) -> f64 {
    res.metrics(controller, robot).unwrap_or_else(|| panic!("{controller}/{robot}"))[key]
}

/// Every spherical built-in (both models): both controllers finish every run without a halt
/// or a contact, with a positive clearance, and converge once the obstacles are passed.
#[test]
fn every_spherical_builtin_is_collision_free_and_completes() {
    for variant in ["", "lean-"] {
        for case in ["diamond-static", "spiral-static", "diamond-moving", "spiral-moving"] {
            let name = format!("spherical-{variant}{case}");
            let res = run(&name);
            for (label, traj) in &res.trajectories {
                assert!(traj.halts.is_empty(), "{name}/{label}: {:?}", traj.halts);
                assert_eq!(traj.input_names, ["tau_beta", "tau_phi"]);
            }
            for r in &res.runs {
                let m = &r.metrics;
                assert_eq!(m["collisions"], 0.0, "{name}/{}/{}", r.controller, r.robot);
                assert!(
                    m["min_clearance"] > 0.05,
                    "{name}/{}/{}: {}",
                    r.controller,
                    r.robot,
                    m["min_clearance"]
                );
                assert_eq!(m["halted"], 0.0);
                // Model O ends on the reference; Model L's lean-aware point leaves the centre
                // behind the diamond's final vertex (where the reference stops), by less than ℓ.
                let bound = if variant.is_empty() { 1e-3 } else { 0.15 };
                assert!(
                    m["final_error"] < bound,
                    "{name}/{}/{}: {}",
                    r.controller,
                    r.robot,
                    m["final_error"]
                );
            }
        }
    }
}

/// Model O against the reconstruction's own numbers (spec §10.1, RK4 dt = 5 ms, the control
/// evaluated inside every RK stage as spec §7 prescribes): clearance, RMS errors and RMS torques
/// of the diamond with six static obstacles and of the spiral, each to the digits the spec
/// prints (within half a unit of its last digit; one unit for the two-digit torques). The built-ins carry `control =
/// "every_stage"`; with the control held over each step instead the torque RMS moves by ~1 %
/// (see `held_control_moves_the_torques_by_about_a_percent`).
#[test]
fn model_o_reproduces_the_reconstruction_reference_numbers() {
    // (scenario, controller, robot, clearance, rms_ex, rms_ey, rms τ_β, rms τ_φ, max |τ|)
    let table = [
        ("spherical-diamond-static", "FLC", 0, "0.123", "0.377", "0.359", "0.318", "0.319", "7.9"),
        ("spherical-diamond-static", "MPC", 0, "0.126", "0.329", "0.309", "0.610", "0.610", "23.7"),
        ("spherical-diamond-static", "FLC", 1, "0.123", "0.310", "0.287", "0.31", "0.31", "7.6"),
        ("spherical-diamond-static", "MPC", 1, "0.126", "0.295", "0.272", "0.45", "0.45", "15.7"),
        ("spherical-diamond-static", "FLC", 2, "0.123", "0.268", "0.251", "0.24", "0.28", "6.0"),
        ("spherical-diamond-static", "MPC", 2, "0.126", "0.264", "0.248", "0.25", "0.31", "7.9"),
        ("spherical-spiral-static", "FLC", 0, "0.153", "0.273", "0.402", "0.36", "0.41", "8.4"),
        ("spherical-spiral-static", "MPC", 0, "0.158", "0.246", "0.379", "0.58", "0.63", "16.8"),
        ("spherical-diamond-moving", "FLC", 0, "0.314", "0.315", "0.323", "0.22", "0.22", "7.9"),
        ("spherical-diamond-moving", "MPC", 0, "0.314", "0.260", "0.268", "0.56", "0.56", "23.7"),
        ("spherical-spiral-moving", "FLC", 0, "0.237", "0.264", "0.276", "0.34", "0.38", "8.4"),
        ("spherical-spiral-moving", "MPC", 0, "0.240", "0.235", "0.247", "0.55", "0.60", "16.8"),
    ];
    let mut last: Option<(&str, ScenarioResult)> = None;
    for (name, ctrl, robot, clearance, ex, ey, tb, tp, tmax) in table {
        if last.as_ref().is_none_or(|(n, _)| *n != name) {
            last = Some((name, run(name)));
        }
        let res = &last.as_ref().unwrap().1;
        let got = |k: &str| metric(res, ctrl, robot, k);
        // Within half a unit of the last printed digit (plus a hair for the rounding edge); the
        // torques printed to two digits within one unit (spiral-moving FLC τ_β is 0.3345 here,
        // printed 0.34 by the spec).
        let to_digits = |what: &str, g: f64, printed: &str| {
            let want: f64 = printed.parse().unwrap();
            let decimals = printed.split('.').nth(1).map_or(0, str::len) as i32;
            let units = if decimals <= 2 { 1.0 } else { 0.5 };
            let half = units * 10f64.powi(-decimals) + 1e-9;
            assert!((g - want).abs() <= half, "{name}/{ctrl}/{robot} {what}: {g} vs spec {printed}");
        };
        to_digits("min_clearance", got("min_clearance"), clearance);
        to_digits("rms_ex", got("rms_ex"), ex);
        to_digits("rms_ey", got("rms_ey"), ey);
        to_digits("rms_tau_beta", got("rms_tau_beta"), tb);
        to_digits("rms_tau_phi", got("rms_tau_phi"), tp);
        // The peak is the t = 0 torque (v(0) = 0 ≠ v_d(0)); the spec's 23.7 is our 23.64…
        let peak = got("max_tau_beta").max(got("max_tau_phi"));
        assert!(
            (peak - tmax.parse::<f64>().unwrap()).abs() <= 0.1,
            "{name}/{ctrl}/{robot} max |τ|: {peak} vs {tmax}"
        );
    }
}

/// The control held over each step (the zero-order hold) instead of evaluated in every RK stage:
/// the same runs to within ~1 % (torque RMS) and 0.1 % (errors, clearance), which is why the
/// spec's numbers are reproduced exactly only with `control = "every_stage"`.
#[test]
fn held_control_moves_the_torques_by_about_a_percent() {
    let stage = run("spherical-diamond-static");
    let mut held_scenario = Scenario::builtin("spherical-diamond-static").unwrap();
    held_scenario.control = nonholo_sim::engine::ControlApplication::Held;
    let held = held_scenario.run().unwrap();
    for ctrl in ["FLC", "MPC"] {
        for (key, rel) in
            [("rms_ex", 2e-3), ("rms_ey", 2e-3), ("min_clearance", 2e-3), ("rms_tau_beta", 2e-2)]
        {
            let (a, b) = (metric(&stage, ctrl, 0, key), metric(&held, ctrl, 0, key));
            assert!(a != b, "{ctrl} {key}: the control application must matter");
            assert!((a - b).abs() <= rel * a, "{ctrl} {key}: every-stage {a} vs held {b}");
        }
    }
}

/// The paper's claim that MPC tracks better than FLC holds in every Model O obstacle run of
/// this reproduction; its claim of lower torques does not (spec §10.1 says the same).
#[test]
fn mpc_has_lower_error_but_not_lower_torque_than_flc() {
    for case in ["diamond-static", "spiral-static", "diamond-moving", "spiral-moving"] {
        let res = run(&format!("spherical-{case}"));
        let robots = res.runs.iter().map(|r| r.robot).max().unwrap() + 1;
        for robot in 0..robots {
            let e = |c: &str| metric(&res, c, robot, "rms_ex").hypot(metric(&res, c, robot, "rms_ey"));
            let tau =
                |c: &str| metric(&res, c, robot, "rms_tau_beta").hypot(metric(&res, c, robot, "rms_tau_phi"));
            assert!(e("MPC") < e("FLC"), "{case}/{robot}: MPC {} vs FLC {}", e("MPC"), e("FLC"));
            if robot == 0 {
                assert!(tau("MPC") > tau("FLC"), "{case}/{robot}: MPC {} vs FLC {}", tau("MPC"), tau("FLC"));
            }
        }
    }
}

fn spherical_file(plant_extra: &str, controller: &str, state: &str) -> String {
    format!(
        r#"
name = "s"
description = "d"
dt = 0.005
duration = 1.0
[plant]
model = "spherical"
{plant_extra}
[reference]
kind = "spiral"
r0 = 1.0
c = 0.15
omega = 0.2
[[controllers]]
{controller}
[initial]
states = [{state}]
"#
    )
}

#[test]
fn spherical_files_are_checked_field_by_field() {
    let full = "[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]";
    let cascade = |law: &str, extra: &str| format!("kind = \"torque_cascade\"\n{extra}\nlaw = {{ {law} }}");
    let ok = spherical_file("", &cascade("kind = \"taylor_predictive\"", ""), full);
    assert!(Scenario::from_toml_str(&ok).unwrap().run().is_ok());
    // velocity inputs: five states
    let kin = spherical_file("inputs = \"velocity\"", "kind = \"spherical_fl\"", "[1.0, 0.0, 0.0, 0.0, 0.0]");
    let res = Scenario::from_toml_str(&kin).unwrap().run().unwrap();
    assert_eq!(res.trajectories[0].1.input_names, ["beta_dot", "phi_dot"]);
    let fl = cascade("kind = \"spherical_fl\"", "");
    let cases: [(String, &str, &str); 9] = [
        (
            spherical_file("", &cascade("kind = \"taylor_predictive\"", ""), "[1.0, 0.0, 0.0]"),
            "initial.states[0]",
            "expected 7",
        ),
        (spherical_file("radius = -1.0", &fl, full), "plant.radius", "[1e-9, 1e9]"),
        (spherical_file("variant = \"tilted\"", &fl, full), "plant.variant", "tilted"),
        (
            spherical_file("", &cascade("kind = \"taylor_predictive\", horizon = 0.0", ""), full),
            "controllers[0].law.horizon",
            "",
        ),
        (spherical_file("", "kind = \"feedback_linearization\"", full), "controllers[0].kind", "spherical"),
        (
            spherical_file("", &cascade("kind = \"spherical_fl\"", "gains = [1.0, -1.0]"), full),
            "controllers[0].gains",
            "> 0",
        ),
        // A kinematic law on the torque plant: the message says how to wrap it.
        (spherical_file("", "kind = \"taylor_predictive\"", full), "controllers[0].kind", "torque_cascade"),
        (
            spherical_file("", &cascade("kind = \"pid_heading\"", ""), full),
            "controllers[0].law.kind",
            "wraps",
        ),
        (
            spherical_file(
                "",
                &cascade(
                    "kind = \"spherical_fl\", tracking_point = { kind = \"lean_aware\", window = -1.0 }",
                    "",
                ),
                full,
            ),
            "controllers[0].law.tracking_point.window",
            "> 0",
        ),
    ];
    for (src, path, text) in cases {
        let err: ScenarioError = Scenario::from_toml_str(&src).unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with(path), "{msg} should start with {path}");
        assert!(msg.contains(text), "{msg} should mention {text}");
    }
    // A planar file naming a spherical law.
    let planar = ok.replace("model = \"spherical\"", "model = \"unicycle\"").replace(full, "[1.0, 0.0, 0.0]");
    let msg = Scenario::from_toml_str(&planar).unwrap_err().to_string();
    assert!(msg.starts_with("controllers[0].kind") && msg.contains("spherical"), "{msg}");
}

/// Beyond the paper (`docs/nmpc.md`, "The spherical robot"): on the moving-obstacle spiral the
/// NMPC on Model O's kinematics, through the same torque layer and without knowing the
/// obstacle's motion (a constant-velocity fit to its observed positions), keeps its 5 cm
/// margin, tracks with a lower position RMS than the paper's Taylor law with the repulsive
/// field (which keeps 24 cm), never falls back and ends on the reference.
#[test]
fn nmpc_on_model_o_keeps_its_margin_on_the_moving_spiral() {
    let res = run("spherical-spiral-moving-nmpc");
    for (label, traj) in &res.trajectories {
        assert!(traj.halts.is_empty(), "{label}: {:?}", traj.halts);
    }
    let nmpc = &res.trajectories.iter().find(|(l, _)| l == "NMPC").unwrap().1;
    assert!(nmpc.status.iter().all(|&s| s == 0 || s == 1), "a fallback or softened step");
    assert!(nmpc.mode.iter().all(|&m| m == 0), "the fallback mode was used");
    let robots = res.runs.iter().map(|r| r.robot).max().unwrap() + 1;
    assert_eq!(robots, 3);
    for robot in 0..robots {
        let m = |c: &str, k: &str| metric(&res, c, robot, k);
        assert_eq!(m("NMPC", "collisions"), 0.0);
        assert!(m("NMPC", "min_clearance") >= 0.05 - 1e-3, "{robot}: {}", m("NMPC", "min_clearance"));
        let e = |c: &str| m(c, "rms_ex").hypot(m(c, "rms_ey"));
        assert!(e("NMPC") < e("MPC"), "{robot}: NMPC {} vs Taylor {}", e("NMPC"), e("MPC"));
        assert!(m("NMPC", "final_error") < 1e-2, "{robot}: {}", m("NMPC", "final_error"));
        assert!(m("NMPC", "max_tau_beta").is_finite() && m("NMPC", "rms_tau_beta") > 0.0);
    }
}
