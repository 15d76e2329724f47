//! [`FormationSpec`]: one formation run as serde data (TOML `[formation]` tables, Python dicts,
//! pickles): the tracking controller, the preset the other parameters start from, overrides,
//! the followers' offsets, the start poses, the leader's plan and the obstacles.

use std::sync::Arc;

use nonholo::control::{TaylorSettings, TorqueSettings};
use nonholo::formation::{
    ArcPlan, CrossingParams, FormationModel, FormationParams, PriorityParams, RobotGains,
    SphericalFormationModel, SphericalFormationParams, SupervisorMode, SupervisorParams, Ttc, TtcKind,
    MAX_ROBOTS, MAX_SEGMENTS,
};
use nonholo::models::{SphericalModel, SphericalParams, SphericalRobot};
use nonholo::obstacles::{Obstacle, ObstacleField};
use nonholo::potential::TanhRepulsion;
use serde::{Deserialize, Serialize};

use crate::system::SpecError;

/// Which parameter set a [`FormationSpec`] starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// The library's defaults ([`FormationParams::spec`]): the improved supervisor, the
    /// consistent nPI weights, the OAC tie-break, the crossing rule for moving obstacles.
    #[default]
    Spec,
    /// The report's behaviour ([`FormationParams::report`]): report-mode supervisor, the
    /// report's nPI weights, neither addition.
    Report,
}

/// The leader's planned path: `start`, `speed` and `(duration, ω)` segments (closed-form
/// arcs). Default: the spec's §14 course.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanSpec {
    /// Start pose `(x, y, θ)`.
    pub start: [f64; 3],
    /// Speed [m/s].
    pub speed: f64,
    /// `[duration, ω]` per segment.
    pub segments: Vec<[f64; 2]>,
}

impl Default for PlanSpec {
    fn default() -> Self {
        let course = ArcPlan::corridor_course();
        Self {
            start: course.start(),
            speed: course.speed(),
            segments: course.segments().map(|(d, w)| [d, w]).collect(),
        }
    }
}

impl PlanSpec {
    /// The plan.
    ///
    /// # Errors
    /// [`SpecError`] at `plan` for a bad segment or speed.
    pub fn build(&self) -> Result<ArcPlan, SpecError> {
        if self.segments.len() > MAX_SEGMENTS {
            return Err(SpecError::invalid("plan.segments", format!("at most {MAX_SEGMENTS} segments")));
        }
        let segments: Vec<(f64, f64)> = self.segments.iter().map(|&[d, w]| (d, w)).collect();
        ArcPlan::new(self.start, self.speed, &segments).map_err(SpecError::core("plan"))
    }
}

/// `spherical = { … }`: the formation's robots are pendulum-driven spherical robots (Model O)
/// under the Taylor predictive law and its torque cascade (beyond both sources, \[N\];
/// [`SphericalFormationParams`] documents every default). Every field is optional.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SphericalFormationSpec {
    /// The robot's parameters (spec `spherical.md` §9; `radius` is the collision radius).
    pub robot: SphericalParams<f64>,
    /// Taylor horizon `h` \[s\] (0.5).
    pub horizon: f64,
    /// Taylor input weight `w_u` (0).
    pub control_weight: f64,
    /// Torque-layer gains `[k_β, k_φ]` [1/s] (`[10, 10]`).
    pub gains: [f64; 2],
    /// Central-difference step of `v̇_d` (1e-6).
    pub fd_step: f64,
    /// Torque clamp [N·m] (`inf`: off).
    pub tau_max: f64,
    /// The obstacles' repulsion (`η = 0.8 m`, `σ = 8 1/m`).
    pub obstacle_repulsion: TanhRepulsion<f64>,
    /// The other robots' repulsion on a follower (`η = 0.6 m`, `σ = 8 1/m`).
    pub vehicle_repulsion: TanhRepulsion<f64>,
    /// The reference governor \[m\] (0.25).
    pub max_error: f64,
}

impl Default for SphericalFormationSpec {
    fn default() -> Self {
        let p = SphericalFormationParams::default();
        Self {
            robot: *p.robot.params(),
            horizon: p.law.horizon,
            control_weight: p.law.control_weight,
            gains: p.torque.gains,
            fd_step: p.torque.fd_step,
            tau_max: p.torque.tau_max,
            obstacle_repulsion: p.obstacle_repulsion,
            vehicle_repulsion: p.vehicle_repulsion,
            max_error: p.max_error,
        }
    }
}

