//! Controllers as data ([`ControllerSpec`], tagged by `kind`) and the planar controllers as the
//! closed set the engine runs ([`PlanarController`]). The spherical laws are already closed sets
//! in the core ([`SphericalLaw`], [`TorqueCascade`]).

use nonholo::control::{
    Command, Context, Controller, FeedbackLinearization, FlApf, FlApfSettings, FlSettings, PidHeading,
    PidSettings, SphericalFlSettings, SphericalLaw, TaylorSettings, TorqueCascade, TorqueSettings,
    TrackingPoint,
};
use nonholo::error::Result;
use nonholo::math::{SVector, Vector2, Vector3};
use nonholo::models::SphericalKinematic;
use nonholo::potential::TanhRepulsion;
use nonholo_mpc::nmpc::{ModelDefaults, Nmpc, NmpcCascade, NmpcSettings};
use nonholo_mpc::online::{LinearMpc, MpcSettings};
use nonholo_mpc::safety::{SafetyFilter, SafetySettings};
use nonholo_mpc::supervisor::{AnyTrackLaw, MpcApfSettings, Supervisor};
use serde::{Deserialize, Serialize};

use super::plant::{PlanarPlant, PlantSpec, SphericalRobotSpec};

/// A control law and its parameters, tagged by `kind` (`[[controllers]]` entries, a
/// `controller = { … }` of an agent, the spec of a Python controller object). The set of kinds
/// is closed; [`super::registry::CONTROLLERS`] describes each one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(
    clippy::large_enum_variant,
    reason = "plain data, a few per scenario; boxing would only complicate the serde form"
)]
pub enum ControllerSpec {
    /// `kind = "feedback_linearization"`: [`FeedbackLinearization`] of the look-ahead point
    /// (spec `spherical.md` §3.2 on the unicycle).
    FeedbackLinearization(Planar<FlSettings<f64>>),
    /// `kind = "pid_heading"`: [`PidHeading`] pursuit at constant speed (spec `mpc-apf.md` §7).
    PidHeading(Planar<PidSettings<f64>>),
    /// `kind = "fl_apf"`: [`FlApf`], feedback linearisation on the error modified by a
    /// potential field of the sensed obstacles (spec `spherical.md` §5, Eq. 37).
    FlApf(Planar<FlApfSettings>),
    /// `kind = "linear_mpc"`: online [`LinearMpc`] of the tracking error (spec `mpc-apf.md`
    /// §8–§9), its own model and limits.
    LinearMpc(MpcSettings),
    /// `kind = "mpc_apf"`: the MPC + APF [`Supervisor`] (spec `mpc-apf.md` §12) around the
    /// system's obstacles.
    MpcApf(Planar<MpcApfSettings>),
    /// `kind = "nmpc"`: nonlinear MPC with soft obstacle constraints along the horizon
    /// ([`Nmpc`], `docs/nmpc.md`) on its model (default: the plant), sensing the system's
    /// obstacles.
    Nmpc(Planar<NmpcSettings>),
    /// `kind = "safety_filter"`: a control-barrier-function QP ([`SafetyFilter`]) around a
    /// planar controller (`inner = { kind = … }`), sensing the system's obstacles.
    SafetyFilter(SafetyFilterSpec),
    /// `kind = "taylor_predictive"`: the spherical robot's Taylor-series predictive law (spec
    /// `spherical.md` §3.1; the paper's "MPC"), velocity inputs.
    TaylorPredictive(SphericalLawSpec<TaylorSettings<f64>>),
    /// `kind = "spherical_fl"`: the spherical robot's feedback linearisation (spec
    /// `spherical.md` §3.2; the paper's "FLC"), velocity inputs.
    SphericalFl(SphericalLawSpec<SphericalFlSettings<f64>>),
    /// `kind = "spherical_nmpc"`: nonlinear MPC ([`Nmpc`], `docs/nmpc.md`) on the spherical
    /// robot's kinematics `q̇ = S(q) v`, velocity inputs; inside a `torque_cascade` its plan
    /// drives the torque layer ([`NmpcCascade`]).
    SphericalNmpc(SphericalNmpcSpec),
    /// `kind = "torque_cascade"`: the Lyapunov torque layer (spec `spherical.md` §4) around a
    /// spherical law, torque inputs.
    TorqueCascade(TorqueCascadeSpec),
}

