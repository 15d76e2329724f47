//! The scenario schema: plain data mirroring the TOML tables (`docs/scenarios.md`), and the
//! mapping of each table onto the core constructors, which do the range checks.
//!
//! Tagged tables are `#[serde(tag = …)]` enums whose variants wrap `deny_unknown_fields`
//! structs: a new plant, reference or controller is one variant plus one `build` arm, and a
//! misspelt field or kind is an error, never silently ignored. Defaults are the core `Default`s.

use std::sync::Arc;

use nonholo::control::{FlSettings, PidSettings};
use nonholo::models::{DiffDrive, Unicycle, UnicycleBounds};
use nonholo::obstacles::ObstacleField;
use nonholo::potential::{AttractiveWell, EllipseRepulsion, VirtualGoalSettings};
use nonholo::reference::{
    AnyReference, Circle, Diamond, DiamondTiming, Lemniscate, Reference, Spiral, Waypoints,
};
use nonholo_mpc::condensed::MpcWeights;
use nonholo_mpc::error_model::Discretization;
use nonholo_mpc::explicit::{self, BuildError, BuildSettings, ExplicitProblem};
use nonholo_mpc::online::MpcSettings;
use nonholo_mpc::supervisor::{
    AnyTrackLaw, ExplicitTrack, Obstacles, OnlineTrack, SupervisorSettings, UnconstrainedMpc,
};
use serde::Deserialize;

use crate::scenario::error::ScenarioError;
use crate::scenario::spherical::{
    LawContext, SphericalController, SphericalFlSpec, SphericalPlant, SphericalSpec, TaylorSpec,
};
use crate::systems::{PlanarController, PlanarPlant};
use nonholo::models::Dynamics;

/// The `[plant]` table, tagged by `model`: the robot that is simulated.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(tag = "model")]
pub enum PlantSpec {
    /// `model = "unicycle"`: [`Unicycle`] kinematics with box bounds on `(v, ω)`.
    #[serde(rename = "unicycle")]
    Unicycle(UnicycleSpec),
    /// `model = "diffdrive"`: [`DiffDrive`], a unicycle driven by two wheel speeds.
    #[serde(rename = "diffdrive")]
    DiffDrive(DiffDriveSpec),
    /// `model = "spherical"`: the pendulum-driven spherical robot (spec `spherical.md` §2),
    /// torque or velocity inputs.
    #[serde(rename = "spherical")]
    Spherical(SphericalSpec),
}

/// Parameters of `model = "unicycle"`; defaults: unbounded (`±inf`, TOML `inf`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UnicycleSpec {
    /// Minimum linear speed \[m/s\]. Default `-inf`.
    pub v_min: f64,
    /// Maximum linear speed \[m/s\]. Default `inf`.
    pub v_max: f64,
    /// Maximum absolute turn rate \[rad/s\] (> 0). Default `inf`.
    pub omega_max: f64,
}

impl Default for UnicycleSpec {
    fn default() -> Self {
        let b = UnicycleBounds::<f64>::default();
        Self { v_min: b.v_min, v_max: b.v_max, omega_max: b.omega_max }
    }
}

/// Parameters of `model = "diffdrive"`; defaults: [`DiffDrive::default`]
/// (spec `formation.md` §2 follower).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiffDriveSpec {
    /// Wheel radius `r_w` \[m\] (> 0). Default 0.025 m.
    pub wheel_radius: f64,
    /// Half the wheel track `b` \[m\] (> 0). Default 0.06 m.
    pub half_width: f64,
    /// Per-wheel speed limit \[rad/s\] (> 0, `inf` allowed). Default 27 rad/s.
    pub wheel_speed_max: f64,
}

impl Default for DiffDriveSpec {
    fn default() -> Self {
        let d = DiffDrive::<f64>::default();
        Self { wheel_radius: d.wheel_radius, half_width: d.half_width, wheel_speed_max: d.wheel_speed_max }
    }
}

