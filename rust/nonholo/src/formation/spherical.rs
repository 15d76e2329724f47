//! A leader–follower formation of pendulum-driven spherical robots (beyond both sources, \[N\];
//! `docs/formation.md`, "Spherical formations"): Model O robots under the Taylor predictive law
//! and its torque cascade (spec `spherical.md` §3.1, §4, obstacles §5), the virtual followers
//! and the convoy supervisor of the formation method (formation §4, §5) and its priority rule
//! (§11), with the other robots as repulsive discs.

use alloc::sync::Arc;
use alloc::vec;
use alloc::vec::Vec;

use super::dynamics::FormationDynamics;
use super::geometry::{atan2, norm, yields_to};
use super::history::PathHistory;
use super::model::{check_followers, check_starts, RobotStep, MAX_ROBOTS};
use super::params::{PriorityParams, SupervisorParams};
use super::plan::{ArcPlan, PlanPoint};
use super::supervisor::{supervise, Slot};
use crate::control::{Avoidance, TaylorPredictive, TaylorSettings, TorqueCascade, TorqueSettings};
use crate::error::{check_positive, Error, Result};
use crate::math::{clamp, SVector, Vector2};
use crate::models::{Dynamics, SphericalDynamic, SphericalModel, SphericalRobot};
use crate::obstacles::ObstacleField;
use crate::potential::TanhRepulsion;
use crate::reference::{RefSample, Reference};

/// Centre speed [m/s] below which a robot keeps its previous direction of travel.
const HEADING_SPEED: f64 = 1e-3;

/// A spherical-robot formation's parameters. Every default is documented \[N\] (no source
/// has this formation).
#[derive(Debug, Clone, PartialEq)]
pub struct SphericalFormationParams {
    /// Every robot's model (Model O only: [`SphericalModel::Level`]); its radius is the
    /// collision radius. Default: spec `spherical.md` §9 (`R` = 0.15 m).
    pub robot: SphericalRobot<f64>,
    /// The Taylor law (horizon 0.5 s, no input weight: spec `spherical.md` §3.1 defaults).
    pub law: TaylorSettings<f64>,
    /// The torque layer (`K = diag(10, 10)`, no torque limit: spec `spherical.md` §4).
    pub torque: TorqueSettings<f64>,
    /// Each follower's nominal `(p⁰, q⁰)` \[m\]. Default `[[0.8, −0.6], [0.8, 0.6]]` (the spec's
    /// formation, widened by 0.2 m for the spheres' 0.3 m diameter).
    pub followers: Vec<[f64; 2]>,
    /// Control and simulation period \[s\] (0.01; the torque is held over the period and the
    /// plant integrated by RK4).
    pub dt: f64,
    /// The convoy supervisor (formation §5, probed with the robot radius).
    pub supervisor: SupervisorParams,
    /// The priority rule (formation §11, on the directions of travel).
    pub priority: PriorityParams,
    /// The obstacles' repulsion (spec `spherical.md` §5). Default `η = 0.8 m`, `σ = 8 1/m`
    /// (`|F| = 0.4 m` at contact, more than `max_error`, so the net demand there points away;
    /// 0.03 m at 0.2 m): the paper's `η = 4`, `σ = 2` are sized for its 10 m diamond and would
    /// push the robots a metre off a course whose corridor is 0.65 m wide.
    pub obstacle_repulsion: TanhRepulsion<f64>,
    /// The other robots' repulsion on a follower (its vehicle avoidance): each robot a disc of
    /// size `2R`. Default `η = 0.6 m`, `σ = 8 1/m` (`|F| = 0.3 m` at contact, more than
    /// `max_error`).
    pub vehicle_repulsion: TanhRepulsion<f64>,
    /// Run the followers' vehicle avoidance (default on; off only for sanity checks).
    pub vac: bool,
    /// The reference governor \[m\]: each robot's local reference is moved to at most this far
    /// from its centre (before the repulsions are added), so the Taylor law's demand
    /// `ė = −e/h` stays below `max_error/h + |ṙ|` (default 0.25 m: 0.5 m/s above the
    /// reference speed). Without it a follower 1.4 m from its slot at start-up is sent at
    /// 2.8 m/s, faster than any avoidance can act.
    pub max_error: f64,
}

impl Default for SphericalFormationParams {
    fn default() -> Self {
        Self {
            robot: SphericalRobot::default(),
            law: TaylorSettings::default(),
            torque: TorqueSettings::default(),
            followers: vec![[0.8, -0.6], [0.8, 0.6]],
            dt: 0.01,
            supervisor: SupervisorParams::default(),
            priority: PriorityParams::default(),
            obstacle_repulsion: TanhRepulsion { eta: 0.8, sigma: 8.0 },
            vehicle_repulsion: TanhRepulsion { eta: 0.6, sigma: 8.0 },
            vac: true,
            max_error: 0.25,
        }
    }
}

