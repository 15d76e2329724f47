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
    /// Signed distance between the disc and the obstacle \[m\]: gap when apart, minus the
    /// penetration depth when overlapping.
    pub distance: f64,
    /// The nearest point of the obstacle's boundary to the disc centre \[m\].
    pub point: Vector2<f64>,
    /// Unit outward normal of the obstacle at `point` (the gradient of `distance` with respect
    /// to the disc centre, away from the medial axis).
    pub normal: Vector2<f64>,
}

/// Signed distance, nearest boundary point and outward normal for a disc of radius `r` at `p`.
///
/// Exact closed forms per shape in the obstacle frame (parry's iterative projection can return
/// a vertex for points within rounding of an edge, and divides by zero at a disc's centre):
/// every point — centre, boundary, medial axis — gets a finite answer.
pub(crate) fn disc_contact(shape: &SharedShape, pose: &Isometry<f64>, p: &Vector2<f64>, r: f64) -> Contact {
    let local = pose.inverse_transform_point(&Point::new(p[0], p[1]));
    let (signed, boundary, normal) = local_contact(shape, Vector2::new(local.x, local.y));
    let b = pose * Point::new(boundary[0], boundary[1]);
    let n = pose.rotation * Vector::new(normal[0], normal[1]);
    Contact { distance: signed - r, point: Vector2::new(b.x, b.y), normal: Vector2::new(n.x, n.y) }
}

/// `(signed distance, boundary point, outward unit normal)` of local point `q`.
fn local_contact(shape: &SharedShape, q: Vector2<f64>) -> (f64, Vector2<f64>, Vector2<f64>) {
    if let Some(ball) = shape.as_ball() {
        let d = q.norm();
        let n = if d > 0.0 { q / d } else { Vector2::new(1.0, 0.0) };
        return (d - ball.radius, n * ball.radius, n);
    }
    if let Some(capsule) = shape.as_capsule() {
        let (a, b) = (capsule.segment.a, capsule.segment.b);
        let (a, ab) = (Vector2::new(a.x, a.y), Vector2::new(b.x - a.x, b.y - a.y));
        let len2 = ab.norm_squared();
        let t = if len2 > 0.0 { ((q - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
        let c = a + ab * t;
        let delta = q - c;
        let d = delta.norm();
        let n = if d > 0.0 {
            delta / d
        } else if len2 > 0.0 {
            Vector2::new(-ab[1], ab[0]) / ab.norm()
        } else {
            Vector2::new(1.0, 0.0)
        };
        return (d - capsule.radius, c + n * capsule.radius, n);
    }
    if let Some(cuboid) = shape.as_cuboid() {
        let h = Vector2::new(cuboid.half_extents.x, cuboid.half_extents.y);
        let excess = Vector2::new(q[0].abs() - h[0], q[1].abs() - h[1]);
        if excess[0] > 0.0 || excess[1] > 0.0 {
            let c = Vector2::new(q[0].clamp(-h[0], h[0]), q[1].clamp(-h[1], h[1]));
            let delta = q - c;
            let d = delta.norm();
            return (d, c, delta / d);
        }
        // Inside: the nearest face.
        let axis = if excess[0] >= excess[1] { 0 } else { 1 };
        let sign = if q[axis] < 0.0 { -1.0 } else { 1.0 };
        let mut c = q;
        c[axis] = sign * h[axis];
        let mut n = Vector2::zeros();
        n[axis] = sign;
        return (excess[axis], c, n);
    }
    if let Some(poly) = shape.as_convex_polygon() {
        return polygon_contact(poly.points(), q);
    }
    unreachable!("obstacle shapes are balls, capsules, cuboids or convex polygons")
}

/// Exact projection on a counter-clockwise convex polygon, edge by edge.
fn polygon_contact(points: &[Point<f64>], q: Vector2<f64>) -> (f64, Vector2<f64>, Vector2<f64>) {
    let n = points.len();
    let mut inside = true;
    let mut best = (f64::INFINITY, Vector2::zeros(), Vector2::zeros());
    for i in 0..n {
        let (a, b) = (points[i], points[(i + 1) % n]);
        let (a, ab) = (Vector2::new(a.x, a.y), Vector2::new(b.x - a.x, b.y - a.y));
        let len2 = ab.norm_squared();
        let edge_normal = Vector2::new(ab[1], -ab[0]) / ab.norm();
        if edge_normal.dot(&(q - a)) > 0.0 {
            inside = false;
        }
        let t = ((q - a).dot(&ab) / len2).clamp(0.0, 1.0);
        let c = a + ab * t;
        let d = (q - c).norm();
        if d < best.0 {
            best = (d, c, edge_normal);
        }
    }
    let (d, c, edge_normal) = best;
    let normal = if d > 1e-12 * (1.0 + q.norm()) {
        if inside {
            (c - q) / d
        } else {
            (q - c) / d
        }
    } else {
        edge_normal
    };
    (if inside { -d } else { d }, c, normal)
}

/// Unsigned distance from point `p` to the solid obstacle (0 inside): the broad-phase cost.
pub(crate) fn solid_distance(shape: &SharedShape, pose: &Isometry<f64>, p: &Vector2<f64>) -> f64 {
    let local = pose.inverse_transform_point(&Point::new(p[0], p[1]));
    local_contact(shape, Vector2::new(local.x, local.y)).0.max(0.0)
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
    // Already touching (the shape cast would miss it when the relative velocity is zero).
    if disc_contact(shape, pose, p, r).distance <= 0.0 {
        return Some(0.0);
    }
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