/// `kind = "spherical_nmpc"`: the NMPC's settings (flat; the weights and input box default to
/// the spherical model's, [`nonholo_mpc::nmpc::ModelDefaults::spherical`]) and its optional
/// own robot model.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SphericalNmpcSpec {
    /// Horizon, step, weights, bounds, obstacle constraints, solver budget.
    #[serde(flatten)]
    pub settings: NmpcSettings,
    /// The NMPC's own robot model; `None`: the plant's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<SphericalRobotSpec>,
}

/// A planar law's settings (flat) and its optional internal model (`model = { model = … }`;
/// default: the system's plant).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound(serialize = "S: Serialize", deserialize = "S: Deserialize<'de> + Default"))]
pub struct Planar<S> {
    /// The law's settings.
    #[serde(flatten)]
    pub settings: S,
    /// The law's own model of the plant (model-mismatch runs); `None`: the plant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<PlantSpec>,
}

impl<S: Default> Default for Planar<S> {
    fn default() -> Self {
        Self { settings: S::default(), model: None }
    }
}

/// A spherical kinematic law's settings (flat), its obstacle term (spec `spherical.md` §5) and
/// tracked point, and its optional internal model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound(serialize = "S: Serialize", deserialize = "S: Deserialize<'de> + Default"))]
pub struct SphericalLawSpec<S> {
    /// The law's settings.
    #[serde(flatten)]
    pub settings: S,
    /// Add the repulsive field of the system's obstacles to the error (Eq. 37). Default `true`
    /// (no effect without obstacles).
    #[serde(default = "yes")]
    pub avoid_obstacles: bool,
    /// The field's parameters (`eta`, `sigma`; defaults 4 m, 2 1/m).
    #[serde(default)]
    pub repulsion: TanhRepulsion<f64>,
    /// The tracked point (default the centre; `{ kind = "lean_aware", … }` for Model L).
    #[serde(default)]
    pub tracking_point: TrackingPoint<f64>,
    /// The law's own robot model; `None`: the plant's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<SphericalRobotSpec>,
}

fn yes() -> bool {
    true
}

impl<S: Default> Default for SphericalLawSpec<S> {
    fn default() -> Self {
        Self {
            settings: S::default(),
            avoid_obstacles: true,
            repulsion: TanhRepulsion::default(),
            tracking_point: TrackingPoint::default(),
            robot: None,
        }
    }
}

/// `kind = "torque_cascade"`: the torque layer's settings (flat: `gains`, `fd_step`,
/// `tau_max`), the kinematic law it wraps (`law = { kind = "taylor_predictive", … }`) and its
/// optional own robot model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TorqueCascadeSpec {
    /// The kinematic law (`taylor_predictive` or `spherical_fl`).
    pub law: Box<ControllerSpec>,
    /// Gains, finite-difference step, torque clamp.
    #[serde(flatten)]
    pub settings: TorqueSettings<f64>,
    /// The torque layer's own robot model; `None`: the law's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<SphericalRobotSpec>,
}

/// `kind = "safety_filter"`: the filter's settings (flat) and the planar controller it wraps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SafetyFilterSpec {
    /// The wrapped planar controller.
    pub inner: Box<ControllerSpec>,
    /// Look-ahead, gain, radius, margin, weights, box, …
    #[serde(flatten)]
    pub settings: SafetySettings,
}

impl Default for SafetyFilterSpec {
    fn default() -> Self {
        Self {
            inner: Box::new(ControllerSpec::FeedbackLinearization(Planar::default())),
            settings: SafetySettings::default(),
        }
    }
}

impl Default for TorqueCascadeSpec {
    fn default() -> Self {
        Self {
            law: Box::new(ControllerSpec::TaylorPredictive(SphericalLawSpec::default())),
            settings: TorqueSettings::default(),
            robot: None,
        }
    }
}