/// The fields of a [`FormationSpec`] only differential-drive formations use.
const DIFF_DRIVE_ONLY: &str =
    "ttc, preset = \"report\", pn_fix, robots, wheel_radius, half_width, filter_tau, tie_break, crossing";

fn default_followers() -> Vec<[f64; 2]> {
    vec![[0.8, -0.4], [0.8, 0.4]]
}

/// The spec's §14 start poses: leader `(0, 0, 0)`, follower 1 `(−1.4, 0.5, −0.3)`, follower 2
/// `(−1.3, −0.7, 0.4)` (their paths cross while the formation is established).
pub const SPEC_STARTS: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [-1.4, 0.5, -0.3], [-1.3, -0.7, 0.4]];

fn default_starts() -> Vec<[f64; 3]> {
    SPEC_STARTS.to_vec()
}

/// One formation: every field but `ttc` is optional (the preset's value).
///
/// ```
/// use nonholo_sim::formation::FormationSpec;
/// let spec: FormationSpec = toml::from_str(r#"
///     ttc = "pn"
///     mode = "report"
///     obstacles = [{ shape = { kind = "circle", radius = 0.3 }, motion = { kind = "static", position = [5.4, -2.1] } }]
/// "#).unwrap();
/// let model = spec.model().unwrap();
/// assert_eq!(model.params().robots.len(), 3);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FormationSpec {
    /// The tracking controller of every robot (`"npi" | "flc" | "pp" | "dp" | "pn"`, default
    /// `"flc"`), with its §13 gains for the leader and the followers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ttc: Option<TtcKind>,
    /// Spherical robots instead of differential drives (`spherical = {}` for the defaults; then
    /// only `mode`, `followers`, `starts`, `dt`, `vac`, `supervisor`, `priority`, `plan` and
    /// `obstacles` apply).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spherical: Option<SphericalFormationSpec>,
    /// The parameter set the rest starts from (`"spec"`, default, or `"report"`).
    #[serde(default)]
    pub preset: Preset,
    /// The supervisor mode (`"improved" | "report"`; default: the preset's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<SupervisorMode>,
    /// Plain PN (`false`) or the spec's fix (`true`, default) for PN robots.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pn_fix: Option<bool>,
    /// Every robot's gains (leader first), replacing the `ttc`'s §13 gains; `K` entries.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub robots: Vec<RobotGains>,
    /// The followers' nominal `(p, q)` \[m\]. Default `[[0.8, -0.4], [0.8, 0.4]]`.
    #[serde(default = "default_followers")]
    pub followers: Vec<[f64; 2]>,
    /// The start poses, leader first (`K` rows). Default the spec's §14 starts.
    #[serde(default = "default_starts")]
    pub starts: Vec<[f64; 3]>,
    /// Wheel radius \[m\] (default 0.025).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_radius: Option<f64>,
    /// Half-width and collision radius \[m\] (default 0.06).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_width: Option<f64>,
    /// Period \[s\] (default 0.01).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Output filter time constant \[s\] (default 0.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter_tau: Option<f64>,
    /// The OAC tie-break width \[rad\] (spec preset 0.1, report 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tie_break: Option<f64>,
    /// The crossing-traffic rule for moving obstacles (default on; the report preset: off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crossing: Option<CrossingParams>,
    /// Run the followers' VAC (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vac: Option<bool>,
    /// The supervisor's parameters (default §5's; `mode` overrides its mode).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supervisor: Option<SupervisorParams>,
    /// The priority rule's parameters (default §11's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub priority: Option<PriorityParams>,
    /// The leader's plan (default the §14 course).
    #[serde(default)]
    pub plan: PlanSpec,
    /// Obstacles (shape + motion each).
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
}

impl Default for FormationSpec {
    fn default() -> Self {
        Self::of(TtcKind::Flc)
    }
}

impl FormationSpec {
    /// The spec's formation with controller `ttc` and every default.
    pub fn of(ttc: TtcKind) -> Self {
        Self {
            ttc: Some(ttc),
            spherical: None,
            preset: Preset::Spec,
            mode: None,
            pn_fix: None,
            robots: Vec::new(),
            followers: default_followers(),
            starts: default_starts(),
            wheel_radius: None,
            half_width: None,
            dt: None,
            filter_tau: None,
            tie_break: None,
            crossing: None,
            vac: None,
            supervisor: None,
            priority: None,
            plan: PlanSpec::default(),
            obstacles: Vec::new(),
        }
    }

    /// A formation of spherical robots with every default.
    pub fn spherical() -> Self {
        Self { ttc: None, spherical: Some(SphericalFormationSpec::default()), ..Self::of(TtcKind::Flc) }
    }

