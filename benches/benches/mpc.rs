//! Online linear MPC step (spec `mpc-apf.md` §9, §11.3): one `Controller::control` call =
//! re-linearise about the reference + update the clarabel QP in place + solve (+ polish) + map
//! to `(v, ω)`. Horizons `N = 10` (the spec) and `N = 30`; condensed and sparse formulations;
//! LTI-at-`t` on the spec's circle and LTV along the horizon on a lemniscate; with and without
//! the exact polish, and with the active-set hot start (clarabel only when the previous active
//! set fails its KKT check).
//!
//! The states replay a recorded closed loop (first 10 s from the spec's initial pose, when the
//! input bounds are active, then converged tracking), so the solver sees realistic active sets.
//!
//! Run with `cargo bench -p nonholo-benches --bench mpc` (release; debug builds are >10× slower).

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use nonholo::control::{Context, Controller};
use nonholo::math::Vector3;
use nonholo::models::Unicycle;
use nonholo::reference::{AnyReference, Circle, Lemniscate, Reference};
use nonholo_mpc::condensed::MpcWeights;
use nonholo_mpc::online::{InputBounds, LinearMpc, Linearization, MpcSettings};
use nonholo_mpc::qp::Formulation;
use std::time::Duration;

const T: f64 = 0.02;
const STEPS: usize = 500;

/// Variant of the step: clarabel + polish, clarabel alone, or the default path (the hot start,
/// the exact dual active-set step, clarabel only when both fail).
#[derive(Clone, Copy, PartialEq)]
enum Variant {
    Polish,
    NoPolish,
    HotStart,
}

fn settings(
    n: usize,
    formulation: Formulation,
    linearization: Linearization,
    variant: Variant,
) -> MpcSettings {
    MpcSettings {
        weights: MpcWeights { horizon: n, ..MpcWeights::default() },
        formulation,
        linearization,
        polish: variant != Variant::NoPolish,
        hot_start: variant == Variant::HotStart,
        // clarabel's rows measure clarabel; the hot-start rows the default path (hot start,
        // then the exact dual active-set step).
        active_set: variant == Variant::HotStart,
        input_bounds: if linearization == Linearization::AlongHorizon {
            InputBounds::FromLimits
        } else {
            InputBounds::Fixed
        },
        ..MpcSettings::default()
    }
}

/// `(t, q)` of a closed loop of `STEPS` steps with the exact-arc plant.
fn record(reference: &dyn Reference<f64>, q0: Vector3<f64>, s: MpcSettings) -> Vec<(f64, Vector3<f64>)> {
    let mut mpc = LinearMpc::new(s).expect("valid settings");
    let mut q = q0;
    let mut out = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        let t = k as f64 * T;
        out.push((t, q));
        let cmd = mpc.control(&Context::new(t, &q, reference).with_dt(T)).expect("control");
        q = Unicycle::arc_step(&q, &cmd.u, T);
    }
    out
}

fn scenarios() -> Vec<(&'static str, AnyReference<f64>, Vector3<f64>, Linearization)> {
    let circle = Circle::new(1.5, -0.3, [0.0, 0.0], core::f64::consts::FRAC_PI_2).expect("circle");
    let lemniscate = Lemniscate::new(1.5, 0.2, [0.0, 0.0]).expect("lemniscate");
    let l0 = lemniscate.sample(0.0);
    vec![
        ("lti_circle", circle.into(), Vector3::new(-0.3, 1.2, 0.0), Linearization::AtTime),
        (
            "ltv_lemniscate",
            lemniscate.into(),
            Vector3::new(l0.pos[0] - 0.2, l0.pos[1] + 0.25, l0.heading() + 0.3),
            Linearization::AlongHorizon,
        ),
    ]
}

fn bench_step(c: &mut Criterion) {
    for (name, reference, q0, linearization) in scenarios() {
        for variant in [Variant::Polish, Variant::NoPolish, Variant::HotStart] {
            if variant == Variant::NoPolish && linearization == Linearization::AlongHorizon {
                continue;
            }
            let prefix = match variant {
                Variant::Polish => "mpc_step",
                Variant::NoPolish => "mpc_step_no_polish",
                Variant::HotStart => "mpc_step_hot_start",
            };
            let mut group = c.benchmark_group(format!("{prefix}/{name}"));
            for n in [10usize, 30] {
                let states =
                    record(&reference, q0, settings(n, Formulation::Condensed, linearization, variant));
                for formulation in [Formulation::Condensed, Formulation::Sparse] {
                    let mut mpc = LinearMpc::new(settings(n, formulation, linearization, variant))
                        .expect("valid settings");
                    let id = BenchmarkId::new(format!("{formulation:?}").to_lowercase(), format!("N{n}"));
                    let mut k = 0;
                    group.bench_function(id, |b| {
                        b.iter(|| {
                            let (t, q) = &states[k];
                            k = (k + 1) % STEPS;
                            black_box(
                                mpc.control(&Context::new(*t, q, &reference).with_dt(T)).expect("control"),
                            )
                        })
                    });
                }
            }
            group.finish();
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(40)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = bench_step
}
criterion_main!(benches);
