//! The engine's maths: the spec's reference values and properties (§18 item 5), the exact
//! centroid against a fine grid, and the checks of bad input.

use super::*;
use crate::error::Error;
use core::f64::consts::PI;

const TOL: f64 = 0.02;

fn ttc() -> Mamdani<f64> {
    FormationTable::Tracking.engine()
}
fn oac() -> Mamdani<f64> {
    FormationTable::ObstacleAvoiding.engine()
}
fn vac() -> Mamdani<f64> {
    FormationTable::VehicleAvoiding.engine()
}

#[test]
fn the_tables_pass_the_checked_constructor() {
    for table in FormationTable::ALL {
        let e = table.engine::<f64>();
        let rebuilt = Mamdani::new(e.inputs(), e.outputs(), e.rules(), e.defuzz()).unwrap();
        assert_eq!(rebuilt.infer(&[0.3; 3][..e.inputs().len()]), e.infer(&[0.3; 3][..e.inputs().len()]));
        assert_eq!(
            (e.inputs().len(), e.outputs().len(), e.rules().len()),
            match table {
                FormationTable::Tracking => (2, 2, 15),
                FormationTable::ObstacleAvoiding => (2, 1, 8),
                FormationTable::VehicleAvoiding => (3, 1, 24),
            }
        );
    }
}

#[test]
fn the_spec_reference_values() {
    let cases: [([f64; 2], [f64; 2]); 7] = [
        ([0.0, 0.0], [0.0, 0.0]),
        ([0.10, 0.0], [1.0, 0.0]),
        ([0.5, 0.3], [0.77, 0.465]),
        ([0.5, -0.3], [0.77, -0.465]),
        ([0.5, 1.0], [0.5, 1.0]),
        ([0.5, 2.5], [0.0, 1.0]),
        ([0.2, -2.0], [0.0, -1.0]),
    ];
    for (x, want) in cases {
        let y = ttc().infer(&x).unwrap();
        assert!(
            (y[0] - want[0]).abs() <= TOL && (y[1] - want[1]).abs() <= TOL,
            "TTC {x:?}: {y:?} vs {want:?}"
        );
    }
    for (x, want) in [
        ([0.05, -0.5], 1.0),
        ([0.05, 0.5], -1.0),
        ([0.25, -0.5], 0.70),
        ([0.05, -1.6], 0.40),
        ([0.6, -0.5], 0.40),
        ([0.05, 0.0], 0.0),
    ] {
        let y = oac().infer(&x).unwrap()[0];
        assert!((y - want).abs() <= TOL, "OAC {x:?}: {y} vs {want}");
    }
    for (x, want) in [
        ([0.05, 0.6, -0.5], 1.0),
        ([0.05, -0.5, -0.5], 0.40),
        ([0.5, 0.6, -0.5], 0.40),
        ([0.05, 0.6, 3.0], 0.0),
        ([0.25, 0.35, -1.0], 0.70),
    ] {
        let y = vac().infer(&x).unwrap()[0];
        assert!((y - want).abs() <= TOL, "VAC {x:?}: {y} vs {want}");
    }
}

/// A grid of inputs over (and beyond) each table's universes.
fn grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
}

#[test]
fn outputs_stay_in_their_universes_and_mirror() {
    for d in grid(-0.1, 1.2, 27) {
        for a in grid(-PI, PI, 61) {
            let [v, w] = ttc().infer(&[d, a]).unwrap();
            let [vm, wm] = ttc().infer(&[d, -a]).unwrap();
            assert!((0.0..=1.0).contains(&v) && (-1.0..=1.0).contains(&w));
            assert!((v - vm).abs() < 1e-12 && (w + wm).abs() < 1e-12, "TTC mirror at ({d}, {a})");
            let o = oac().infer(&[d, a]).unwrap()[0];
            assert!((-1.0..=1.0).contains(&o) && (o + oac().infer(&[d, -a]).unwrap()[0]).abs() < 1e-12);
            for v_ap in grid(-1.6, 1.6, 9) {
                let y = vac().infer(&[d, v_ap, a]).unwrap()[0];
                assert!(
                    (-1.0..=1.0).contains(&y) && (y + vac().infer(&[d, v_ap, -a]).unwrap()[0]).abs() < 1e-12
                );
            }
        }
    }
}