impl ControllerSpec {
    /// The `kind` tag.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::FeedbackLinearization(_) => "feedback_linearization",
            Self::PidHeading(_) => "pid_heading",
            Self::FlApf(_) => "fl_apf",
            Self::LinearMpc(_) => "linear_mpc",
            Self::MpcApf(_) => "mpc_apf",
            Self::Nmpc(_) => "nmpc",
            Self::SafetyFilter(_) => "safety_filter",
            Self::TaylorPredictive(_) => "taylor_predictive",
            Self::SphericalFl(_) => "spherical_fl",
            Self::SphericalNmpc(_) => "spherical_nmpc",
            Self::TorqueCascade(_) => "torque_cascade",
        }
    }

    /// The kind of the law at the core of the controller: the wrapped law's kind for a
    /// wrapper (a torque cascade of the Taylor law is `"taylor_predictive"`), else
    /// [`ControllerSpec::kind`].
    pub fn law_kind(&self) -> &'static str {
        match self {
            Self::TorqueCascade(c) => c.law.law_kind(),
            Self::SafetyFilter(c) => c.inner.law_kind(),
            other => other.kind(),
        }
    }

    /// The wrappers around the law, outermost first (`["torque_cascade"]`; empty for a plain
    /// law).
    pub fn wrappers(&self) -> Vec<&'static str> {
        match self {
            Self::TorqueCascade(c) => {
                let mut w = vec![self.kind()];
                w.extend(c.law.wrappers());
                w
            }
            Self::SafetyFilter(c) => {
                let mut w = vec![self.kind()];
                w.extend(c.inner.wrappers());
                w
            }
            _ => Vec::new(),
        }
    }

    /// The spec of `kind` with every default, or `None` for an unknown kind.
    pub fn default_of(kind: &str) -> Option<Self> {
        Some(match kind {
            "feedback_linearization" => Self::FeedbackLinearization(Planar::default()),
            "pid_heading" => Self::PidHeading(Planar::default()),
            "fl_apf" => Self::FlApf(Planar::default()),
            "linear_mpc" => Self::LinearMpc(MpcSettings::default()),
            "mpc_apf" => Self::MpcApf(Planar::default()),
            // The NMPC kinds show the weights and box their model's defaults give.
            "nmpc" => Self::Nmpc(Planar {
                settings: NmpcSettings::default().with_model_defaults(&ModelDefaults::planar()),
                model: None,
            }),
            "safety_filter" => Self::SafetyFilter(SafetyFilterSpec::default()),
            "taylor_predictive" => Self::TaylorPredictive(SphericalLawSpec::default()),
            "spherical_fl" => Self::SphericalFl(SphericalLawSpec::default()),
            "spherical_nmpc" => Self::SphericalNmpc(SphericalNmpcSpec {
                settings: NmpcSettings::default().with_model_defaults(&ModelDefaults::spherical(
                    nonholo::models::SphericalParams::<f64>::default().radius,
                )),
                robot: None,
            }),
            "torque_cascade" => Self::TorqueCascade(TorqueCascadeSpec::default()),
            _ => return None,
        })
    }
}

/// A controller for a [`PlanarPlant`]: the planar kinds as one dispatch type.
#[derive(Debug)]
pub enum PlanarController {
    /// [`FeedbackLinearization`] of the look-ahead point.
    FeedbackLinearization(FeedbackLinearization<f64, PlanarPlant>),
    /// [`PidHeading`] pursuit of the reference point.
    PidHeading(PidHeading<f64, PlanarPlant>),
    /// [`FlApf`]: feedback linearisation with a potential field.
    FlApf(FlApf<PlanarPlant>),
    /// Online [`LinearMpc`] (boxed: it holds its solver). Mode codes:
    /// [`nonholo_mpc::online::MODE_QP`], `MODE_POLISHED`, `MODE_FALLBACK`.
    LinearMpc(Box<LinearMpc>),
    /// The MPC + APF [`Supervisor`] (boxed). Mode codes: see [`Supervisor`].
    MpcApf(Box<Supervisor<AnyTrackLaw, PlanarPlant>>),
    /// Nonlinear MPC (boxed: it holds its solver and plan). Mode codes:
    /// [`nonholo_mpc::nmpc::MODE_PLAN`], `MODE_FALLBACK`.
    Nmpc(Box<Nmpc<PlanarPlant, 3, 2>>),
    /// A CBF [`SafetyFilter`] around a planar controller. Mode codes:
    /// [`nonholo_mpc::safety::MODE_PASS`], `MODE_FILTERED`.
    SafetyFilter(Box<SafetyFilter<PlanarController>>),
}

