//! Property tests of the core's public entry points (issue 13): inside the world bound
//! (`nonholo::error::MAX_MAGNITUDE`) every answer is finite and agrees with an independent
//! computation; beyond it the constructor refuses. Magnitudes are drawn log-uniformly from
//! 10⁻⁶ to 10⁹ so the huge and tiny ends are reached as often as the middle.
//!
//! `PROPTEST_CASES=20000 cargo test -p nonholo --test properties` is the long run.

use nonholo::error::MAX_MAGNITUDE;
use nonholo::formation::{FormationModel, FormationParams, RobotStep, TtcKind};
use nonholo::fuzzy::{FormationTable, TabulatedMamdani};
use nonholo::math::{atan2_f64, sin_cos_f64, wrap_angle, Vector2};
use nonholo::obstacles::{Obstacle, ObstacleField, Shape};
use nonholo::reference::{Circle, Diamond, DiamondTiming, Lemniscate, Reference, Spiral, Waypoints};
use proptest::prelude::*;

/// A signed magnitude `±10^e`, `e ∈ [lo, hi]`.
fn magnitude(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo..=hi, any::<bool>()).prop_map(|(e, neg)| if neg { -(10f64.powf(e)) } else { 10f64.powf(e) })
}

/// A positive magnitude `10^e`, `e ∈ [lo, hi]`.
fn positive(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo..=hi).prop_map(|e| 10f64.powf(e))
}

/// A world coordinate within the bound (a position or a time).
fn coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![magnitude(-6.0, 9.0), Just(0.0), Just(MAX_MAGNITUDE), Just(-MAX_MAGNITUDE)]
}

