//! [`FormationModel`] (the parameters, the fuzzy engines and the plan a batch shares) and
//! [`FormationState`] (one formation's robots, leader history and supervisor): the per-step
//! order of formation §3.

use alloc::vec;
use alloc::vec::Vec;

use super::avoid::{break_tie, obstacle_turn, vehicle_turn};
use super::crossing::{crossing, Crossing, CrossingParams};
use super::geometry::{approach_speed, blend_weights, filter_gain, norm, relative_bearing, yields_to_headed};
use super::history::PathHistory;
use super::params::{NpiWeights, PriorityParams, RobotGains, Role, SupervisorParams, Ttc, TtcKind, MAX_GAIN};
use super::plan::{ArcPlan, PlanPoint};
use super::supervisor::{supervise, Slot};
use super::ttc::{track, TrackInput, TrackState};
use crate::error::{check_finite, check_positive, Error, Result};
use crate::fuzzy::{FormationTable, TabulatedMamdani};
use crate::math::{wrap_angle, Real, Vector2};
use crate::obstacles::ObstacleField;
use crate::reference::Reference;

/// The most robots of one formation.
pub const MAX_ROBOTS: usize = 64;

/// A formation's parameters (formation §2, §5, §7–§13): one [`RobotGains`] per robot (leader
/// first), the followers' nominal curvilinear offsets, the robot geometry, the period, the
/// filter, the supervisor and the priority rule.
#[derive(Debug, Clone, PartialEq)]
pub struct FormationParams {
    /// Each robot's controller, leader first (`K ≥ 1`).
    pub robots: Vec<RobotGains>,
    /// Each follower's nominal `(p⁰, q⁰)` \[m\] (`K − 1` entries; `p⁰ ≥ 0`, `q⁰ > 0` = left).
    pub followers: Vec<[f64; 2]>,
    /// Wheel radius `r_w` \[m\] (0.025, §2 \[R\]).
    pub wheel_radius: f64,
    /// Half-width `b` \[m\], also the collision radius (0.06, §2 \[S*\]).
    pub half_width: f64,
    /// Control and simulation period `T_s` \[s\] (0.01).
    pub dt: f64,
    /// Output filter time constant \[s\] (0.2, §12; 0 = no filter).
    pub filter_tau: f64,
    /// The convoy supervisor (§5).
    pub supervisor: SupervisorParams,
    /// The priority rule (§11).
    pub priority: PriorityParams,
    /// Run the followers' VAC (default on; off only for the §18 item 9 sanity check).
    pub vac: bool,
    /// Break the OAC's dead-ahead tie (§8 \[N\]): bearings within this width of 0 \[rad\] are
    /// moved to the side the TTC turns to; 0 = off (the report). Default 0.1.
    pub tie_break: f64,
    /// The crossing-traffic rule for moving obstacles (\[N\], [`CrossingParams`]; the report
    /// preset turns it off).
    pub crossing: CrossingParams,
}

impl FormationParams {
    /// The spec's formation (§14: followers at `p = 0.8`, `q = ∓0.4`, follower 1 on the right)
    /// with the §13 gains of `kind` for every robot, the consistent nPI weights and the
    /// improved supervisor.
    pub fn spec(kind: TtcKind) -> Self {
        Self::spec_with(kind, NpiWeights::Consistent)
    }

    /// [`FormationParams::spec`] with the nPI weights `weights`.
    pub fn spec_with(kind: TtcKind, weights: NpiWeights) -> Self {
        let r_w = 0.025;
        let leader = RobotGains::spec(kind, Role::Leader, weights, r_w);
        let follower = RobotGains::spec(kind, Role::Follower, weights, r_w);
        Self {
            robots: vec![leader, follower, follower],
            followers: vec![[0.8, -0.4], [0.8, 0.4]],
            wheel_radius: r_w,
            half_width: 0.06,
            dt: 0.01,
            filter_tau: 0.2,
            supervisor: SupervisorParams::default(),
            priority: PriorityParams::default(),
            vac: true,
            tie_break: 0.1,
            crossing: CrossingParams::default(),
        }
    }