    /// The number of robots `K` (the followers plus the leader).
    pub fn n_robots(&self) -> usize {
        self.followers.len() + 1
    }

    /// The tracking controller (`"flc"` unless set).
    pub fn ttc(&self) -> TtcKind {
        self.ttc.unwrap_or(TtcKind::Flc)
    }

    /// The default label of a run: the controller's name (`"FLC"`), or `"SPHERICAL"`.
    pub fn label(&self) -> String {
        if self.spherical.is_some() {
            "SPHERICAL".to_owned()
        } else {
            self.ttc().name().to_uppercase()
        }
    }

    /// The core parameters: the preset, then every override.
    ///
    /// # Errors
    /// [`SpecError`] naming the field.
    pub fn params(&self) -> Result<FormationParams, SpecError> {
        let k = self.n_robots();
        if k > MAX_ROBOTS {
            return Err(SpecError::invalid("followers", format!("at most {} followers", MAX_ROBOTS - 1)));
        }
        let ttc = self.ttc();
        let mut p = match self.preset {
            Preset::Spec => FormationParams::spec(ttc),
            Preset::Report => FormationParams::report(ttc),
        };
        let wheel_radius = self.wheel_radius.unwrap_or(p.wheel_radius);
        if self.wheel_radius.is_some() && self.robots.is_empty() && self.preset == Preset::Spec {
            // The consistent nPI weights follow the wheel radius.
            let weights = nonholo::formation::NpiWeights::Consistent;
            let gains = |role| RobotGains::spec(ttc, role, weights, wheel_radius);
            p.robots =
                vec![gains(nonholo::formation::Role::Leader), gains(nonholo::formation::Role::Follower)];
        }
        let follower = p.robots[1];
        p.robots.truncate(1);
        p.robots.resize(k, follower);
        if !self.robots.is_empty() {
            if self.robots.len() != k {
                return Err(SpecError::invalid(
                    "robots",
                    format!(
                        "needs {k} entries (the leader and {} followers), got {}",
                        k - 1,
                        self.robots.len()
                    ),
                ));
            }
            p.robots.clone_from(&self.robots);
        }
        if let Some(fix) = self.pn_fix {
            for g in &mut p.robots {
                if let Ttc::Pn { fix: f, .. } = &mut g.ttc {
                    *f = fix;
                }
            }
        }
        p.followers.clone_from(&self.followers);
        p.wheel_radius = wheel_radius;
        p.half_width = self.half_width.unwrap_or(p.half_width);
        p.filter_tau = self.filter_tau.unwrap_or(p.filter_tau);
        p.tie_break = self.tie_break.unwrap_or(p.tie_break);
        if let Some(c) = self.crossing {
            p.crossing = c;
        }
        self.override_shared(&mut p.dt, &mut p.vac, &mut p.supervisor, &mut p.priority);
        for (i, g) in p.robots.iter().enumerate() {
            g.validate().map_err(SpecError::core(&format!("robots[{i}]")))?;
        }
        p.validate().map_err(SpecError::core(""))?;
        Ok(p)
    }

    /// Applies the overrides both kinds of formation share: `dt`, `vac`, `supervisor` (then
    /// `mode` over its mode) and `priority`.
    fn override_shared(
        &self,
        dt: &mut f64,
        vac: &mut bool,
        supervisor: &mut SupervisorParams,
        priority: &mut PriorityParams,
    ) {
        *dt = self.dt.unwrap_or(*dt);
        *vac = self.vac.unwrap_or(*vac);
        if let Some(s) = self.supervisor {
            *supervisor = s;
        }
        if let Some(mode) = self.mode {
            supervisor.mode = mode;
        }
        if let Some(r) = self.priority {
            *priority = r;
        }
    }

    /// The model (parameters, plan, fuzzy engines) of a differential-drive formation.
    ///
    /// # Errors
    /// [`SpecError`] naming the field; at `spherical` for a spherical formation.
    pub fn model(&self) -> Result<FormationModel, SpecError> {
        if self.spherical.is_some() {
            return Err(SpecError::invalid(
                "spherical",
                "a spherical formation has no differential-drive model",
            ));
        }
        let plan = self.plan.build()?;
        FormationModel::new(self.params()?, plan).map_err(SpecError::core(""))
    }

