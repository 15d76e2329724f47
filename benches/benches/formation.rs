//! One formation step of three robots (formation §3: supervisor, virtual followers, sensing,
//! TTC, OAC, VAC, CC, priority, saturation, filter, kinematics) for each tracking controller, in
//! the corridor with its three obstacles, from a state mid-run (the followers near each other
//! and the corridor, so the fuzzy VAC and OAC are evaluated); the same step of a formation of
//! three spherical robots (`spherical`: per robot the Taylor law with its torque cascade, the
//! obstacles' and the other robots' repulsion, RK4 of Model O); and the fuzzy engines alone,
//! with the closed-form grid centroid and with its sums tabulated (what the formations use);
//! and `formation_batch`: 100 formations through `FormationSim` (serial, `Record::Final`, the
//! obstacle-free course, starts perturbed by ±0.05 as `benches/bench_formation.py`), 200 steps,
//! throughput in robot-steps: the kernel behind the Python batch bench, without Python.
//!
//!     cargo bench -p nonholo-benches --bench formation

use criterion::{black_box, criterion_group, criterion_main, Bencher, BenchmarkId, Criterion};
use std::sync::Arc;

use nonholo::formation::{
    ArcPlan, FormationDynamics, FormationModel, FormationParams, RobotStep, SphericalFormationModel,
    SphericalFormationParams, TtcKind,
};
use nonholo::fuzzy::{FormationTable, TabulatedMamdani};
use nonholo::math::SplitMix64;
use nonholo::obstacles::{Obstacle, ObstacleField, Shape};
use nonholo_sim::formation::{FormationSim, FormationSpec, Record};

const STARTS: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [-1.4, 0.5, -0.3], [-1.3, -0.7, 0.4]];

fn corridor() -> ObstacleField {
    ObstacleField::new(vec![
        Obstacle::fixed(Shape::Circle { radius: 0.25 }, [1.75, -1.0]),
        Obstacle::fixed(Shape::Circle { radius: 0.3 }, [5.4, -2.1]),
        Obstacle::fixed(Shape::Circle { radius: 0.3 }, [5.4, -0.85]),
    ])
    .expect("valid obstacles")
}

/// Times `step` on a formation that advances with every iteration (the history grows, as in a
/// run); a fresh copy of `start` every 1000 steps keeps it inside the corridor part of the
/// course.
fn advancing<S: Clone>(b: &mut Bencher<'_>, start: &S, mut step: impl FnMut(&mut S)) {
    let mut s = start.clone();
    let mut n = 0;
    b.iter(|| {
        if n == 1000 {
            s = start.clone();
            n = 0;
        }
        n += 1;
        step(black_box(&mut s));
    })
}

fn bench_step(c: &mut Criterion) {
    let field = corridor();
    let mut group = c.benchmark_group("formation_step_3_robots");
    for kind in TtcKind::ALL {
        let model = FormationModel::corridor(FormationParams::spec(kind)).expect("valid params");
        let mut state = model.start(&STARTS, 40_000).expect("valid starts");
        let mut out = [RobotStep::default(); 3];
        // 25 s in: the followers converge on the corridor (the OAC, VAC and supervisor work).
        for _ in 0..2500 {
            model.step(&mut state, Some(&field), &mut out);
        }
        group.bench_with_input(BenchmarkId::from_parameter(kind.name()), &kind, |b, _| {
            advancing(b, &state, |s| {
                model.step(s, Some(&field), &mut out);
                black_box(&out);
            })
        });
    }
    let params = SphericalFormationParams { followers: vec![[0.8, -0.6], [0.8, 0.6]], ..Default::default() };
    let spheres = SphericalFormationModel::new(params, ArcPlan::corridor_course(), Arc::new(corridor()))
        .expect("valid params");
    let mut state = spheres.start(&STARTS, 40_000).expect("valid starts");
    let mut out = [RobotStep::default(); 3];
    for _ in 0..2500 {
        spheres.step(&mut state, &mut out);
    }
    group.bench_function("spherical", |b| {
        advancing(b, &state, |s| {
            spheres.step(s, &mut out);
            black_box(&out);
        })
    });
    group.finish();
}

fn bench_fuzzy(c: &mut Criterion) {
    let mut group = c.benchmark_group("fuzzy_inference");
    let inputs: [(FormationTable, &[f64]); 3] = [
        (FormationTable::Tracking, &[0.5, 0.3]),
        (FormationTable::ObstacleAvoiding, &[0.25, -0.5]),
        (FormationTable::VehicleAvoiding, &[0.25, 0.35, -1.0]),
    ];
    for (table, x) in inputs {
        let engine = table.engine::<f64>();
        group.bench_function(format!("{table:?}"), |b| b.iter(|| engine.infer(black_box(x))));
        let tabulated = TabulatedMamdani::new(engine);
        group.bench_function(format!("{table:?}/tabulated"), |b| b.iter(|| tabulated.infer(black_box(x))));
    }
    group.finish();
}

fn bench_batch(c: &mut Criterion) {
    let (n, steps) = (100, 200);
    let mut g = SplitMix64::new(1);
    let starts: Vec<Vec<[f64; 3]>> =
        (0..n).map(|_| STARTS.iter().map(|p| p.map(|v| v + g.range(-0.05, 0.05))).collect()).collect();
    let mut group = c.benchmark_group("formation_batch");
    group.throughput(criterion::Throughput::Elements((n * 3 * steps) as u64));
    for kind in [TtcKind::Pn, TtcKind::Npi, TtcKind::Flc] {
        let spec = FormationSpec::of(kind);
        let sim = FormationSim::new(&spec, Some(starts.clone())).expect("valid spec");
        group.bench_function(format!("obstacle_free_100x200/{}", kind.name()), |b| {
            b.iter(|| black_box(sim.rollout(steps, Record::Final, false).expect("valid steps")))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_step, bench_fuzzy, bench_batch);
criterion_main!(benches);
