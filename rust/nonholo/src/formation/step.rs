//! The formation step (formation §3) of `W` formations at once, one per lane.
//!
//! Why lanes: the formations of a batch run the same laws on independent data, so the
//! arithmetic of every robot's heading, tracking law and kinematics is laid out `W` formations
//! side by side ([`F64Lanes`]), where the compiler packs it into SIMD and overlaps the
//! polynomial chains. What is formation by formation stays so, lane by lane: the supervisor,
//! the leader's history, the sensing, the fuzzy engines, the priority and crossing rules. Every
//! lane operation is the scalar operation on that lane, and `W = 1` *is*
//! [`FormationModel::step_planned`], so a batch equals its single runs bit for bit.

use super::avoid::{break_tie, obstacle_turn, vehicle_turn};
use super::crossing::{crossing, Crossing};
use super::geometry::{
    approach_speed_lanes, blend_weights, norm, norm_lanes, relative_bearing, relative_bearing_lanes,
    yields_to_lanes,
};
use super::model::{FormationModel, FormationState, RobotStep};
use super::plan::PlanPoint;
use super::supervisor::supervise;
use super::ttc::{track_lanes, TrackLanes};
use crate::math::{wrap_angle_lanes, F64Lanes, Lane, LaneMask, Vector2};
use crate::obstacles::ObstacleField;
use crate::reference::Reference;

/// Lane `l` of `f` over the formations: `[f(states[0]), …, f(states[W − 1])]`.
#[inline(always)]
fn lanes<const W: usize>(states: &[FormationState], f: impl Fn(&FormationState) -> f64) -> F64Lanes<W> {
    F64Lanes::from_fn(|l| f(&states[l]))
}

/// Lanes of the rows `rows[l][j]`, column by column.
#[inline(always)]
fn columns<const W: usize, const N: usize>(rows: &[[f64; N]; W]) -> [F64Lanes<W>; N] {
    let mut out = [F64Lanes([0.0; W]); N];
    for (j, column) in out.iter_mut().enumerate() {
        *column = F64Lanes::from_fn(|l| rows[l][j]);
    }
    out
}

