//! Metrics against hand-computed values, their identities, and closed-loop rollouts.

use nonholo::prelude::*;
use nonholo_sim::metrics::{
    batch_metrics, control_effort, delta_u_rms, mae, max_abs, mse, rms, settling_time, trajectory_metrics,
    MetricSettings,
};
use nonholo_sim::{BatchSim, Halt, SimSettings, Trajectory};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[test]
fn statistics_match_hand_computed_values() {
    let z = [1.0, -2.0, 2.0, 0.0];
    // Σz² = 9, Σ|z| = 5, N = 4
    assert_eq!(mse(&z), 2.25);
    assert_eq!(rms(&z), 1.5);
    assert_eq!(mae(&z), 1.25);
    assert_eq!(max_abs(&z), 2.0);
    assert_eq!(max_abs(&[-3.0, 1.0]), 3.0);
    assert_eq!(rms(&[-0.5]), 0.5);
}

#[test]
fn empty_and_nan_series() {
    for f in [rms, mae, mse, max_abs] {
        assert!(f(&[]).is_nan());
    }
    assert!(max_abs(&[1.0, f64::NAN, 5.0]).is_nan());
    assert_eq!(control_effort(&[], 0.1), 0.0);
    assert!(delta_u_rms(&[1.0, 2.0], 2).is_nan());
    assert!(settling_time(&[], &[], 0.1).is_nan());
}

#[test]
fn mse_is_rms_squared_and_mae_is_at_most_rms() {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    for n in 1..60 {
        let z: Vec<f64> = (0..n)
            .map(|_| {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                (seed >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0
            })
            .collect();
        let r = rms(&z);
        assert!(close(r * r, mse(&z), 1e-14), "n = {n}");
        assert!(mae(&z) <= r * (1.0 + 1e-15), "n = {n}");
        assert!(r <= max_abs(&z) * (1.0 + 1e-15));
    }
    // MAE = RMS for a constant-magnitude signal.
    assert!(close(mae(&[0.3, -0.3, 0.3]), rms(&[0.3, -0.3, 0.3]), 1e-15));
}

#[test]
fn settling_time_on_constructed_series() {
    let t: Vec<f64> = (0..10).map(|k| k as f64 * 0.5).collect();
    // dips below at k = 2, goes back above at k = 4, stays below from k = 6 on
    let e = [1.0, 0.2, 0.04, 0.03, 0.06, 0.07, 0.049, 0.01, 0.0, 0.001];
    assert_eq!(settling_time(&t, &e, 0.05), 3.0);
    // strictly below: a sample equal to the threshold is not settled
    let e = [1.0, 0.05, 0.01];
    assert_eq!(settling_time(&t[..3], &e, 0.05), 1.0);
    // below from the start
    assert_eq!(settling_time(&t[..3], &[0.0, 0.0, 0.0], 0.05), 0.0);
    // never settles, NaN counts as not below
    assert_eq!(settling_time(&t[..3], &[0.0, 0.0, 0.1], 0.05), f64::INFINITY);
    assert_eq!(settling_time(&t[..3], &[0.0, f64::NAN, 0.0], 0.05), 1.0);
}

#[test]
fn effort_and_increments_by_hand() {
    // rows [1, 2], [1, 0], [4, 4]: ‖u‖² = 5, 1, 32
    let u = [1.0, 2.0, 1.0, 0.0, 4.0, 4.0];
    assert_eq!(control_effort(&u, 0.5), 19.0);
    // increments [0, −2], [3, 4]: ‖Δu‖² = 4, 25, mean over 2
    assert_eq!(delta_u_rms(&u, 2), 14.5f64.sqrt());
}

#[test]
fn settings_validate() {
    assert_eq!(MetricSettings::default().settle_threshold, 0.05);
    assert!(MetricSettings::default().validate().is_ok());
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(MetricSettings { settle_threshold: bad }.validate().is_err());
    }
}

/// Applies a fixed input, whatever the state.
#[derive(Debug, Clone, Copy)]
struct ConstantInput(Vector2<f64>);

impl Controller<f64, 3, 2> for ConstantInput {
    fn control(&mut self, _ctx: &Context<'_, f64, 3>) -> Result<Command<f64, 2>> {
        Ok(Command { u: self.0, status: ControlStatus::Ok })
    }
}

