//! [`ObstacleField`]: a set of obstacles with time-dependent queries and a broad phase.

use alloc::vec::Vec;

use parry2d_f64::math::Isometry;
use parry2d_f64::shape::SharedShape;

use super::motion::{Motion, Pose};
use super::query::{bounding_box, disc_contact, solid_distance, time_to_contact, BoxTree, Contact};
use super::shape::{isometry, Shape};
use crate::error::{check_magnitude, Error, Result};
use crate::math::Vector2;

/// One obstacle: a shape and how it moves.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Obstacle {
    /// Geometry in the obstacle's frame.
    pub shape: Shape,
    /// Motion of the frame.
    pub motion: Motion,
}

impl Obstacle {
    /// A static obstacle at `position` with orientation 0.
    pub fn fixed(shape: Shape, position: [f64; 2]) -> Self {
        Self { shape, motion: Motion::fixed(position) }
    }
}

/// The obstacle nearest to a robot disc, and where it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// Index of the obstacle in the field.
    pub obstacle: usize,
    /// Distance, boundary point and outward normal.
    pub contact: Contact,
}

/// Obstacles with queries that take time `t`. Built once (shapes converted, static obstacles
/// in a BVH); queries allocate nothing and are safe to share read-only across threads.
///
/// ```
/// use nonholo::obstacles::{Obstacle, ObstacleField, Shape};
/// use nonholo::math::Vector2;
/// let field = ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 1.0 }, [3.0, 0.0])]).unwrap();
/// // A robot disc of radius 0.5 at the origin: gap 3 − 1 − 0.5.
/// assert!((field.signed_distance(&Vector2::new(0.0, 0.0), 0.5, 0.0) - 1.5).abs() < 1e-12);
/// ```
pub struct ObstacleField {
    obstacles: Vec<Obstacle>,
    shapes: Vec<SharedShape>,
    /// Obstacle indices of the static ones, in BVH leaf order, and their fixed poses.
    static_ids: Vec<usize>,
    static_poses: Vec<Isometry<f64>>,
    moving_ids: Vec<usize>,
    tree: BoxTree,
}

impl core::fmt::Debug for ObstacleField {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("ObstacleField").field("obstacles", &self.obstacles).finish()
    }
}

impl PartialEq for ObstacleField {
    /// Two fields are equal when they hold the same obstacles (the derived data follows).
    fn eq(&self, other: &Self) -> bool {
        self.obstacles == other.obstacles
    }
}

impl Clone for ObstacleField {
    fn clone(&self) -> Self {
        Self::build(self.obstacles.clone())
    }
}

impl ObstacleField {
    /// Validates every obstacle and builds the field.
    ///
    /// # Errors
    /// The first invalid shape or motion parameter, naming the field.
    pub fn new(obstacles: Vec<Obstacle>) -> Result<Self> {
        let mut checked = Vec::with_capacity(obstacles.len());
        for o in obstacles {
            o.motion.validate()?;
            checked.push(Obstacle { shape: o.shape.validated()?, motion: o.motion });
        }
        Ok(Self::build(checked))
    }

    /// Builds from validated obstacles.
    fn build(obstacles: Vec<Obstacle>) -> Self {
        let shapes: Vec<SharedShape> = obstacles.iter().map(|o| o.shape.to_parry()).collect();
        let (mut static_ids, mut moving_ids) = (Vec::new(), Vec::new());
        for (i, o) in obstacles.iter().enumerate() {
            if o.motion.is_static() {
                static_ids.push(i)
            } else {
                moving_ids.push(i)
            }
        }
        let static_poses: Vec<Isometry<f64>> =
            static_ids.iter().map(|&i| to_iso(&obstacles[i].motion.pose_at(0.0))).collect();
        let boxes: Vec<_> =
            static_ids.iter().zip(&static_poses).map(|(&i, pose)| bounding_box(&shapes[i], pose)).collect();
        let tree = BoxTree::new(&boxes);
        Self { obstacles, shapes, static_ids, static_poses, moving_ids, tree }
    }

    /// The empty field.
    pub fn empty() -> Self {
        Self::build(Vec::new())
    }

