//! NMPC closed loop on the benchmark course (`nonholo_mpc::nmpc::course`): unicycle, `N = 20`,
//! `Δt = 0.05 s`, `|v| ≤ 1`, `|ω| ≤ 2`, RK4, six discs 0.40–0.50 m off a diamond, robot radius
//! 0.2 m, margin 0.1 m, 800 steps (one lap). Each configuration runs the whole loop `REPEATS`
//! times; the per-step wall times of all repeats give the median and p99. Also printed: SQP and
//! QP iterations per step, collisions (steps with a negative clearance of the robot's disc),
//! the minimum clearance and the position RMS.
//!
//! Configurations: the default QP solver (the structured Riccati interior point) and clarabel,
//! each as SQP to convergence (the default, at most 5 iterations) and as a real-time iteration
//! (one QP per step).
//!
//! Then the CBF safety filter (`nonholo_mpc::safety`) around feedback linearisation on the same
//! course (Δt = 0.02 s, 2000 steps × `REPEATS`): the step time of the bare law and of the
//! filtered one (inner law + filter: a QP only when a barrier binds), the share of filtered
//! steps, collisions and the minimum clearance.
//!
//! `cargo bench -p nonholo-benches --bench nmpc` (release). Timing is printed, never asserted.

use nonholo::control::{Context, Controller, FeedbackLinearization, FlSettings};
use nonholo::math::{wrap_angle, Vector2, Vector3};
use nonholo::models::{Dynamics, Unicycle, UnicycleBounds};
use nonholo::obstacles::ObstacleField;
use nonholo::reference::{Diamond, Reference};
use nonholo_mpc::nmpc::course::{benchmark_course, START, STEPS};
use nonholo_mpc::nmpc::{Nmpc, NmpcSettings, QpSolver};
use nonholo_mpc::safety::{SafetyFilter, SafetySettings, MODE_FILTERED};
use std::time::Instant;

const REPEATS: usize = 5;

fn main() {
    let (diamond, field) = benchmark_course();
    let plant = Unicycle::default();
    println!("NMPC benchmark course: {STEPS} closed-loop steps x {REPEATS} repeats per configuration");
    println!(
        "{:<28} {:>10} {:>10} {:>8} {:>8} {:>10} {:>12} {:>9}",
        "configuration", "median us", "p99 us", "SQP it", "QP it", "collisions", "min clear m", "RMS m"
    );
    for (solver, name) in [(QpSolver::Riccati, "riccati"), (QpSolver::Clarabel, "clarabel")] {
        for (sqp, mode) in [(5, "SQP"), (1, "RTI")] {
            let settings = NmpcSettings { qp_solver: solver, max_sqp_iter: sqp, ..NmpcSettings::default() };
            let (mut times, mut sqp_it, mut qp_it) = (Vec::with_capacity(STEPS * REPEATS), 0u64, 0u64);
            let (mut collisions, mut clearance, mut rms) = (0, f64::INFINITY, 0.0);
            for _ in 0..REPEATS {
                let Ok(mut mpc) = Nmpc::new(plant, settings.clone()) else { panic!("valid settings") };
                let mut x = Vector3::from(START);
                let mut sq = 0.0;
                for k in 0..STEPS {
                    let t = k as f64 * 0.05;
                    let u = mpc.step(t, &x, &diamond, Some(&field));
                    let info = mpc.info();
                    times.push(info.solve_time_ns as f64 / 1e3);
                    sqp_it += u64::from(info.sqp_iterations);
                    qp_it += u64::from(info.qp_iterations);
                    x = plant.rk4_step(t, &x, &u, 0.05);
                    x[2] = wrap_angle(x[2]);
                    let r = diamond.sample(t + 0.05);
                    sq += (x[0] - r.pos[0]).powi(2) + (x[1] - r.pos[1]).powi(2);
                    let c = field.signed_distance(&Vector2::new(x[0], x[1]), 0.2, t + 0.05);
                    collisions += usize::from(c < 0.0);
                    clearance = clearance.min(c);
                }
                rms = (sq / STEPS as f64).sqrt();
            }
            times.sort_by(f64::total_cmp);
            let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
            let steps = (STEPS * REPEATS) as f64;
            println!(
                "{:<28} {:>10.1} {:>10.1} {:>8.2} {:>8.2} {:>10} {:>12.4} {:>9.4}",
                format!("{name} {mode}"),
                at(0.5),
                at(0.99),
                sqp_it as f64 / steps,
                qp_it as f64 / sqp_it as f64,
                collisions,
                clearance,
                rms
            );
        }
    }
    safety_filter(&diamond, &field);
}

/// FL alone and inside the safety filter on the course: per-step time, filtered share,
/// collisions, minimum clearance.
fn safety_filter(diamond: &Diamond<f64>, field: &ObstacleField) {
    const DT: f64 = 0.02;
    const FL_STEPS: usize = 2000;
    let plant = Unicycle { bounds: UnicycleBounds { v_min: -1.0, v_max: 1.0, omega_max: 2.0 } };
    let fl = || FeedbackLinearization::new(plant, FlSettings::default()).expect("valid settings");
    println!();
    println!("CBF safety filter around FL on the course: {FL_STEPS} steps of {DT} s x {REPEATS} repeats");
    println!(
        "{:<28} {:>10} {:>10} {:>10} {:>10} {:>12}",
        "controller", "median us", "p99 us", "filtered", "collisions", "min clear m"
    );
    for filtered in [false, true] {
        let (mut times, mut changed, mut collisions, mut clearance) =
            (Vec::with_capacity(FL_STEPS * REPEATS), 0usize, 0usize, f64::INFINITY);
        for _ in 0..REPEATS {
            let mut bare = fl();
            let Ok(mut filter) = SafetyFilter::new(fl(), SafetySettings::default()) else {
                panic!("settings")
            };
            let mut x = Vector3::from(START);
            for k in 0..FL_STEPS {
                let t = k as f64 * DT;
                let ctx = Context::new(t, &x, diamond).with_dt(DT).with_obstacles(Some(field));
                let start = Instant::now();
                let cmd = if filtered { filter.control(&ctx) } else { bare.control(&ctx) };
                times.push(start.elapsed().as_nanos() as f64 / 1e3);
                let Ok(cmd) = cmd else { panic!("control failed") };
                changed += usize::from(filtered && filter.mode() == MODE_FILTERED);
                x = plant.rk4_step(t, &x, &plant.saturate(&cmd.u).0, DT);
                x[2] = wrap_angle(x[2]);
                let c = field.signed_distance(&Vector2::new(x[0], x[1]), 0.2, t + DT);
                collisions += usize::from(c < 0.0);
                clearance = clearance.min(c);
            }
        }
        times.sort_by(f64::total_cmp);
        let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
        let name = if filtered { "FL + safety filter" } else { "FL (bare)" };
        let share = changed as f64 / (FL_STEPS * REPEATS) as f64;
        println!(
            "{:<28} {:>10.2} {:>10.2} {:>9.1}% {:>10} {:>12.4}",
            name,
            at(0.5),
            at(0.99),
            100.0 * share,
            collisions,
            clearance
        );
    }
}