impl SphericalFormationParams {
    /// The number of robots `K`.
    pub fn len(&self) -> usize {
        self.followers.len() + 1
    }

    /// Never true (a formation has its leader).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The robots' radius `R` \[m\].
    pub fn radius(&self) -> f64 {
        self.robot.params().radius
    }

    /// Checks every parameter.
    ///
    /// # Errors
    /// [`Error::Unsupported`] for Model L; [`Error::InvalidParameter`] / [`Error::NonFinite`]
    /// naming the field.
    pub fn validate(&self) -> Result<()> {
        if self.robot.model() != SphericalModel::Level {
            return Err(Error::Unsupported { what: "spherical formations of Model L robots (use Model O)" });
        }
        self.robot.params().validate()?;
        if self.len() > MAX_ROBOTS {
            return Err(Error::InvalidParameter { field: "followers", reason: "at most 63 followers" });
        }
        check_followers(&self.followers)?;
        check_positive("dt", self.dt)?;
        if self.dt > 1.0 {
            return Err(Error::InvalidParameter { field: "dt", reason: "must be in (0, 1] s" });
        }
        self.law.validate()?;
        self.torque.validate()?;
        self.obstacle_repulsion.validate()?;
        self.vehicle_repulsion.validate()?;
        check_positive("max_error", self.max_error)?;
        if self.max_error > 1e3 {
            return Err(Error::InvalidParameter { field: "max_error", reason: "must be in (0, 1000] m" });
        }
        self.supervisor.validate()?;
        self.priority.validate()
    }
}

/// A robot's local reference: from `pos` at `t0` at constant acceleration (its target after
/// the governor, shifted by the vehicle repulsion, extrapolated over the cascade's
/// finite-difference window).
#[derive(Debug, Clone, Copy)]
struct Ramp {
    t0: f64,
    pos: Vector2<f64>,
    vel: Vector2<f64>,
    acc: Vector2<f64>,
}

impl Reference<f64> for Ramp {
    #[inline]
    fn sample(&self, t: f64) -> RefSample<f64> {
        let dt = t - self.t0;
        RefSample {
            pos: self.pos + self.vel * dt + self.acc * (0.5 * dt * dt),
            vel: self.vel + self.acc * dt,
            acc: self.acc,
        }
    }
}

/// `target` moved to at most `max` from `p` (the reference governor).
#[inline]
fn govern(p: Vector2<f64>, target: Vector2<f64>, max: f64) -> Vector2<f64> {
    let e = target - p;
    let n = e.norm();
    if n > max {
        p + e * (max / n)
    } else {
        target
    }
}

/// One spherical robot's memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphericalRobotState {
    /// `z = [x, y, ψ, β, φ, β̇, φ̇]` (spec `spherical.md` §2).
    pub z: [f64; 7],
    /// The direction of travel θ \[rad\] (of the centre's velocity; kept while at rest).
    pub heading: f64,
    /// Where a yielding follower holds (`None` while it moves).
    pub hold: Option<[f64; 2]>,
    /// Its virtual robot's position at the previous step (the backward-difference velocity).
    prev_target: Option<[f64; 2]>,
}

impl SphericalRobotState {
    /// The pose `(x, y, θ)`, θ the direction of travel.
    #[inline]
    pub fn pose(&self) -> [f64; 3] {
        [self.z[0], self.z[1], self.heading]
    }
}

/// One spherical formation's state.
#[derive(Debug, Clone, PartialEq)]
pub struct SphericalFormationState {
    /// The step index `k`.
    pub step: u64,
    /// The robots, leader first.
    pub robots: Vec<SphericalRobotState>,
    /// The followers' slots.
    pub slots: Vec<Slot>,
    history: PathHistory,
    order: Vec<usize>,
    /// Each robot's torque, applied once every robot has decided.
    scratch: Vec<[f64; 2]>,
}

/// What a batch of spherical formations shares: the parameters, the leader's plan, the
/// obstacles and the one torque cascade every robot runs (only its reference differs).
#[derive(Debug, Clone)]
pub struct SphericalFormationModel<R = ArcPlan> {
    params: SphericalFormationParams,
    plan: R,
    field: Arc<ObstacleField>,
    cascade: TorqueCascade<TaylorPredictive<f64>>,
    plant: SphericalDynamic<f64>,
    keep: f64,
}

