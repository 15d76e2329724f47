//! Explicit MPC builder against spec `mpc-apf.md` §10.3 and §15 items 8–14: region count,
//! agreement with the exact online QP, coverage, disjointness, continuity, structure, fallback
//! and serialisation (JSON and the core's binary format).

use nonholo::explicit::{
    ExplicitLaw, Fallback, OperatingPoint, PiecewiseAffineLaw, ScheduledLaw, SchedulingGrid,
};
use nonholo::math::SplitMix64;
use nonholo::models::UnicycleBounds;
use nonholo_mpc::condensed::CondensedQp;
use nonholo_mpc::error_model::Discretization;
use nonholo_mpc::explicit::{
    build, build_schedule, BuildOutput, BuildSettings, ExactBoxQp, ExplicitMpcLaw, ExplicitProblem,
    LawIoError, Progress,
};
use nonholo_mpc::linalg::DVector;
use nonholo_mpc::online::MpcSettings;
use std::sync::OnceLock;

/// Uniforms from the crate's one generator (`SplitMix64`), seeded.
struct Rng(SplitMix64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0.uniform()
    }

    fn in_box(&mut self, lo: &[f64; 3], hi: &[f64; 3]) -> [f64; 3] {
        core::array::from_fn(|i| lo[i] + (hi[i] - lo[i]) * self.uniform())
    }
}

fn default_build() -> &'static BuildOutput {
    static OUT: OnceLock<BuildOutput> = OnceLock::new();
    OUT.get_or_init(|| build(&ExplicitProblem::default(), &BuildSettings::default(), |_| {}).unwrap())
}

fn law() -> &'static ExplicitMpcLaw {
    &default_build().law
}

struct Exact {
    cq: CondensedQp,
    qp: ExactBoxQp,
}

fn exact() -> Exact {
    let cq = ExplicitProblem::default().condensed().unwrap();
    let qp = ExactBoxQp::new(&cq).unwrap();
    Exact { cq, qp }
}

fn sizes(law: &ExplicitMpcLaw) -> Vec<usize> {
    let max = law.regions.iter().map(|r| r.active.len()).max().unwrap_or(0);
    (0..=max).map(|s| law.regions.iter().filter(|r| r.active.len() == s).count()).collect()
}

const SPEC_SIZES: [usize; 11] = [1, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2];

#[test]
fn default_law_has_the_66_spec_regions() {
    // §10.3 [PROTO]: 66 full-dimensional regions, by |A| = 0..10: 1, 11, 10, …, 2; the Chebyshev
    // radii range from 5.2e-5 to 0.566; coverage repair leaves no hole.
    let out = default_build();
    let law = &out.law;
    assert_eq!(law.regions.len(), 66);
    assert_eq!(law.meta.n_regions, 66);
    assert_eq!(sizes(law), SPEC_SIZES);
    let rmin = law.regions.iter().map(|r| r.cheb_radius).fold(f64::INFINITY, f64::min);
    let rmax = law.regions.iter().map(|r| r.cheb_radius).fold(0.0, f64::max);
    assert!((rmin - 5.2e-5).abs() < 0.1e-5, "smallest radius {rmin}");
    assert!((rmax - 0.566).abs() < 1e-3, "largest radius {rmax}");
    assert_eq!(out.stats.uncovered_after_repair, 0);
    // Active sets are unique (dedup by active set).
    let mut sets: Vec<&Vec<usize>> = law.regions.iter().map(|r| &r.active).collect();
    sets.sort();
    sets.dedup();
    assert_eq!(sets.len(), 66);
    println!("build: {:?}", out.stats);
}

#[test]
fn zoh_model_gives_the_same_count() {
    // §8.5: the exact ZOH variant gives 66 regions as well.
    let problem =
        ExplicitProblem { discretization: Discretization::ZeroOrderHold, ..ExplicitProblem::default() };
    let out = build(&problem, &BuildSettings::default(), |_| {}).unwrap();
    assert_eq!(out.law.regions.len(), 66);
    assert_eq!(sizes(&out.law), SPEC_SIZES);
    assert_eq!(out.law.meta.disc, "zoh");
    assert_ne!(out.law.meta.sha256, law().meta.sha256);
}

