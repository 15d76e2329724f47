//! Formation §18 scenario items 8–14 on the built-ins (improved mode unless noted), the report
//! mode's documented weaknesses, and batch == single.

use nonholo::formation::TtcKind;
use nonholo_sim::formation::{
    FormationRun, FormationScenario, FormationSim, FormationSpec, FormationTrajectory, Preset, Record,
};

fn run(name: &str) -> Vec<FormationRun> {
    FormationScenario::builtin(name).unwrap().run().unwrap().runs
}

fn find<'a>(runs: &'a [FormationRun], label: &str) -> &'a FormationTrajectory {
    &runs.iter().find(|r| r.label == label).unwrap_or_else(|| panic!("no run {label}")).trajectory
}

const IMPROVED: [&str; 5] = ["nPI", "FLC", "PP", "DP", "PN"];

/// Item 8: at every step, the saturated command and the filtered wheels within 15 (leader) /
/// 27 rad/s (followers).
fn wheel_limits_hold(tr: &FormationTrajectory) {
    let k = tr.k;
    for (idx, (c, w)) in tr.command.chunks_exact(2).zip(tr.wheels.chunks_exact(2)).enumerate() {
        let limit = if idx % k == 0 { 15.0 } else { 27.0 };
        assert!(c.iter().chain(w).all(|v| v.abs() <= limit + 1e-12), "wheel limit at {idx}");
    }
}

/// Item 9: every pair's clearance > 0 at every step; at most one follower stopped at a time;
/// each stop < 3 s in total.
fn no_robot_contact(label: &str, tr: &FormationTrajectory) {
    let min = tr.robot_clearance.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(min > 0.0, "{label}: robot clearance {min}");
    for step in tr.flags.chunks_exact(tr.k) {
        assert!(
            step[1..].iter().filter(|f| *f & 1 == 1 && *f & 4 == 0).count() <= 1,
            "{label}: two followers stopped"
        );
    }
    for (i, m) in tr.metrics.iter().enumerate() {
        let vehicle_stops = tr.flags.iter().skip(i).step_by(tr.k).filter(|f| **f & 5 == 1).count();
        assert!((vehicle_stops as f64) * tr.dt < 3.0, "{label}: robot {i} stopped {vehicle_stops} steps");
        let _ = m;
    }
}

#[test]
fn item8_9_11_open_course() {
    let runs = run("formation-open");
    for label in IMPROVED {
        let tr = find(&runs, label);
        wheel_limits_hold(tr);
        no_robot_contact(label, tr);
        // Item 11: settled error bounds, and no switching without obstacles.
        let bound = if label == "FLC" { 0.15 } else { 0.5 };
        for (i, m) in tr.metrics.iter().enumerate() {
            assert!(m.max_error_settled <= bound, "{label} robot {i}: {}", m.max_error_settled);
            if label == "FLC" {
                assert!(m.mse_settled <= 0.01, "{label} robot {i}: settled MSE {}", m.mse_settled);
            }
        }
        let nominal = [(0.8, -0.4), (0.8, 0.4)];
        for (j, (p, q)) in tr.p.iter().zip(&tr.q).enumerate() {
            assert_eq!((*p, *q), nominal[j % 2], "{label}: p, q changed without obstacles");
        }
    }
}

#[test]
fn item9_sanity_check_without_vac_and_priority_the_start_up_collides() {
    let mut spec = FormationSpec::of(TtcKind::Flc);
    spec.vac = Some(false);
    spec.priority = Some(nonholo::formation::PriorityParams { enabled: false, ..Default::default() });
    let tr = FormationSim::new(&spec, None).unwrap().rollout(1500, Record::Full, false).unwrap();
    let min = tr.robot_clearance.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(min < 0.0, "the start-up crossing should collide without VAC and priority: {min}");
    // With both: clear (the spec's prototype keeps 0.12 m for the FLC).
    let tr = FormationSim::new(&FormationSpec::of(TtcKind::Flc), None)
        .unwrap()
        .rollout(1500, Record::Full, false)
        .unwrap();
    assert!(tr.robot_clearance.iter().all(|&c| c > 0.1));
}

/// The first and last time of each follower's narrowed window.
fn window(tr: &FormationTrajectory, f: usize) -> (f64, f64) {
    tr.windows[f].narrowed.expect("a convoy switch")
}