#[test]
fn far_ahead_behind_and_obstacles_behind() {
    for d in grid(0.3, 1.0, 8) {
        let [v, w] = ttc().infer(&[d.max(0.35), 0.0]).unwrap();
        assert!(v >= 0.95 && w.abs() <= 0.02, "far ahead {d}: {v} {w}");
        for a in [2.2, 2.6, 3.0, PI] {
            for s in [-1.0, 1.0] {
                let [v, w] = ttc().infer(&[d, s * a]).unwrap();
                assert!(v <= 0.05 && w.abs() >= 0.9, "behind ({d}, {}): {v} {w}", s * a);
            }
        }
    }
    for d in grid(0.0, 1.0, 11) {
        for t in [2.01, 2.5, 3.0, -2.01, -3.1] {
            assert_eq!(oac().infer(&[d, t]).unwrap()[0], 0.0, "obstacle behind ({d}, {t})");
        }
    }
}

#[test]
fn the_exact_centroid_is_the_limit_of_fine_grids() {
    let mut worst_spec_grid: f64 = 0.0;
    for table in FormationTable::ALL {
        let exact = table.engine_with::<f64>(Defuzz::Exact { extend: 0.4 }).unwrap();
        let fine = table.engine_with::<f64>(Defuzz::Grid { points: 100_001, extend: 0.4 }).unwrap();
        let spec = table.engine::<f64>();
        let n = exact.inputs().len();
        for d in grid(0.0, 1.0, 13) {
            for a in grid(-2.2, 2.2, 23) {
                let x = [d, 0.35, a];
                let x = if n == 2 { [d, a, 0.0] } else { x };
                let (e, f, s) = (
                    exact.infer(&x[..n]).unwrap(),
                    fine.infer(&x[..n]).unwrap(),
                    spec.infer(&x[..n]).unwrap(),
                );
                for o in 0..exact.outputs().len() {
                    assert!(
                        (e[o] - f[o]).abs() < 2e-6,
                        "{table:?} {x:?}: exact {} vs fine grid {}",
                        e[o],
                        f[o]
                    );
                    worst_spec_grid = worst_spec_grid.max((e[o] - s[o]).abs());
                }
            }
        }
    }
    // The spec's 361-point grid (step 0.0078 on [-1.4, 1.4]) is within 1e-3 of the exact
    // centroid over these inputs (the trapezoid rule's error at the aggregate's kinks; see
    // docs/fuzzy.md).
    assert!(worst_spec_grid > 0.0 && worst_spec_grid < 1e-3, "{worst_spec_grid}");
}