#[test]
fn count_and_active_sets_do_not_depend_on_the_tolerances() {
    // §10.3: identical for (ε_step, r_min) ∈ {(1e-5, 1e-7), (1e-4, 1e-6), (1e-6, 1e-8)}.
    let mut reference: Vec<Vec<usize>> = law().regions.iter().map(|r| r.active.clone()).collect();
    reference.sort();
    for (eps_step, r_min) in [(1e-4, 1e-6), (1e-6, 1e-8)] {
        let settings = BuildSettings { eps_step, r_min, seed: 99, ..BuildSettings::default() };
        let out = build(&ExplicitProblem::default(), &settings, |_| {}).unwrap();
        let mut sets: Vec<Vec<usize>> = out.law.regions.iter().map(|r| r.active.clone()).collect();
        sets.sort();
        assert_eq!(sets, reference, "eps_step {eps_step}, r_min {r_min}");
    }
}

#[test]
fn coverage_repair_recovers_regions_the_exploration_jumps_over() {
    // With ε_step = 1e-2, far above the thinnest region (radius 5.2e-5), the facet step-outs
    // skip thin regions; the mandatory repair (uniform samples + small step-outs on both sides
    // of every facet centre) finds all of them again.
    let settings = BuildSettings { eps_step: 1e-2, ..BuildSettings::default() };
    let out = build(&ExplicitProblem::default(), &settings, |_| {}).unwrap();
    assert!(out.stats.regions_before_repair < 60, "{:?}", out.stats);
    assert!(out.stats.repair_rounds >= 1 && out.stats.repair_points > 0);
    assert_eq!(out.stats.uncovered_after_repair, 0);
    let mut sets: Vec<Vec<usize>> = out.law.regions.iter().map(|r| r.active.clone()).collect();
    let mut reference: Vec<Vec<usize>> = law().regions.iter().map(|r| r.active.clone()).collect();
    sets.sort();
    reference.sort();
    assert_eq!(sets, reference);
}

#[test]
fn progress_is_reported_per_region() {
    let mut calls: Vec<Progress> = Vec::new();
    let out = build(&ExplicitProblem::default(), &BuildSettings::default(), |p| calls.push(p)).unwrap();
    assert_eq!(calls.len(), 66);
    assert!(calls.windows(2).all(|w| w[1].regions == w[0].regions + 1 && w[1].visited >= w[0].visited));
    assert_eq!(calls.last().map(|p| p.regions), Some(out.law.regions.len()));
}

/// Max |u_explicit − u_QP| over `points`, asserting the optimal costs agree to 1e-9 relative.
fn max_input_error(law: &ExplicitMpcLaw, ex: &Exact, points: &[[f64; 3]]) -> f64 {
    let mut worst: f64 = 0.0;
    for x in points {
        let e = law.evaluate(x).unwrap_or_else(|f| panic!("{f} at {x:?}"));
        let s = ex.qp.solve(x).unwrap();
        worst = worst.max((e.u[0] - s.u[0]).abs()).max((e.u[1] - s.u[1]).abs());
        let xv = DVector::from_column_slice(x);
        let j_exp = ex.cq.cost(&xv, &DVector::from_vec(law.regions[e.region].sequence(x)));
        let j_qp = ex.cq.cost(&xv, &s.u);
        assert!((j_exp - j_qp).abs() <= 1e-9 * j_qp.abs().max(1e-12), "cost {j_exp} vs {j_qp} at {x:?}");
    }
    worst
}