#[test]
fn item10_12_corridor() {
    let runs = run("formation-corridor");
    for label in IMPROVED {
        let tr = find(&runs, label);
        wheel_limits_hold(tr);
        no_robot_contact(label, tr);
        // Item 10: no contact with the enlarged obstacles under the improved supervisor.
        let min = tr.obstacle_clearance.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(min > 0.0, "{label}: obstacle clearance {min}");
        // Item 12: both followers close to a convoy (|q| <= 0.01) and p2 reaches p1 + 0.8
        // while the leader is in the corridor; narrowing only with the leader at x in
        // [4.5, 7.5]; nominal p, q restored by 35 s.
        let (k, f) = (tr.k, tr.k - 1);
        let mut p2_reached = false;
        for step in 0..tr.steps {
            let leader_x = tr.pose[step * k * 3];
            for j in 0..f {
                let (p, q) = (tr.p[step * f + j], tr.q[step * f + j]);
                if q.abs() < 0.4 - 1e-12 {
                    assert!(
                        (4.5..=7.5).contains(&leader_x),
                        "{label}: follower {j} narrowed at leader x {leader_x}"
                    );
                }
                if step as f64 * tr.dt >= 35.0 {
                    assert!(
                        (p - 0.8).abs() < 1e-12 && (q.abs() - 0.4).abs() < 1e-12,
                        "{label}: not restored by 35 s"
                    );
                }
            }
            if (tr.p[step * f + 1] - (tr.p[step * f] + 0.8)).abs() < 1e-9 && (4.5..=7.5).contains(&leader_x) {
                p2_reached = true;
            }
        }
        assert!(p2_reached, "{label}: p2 never reached p1 + 0.8");
        for j in 0..f {
            assert!(tr.windows[j].closed.is_some(), "{label}: follower {j} never reached |q| <= 0.01");
            let (a, b) = window(tr, j);
            assert!(a > 20.0 && b < 35.0, "{label}: window {a}..{b}");
        }
        // The error returns below the settled threshold by 38 s.
        let bound = if label == "FLC" { 0.15 } else { 0.5 };
        for step in (3800..tr.steps).step_by(10) {
            for i in 0..k {
                let e = &tr.target[(step * k + i) * 3..][..2];
                let p = &tr.pose[(step * k + i) * 3..][..2];
                let err = (e[0] - p[0]).hypot(e[1] - p[1]);
                assert!(err <= bound, "{label} robot {i} at {step}: {err}");
            }
        }
        // Improved beats report on the settled maximum error.
        let report = find(&runs, &format!("{label} (report)"));
        let worst =
            |t: &FormationTrajectory| t.metrics.iter().map(|m| m.max_error_settled).fold(0.0, f64::max);
        assert!(worst(tr) < worst(report), "{label}: improved {} vs report {}", worst(tr), worst(report));
    }
}

#[test]
fn report_mode_reproduces_the_weaknesses() {
    let runs = run("formation-corridor");
    // The report's switch enters late and exits early: a shorter window than improved mode,
    // and (prototype) slight contacts for DP and PN.
    for label in IMPROVED {
        let (improved, report) = (find(&runs, label), find(&runs, &format!("{label} (report)")));
        assert!(window(report, 1).0 > window(improved, 1).0, "{label}: report mode should enter later");
        assert!(window(report, 1).1 < window(improved, 1).1, "{label}: report mode should exit earlier");
    }
    for label in ["DP (report)", "PN (report)"] {
        let min = find(&runs, label).obstacle_clearance.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(min < 0.0, "{label}: the report-mode contact is gone ({min})");
    }
}

#[test]
fn item13_moving_obstacle_sharp_turn_and_plain_pn() {
    for name in ["formation-moving", "formation-sharp-turn"] {
        let runs = run(name);
        for label in IMPROVED {
            let tr = find(&runs, label);
            wheel_limits_hold(tr);
            let obstacle = tr.obstacle_clearance.iter().copied().fold(f64::INFINITY, f64::min);
            let robots = tr.robot_clearance.iter().copied().fold(f64::INFINITY, f64::min);
            assert!(obstacle > 0.0 && robots > 0.0, "{name} {label}: clearances {obstacle} {robots}");
        }
    }
    // Without the crossing rule the moving obstacle hits the formation (the test is meaningful).
    let sc = FormationScenario::builtin("formation-moving").unwrap();
    let mut spec = sc.variants().unwrap()[1].1.clone();
    spec.crossing = Some(nonholo::formation::CrossingParams { enabled: false, ..Default::default() });
    let tr = FormationSim::new(&spec, None).unwrap().rollout(4000, Record::Full, false).unwrap();
    assert!(tr.obstacle_clearance.iter().any(|&c| c < 0.0));
    // Plain PN diverges after a priority stop (the spec's prototype: 20 m); the fix does not.
    let runs = run("formation-open");
    let plain = find(&runs, "plain PN");
    assert!(plain.metrics[2].max_error_settled > 5.0, "plain PN: {}", plain.metrics[2].max_error_settled);
    assert!(find(&runs, "PN").metrics.iter().all(|m| m.max_error_settled < 0.5));
}

