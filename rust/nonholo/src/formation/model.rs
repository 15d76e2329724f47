//! [`FormationModel`] (the parameters, the fuzzy engines and the plan a batch shares) and
//! [`FormationState`] (one formation's robots, leader history and supervisor): the per-step
//! order of formation §3.

use alloc::vec;
use alloc::vec::Vec;

use super::crossing::CrossingParams;
use super::geometry::filter_gain;
use super::history::PathHistory;
use super::params::{NpiWeights, PriorityParams, RobotGains, Role, SupervisorParams, Ttc, TtcKind, MAX_GAIN};
use super::plan::{ArcPlan, PlanPoint};
use super::supervisor::Slot;
use super::ttc::TrackState;
use crate::error::{check_finite, check_positive, Error, Result};
use crate::fuzzy::{FormationTable, TabulatedMamdani};
use crate::math::{wrap_angle, F64Lanes, Lane};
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
    pub(super) params: FormationParams,
    pub(super) plan: R,
    pub(super) flc: TabulatedMamdani<f64>,
    pub(super) oac: TabulatedMamdani<f64>,
    pub(super) vac: TabulatedMamdani<f64>,
    /// Arc length the leader history keeps (the largest `p` any query can reach, plus slack).
    pub(super) keep: f64,
    pub(super) filter: f64,
    /// [`sensing_range`] of the parameters.
    pub(super) range: f64,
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
    pub(super) prev_target: Option<[f64; 2]>,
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
    pub(super) history: PathHistory,
    pub(super) order: Vec<usize>,
    /// Each robot's new filtered wheels, applied once every robot has decided.
    pub(super) scratch: Vec<[f64; 2]>,
    /// Each robot's speed at the step (from its filtered wheels).
    pub(super) speeds: Vec<f64>,
    /// Each robot's heading `[cos θ, sin θ]` at the step.
    pub(super) headings: Vec<[f64; 2]>,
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
        self.step_lanes::<1>(core::slice::from_mut(state), obstacles, plan, out);
    }

    /// `(v, ω)` of filtered wheel speeds `[ω_R, ω_L]` (§2).
    #[inline]
    pub fn body_speed(&self, wheels: [f64; 2]) -> (f64, f64) {
        let (v, w) = self.body_speed_lanes(F64Lanes([wheels[0]]), F64Lanes([wheels[1]]));
        (v.0[0], w.0[0])
    }

    /// [`FormationModel::body_speed`] of `W` robots, right and left wheels in lanes.
    #[inline(always)]
    pub(crate) fn body_speed_lanes<const W: usize>(
        &self,
        right: F64Lanes<W>,
        left: F64Lanes<W>,
    ) -> (F64Lanes<W>, F64Lanes<W>) {
        let sp = F64Lanes::<W>::splat;
        let (r, b) = (self.params.wheel_radius, self.params.half_width);
        (sp(r) * (right + left) * sp(0.5), sp(r) * (right - left) / sp(2.0 * b))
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
