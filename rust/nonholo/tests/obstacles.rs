//! Obstacle geometry against independent computations (issue: obstacles, "Must show").

use nonholo::math::SplitMix64;
use nonholo::math::Vector2;
use nonholo::obstacles::{Motion, Obstacle, ObstacleField, Shape};

fn rot(a: f64, v: Vector2<f64>) -> Vector2<f64> {
    let (s, c) = a.sin_cos();
    Vector2::new(c * v[0] - s * v[1], s * v[0] + c * v[1])
}

/// Signed distance from `p` to a polygon (world vertices, CCW) by brute force over its edges.
fn polygon_sd(p: Vector2<f64>, poly: &[Vector2<f64>]) -> f64 {
    let n = poly.len();
    let mut d = f64::INFINITY;
    let mut inside = true;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let ab = b - a;
        let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        d = d.min((p - (a + ab * t)).norm());
        if ab[0] * (p[1] - a[1]) - ab[1] * (p[0] - a[0]) < 0.0 {
            inside = false;
        }
    }
    if inside {
        -d
    } else {
        d
    }
}

/// Analytic signed distance to an oriented box (half extents h, centre c, angle a).
fn box_sd(p: Vector2<f64>, c: Vector2<f64>, a: f64, h: [f64; 2]) -> f64 {
    let q = rot(-a, p - c);
    let d = Vector2::new(q[0].abs() - h[0], q[1].abs() - h[1]);
    let outside = Vector2::new(d[0].max(0.0), d[1].max(0.0)).norm();
    outside + d[0].max(d[1]).min(0.0)
}

/// Analytic signed distance to a capsule along the local x axis.
fn capsule_sd(p: Vector2<f64>, c: Vector2<f64>, a: f64, half: f64, r: f64) -> f64 {
    let q = rot(-a, p - c);
    let x = q[0].clamp(-half, half);
    (q - Vector2::new(x, 0.0)).norm() - r
}

struct Case {
    name: &'static str,
    field: ObstacleField,
    exact: Box<dyn Fn(Vector2<f64>) -> f64>,
}

fn cases() -> Vec<Case> {
    let c = Vector2::new(0.7, -0.4);
    let a = 0.6;
    let poly_local = [[1.0, 0.0], [0.5, 0.9], [-0.8, 0.6], [-0.9, -0.5], [0.2, -1.1]];
    let poly_world: Vec<Vector2<f64>> =
        poly_local.iter().map(|v| c + rot(a, Vector2::new(v[0], v[1]))).collect();
    let at = |shape: Shape| {
        ObstacleField::new(vec![Obstacle {
            shape,
            motion: Motion::Static { position: [c[0], c[1]], angle: a },
        }])
        .unwrap()
    };
    vec![
        Case {
            name: "circle",
            field: at(Shape::Circle { radius: 1.2 }),
            exact: Box::new(move |p| (p - c).norm() - 1.2),
        },
        Case {
            name: "box",
            field: at(Shape::Box { half_extents: [1.5, 0.4] }),
            exact: Box::new(move |p| box_sd(p, c, a, [1.5, 0.4])),
        },
        Case {
            name: "capsule",
            field: at(Shape::Capsule { half_length: 1.0, radius: 0.3 }),
            exact: Box::new(move |p| capsule_sd(p, c, a, 1.0, 0.3)),
        },
        Case {
            name: "polygon",
            field: at(Shape::ConvexPolygon { vertices: poly_local.to_vec() }),
            exact: Box::new(move |p| polygon_sd(p, &poly_world)),
        },
    ]
}

#[test]
fn signed_distance_matches_independent_computation_on_10k_points_per_shape() {
    let mut rng = SplitMix64::new(0x1234_5678_9abc_def0);
    for case in cases() {
        let mut inside = 0;
        for _ in 0..10_000 {
            let p = Vector2::new(rng.range(-3.0, 4.0), rng.range(-4.0, 3.0));
            let r = rng.range(0.0, 0.5);
            let got = case.field.signed_distance(&p, r, 0.0);
            let want = (case.exact)(p) - r;
            assert!((got - want).abs() < 1e-9, "{}: p={p} r={r}: {got} vs {want}", case.name);
            inside += ((case.exact)(p) < 0.0) as usize;
        }
        assert!(inside > 100, "{}: too few inside samples ({inside})", case.name);
    }
}