impl PlantSpec {
    /// The `model` tag as written in scenario files.
    pub fn model(&self) -> &'static str {
        match self {
            Self::Unicycle(_) => "unicycle",
            Self::DiffDrive(_) => "diffdrive",
            Self::Spherical(_) => "spherical",
        }
    }

    /// Names of the state components, in the order of a row of `initial.states`.
    pub fn state_names(&self) -> &'static [&'static str] {
        match self {
            Self::Unicycle(_) | Self::DiffDrive(_) => &["x", "y", "theta"],
            Self::Spherical(s) => s.state_names(),
        }
    }

    /// The core plant.
    ///
    /// # Errors
    /// [`ScenarioError::Core`] at `plant` when the core constructor refuses a parameter.
    pub fn build(&self) -> Result<BuiltPlant, ScenarioError> {
        let err = ScenarioError::core("plant");
        Ok(match *self {
            Self::Spherical(s) => BuiltPlant::Spherical(s.build()?),
            Self::Unicycle(s) => BuiltPlant::Planar(PlanarPlant::Unicycle(
                Unicycle::new(UnicycleBounds { v_min: s.v_min, v_max: s.v_max, omega_max: s.omega_max })
                    .map_err(err)?,
            )),
            Self::DiffDrive(s) => BuiltPlant::Planar(PlanarPlant::DiffDrive(
                DiffDrive::new(s.wheel_radius, s.half_width, s.wheel_speed_max).map_err(err)?,
            )),
        })
    }
}

/// A built `[plant]`, by family (the families have different state and input sizes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BuiltPlant {
    /// A unicycle or differential drive.
    Planar(PlanarPlant),
    /// The spherical robot.
    Spherical(SphericalPlant),
}

/// The `[reference]` table, tagged by `kind`: the trajectory to track. Lengths in m, rates in
/// rad/s, times in s; `center` defaults to `[0, 0]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ReferenceSpec {
    /// `kind = "circle"`: [`Circle`].
    Circle(CircleSpec),
    /// `kind = "diamond"`: [`Diamond`] (spec `spherical.md` §6, Eq. 52).
    Diamond(DiamondSpec),
    /// `kind = "spiral"`: [`Spiral`] (spec `spherical.md` §6, Eq. 54).
    Spiral(SpiralSpec),
    /// `kind = "lemniscate"`: [`Lemniscate`] (figure-eight of Gerono).
    Lemniscate(LemniscateSpec),
    /// `kind = "waypoints"`: [`Waypoints`], timed waypoints, linear or a natural cubic spline.
    Waypoints(WaypointsSpec),
}

/// `kind = "circle"`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CircleSpec {
    /// Radius `ρ` \[m\] (> 0). Required.
    pub radius: f64,
    /// Angular rate `Ω` \[rad/s\] (sign = direction). Required.
    pub omega: f64,
    /// Centre \[m\]. Default `[0, 0]`.
    #[serde(default)]
    pub center: [f64; 2],
    /// Phase `φ₀` at `t = 0` \[rad\]. Default 0.
    #[serde(default)]
    pub phase: f64,
}

/// `kind = "diamond"`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiamondSpec {
    /// Half-diagonal `a` \[m\] (> 0). Required.
    pub a: f64,
    /// Lap rate `ω` \[rad/s\] (≠ 0). Required.
    pub omega: f64,
    /// Centre \[m\]. Default `[0, 0]`.
    #[serde(default)]
    pub center: [f64; 2],
    /// Timing along the edges. Default `"smooth"`.
    #[serde(default)]
    pub timing: TimingSpec,
}

/// `timing` of a diamond: `"smooth"` (Eq. 52, at rest at the vertices) or `"constant_speed"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimingSpec {
    /// [`DiamondTiming::Smooth`].
    #[default]
    Smooth,
    /// [`DiamondTiming::ConstantSpeed`].
    ConstantSpeed,
}

/// `kind = "spiral"`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpiralSpec {
    /// Start radius `r₀` \[m\] (≥ 0). Required.
    pub r0: f64,
    /// Radial growth `c` \[m/s\]. Required.
    pub c: f64,
    /// Angular rate `ω_s` \[rad/s\]. Required.
    pub omega: f64,
    /// Centre \[m\]. Default `[0, 0]`.
    #[serde(default)]
    pub center: [f64; 2],
}