#[test]
fn explicit_input_equals_the_exact_qp_everywhere_in_the_box() {
    // §15 item 9, the core acceptance test.
    let law = law();
    let ex = exact();
    let (lo, hi) = (law.meta.box_lo, law.meta.box_hi);
    let mut rng = Rng(SplitMix64::new(20_000));
    let random: Vec<[f64; 3]> = (0..20_000).map(|_| rng.in_box(&lo, &hi)).collect();
    let err = max_input_error(law, &ex, &random);
    assert!(err <= 1e-10, "random points: {err:e}");
    // Corners and face centres.
    let mut special = Vec::new();
    for m in 0..8 {
        special.push(core::array::from_fn(|i| if m >> i & 1 == 1 { hi[i] } else { lo[i] }));
    }
    for i in 0..3 {
        for v in [lo[i], hi[i]] {
            let mut c = [0.0; 3];
            c[i] = v;
            special.push(c);
        }
    }
    let err_special = max_input_error(law, &ex, &special);
    assert!(err_special <= 1e-10, "corners/faces: {err_special:e}");
    // Both step-out points (±1e-7 along the normal) of every facet Chebyshev centre.
    let mut facet_pts = Vec::new();
    for r in &law.regions {
        for f in &r.facets {
            for s in [1e-7, -1e-7] {
                let p: [f64; 3] = core::array::from_fn(|i| f.center[i] + s * r.h[f.row][i]);
                if (0..3).all(|i| p[i] >= lo[i] && p[i] <= hi[i]) {
                    facet_pts.push(p);
                }
            }
        }
    }
    assert!(facet_pts.len() > 400, "{}", facet_pts.len());
    let err_facets = max_input_error(law, &ex, &facet_pts);
    assert!(err_facets <= 1e-6, "facet step-outs: {err_facets:e}");
    println!(
        "max |du|: random {err:e}, corners/faces {err_special:e}, {} facet points {err_facets:e}",
        facet_pts.len()
    );
}

#[test]
fn regions_cover_the_box_without_overlap_and_match_the_oracle() {
    // §15 item 10.
    let law = law();
    let ex = exact();
    let (lo, hi) = (law.meta.box_lo, law.meta.box_hi);
    let mut rng = Rng(SplitMix64::new(4242));
    for _ in 0..20_000 {
        let x = rng.in_box(&lo, &hi);
        let inside = law.regions.iter().filter(|r| r.violation(&x) <= 1e-9).count();
        assert!(inside >= 1, "hole at {x:?}");
        let strictly = law.regions.iter().filter(|r| r.violation(&x) < -1e-9).count();
        assert!(strictly <= 1, "{x:?} strictly inside {strictly} regions");
    }
    for r in &law.regions {
        let s = ex.qp.solve(&r.cheb_center).unwrap();
        assert_eq!(s.active, r.active, "region {}", r.id);
        assert!(s.weakly_active.is_empty(), "region {} centre is dual-degenerate", r.id);
        // The centre lies inside by its radius.
        assert!((r.violation(&r.cheb_center) + r.cheb_radius).abs() < 1e-12, "region {}", r.id);
    }
}

#[test]
fn neighbours_agree_on_shared_facets() {
    // §15 item 11: the law is continuous; at each facet centre the two neighbours' laws agree.
    let law = law();
    let mut shared = 0;
    let mut jump: f64 = 0.0;
    for r in &law.regions {
        for f in &r.facets {
            let Some(j) = f.neighbor else { continue };
            let other = &law.regions[j];
            assert_ne!(j, r.id);
            // The facet point lies on the neighbour's boundary as well.
            assert!(other.violation(&f.center).abs() < 1e-8, "facet of {} not on {}", r.id, j);
            for i in 0..2 {
                let a = nonholo::explicit::dot(&r.f[i], &f.center) + r.g[i];
                let b = nonholo::explicit::dot(&other.f[i], &f.center) + other.g[i];
                jump = jump.max((a - b).abs());
            }
            let (sa, sb) = (r.sequence(&f.center), other.sequence(&f.center));
            assert!(sa.iter().zip(&sb).all(|(a, b)| (a - b).abs() < 1e-8));
            shared += 1;
        }
    }
    assert!(jump < 1e-8, "max jump {jump:e}");
    assert!(law.regions.iter().all(|r| !r.neighbors.is_empty()));
    println!("{shared} shared facets, max jump {jump:e}");
}