#[test]
fn signed_distance_is_1_lipschitz_and_its_gradient_is_the_normal() {
    let mut rng = SplitMix64::new(42);
    for case in cases() {
        let mut checked = 0;
        for _ in 0..3000 {
            let p = Vector2::new(rng.range(-3.0, 4.0), rng.range(-4.0, 3.0));
            let q = p + Vector2::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3));
            let (dp, dq) =
                (case.field.signed_distance(&p, 0.1, 0.0), case.field.signed_distance(&q, 0.1, 0.0));
            assert!((dp - dq).abs() <= (p - q).norm() * (1.0 + 1e-12) + 1e-15, "{}: Lipschitz", case.name);
            // Gradient vs central differences, away from the medial axis (where the FD of the
            // exact distance is still a unit vector consistent with a one-sided stencil).
            let h = 1e-6;
            let fd = Vector2::new(
                ((case.exact)(p + Vector2::new(h, 0.0)) - (case.exact)(p - Vector2::new(h, 0.0))) / (2.0 * h),
                ((case.exact)(p + Vector2::new(0.0, h)) - (case.exact)(p - Vector2::new(0.0, h))) / (2.0 * h),
            );
            if (fd.norm() - 1.0).abs() > 1e-4 {
                continue; // on or near the medial axis / a corner of the distance field
            }
            let n = case.field.nearest(&p, 0.1, 0.0).unwrap().contact.normal;
            assert!((n - fd).norm() < 1e-5, "{}: p={p} normal {n} vs fd {fd}", case.name);
            checked += 1;
        }
        assert!(checked > 2000, "{}: only {checked} gradient checks", case.name);
    }
}

#[test]
fn bvh_queries_equal_brute_force_on_a_large_mixed_field() {
    let mut rng = SplitMix64::new(7);
    let mut obstacles = Vec::new();
    for i in 0..400 {
        let pos = [rng.range(-50.0, 50.0), rng.range(-50.0, 50.0)];
        let angle = rng.range(-3.0, 3.0);
        let shape = match i % 4 {
            0 => Shape::Circle { radius: rng.range(0.2, 2.0) },
            1 => Shape::Box { half_extents: [rng.range(0.2, 2.0), rng.range(0.2, 2.0)] },
            2 => Shape::Capsule { half_length: rng.range(0.0, 2.0), radius: rng.range(0.1, 0.5) },
            _ => Shape::ConvexPolygon { vertices: vec![[1.0, 0.0], [0.0, 1.0], [-1.0, 0.2], [-0.3, -0.9]] },
        };
        obstacles.push(Obstacle { shape, motion: Motion::Static { position: pos, angle } });
    }
    obstacles.push(Obstacle {
        shape: Shape::Circle { radius: 1.0 },
        motion: Motion::ConstantVelocity { origin: [0.0, 0.0], velocity: [1.0, 0.5], t0: 0.0, angle: 0.0 },
    });
    let field = ObstacleField::new(obstacles).unwrap();
    for k in 0..5000 {
        let p = Vector2::new(rng.range(-55.0, 55.0), rng.range(-55.0, 55.0));
        let t = (k % 10) as f64;
        let a = field.nearest(&p, 0.3, t).unwrap();
        let b = field.nearest_brute_force(&p, 0.3, t).unwrap();
        assert!((a.contact.distance - b.contact.distance).abs() < 1e-12, "p={p}: {a:?} vs {b:?}");
        let mut within = Vec::new();
        field.within(&p, 0.3, t, 2.0, &mut within);
        let brute = (0..field.len()).filter(|&i| field.contact(i, &p, 0.3, t).distance <= 2.0).count();
        assert_eq!(within.len(), brute);
    }
}

#[test]
fn time_to_contact_matches_the_analytic_circle_circle_solution() {
    let mut rng = SplitMix64::new(99);
    let mut hits = 0;
    for _ in 0..2000 {
        let (ro, r) = (rng.range(0.2, 1.5), rng.range(0.1, 0.5));
        let po = Vector2::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
        let vo = Vector2::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let field = ObstacleField::new(vec![Obstacle {
            shape: Shape::Circle { radius: ro },
            motion: Motion::ConstantVelocity {
                origin: [po[0], po[1]],
                velocity: [vo[0], vo[1]],
                t0: 0.0,
                angle: 0.0,
            },
        }])
        .unwrap();
        let p = Vector2::new(rng.range(-6.0, 6.0), rng.range(-6.0, 6.0));
        let v = Vector2::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
        // |(p − po) + (v − vo) s| = ro + r: smallest s ≥ 0.
        let (d, w, rr) = (p - po, v - vo, ro + r);
        let (qa, qb, qc) = (w.norm_squared(), 2.0 * d.dot(&w), d.norm_squared() - rr * rr);
        let analytic = if qc <= 0.0 {
            Some(0.0)
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            let s = (-qb - disc.max(0.0).sqrt()) / (2.0 * qa);
            (disc >= 0.0 && (0.0..=5.0).contains(&s)).then_some(s)
        };
        let got = field.time_to_contact(&p, r, &v, 0.0, 5.0).unwrap().map(|(s, _)| s);
        match (got, analytic) {
            (Some(a), Some(b)) => {
                assert!((a - b).abs() < 1e-6, "toi {a} vs {b}");
                hits += 1;
            }
            (None, None) => {}
            // Grazing contacts at the horizon or tangency may differ by the solver tolerance.
            (a, b) => {
                let s = a.or(b).unwrap();
                let gap = ((d + w * s).norm() - rr).abs();
                assert!(gap < 1e-6 || (s - 5.0).abs() < 1e-6, "toi {a:?} vs {b:?}");
            }
        }
    }
    assert!(hits > 200, "only {hits} contacts");
    let field = ObstacleField::empty();
    assert_eq!(field.time_to_contact(&Vector2::zeros(), 0.1, &Vector2::new(1.0, 0.0), 0.0, 1.0), Ok(None));
    assert!(field.time_to_contact(&Vector2::zeros(), 0.1, &Vector2::new(f64::NAN, 0.0), 0.0, 1.0).is_err());
}