/// `kind = "lemniscate"`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LemniscateSpec {
    /// Half-width `a` \[m\] (> 0), centre to lobe tip. Required.
    pub a: f64,
    /// Rate `Ω` \[rad/s\] (≠ 0). Required.
    pub omega: f64,
    /// Centre (the crossing point) \[m\]. Default `[0, 0]`.
    #[serde(default)]
    pub center: [f64; 2],
}

/// `kind = "waypoints"`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointsSpec {
    /// Waypoints `[x, y]` \[m\], 2 to [`nonholo::reference::MAX_WAYPOINTS`]. Required.
    pub points: Vec<[f64; 2]>,
    /// Strictly increasing times \[s\], one per waypoint. Required.
    pub times: Vec<f64>,
    /// `true`: natural cubic spline (C²); `false`: straight segments. Default `true`.
    #[serde(default = "yes")]
    pub smooth: bool,
}

fn yes() -> bool {
    true
}

impl ReferenceSpec {
    /// The `kind` tag as written in scenario files.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Circle(_) => "circle",
            Self::Diamond(_) => "diamond",
            Self::Spiral(_) => "spiral",
            Self::Lemniscate(_) => "lemniscate",
            Self::Waypoints(_) => "waypoints",
        }
    }

    /// The core reference.
    ///
    /// # Errors
    /// [`ScenarioError::Core`] at `reference` when the core constructor refuses a parameter.
    pub fn build(&self) -> Result<AnyReference<f64>, ScenarioError> {
        let err = ScenarioError::core("reference");
        Ok(match self {
            Self::Circle(s) => Circle::new(s.radius, s.omega, s.center, s.phase).map_err(err)?.into(),
            Self::Diamond(s) => {
                let timing = match s.timing {
                    TimingSpec::Smooth => DiamondTiming::Smooth,
                    TimingSpec::ConstantSpeed => DiamondTiming::ConstantSpeed,
                };
                Diamond::new(s.a, s.omega, s.center, timing).map_err(err)?.into()
            }
            Self::Spiral(s) => Spiral::new(s.r0, s.c, s.omega, s.center).map_err(err)?.into(),
            Self::Lemniscate(s) => Lemniscate::new(s.a, s.omega, s.center).map_err(err)?.into(),
            Self::Waypoints(s) => Waypoints::new(&s.points, &s.times, s.smooth).map_err(err)?.into(),
        })
    }
}

/// One `[[controllers]]` entry: a label and a control law.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSpec {
    /// Label used in reports (`name`; default: the `kind`). Unique within a scenario.
    pub name: String,
    /// The law and its parameters (`kind` and the remaining fields).
    pub law: ControllerLaw,
}

/// A control law, tagged by `kind`. The controller's internal model is the plant.
// Plain configuration, parsed once per scenario: the size of the `mpc_apf` variant does not
// matter, and keeping the enum `Copy` keeps the builders simple.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ControllerLaw {
    /// `kind = "feedback_linearization"`: [`nonholo::control::FeedbackLinearization`] of the
    /// look-ahead point.
    FeedbackLinearization(FlSpec),
    /// `kind = "pid_heading"`: [`nonholo::control::PidHeading`] pursuit at constant speed.
    PidHeading(PidSpec),
    /// `kind = "mpc_apf"`: [`nonholo_mpc::supervisor::Supervisor`], MPC tracking switched to a
    /// potential-field heading loop around the scenario's obstacles (spec `mpc-apf.md` §12).
    MpcApf(MpcApfSpec),
    /// `kind = "taylor_predictive"`: the spherical robot's Taylor-series predictive law
    /// ([`nonholo::control::TaylorPredictive`], spec `spherical.md` §3.1; the paper's "MPC").
    TaylorPredictive(TaylorSpec),
    /// `kind = "spherical_fl"`: the spherical robot's feedback linearisation
    /// ([`nonholo::control::SphericalFl`], spec `spherical.md` §3.2; the paper's "FLC").
    SphericalFl(SphericalFlSpec),
}

