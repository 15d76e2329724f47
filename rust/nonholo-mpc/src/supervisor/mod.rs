//! The MPC + APF avoidance supervisor of spec `mpc-apf.md` §12: MPC tracking (TRACK) switched
//! to a potential-field heading loop toward a virtual goal (AVOID) when an obstacle enters the
//! forward detection ellipse, and back on arrival or timeout.
//!
//! - [`Supervisor`]: the state machine, a [`Controller`] for the unicycle;
//! - [`TrackLaw`]: the TRACK-mode law it is generic over; [`UnconstrainedMpc`] is the one
//!   available now, [`AnyTrackLaw`] the run-time choice (the explicit MPC and the online QP join
//!   it as variants);
//! - [`Episode`]: the log of one avoidance episode, read with [`Supervisor::episodes`].

mod laws;
mod settings;
mod track;

pub use laws::{ExplicitTrack, OnlineTrack, OPERATING_POINT_TOL};
pub use settings::{MpcApfSettings, TrackLawKind, TrackPrototype};
pub use track::{AnyTrackLaw, TrackLaw, TrackOutput, TrackSource, UnconstrainedMpc};

use std::sync::Arc;

use nonholo::control::{Command, Context, ControlStatus, Controller, PidHeading, PidSettings};
use nonholo::error::{check_finite, check_positive, Error, Result};
use nonholo::math::{all_finite, Matrix2, Vector2, Vector3};
use nonholo::models::{Dynamics, Unicycle};
use nonholo::obstacles::ObstacleField;
use nonholo::potential::{
    ellipse_distance, steering_direction, total_force, virtual_goal, AttractiveWell, EllipseRepulsion,
    VirtualGoalSettings,
};

use crate::error_model::{physical_inputs, tracking_error};

/// Mode code of an AVOID sample ([`Controller::mode`]); TRACK samples report their
/// [`TrackSource::mode_code`]: 0 explicit, 1 fallback QP, 3 online QP, 4 unconstrained.
pub const MODE_AVOID: u8 = 2;

/// Slack on the AVOID timeout test `t − t_det >= T_apf,max`: both times are multiples of the
/// period, so their difference may fall a rounding error short of the timeout.
const TIME_SLACK: f64 = 1e-9;

/// Settings of the [`Supervisor`]; every default is the spec's `mpc-apf.md` §13 value.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct SupervisorSettings {
    /// Detection ellipse and repulsion (§4, §5.1): `a = 1.5625`, `b = 4.0` m⁻², `η = 0.5`,
    /// `ρ₀ = 1`, `ρ_min = 10⁻³`.
    pub repulsion: EllipseRepulsion<f64>,
    /// Attractive well toward the virtual goal (§5.2): `ξ = 1.0`.
    pub attraction: AttractiveWell<f64>,
    /// Virtual goal rule (§6): `d_f = 0.6` m, `d_l = 0.45` m, `ρ_g = 1.05`.
    pub goal: VirtualGoalSettings<f64>,
    /// PID heading loop of AVOID (§7): `K_p = 4`, `K_i = 0.2`, `K_d = 0.05`, `I_max = 0.5`,
    /// and `speed` = `v_c = 0.45` m/s.
    pub pid: PidSettings<f64>,
    /// Arrival tolerance `ε_g` \[m\] (`> 0`): AVOID ends when `‖g − p‖ <= ε_g`. Default 0.08 m.
    pub arrival_tolerance: f64,
    /// AVOID timeout `T_apf,max` \[s\] (`> 0`). Default 15 s.
    pub avoid_timeout: f64,
    /// Safety radius `r_s = r_o + r_b` \[m\] (`>= 0`) of the safety metric (§4, §14); the
    /// supervisor records the smallest obstacle distance per episode, it does not enforce it.
    /// Default 0.30 m.
    pub safety_radius: f64,
}

impl Default for SupervisorSettings {
    fn default() -> Self {
        Self {
            repulsion: EllipseRepulsion::default(),
            attraction: AttractiveWell::default(),
            goal: VirtualGoalSettings::default(),
            pid: PidSettings::default(),
            arrival_tolerance: 0.08,
            avoid_timeout: 15.0,
            safety_radius: 0.30,
        }
    }
}