#[test]
fn bad_input_is_a_typed_error() {
    assert_eq!(
        ttc().infer(&[0.1]),
        Err(Error::InvalidParameter { field: "x", reason: "needs one value per input" })
    );
    assert_eq!(ttc().infer(&[f64::NAN, 0.0]), Err(Error::NonFinite { field: "x" }));
    assert!(matches!(
        ttc().with_defuzz(Defuzz::Grid { points: 1, extend: 0.4 }),
        Err(Error::InvalidParameter { field: "points", .. })
    ));
    assert!(matches!(
        ttc().with_defuzz(Defuzz::Grid { points: usize::MAX, extend: 0.4 }),
        Err(Error::InvalidParameter { field: "points", .. })
    ));
    assert!(matches!(
        ttc().with_defuzz(Defuzz::Exact { extend: -1.0 }),
        Err(Error::InvalidParameter { field: "extend", .. })
    ));
    let v = Variable::<f64>::new("d", 0.0, 1.0, true, &[FuzzySet::tri(0.0, 0.5, 1.0)]).unwrap();
    let bad_rule = Rule { when: [3, ANY, ANY], then: [0, ANY] };
    assert!(matches!(
        Mamdani::new(&[v], &[v], &[bad_rule], Defuzz::default()),
        Err(Error::InvalidParameter { field: "rules", .. })
    ));
    let no_consequent = Rule { when: [0, ANY, ANY], then: [ANY, ANY] };
    assert!(matches!(
        Mamdani::new(&[v], &[v], &[no_consequent], Defuzz::default()),
        Err(Error::InvalidParameter { field: "rules", .. })
    ));
    let second_input = Rule { when: [0, 0, ANY], then: [0, ANY] };
    assert!(Mamdani::new(&[v], &[v], &[second_input], Defuzz::default()).is_err());
    assert!(Variable::new("d", 1.0, 0.0, true, &[FuzzySet::tri(0.0, 0.5, 1.0)]).is_err());
    assert!(Variable::<f64>::new("d", 0.0, 1.0, true, &[]).is_err());
    // Sizes that would overflow the closed-form sums are refused.
    assert!(ttc().with_defuzz(Defuzz::Grid { points: 361, extend: 1e308 }).is_err());
    assert!(Variable::new("d", -1e300, 1.0, true, &[FuzzySet::tri(0.0, 0.5, 1.0)]).is_err());
    assert!(Variable::new("d", 0.0, 1.0, true, &[FuzzySet::tri(0.0, 0.5, 1e9)]).is_err());
    assert!(Variable::new("d", 0.0, 1.0, true, &[FuzzySet::tri(0.0, 0.5, 1.0); 9]).is_err());
    // One fired rule gives its output set's peak (the extended universe keeps it whole).
    let one =
        Mamdani::new(&[v], &[v], &[Rule { when: [0, ANY, ANY], then: [0, ANY] }], Defuzz::default()).unwrap();
    assert!((one.infer(&[0.5]).unwrap()[0] - 0.5).abs() < 1e-12);
    assert_eq!(one.infer(&[2.0]).unwrap()[0], 0.0, "clamped to 1.0: no membership, no rule fires");
}

#[test]
fn the_closed_form_grid_sum_equals_the_sum_over_the_points() {
    use super::engine::{grid_centroid, grid_centroid_by_points};
    let mut g = crate::math::SplitMix64::new(3);
    let mut compared = 0;
    // Beyond the output partitions: the inputs' sets (shoulders with vertical edges) and a
    // family where three sets overlap (the general knot path, not the partition one).
    let tangled = Variable::new(
        "tangled",
        -1.0,
        1.0,
        false,
        &[
            FuzzySet::tri(-1.0, 0.0, 1.0),
            FuzzySet::tri(-0.5, 0.2, 0.9),
            FuzzySet::trap(-0.2, 0.1, 0.4, 1.2),
            FuzzySet::tri(0.5, 0.9, 1.3),
        ],
    )
    .unwrap();
    for table in FormationTable::ALL {
        let e = table.engine::<f64>();
        for out in e.outputs().iter().chain(e.inputs()).chain(core::iter::once(&tangled)) {
            let (lo, hi) = out.universe();
            for points in [2, 3, 7, 361, 1000, 4097] {
                for _ in 0..300 {
                    let levels: [f64; MAX_SETS] =
                        core::array::from_fn(
                            |_| if g.range(0.0, 1.0) < 0.4 { 0.0 } else { g.range(0.0, 1.0) },
                        );
                    let (a, b) = (lo - 0.4, hi + 0.4);
                    let fast = grid_centroid(out.sets(), &levels, a, b, points);
                    let slow = grid_centroid_by_points(out.sets(), &levels, a, b, points);
                    match (fast, slow) {
                        // Rounding only: 1e-12 on real grids (the partition sums subtract
                        // overlaps of sums over thousands of points); on coarse ones a few
                        // points carrying little mass divide it by a small total.
                        (Some(f), Some(s)) => {
                            let tol = if points >= 361 { 1e-12 } else { 1e-9 };
                            assert!(
                                (f - s).abs() <= tol,
                                "{table:?} {} {points}: {f} vs {s} {levels:?}",
                                out.universe().0
                            );
                        }
                        (f, s) => assert_eq!(f.is_some(), s.is_some(), "{table:?} {points} {levels:?}"),
                    }
                    compared += 1;
                }
            }
        }
    }
    assert!(compared > 5000);
}