/// Parameters of `kind = "feedback_linearization"`; defaults: [`FlSettings::default`].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlSpec {
    /// Look-ahead distance `ℓ` \[m\] (> 0). Default 0.1 m.
    pub lookahead: f64,
    /// Gains `[k₁, k₂]` \[1/s\] (> 0). Default `[2, 2]`.
    pub gains: [f64; 2],
}

impl Default for FlSpec {
    fn default() -> Self {
        let d = FlSettings::<f64>::default();
        Self { lookahead: d.lookahead, gains: d.gains }
    }
}

/// Parameters of `kind = "pid_heading"`; defaults: [`PidSettings::default`]
/// (spec `mpc-apf.md` §7).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PidSpec {
    /// Proportional gain \[1/s\] (≥ 0). Default 4.0.
    pub kp: f64,
    /// Integral gain \[1/s²\] (≥ 0). Default 0.2.
    pub ki: f64,
    /// Derivative gain \[–\] (≥ 0). Default 0.05.
    pub kd: f64,
    /// Anti-windup clamp on the heading-error integral \[rad·s\] (> 0). Default 0.5.
    pub i_max: f64,
    /// Constant linear speed \[m/s\]. Default 0.45.
    pub speed: f64,
}

impl Default for PidSpec {
    fn default() -> Self {
        let d = PidSettings::<f64>::default();
        Self { kp: d.kp, ki: d.ki, kd: d.kd, i_max: d.i_max, speed: d.speed }
    }
}

/// `track_law` of `kind = "mpc_apf"`: the TRACK-mode law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum TrackLawSpec {
    /// `"explicit"` (default, the spec's method): the explicit MPC built for the model over the
    /// parameter box `box_lo … box_hi` ([`ExplicitTrack`], §10–§11), the online QP as fallback.
    #[default]
    Explicit,
    /// `"online"`: the clarabel QP every sample ([`OnlineTrack`], §9).
    Online,
    /// `"unconstrained"`: [`UnconstrainedMpc`], `u = F_∅ e`, the first block of `−H⁻¹Fᵀe`
    /// (optionally clipped to the input box, `box_clip`): equal to the MPC only inside `CR_∅`.
    Unconstrained,
}

/// `discretization` of `kind = "mpc_apf"` (spec `mpc-apf.md` §8.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DiscretizationSpec {
    /// `"euler"`: `A = I + T A_c`, `B = T B_c` (the spec's default).
    #[default]
    Euler,
    /// `"zoh"`: exact zero-order hold.
    Zoh,
}