#[test]
fn structure_matches_the_spec() {
    // §15 item 12 and §10.3.
    let law = law();
    let origin = law.evaluate(&[0.0; 3]).unwrap();
    let r0 = &law.regions[origin.region];
    assert!(r0.active.is_empty());
    assert_eq!(r0.g, [0.0, 0.0]);
    assert_eq!(origin.u, [0.0, 0.0]);
    let f_spec = [[-0.54029, -0.07976, -0.00821], [-0.00843, -0.16236, -0.38150]];
    for (got, want) in r0.f.iter().flatten().zip(f_spec.iter().flatten()) {
        assert!((got - want).abs() < 1e-4, "F_∅ = {:?}", r0.f);
    }
    let e = law.evaluate(&[0.3, 0.3, 0.0]).unwrap();
    assert_eq!(law.regions[e.region].active, vec![20, 22, 24, 26]);
    assert!((e.u[0] + 0.15).abs() < 1e-5 && (e.u[1] + 0.05125).abs() < 1e-5, "{:?}", e.u);
    // Only u₁ bounds are ever active (even variables), lower 220 times, upper 55 times.
    let n = 20;
    let all: Vec<usize> = law.regions.iter().flat_map(|r| r.active.iter().copied()).collect();
    assert!(all.iter().all(|&row| (row % n) % 2 == 0), "a u2 bound is active");
    assert_eq!(all.iter().filter(|&&row| row >= n).count(), 220);
    assert_eq!(all.iter().filter(|&&row| row < n).count(), 55);
    // First-step combinations: none 46, u_{1,0} upper 10, lower 10.
    let first = |row: usize| law.regions.iter().filter(|r| r.active.contains(&row)).count();
    assert_eq!((first(0), first(n)), (10, 10));
    assert_eq!(law.regions.iter().filter(|r| !r.active.contains(&0) && !r.active.contains(&n)).count(), 46);
    // No u₂ bound is active anywhere in the box: the oracle agrees on random points.
    let ex = exact();
    let mut rng = Rng(SplitMix64::new(77));
    let mut distinct = std::collections::BTreeSet::new();
    for _ in 0..20_000 {
        let x = rng.in_box(&law.meta.box_lo, &law.meta.box_hi);
        let s = ex.qp.solve(&x).unwrap();
        assert!(s.active.iter().all(|&row| (row % n) % 2 == 0));
        distinct.insert(s.active);
    }
    // §10.3: 20 000 uniform samples hit 30 distinct active sets, all among the 66.
    assert!(distinct.iter().all(|a| law.regions.iter().any(|r| &r.active == a)));
    assert!((25..=35).contains(&distinct.len()), "{} distinct active sets", distinct.len());
    println!("{} distinct active sets in 20 000 samples", distinct.len());
}

#[test]
fn outside_the_box_the_law_asks_for_the_fallback() {
    // §15 item 13: never clip x into the box; the exact QP answers there.
    let law = law();
    let ex = exact();
    for x in [[1.5 + 1e-9, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, 1.6], [3.0, 3.0, 3.0]] {
        assert_eq!(law.evaluate(&x), Err(Fallback::OutsideBox), "{x:?}");
        let s = ex.qp.solve(&x).unwrap();
        let g = &ex.cq.h * &s.u + ex.cq.f.transpose() * DVector::from_column_slice(&x);
        // The fallback QP's answer is optimal: projected gradient zero.
        for i in 0..20 {
            let at_lb = s.u[i] <= ex.qp.lower()[i];
            let at_ub = s.u[i] >= ex.qp.upper()[i];
            assert!(g[i].abs() < 1e-12 || (at_lb && g[i] > 0.0) || (at_ub && g[i] < 0.0));
        }
    }
    assert_eq!(law.evaluate(&[f64::NAN, 0.0, 0.0]), Err(Fallback::NonFinite));
    // Box check tolerance 1e-12: the box boundary itself is inside.
    assert!(law.evaluate(&[1.5, 1.5, core::f64::consts::FRAC_PI_2]).is_ok());
}