    /// The core parameters of a spherical formation: [`SphericalFormationParams`]'s defaults,
    /// then every field set.
    ///
    /// # Errors
    /// [`SpecError`] naming the field; at `spherical` when the formation is not spherical or
    /// sets a field only differential drives use.
    pub fn spherical_params(&self) -> Result<SphericalFormationParams, SpecError> {
        let Some(sp) = &self.spherical else {
            return Err(SpecError::invalid("spherical", "not a spherical formation"));
        };
        let diff_drive_only = [
            ("ttc", self.ttc.is_some()),
            ("preset", self.preset != Preset::Spec),
            ("pn_fix", self.pn_fix.is_some()),
            ("robots", !self.robots.is_empty()),
            ("wheel_radius", self.wheel_radius.is_some()),
            ("half_width", self.half_width.is_some()),
            ("filter_tau", self.filter_tau.is_some()),
            ("tie_break", self.tie_break.is_some()),
            ("crossing", self.crossing.is_some()),
        ];
        if let Some((field, _)) = diff_drive_only.iter().find(|(_, set)| *set) {
            return Err(SpecError::invalid(
                *field,
                format!(
                    "only differential-drive formations use it ({DIFF_DRIVE_ONLY}); remove it or `spherical`"
                ),
            ));
        }
        let mut p = SphericalFormationParams {
            robot: SphericalRobot::new(SphericalModel::Level, sp.robot)
                .map_err(SpecError::core("spherical.robot"))?,
            law: TaylorSettings { horizon: sp.horizon, control_weight: sp.control_weight },
            torque: TorqueSettings { gains: sp.gains, fd_step: sp.fd_step, tau_max: sp.tau_max },
            followers: self.followers.clone(),
            obstacle_repulsion: sp.obstacle_repulsion,
            vehicle_repulsion: sp.vehicle_repulsion,
            max_error: sp.max_error,
            ..SphericalFormationParams::default()
        };
        self.override_shared(&mut p.dt, &mut p.vac, &mut p.supervisor, &mut p.priority);
        if self.n_robots() > MAX_ROBOTS {
            return Err(SpecError::invalid("followers", format!("at most {} followers", MAX_ROBOTS - 1)));
        }
        let at = SpecError::core;
        p.law.validate().map_err(at("spherical"))?;
        p.torque.validate().map_err(at("spherical"))?;
        p.obstacle_repulsion.validate().map_err(at("spherical.obstacle_repulsion"))?;
        p.vehicle_repulsion.validate().map_err(at("spherical.vehicle_repulsion"))?;
        let governor =
            SphericalFormationParams { max_error: p.max_error, ..SphericalFormationParams::default() };
        governor.validate().map_err(at("spherical"))?;
        p.validate().map_err(at(""))?;
        Ok(p)
    }

    /// The model of a spherical formation among `field` (shared with the simulator).
    ///
    /// # Errors
    /// As [`FormationSpec::spherical_params`].
    pub fn spherical_model(&self, field: Arc<ObstacleField>) -> Result<SphericalFormationModel, SpecError> {
        let plan = self.plan.build()?;
        SphericalFormationModel::new(self.spherical_params()?, plan, field).map_err(SpecError::core(""))
    }

    /// Checks the whole formation (either kind): its model builds.
    ///
    /// # Errors
    /// [`SpecError`] naming the field.
    pub fn validate(&self) -> Result<(), SpecError> {
        if self.spherical.is_some() {
            self.plan.build()?;
            self.spherical_params().map(|_| ())
        } else {
            self.model().map(|_| ())
        }
    }

    /// The obstacle field.
    ///
    /// # Errors
    /// [`SpecError`] at `obstacles` for an invalid obstacle.
    pub fn field(&self) -> Result<ObstacleField, SpecError> {
        ObstacleField::new(self.obstacles.clone()).map_err(SpecError::core("obstacles"))
    }

    /// Checks the start poses (`K` finite rows).
    ///
    /// # Errors
    /// [`SpecError`] at `starts`.
    pub fn check_starts(&self, starts: &[[f64; 3]], path: &str) -> Result<(), SpecError> {
        if starts.len() != self.n_robots() {
            return Err(SpecError::invalid(
                path,
                format!(
                    "needs {} poses (the leader and each follower), got {}",
                    self.n_robots(),
                    starts.len()
                ),
            ));
        }
        for (i, pose) in starts.iter().enumerate() {
            if let Some(j) = pose.iter().position(|v| !v.is_finite() || v.abs() > 1e9) {
                return Err(SpecError::invalid(
                    format!("{path}[{i}][{j}]"),
                    "must be finite and at most 1e9",
                ));
            }
        }
        Ok(())
    }
}
