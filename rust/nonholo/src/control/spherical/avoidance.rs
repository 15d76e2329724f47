//! Obstacle modification of the spherical-robot laws (spec `spherical.md` §5, Eq. 34–38, 47):
//! the repulsive field `F` that shifts the tracked reference, `ē = r − p + F`.

use alloc::sync::Arc;

use crate::error::{check_finite, Error, Result};
use crate::math::{Real, Vector2};
use crate::obstacles::ObstacleField;
use crate::potential::TanhRepulsion;

/// The obstacle term of the spherical-robot laws: an [`ObstacleField`] (static and moving
/// obstacles, queried at the evaluation time `t`, SOURCED: the trajectories are known to the
/// controller), the bounded [`TanhRepulsion`] (η = 4 m, σ = 2 1/m by default) and the robot
/// radius. The force on the robot centre `p` at time `t` is [`TanhRepulsion::field_force`]
/// (Eq. 35–36):
///
/// $$F = \sum_i \eta\, g(s_i)\, n_i,\qquad g(s) = \tfrac12\big[1 - \tanh(\sigma s)\big],$$
///
/// with `s_i` the signed distance of the robot disc to obstacle `i` (`d_i − D_i` for a circle
/// of inflated size `D_i` = obstacle radius + robot radius) and `n_i` the outward normal. Shared
/// read-only (`Arc`) between the law, the cascade's finite differences and a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Avoidance {
    field: Arc<ObstacleField>,
    repulsion: TanhRepulsion<f64>,
    robot_radius: f64,
}

impl Avoidance {
    /// The field of `field` on a robot disc of `robot_radius` \[m\], default repulsion
    /// (η = 4, σ = 2). With the spec's inflated sizes `D_i` as circle radii, pass 0.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] (`"robot_radius"`) unless
    /// `robot_radius` is finite and ≥ 0.
    pub fn new(field: Arc<ObstacleField>, robot_radius: f64) -> Result<Self> {
        check_finite("robot_radius", robot_radius)?;
        if robot_radius < 0.0 {
            return Err(Error::InvalidParameter { field: "robot_radius", reason: "must be >= 0" });
        }
        Ok(Self { field, repulsion: TanhRepulsion::default(), robot_radius })
    }

    /// The same with another repulsion profile.
    ///
    /// # Errors
    /// When `repulsion` does not [validate](TanhRepulsion::validate) (`eta`, `sigma`).
    pub fn with_repulsion(mut self, repulsion: TanhRepulsion<f64>) -> Result<Self> {
        repulsion.validate()?;
        self.repulsion = repulsion;
        Ok(self)
    }

    /// The obstacles.
    pub fn field(&self) -> &ObstacleField {
        &self.field
    }

    /// The shared handle of the obstacles.
    pub fn field_arc(&self) -> &Arc<ObstacleField> {
        &self.field
    }

    /// The repulsion profile.
    pub fn repulsion(&self) -> &TanhRepulsion<f64> {
        &self.repulsion
    }

    /// The robot radius \[m\].
    pub fn robot_radius(&self) -> f64 {
        self.robot_radius
    }

    /// The repulsive force `F(p, t)` (Eq. 35–36), in the law's scalar type.
    #[inline]
    pub fn force<T: Real>(&self, p: &Vector2<T>, t: T) -> Vector2<T> {
        let p64 = Vector2::new(p[0].to_f64(), p[1].to_f64());
        let f = self.repulsion.field_force(&self.field, &p64, self.robot_radius, t.to_f64());
        Vector2::new(T::c(f[0]), T::c(f[1]))
    }

    /// The clearance `min_i s_i` (`min_i (d_i − D_i)` for circles) of the robot disc at `p`,
    /// time `t` (`+∞` without obstacles).
    #[inline]
    pub fn clearance<T: Real>(&self, p: &Vector2<T>, t: T) -> T {
        let p64 = Vector2::new(p[0].to_f64(), p[1].to_f64());
        T::c(self.field.signed_distance(&p64, self.robot_radius, t.to_f64()))
    }
}