#[test]
fn json_round_trip_is_bit_identical_and_checks_the_hash() {
    // §15 item 14.
    let law = law();
    let json = law.to_json().unwrap();
    let back = ExplicitMpcLaw::from_json(&json).unwrap();
    assert_eq!(&back, law);
    let mut rng = Rng(SplitMix64::new(1000));
    for _ in 0..1000 {
        let x = rng.in_box(&law.meta.box_lo, &law.meta.box_hi);
        let (a, b) = (law.evaluate(&x).unwrap(), back.evaluate(&x).unwrap());
        assert_eq!(a.region, b.region);
        assert_eq!(a.u.map(f64::to_bits), b.u.map(f64::to_bits));
    }
    // Tampering with the problem data is caught by the stored hash.
    let mut tampered: serde_json::Value = serde_json::from_str(&json).unwrap();
    tampered["meta"]["v_r"] = serde_json::json!(0.5);
    match ExplicitMpcLaw::from_json(&tampered.to_string()) {
        Err(LawIoError::HashMismatch) => {}
        other => panic!("{other:?}"),
    }
    assert!(matches!(ExplicitMpcLaw::from_json("{\"meta\": 1}"), Err(LawIoError::Json(_))));
    // File round trip.
    let path = std::env::temp_dir().join(format!("nonholo-explicit-{}.json", std::process::id()));
    law.save_json(&path).unwrap();
    assert_eq!(&ExplicitMpcLaw::load_json(&path).unwrap(), law);
    let _ = std::fs::remove_file(&path);
}

#[test]
fn a_change_in_the_problem_data_changes_the_hash() {
    let base = ExplicitProblem::default();
    let h0 = base.hash();
    assert_eq!(h0, ExplicitProblem::default().hash());
    let mut variants = vec![
        ExplicitProblem { v_r: 0.4500000001, ..base.clone() },
        ExplicitProblem { omega_r: -0.31, ..base.clone() },
        ExplicitProblem { period: 0.05, ..base.clone() },
        ExplicitProblem { discretization: Discretization::ZeroOrderHold, ..base.clone() },
        ExplicitProblem { box_hi: [1.5, 1.5, 1.5], ..base.clone() },
    ];
    let mut w = base.weights.clone();
    w.p[1] = 101.0;
    variants.push(ExplicitProblem { weights: w, ..base.clone() });
    let mut w = base.weights.clone();
    w.horizon = 9;
    variants.push(ExplicitProblem { weights: w, ..base.clone() });
    let mut w = base.weights.clone();
    w.u_min[0] = -0.2;
    variants.push(ExplicitProblem { weights: w, ..base.clone() });
    for v in &variants {
        assert_ne!(v.hash(), h0, "{v:?}");
    }
    assert_eq!(law().problem_hash().unwrap(), h0);
}