impl<R: Reference<f64>> FormationModel<R> {
    /// Advances `W` formations (`states`, all at the same step) by one step (formation §3)
    /// among `obstacles` (queried at the step's time) and writes robot `i` of formation `l`'s
    /// [`RobotStep`] into `out[l·K + i]`. Each formation's result is the one
    /// [`FormationModel::step_planned`] gives it alone, bit for bit.
    ///
    /// Order: the supervisor updates `p`, `q`; every robot's virtual robot; every robot senses
    /// the same snapshot (nearest obstacle; followers: nearest robot and approach speed); TTC,
    /// OAC, VAC, combined controller; priority stop; saturation; filter; then every robot
    /// moves (Euler on the filtered wheels) and the leader's new pose joins its history.
    ///
    /// # Panics
    /// When `states` does not hold `W` formations of this model's `K` robots at one step, or
    /// `out` not `W·K` entries.
    #[inline(always)]
    pub fn step_lanes<const W: usize>(
        &self,
        states: &mut [FormationState],
        obstacles: Option<&ObstacleField>,
        plan: &PlanPoint,
        out: &mut [RobotStep],
    ) {
        let prm = &self.params;
        let k = prm.len();
        assert!(states.len() == W && out.len() == W * k, "W formations and W·K outputs");
        let step = states[0].step;
        assert!(states.iter().all(|s| s.step == step), "the formations of a lane group step together");
        let (t, dt, b) = (self.time(step), prm.dt, prm.half_width);
        let sp = F64Lanes::<W>::splat;
        let field = obstacles.filter(|f| !f.is_empty());
        for st in states.iter_mut() {
            supervise(&prm.supervisor, &mut st.slots, &st.history, field, b, t, dt, &mut st.order);
        }
        // Each robot's speed and heading `[cos θ, sin θ]`, computed once: the sensing, the
        // tracking law, the priority rule and the kinematics all use them.
        for i in 0..k {
            let (v, _) = self.body_speed_lanes::<W>(
                lanes(states, |s| s.robots[i].wheels[0]),
                lanes(states, |s| s.robots[i].wheels[1]),
            );
            let (sin, cos) = lanes::<W>(states, |s| s.robots[i].pose[2]).sin_cos();
            for (l, st) in states.iter_mut().enumerate() {
                st.speeds[i] = v.0[l];
                st.headings[i] = [cos.0[l], sin.0[l]];
            }
        }
        let range = self.range;
        for i in 0..k {
            let leader = i == 0;
            let gains = &prm.robots[i];
            // The sensing and the virtual robots, formation by formation.
            let mut target = [[0.0; 3]; W];
            let mut target_vel = [[0.0; 2]; W];
            let mut sensed = [(f64::INFINITY, 0.0); W];
            let mut d_tv = [f64::INFINITY; W];
            let mut d_min = [0.0; W];
            for (l, st) in states.iter().enumerate() {
                (target[l], target_vel[l]) = if leader {
                    let s = &plan.sample;
                    ([s.pos[0], s.pos[1], plan.heading], [s.vel[0], s.vel[1]])
                } else {
                    let slot = st.slots[i - 1];
                    let target = st.history.virtual_pose(slot.p, slot.q, 0.0);
                    let vel = match st.robots[i].prev_target {
                        Some(prev) => [(target[0] - prev[0]) / dt, (target[1] - prev[1]) / dt],
                        None => [0.0; 2],
                    };
                    (target, vel)
                };
                sensed[l] = self.nearest_obstacle(field, st.robots[i].pose, st.headings[i], t, range);
            }
            let nearest = if leader { None } else { nearest_robot::<W>(states, i) };
            for l in 0..W {
                d_tv[l] = nearest.map_or(f64::INFINITY, |(d, _)| d.0[l] - 2.0 * b);
                d_min[l] = sensed[l].0.min(d_tv[l]).max(0.0);
            }
            let input = TrackLanes {
                pose: [
                    lanes(states, |s| s.robots[i].pose[0]),
                    lanes(states, |s| s.robots[i].pose[1]),
                    lanes(states, |s| s.robots[i].pose[2]),
                ],
                heading: [lanes(states, |s| s.headings[i][0]), lanes(states, |s| s.headings[i][1])],
                target: columns(&target),
                target_vel: columns(&target_vel),
                speed: lanes(states, |s| s.speeds[i]),
                d_min: F64Lanes(d_min),
                dt,
            };
            let mut integral = [
                lanes(states, |s| s.robots[i].track.integral[0]),
                lanes(states, |s| s.robots[i].track.integral[1]),
            ];
            let frozen = LaneMask::from_fn(|l| {
                let memory = &states[l].robots[i].track;
                memory.saturated || memory.stopped
            });
            let [w_rt, w_lt] = track_lanes(&gains.ttc, &self.flc, &input, &mut integral, frozen);
            // The combined controller's weights, formation by formation; then the VAC's inputs
            // over the lanes, where some formation runs it.
            let mut weights = [[0.0; 3]; W];
            let mut theta_to = [0.0; W];
            let mut vac = [false; W];
            let mut other = [i; W];
            for l in 0..W {
                let (d_to, bearing) = sensed[l];
                theta_to[l] = if prm.tie_break > 0.0 {
                    break_tie(bearing, w_rt.0[l] - w_lt.0[l], prm.tie_break)
                } else {
                    bearing
                };
                weights[l] =
                    blend_weights(&gains.blend, d_to, if prm.vac { d_tv[l] } else { f64::INFINITY }, leader);
                if let Some((_, j)) = nearest {
                    vac[l] = prm.vac && weights[l][2] > 0.0;
                    other[l] = j[l];
                }
            }
            let yields =
                if !leader && prm.priority.enabled { Some(self.must_yield::<W>(states, i)) } else { None };
            let vehicle = if vac.contains(&true) { Some(vehicle_inputs(states, i, &other)) } else { None };
            // The avoidance, the priority and crossing rules and the output stage, formation
            // by formation.
            for (l, st) in states.iter_mut().enumerate() {
                let (w_rt, w_lt) = (w_rt.0[l], w_lt.0[l]);
                let (d_to, theta_to, weights) = (sensed[l].0, theta_to[l], weights[l]);
                let (d_tv, target) = (d_tv[l], target[l]);
                let robot = st.robots[i];
                // An avoidance output with weight 0 changes nothing (`0·w` adds ±0): not
                // evaluated.
                let w_oac = if weights[1] > 0.0 {
                    gains.blend.k_oac * obstacle_turn(&self.oac, d_to, theta_to, gains.blend.d_ko)
                } else {
                    0.0
                };
                let w_vac = match vehicle {
                    Some((theta_tv, v_ap)) if vac[l] => {
                        gains.blend.k_vac * vehicle_turn(&self.vac, d_tv, v_ap.0[l], theta_tv.0[l])
                    }
                    _ => 0.0,
                };
                let turn = weights[1] * w_oac + weights[2] * w_vac;
                let mut command = [weights[0] * w_rt + turn, weights[0] * w_lt - turn];
                let mut stopped = yields.is_some_and(|m| m.lane(l));
                if stopped {
                    command = [0.0; 2];
                }
                let limit = gains.wheel_max;
                let traffic = self.crossing_traffic(field, robot.pose, t);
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
                // Field by field: a whole-struct copy re-read the two flags just stored as
                // bytes in one 8-byte load (a store-forwarding stall).
                let memory = &mut st.robots[i];
                memory.track.integral = [integral[0].0[l], integral[1].0[l]];
                memory.track.saturated = saturated;
                memory.track.stopped = stopped;
                memory.prev_target = Some([target[0], target[1]]);
                st.scratch[i] = wheels;
                let crossing = traffic != Crossing::Clear;
                out[l * k + i] =
                    RobotStep { target, command, wheels, weights, d_to, d_tv, stopped, saturated, crossing };
            }
        }
        // Every robot moves on its new filtered wheels.
        for i in 0..k {
            let (v, w) = self.body_speed_lanes::<W>(
                lanes(states, |s| s.scratch[i][0]),
                lanes(states, |s| s.scratch[i][1]),
            );
            let [c, s] =
                [lanes::<W>(states, |st| st.headings[i][0]), lanes::<W>(states, |st| st.headings[i][1])];
            let [x, y, th] = [
                lanes::<W>(states, |st| st.robots[i].pose[0]),
                lanes::<W>(states, |st| st.robots[i].pose[1]),
                lanes::<W>(states, |st| st.robots[i].pose[2]),
            ];
            let x = x + sp(dt) * v * c;
            let y = y + sp(dt) * v * s;
            let th = wrap_angle_lanes(th + sp(dt) * w);
            for (l, st) in states.iter_mut().enumerate() {
                let robot = &mut st.robots[i];
                robot.wheels = st.scratch[i];
                robot.pose = [x.0[l], y.0[l], th.0[l]];
            }
        }
        for st in states.iter_mut() {
            st.history.push(st.robots[0].pose);
            st.step += 1;
        }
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

    /// The formations whose follower `i` yields to some other robot (§11; the leader never
    /// does), one per lane.
    #[inline(always)]
    fn must_yield<const W: usize>(&self, states: &[FormationState], i: usize) -> LaneMask<W> {
        let robot = |j: usize| {
            let position = [lanes(states, |s| s.robots[j].pose[0]), lanes(states, |s| s.robots[j].pose[1])];
            (j, position, [lanes(states, |s| s.headings[j][0]), lanes(states, |s| s.headings[j][1])])
        };
        let stopped = LaneMask::from_fn(|l| states[l].robots[i].track.stopped);
        let me = robot(i);
        let mut yields = LaneMask::from_fn(|_| false);
        for j in (0..self.params.len()).filter(|&j| j != i) {
            let b = self.params.half_width;
            yields = yields | yields_to_lanes(&self.params.priority, b, me, robot(j), stopped);
        }
        yields
    }
}

/// Follower `i`'s nearest other robot in each formation (§6 Eq. 13): the centre distances
/// `‖p − p_V‖` and the indices, one formation per lane (`None` alone); the clearance is
/// `d_TV = ‖p − p_V‖ − 2b`. Ties go to the lower index.
#[inline(always)]
fn nearest_robot<const W: usize>(states: &[FormationState], i: usize) -> Option<(F64Lanes<W>, [usize; W])> {
    let position =
        |j: usize| [lanes(states, |s| s.robots[j].pose[0]), lanes(states, |s| s.robots[j].pose[1])];
    let me = position(i);
    let mut best: Option<(F64Lanes<W>, [usize; W])> = None;
    for j in (0..states[0].robots.len()).filter(|&j| j != i) {
        let p = position(j);
        let d = norm_lanes([p[0] - me[0], p[1] - me[1]]);
        best = Some(match best {
            None => (d, [j; W]),
            Some((bd, mut bj)) => {
                let closer = d.lt(bd);
                for (l, b) in bj.iter_mut().enumerate() {
                    if closer.lane(l) {
                        *b = j;
                    }
                }
                (F64Lanes::select(closer, d, bd), bj)
            }
        });
    }
    best
}

/// The VAC's other inputs for robot `i` of each formation and its nearest robot `other[l]`
/// (§6 Eq. 13): the bearing `θ_TV` and the approach speed `v_ap` (from both robots'
/// filtered-wheel velocities along their headings `[cos θ, sin θ]`), one formation per lane.
#[inline(always)]
fn vehicle_inputs<const W: usize>(
    states: &[FormationState],
    i: usize,
    other: &[usize; W],
) -> (F64Lanes<W>, F64Lanes<W>) {
    let (mut p, mut q) = ([F64Lanes([0.0; W]); 2], [F64Lanes([0.0; W]); 2]);
    let (mut h, mut v, mut w) = ([F64Lanes([0.0; W]); 2], [F64Lanes([0.0; W]); 2], [F64Lanes([0.0; W]); 2]);
    for (l, st) in states.iter().enumerate() {
        let (me, them) = (&st.robots[i], &st.robots[other[l]]);
        let (hi, hj) = (st.headings[i], st.headings[other[l]]);
        let (si, sj) = (st.speeds[i], st.speeds[other[l]]);
        for c in 0..2 {
            p[c].0[l] = me.pose[c];
            q[c].0[l] = them.pose[c];
            h[c].0[l] = hi[c];
            v[c].0[l] = si * hi[c];
            w[c].0[l] = sj * hj[c];
        }
    }
    let v_ap = approach_speed_lanes(p, v, q, w);
    (relative_bearing_lanes(h, [q[0] - p[0], q[1] - p[1]]), v_ap)
}