/// Parameters of `kind = "mpc_apf"`; every default is the spec's `mpc-apf.md` §13 value. The
/// MPC period is the scenario's `dt`; the obstacles are the centres of the scenario's
/// `[[obstacles]]` (point obstacles, §4).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MpcApfSpec {
    /// TRACK law. Default `"explicit"`.
    pub track_law: TrackLawSpec,
    /// `track_law = "unconstrained"` only: clip its `u` to `[u_min, u_max]`. Default `true`.
    pub box_clip: bool,
    /// `track_law = "explicit"`: lower corner of the explored error box \[m, m, rad\].
    /// Default `[-1.5, -1.5, -π/2]` (§10.1).
    pub box_lo: [f64; 3],
    /// `track_law = "explicit"`: upper corner. Default `[1.5, 1.5, π/2]`.
    pub box_hi: [f64; 3],
    /// Reference speed `v_r` \[m/s\] of the MPC model. Default: the reference's speed at `t = 0`.
    pub v_r: Option<f64>,
    /// Reference turn rate `ω_r` \[rad/s\] of the MPC model. Default: the reference's turn rate
    /// at `t = 0`.
    pub omega_r: Option<f64>,
    /// Discretisation of the error model. Default `"euler"`.
    pub discretization: DiscretizationSpec,
    /// Horizon `N` (≥ 1). Default 10.
    pub horizon: usize,
    /// Diagonal of `Q` (≥ 0). Default `[1, 1, 0.5]`.
    pub q: [f64; 3],
    /// Diagonal of `R` (> 0). Default `[1, 1]`.
    pub r: [f64; 2],
    /// Diagonal of the terminal weight `P` (≥ 0). Default `[20, 100, 15]`.
    pub p: [f64; 3],
    /// Lower bound `u̲` of the auxiliary input. Default (unicycle plant) `(v_r − v_max, ω_r −
    /// ω_max)` (§9.1); `−inf` for a diffdrive plant.
    pub u_min: Option<[f64; 2]>,
    /// Upper bound `ū`. Default (unicycle plant) `(v_r − v_min, ω_r + ω_max)`; `inf` for a
    /// diffdrive plant.
    pub u_max: Option<[f64; 2]>,
    /// Ellipse eigenvalue `a` along the heading \[1/m²\]. Default 1.5625 (0.8 m).
    pub a: f64,
    /// Ellipse eigenvalue `b` across the heading \[1/m²\]. Default 4.0 (0.5 m).
    pub b: f64,
    /// Repulsion gain `η`. Default 0.5.
    pub eta: f64,
    /// Influence level `ρ₀`. Default 1.
    pub rho0: f64,
    /// Guard `ρ_min`. Default 10⁻³.
    pub rho_min: f64,
    /// Attraction gain `ξ`. Default 1.0.
    pub xi: f64,
    /// Goal distance beyond the obstacle `d_f` \[m\]. Default 0.6.
    pub d_f: f64,
    /// Sideways goal offset `d_l` \[m\]. Default 0.45.
    pub d_l: f64,
    /// Smallest goal ellipse distance `ρ_g` (≥ `rho0`). Default 1.05.
    pub rho_g: f64,
    /// PID `K_p` \[1/s\]. Default 4.0.
    pub kp: f64,
    /// PID `K_i` \[1/s²\]. Default 0.2.
    pub ki: f64,
    /// PID `K_d`. Default 0.05.
    pub kd: f64,
    /// PID integral clamp `I_max` \[rad·s\]. Default 0.5.
    pub i_max: f64,
    /// AVOID speed `v_c` \[m/s\] (> 0). Default 0.45.
    pub v_c: f64,
    /// Arrival tolerance `ε_g` \[m\]. Default 0.08.
    pub arrival_tolerance: f64,
    /// AVOID timeout `T_apf,max` \[s\]. Default 15.
    pub avoid_timeout: f64,
    /// Safety radius `r_s` \[m\] (recorded per episode, not enforced). Default 0.30.
    pub safety_radius: f64,
}

impl Default for MpcApfSpec {
    fn default() -> Self {
        let w = MpcWeights::default();
        let s = SupervisorSettings::default();
        Self {
            track_law: TrackLawSpec::default(),
            box_clip: true,
            box_lo: ExplicitProblem::default().box_lo,
            box_hi: ExplicitProblem::default().box_hi,
            v_r: None,
            omega_r: None,
            discretization: DiscretizationSpec::default(),
            horizon: w.horizon,
            q: w.q,
            r: w.r,
            p: w.p,
            u_min: None,
            u_max: None,
            a: s.repulsion.a,
            b: s.repulsion.b,
            eta: s.repulsion.eta,
            rho0: s.repulsion.rho0,
            rho_min: s.repulsion.rho_min,
            xi: s.attraction.xi,
            d_f: s.goal.d_f,
            d_l: s.goal.d_l,
            rho_g: s.goal.rho_g,
            kp: s.pid.kp,
            ki: s.pid.ki,
            kd: s.pid.kd,
            i_max: s.pid.i_max,
            v_c: s.pid.speed,
            arrival_tolerance: s.arrival_tolerance,
            avoid_timeout: s.avoid_timeout,
            safety_radius: s.safety_radius,
        }
    }
}

impl MpcApfSpec {
    /// The supervisor settings.
    pub fn settings(&self) -> SupervisorSettings {
        SupervisorSettings {
            repulsion: EllipseRepulsion {
                a: self.a,
                b: self.b,
                eta: self.eta,
                rho0: self.rho0,
                rho_min: self.rho_min,
            },
            attraction: AttractiveWell { xi: self.xi },
            goal: VirtualGoalSettings { d_f: self.d_f, d_l: self.d_l, rho_g: self.rho_g },
            pid: PidSettings { kp: self.kp, ki: self.ki, kd: self.kd, i_max: self.i_max, speed: self.v_c },
            arrival_tolerance: self.arrival_tolerance,
            avoid_timeout: self.avoid_timeout,
            safety_radius: self.safety_radius,
        }
    }