    /// The report's behaviour (§19 "report mode"): the report-mode supervisor, the report's
    /// nPI weights, no tie-break, no crossing rule.
    pub fn report(kind: TtcKind) -> Self {
        let mut p = Self::spec_with(kind, NpiWeights::Report);
        p.supervisor.mode = super::params::SupervisorMode::Report;
        p.tie_break = 0.0;
        p.crossing.enabled = false;
        p
    }

    /// The number of robots `K`.
    pub fn len(&self) -> usize {
        self.robots.len()
    }

    /// True without robots (never valid).
    pub fn is_empty(&self) -> bool {
        self.robots.is_empty()
    }

    /// Checks every parameter.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field.
    pub fn validate(&self) -> Result<()> {
        if self.robots.is_empty() || self.robots.len() > MAX_ROBOTS {
            return Err(Error::InvalidParameter { field: "robots", reason: "needs 1..=64 robots" });
        }
        if self.followers.len() + 1 != self.robots.len() {
            return Err(Error::InvalidParameter {
                field: "followers",
                reason: "needs one (p, q) per follower",
            });
        }
        for g in &self.robots {
            g.validate()?;
        }
        check_followers(&self.followers)?;
        check_positive("wheel_radius", self.wheel_radius)?;
        check_positive("half_width", self.half_width)?;
        check_positive("dt", self.dt)?;
        check_finite("filter_tau", self.filter_tau)?;
        check_finite("tie_break", self.tie_break)?;
        for (field, v) in [
            ("wheel_radius", self.wheel_radius),
            ("half_width", self.half_width),
            ("dt", self.dt),
            ("filter_tau", self.filter_tau),
        ] {
            if !(0.0..=1e3).contains(&v) {
                return Err(Error::InvalidParameter { field, reason: "must be in [0, 1000]" });
            }
        }
        if !(0.0..=1.0).contains(&self.tie_break) {
            return Err(Error::InvalidParameter { field: "tie_break", reason: "must be in [0, 1] rad" });
        }
        self.supervisor.validate()?;
        self.crossing.validate()?;
        self.priority.validate()
    }
}

/// What a batch of formations shares: the parameters, the plan the leader tracks and the three
/// fuzzy engines (§7.2, §8, §9 on the spec's grid centroid, its sums tabulated).
#[derive(Debug, Clone)]
pub struct FormationModel<R = ArcPlan> {
    params: FormationParams,
    plan: R,
    flc: TabulatedMamdani<f64>,
    oac: TabulatedMamdani<f64>,
    vac: TabulatedMamdani<f64>,
    /// Arc length the leader history keeps (the largest `p` any query can reach, plus slack).
    keep: f64,
    filter: f64,
    /// [`sensing_range`] of the parameters.
    range: f64,
}

/// One robot's memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    /// Pose `(x, y, θ)`.
    pub pose: [f64; 3],
    /// Filtered wheel speeds `[ω_R, ω_L]` [rad/s] (what drives the robot).
    pub wheels: [f64; 2],
    /// The tracking controller's memory.
    pub track: TrackState,
    /// The virtual robot's position at the previous step (its backward-difference velocity).
    prev_target: Option<[f64; 2]>,
}

/// One formation's state: robots, the leader's driven path, the followers' slots and the step.
#[derive(Debug, Clone, PartialEq)]
pub struct FormationState {
    /// The step index `k` (time `k·T_s`).
    pub step: u64,
    /// The robots, leader first.
    pub robots: Vec<RobotState>,
    /// The followers' formation slots (`p`, `q`, convoy flag).
    pub slots: Vec<Slot>,
    history: PathHistory,
    order: Vec<usize>,
    /// Each robot's new filtered wheels, applied once every robot has decided.
    scratch: Vec<[f64; 2]>,
    /// Each robot's speed at the step (from its filtered wheels).
    speeds: Vec<f64>,
    /// Each robot's heading `[cos θ, sin θ]` at the step.
    headings: Vec<[f64; 2]>,
}