impl<R: Reference<f64>> SphericalFormationModel<R> {
    /// A model from validated `params`, the leader's plan and the obstacles.
    ///
    /// # Errors
    /// [`SphericalFormationParams::validate`]'s.
    pub fn new(params: SphericalFormationParams, plan: R, field: Arc<ObstacleField>) -> Result<Self> {
        params.validate()?;
        let mut law = TaylorPredictive::new(params.robot, params.law)?;
        if !field.is_empty() {
            let avoid =
                Avoidance::new(field.clone(), params.radius())?.with_repulsion(params.obstacle_repulsion)?;
            law = law.with_avoidance(avoid);
        }
        let cascade = TorqueCascade::new(law, params.torque)?;
        let plant = SphericalDynamic::new(params.robot);
        let p_max = params.followers.iter().fold(0.0f64, |m, o| m.max(o[0]));
        let keep = p_max + params.followers.len() as f64 * params.supervisor.spacing + 1.0;
        Ok(Self { params, plan, field, cascade, plant, keep })
    }

    /// The parameters.
    pub fn params(&self) -> &SphericalFormationParams {
        &self.params
    }

    /// The leader's plan.
    pub fn plan(&self) -> &R {
        &self.plan
    }

    /// The obstacles.
    pub fn field(&self) -> &ObstacleField {
        &self.field
    }

    /// The torque cascade every robot runs.
    pub fn cascade(&self) -> &TorqueCascade<TaylorPredictive<f64>> {
        &self.cascade
    }

    /// The vehicle repulsion on follower `i` from every other robot (discs of size `2R`).
    fn vehicle_force(&self, state: &SphericalFormationState, i: usize) -> Vector2<f64> {
        let rep = &self.params.vehicle_repulsion;
        let size = 2.0 * self.params.radius();
        let me = &state.robots[i].z;
        let p = Vector2::new(me[0], me[1]);
        state
            .robots
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .fold(Vector2::zeros(), |f, (_, r)| f + rep.circle_force(&p, &Vector2::new(r.z[0], r.z[1]), size))
    }

    /// True when follower `i` yields to another robot (formation §11 on the directions of
    /// travel; the hysteresis counts while it holds).
    fn must_yield(&self, state: &SphericalFormationState, i: usize) -> bool {
        let rule = &self.params.priority;
        let me = &state.robots[i];
        rule.enabled
            && state.robots.iter().enumerate().any(|(j, r)| {
                j != i && yields_to(rule, self.params.radius(), i, me.pose(), j, r.pose(), me.hold.is_some())
            })
    }
}

impl<R: Reference<f64>> FormationDynamics for SphericalFormationModel<R> {
    type State = SphericalFormationState;

    fn robots(&self) -> usize {
        self.params.len()
    }

    fn dt(&self) -> f64 {
        self.params.dt
    }

    fn radius(&self) -> f64 {
        self.params.radius()
    }

    /// Robots at rest at the start positions (`ψ = ψ₀`, `β = φ = 0`), travelling along the
    /// start headings.
    fn start(&self, starts: &[[f64; 3]], steps: usize) -> Result<SphericalFormationState> {
        check_starts(starts, self.params.len())?;
        let robots: Vec<SphericalRobotState> = starts
            .iter()
            .map(|&[x, y, th]| {
                let q = self.params.robot.initial_configuration(Vector2::new(x, y), th);
                SphericalRobotState {
                    z: [q[0], q[1], q[2], q[3], q[4], 0.0, 0.0],
                    heading: crate::math::wrap_angle(th),
                    hold: None,
                    prev_target: None,
                }
            })
            .collect();
        let capacity = steps.min(1 << 16) + 1;
        Ok(SphericalFormationState {
            step: 0,
            history: PathHistory::new(robots[0].pose(), self.keep, capacity),
            robots,
            slots: self.params.followers.iter().map(|&[p, q]| Slot::new(p, q)).collect(),
            order: Vec::with_capacity(self.params.followers.len()),
            scratch: vec![[0.0; 2]; starts.len()],
        })
    }

    fn step_index(&self, state: &SphericalFormationState) -> u64 {
        state.step
    }

    fn plan_point(&self, k: u64) -> PlanPoint {
        PlanPoint::of(&self.plan, self.time(k))
    }

