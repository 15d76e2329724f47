//! Collision monitoring: the simulator measures every robot's clearance to every obstacle, and
//! to the other robots of its environment, at every step and logs contact events. A robot is a
//! disc of `robot_radius`.

use nonholo::math::Vector2;
use nonholo::obstacles::ObstacleField;

/// One contact onset: agent `agent` of environment `env` started touching `other` at `step`
/// (time `time`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionEvent {
    /// Environment index.
    pub env: usize,
    /// Agent index in the environment (0 with one agent).
    pub agent: usize,
    /// Simulation step of the first sample in contact.
    pub step: usize,
    /// Time of that sample \[s\].
    pub time: f64,
    /// What it touched.
    pub other: Collider,
}

/// The other party of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Collider {
    /// Obstacle index in the field.
    Obstacle(usize),
    /// Another robot of the same multi-agent environment (agent index).
    Robot(usize),
}

/// Per-robot contact bookkeeping, updated once per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactLog {
    /// Smallest clearance seen so far \[m\] (`+∞` without obstacles).
    pub min_clearance: f64,
    /// Number of contact onsets (a contact lasting several steps counts once).
    pub collisions: u32,
    /// Number of samples in contact (clearance ≤ 0).
    pub samples_in_contact: u32,
    /// Contact onsets, in time order.
    pub events: Vec<CollisionEvent>,
    /// The clearance of the latest sample \[m\] (`+∞` before the first).
    pub last_clearance: f64,
    in_contact: bool,
}

impl Default for ContactLog {
    fn default() -> Self {
        Self {
            min_clearance: f64::INFINITY,
            collisions: 0,
            samples_in_contact: 0,
            events: Vec::new(),
            last_clearance: f64::INFINITY,
            in_contact: false,
        }
    }
}

impl ContactLog {
    /// Records the clearance of robot `who = (env, agent)` at `p` (disc `radius`) at
    /// `(step, time)` against `field`; returns the clearance (`+∞` for an empty field).
    /// Allocates only on a contact onset.
    pub fn observe(
        &mut self,
        field: &ObstacleField,
        who: (usize, usize),
        p: &Vector2<f64>,
        radius: f64,
        step: usize,
        time: f64,
    ) -> f64 {
        let nearest = field.nearest(p, radius, time);
        let clearance = nearest.map_or(f64::INFINITY, |n| n.contact.distance);
        self.record(who, clearance, nearest.map(|n| Collider::Obstacle(n.obstacle)), step, time);
        clearance
    }

    /// Starts a new reporting window (a rollout): clears the statistics and events but keeps
    /// whether the robot is in contact, so an ongoing contact is not a new onset.
    pub fn begin_window(&mut self) {
        *self = Self { in_contact: self.in_contact, ..Self::default() };
    }

    /// Records one clearance sample of robot `who = (env, agent)` and, on a contact onset, an
    /// event against `other`.
    pub fn record(
        &mut self,
        who: (usize, usize),
        clearance: f64,
        other: Option<Collider>,
        step: usize,
        time: f64,
    ) {
        self.min_clearance = self.min_clearance.min(clearance);
        self.last_clearance = clearance;
        let touching = clearance <= 0.0;
        if touching {
            self.samples_in_contact += 1;
            if !self.in_contact {
                self.collisions += 1;
                if let Some(other) = other {
                    self.events.push(CollisionEvent { env: who.0, agent: who.1, step, time, other });
                }
            }
        }
        self.in_contact = touching;
    }
}

/// The clearance of robot `a`'s disc to the nearest other robot disc (all of `radius`, at
/// `positions`: the agents of one environment) and that robot's index; `None` alone.
///
/// $$c_a = \min_{b \ne a} \big(\lVert p_a - p_b\rVert - 2r\big)$$
pub fn nearest_robot(positions: &[Vector2<f64>], a: usize, radius: f64) -> Option<(f64, usize)> {
    let mut best: Option<(f64, usize)> = None;
    for (b, p) in positions.iter().enumerate() {
        if b != a {
            let c = (positions[a] - p).norm() - 2.0 * radius;
            if best.is_none_or(|(d, _)| c < d) {
                best = Some((c, b));
            }
        }
    }
    best
}

/// Smallest pairwise clearance between robot discs of `radius` at `positions` (agents of one
/// multi-agent environment), with the pair; `None` for fewer than two robots.
pub fn robot_robot_clearance(positions: &[Vector2<f64>], radius: f64) -> Option<(f64, usize, usize)> {
    let mut best: Option<(f64, usize, usize)> = None;
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            let c = (positions[i] - positions[j]).norm() - 2.0 * radius;
            if best.is_none_or(|(b, _, _)| c < b) {
                best = Some((c, i, j));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use nonholo::obstacles::{Obstacle, Shape};

    #[test]
    fn a_pass_through_an_obstacle_is_one_collision_with_its_duration() {
        let field =
            ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 1.0 }, [0.0, 0.0])]).unwrap();
        let mut log = ContactLog::default();
        // A robot of radius 0.2 crossing the obstacle along y = 0.5 from x = −3 to 3.
        for k in 0..=60 {
            let x = -3.0 + 0.1 * k as f64;
            log.observe(&field, (7, 0), &Vector2::new(x, 0.5), 0.2, k, k as f64 * 0.1);
        }
        assert_eq!(log.collisions, 1);
        // In contact while |x| ≤ √(1.2² − 0.5²) ≈ 1.0909: x = −1.0 … 1.0 → 21 samples.
        assert_eq!(log.samples_in_contact, 21);
        assert!((log.min_clearance - (0.5 - 1.2)).abs() < 1e-12);
        assert_eq!(
            log.events,
            vec![CollisionEvent { env: 7, agent: 0, step: 20, time: 2.0, other: Collider::Obstacle(0) }]
        );
    }

    #[test]
    fn robot_pairs() {
        let p = [Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0), Vector2::new(0.0, 0.25)];
        assert_eq!(robot_robot_clearance(&p, 0.1), Some((0.25 - 0.2, 0, 2)));
        assert_eq!(robot_robot_clearance(&p[..1], 0.1), None);
        assert_eq!(nearest_robot(&p, 1, 0.1).map(|(_, b)| b), Some(0));
        assert!((nearest_robot(&p, 2, 0.1).unwrap().0 - (0.25 - 0.2)).abs() < 1e-15);
        assert_eq!(nearest_robot(&p[..1], 0, 0.1), None);
    }
}