#[test]
fn core_evaluator_on_the_binary_equals_the_builder_law() {
    // The no_std view over the bytes gives bit-identical answers (same regions, same inputs),
    // with and without the warm-start hint.
    let law = law();
    let bytes = law.to_binary().unwrap();
    let view = ExplicitLaw::<3, 2>::from_bytes(&bytes).unwrap();
    assert_eq!(view.n_regions(), 66);
    assert_eq!(view.problem_hash(), law.problem_hash().unwrap());
    assert_eq!(view.horizon(), 10);
    assert!(!view.is_zoh());
    let mut rng = Rng(SplitMix64::new(31337));
    let mut last = None;
    for _ in 0..1000 {
        let x = rng.in_box(&law.meta.box_lo, &law.meta.box_hi);
        let (a, b) = (law.evaluate(&x).unwrap(), view.evaluate(&x).unwrap());
        assert_eq!(a.region, b.region);
        assert_eq!(a.u.map(f64::to_bits), b.u.map(f64::to_bits));
        // Warm start: same law up to continuity (ties only on facets, measure zero here).
        let w = view.evaluate_from(&x, last).unwrap();
        assert_eq!(w.region, b.region);
        last = Some(w.region);
    }
    // Re-encoding the JSON round trip gives the same bytes.
    let back = ExplicitMpcLaw::from_json(&law.to_json().unwrap()).unwrap();
    assert_eq!(back.to_binary().unwrap(), bytes);
    // On the box boundary (tolerance 1e-12) both answer, identically; outside, both fall back.
    for x in [[1.5 + 0.9e-12, 0.0, 0.0], [-1.5, -1.5 - 0.9e-12, -core::f64::consts::FRAC_PI_2]] {
        assert_eq!(law.evaluate(&x).unwrap(), view.evaluate(&x).unwrap());
    }
    assert_eq!(view.evaluate(&[2.0, 0.0, 0.0]), Err(Fallback::OutsideBox));
    assert_eq!(view.evaluate(&[1.5 + 1e-11, 0.0, 0.0]), Err(Fallback::OutsideBox));
}

#[test]
fn bad_problems_and_settings_are_refused() {
    let p = ExplicitProblem { period: 0.0, ..ExplicitProblem::default() };
    assert!(build(&p, &BuildSettings::default(), |_| {}).is_err());
    let p = ExplicitProblem { box_lo: [1.5, -1.5, -1.0], ..ExplicitProblem::default() };
    assert!(build(&p, &BuildSettings::default(), |_| {}).is_err());
    let s = BuildSettings { eps_step: 1e-10, ..BuildSettings::default() };
    assert!(build(&ExplicitProblem::default(), &s, |_| {}).is_err());
    let s = BuildSettings { r_min: f64::NAN, ..BuildSettings::default() };
    assert!(build(&ExplicitProblem::default(), &s, |_| {}).is_err());
}

#[test]
fn a_scheduling_grid_of_laws_matches_each_nodes_exact_qp_and_falls_back_off_grid() {
    // §11.3 / §15 item 13: v_r ∈ {0.3, 0.45}, ω_r ∈ {−0.3, 0}; the bounds follow each node.
    let grid = SchedulingGrid::new(0.3, 0.15, 2, -0.3, 0.3, 2).unwrap();
    let template = ExplicitProblem::default();
    let limits = MpcSettings::default().limits;
    let (lb, ub) = nonholo_mpc::error_model::aux_bounds(&limits, 0.45, -0.3);
    assert!((0..2).all(|i| (lb[i] - template.weights.u_min[i]).abs() < 1e-15
        && (ub[i] - template.weights.u_max[i]).abs() < 1e-15));
    let mut nodes_seen = std::collections::BTreeSet::new();
    let laws = build_schedule(&grid, &template, &limits, &BuildSettings::default(), |i, _| {
        nodes_seen.insert(i);
    })
    .unwrap();
    assert_eq!(nodes_seen.len(), 4);
    let node = grid.locate(0.45, -0.3).unwrap();
    assert_eq!(laws[node.index].regions.len(), 66);
    let bytes: Vec<Vec<u8>> = laws.iter().map(|l| l.to_binary().unwrap()).collect();
    let views: Vec<ExplicitLaw<'_, 3, 2>> =
        bytes.iter().map(|b| ExplicitLaw::from_bytes(b).unwrap()).collect();
    let sched = ScheduledLaw::new(grid, &views).unwrap();
    let mut rng = Rng(SplitMix64::new(8));
    for (i, view) in views.iter().enumerate() {
        let (v, w) = grid.node(i).unwrap();
        let problem = template.at_operating_point(v, w, &limits);
        let qp = ExactBoxQp::new(&problem.condensed().unwrap()).unwrap();
        assert_eq!(view.operating_point(), (v, w));
        for _ in 0..500 {
            let x = rng.in_box(&problem.box_lo, &problem.box_hi);
            let e = sched.evaluate(v + 0.03, w - 0.05, &x, None).unwrap();
            assert_eq!(e.node.index, i);
            let s = qp.solve(&x).unwrap();
            assert!((e.eval.u[0] - s.u[0]).abs() < 1e-10 && (e.eval.u[1] - s.u[1]).abs() < 1e-10);
        }
    }
    // Between nodes (normalised distance > 1) or beyond the envelope: fall back.
    assert_eq!(sched.evaluate(0.375, -0.15, &[0.0; 3], None).unwrap_err(), Fallback::OffGrid);
    assert_eq!(sched.evaluate(0.45, -0.8, &[0.0; 3], None).unwrap_err(), Fallback::OffGrid);
    // Laws in the wrong order are refused.
    let mut swapped = views.clone();
    swapped.swap(1, 2);
    assert!(ScheduledLaw::new(grid, &swapped).is_err());
}