/// What one robot did at one step. For a [`SphericalFormationModel`](super::SphericalFormationModel)
/// `command` is the torque `[τ_β, τ_φ]` [N·m], `wheels` the rolling rates `[β̇, φ̇]` [rad/s]
/// after the step, `weights` `(1, |F_O|/η_O, |F_V|/η_V)` (the obstacle and vehicle repulsions,
/// relative to their largest value), `stopped` the priority rule's hold and `crossing` false.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotStep {
    /// Its virtual robot's pose `(x*, y*, θ*)` at the step.
    pub target: [f64; 3],
    /// The wheel command after the priority rule and saturation `[ω_R, ω_L]` [rad/s].
    pub command: [f64; 2],
    /// The filtered wheel speeds that drove the robot over the step `[ω_R, ω_L]` [rad/s].
    pub wheels: [f64; 2],
    /// The combined controller's weights `(K_1, K_2, K_3)`.
    pub weights: [f64; 3],
    /// Clearance to the nearest obstacle `d_TO` \[m\] (`∞`: none sensed).
    pub d_to: f64,
    /// Clearance to the nearest robot `d_TV` \[m\] (`∞`: alone).
    pub d_tv: f64,
    /// The priority rule stopped it.
    pub stopped: bool,
    /// A wheel command reached the limit.
    pub saturated: bool,
    /// The crossing rule acted (a yield also sets `stopped`).
    pub crossing: bool,
}

/// The sensing range \[m\]: nothing farther changes any output (the fuzzy distance universes end
/// at 1 m, the weights saturate at `d_kO`, `d_kV`, the nPI gain at `d_c2`).
fn sensing_range(params: &FormationParams) -> f64 {
    params.robots.iter().fold(1.0f64, |r, g| {
        let kp = match g.ttc {
            Ttc::Npi { variable_kp: Some([_, d2]), .. } => d2,
            _ => 0.0,
        };
        r.max(g.blend.d_ko).max(g.blend.d_kv).max(kp)
    })
}

impl FormationModel<ArcPlan> {
    /// The spec's §14 course as the plan.
    ///
    /// # Errors
    /// As [`FormationModel::new`].
    pub fn corridor(params: FormationParams) -> Result<Self> {
        Self::new(params, ArcPlan::corridor_course())
    }
}