#[test]
fn item14_determinism_and_batch_equals_single() {
    let spec = FormationScenario::builtin("formation-corridor").unwrap().variants().unwrap()[8].1.clone();
    assert_eq!(spec.ttc(), TtcKind::Pn);
    let starts = vec![
        spec.starts.clone(),
        vec![[0.1, 0.0, 0.05], [-1.2, 0.6, -0.2], [-1.4, -0.6, 0.3]],
        vec![[0.0, 0.1, 0.0], [-0.9, -0.4, 0.0], [-0.9, 0.4, 0.0]],
    ];
    let batch = FormationSim::new(&spec, Some(starts.clone())).unwrap();
    let a = batch.rollout(3000, Record::Full, true).unwrap();
    let b = batch.rollout(3000, Record::Full, false).unwrap();
    assert_eq!(a, b);
    for (e, row) in starts.iter().enumerate() {
        let single = FormationSim::new(&spec, Some(vec![row.clone()]))
            .unwrap()
            .rollout(3000, Record::Full, false)
            .unwrap();
        let k = 3;
        for t in 0..=3000 {
            assert_eq!(&single.pose[t * k * 3..][..k * 3], &a.pose[(t * 3 + e) * k * 3..][..k * 3]);
        }
        for r in 0..k {
            assert_eq!(single.metrics[r], a.metrics[e * k + r]);
        }
    }
    // The final-only record gives the same metrics and final poses.
    let f = batch.rollout(3000, Record::Final, true).unwrap();
    assert_eq!(f.metrics, a.metrics);
    assert_eq!(&f.pose[..], &a.pose[3000 * 3 * 9..]);
}

#[test]
fn builtins_are_named_as_their_files_and_round_trip() {
    for (name, _) in nonholo_sim::formation::builtin_formation_scenarios() {
        let sc = FormationScenario::builtin(name).unwrap();
        assert_eq!(sc.name, name);
        let again = FormationScenario::from_toml_str(&sc.to_toml_string().unwrap()).unwrap();
        assert_eq!(again, sc);
        assert!(FormationScenario::builtin_source(name).unwrap().contains(name));
    }
}

#[test]
fn specs_are_checked_with_paths() {
    let bad = |src: &str| FormationScenario::from_toml_str(src).unwrap_err().to_string();
    let base = "name = \"x\"\ndescription = \"y\"\nduration = 1.0\n[formation]\n";
    assert!(
        bad(&format!("{base}ttc = \"foo\"")).starts_with("formation.ttc"),
        "{}",
        bad(&format!("{base}ttc = \"foo\""))
    );
    assert!(bad(&format!("{base}followers = [[-1.0, 0.0]]\nstarts = [[0,0,0],[0,0,0]]"))
        .starts_with("formation.followers"));
    assert!(bad(&format!("{base}starts = [[0.0, 0.0, 0.0]]")).contains("starts"));
    assert!(bad(&format!("{base}[[variants]]\nname = \"a\"\ndt = -1.0")).starts_with("variants[0].dt"));
    assert!(bad(&format!("{base}tie_brake = 0.1")).contains("tie_brake"));
    let gains = "{ttc = {kind = \"flc\", k_v = 1.0, k_w = -1.0}, blend = {k1_min = 0.5, k2_max = 0.5, k3_max = 0.5, d_ko = 0.4, d_kv = 0.4, k_oac = 1.0, k_vac = 1.0}, wheel_max = 10.0}";
    let e = bad(&format!("{base}robots = [{gains}, {gains}, {gains}]"));
    assert!(e.starts_with("formation.robots[0].ttc.k_w"), "{e}");
    let mut spec = FormationSpec::of(TtcKind::Npi);
    spec.preset = Preset::Report;
    let p = spec.params().unwrap();
    assert_eq!(p.supervisor.mode, nonholo::formation::SupervisorMode::Report);
    assert!(FormationSim::new(&spec, None).unwrap().rollout(0, Record::Full, false).is_err());
    assert!(FormationSim::new(&spec, Some(vec![])).is_err());
}

