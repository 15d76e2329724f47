//! Batch simulation: 10,000 unicycles tracking a circle with the FL law, RK4, dt = 0.01 s, and
//! the same with FL + APF among six circular obstacles, built the way users build them (a
//! `SystemSpec` through the registry, which picks the lane kernel). The Python side
//! (`benches/bench_batch.py`, `benches/bench_fl_apf.py`) measures the same rollouts against
//! NumPy and Numba.
//!
//! Run with `cargo bench -p nonholo-benches --bench batch` (release; debug builds are slow).

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nonholo::control::FlApfSettings;
use nonholo::math::{F64Lanes, Lane};
use nonholo::obstacles::{Obstacle, Shape};
use nonholo::prelude::*;
use nonholo_sim::system::{Batch, ControllerSpec, Planar, PlantSpec, SystemSpec};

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

/// The starts as a batch's flat start states.
fn flat(x0: &[Vector3<f64>]) -> Vec<f64> {
    x0.iter().flat_map(|x| [x[0], x[1], x[2]]).collect()
}

/// Six circles around the reference (as `benches/bench_fl_apf.py`): centres at angle
/// `iπ/3 + 0.2`, radius 2 ± 0.45 from the origin, obstacle radius `0.2 + 0.05 i`.
fn six_circles() -> Vec<Obstacle> {
    (0..6)
        .map(|i| {
            let a = i as f64 * core::f64::consts::PI / 3.0 + 0.2;
            let r = 2.0 + if i % 2 == 0 { 0.45 } else { -0.45 };
            Obstacle::fixed(Shape::Circle { radius: 0.2 + 0.05 * i as f64 }, [r * a.cos(), r * a.sin()])
        })
        .collect()
}

/// The FL system (`apf`: FL + APF among the six circles, the tanh field of spherical §5).
fn system(plant: PlantSpec, apf: bool, integrator: Integrator) -> SystemSpec {
    let controller = if apf {
        ControllerSpec::FlApf(Planar { settings: FlApfSettings::default(), model: None })
    } else {
        ControllerSpec::FeedbackLinearization(Planar { settings: FlSettings::default(), model: None })
    };
    let mut spec = SystemSpec::single(plant, controller, circle().into(), vec![0.0; 3]);
    spec.integrator = integrator;
    if apf {
        spec.obstacles = six_circles();
        spec.robot_radius = 0.15;
    }
    spec
}

fn bench_batch(c: &mut Criterion) {
    let mut g = c.benchmark_group("batch_fl_circle_rk4");
    g.sample_size(10);
    let steps = 1000;
    let bounded = PlantSpec::Unicycle(UnicycleBounds { v_min: -1.5, v_max: 1.5, omega_max: 4.0 });
    for &(n, parallel, apf) in &[(10_000usize, true, false), (10_000, false, false), (10_000, true, true)] {
        g.throughput(Throughput::Elements((n * steps) as u64));
        let spec = system(
            if apf { bounded } else { PlantSpec::Unicycle(UnicycleBounds::default()) },
            apf,
            Integrator::Rk4,
        );
        let batch = Batch { parallel, ..Batch::from_starts(flat(&starts(n))) };
        let label = format!(
            "{}{}",
            if apf { "fl_apf_6_circles_" } else { "" },
            if parallel { "parallel" } else { "serial" }
        );
        g.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| {
            b.iter(|| {
                let mut sim = spec.build(&batch).unwrap();
                assert!(sim.uses_lanes());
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

/// Lane kernel vs one environment at a time (`Batch::scalar_only`), serial (one core), for
/// the combinations the kernel covers: unicycle and saturating diff-drive, RK4 and Euler, FL
/// and FL + APF.
fn bench_lanes_vs_scalar(c: &mut Criterion) {
    let mut g = c.benchmark_group("batch_lanes_vs_scalar");
    g.sample_size(10);
    let (n, steps) = (10_000usize, 200usize);
    g.throughput(Throughput::Elements((n * steps) as u64));
    let x0 = flat(&starts(n));
    let plants = [
        ("unicycle", PlantSpec::Unicycle(UnicycleBounds::default())),
        ("diffdrive", PlantSpec::DiffDrive(DiffDrive::default())),
    ];
    for (name, plant) in plants {
        for (integrator, apf) in
            [(Integrator::Rk4, false), (Integrator::Euler, false), (Integrator::Rk4, true)]
        {
            let spec = system(plant, apf, integrator);
            let id = format!("{name}_{}{}", integrator.name(), if apf { "_fl_apf" } else { "" });
            for (kind, scalar_only) in [("lanes", false), ("scalar", true)] {
                let batch = Batch { parallel: false, scalar_only, ..Batch::from_starts(x0.clone()) };
                g.bench_function(BenchmarkId::new(kind, &id), |b| {
                    b.iter(|| {
                        let mut sim = spec.build(&batch).unwrap();
                        assert_eq!(sim.uses_lanes(), !scalar_only);
                        black_box(sim.rollout(steps, steps).unwrap())
                    })
                });
            }
        }
    }
    g.finish();
}

criterion_group!(benches, bench_sincos, bench_single, bench_batch, bench_lanes_vs_scalar);
criterion_main!(benches);