#[test]
fn constant_input_rollout() {
    let u = Vector2::new(0.3, -0.2);
    let circle = Circle::new(1.0, 0.5, [0.0, 0.0], 0.0).unwrap();
    let x0 = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, -1.0, 2.0)];
    let settings = SimSettings { dt: 0.02, ..SimSettings::default() };
    let steps = 250;
    let traj = BatchSim::new(Unicycle::default(), ConstantInput(u), circle, &x0, settings)
        .unwrap()
        .rollout(steps, 1)
        .unwrap();
    let duration = steps as f64 * settings.dt;
    for m in batch_metrics(&traj, &MetricSettings::default()) {
        assert!(close(m["control_effort"], u.norm_squared() * duration, 1e-12), "{}", m["control_effort"]);
        assert_eq!(m["delta_u_rms"], 0.0);
        assert!(close(m["rms_v"], 0.3, 1e-12) && close(m["mae_v"], 0.3, 1e-12));
        assert!(m["max_omega"] == 0.2 && close(m["mse_omega"], 0.04, 1e-12));
        assert_eq!(m["halted"], 0.0);
        // The robot circles (radius 1.5) while the reference circles elsewhere: never settles.
        assert_eq!(m["settling_time"], f64::INFINITY);
    }
}

fn fl_rollout() -> Trajectory {
    let model = Unicycle::default();
    let ctrl = FeedbackLinearization::new(model, FlSettings::default()).unwrap();
    let circle = Circle::new(2.0, 0.5, [0.0, 0.0], 0.0).unwrap();
    let x0 = [Vector3::new(2.5, 0.0, 1.0), Vector3::new(0.0, 0.0, 0.0), Vector3::new(-1.0, 3.0, -2.0)];
    BatchSim::new(model, ctrl, circle, &x0, SimSettings::default()).unwrap().rollout(1500, 1).unwrap()
}

#[test]
fn closed_loop_metrics_are_consistent_with_the_series() {
    let traj = fl_rollout();
    let settings = MetricSettings::default();
    let all = batch_metrics(&traj, &settings);
    assert_eq!(all.len(), 3);
    for (env, m) in all.iter().enumerate() {
        assert_eq!(m, &trajectory_metrics(&traj, env, &settings));
        let ex = traj.error_series(env, 0);
        let ey = traj.error_series(env, 1);
        assert_eq!(m["rms_ex"], rms(&ex));
        assert_eq!(m["mae_ey"], mae(&ey));
        let e0 = ex[0].hypot(ey[0]);
        assert!(m["max_error"] >= e0);
        assert!(m["final_error"] < 1e-5, "env {env}: {}", m["final_error"]);
        assert!(close(m["mse_ex"], m["rms_ex"].powi(2), 1e-14));
        assert!(m["mae_ex"] <= m["rms_ex"] && m["mae_v"] <= m["rms_v"]);
        // Exponential decay at rate k = 2: ‖e(t)‖ = ‖e(0)‖ e^{−2t} < 0.05 after ln(‖e0‖/0.05)/2.
        let predicted = (e0 / 0.05).ln() / 2.0;
        assert!(
            (m["settling_time"] - predicted).abs() < 0.05,
            "env {env}: {} vs {predicted}",
            m["settling_time"]
        );
    }
}

#[test]
fn keys_are_stable() {
    let traj = fl_rollout();
    let m = trajectory_metrics(&traj, 0, &MetricSettings::default());
    let mut expected: Vec<String> = [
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
    for n in ["v", "omega"] {
        for s in ["rms", "mae", "mse", "max"] {
            expected.push(format!("{s}_{n}"));
        }
    }
    expected.sort();
    assert_eq!(m.keys().cloned().collect::<Vec<_>>(), expected);
}

#[test]
fn halted_flag_follows_the_halts_list() {
    let mut traj = fl_rollout();
    traj.halts.push(Halt { env: 1, agent: 0, step: 3, reason: "test".into() });
    let all = batch_metrics(&traj, &MetricSettings::default());
    assert_eq!([all[0]["halted"], all[1]["halted"], all[2]["halted"]], [0.0, 1.0, 0.0]);
}