/// The spherical formation (beyond both sources): no robot or obstacle contact under either
/// supervisor, settled errors, the convoy in the corridor restored by 35 s, torques and rates
/// recorded; batch == single.
#[test]
fn spherical_formation_built_in() {
    let runs = run("formation-spherical");
    for label in ["Spherical", "Spherical (report)"] {
        let tr = find(&runs, label);
        assert!(tr.spherical);
        no_robot_contact(label, tr);
        let min_obstacle = tr.obstacle_clearance.iter().copied().fold(f64::INFINITY, f64::min);
        // The report's supervisor switches on the current pose only: a follower grazes a
        // corridor wall (its weakness 1, as with the differential drives); the improved one
        // keeps clear.
        if label == "Spherical" {
            assert!(min_obstacle > 0.05, "{label}: obstacle clearance {min_obstacle}");
        } else {
            assert!(min_obstacle < 0.0, "{label}: the report mode's weakness is gone? {min_obstacle}");
        }
        for (i, m) in tr.metrics.iter().enumerate() {
            // The report's instant p/q changes move the virtual robot by up to 0.6 m at once.
            let bound = if label == "Spherical" { 0.12 } else { 1.2 };
            assert!(m.max_error_settled < bound, "{label} robot {i}: {}", m.max_error_settled);
            assert!(m.max_wheel > 0.5 && m.max_command > 0.0, "{label} robot {i}: rates / torques recorded");
        }
        for w in &tr.windows {
            let (_, end) = w.closed.expect("the corridor closes both followers into the convoy");
            assert!(end < 35.0, "{label}: convoy until {end}");
        }
    }
    let tr = find(&runs, "Spherical");
    assert!(tr.metrics.iter().all(|m| m.mse_settled < 2e-3), "{:?}", tr.metrics);
    let spec = FormationScenario::builtin("formation-spherical").unwrap().variants().unwrap()[0].1.clone();
    let starts = vec![spec.starts.clone(), vec![[0.1, 0.0, 0.05], [-1.2, 0.7, -0.2], [-1.4, -0.8, 0.3]]];
    let batch =
        FormationSim::new(&spec, Some(starts.clone())).unwrap().rollout(2000, Record::Final, true).unwrap();
    for (e, row) in starts.into_iter().enumerate() {
        let single =
            FormationSim::new(&spec, Some(vec![row])).unwrap().rollout(2000, Record::Final, false).unwrap();
        assert_eq!(&single.metrics[..], &batch.metrics[e * 3..][..3]);
        assert_eq!(&single.pose[..], &batch.pose[e * 9..][..9]);
    }
}

#[test]
fn spherical_specs_are_checked_with_paths() {
    let bad = |src: &str| FormationScenario::from_toml_str(src).unwrap_err().to_string();
    let base = "name = \"x\"\ndescription = \"y\"\nduration = 1.0\n[formation]\n";
    for (src, path) in [
        ("ttc = \"pn\"\nspherical = {}", "formation.ttc"),
        ("wheel_radius = 0.03\nspherical = {}", "formation.wheel_radius"),
        ("spherical = { horizon = 0.0 }", "formation.spherical.horizon"),
        ("spherical = { max_error = -1.0 }", "formation.spherical.max_error"),
        (
            "spherical = { vehicle_repulsion = { eta = 1.0, sigma = 0.0 } }",
            "formation.spherical.vehicle_repulsion.sigma",
        ),
        ("spherical = { robot = { radius = -0.1 } }", "formation.spherical.robot.radius"),
        ("spherical = { horizn = 0.5 }", "formation.spherical"),
    ] {
        let e = bad(&format!("{base}{src}"));
        assert!(e.starts_with(path), "{src}: {e}");
    }
    let spec = FormationSpec::spherical();
    assert!(spec.model().is_err() && spec.validate().is_ok());
    assert_eq!(spec.label(), "SPHERICAL");
}

