//! Spherical robot (spec `spherical.md`): one robot step = Taylor predictive law + Lyapunov
//! torque layer (with its central-difference `v̇_d`, five law evaluations) + one RK4 step of the
//! torque-driven plant, for Model O (level, default) and Model L (lean), with and without the
//! diamond's six obstacles; and the pieces alone.
//!
//! Run with `cargo bench -p nonholo-benches --bench spherical` (release).

use std::sync::Arc;

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use nonholo::control::Avoidance;
use nonholo::math::SVector;
use nonholo::obstacles::{Obstacle, ObstacleField, Shape};
use nonholo::prelude::*;

fn diamond() -> Diamond<f64> {
    Diamond::new(10.0, core::f64::consts::TAU / 80.0, [0.0, 0.0], DiamondTiming::Smooth).unwrap()
}

/// The six static obstacles of spec §6 (circles of the inflated sizes D_i).
fn obstacles() -> Arc<ObstacleField> {
    let list = [
        ([5.212, 5.212], 1.0),
        ([-2.788, 6.788], 1.0),
        ([-7.712, 2.712], 1.2),
        ([-4.788, -4.788], 1.0),
        ([3.212, -7.212], 0.8),
        ([7.288, -2.288], 0.5),
    ];
    Arc::new(
        ObstacleField::new(
            list.iter().map(|&(c, d)| Obstacle::fixed(Shape::Circle { radius: d }, c)).collect(),
        )
        .unwrap(),
    )
}

fn bench_step(c: &mut Criterion) {
    let reference = diamond();
    let mut g = c.benchmark_group("spherical_step");
    g.throughput(Throughput::Elements(1));
    for (model, name) in [(SphericalModel::Level, "level"), (SphericalModel::Lean, "lean")] {
        let robot = SphericalRobot::new(model, SphericalParams::default()).unwrap();
        let plant = SphericalDynamic::new(robot);
        // A state mid-run: off the reference, moving, leaned.
        let z = SVector::<f64, 7>::from([6.0, 4.5, 2.3, 1.0, 0.3, 2.0, -0.5]);
        let dt = 2e-3;
        for with_obstacles in [false, true] {
            let mut law = TaylorPredictive::new(robot, TaylorSettings::default()).unwrap();
            if with_obstacles {
                law = law.with_avoidance(Avoidance::new(obstacles(), 0.0).unwrap());
            }
            let label = if with_obstacles { "obstacles" } else { "free" };
            let mut cascade = TorqueCascade::new(law.clone(), TorqueSettings::default()).unwrap();
            g.bench_function(format!("{name}/{label}/taylor_torque_rk4"), |b| {
                b.iter(|| {
                    let t = black_box(10.0);
                    let cmd = cascade.control(&Context::new(t, black_box(&z), &reference)).unwrap();
                    Integrator::Rk4.step_unchecked(&plant, t, &z, &cmd.u, dt)
                })
            });
            g.bench_function(format!("{name}/{label}/taylor_law"), |b| {
                let q = SphericalDynamic::split(&z).0;
                b.iter(|| law.desired_velocity(black_box(10.0), black_box(&q), &reference).unwrap())
            });
        }
        g.bench_function(format!("{name}/rk4_step"), |b| {
            let u = Vector2::new(0.3, -0.2);
            b.iter(|| Integrator::Rk4.step_unchecked(&plant, 0.0, black_box(&z), black_box(&u), dt))
        });
    }
    // The lean-aware point (Model L): the chord estimate samples the reference four more times.
    let robot = SphericalRobot::new(SphericalModel::Lean, SphericalParams::default()).unwrap();
    let plant = SphericalDynamic::new(robot);
    let law = TaylorPredictive::new(robot, TaylorSettings::default())
        .unwrap()
        .with_tracking_point(TrackingPoint::lean_aware())
        .unwrap();
    let mut cascade = TorqueCascade::new(law, TorqueSettings::default()).unwrap();
    let z = SVector::<f64, 7>::from([6.0, 4.5, 2.3, 1.0, 0.3, 2.0, -0.5]);
    g.bench_function("lean/free/lean_aware_taylor_torque_rk4", |b| {
        b.iter(|| {
            let t = black_box(10.0);
            let cmd = cascade.control(&Context::new(t, black_box(&z), &reference)).unwrap();
            Integrator::Rk4.step_unchecked(&plant, t, &z, &cmd.u, 2e-3)
        })
    });
    g.finish();
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
