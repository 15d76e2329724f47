//! Narrow-phase queries on one obstacle, and the broad-phase tree: every parry call lives here
//! (and the shape conversion in [`super::shape`]).

use alloc::vec::Vec;

use parry2d_f64::bounding_volume::Aabb;
use parry2d_f64::math::{Isometry, Point, Vector};
use parry2d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry2d_f64::query::{cast_shapes, ShapeCastOptions};
use parry2d_f64::shape::{Ball, SharedShape};

use crate::math::Vector2;

/// Where a robot disc stands relative to one obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Signed distance between the disc and the obstacle [m]: gap when apart, minus the
    /// penetration depth when overlapping.
    pub distance: f64,
    /// The nearest point of the obstacle's boundary to the disc centre [m].
    pub point: Vector2<f64>,
    /// Unit outward normal of the obstacle at `point` (the gradient of `distance` with respect
    /// to the disc centre, away from the medial axis).
    pub normal: Vector2<f64>,
}

/// Signed distance, nearest boundary point and outward normal for a disc of radius `r` at `p`.
pub(crate) fn disc_contact(shape: &SharedShape, pose: &Isometry<f64>, p: &Vector2<f64>, r: f64) -> Contact {
    let pt = Point::new(p[0], p[1]);
    let (proj, feature) = shape.project_point_and_get_feature(pose, &pt);
    let boundary = Vector2::new(proj.point.x, proj.point.y);
    let delta = p - boundary;
    let d = delta.norm();
    let normal = if d > 1e-12 {
        if proj.is_inside {
            -delta / d
        } else {
            delta / d
        }
    } else {
        // On the boundary: the feature's normal, rotated into the world frame.
        let local = pose.inverse_transform_point(&proj.point);
        match shape.feature_normal_at_point(feature, &local) {
            Some(n) => {
                let w = pose.rotation * n.into_inner();
                Vector2::new(w.x, w.y)
            }
            None => {
                let c = pose.translation.vector;
                let out = Vector2::new(p[0] - c.x, p[1] - c.y);
                let len = out.norm();
                if len > 0.0 {
                    out / len
                } else {
                    Vector2::new(1.0, 0.0)
                }
            }
        }
    };
    let signed = if proj.is_inside { -d } else { d };
    Contact { distance: signed - r, point: boundary, normal }
}

/// Unsigned distance from point `p` to the solid obstacle (0 inside): the broad-phase cost.
pub(crate) fn solid_distance(shape: &SharedShape, pose: &Isometry<f64>, p: &Vector2<f64>) -> f64 {
    shape.distance_to_point(pose, &Point::new(p[0], p[1]), true)
}

/// First time in `[0, horizon]` at which a disc of radius `r` starting at `p` with velocity
/// `v` touches the obstacle moving with `v_obstacle` (both velocities constant); `Some(0)` when
/// already in contact, `None` when no contact within the horizon.
pub(crate) fn time_to_contact(
    shape: &SharedShape,
    pose: &Isometry<f64>,
    v_obstacle: &Vector2<f64>,
    p: &Vector2<f64>,
    r: f64,
    v: &Vector2<f64>,
    horizon: f64,
) -> Option<f64> {
    let disc = Ball::new(r);
    let robot = Isometry::translation(p[0], p[1]);
    let options = ShapeCastOptions {
        max_time_of_impact: horizon,
        target_distance: 0.0,
        stop_at_penetration: true,
        compute_impact_geometry_on_penetration: false,
    };
    let hit = cast_shapes(
        &robot,
        &Vector::new(v[0], v[1]),
        &disc,
        pose,
        &Vector::new(v_obstacle[0], v_obstacle[1]),
        shape.as_ref(),
        options,
    );
    // Every shape here is convex with a support map, which cast_shapes always supports.
    hit.ok().flatten().map(|h| h.time_of_impact)
}

/// World-space bounding box `[min, max]` of the obstacle at `pose`.
pub(crate) fn bounding_box(shape: &SharedShape, pose: &Isometry<f64>) -> (Vector2<f64>, Vector2<f64>) {
    let aabb = shape.compute_aabb(pose);
    (Vector2::new(aabb.mins.x, aabb.mins.y), Vector2::new(aabb.maxs.x, aabb.maxs.y))
}

/// A bounding-volume hierarchy over boxes (parry's BVH); leaves are `0..boxes.len()`.
pub(crate) struct BoxTree {
    bvh: Bvh,
}

impl BoxTree {
    /// Builds the tree (binned SAH).
    pub(crate) fn new(boxes: &[(Vector2<f64>, Vector2<f64>)]) -> Self {
        let leaves: Vec<Aabb> = boxes
            .iter()
            .map(|(lo, hi)| Aabb::new(Point::new(lo[0], lo[1]), Point::new(hi[0], hi[1])))
            .collect();
        Self { bvh: Bvh::from_leaves(BvhBuildStrategy::default(), &leaves) }
    }

    /// The leaf minimising `cost(leaf)` (a distance ≥ 0, bounded below by the leaf's box
    /// distance to `p`), with its cost; `None` for an empty tree.
    pub(crate) fn nearest(&self, p: &Vector2<f64>, cost: impl Fn(u32) -> f64) -> Option<(u32, f64)> {
        if self.bvh.is_empty() {
            return None;
        }
        let pt = Point::new(p[0], p[1]);
        self.bvh
            .project_point(&pt, f64::MAX, |leaf, _| {
                let d = cost(leaf);
                // parry ranks candidates by the distance from `pt` to the returned point: hand
                // it a point at distance `d` along x.
                Some(parry2d_f64::query::PointProjection::new(d == 0.0, Point::new(pt.x + d, pt.y)))
            })
            .map(|(leaf, _)| (leaf, cost(leaf)))
    }

    /// Calls `f` for every leaf whose box intersects `[lo, hi]`.
    pub(crate) fn for_each_overlapping(&self, lo: &Vector2<f64>, hi: &Vector2<f64>, mut f: impl FnMut(u32)) {
        let aabb = Aabb::new(Point::new(lo[0], lo[1]), Point::new(hi[0], hi[1]));
        for leaf in self.bvh.intersect_aabb(&aabb) {
            f(leaf);
        }
    }
}