/// Dispatches `$body` with `$c` bound to the variant's controller.
macro_rules! dispatch {
    ($self:expr, |$c:ident| $body:expr) => {
        match $self {
            PlanarController::FeedbackLinearization($c) => $body,
            PlanarController::PidHeading($c) => $body,
            PlanarController::FlApf($c) => $body,
            PlanarController::LinearMpc($c) => $body,
            PlanarController::MpcApf($c) => $body,
            PlanarController::Nmpc($c) => $body,
            PlanarController::SafetyFilter($c) => $body,
        }
    };
}

impl PlanarController {
    /// The `kind` of the controller.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::FeedbackLinearization(_) => "feedback_linearization",
            Self::PidHeading(_) => "pid_heading",
            Self::FlApf(_) => "fl_apf",
            Self::LinearMpc(_) => "linear_mpc",
            Self::MpcApf(_) => "mpc_apf",
            Self::Nmpc(_) => "nmpc",
            Self::SafetyFilter(_) => "safety_filter",
        }
    }
}

impl Controller<f64, 3, 2> for PlanarController {
    #[inline]
    fn control(&mut self, ctx: &Context<'_, f64, 3>) -> Result<Command<f64, 2>> {
        dispatch!(self, |c| c.control(ctx))
    }

    fn reset(&mut self) {
        dispatch!(self, |c| c.reset())
    }

    #[inline]
    fn mode(&self) -> u8 {
        dispatch!(self, |c| c.mode())
    }

    fn is_memoryless(&self) -> bool {
        dispatch!(self, |c| c.is_memoryless())
    }

    #[inline]
    fn tracked_point(&self, x: &Vector3<f64>) -> Vector2<f64> {
        dispatch!(self, |c| c.tracked_point(x))
    }
}

/// A controller for the spherical robot's velocity inputs: a kinematic law of the paper or the
/// NMPC.
#[derive(Debug)]
#[allow(
    clippy::large_enum_variant,
    reason = "the paper's laws are the common case, stepped by value; the NMPC is boxed"
)]
pub enum SphericalVelocityController {
    /// `taylor_predictive` / `spherical_fl`.
    Law(SphericalLaw<f64>),
    /// `spherical_nmpc` (boxed: it holds its solver and plan).
    Nmpc(Box<Nmpc<SphericalKinematic<f64>, 5, 2>>),
}

/// A controller for the spherical robot's torque inputs: the torque cascade around a paper's
/// law or around the NMPC.
#[derive(Debug)]
#[allow(
    clippy::large_enum_variant,
    reason = "the paper's cascades are the common case, stepped by value; the NMPC is boxed"
)]
pub enum SphericalTorqueController {
    /// The cascade of `taylor_predictive` / `spherical_fl` (spec §4).
    Cascade(TorqueCascade<SphericalLaw<f64>>),
    /// The cascade of `spherical_nmpc` (boxed).
    Nmpc(Box<NmpcCascade>),
}

/// Implements [`Controller`] for a two-variant spherical dispatch type.
macro_rules! spherical_dispatch {
    ($ty:ident, $nx:literal, $a:ident, $b:ident) => {
        impl Controller<f64, $nx, 2> for $ty {
            #[inline]
            fn control(&mut self, ctx: &Context<'_, f64, $nx>) -> Result<Command<f64, 2>> {
                match self {
                    Self::$a(c) => c.control(ctx),
                    Self::$b(c) => c.control(ctx),
                }
            }

            fn reset(&mut self) {
                match self {
                    Self::$a(c) => c.reset(),
                    Self::$b(c) => c.reset(),
                }
            }

            #[inline]
            fn mode(&self) -> u8 {
                match self {
                    Self::$a(c) => c.mode(),
                    Self::$b(c) => c.mode(),
                }
            }

            fn is_memoryless(&self) -> bool {
                match self {
                    Self::$a(c) => c.is_memoryless(),
                    Self::$b(c) => c.is_memoryless(),
                }
            }

            #[inline]
            fn tracked_point(&self, x: &SVector<f64, $nx>) -> Vector2<f64> {
                match self {
                    Self::$a(c) => c.tracked_point(x),
                    Self::$b(c) => c.tracked_point(x),
                }
            }
        }
    };
}

spherical_dispatch!(SphericalVelocityController, 5, Law, Nmpc);
spherical_dispatch!(SphericalTorqueController, 7, Cascade, Nmpc);
