//! Obstacles: shapes (circle, oriented box, convex polygon, capsule) with motion laws, and an
//! [`ObstacleField`] answering time-dependent queries for a robot disc — signed distance,
//! nearest point and outward normal, all obstacles within a radius, time to first contact —
//! with a BVH broad phase (parry2d) over the static ones.
//!
//! Obstacles are `f64` (parry2d-f64) and need the `alloc` feature.

mod field;
mod motion;
mod query;
mod shape;

pub use field::{Nearest, Obstacle, ObstacleField};
pub use motion::{Motion, Pose};
pub use query::Contact;
pub use shape::Shape;

use crate::math::Real;

/// `√x` for `f64` through the scalar trait (works without std).
pub(crate) fn sqrt(x: f64) -> f64 {
    fn go<T: Real>(x: T) -> T {
        x.sqrt()
    }
    go(x)
}

/// `⌊x⌋` for `f64` through the scalar trait (works without std).
pub(crate) fn floor(x: f64) -> f64 {
    fn go<T: Real>(x: T) -> T {
        x.floor()
    }
    go(x)
}