    /// Number of obstacles.
    pub fn len(&self) -> usize {
        self.obstacles.len()
    }

    /// True when there are no obstacles.
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// The obstacles (validated, polygons counter-clockwise).
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// True when some obstacle moves.
    pub fn has_moving(&self) -> bool {
        !self.moving_ids.is_empty()
    }

    /// The indices of the moving obstacles.
    pub fn moving_indices(&self) -> &[usize] {
        &self.moving_ids
    }

    /// Pose of obstacle `i` at time `t`.
    pub fn pose_at(&self, i: usize, t: f64) -> Pose {
        self.obstacles[i].motion.pose_at(t)
    }

    /// Velocity of obstacle `i` at time `t`.
    pub fn velocity_at(&self, i: usize, t: f64) -> Vector2<f64> {
        self.obstacles[i].motion.velocity_at(t)
    }

    /// The outline of obstacle `i` at time `t` in world coordinates (see [`Shape::outline`]),
    /// appended to `out`.
    pub fn outline(&self, i: usize, t: f64, segments: usize, out: &mut Vec<[f64; 2]>) {
        let start = out.len();
        self.obstacles[i].shape.outline(segments, out);
        let pose = self.pose_at(i, t);
        let (s, c) = crate::math::sin_cos_f64(pose.angle);
        for v in &mut out[start..] {
            let (x, y) = (v[0], v[1]);
            *v = [pose.position[0] + c * x - s * y, pose.position[1] + s * x + c * y];
        }
    }

    /// The contact between a disc (centre `p`, radius `r`) and obstacle `i` at time `t`.
    pub fn contact(&self, i: usize, p: &Vector2<f64>, r: f64, t: f64) -> Contact {
        disc_contact(&self.shapes[i], &to_iso(&self.pose_at(i, t)), p, r)
    }

    /// The nearest obstacle to the disc at time `t` (smallest signed distance), through the
    /// broad phase; `None` for an empty field.
    pub fn nearest(&self, p: &Vector2<f64>, r: f64, t: f64) -> Option<Nearest> {
        let mut best = self.nearest_static(p, r);
        for &i in &self.moving_ids {
            let c = self.contact(i, p, r, t);
            if best.is_none_or(|b: Nearest| c.distance < b.contact.distance) {
                best = Some(Nearest { obstacle: i, contact: c });
            }
        }
        best
    }

    /// The same answer as [`ObstacleField::nearest`] by checking every obstacle (no broad
    /// phase); for tests and benchmarks.
    pub fn nearest_brute_force(&self, p: &Vector2<f64>, r: f64, t: f64) -> Option<Nearest> {
        (0..self.len())
            .map(|i| Nearest { obstacle: i, contact: self.contact(i, p, r, t) })
            .min_by(|a, b| a.contact.distance.total_cmp(&b.contact.distance))
    }

    /// Signed distance of the disc to the nearest obstacle at time `t` (`+∞` when empty).
    pub fn signed_distance(&self, p: &Vector2<f64>, r: f64, t: f64) -> f64 {
        self.nearest(p, r, t).map_or(f64::INFINITY, |n| n.contact.distance)
    }

    /// Calls `f(obstacle, contact)` for every obstacle whose signed distance to the disc is at
    /// most `radius` at time `t` (static ones found through the broad phase).
    pub fn for_each_within(
        &self,
        p: &Vector2<f64>,
        r: f64,
        t: f64,
        radius: f64,
        mut f: impl FnMut(usize, &Contact),
    ) {
        self.for_each_static_within(p, r, radius, &mut f);
        for &i in &self.moving_ids {
            let c = self.contact(i, p, r, t);
            if c.distance <= radius {
                f(i, &c);
            }
        }
    }

    /// [`ObstacleField::for_each_within`] over the static obstacles only (through the broad
    /// phase; they do not depend on time).
    pub fn for_each_static_within(
        &self,
        p: &Vector2<f64>,
        r: f64,
        radius: f64,
        mut f: impl FnMut(usize, &Contact),
    ) {
        let reach = r + radius.max(0.0);
        let (lo, hi) = (p - Vector2::new(reach, reach), p + Vector2::new(reach, reach));
        self.tree.for_each_overlapping(&lo, &hi, |leaf| {
            let i = self.static_ids[leaf as usize];
            let c = disc_contact(&self.shapes[i], &self.static_poses[leaf as usize], p, r);
            if c.distance <= radius {
                f(i, &c);
            }
        });
    }

