//! The NMPC benchmark course (`docs/nmpc.md`, the benchmark): shared by the tests, the
//! Rust bench and the Python bench so all measure the same problem.

use nonholo::obstacles::{Obstacle, ObstacleField, Shape};
use nonholo::reference::{Diamond, DiamondTiming};

/// Closed-loop steps of the benchmark (40 s at `Δt = 0.05 s`: one lap).
pub const STEPS: usize = 800;

/// The start pose: the diamond's first vertex, heading along its first edge.
pub const START: [f64; 3] = [3.0, 0.0, 3.0 * core::f64::consts::FRAC_PI_4];

/// The obstacles as `(edge, fraction along it, offset along the outward normal [m], radius [m])`
/// on the diamond with vertices `(3, 0), (0, 3), (−3, 0), (0, −3)` (edge `e` runs from vertex
/// `e` to vertex `e + 1`).
pub const SPOTS: [(usize, f64, f64, f64); 6] = [
    (0, 0.3, 0.45, 0.4),
    (0, 0.75, -0.4, 0.3),
    (1, 0.5, 0.5, 0.5),
    (2, 0.4, -0.45, 0.45),
    (3, 0.3, 0.4, 0.35),
    (3, 0.75, -0.5, 0.5),
];

/// The reference (a diamond of half-diagonal 3 m, one lap in 40 s from `(3, 0)` at constant
/// speed) and six discs of radius 0.3–0.5 m whose centres sit 0.40–0.50 m off the path,
/// alternating sides.
pub fn benchmark_course() -> (Diamond<f64>, ObstacleField) {
    let w = 2.0 * core::f64::consts::PI / 40.0;
    let Ok(d) = Diamond::new(3.0, w, [0.0, 0.0], DiamondTiming::ConstantSpeed) else {
        unreachable!("valid constants")
    };
    let v = [[3.0, 0.0], [0.0, 3.0], [-3.0, 0.0], [0.0, -3.0]];
    let obstacles = SPOTS
        .iter()
        .map(|&(e, f, off, r)| {
            let (a, b): ([f64; 2], [f64; 2]) = (v[e], v[(e + 1) % 4]);
            let p = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
            let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            let n = (mid[0] * mid[0] + mid[1] * mid[1]).sqrt();
            let out = [mid[0] / n, mid[1] / n];
            Obstacle::fixed(Shape::Circle { radius: r }, [p[0] + off * out[0], p[1] + off * out[1]])
        })
        .collect();
    let Ok(field) = ObstacleField::new(obstacles) else { unreachable!("valid constants") };
    (d, field)
}