    /// One period: the supervisor updates `p`, `q`; the leader's cascade tracks the plan; each
    /// follower's tracks its virtual follower (backward-difference velocity), shifted by the
    /// other robots' repulsion, or holds where it stopped while the priority rule makes it
    /// yield; every robot senses the same snapshot; the torques (clamped to `tau_max`) are
    /// held over the period and the plants advance by RK4; the leader's new position and
    /// direction of travel join its history.
    fn step_planned(&self, state: &mut SphericalFormationState, plan: &PlanPoint, out: &mut [RobotStep]) {
        let prm = &self.params;
        let (t, dt, radius) = (self.time(state.step), prm.dt, prm.radius());
        let field = Some(&*self.field).filter(|f| !f.is_empty());
        supervise(&prm.supervisor, &mut state.slots, &state.history, field, radius, t, dt, &mut state.order);
        let lim = prm.torque.tau_max;
        for (i, report) in out.iter_mut().enumerate().take(state.robots.len()) {
            let robot = state.robots[i];
            let leader = i == 0;
            let p = Vector2::new(robot.z[0], robot.z[1]);
            let (target, reference, stopped, shift) = if leader {
                let s = &plan.sample;
                let ramp = Ramp { t0: t, pos: govern(p, s.pos, prm.max_error), vel: s.vel, acc: s.acc };
                ([s.pos[0], s.pos[1], plan.heading], ramp, false, Vector2::zeros())
            } else {
                let slot = state.slots[i - 1];
                let target = state.history.virtual_pose(slot.p, slot.q, 0.0);
                let vel = match robot.prev_target {
                    Some(prev) => Vector2::new((target[0] - prev[0]) / dt, (target[1] - prev[1]) / dt),
                    None => Vector2::zeros(),
                };
                state.robots[i].prev_target = Some([target[0], target[1]]);
                let zero = Vector2::zeros();
                if self.must_yield(state, i) {
                    let hold = robot.hold.unwrap_or([p[0], p[1]]);
                    state.robots[i].hold = Some(hold);
                    (
                        target,
                        Ramp { t0: t, pos: Vector2::new(hold[0], hold[1]), vel: zero, acc: zero },
                        true,
                        zero,
                    )
                } else {
                    state.robots[i].hold = None;
                    let f = if prm.vac { self.vehicle_force(state, i) } else { zero };
                    let goal = govern(p, Vector2::new(target[0], target[1]), prm.max_error);
                    (target, Ramp { t0: t, pos: goal + f, vel, acc: zero }, false, f)
                }
            };
            let z = SVector::<f64, 7>::from(robot.z);
            let record = self.cascade.torque(t, &z, &reference);
            // Model O at a finite state never fails; a failure stops the robot's motors.
            let (torque, force, failed) = match record {
                Ok(rec) if rec.torque.iter().all(|v| v.is_finite()) => (rec.torque, rec.force, false),
                _ => (Vector2::zeros(), Vector2::zeros(), true),
            };
            let (a, ca) = clamp(torque[0], -lim, lim);
            let (b, cb) = clamp(torque[1], -lim, lim);
            state.scratch[i] = [a, b];
            let d_to = field.map_or(f64::INFINITY, |f| f.signed_distance(&p, radius, t));
            let d_tv = state
                .robots
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, o)| norm([o.z[0] - p[0], o.z[1] - p[1]]) - 2.0 * radius)
                .fold(f64::INFINITY, f64::min);
            let weights =
                [1.0, force.norm() / prm.obstacle_repulsion.eta, shift.norm() / prm.vehicle_repulsion.eta];
            *report = RobotStep {
                target,
                command: [a, b],
                // The rolling rates after the period, set once the plants have advanced.
                wheels: [0.0; 2],
                weights: weights.map(|w| if w.is_finite() { w } else { 0.0 }),
                d_to,
                d_tv,
                stopped: stopped || failed,
                saturated: ca || cb,
                crossing: false,
            };
        }
        for (i, robot) in state.robots.iter_mut().enumerate() {
            let z = SVector::<f64, 7>::from(robot.z);
            let u = Vector2::new(state.scratch[i][0], state.scratch[i][1]);
            let next = self.plant.rk4_step(t, &z, &u, dt);
            if next.iter().all(|v| v.is_finite()) {
                robot.z.copy_from_slice(next.as_slice());
            }
            let q = SVector::<f64, 5>::from_column_slice(&robot.z[..5]);
            let vel = self.params.robot.position_map(&q) * Vector2::new(robot.z[5], robot.z[6]);
            if norm([vel[0], vel[1]]) > HEADING_SPEED {
                robot.heading = atan2(vel[1], vel[0]);
            }
            out[i].wheels = [robot.z[5], robot.z[6]];
        }
        state.history.push(state.robots[0].pose());
        state.step += 1;
    }

    #[inline]
    fn pose(&self, state: &SphericalFormationState, i: usize) -> [f64; 3] {
        state.robots[i].pose()
    }

    #[inline]
    fn actuators(&self, state: &SphericalFormationState, i: usize) -> [f64; 2] {
        [state.robots[i].z[5], state.robots[i].z[6]]
    }

    fn slots<'s>(&self, state: &'s SphericalFormationState) -> &'s [Slot] {
        &state.slots
    }
}