#[test]
fn bad_obstacles_are_refused_with_the_field_named() {
    use nonholo::error::Error;
    let bad =
        |shape: Shape, motion: Motion| ObstacleField::new(vec![Obstacle { shape, motion }]).unwrap_err();
    assert!(matches!(
        bad(Shape::Circle { radius: -1.0 }, Motion::fixed([0.0, 0.0])),
        Error::InvalidParameter { field: "radius", .. }
    ));
    assert!(matches!(
        bad(Shape::ConvexPolygon { vertices: vec![[0.0, 0.0], [1.0, 1.0]] }, Motion::fixed([0.0, 0.0])),
        Error::InvalidParameter { field: "vertices", .. }
    ));
    assert_eq!(
        bad(Shape::Circle { radius: 1.0 }, Motion::fixed([f64::NAN, 0.0])),
        Error::NonFinite { field: "position" }
    );
}

#[test]
fn outlines_lie_on_the_boundary_at_the_pose_of_time_t() {
    let field = ObstacleField::new(vec![
        Obstacle {
            shape: Shape::Capsule { half_length: 1.0, radius: 0.3 },
            motion: Motion::ConstantVelocity {
                origin: [1.0, 2.0],
                velocity: [0.5, 0.0],
                t0: 0.0,
                angle: 0.7,
            },
        },
        Obstacle::fixed(Shape::Circle { radius: 0.5 }, [-2.0, 0.0]),
        Obstacle {
            shape: Shape::Box { half_extents: [1.0, 0.5] },
            motion: Motion::Static { position: [0.0, -3.0], angle: 0.3 },
        },
    ])
    .unwrap();
    for i in 0..field.len() {
        let mut out = Vec::new();
        field.outline(i, 4.0, 64, &mut out);
        assert!(out.len() >= 4);
        for v in &out {
            let d = field.contact(i, &Vector2::new(v[0], v[1]), 0.0, 4.0).distance;
            assert!(d.abs() < 1e-9, "obstacle {i}: outline point {v:?} at distance {d}");
        }
    }
}

#[test]
fn degenerate_points_get_finite_exact_answers() {
    // Regressions: the centre of a disc (parry divides by zero there), points exactly on polygon
    // edges and vertices (parry's iterative projection may pick a far vertex), the axis of a
    // capsule, the centre of a box.
    let field = ObstacleField::new(vec![
        Obstacle::fixed(Shape::Circle { radius: 1.0 }, [3.0, 0.0]),
        Obstacle {
            shape: Shape::ConvexPolygon { vertices: vec![[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]] },
            motion: Motion::Static { position: [-3.0, 0.0], angle: 0.3 },
        },
        Obstacle {
            shape: Shape::Capsule { half_length: 1.0, radius: 0.5 },
            motion: Motion::Static { position: [0.0, 4.0], angle: 0.2 },
        },
        Obstacle {
            shape: Shape::Box { half_extents: [1.0, 0.5] },
            motion: Motion::Static { position: [0.0, -4.0], angle: -0.4 },
        },
    ])
    .unwrap();
    let centre = field.nearest(&Vector2::new(3.0, 0.0), 0.0, 0.0).unwrap();
    assert_eq!((centre.obstacle, centre.contact.distance), (0, -1.0));
    assert!((centre.contact.normal.norm() - 1.0).abs() < 1e-15);
    for (i, c) in [(1, Vector2::new(-3.0, 0.0)), (2, Vector2::new(0.0, 4.0)), (3, Vector2::new(0.0, -4.0))] {
        let n = field.contact(i, &c, 0.0, 0.0);
        assert!(
            n.distance.is_finite() && n.distance < 0.0 && (n.normal.norm() - 1.0).abs() < 1e-12,
            "{i}: {n:?}"
        );
    }
    // Boundary points returned by `nearest` are on the boundary (distance 0) when queried again.
    let mut rng = SplitMix64::new(5);
    for _ in 0..2000 {
        let p = Vector2::new(rng.range(-5.0, 5.0), rng.range(-6.0, 6.0));
        let n = field.nearest(&p, 0.0, 0.0).unwrap();
        let again = field.contact(n.obstacle, &n.contact.point, 0.0, 0.0).distance;
        assert!(again.abs() < 1e-12, "p={p}: boundary point at distance {again}");
    }
    // Overlapping at rest: contact now, not "never".
    let toi = field.time_to_contact(&Vector2::new(0.0, -4.0), 0.1, &Vector2::zeros(), 0.0, 1.0).unwrap();
    assert_eq!(toi, Some((0.0, 3)));
}