impl SupervisorSettings {
    /// Checks every part, plus `ρ_g >= ρ₀` (the goal outside the repulsive ellipse, §6 step 4)
    /// and `v_c > 0` (`pid.speed`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field (`a`, `eta`, `xi`,
    /// `d_f`, `rho_g`, `kp`, `speed`, `arrival_tolerance`, `avoid_timeout`, `safety_radius`, …).
    pub fn validate(&self) -> Result<()> {
        self.repulsion.validate()?;
        self.attraction.validate()?;
        self.goal.validate()?;
        self.pid.validate()?;
        check_positive("speed", self.pid.speed)?;
        if self.goal.rho_g < self.repulsion.rho0 {
            return Err(Error::InvalidParameter {
                field: "rho_g",
                reason: "must be >= rho0 (the goal must lie outside the repulsive ellipse)",
            });
        }
        check_positive("arrival_tolerance", self.arrival_tolerance)?;
        check_positive("avoid_timeout", self.avoid_timeout)?;
        check_finite("safety_radius", self.safety_radius)?;
        if self.safety_radius < 0.0 {
            return Err(Error::InvalidParameter { field: "safety_radius", reason: "must be >= 0" });
        }
        Ok(())
    }
}

/// Where the supervisor's point obstacles `p_o` are (spec `mpc-apf.md` §4 uses one static
/// point obstacle; several are allowed).
#[derive(Debug, Clone, PartialEq)]
pub enum Obstacles {
    /// Fixed points \[m\].
    Points(Vec<Vector2<f64>>),
    /// The centres of the obstacles of a field at time `t` (`ObstacleField::pose_at`); the
    /// shapes' extent is not used (it belongs in the safety radius `r_s`). A moving obstacle is
    /// frozen at its detection-time position for the episode, so the field stays static (§4).
    Field(Arc<ObstacleField>),
}

impl Obstacles {
    /// Number of obstacles.
    pub fn len(&self) -> usize {
        match self {
            Self::Points(p) => p.len(),
            Self::Field(f) => f.len(),
        }
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Position of obstacle `i` at time `t`.
    #[inline]
    pub fn position(&self, i: usize, t: f64) -> Vector2<f64> {
        match self {
            Self::Points(p) => p[i],
            Self::Field(f) => f.pose_at(i, t).position,
        }
    }
}

/// How an avoidance episode ended (spec `mpc-apf.md` §12, line 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EpisodeEnd {
    /// `‖g − p‖ <= ε_g`: the robot reached the virtual goal.
    Arrival,
    /// `t − t_det >= T_apf,max`.
    Timeout,
}

/// The log of one AVOID episode (spec `mpc-apf.md` §14, episode metrics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Episode {
    /// Detection time `t_det` \[s\].
    pub t_detect: f64,
    /// Robot position at detection \[m\].
    pub p_detect: Vector2<f64>,
    /// Frozen ellipse angle `φ* = θ(t_det)` \[rad\].
    pub heading: f64,
    /// Index of the detected obstacle in the supervisor's [`Obstacles`].
    pub obstacle_index: usize,
    /// Its position `p_o` at detection (frozen for the episode) \[m\].
    pub obstacle: Vector2<f64>,
    /// The virtual goal `g` \[m\].
    pub goal: Vector2<f64>,
    /// `ρ*(g)`, the goal's ellipse distance from the obstacle in `M*` (`>= ρ_g`).
    pub goal_rho: f64,
    /// Hand-over time (`t_arr`, or the timeout instant) \[s\]; `None` while the episode runs.
    pub t_end: Option<f64>,
    /// How it ended; `None` while it runs.
    pub ended_by: Option<EpisodeEnd>,
    /// Tracking error `e` at the hand-over sample.
    pub e_handover: Option<Vector3<f64>>,
    /// Path length driven from `t_det` to the hand-over (sum of the sampled displacements) \[m\].
    pub path_length: f64,
    /// Number of AVOID samples.
    pub samples: usize,
    /// Smallest distance `‖p − p_o‖` over the samples of the episode \[m\].
    pub min_distance: f64,
}

