//! Explicit MPC (spec `mpc-apf.md` §10–§11): one evaluation of the default 66-region law at
//! seeded random points of the box, by the no_std core reading the binary format (plain table
//! scan, and the warm-start order "last region, its neighbours, then the table" along a smooth
//! error trajectory; the scan without the bounding-box pre-check), the builder's in-memory law, the exact online QP it replaces (the
//! fallback's cost), and the off-line build of the default law.
//!
//! Run with `cargo bench -p nonholo-benches --bench explicit` (release).

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use nonholo::explicit::ExplicitLaw;
use nonholo::math::SplitMix64;
use nonholo_mpc::explicit::{build, BuildSettings, ExactBoxQp, ExplicitProblem};

fn bench_evaluate(c: &mut Criterion) {
    let problem = ExplicitProblem::default();
    let law = build(&problem, &BuildSettings::default(), |_| {}).expect("default law").law;
    let bytes = law.to_binary().expect("binary");
    let view = ExplicitLaw::<3, 2>::from_bytes(&bytes).expect("valid binary");
    let mut rng = SplitMix64::new(2024);
    let (lo, hi) = (problem.box_lo, problem.box_hi);
    let points: Vec<[f64; 3]> =
        (0..4096).map(|_| core::array::from_fn(|i| lo[i] + (hi[i] - lo[i]) * rng.uniform())).collect();
    // A smooth trajectory (closed-loop-like): small steps of a decaying spiral in the box.
    let walk: Vec<[f64; 3]> = (0..4096)
        .map(|k| {
            let t = k as f64 * 0.02;
            let a = (-0.05 * t).exp();
            [1.2 * a * (0.7 * t).cos(), 1.2 * a * (0.5 * t).sin(), 1.3 * a * (0.3 * t).cos()]
        })
        .collect();

    let mut g = c.benchmark_group("explicit_evaluate_66_regions");
    g.throughput(Throughput::Elements(1));
    let mut i = 0;
    g.bench_function("core_table_scan_random", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            black_box(view.evaluate(black_box(&points[i])))
        })
    });
    let (mut i, mut last) = (0, None);
    g.bench_function("core_warm_start_random", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            let e = view.evaluate_from(black_box(&points[i]), last);
            last = e.ok().map(|e| e.region);
            black_box(e)
        })
    });
    let mut i = 0;
    g.bench_function("core_table_scan_trajectory", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            black_box(view.evaluate(black_box(&walk[i])))
        })
    });
    let (mut i, mut last) = (0, None);
    g.bench_function("core_warm_start_trajectory", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            let e = view.evaluate_from(black_box(&walk[i]), last);
            last = e.ok().map(|e| e.region);
            black_box(e)
        })
    });
    // The same table with every bounding box widened to the whole box: the cost of the row
    // tests alone (why the bounding boxes are stored).
    let mut wide = law.clone();
    for r in &mut wide.regions {
        r.bbox_lo = lo.map(|v| v - 1.0);
        r.bbox_hi = hi.map(|v| v + 1.0);
    }
    let wide_bytes = wide.to_binary().expect("binary");
    let wide_view = ExplicitLaw::<3, 2>::from_bytes(&wide_bytes).expect("valid binary");
    let mut i = 0;
    g.bench_function("core_table_scan_random_no_bbox", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            black_box(wide_view.evaluate(black_box(&points[i])))
        })
    });
    let mut i = 0;
    g.bench_function("builder_law_table_scan_random", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            black_box(law.evaluate(black_box(&points[i])))
        })
    });
    let qp = ExactBoxQp::new(&problem.condensed().expect("condensed")).expect("H > 0");
    let mut i = 0;
    g.bench_function("exact_qp_oracle_random", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            black_box(qp.solve(black_box(&points[i])).map(|s| s.u[0]))
        })
    });
    g.finish();
}

fn bench_build(c: &mut Criterion) {
    let mut g = c.benchmark_group("explicit_build");
    g.sample_size(10);
    g.bench_function("default_law_66_regions", |b| {
        b.iter(|| {
            black_box(build(&ExplicitProblem::default(), &BuildSettings::default(), |_| {}).map(|o| o.law))
        })
    });
    g.finish();
}

criterion_group!(benches, bench_evaluate, bench_build);
criterion_main!(benches);