    /// The MPC weights, horizon and input box for model `(v_r, ω_r)` on `plant` (§9.1 mapping of
    /// the plant's limits when `u_min` / `u_max` are not given).
    pub fn weights(&self, plant: &PlanarPlant, v_r: f64, w_r: f64) -> MpcWeights {
        let inf = f64::INFINITY;
        let (lo, hi) = match plant {
            PlanarPlant::Unicycle(m) => {
                let b = m.bounds;
                ([v_r - b.v_max, w_r - b.omega_max], [v_r - b.v_min, w_r + b.omega_max])
            }
            PlanarPlant::DiffDrive(_) => ([-inf, -inf], [inf, inf]),
        };
        MpcWeights {
            horizon: self.horizon,
            q: self.q,
            r: self.r,
            p: self.p,
            u_min: self.u_min.unwrap_or(lo),
            u_max: self.u_max.unwrap_or(hi),
        }
    }

    /// The online MPC of `track_law = "online"`: the same model, weights and box, linearised at
    /// the reference each sample, the plant's bounds as the physical clip.
    fn online_settings(
        &self,
        plant: &PlanarPlant,
        weights: MpcWeights,
        v_r: f64,
        w_r: f64,
        period: f64,
        discretization: Discretization,
    ) -> MpcSettings {
        let limits = match plant {
            PlanarPlant::Unicycle(m) => m.bounds,
            PlanarPlant::DiffDrive(_) => UnicycleBounds::default(),
        };
        MpcSettings { weights, period, discretization, nominal: [v_r, w_r], limits, ..MpcSettings::default() }
    }

    /// The supervisor for `plant` in the scenario `env`.
    ///
    /// # Errors
    /// [`nonholo::error::Error`] naming the field (as spelt in the file: `v_c` for the AVOID
    /// speed).
    pub fn build(
        &self,
        plant: PlanarPlant,
        env: &ControllerEnv<'_>,
    ) -> nonholo::error::Result<PlanarController> {
        let at0 = env.reference.sample(0.0);
        let v_r = self.v_r.unwrap_or_else(|| at0.speed());
        let w_r = self.omega_r.unwrap_or_else(|| at0.turn_rate());
        let method = match self.discretization {
            DiscretizationSpec::Euler => Discretization::Euler,
            DiscretizationSpec::Zoh => Discretization::ZeroOrderHold,
        };
        let weights = self.weights(&plant, v_r, w_r);
        let law: AnyTrackLaw = match self.track_law {
            TrackLawSpec::Unconstrained => {
                UnconstrainedMpc::new(v_r, w_r, env.dt, method, &weights)?.with_box_clip(self.box_clip).into()
            }
            TrackLawSpec::Online => {
                OnlineTrack::new(self.online_settings(&plant, weights, v_r, w_r, env.dt, method))?.into()
            }
            TrackLawSpec::Explicit => {
                let problem = ExplicitProblem {
                    v_r,
                    w_r,
                    period: env.dt,
                    discretization: method,
                    weights,
                    box_lo: self.box_lo,
                    box_hi: self.box_hi,
                };
                let law =
                    explicit::build(&problem, &BuildSettings::default(), |_| {}).map_err(build_error)?.law;
                ExplicitTrack::new(&law)?.into()
            }
        };
        let obstacles = Obstacles::Field(env.obstacles.clone());
        PlanarController::mpc_apf(plant, law, self.settings(), obstacles).map_err(|e| match e {
            nonholo::error::Error::InvalidParameter { field: "speed", reason } => {
                nonholo::error::Error::InvalidParameter { field: "v_c", reason }
            }
            nonholo::error::Error::NonFinite { field: "speed" } => {
                nonholo::error::Error::NonFinite { field: "v_c" }
            }
            e => e,
        })
    }
}