impl Episode {
    /// AVOID duration `t_end − t_det` \[s\], once ended.
    pub fn duration(&self) -> Option<f64> {
        self.t_end.map(|t| t - self.t_detect)
    }
}

/// The frozen data of the running AVOID episode.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Avoid {
    p_o: Vector2<f64>,
    m_star: Matrix2<f64>,
    goal: Vector2<f64>,
    t_det: f64,
    prev_p: Vector2<f64>,
}

/// The MPC + APF supervisor of spec `mpc-apf.md` §12, for the unicycle `[x, y, θ]`, `[v, ω]`.
///
/// Per sample `t` (the pseudo-code of §12, lines 4–13):
///
/// 1. `q_r = (r(t), θ_r)` from the reference sample (`θ_r` its heading, `v_r` its speed, `ω_r`
///    its turn rate), `e = ` [`tracking_error`]`(q, q_r)` (§8.1);
/// 2. in TRACK, detection ([`EllipseRepulsion::detect`]: `ρ_E(p_o; p, θ) <= 1` and `p_o` ahead,
///    §4) of every obstacle; on detection (the nearest in `ρ_E` when several are): AVOID,
///    `t_det = t`, `φ* = θ`, `M* = M(φ*)`, `g = ` [`virtual_goal`] (§6), PID reset (`I = 0`,
///    zero derivative on the first sample);
/// 3. in AVOID, back to TRACK if `‖g − p‖ <= ε_g` (arrival) or `t − t_det >= T_apf,max`
///    (timeout);
/// 4. AVOID: `f = ξ(g − p) − ∇P_r(p)` in the frozen ellipse (§5.3), `θ_d = atan2(f)` (the
///    previous `θ_d` when `‖f‖ < 10⁻⁹`), `ω` from the PID (§7), `v = v_c`;
///    TRACK: `u* = ` [`TrackLaw::track`], `v = v_r cos e₃ − u₁*`, `ω = ω_r − u₂*` (§11.2);
/// 5. the physical clip of the model ([`Dynamics::saturate`]; the spec's `v ∈ [0, 0.6]`,
///    `|ω| <= 1.2` when the model is built with those bounds).
///
/// The new mode's command is used at the switch sample. Re-arming: there is no permanent
/// "obstacle cleared" flag; detection is tested at every TRACK sample, and the forward
/// half-plane test keeps the obstacle just passed (behind the robot at the hand-over, since
/// `d_f > 0`) from being re-detected; it is detected again when it comes back ahead (next lap).
///
/// [`Controller::mode`]: [`MODE_AVOID`] (2) on AVOID samples, the law's
/// [`TrackSource::mode_code`] on TRACK samples (0 explicit, 1 fallback QP, 3 online QP,
/// 4 unconstrained); 0 before the first sample. [`Controller::reset`] returns to TRACK and
/// clears the episode log, the PID and the law.
///
/// ```
/// use nonholo::prelude::*;
/// use nonholo::models::UnicycleBounds;
/// use nonholo_mpc::condensed::MpcWeights;
/// use nonholo_mpc::error_model::Discretization;
/// use nonholo_mpc::supervisor::{Obstacles, Supervisor, SupervisorSettings, UnconstrainedMpc};
/// let dt = 0.02;
/// let law = UnconstrainedMpc::new(0.45, -0.3, dt, Discretization::Euler, &MpcWeights::default()).unwrap();
/// let model = Unicycle::new(UnicycleBounds { v_min: 0.0, v_max: 0.6, omega_max: 1.2 }).unwrap();
/// let obstacles = Obstacles::Points(vec![Vector2::new(0.0, -1.5)]);
/// let mut sup = Supervisor::new(law, model, SupervisorSettings::default(), obstacles).unwrap();
/// let reference = Circle::new(1.5, -0.3, [0.0, 0.0], core::f64::consts::FRAC_PI_2).unwrap();
/// let mut x = Vector3::new(-0.3, 1.2, 0.0);
/// for k in 0..750 {
///     let cmd = sup.control(&Context::new(k as f64 * dt, &x, &reference).with_dt(dt)).unwrap();
///     x = Unicycle::arc_step(&x, &cmd.u, dt);
/// }
/// assert_eq!(sup.episodes().len(), 1); // detected once in the first 15 s, then avoided
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Supervisor<L, M = Unicycle<f64>> {
    law: L,
    model: M,
    settings: SupervisorSettings,
    pid: PidHeading<f64, M>,
    obstacles: Obstacles,
    avoid: Option<Avoid>,
    theta_d: f64,
    mode: u8,
    episodes: Vec<Episode>,
}