    /// All obstacles within `radius` of the disc at time `t`, appended to `out`.
    pub fn within(&self, p: &Vector2<f64>, r: f64, t: f64, radius: f64, out: &mut Vec<Nearest>) {
        self.for_each_within(p, r, t, radius, |obstacle, contact| {
            out.push(Nearest { obstacle, contact: *contact })
        });
    }

    /// First contact of a disc starting at `p` with constant velocity `v` over `[t, t + horizon]`,
    /// each obstacle moving with its velocity at `t` (constant over the horizon): `(time from
    /// t, obstacle)`, `Some((0, i))` when already touching, `None` when free.
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::InvalidParameter`] for a bad `horizon`, velocity, point,
    /// radius or time (each within [`crate::error::MAX_MAGNITUDE`]).
    pub fn time_to_contact(
        &self,
        p: &Vector2<f64>,
        r: f64,
        v: &Vector2<f64>,
        t: f64,
        horizon: f64,
    ) -> Result<Option<(f64, usize)>> {
        check_magnitude("horizon", horizon)?;
        if horizon < 0.0 {
            return Err(Error::InvalidParameter { field: "horizon", reason: "must be >= 0" });
        }
        // Within the world bound, every swept position stays finite.
        for (field, value) in [("velocity", v[0]), ("velocity", v[1]), ("point", p[0]), ("point", p[1])] {
            check_magnitude(field, value)?;
        }
        check_magnitude("radius", r)?;
        check_magnitude("t", t)?;
        let mut best: Option<(f64, usize)> = None;
        let mut consider = |i: usize, pose: &Isometry<f64>, vo: Vector2<f64>| {
            if let Some(toi) = time_to_contact(&self.shapes[i], pose, &vo, p, r, v, horizon) {
                if best.is_none_or(|(b, _)| toi < b) {
                    best = Some((toi, i));
                }
            }
        };
        // Static obstacles: those whose box meets the disc's swept box.
        let end = p + v * horizon;
        let lo = Vector2::new(p[0].min(end[0]) - r, p[1].min(end[1]) - r);
        let hi = Vector2::new(p[0].max(end[0]) + r, p[1].max(end[1]) + r);
        self.tree.for_each_overlapping(&lo, &hi, |leaf| {
            consider(self.static_ids[leaf as usize], &self.static_poses[leaf as usize], Vector2::zeros())
        });
        for &i in &self.moving_ids {
            let (pose, vo) = self.obstacles[i].motion.state_at(t);
            consider(i, &to_iso(&pose), vo);
        }
        Ok(best)
    }

    /// Nearest static obstacle through the BVH.
    fn nearest_static(&self, p: &Vector2<f64>, r: f64) -> Option<Nearest> {
        if self.static_ids.is_empty() {
            return None;
        }
        let contact = |leaf: u32| {
            disc_contact(
                &self.shapes[self.static_ids[leaf as usize]],
                &self.static_poses[leaf as usize],
                p,
                r,
            )
        };
        let (leaf, gap) = self.tree.nearest(p, |leaf| {
            solid_distance(&self.shapes[self.static_ids[leaf as usize]], &self.static_poses[leaf as usize], p)
        })?;
        if gap > 0.0 {
            // Outside every static obstacle: the nearest solid is the nearest boundary.
            return Some(Nearest { obstacle: self.static_ids[leaf as usize], contact: contact(leaf) });
        }
        // Inside at least one: the deepest of those whose box contains p.
        let mut best: Option<Nearest> = None;
        self.tree.for_each_overlapping(p, p, |leaf| {
            let c = contact(leaf);
            if best.is_none_or(|b| c.distance < b.contact.distance) {
                best = Some(Nearest { obstacle: self.static_ids[leaf as usize], contact: c });
            }
        });
        best
    }
}

fn to_iso(pose: &Pose) -> Isometry<f64> {
    isometry([pose.position[0], pose.position[1]], pose.angle)
}