/// What a controller is built against besides the plant: the scenario's reference, step and
/// obstacles (used by `kind = "mpc_apf"`).
#[derive(Debug, Clone, Copy)]
pub struct ControllerEnv<'a> {
    /// The scenario's reference.
    pub reference: &'a AnyReference<f64>,
    /// The scenario's step `dt` \[s\] (the MPC period).
    pub dt: f64,
    /// The scenario's obstacles.
    pub obstacles: &'a Arc<ObstacleField>,
}

impl ControllerLaw {
    /// The `kind` tag as written in scenario files.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::FeedbackLinearization(_) => "feedback_linearization",
            Self::PidHeading(_) => "pid_heading",
            Self::MpcApf(_) => "mpc_apf",
            Self::TaylorPredictive(_) => "taylor_predictive",
            Self::SphericalFl(_) => "spherical_fl",
        }
    }

    /// The plant family the law is for (`"planar"` or `"spherical"`), for error messages.
    fn family(&self) -> &'static str {
        match self {
            Self::FeedbackLinearization(_) | Self::PidHeading(_) | Self::MpcApf(_) => {
                "a unicycle or diffdrive plant"
            }
            Self::TaylorPredictive(_) | Self::SphericalFl(_) => "model = \"spherical\"",
        }
    }

    /// The core controller for a spherical robot (`cx`: its model, the obstacles, the torque
    /// layer or not).
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] at `path.kind` for a planar law, [`ScenarioError::Core`] at
    /// `path` when the settings do not validate.
    pub(crate) fn build_spherical(
        &self,
        cx: &LawContext<'_>,
        path: &str,
    ) -> Result<SphericalController, ScenarioError> {
        match self {
            Self::TaylorPredictive(s) => s.build(cx, path),
            Self::SphericalFl(s) => s.build(cx, path),
            _ => Err(self.wrong_family(path, "spherical")),
        }
    }

    fn wrong_family(&self, path: &str, plant: &str) -> ScenarioError {
        ScenarioError::invalid(
            format!("{path}.kind"),
            format!("`{}` needs {}, but the plant is `{plant}`", self.kind(), self.family()),
        )
    }

    /// The core controller for `plant` (which it uses as its internal model) in the scenario
    /// `env`.
    ///
    /// # Errors
    /// [`ScenarioError::Core`] at `path` (e.g. `controllers[0]`) when the settings do not validate.
    pub fn build(
        &self,
        plant: PlanarPlant,
        env: &ControllerEnv<'_>,
        path: &str,
    ) -> Result<PlanarController, ScenarioError> {
        let err = ScenarioError::core(path);
        match *self {
            Self::TaylorPredictive(_) | Self::SphericalFl(_) => {
                Err(self.wrong_family(path, plant.info().name))
            }
            Self::FeedbackLinearization(s) => PlanarController::feedback_linearization(
                plant,
                FlSettings { lookahead: s.lookahead, gains: s.gains },
            )
            .map_err(err),
            Self::PidHeading(s) => PlanarController::pid_heading(
                plant,
                PidSettings { kp: s.kp, ki: s.ki, kd: s.kd, i_max: s.i_max, speed: s.speed },
            )
            .map_err(err),
            Self::MpcApf(s) => s.build(plant, env).map_err(err),
        }
    }
}

/// The `[initial]` table: where the robots start.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// One start state per robot, each a row in the plant's state order
    /// ([`PlantSpec::state_names`]; `[x, y, θ]` in m, m, rad for planar robots). Required,
    /// at least one row.
    pub states: Vec<Vec<f64>>,
}

/// An explicit-MPC build failure as the core error naming the field.
fn build_error(e: BuildError) -> nonholo::error::Error {
    use nonholo::error::Error;
    match e {
        // The builder calls the box `box`; the file spells its corners `box_lo` / `box_hi`.
        BuildError::InvalidParameter { field: "box", reason } => {
            Error::InvalidParameter { field: "box_lo", reason }
        }
        BuildError::InvalidParameter { field, reason } => Error::InvalidParameter { field, reason },
        BuildError::Condensed(e) => e.into(),
        BuildError::Oracle { .. } => Error::Singular { what: "explicit MPC build: the QP oracle failed" },
        BuildError::TooManyRegions(_) => Error::Unsupported { what: "explicit MPC build: too many regions" },
    }
}