impl<L: TrackLaw, M: Dynamics<f64, 3, 2> + Clone> Supervisor<L, M> {
    /// A supervisor in TRACK mode with TRACK law `law`, physical model `model` (its
    /// [`Dynamics::saturate`] is the final clip), `settings` and point obstacles `obstacles`.
    ///
    /// # Errors
    /// When `settings` do not [validate](SupervisorSettings::validate), or a fixed obstacle
    /// point is not finite (`obstacles`).
    pub fn new(law: L, model: M, settings: SupervisorSettings, obstacles: Obstacles) -> Result<Self> {
        settings.validate()?;
        if let Obstacles::Points(points) = &obstacles {
            if !points.iter().all(all_finite) {
                return Err(Error::NonFinite { field: "obstacles" });
            }
        }
        let pid = PidHeading::new(model.clone(), settings.pid)?;
        Ok(Self {
            law,
            model,
            settings,
            pid,
            obstacles,
            avoid: None,
            theta_d: 0.0,
            mode: 0,
            episodes: Vec::with_capacity(8),
        })
    }

    /// The settings.
    pub fn settings(&self) -> &SupervisorSettings {
        &self.settings
    }

    /// The TRACK law.
    pub fn law(&self) -> &L {
        &self.law
    }

    /// The TRACK law, mutably (e.g. to read or reset its counters).
    pub fn law_mut(&mut self) -> &mut L {
        &mut self.law
    }

    /// The model whose saturation is the final clip.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &Obstacles {
        &self.obstacles
    }

    /// The avoidance episodes so far, in order (the last one may still be running).
    pub fn episodes(&self) -> &[Episode] {
        &self.episodes
    }

    /// True while in AVOID mode.
    pub fn is_avoiding(&self) -> bool {
        self.avoid.is_some()
    }

    /// The virtual goal of the running episode.
    pub fn goal(&self) -> Option<Vector2<f64>> {
        self.avoid.map(|a| a.goal)
    }

    /// The last desired heading `θ_d` of AVOID \[rad\].
    pub fn desired_heading(&self) -> f64 {
        self.theta_d
    }

    /// The detected obstacle at `(p, θ)` and time `t`: index and position of the nearest (in
    /// `ρ_E`) obstacle that passes the detection test, if any.
    fn detect(&self, p: &Vector2<f64>, theta: f64, t: f64) -> Option<(usize, Vector2<f64>)> {
        let rep = &self.settings.repulsion;
        let m = rep.matrix(theta);
        let mut best: Option<(usize, Vector2<f64>, f64)> = None;
        for i in 0..self.obstacles.len() {
            let p_o = self.obstacles.position(i, t);
            if rep.detect(&p_o, p, theta) {
                let rho = ellipse_distance(&m, &p_o, p);
                if best.is_none_or(|(_, _, r)| rho < r) {
                    best = Some((i, p_o, rho));
                }
            }
        }
        best.map(|(i, p_o, _)| (i, p_o))
    }

    /// Line 6 of §12: freeze `φ*`, `M*`, compute the goal, reset the PID, log the episode.
    fn start_episode(&mut self, t: f64, p: Vector2<f64>, theta: f64, index: usize, p_o: Vector2<f64>) {
        let m_star = self.settings.repulsion.matrix(theta);
        let goal = virtual_goal(&p, theta, &p_o, &m_star, &self.settings.goal);
        self.pid.reset();
        self.theta_d = theta;
        self.avoid = Some(Avoid { p_o, m_star, goal, t_det: t, prev_p: p });
        self.episodes.push(Episode {
            t_detect: t,
            p_detect: p,
            heading: theta,
            obstacle_index: index,
            obstacle: p_o,
            goal,
            goal_rho: ellipse_distance(&m_star, &goal, &p_o),
            t_end: None,
            ended_by: None,
            e_handover: None,
            path_length: 0.0,
            samples: 0,
            min_distance: (p - p_o).norm(),
        });
    }
}