fn finite2(v: &Vector2<f64>) -> bool {
    v[0].is_finite() && v[1].is_finite()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// A disc against a circle obstacle anywhere within the bound: the distance is the analytic
    /// `‖p − c‖ − R − r` (to rounding of the coordinates' size), the normal a unit vector, the
    /// broad phase's answer the brute force's.
    #[test]
    fn circle_distances_are_analytic_and_finite(
        cx in coordinate(), cy in coordinate(), radius in positive(-6.0, 9.0),
        px in coordinate(), py in coordinate(), r in positive(-6.0, 8.0),
    ) {
        let field = ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius }, [cx, cy])]).unwrap();
        let p = Vector2::new(px, py);
        let n = field.nearest(&p, r, 0.0).unwrap();
        let c = n.contact;
        prop_assert!(c.distance.is_finite() && finite2(&c.point) && finite2(&c.normal));
        let exact = (px - cx).hypot(py - cy) - radius - r;
        let scale = 1.0 + px.abs() + py.abs() + cx.abs() + cy.abs() + radius + r;
        prop_assert!((c.distance - exact).abs() <= 1e-12 * scale, "{} vs {}", c.distance, exact);
        if (px - cx).hypot(py - cy) > 1e-9 * scale {
            prop_assert!((c.normal.norm() - 1.0).abs() < 1e-9);
        }
        let brute = field.nearest_brute_force(&p, r, 0.0).unwrap();
        prop_assert_eq!(brute.contact.distance.to_bits(), c.distance.to_bits());
    }

    /// Boxes and capsules of any size within the bound, queried anywhere within it: finite
    /// answers, and a box's distance is the analytic one of an axis-aligned box.
    #[test]
    fn box_and_capsule_queries_are_finite(
        hx in positive(-6.0, 9.0), hy in positive(-6.0, 9.0), half in positive(-6.0, 9.0),
        cx in coordinate(), cy in coordinate(), px in coordinate(), py in coordinate(),
    ) {
        let field = ObstacleField::new(vec![
            Obstacle::fixed(Shape::Box { half_extents: [hx, hy] }, [cx, cy]),
            Obstacle::fixed(Shape::Capsule { half_length: half, radius: hy }, [cy, cx]),
        ])
        .unwrap();
        let p = Vector2::new(px, py);
        for i in 0..2 {
            let c = field.contact(i, &p, 0.0, 0.0);
            prop_assert!(c.distance.is_finite() && finite2(&c.point) && finite2(&c.normal), "obstacle {}", i);
        }
        let (dx, dy) = ((px - cx).abs() - hx, (py - cy).abs() - hy);
        let outside = dx.max(0.0).hypot(dy.max(0.0));
        let exact = if dx > 0.0 || dy > 0.0 { outside } else { dx.max(dy) };
        let scale = 1.0 + px.abs() + py.abs() + cx.abs() + cy.abs() + hx + hy;
        let got = field.contact(0, &p, 0.0, 0.0).distance;
        prop_assert!((got - exact).abs() <= 1e-12 * scale, "{} vs {}", got, exact);
        prop_assert!(field.signed_distance(&p, 0.0, 0.0).is_finite());
    }

    /// Every reference built from parameters within the bound gives finite samples at every
    /// time within it.
    #[test]
    fn references_within_the_bound_sample_finitely(
        a in positive(-6.0, 9.0), omega in magnitude(-6.0, 9.0), cx in coordinate(), cy in coordinate(),
        c in magnitude(-6.0, 9.0), t in coordinate(), dt in positive(-9.0, 8.0),
        px in coordinate(), py in coordinate(),
    ) {
        let refs: Vec<Box<dyn Reference<f64>>> = vec![
            Box::new(Circle::new(a, omega, [cx, cy], 0.3).unwrap()),
            Box::new(Diamond::new(a, omega, [cx, cy], DiamondTiming::Smooth).unwrap()),
            Box::new(Diamond::new(a, omega, [cx, cy], DiamondTiming::ConstantSpeed).unwrap()),
            Box::new(Lemniscate::new(a, omega, [cx, cy]).unwrap()),
            Box::new(Spiral::new(a, c, omega, [cx, cy]).unwrap()),
        ];
        let mut all = refs;
        // A segment no faster than the bound: its time span at least its length / 1e9.
        let span = dt.max((px - cx).hypot(py - cy) / MAX_MAGNITUDE).max(1e-9);
        if (t.abs() + span) <= MAX_MAGNITUDE {
            for smooth in [false, true] {
                if let Ok(w) = Waypoints::new(&[[cx, cy], [px, py]], &[t, t + span], smooth) {
                    all.push(Box::new(w));
                }
            }
        }
        for r in &all {
            let s = r.sample(t);
            prop_assert!(finite2(&s.pos) && finite2(&s.vel) && finite2(&s.acc), "{:?}", s);
        }
    }

    /// Beyond the bound every reference constructor refuses (never a reference whose samples
    /// overflow).
    #[test]
    fn references_beyond_the_bound_are_refused(big in magnitude(9.1, 307.0)) {
        prop_assert!(Circle::new(big.abs(), 1.0, [0.0, 0.0], 0.0).is_err());
        prop_assert!(Diamond::new(1.0, big, [0.0, 0.0], DiamondTiming::Smooth).is_err());
        prop_assert!(Lemniscate::new(1.0, 0.3, [big, 0.0]).is_err());
        prop_assert!(Spiral::new(1.0, big, 0.2, [0.0, 0.0]).is_err());
        prop_assert!(Waypoints::new(&[[0.0, 0.0], [big, 0.0]], &[0.0, 1.0], true).is_err());
    }

    /// The fuzzy engines of the formation controllers, tabulated or not, at any finite input
    /// (far outside the universes too): the same answer to rounding, inside the output
    /// universe.
    #[test]
    fn fuzzy_outputs_are_finite_and_inside_their_universe(
        x0 in magnitude(-6.0, 12.0), x1 in magnitude(-6.0, 12.0), x2 in magnitude(-6.0, 12.0),
    ) {
        for table in FormationTable::ALL {
            let engine = table.engine::<f64>();
            let fast = TabulatedMamdani::new(table.engine::<f64>());
            let x = &[x0, x1, x2][..engine.inputs().len()];
            let (a, b) = (engine.infer(x).unwrap(), fast.infer(x).unwrap());
            for (o, var) in engine.outputs().iter().enumerate() {
                let (lo, hi) = var.universe();
                prop_assert!(a[o].is_finite() && lo <= a[o] && a[o] <= hi, "{:?} {:?}: {}", table, x, a[o]);
                prop_assert!((a[o] - b[o]).abs() <= 1e-9 * (1.0 + a[o].abs()), "{:?} {:?}", table, x);
            }
        }
    }

    /// The fast angle functions agree with the platform's to two ulps at any finite argument
    /// (tiny, huge, negative), and keep `sin² + cos² = 1`.
    #[test]
    fn fast_angles_agree_with_the_platform(y in magnitude(-300.0, 300.0), x in magnitude(-300.0, 300.0)) {
        let (fast, exact) = (atan2_f64(y, x), y.atan2(x));
        let ulp = f64::EPSILON * exact.abs().max(f64::MIN_POSITIVE);
        prop_assert!((fast - exact).abs() <= 2.0 * ulp, "atan2({}, {}) = {} vs {}", y, x, fast, exact);
        if x.abs() < 1e6 {
            let (s, c) = sin_cos_f64(x);
            prop_assert!((s - x.sin()).abs() <= 2e-16 && (c - x.cos()).abs() <= 2e-16, "sincos({})", x);
            prop_assert!((s * s + c * c - 1.0).abs() <= 4e-16);
        }
    }

    /// Any finite angle wraps into (−π, π] and keeps its sine and cosine where the input still
    /// resolves a turn (once 1e18 came back as 121.7).
    #[test]
    fn any_finite_angle_wraps_into_the_half_open_interval(a in magnitude(-6.0, 308.0)) {
        let w = wrap_angle(a);
        prop_assert!(-core::f64::consts::PI < w && w <= core::f64::consts::PI, "{} -> {}", a, w);
        if a.abs() < 1e6 {
            prop_assert!((w.sin() - a.sin()).abs() < 1e-9 && (w.cos() - a.cos()).abs() < 1e-9);
        }
    }

    /// A formation (every tracking controller) from any start within 10 m: finite poses, wheel
    /// commands within their limit at every step.
    #[test]
    fn formation_steps_stay_finite_and_within_the_wheel_limits(
        kind_index in 0usize..5, seed in prop::array::uniform9(-10.0..10.0f64),
    ) {
        let kind = TtcKind::ALL[kind_index];
        let model = FormationModel::corridor(FormationParams::spec(kind)).unwrap();
        let starts = [[seed[0], seed[1], seed[2]], [seed[3], seed[4], seed[5]], [seed[6], seed[7], seed[8]]];
        let mut state = model.start(&starts, 200).unwrap();
        let mut out = [RobotStep::default(); 3];
        for _ in 0..200 {
            model.step(&mut state, None, &mut out);
            for ((robot, step), gains) in state.robots.iter().zip(&out).zip(&model.params().robots) {
                let limit = gains.wheel_max;
                prop_assert!(robot.pose.iter().all(|v| v.is_finite()), "{:?}", robot.pose);
                prop_assert!(step.command.iter().all(|w| w.is_finite() && w.abs() <= limit));
            }
        }
    }
}