#[test]
fn print_summary() {
    for (name, _) in nonholo_sim::formation::builtin_formation_scenarios() {
        for r in run(name) {
            let m = &r.trajectory.metrics;
            let min = |f: fn(&nonholo_sim::formation::RobotMetrics) -> f64| {
                m.iter().map(f).fold(f64::INFINITY, f64::min)
            };
            println!(
                "{name:22} {:14} mse {:.4}/{:.4}/{:.4} settled max {:.2}/{:.2}/{:.2} robot clr {:.3} obstacle clr {:.3}",
                r.label, m[0].mse, m[1].mse, m[2].mse, m[0].max_error_settled, m[1].max_error_settled,
                m[2].max_error_settled, min(|x| x.min_robot_clearance), min(|x| x.min_obstacle_clearance)
            );
        }
    }
}

/// Formation `e`'s values of a batch array laid out `(rows, N, per)`.
fn formation_column<T: Copy>(all: &[T], n: usize, e: usize, per: usize) -> Vec<T> {
    all.chunks_exact(n * per).flat_map(|row| row[e * per..(e + 1) * per].iter().copied()).collect()
}

/// The lane groups of the formation step (8 formations at once, the rest one by one) give
/// every formation of a batch what it gets alone, bit for bit, in every array of the record:
/// every built-in differential-drive variant (obstacles, moving ones, the report's mode), 11
/// perturbed starts (a group of 8 and three single runs), parallel and serial.
#[test]
fn lane_groups_equal_single_runs_bit_for_bit() {
    let mut g = nonholo::math::SplitMix64::new(11);
    for (name, _) in nonholo_sim::formation::builtin_formation_scenarios() {
        let sc = FormationScenario::builtin(name).unwrap();
        for (label, spec) in sc.variants().unwrap() {
            if spec.spherical.is_some() {
                continue;
            }
            let base = sc.starts.first().cloned().unwrap_or_else(|| spec.starts.clone());
            let starts: Vec<Vec<[f64; 3]>> =
                (0..11).map(|_| base.iter().map(|p| p.map(|v| v + g.range(-0.05, 0.05))).collect()).collect();
            let dt = spec.params().unwrap().dt;
            let steps = ((sc.duration / dt) as usize).min(2500);
            let sim = FormationSim::new(&spec, Some(starts.clone())).unwrap();
            let batch = sim.rollout(steps, Record::Full, true).unwrap();
            assert_eq!(batch, sim.rollout(steps, Record::Full, false).unwrap(), "{name}/{label}: parallel");
            let (n, k) = (starts.len(), batch.k);
            for (e, row) in starts.into_iter().enumerate() {
                let one = FormationSim::new(&spec, Some(vec![row]))
                    .unwrap()
                    .rollout(steps, Record::Full, false)
                    .unwrap();
                let what = format!("{name}/{label}, formation {e}");
                assert_eq!(one.pose, formation_column(&batch.pose, n, e, k * 3), "{what}: pose");
                assert_eq!(one.target, formation_column(&batch.target, n, e, k * 3), "{what}: target");
                assert_eq!(one.command, formation_column(&batch.command, n, e, k * 2), "{what}: command");
                assert_eq!(one.wheels, formation_column(&batch.wheels, n, e, k * 2), "{what}: wheels");
                assert_eq!(one.weights, formation_column(&batch.weights, n, e, k * 3), "{what}: weights");
                assert_eq!(one.flags, formation_column(&batch.flags, n, e, k), "{what}: flags");
                let clear = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
                assert!(
                    clear(&one.robot_clearance, &formation_column(&batch.robot_clearance, n, e, k)),
                    "{what}"
                );
                assert!(
                    clear(&one.obstacle_clearance, &formation_column(&batch.obstacle_clearance, n, e, k)),
                    "{what}"
                );
                assert_eq!(one.p, formation_column(&batch.p, n, e, k - 1), "{what}: p");
                assert_eq!(one.q, formation_column(&batch.q, n, e, k - 1), "{what}: q");
                // Debug text: equal for equal bits, NaN included (a settled mean of a short run).
                let text = |v: &dyn core::fmt::Debug| format!("{v:?}");
                assert_eq!(text(&one.metrics), text(&batch.metrics[e * k..(e + 1) * k].to_vec()), "{what}");
                assert_eq!(
                    text(&one.windows),
                    text(&batch.windows[e * (k - 1)..(e + 1) * (k - 1)].to_vec()),
                    "{what}"
                );
            }
        }
    }
}