impl<L: TrackLaw, M: Dynamics<f64, 3, 2> + Clone> Controller<f64, 3, 2> for Supervisor<L, M> {
    fn control(&mut self, ctx: &Context<'_, f64, 3>) -> Result<Command<f64, 2>> {
        let x = ctx.x;
        if !all_finite(x) {
            return Err(Error::NonFinite { field: "state" });
        }
        check_positive("dt", ctx.dt)?;
        let (t, p, theta) = (ctx.t, Vector2::new(x[0], x[1]), x[2]);
        // Line 4: reference, error, obstacles.
        let sample = ctx.reference.sample(t);
        let (v_r, w_r) = (sample.speed(), sample.turn_rate());
        let q_r = Vector3::new(sample.pos[0], sample.pos[1], sample.heading());
        let e = tracking_error(x, &q_r);
        // Line 5–6: detection in TRACK.
        if self.avoid.is_none() {
            if let Some((i, p_o)) = self.detect(&p, theta, t) {
                self.start_episode(t, p, theta, i, p_o);
            }
        }
        // Line 7: arrival or timeout.
        if let Some(av) = self.avoid.as_mut() {
            let step = (p - av.prev_p).norm();
            av.prev_p = p;
            let arrived = (av.goal - p).norm() <= self.settings.arrival_tolerance;
            let timed_out = t - av.t_det >= self.settings.avoid_timeout - TIME_SLACK;
            let distance = (p - av.p_o).norm();
            if let Some(ep) = self.episodes.last_mut() {
                ep.path_length += step;
                ep.min_distance = ep.min_distance.min(distance);
                if arrived || timed_out {
                    ep.t_end = Some(t);
                    ep.ended_by = Some(if arrived { EpisodeEnd::Arrival } else { EpisodeEnd::Timeout });
                    ep.e_handover = Some(e);
                }
            }
            if arrived || timed_out {
                self.avoid = None;
            }
        }
        // Lines 8–11: the command of the (possibly new) mode.
        let (u, status, mode) = match &self.avoid {
            Some(av) => {
                let s = &self.settings;
                let f = total_force(&s.attraction, &s.repulsion, &av.m_star, &p, &av.goal, &av.p_o);
                self.theta_d = steering_direction(&f, self.theta_d);
                let omega = self.pid.heading_command(self.theta_d, theta, ctx.dt);
                if let Some(ep) = self.episodes.last_mut() {
                    ep.samples += 1;
                }
                (Vector2::new(s.pid.speed, omega), ControlStatus::Ok, MODE_AVOID)
            }
            None => {
                let out = self.law.track(&e, &sample, ctx);
                let (u_aux, status) = if all_finite(&out.u) {
                    (out.u, out.status)
                } else {
                    // A law must not return NaN; if one does, fall back to pure feedforward.
                    (Vector2::zeros(), ControlStatus::Fallback)
                };
                (physical_inputs(&u_aux, e[2], v_r, w_r), status, out.source.mode_code())
            }
        };
        // Line 13: the physical clip.
        let (u, clipped) = self.model.saturate(&u);
        let status = if clipped && status == ControlStatus::Ok { ControlStatus::Saturated } else { status };
        self.mode = mode;
        Ok(Command { u, status })
    }

    fn reset(&mut self) {
        self.law.reset();
        self.pid.reset();
        self.avoid = None;
        self.theta_d = 0.0;
        self.mode = 0;
        self.episodes.clear();
    }

    #[inline]
    fn mode(&self) -> u8 {
        self.mode
    }
}
