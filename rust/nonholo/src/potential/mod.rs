//! Potential fields for obstacle avoidance, with analytic gradients.
//!
//! - [`TanhRepulsion`]: the bounded tanh repulsion of the spherical-robot paper (spec
//!   `spherical.md` §5, Eq. 34–37), generalised to any obstacle shape through the signed
//!   distance of the robot disc, with the modified error [`modified_error`];
//! - [`Firas`]: Khatib's FIRAS repulsion in the signed clearance (Khatib 1986);
//! - [`EllipseRepulsion`]: FIRAS in the metric of a frozen ellipse, the detection ellipse and
//!   its test (spec `mpc-apf.md` §4, §5.1);
//! - [`AttractiveWell`]: the parabolic well, the total force and the steering direction
//!   (spec `mpc-apf.md` §5.2–§5.3);
//! - [`virtual_goal`]: the virtual goal of an avoidance episode (spec `mpc-apf.md` §6);
//! - [`Potential`]: tanh or FIRAS as one closed set, lane-generic (the planar FL + APF law and
//!   its batch kernel).
//!
//! The settings are plain structs with documented defaults and a `validate()`; the formulas
//! assume validated settings. Per-obstacle formulas are generic over [`Real`]
//! and work without an allocator; the sums over an
//! [`ObstacleField`](crate::obstacles::ObstacleField) are `f64` and need the `alloc` feature.
//!
//! Sign convention: every `force` is the *negative* gradient of the matching `potential`
//! (where a potential exists), i.e. it points downhill, away from obstacles and toward goals.

mod attractive;
mod ellipse;
mod firas;
mod repulsion;
mod tanh;
mod virtual_goal;

pub use attractive::{steering_direction, total_force, total_potential, AttractiveWell};
pub use ellipse::{ellipse_distance, ellipse_matrix, EllipseRepulsion};
pub use firas::Firas;
pub use repulsion::Potential;
pub use tanh::{modified_error, TanhRepulsion, TANH_CUTOFF_FRACTION};
pub use virtual_goal::{pass_side, virtual_goal, VirtualGoalSettings};

use crate::error::{check_finite, Error, Result};
use crate::math::{Real, Vector2};

/// Guard of the centre distance, `d ← max(d, 10⁻⁹)` (spec `spherical.md` §5, Eq. 34).
pub(crate) const MIN_CENTRE_DISTANCE: f64 = 1e-9;

/// Checks that a gain is finite and `>= 0`.
pub(crate) fn check_non_negative<T: Real>(field: &'static str, v: T) -> Result<T> {
    check_finite(field, v)?;
    if v >= T::zero() {
        Ok(v)
    } else {
        Err(Error::InvalidParameter { field, reason: "must be >= 0" })
    }
}

/// Guarded centre distance and outward unit normal of `p` from a circle centre `c`:
/// `d = max(|p − c|, 10⁻⁹)`, `n = (p − c)/d` (spec `spherical.md` §5, Eq. 34).
#[inline]
pub(crate) fn centre_distance<T: Real>(p: &Vector2<T>, c: &Vector2<T>) -> (T, Vector2<T>) {
    let delta = p - c;
    let d = delta.norm().max(T::c(MIN_CENTRE_DISTANCE));
    (d, delta / d)
}