#[cfg(feature = "alloc")]
#[test]
fn the_tabulated_engine_answers_what_the_engine_answers() {
    let mut g = crate::math::SplitMix64::new(11);
    for table in FormationTable::ALL {
        let engine = table.engine::<f64>();
        let fast = TabulatedMamdani::new(engine);
        // Every formation output is a partition: all of them tabulated.
        assert_eq!(fast.tabulated_outputs(), engine.outputs().len(), "{table:?}");
        for k in 0..20_000 {
            // Inside and beyond the universes (clamped or not), and a few exact set corners.
            let x: alloc::vec::Vec<f64> = engine
                .inputs()
                .iter()
                .map(|v| {
                    let (lo, hi) = v.universe();
                    if k % 10 == 0 {
                        let s = v.sets()[k / 10 % v.sets().len()];
                        s.corners()[k / 40 % 4]
                    } else {
                        g.range(lo - 0.3 * (hi - lo), hi + 0.3 * (hi - lo))
                    }
                })
                .collect();
            let (a, b) = (engine.infer(&x).unwrap(), fast.infer(&x).unwrap());
            for o in 0..MAX_OUTPUTS {
                assert!((a[o] - b[o]).abs() <= 1e-12, "{table:?} {x:?}: {a:?} vs {b:?}");
            }
        }
        assert_eq!(
            fast.infer(&[f64::NAN; 3][..engine.inputs().len()]),
            engine.infer(&[f64::NAN; 3][..engine.inputs().len()])
        );
    }
    // Three sets meeting at a point, an exact centroid or a huge grid: the closed form stays.
    let tangled = Variable::new(
        "tangled",
        -1.0,
        1.0,
        false,
        &[FuzzySet::tri(-1.0, 0.0, 1.0), FuzzySet::tri(-0.5, 0.2, 0.9), FuzzySet::tri(0.5, 0.9, 1.3)],
    )
    .unwrap();
    let input = Variable::new("x", -1.0, 1.0, true, &[FuzzySet::tri(-1.0, 0.0, 1.0)]).unwrap();
    let rules = [Rule { when: [0, ANY, ANY], then: [1, ANY] }];
    let e = Mamdani::new(&[input], &[tangled], &rules, Defuzz::default()).unwrap();
    assert_eq!(TabulatedMamdani::new(e).tabulated_outputs(), 0);
    assert_eq!(TabulatedMamdani::new(e).infer(&[0.3]), e.infer(&[0.3]));
    let exact = ttc().with_defuzz(Defuzz::Exact { extend: 0.4 }).unwrap();
    assert_eq!(TabulatedMamdani::new(exact).tabulated_outputs(), 0);
    let fine = ttc().with_defuzz(Defuzz::Grid { points: MAX_TABULATED_POINTS + 1, extend: 0.4 }).unwrap();
    assert_eq!(TabulatedMamdani::new(fine).tabulated_outputs(), 0);
    let coarse = ttc().with_defuzz(Defuzz::Grid { points: 7, extend: 0.4 }).unwrap();
    let t = TabulatedMamdani::new(coarse);
    assert_eq!(t.tabulated_outputs(), 2);
    for x in [[0.5, 0.3], [0.05, -2.5], [0.2, 1.0]] {
        let (a, b) = (coarse.infer(&x).unwrap(), t.infer(&x).unwrap());
        assert!((a[0] - b[0]).abs() <= 1e-9 && (a[1] - b[1]).abs() <= 1e-9, "{x:?}: {a:?} vs {b:?}");
    }
}