#[test]
fn heavier_spec_variants_reproduce_their_region_counts() {
    // §10.3: ω_max = 0.6 on the box [±1, ±1, ±1.5] gives 1357 regions [PROTO].
    let small_box =
        ExplicitProblem { box_lo: [-1.0, -1.0, -1.5], box_hi: [1.0, 1.0, 1.5], ..ExplicitProblem::default() };
    let limits = UnicycleBounds { omega_max: 0.6, ..MpcSettings::default().limits };
    let p = small_box.at_operating_point(0.45, -0.3, &limits);
    let out = build(&p, &BuildSettings::default(), |_| {}).unwrap();
    assert_eq!(out.law.regions.len(), 1357);
    assert_eq!(out.stats.uncovered_after_repair, 0);
}

#[test]
fn t50_variant_has_821_regions_where_the_prototype_reports_813() {
    // §8.5 variant "T50" on [±1, ±1, ±1.5]: the spec's prototype reports 813 regions. The
    // exploration with ε_step = 1e-5 finds exactly those 813 here too; the coverage repair then
    // finds 8 more, thinner than ε_step (Chebyshev radii 2.3e-6 … 6.2e-6 < 1e-5, so a 1e-5
    // step out of a facet jumps over them). They are genuine: full-dimensional (r ≫ r_min), the
    // oracle's active set at their centres, and an exploration with ε_step = 1e-6 finds all 821
    // without any repair. So 821 is the count; 813 undercounts (ε_step above the thinnest
    // region, which §10.2 itself warns against).
    let p = ExplicitProblem {
        period: 0.05,
        box_lo: [-1.0, -1.0, -1.5],
        box_hi: [1.0, 1.0, 1.5],
        ..ExplicitProblem::default()
    };
    let out = build(&p, &BuildSettings::default(), |_| {}).unwrap();
    assert_eq!(out.stats.regions_before_repair, 813);
    assert_eq!(out.law.regions.len(), 821);
    let qp = ExactBoxQp::new(&p.condensed().unwrap()).unwrap();
    for r in &out.law.regions[813..] {
        assert!(r.cheb_radius > 1e-6 && r.cheb_radius < 1e-5, "{}", r.cheb_radius);
        assert_eq!(qp.solve(&r.cheb_center).unwrap().active, r.active);
    }
    // The spec's repair (step-outs at ε_step) misses them: the spec's 813.
    let spec_repair = BuildSettings { repair_step: 1e-5, ..BuildSettings::default() };
    assert_eq!(build(&p, &spec_repair, |_| {}).unwrap().law.regions.len(), 813);
    let fine = BuildSettings { eps_step: 1e-6, r_min: 1e-8, ..BuildSettings::default() };
    let out_fine = build(&p, &fine, |_| {}).unwrap();
    assert_eq!(out_fine.stats.regions_before_repair, 821);
    assert_eq!(out_fine.law.regions.len(), 821);
}
