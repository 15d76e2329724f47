//! Batch simulation: 10,000 unicycles tracking a circle with the FL law, RK4, dt = 0.01 s.
//! The Python side (`benches/bench_batch.py`) measures the same rollout against NumPy.
//!
//! Run with `cargo bench -p nonholo-benches --bench batch` (release; debug builds are slow).

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nonholo::math::{F64Lanes, Lane};
use nonholo::prelude::*;
use nonholo_sim::systems::{PlanarController, PlanarPlant};
use nonholo_sim::{BatchSim, SimSettings};

/// Seeded start states: a deterministic low-discrepancy spread around the circle.
fn starts(n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|i| {
            let a = i as f64 * 0.618_033_988_749_895 * core::f64::consts::TAU;
            let r = 2.0 + 0.5 * ((i * 7919) % 1000) as f64 / 1000.0;
            Vector3::new(r * a.cos(), r * a.sin(), (i as f64 * 1.3).sin() * 3.0)
        })
        .collect()
}

fn circle() -> Circle<f64> {
    Circle::new(2.0, 0.5, [0.0, 0.0], 0.0).unwrap()
}

fn bench_single(c: &mut Criterion) {
    let model = Unicycle::default();
    let reference = circle();
    let mut ctrl = FeedbackLinearization::new(model, FlSettings::default()).unwrap();
    let mut g = c.benchmark_group("single_robot");
    g.throughput(Throughput::Elements(1));
    g.bench_function("fl_control", |b| {
        let x = Vector3::new(2.5, 0.1, 1.0);
        b.iter(|| ctrl.control(&Context::new(black_box(1.0), black_box(&x), &reference)).unwrap())
    });
    g.bench_function("rk4_step", |b| {
        let x = Vector3::new(2.5, 0.1, 1.0);
        let u = Vector2::new(0.5, 0.2);
        b.iter(|| Integrator::Rk4.step_unchecked(&model, 0.0, black_box(&x), black_box(&u), 0.01))
    });
    g.finish();
}

fn bench_batch(c: &mut Criterion) {
    let mut g = c.benchmark_group("batch_fl_circle_rk4");
    g.sample_size(10);
    let steps = 1000;
    for &(n, parallel) in &[(10_000usize, true), (10_000, false)] {
        g.throughput(Throughput::Elements((n * steps) as u64));
        let x0 = starts(n);
        let plant = PlanarPlant::Unicycle(Unicycle::default());
        let ctrl = PlanarController::feedback_linearization(plant, FlSettings::default()).unwrap();
        let reference = AnyReference::Circle(circle());
        let settings = SimSettings { dt: 0.01, integrator: Integrator::Rk4, t0: 0.0, parallel };
        let label = if parallel { "parallel" } else { "serial" };
        g.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| {
            b.iter(|| {
                let mut sim = BatchSim::new(plant, ctrl.clone(), reference.clone(), &x0, settings).unwrap();
                // stride = steps: record only the first and the last state.
                black_box(sim.rollout(steps, steps).unwrap())
            })
        });
    }
    g.finish();
}

fn bench_sincos(c: &mut Criterion) {
    let xs: Vec<f64> =
        (0..10_000).map(|i| (i as f64 * 0.618_033_988_749_895).fract() * 20.0 - 10.0).collect();
    let mut g = c.benchmark_group("sincos_10k");
    g.throughput(Throughput::Elements(xs.len() as u64));
    g.bench_function("nonholo", |b| {
        b.iter(|| {
            xs.iter()
                .map(|&x| {
                    let (s, c) = nonholo::math::sin_cos_f64(x);
                    s + c
                })
                .sum::<f64>()
        })
    });
    // The same kernel over 8 lanes (what the batch kernel runs; baseline SSE2 here, the batch
    // switches to AVX2 at run time).
    g.bench_function("nonholo_lanes8", |b| {
        b.iter(|| {
            xs.chunks_exact(8)
                .map(|c| {
                    let (s, c) = F64Lanes::<8>::load(c, 0).sin_cos();
                    (s + c).0.iter().sum::<f64>()
                })
                .sum::<f64>()
        })
    });
    g.bench_function("libm", |b| {
        b.iter(|| {
            xs.iter()
                .map(|&x| {
                    let (s, c) = x.sin_cos();
                    s + c
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

/// A controller the batch does not recognise, so it steps one environment at a time: the scalar
/// path the lane kernel replaces (same maths, same bits).
#[derive(Clone)]
struct OneAtATime<C>(C);

impl<C: Controller<f64, 3, 2>> Controller<f64, 3, 2> for OneAtATime<C> {
    fn control(&mut self, ctx: &Context<'_, f64, 3>) -> Result<Command<f64, 2>> {
        self.0.control(ctx)
    }
}

/// Lane kernel vs one environment at a time, serial (one core), for the combinations the
/// kernel covers: unicycle and saturating diff-drive, RK4 and Euler.
fn bench_lanes_vs_scalar(c: &mut Criterion) {
    let mut g = c.benchmark_group("batch_lanes_vs_scalar");
    g.sample_size(10);
    let (n, steps) = (10_000usize, 200usize);
    g.throughput(Throughput::Elements((n * steps) as u64));
    let x0 = starts(n);
    let reference = AnyReference::Circle(circle());
    let plants = [
        ("unicycle", PlanarPlant::Unicycle(Unicycle::default())),
        ("diffdrive", PlanarPlant::DiffDrive(DiffDrive::default())),
    ];
    for (name, plant) in plants {
        for integrator in [Integrator::Rk4, Integrator::Euler] {
            let ctrl = PlanarController::feedback_linearization(plant, FlSettings::default()).unwrap();
            let settings = SimSettings { dt: 0.01, integrator, t0: 0.0, parallel: false };
            let id = format!("{name}_{}", integrator.name());
            g.bench_function(BenchmarkId::new("lanes", &id), |b| {
                b.iter(|| {
                    let sim = BatchSim::new(plant, ctrl.clone(), reference.clone(), &x0, settings).unwrap();
                    assert!(sim.uses_lanes());
                    black_box({ sim }.rollout(steps, steps).unwrap())
                })
            });
            g.bench_function(BenchmarkId::new("scalar", &id), |b| {
                b.iter(|| {
                    let one = OneAtATime(ctrl.clone());
                    let sim = BatchSim::new(plant, one, reference.clone(), &x0, settings).unwrap();
                    black_box({ sim }.rollout(steps, steps).unwrap())
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench_sincos, bench_single, bench_batch, bench_lanes_vs_scalar);
criterion_main!(benches);