impl<R: Reference<f64>> FormationModel<R> {
    /// A model from validated `params` and the leader's plan.
    ///
    /// # Errors
    /// [`FormationParams::validate`]'s.
    pub fn new(params: FormationParams, plan: R) -> Result<Self> {
        params.validate()?;
        let n_followers = params.followers.len() as f64;
        let p_max = params.followers.iter().fold(0.0f64, |m, o| m.max(o[0]));
        let keep = p_max + n_followers * params.supervisor.spacing + 1.0;
        let filter = filter_gain(params.dt, params.filter_tau);
        Ok(Self {
            plan,
            flc: TabulatedMamdani::new(FormationTable::Tracking.engine()),
            oac: TabulatedMamdani::new(FormationTable::ObstacleAvoiding.engine()),
            vac: TabulatedMamdani::new(FormationTable::VehicleAvoiding.engine()),
            keep,
            filter,
            range: sensing_range(&params),
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &FormationParams {
        &self.params
    }

    /// The leader's plan.
    pub fn plan(&self) -> &R {
        &self.plan
    }

    /// The time of step `k` \[s\].
    pub fn time(&self, k: u64) -> f64 {
        k as f64 * self.params.dt
    }

    /// A formation at the start poses `starts` (leader first), wheels at rest, slots nominal,
    /// with room for `steps` steps of leader history.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for the wrong number of poses, [`Error::NonFinite`] for a
    /// non-finite one.
    pub fn start(&self, starts: &[[f64; 3]], steps: usize) -> Result<FormationState> {
        check_starts(starts, self.params.len())?;
        let robots = starts
            .iter()
            .map(|&[x, y, th]| RobotState {
                pose: [x, y, wrap_angle(th)],
                wheels: [0.0; 2],
                track: TrackState::default(),
                prev_target: None,
            })
            .collect();
        let capacity = steps.min(1 << 16) + 1;
        Ok(FormationState {
            step: 0,
            robots,
            slots: self.params.followers.iter().map(|&[p, q]| Slot::new(p, q)).collect(),
            history: PathHistory::new(robots_pose(starts[0]), self.keep, capacity),
            order: Vec::with_capacity(self.params.followers.len()),
            scratch: vec![[0.0; 2]; starts.len()],
            speeds: vec![0.0; starts.len()],
            headings: vec![[1.0, 0.0]; starts.len()],
        })
    }

    /// Advances one formation by one step (formation §3) among `obstacles` (queried at the
    /// step's time) and writes each robot's [`RobotStep`] into `out` (`K` entries).
    ///
    /// Order: the supervisor updates `p`, `q`; every robot's virtual robot; every robot senses
    /// the same snapshot (nearest obstacle; followers: nearest robot and approach speed); TTC,
    /// OAC, VAC, combined controller; priority stop; saturation; filter; then every robot
    /// moves (Euler on the filtered wheels) and the leader's new pose joins its history.
    ///
    /// # Panics
    /// When `out` or `state` do not hold this model's `K` robots.
    pub fn step(&self, state: &mut FormationState, obstacles: Option<&ObstacleField>, out: &mut [RobotStep]) {
        let plan = PlanPoint::of(&self.plan, self.time(state.step));
        self.step_planned(state, obstacles, &plan, out);
    }

    /// [`FormationModel::step`] with the plan at the state's step given (`plan`, as
    /// [`PlanPoint::of`] this model's plan at that time): a batch computes it once per step.
    ///
    /// # Panics
    /// As [`FormationModel::step`].
    pub fn step_planned(
        &self,
        state: &mut FormationState,
        obstacles: Option<&ObstacleField>,
        plan: &PlanPoint,
        out: &mut [RobotStep],
    ) {
        let prm = &self.params;
        let (t, dt, b) = (self.time(state.step), prm.dt, prm.half_width);
        let field = obstacles.filter(|f| !f.is_empty());
        supervise(&prm.supervisor, &mut state.slots, &state.history, field, b, t, dt, &mut state.order);
        // Each robot's speed and heading `[cos θ, sin θ]`, computed once: the sensing, the
        // tracking law, the priority rule and the kinematics all use them.
        for (i, r) in state.robots.iter().enumerate() {
            state.speeds[i] = self.body_speed(r.wheels).0;
            let (s, c) = r.pose[2].sincos();
            state.headings[i] = [c, s];
        }
        let (speeds, headings) = (&state.speeds, &state.headings);
        let range = self.range;
        for i in 0..state.robots.len() {
            let leader = i == 0;
            let (target, target_vel) = if leader {
                let s = &plan.sample;
                ([s.pos[0], s.pos[1], plan.heading], [s.vel[0], s.vel[1]])
            } else {
                let slot = state.slots[i - 1];
                let target = state.history.virtual_pose(slot.p, slot.q, 0.0);
                let vel = match state.robots[i].prev_target {
                    Some(prev) => [(target[0] - prev[0]) / dt, (target[1] - prev[1]) / dt],
                    None => [0.0; 2],
                };
                (target, vel)
            };
            let robot = state.robots[i];
            let pose = robot.pose;
            let (d_to, theta_to) = self.nearest_obstacle(field, pose, headings[i], t, range);
            let nearest = if leader { None } else { nearest_robot(&state.robots, i) };
            let d_tv = nearest.map_or(f64::INFINITY, |(d, _)| d - 2.0 * b);
            let gains = &prm.robots[i];
            let input = TrackInput {
                pose,
                heading: headings[i],
                target,
                target_vel,
                speed: speeds[i],
                d_min: d_to.min(d_tv).max(0.0),
                dt,
            };
            let mut track_state = robot.track;
            let [w_rt, w_lt] = track(&gains.ttc, &self.flc, &input, &mut track_state);
            let theta_to =
                if prm.tie_break > 0.0 { break_tie(theta_to, w_rt - w_lt, prm.tie_break) } else { theta_to };
            let weights =
                blend_weights(&gains.blend, d_to, if prm.vac { d_tv } else { f64::INFINITY }, leader);
            // An avoidance output with weight 0 changes nothing (`0·w` adds ±0): not evaluated.
            let w_oac = if weights[1] > 0.0 {
                gains.blend.k_oac * obstacle_turn(&self.oac, d_to, theta_to, gains.blend.d_ko)
            } else {
                0.0
            };
            let w_vac = match nearest {
                Some((_, j)) if prm.vac && weights[2] > 0.0 => {
                    let (theta_tv, v_ap) = vehicle_inputs(&state.robots, speeds, headings, i, j);
                    gains.blend.k_vac * vehicle_turn(&self.vac, d_tv, v_ap, theta_tv)
                }
                _ => 0.0,
            };
            let turn = weights[1] * w_oac + weights[2] * w_vac;
            let mut command = [weights[0] * w_rt + turn, weights[0] * w_lt - turn];
            let mut stopped = !leader && prm.priority.enabled && self.must_yield(state, headings, i);
            if stopped {
                command = [0.0; 2];
            }
            let limit = gains.wheel_max;
            let traffic = self.crossing_traffic(field, pose, t);
            match traffic {
                Crossing::Clear => {}
                Crossing::Yield => {
                    command = [0.0; 2];
                    stopped = true;
                }
                Crossing::Escape(dir) => command = [dir * prm.crossing.escape * limit; 2],
            }
            let saturated = command.iter().any(|w| w.is_nan() || w.abs() >= limit);
            // A non-finite command (never expected: every input is bounded) stops the robot.
            let command = command.map(|w| if w.is_finite() { w.clamp(-limit, limit) } else { 0.0 });
            let wheels = [0, 1].map(|j| robot.wheels[j] + self.filter * (command[j] - robot.wheels[j]));
            // Field by field: a whole-struct copy re-read the two flags just stored as bytes
            // in one 8-byte load (a store-forwarding stall, 7 % of this function).
            let memory = &mut state.robots[i];
            memory.track.integral = track_state.integral;
            memory.track.saturated = saturated;
            memory.track.stopped = stopped;
            memory.prev_target = Some([target[0], target[1]]);
            state.scratch[i] = wheels;
            let crossing = traffic != Crossing::Clear;
            out[i] = RobotStep { target, command, wheels, weights, d_to, d_tv, stopped, saturated, crossing };
        }
        for ((robot, &wheels), &[c, s]) in state.robots.iter_mut().zip(&state.scratch).zip(&state.headings) {
            robot.wheels = wheels;
            let (v, w) = self.body_speed(wheels);
            let [x, y, th] = robot.pose;
            robot.pose = [x + dt * v * c, y + dt * v * s, wrap_angle(th + dt * w)];
        }
        state.history.push(state.robots[0].pose);
        state.step += 1;
    }

    /// `(v, ω)` of filtered wheel speeds `[ω_R, ω_L]` (§2).
    #[inline]
    pub fn body_speed(&self, wheels: [f64; 2]) -> (f64, f64) {
        let r = self.params.wheel_radius;
        (r * (wheels[0] + wheels[1]) * 0.5, r * (wheels[0] - wheels[1]) / (2.0 * self.params.half_width))
    }

    /// The nearest obstacle's clearance `d_TO` and bearing `θ_TO` (§6 Eq. 12; the clearance is
    /// the signed distance of the robot's disc, `‖p − p_O‖ − r_O − b` for a disc, and the
    /// bearing points to the nearest boundary point, relative to the heading `[cos θ, sin θ]`).
    /// `(∞, 0)` when nothing is within `range`.
    fn nearest_obstacle(
        &self,
        field: Option<&ObstacleField>,
        pose: [f64; 3],
        heading: [f64; 2],
        t: f64,
        range: f64,
    ) -> (f64, f64) {
        let Some(field) = field else { return (f64::INFINITY, 0.0) };
        let p = Vector2::new(pose[0], pose[1]);
        let mut best = (f64::INFINITY, 0.0);
        field.for_each_within(&p, self.params.half_width, t, range, |_, c| {
            if c.distance < best.0 {
                best = (c.distance, relative_bearing(heading, [-c.normal[0], -c.normal[1]]));
            }
        });
        best
    }

    /// The crossing rule over every moving obstacle (an escape wins over a yield).
    fn crossing_traffic(&self, field: Option<&ObstacleField>, pose: [f64; 3], t: f64) -> Crossing {
        let rule = &self.params.crossing;
        let Some(field) = field.filter(|f| rule.enabled && f.has_moving()) else { return Crossing::Clear };
        let b = self.params.half_width;
        let p = Vector2::new(pose[0], pose[1]);
        let mut verdict = Crossing::Clear;
        for &i in field.moving_indices() {
            let at = field.pose_at(i, t);
            let centre = [at.position[0], at.position[1]];
            let c = field.contact(i, &p, b, t);
            // The obstacle's bounding disc seen from the robot (its radius for a disc).
            let radius = (norm([pose[0] - centre[0], pose[1] - centre[1]]) - c.distance - b).max(0.0);
            let v = field.velocity_at(i, t);
            match crossing(rule, pose, b, centre, [v[0], v[1]], radius) {
                Crossing::Clear => {}
                Crossing::Yield => {
                    if verdict == Crossing::Clear {
                        verdict = Crossing::Yield;
                    }
                }
                escape @ Crossing::Escape(_) => verdict = escape,
            }
        }
        verdict
    }

    /// True when follower `i` yields to some other robot (§11; the leader never does;
    /// `headings`: every robot's `[cos θ, sin θ]`).
    fn must_yield(&self, state: &FormationState, headings: &[[f64; 2]], i: usize) -> bool {
        let b = self.params.half_width;
        let stopped = state.robots[i].track.stopped;
        let me = (state.robots[i].pose, headings[i]);
        state.robots.iter().enumerate().any(|(j, r)| {
            j != i
                && yields_to_headed(
                    &self.params.priority,
                    b,
                    (i, me.0, me.1),
                    (j, r.pose, headings[j]),
                    stopped,
                )
        })
    }
}

/// Checks the followers' nominal offsets: finite, `0 ≤ p ≤ 10⁶`, `|q| ≤ 10⁶`.
pub(crate) fn check_followers(followers: &[[f64; 2]]) -> Result<()> {
    for &[p, q] in followers {
        check_finite("followers", p)?;
        check_finite("followers", q)?;
        if !(0.0..=MAX_GAIN).contains(&p) || q.abs() > MAX_GAIN {
            return Err(Error::InvalidParameter {
                field: "followers",
                reason: "needs 0 <= p <= 1e6, |q| <= 1e6",
            });
        }
    }
    Ok(())
}

/// Checks `k` start poses, finite, coordinates at most 10⁹.
pub(crate) fn check_starts(starts: &[[f64; 3]], k: usize) -> Result<()> {
    if starts.len() != k {
        return Err(Error::InvalidParameter { field: "starts", reason: "needs one pose per robot" });
    }
    for pose in starts {
        for &v in pose {
            check_finite("starts", v)?;
            if v.abs() > 1e9 {
                return Err(Error::InvalidParameter { field: "starts", reason: "coordinates at most 1e9" });
            }
        }
    }
    Ok(())
}

/// The leader's start pose with its heading wrapped.
fn robots_pose([x, y, th]: [f64; 3]) -> [f64; 3] {
    [x, y, wrap_angle(th)]
}

/// Follower `i`'s nearest other robot (§6 Eq. 13): its centre distance `‖p − p_V‖` and index
/// (`None` alone); the clearance is `d_TV = ‖p − p_V‖ − 2b`.
fn nearest_robot(robots: &[RobotState], i: usize) -> Option<(f64, usize)> {
    let me = robots[i].pose;
    let mut best: Option<(f64, usize)> = None;
    for (j, r) in robots.iter().enumerate() {
        if j == i {
            continue;
        }
        let d = norm([r.pose[0] - me[0], r.pose[1] - me[1]]);
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, j));
        }
    }
    best
}

/// The VAC's other inputs for robot `i` and its nearest robot `j` (§6 Eq. 13): the bearing
/// `θ_TV` and the approach speed `v_ap` (from both robots' filtered-wheel velocities along
/// their headings `[cos θ, sin θ]`). Computed only when the VAC runs.
fn vehicle_inputs(
    robots: &[RobotState],
    speeds: &[f64],
    headings: &[[f64; 2]],
    i: usize,
    j: usize,
) -> (f64, f64) {
    let (me, other) = (robots[i].pose, robots[j].pose);
    let vel = |k: usize| [speeds[k] * headings[k][0], speeds[k] * headings[k][1]];
    let v_ap = approach_speed([me[0], me[1]], vel(i), [other[0], other[1]], vel(j));
    (relative_bearing(headings[i], [other[0] - me[0], other[1] - me[1]]), v_ap)
}
