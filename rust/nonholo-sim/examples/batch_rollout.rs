//! A batch rollout from Rust: a [`SystemSpec`] written as TOML (a unicycle, a circle, two
//! obstacles on it, FL + APF), the same system with plain feedback linearisation built by
//! changing the spec's types, 64 seeded random starts each, one [`BatchSim`] rollout per
//! controller, and the per-robot metrics of `nonholo_sim::metrics` summarised.
//!
//! `cargo run -q -p nonholo-sim --example batch_rollout` (CI runs it after `cargo test`); the
//! maths of FL + APF is in `docs/potential.md`, the spec's fields in `docs/scenarios.md`.
//!
//! [`BatchSim`]: nonholo_sim::BatchSim

use std::time::Instant;

use nonholo::control::FlSettings;
use nonholo::math::SplitMix64;
use nonholo_sim::metrics::{batch_metrics, MetricSettings};
use nonholo_sim::system::{Batch, ControllerSpec, Planar};
use nonholo_sim::SystemSpec;

/// The system: every number of a run is in this spec (the format of a scenario's system).
const SYSTEM: &str = r#"
dt = 0.01
robot_radius = 0.15
plant = { model = "unicycle", v_min = -1.0, v_max = 1.5, omega_max = 3.0 }
reference = { kind = "circle", radius = 3.0, omega = 0.25 }
agents = [{ controller = { kind = "fl_apf", potential = { kind = "tanh", eta = 4.0, sigma = 2.0 } } }]
obstacles = [
    { shape = { kind = "circle", radius = 0.3 }, motion = { kind = "static", position = [1.62, 2.52] } },
    { shape = { kind = "circle", radius = 0.3 }, motion = { kind = "static", position = [-2.40, 1.80] } },
]
"#;

/// Environments of the batch and steps of the rollout (15 s at 100 Hz: past both obstacles).
const ENVS: usize = 64;
const STEPS: usize = 1500;

/// `ENVS` start poses `[x, y, θ]` near the circle's start `(3, 0)`, heading roughly along it;
/// environment `i` draws from its own stream, so the starts do not depend on `ENVS`.
fn starts(seed: u64) -> Vec<f64> {
    (0..ENVS as u64)
        .flat_map(|i| {
            let mut rng = SplitMix64::stream(seed, i);
            [rng.range(2.4, 3.6), rng.range(-0.6, 0.6), rng.range(0.8, 2.4)]
        })
        .collect()
}

/// Runs `spec` from the starts and prints one line of metrics; returns the collisions.
fn run(label: &str, spec: &SystemSpec, starts: &[f64]) -> Result<f64, Box<dyn std::error::Error>> {
    let mut sim = spec.build(&Batch::from_starts(starts.to_vec()))?;
    let clock = Instant::now();
    let traj = sim.rollout(STEPS, 1)?;
    let elapsed = clock.elapsed().as_secs_f64();
    let metrics = batch_metrics(&traj, &MetricSettings::default());
    let col = |key: &'static str| metrics.iter().map(move |m| m[key]);
    let collisions: f64 = col("collisions").sum();
    let min_clearance = col("min_clearance").fold(f64::INFINITY, f64::min);
    let final_error = col("final_error").fold(0.0, f64::max);
    let rms = col("rms_ex").zip(col("rms_ey")).map(|(x, y)| x.hypot(y)).sum::<f64>() / ENVS as f64;
    println!(
        "{label:<6} envs={} steps={STEPS} lanes={} collisions={collisions} min_clearance={min_clearance:.4} \
         max_final_error={final_error:.2e} mean_rms_error={rms:.4} rollout_s={elapsed:.3}",
        sim.n_envs(),
        sim.uses_lanes(),
    );
    Ok(collisions)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let apf: SystemSpec = toml::from_str(SYSTEM)?;
    // The same system with plain feedback linearisation: the spec is data, edited as types.
    let mut fl = apf.clone();
    fl.agents[0].controller =
        ControllerSpec::FeedbackLinearization(Planar { settings: FlSettings::default(), model: None });

    let starts = starts(7);
    let with_apf = run("FL+APF", &apf, &starts)?;
    let without = run("FL", &fl, &starts)?;
    // What the example shows: the potential field removes the contacts plain FL has.
    assert_eq!(with_apf, 0.0, "FL + APF touched an obstacle");
    assert!(without > 0.0, "plain FL was expected to touch the obstacles on the circle");
    Ok(())
}
