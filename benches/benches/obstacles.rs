//! Obstacle queries: 1,000 robots × 1,000 static obstacles, nearest obstacle through the BVH
//! (`ObstacleField::nearest`) vs checking every obstacle (`nearest_brute_force`), and the cost of
//! one signed-distance query. The Python side (`benches/bench_obstacles.py`) compares the batch
//! signed distance against shapely.
//!
//! Run with `cargo bench -p nonholo-benches --bench obstacles` (release; debug builds are slow).

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nonholo::math::SplitMix64;
use nonholo::math::Vector2;
use nonholo::obstacles::{Obstacle, ObstacleField, Shape};

/// `n` seeded static obstacles in a square of half-width `half`: circles, boxes, convex
/// polygons (points on an ellipse in angular order) and capsules, a quarter each.
fn obstacles(n: usize, half: f64, seed: u64) -> Vec<Obstacle> {
    let mut rng = SplitMix64::new(seed);
    (0..n)
        .map(|i| {
            let pos = [rng.range(-half, half), rng.range(-half, half)];
            let angle = rng.range(-core::f64::consts::PI, core::f64::consts::PI);
            let shape = match i % 4 {
                0 => Shape::Circle { radius: rng.range(0.3, 1.5) },
                1 => Shape::Box { half_extents: [rng.range(0.3, 1.5), rng.range(0.3, 1.5)] },
                2 => {
                    let k = 4 + (rng.uniform() * 5.0) as usize;
                    let (sx, sy) = (rng.range(0.5, 1.5), rng.range(0.5, 1.5));
                    let vertices = (0..k)
                        .map(|j| {
                            let a = core::f64::consts::TAU * (j as f64 + 0.8 * rng.uniform()) / k as f64;
                            [sx * a.cos(), sy * a.sin()]
                        })
                        .collect();
                    Shape::ConvexPolygon { vertices }
                }
                _ => Shape::Capsule { half_length: rng.range(0.3, 1.5), radius: rng.range(0.2, 0.6) },
            };
            let mut o = Obstacle::fixed(shape, pos);
            if let nonholo::obstacles::Motion::Static { angle: a, .. } = &mut o.motion {
                *a = angle;
            }
            o
        })
        .collect()
}

fn robots(n: usize, half: f64, seed: u64) -> Vec<Vector2<f64>> {
    let mut rng = SplitMix64::new(seed);
    (0..n).map(|_| Vector2::new(rng.range(-half, half), rng.range(-half, half))).collect()
}

const HALF: f64 = 60.0;
const ROBOT_RADIUS: f64 = 0.3;

fn bench_nearest(c: &mut Criterion) {
    let field = ObstacleField::new(obstacles(1000, HALF, 1)).unwrap();
    let ps = robots(1000, HALF, 2);
    // Both answer the same question; check before timing.
    for p in &ps {
        let (a, b) = (
            field.nearest(p, ROBOT_RADIUS, 0.0).unwrap(),
            field.nearest_brute_force(p, ROBOT_RADIUS, 0.0).unwrap(),
        );
        assert!((a.contact.distance - b.contact.distance).abs() < 1e-12, "{a:?} vs {b:?}");
    }
    let mut g = c.benchmark_group("nearest_1000_robots_x_1000_obstacles");
    g.throughput(Throughput::Elements(ps.len() as u64));
    g.bench_function("bvh", |b| {
        b.iter(|| {
            ps.iter()
                .map(|p| field.nearest(black_box(p), ROBOT_RADIUS, 0.0).unwrap().contact.distance)
                .sum::<f64>()
        })
    });
    g.bench_function("brute_force", |b| {
        b.iter(|| {
            ps.iter()
                .map(|p| field.nearest_brute_force(black_box(p), ROBOT_RADIUS, 0.0).unwrap().contact.distance)
                .sum::<f64>()
        })
    });
    g.finish();
}

fn bench_single_query(c: &mut Criterion) {
    let mut g = c.benchmark_group("signed_distance_one_point");
    g.throughput(Throughput::Elements(1));
    let p = Vector2::new(0.37, -1.21);
    for &n in &[1usize, 50, 1000] {
        let field =
            ObstacleField::new(obstacles(n, if n == 1 { 2.0 } else { HALF * (n as f64 / 1000.0).sqrt() }, 1))
                .unwrap();
        g.bench_with_input(BenchmarkId::new("obstacles", n), &n, |b, _| {
            b.iter(|| field.signed_distance(black_box(&p), ROBOT_RADIUS, 0.0))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_nearest, bench_single_query);
criterion_main!(benches);
