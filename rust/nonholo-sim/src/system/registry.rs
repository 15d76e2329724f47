//! The registry: the one place that knows the closed set of plants and controllers. It
//! describes every kind ([`CONTROLLERS`], [`PLANTS`]: summary, the plants it drives, its mode
//! names), turns a [`ControllerSpec`] into what builds one controller per robot (a factory:
//! the expensive, immutable parts — an explicit-MPC table — are settled once, each robot gets
//! fresh memory), composes wrappers (the torque cascade around a kinematic law) and chooses
//! the lane kernel of a system explicitly.
//!
//! A new law costs its own file in the core, a variant of [`ControllerSpec`], an entry here
//! (its [`ControllerKind`] and its arm of `factory`) and its tests.

use std::sync::Arc;

use nonholo::control::{
    Avoidance, FeedbackLinearization, FlApf, PidHeading, SphericalFl, SphericalLaw, TaylorPredictive,
    TorqueCascade, TorqueSettings, TrackingPoint,
};
use nonholo::error::Result as CoreResult;
use nonholo::integrate::Integrator;
use nonholo::models::{SphericalKinematic, SphericalRobot};
use nonholo::obstacles::ObstacleField;
use nonholo::potential::TanhRepulsion;
use nonholo::reference::Reference;
use nonholo_mpc::nmpc::{Nmpc, NmpcCascade, NmpcSettings};
use nonholo_mpc::online::{LinearMpc, MpcSettings};
use nonholo_mpc::safety::{SafetyFilter, SafetySettings};
use nonholo_mpc::supervisor::{Obstacles, Supervisor, SupervisorSettings, TrackPrototype};

use super::build::BuiltController;
use super::controller::{
    ControllerSpec, Planar, PlanarController, SphericalLawSpec, SphericalNmpcSpec, SphericalTorqueController,
    SphericalVelocityController,
};
use super::error::{join, SpecError};
use super::plant::{BuiltPlant, PlanarPlant, PlantSpec, SphericalPlant, SphericalRobotSpec};
use crate::engine::{LaneKernel, PlanarLanes, SphericalLanes};

/// Which plants a controller kind drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drives {
    /// Unicycles and differential drives (`[x, y, θ]`, inputs `[v, ω]`).
    Planar,
    /// The spherical robot with velocity inputs (`inputs = "velocity"`).
    SphericalVelocity,
    /// The spherical robot with torque inputs (`inputs = "torque"`).
    SphericalTorque,
}

impl Drives {
    /// How a scenario file asks for such a plant (for error messages).
    pub fn plant_text(self) -> &'static str {
        match self {
            Self::Planar => "model = \"unicycle\" or \"diffdrive\"",
            Self::SphericalVelocity => "model = \"spherical\" with inputs = \"velocity\"",
            Self::SphericalTorque => "model = \"spherical\" with inputs = \"torque\"",
        }
    }
}

/// A controller kind as the reports and the bindings see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerKind {
    /// The `kind` tag.
    pub kind: &'static str,
    /// One line: what the law is, and its spec section.
    pub summary: &'static str,
    /// The plants it drives.
    pub drives: Drives,
    /// The name of each mode code ([`nonholo::control::Controller::mode`]), by code.
    pub modes: &'static [&'static str],
    /// Its state carries over between steps (so it cannot be evaluated inside every RK stage).
    pub has_memory: bool,
}

const REPULSION_MODES: &[&str] = &["no repulsion", "repulsion active"];

/// Every controller kind.
pub const CONTROLLERS: &[ControllerKind] = &[
    ControllerKind {
        kind: "feedback_linearization",
        summary: "feedback linearisation of the look-ahead point (spherical.md §3.2 on the unicycle)",
        drives: Drives::Planar,
        modes: &["law"],
        has_memory: false,
    },
    ControllerKind {
        kind: "pid_heading",
        summary: "PID heading pursuit of the reference point at constant speed (mpc-apf.md §7)",
        drives: Drives::Planar,
        modes: &["law"],
        has_memory: true,
    },
    ControllerKind {
        kind: "fl_apf",
        summary:
            "feedback linearisation with a tanh or FIRAS potential field of the obstacles (spherical.md §5)",
        drives: Drives::Planar,
        modes: REPULSION_MODES,
        has_memory: false,
    },
    ControllerKind {
        kind: "linear_mpc",
        summary: "online linear MPC of the tracking error on clarabel, polished (mpc-apf.md §8-§9)",
        drives: Drives::Planar,
        modes: &["QP (clarabel)", "QP polished (exact)", "fallback"],
        has_memory: true,
    },
    ControllerKind {
        kind: "mpc_apf",
        summary: "MPC tracking switched to an APF heading loop toward a virtual goal (mpc-apf.md §12)",
        drives: Drives::Planar,
        modes: &["TRACK explicit", "TRACK fallback QP", "AVOID", "TRACK online QP", "TRACK unconstrained"],
        has_memory: true,
    },
    ControllerKind {
        kind: "nmpc",
        summary: "nonlinear MPC: SQP with soft obstacle constraints along the horizon (docs/nmpc.md)",
        drives: Drives::Planar,
        modes: &["plan", "fallback"],
        has_memory: true,
    },
    ControllerKind {
        kind: "safety_filter",
        summary: "a control-barrier-function QP around a planar controller (docs/nmpc.md)",
        drives: Drives::Planar,
        modes: &["pass", "filtered"],
        has_memory: false,
    },
    ControllerKind {
        kind: "taylor_predictive",
        summary: "the spherical robot's Taylor-series predictive law, the paper's MPC (spherical.md §3.1)",
        drives: Drives::SphericalVelocity,
        modes: REPULSION_MODES,
        has_memory: false,
    },
    ControllerKind {
        kind: "spherical_fl",
        summary: "the spherical robot's feedback linearisation, the paper's FLC (spherical.md §3.2)",
        drives: Drives::SphericalVelocity,
        modes: REPULSION_MODES,
        has_memory: false,
    },
    ControllerKind {
        kind: "spherical_nmpc",
        summary: "nonlinear MPC on the spherical robot's kinematics, obstacle constraints along the horizon (docs/nmpc.md)",
        drives: Drives::SphericalVelocity,
        modes: &["plan", "fallback"],
        has_memory: true,
    },
    ControllerKind {
        kind: "torque_cascade",
        summary: "the Lyapunov torque layer around a spherical kinematic law (spherical.md §4)",
        drives: Drives::SphericalTorque,
        modes: REPULSION_MODES,
        has_memory: false,
    },
];

/// A plant model as the reports and the bindings see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantKind {
    /// The `model` tag.
    pub model: &'static str,
    /// One line: what it is.
    pub summary: &'static str,
}

/// Every plant model.
pub const PLANTS: &[PlantKind] = &[
    PlantKind {
        model: "unicycle", summary: "unicycle kinematics with box bounds on (v, ω) (mpc-apf.md §2)"
    },
    PlantKind {
        model: "diffdrive",
        summary: "differential drive: a unicycle driven by two wheel speeds (formation.md §2)",
    },
    PlantKind {
        model: "spherical",
        summary: "pendulum-driven spherical robot, Model O or L, velocity or torque inputs (spherical.md §2)",
    },
];

/// The description of `kind`, if it is one.
pub fn controller_kind(kind: &str) -> Option<&'static ControllerKind> {
    CONTROLLERS.iter().find(|k| k.kind == kind)
}

/// What a plant of this build drives, as a [`Drives`].
pub fn drives_of(plant: &BuiltPlant) -> Drives {
    match plant {
        BuiltPlant::Planar(_) => Drives::Planar,
        BuiltPlant::Spherical(SphericalPlant::Kinematic(_)) => Drives::SphericalVelocity,
        BuiltPlant::Spherical(SphericalPlant::Dynamic(_)) => Drives::SphericalTorque,
    }
}

/// What a controller is built against besides its spec.
pub(crate) struct BuildCx<'a> {
    /// The system's plant (the default internal model).
    pub(crate) plant: &'a BuiltPlant,
    /// The agent's reference (the MPC + APF operating point).
    pub(crate) reference: &'a dyn Reference<f64>,
    /// The step (the MPC period).
    pub(crate) dt: f64,
    /// The system's obstacles.
    pub(crate) obstacles: &'a Arc<ObstacleField>,
    /// The robot disc radius.
    pub(crate) robot_radius: f64,
}

/// What builds one controller per robot from one spec, by plant family.
#[derive(Debug)]
#[allow(
    clippy::large_enum_variant,
    reason = "one factory per controller of a run, copied from per robot; no box on that path"
)]
pub(crate) enum Factory {
    /// Planar controllers.
    Planar(PlanarFactory),
    /// A kinematic spherical law (a plain value: copied per robot).
    Kinematic(SphericalLaw<f64>),
    /// A torque cascade (a plain value: copied per robot).
    Torque(TorqueCascade<SphericalLaw<f64>>),
    /// The spherical NMPC: its robot and settings (each robot builds its solver).
    KinematicNmpc(Box<(SphericalRobot<f64>, NmpcSettings)>),
    /// The torque cascade of the spherical NMPC.
    TorqueNmpc(Box<TorqueNmpcParts>),
}

/// What builds the torque cascade of a spherical NMPC per robot.
#[derive(Debug)]
pub(crate) struct TorqueNmpcParts {
    /// The NMPC's robot model.
    law_robot: SphericalRobot<f64>,
    /// The NMPC's settings.
    nmpc: NmpcSettings,
    /// The torque layer's robot model.
    torque_robot: SphericalRobot<f64>,
    /// The torque layer's settings.
    torque: TorqueSettings<f64>,
}

/// What builds a planar controller per robot.
#[derive(Debug)]
pub(crate) enum PlanarFactory {
    /// A plain value, copied per robot.
    Fl(FeedbackLinearization<f64, PlanarPlant>),
    /// A plain value, copied per robot (fresh integral).
    Pid(PidHeading<f64, PlanarPlant>),
    /// A plain value, copied per robot.
    FlApf(FlApf<PlanarPlant>),
    /// Each robot builds its solver.
    LinearMpc(Box<MpcSettings>),
    /// The TRACK law's shared part; each robot gets its own supervisor.
    MpcApf(Box<MpcApfParts>),
    /// The model and settings; each robot builds its solver.
    Nmpc(Box<(PlanarPlant, NmpcSettings)>),
    /// The inner controller's factory and the filter's settings.
    SafetyFilter(Box<(PlanarFactory, SafetySettings)>),
}

/// The parts of an MPC + APF supervisor shared by every robot.
#[derive(Debug)]
pub(crate) struct MpcApfParts {
    track: TrackPrototype,
    model: PlanarPlant,
    settings: SupervisorSettings,
    obstacles: Arc<ObstacleField>,
}

impl PlanarFactory {
    /// A fresh controller.
    fn make(&self) -> CoreResult<PlanarController> {
        Ok(match self {
            Self::Fl(c) => PlanarController::FeedbackLinearization(c.clone()),
            Self::Pid(c) => PlanarController::PidHeading(c.clone()),
            Self::FlApf(c) => PlanarController::FlApf(c.clone()),
            Self::LinearMpc(s) => PlanarController::LinearMpc(Box::new(LinearMpc::new((**s).clone())?)),
            Self::MpcApf(p) => PlanarController::MpcApf(Box::new(Supervisor::new(
                p.track.instance()?,
                p.model,
                p.settings,
                Obstacles::Field(p.obstacles.clone()),
            )?)),
            Self::Nmpc(p) => PlanarController::Nmpc(Box::new(Nmpc::new(p.0, p.1.clone())?)),
            Self::SafetyFilter(p) => {
                PlanarController::SafetyFilter(Box::new(SafetyFilter::new(p.0.make()?, p.1.clone())?))
            }
        })
    }
}

impl Factory {
    /// A fresh controller.
    pub(crate) fn make(&self) -> CoreResult<BuiltController> {
        Ok(match self {
            Self::Planar(f) => BuiltController::Planar(f.make()?),
            Self::Kinematic(l) => BuiltController::Kinematic(SphericalVelocityController::Law(l.clone())),
            Self::Torque(c) => BuiltController::Torque(SphericalTorqueController::Cascade(c.clone())),
            Self::KinematicNmpc(p) => BuiltController::Kinematic(SphericalVelocityController::Nmpc(
                Box::new(Nmpc::new(SphericalKinematic::new(p.0), p.1.clone())?),
            )),
            Self::TorqueNmpc(p) => BuiltController::Torque(SphericalTorqueController::Nmpc(Box::new(
                NmpcCascade::new(p.law_robot, p.nmpc.clone(), p.torque_robot, p.torque)?,
            ))),
        })
    }
}

/// The factory of `spec` for the system `cx`; errors name their field under `path` (the
/// controller's table, e.g. `controllers[1]`).
///
/// # Errors
/// [`SpecError::Invalid`] at `path.kind` when the kind does not drive the plant,
/// [`SpecError::Core`] under `path` when a setting does not validate.
pub(crate) fn factory(spec: &ControllerSpec, cx: &BuildCx<'_>, path: &str) -> Result<Factory, SpecError> {
    let core = SpecError::core(path);
    let drives = drives_of(cx.plant);
    let info = controller_kind(spec.kind()).map(|k| k.drives);
    if info != Some(drives) {
        let needs = info.map_or("another plant", Drives::plant_text);
        let hint = if info == Some(Drives::SphericalVelocity) && drives == Drives::SphericalTorque {
            format!(
                " (wrap it for torque inputs: kind = \"torque_cascade\", law = {{ kind = \"{}\" }})",
                spec.kind()
            )
        } else {
            String::new()
        };
        return Err(SpecError::invalid(
            join(path, "kind"),
            format!("`{}` needs {needs}, but the plant is {}{hint}", spec.kind(), drives.plant_text()),
        ));
    }
    Ok(match spec {
        ControllerSpec::FeedbackLinearization(s) => {
            let model = planar_model(s, cx, path)?;
            Factory::Planar(PlanarFactory::Fl(FeedbackLinearization::new(model, s.settings).map_err(core)?))
        }
        ControllerSpec::PidHeading(s) => {
            let model = planar_model(s, cx, path)?;
            Factory::Planar(PlanarFactory::Pid(PidHeading::new(model, s.settings).map_err(core)?))
        }
        ControllerSpec::FlApf(s) => {
            let model = planar_model(s, cx, path)?;
            s.settings.potential.validate().map_err(SpecError::core(&join(path, "potential")))?;
            Factory::Planar(PlanarFactory::FlApf(
                FlApf::new(model, s.settings, cx.robot_radius).map_err(core)?,
            ))
        }
        ControllerSpec::LinearMpc(s) => {
            s.validate().map_err(&core)?;
            // Build one to surface solver errors at construction.
            LinearMpc::new(s.clone()).map_err(&core)?;
            Factory::Planar(PlanarFactory::LinearMpc(Box::new(s.clone())))
        }
        ControllerSpec::MpcApf(s) => {
            let model = planar_model(s, cx, path)?;
            check_supervisor_parts(&s.settings.supervisor, path)?;
            let track = s.settings.prepare(&model.limits(), cx.reference, cx.dt).map_err(&core)?;
            let parts = MpcApfParts {
                track,
                model,
                settings: s.settings.supervisor,
                obstacles: cx.obstacles.clone(),
            };
            let factory = PlanarFactory::MpcApf(Box::new(parts));
            // Build one now: a setting the supervisor refuses is an error of the spec.
            factory.make().map_err(core)?;
            Factory::Planar(factory)
        }
        ControllerSpec::Nmpc(s) => {
            let model = planar_model(s, cx, path)?;
            let factory = PlanarFactory::Nmpc(Box::new((model, s.settings.clone())));
            // Build one now: settings the solver refuses are an error of the spec.
            factory.make().map_err(core)?;
            Factory::Planar(factory)
        }
        ControllerSpec::SafetyFilter(s) => {
            let ipath = join(path, "inner");
            let Factory::Planar(inner) = factory(&s.inner, cx, &ipath)? else {
                return Err(SpecError::invalid(
                    join(&ipath, "kind"),
                    "a safety filter wraps a planar controller",
                ));
            };
            let factory = PlanarFactory::SafetyFilter(Box::new((inner, s.settings.clone())));
            factory.make().map_err(core)?;
            Factory::Planar(factory)
        }
        ControllerSpec::TaylorPredictive(_) | ControllerSpec::SphericalFl(_) => {
            Factory::Kinematic(spherical_law(spec, cx, path)?)
        }
        ControllerSpec::SphericalNmpc(s) => {
            let factory = Factory::KinematicNmpc(Box::new((nmpc_robot(s, cx, path)?, s.settings.clone())));
            // Build one now: settings the solver refuses are an error of the spec.
            factory.make().map_err(core)?;
            factory
        }
        ControllerSpec::TorqueCascade(s) => {
            let lpath = join(path, "law");
            let law = match &*s.law {
                l @ (ControllerSpec::TaylorPredictive(_) | ControllerSpec::SphericalFl(_)) => {
                    spherical_law(l, cx, &lpath)?
                }
                ControllerSpec::SphericalNmpc(n) => {
                    let law_robot = nmpc_robot(n, cx, &lpath)?;
                    let torque_robot = match &s.robot {
                        Some(r) => r.build().map_err(SpecError::core(&join(path, "robot")))?,
                        None => law_robot,
                    };
                    s.settings.validate().map_err(&core)?;
                    let parts =
                        TorqueNmpcParts { law_robot, nmpc: n.settings.clone(), torque_robot, torque: s.settings };
                    let factory = Factory::TorqueNmpc(Box::new(parts));
                    factory.make().map_err(SpecError::core(&lpath))?;
                    return Ok(factory);
                }
                other => {
                    return Err(SpecError::invalid(
                        join(&lpath, "kind"),
                        format!(
                            "a torque cascade wraps `taylor_predictive`, `spherical_fl` or `spherical_nmpc`, got `{}`",
                            other.kind()
                        ),
                    ))
                }
            };
            let mut cascade = TorqueCascade::new(law, s.settings).map_err(core)?;
            if let Some(r) = &s.robot {
                cascade = cascade.with_robot(r.build().map_err(SpecError::core(&join(path, "robot")))?);
            }
            Factory::Torque(cascade)
        }
    })
}

/// The nested tables of the supervisor's settings, each under its own path
/// (`controllers[0].repulsion.eta`); the flat fields are checked by the supervisor itself.
fn check_supervisor_parts(s: &SupervisorSettings, path: &str) -> Result<(), SpecError> {
    let at = |table: &str| join(path, table);
    s.repulsion.validate().map_err(SpecError::core(&at("repulsion")))?;
    s.attraction.validate().map_err(SpecError::core(&at("attraction")))?;
    s.goal.validate().map_err(SpecError::core(&at("goal")))?;
    s.pid.validate().map_err(SpecError::core(&at("pid")))?;
    nonholo::error::check_positive("speed", s.pid.speed).map_err(SpecError::core(&at("pid")))?;
    if s.goal.rho_g < s.repulsion.rho0 {
        return Err(SpecError::invalid(
            join(&at("goal"), "rho_g"),
            "must be >= rho0 (the goal must lie outside the repulsive ellipse)",
        ));
    }
    Ok(())
}

/// A planar law's internal model: its own `model`, else the plant.
fn planar_model<S>(spec: &Planar<S>, cx: &BuildCx<'_>, path: &str) -> Result<PlanarPlant, SpecError> {
    let own = match &spec.model {
        None => *cx.plant,
        Some(m) => m.build().map_err(SpecError::core(&join(path, "model")))?,
    };
    match own {
        BuiltPlant::Planar(p) => Ok(p),
        BuiltPlant::Spherical(_) => Err(SpecError::invalid(
            join(path, "model.model"),
            "a planar law's model must be \"unicycle\" or \"diffdrive\"",
        )),
    }
}

/// A spherical kinematic law (`taylor_predictive` or `spherical_fl`) with its robot, obstacle
/// term and tracked point: the one assembly both laws share.
fn spherical_law(
    spec: &ControllerSpec,
    cx: &BuildCx<'_>,
    path: &str,
) -> Result<SphericalLaw<f64>, SpecError> {
    let core = SpecError::core(path);
    let law = match spec {
        ControllerSpec::TaylorPredictive(s) => {
            let robot = spherical_robot(s, cx, path)?;
            SphericalLaw::Taylor(TaylorPredictive::new(robot, s.settings).map_err(core)?)
        }
        ControllerSpec::SphericalFl(s) => {
            let robot = spherical_robot(s, cx, path)?;
            SphericalLaw::Fl(SphericalFl::new(robot, s.settings).map_err(core)?)
        }
        _ => unreachable!("spherical_law is called for the spherical kinematic laws"),
    };
    let (avoid, repulsion, point) = match spec {
        ControllerSpec::TaylorPredictive(s) => (s.avoid_obstacles, s.repulsion, s.tracking_point),
        ControllerSpec::SphericalFl(s) => (s.avoid_obstacles, s.repulsion, s.tracking_point),
        _ => unreachable!(),
    };
    finish_spherical(law, avoid, repulsion, point, cx, path)
}

/// The spherical NMPC's robot: its own `robot`, else the plant's.
fn nmpc_robot(
    spec: &SphericalNmpcSpec,
    cx: &BuildCx<'_>,
    path: &str,
) -> Result<SphericalRobot<f64>, SpecError> {
    robot_or_plant(spec.robot.as_ref(), cx, path)
}

/// A law's own `robot` (errors under `path.robot`), else the plant's.
fn robot_or_plant(
    own: Option<&SphericalRobotSpec>,
    cx: &BuildCx<'_>,
    path: &str,
) -> Result<SphericalRobot<f64>, SpecError> {
    match (own, cx.plant) {
        (Some(r), _) => r.build().map_err(SpecError::core(&join(path, "robot"))),
        (None, BuiltPlant::Spherical(p)) => Ok(*p.robot()),
        (None, BuiltPlant::Planar(_)) => unreachable!("the kind check admits spherical plants only"),
    }
}

/// The law's robot: its own `robot`, else the plant's.
fn spherical_robot<S>(
    spec: &SphericalLawSpec<S>,
    cx: &BuildCx<'_>,
    path: &str,
) -> Result<SphericalRobot<f64>, SpecError> {
    robot_or_plant(spec.robot.as_ref(), cx, path)
}

/// Adds the obstacle term (the system's obstacles, when `avoid`) and the tracked point.
fn finish_spherical(
    law: SphericalLaw<f64>,
    avoid: bool,
    repulsion: TanhRepulsion<f64>,
    point: TrackingPoint<f64>,
    cx: &BuildCx<'_>,
    path: &str,
) -> Result<SphericalLaw<f64>, SpecError> {
    let avoidance = if avoid && !cx.obstacles.is_empty() {
        Some(
            Avoidance::new(cx.obstacles.clone(), cx.robot_radius)
                .and_then(|a| a.with_repulsion(repulsion))
                .map_err(SpecError::core(&join(path, "repulsion")))?,
        )
    } else {
        repulsion.validate().map_err(SpecError::core(&join(path, "repulsion")))?;
        None
    };
    let point_path = join(path, "tracking_point");
    let point_err = SpecError::core(&point_path);
    Ok(match law {
        SphericalLaw::Taylor(l) => {
            let l = l.with_tracking_point(point).map_err(point_err)?;
            SphericalLaw::Taylor(match avoidance {
                Some(a) => l.with_avoidance(a),
                None => l,
            })
        }
        SphericalLaw::Fl(l) => {
            let l = l.with_tracking_point(point).map_err(point_err)?;
            SphericalLaw::Fl(match avoidance {
                Some(a) => l.with_avoidance(a),
                None => l,
            })
        }
    })
}

/// The lane kernel for a system of one agent per environment running `factory` on `plant`
/// with `integrator` in a world with `obstacles`, when the combination has one: planar plants
/// under feedback linearisation or FL + APF (static circles only), Model O's torque plant under
/// its torque cascade without obstacles. Every other combination runs the scalar step; wrappers
/// (a future safety filter) choose here whether their inner law's kernel still applies.
pub(crate) fn kernel_for(
    plant: &BuiltPlant,
    factory: &Factory,
    integrator: Integrator,
    obstacles: Option<&ObstacleField>,
) -> Option<LaneKernel> {
    match (plant, factory) {
        (BuiltPlant::Planar(p), Factory::Planar(PlanarFactory::Fl(fl))) => {
            PlanarLanes::new(*p, fl.clone(), None, obstacles, integrator)
                .map(|k| LaneKernel::Planar(Box::new(k)))
        }
        (BuiltPlant::Planar(p), Factory::Planar(PlanarFactory::FlApf(law))) => {
            let potential = Some((*law.potential(), law.robot_radius()));
            PlanarLanes::new(*p, law.fl().clone(), potential, obstacles, integrator)
                .map(|k| LaneKernel::Planar(Box::new(k)))
        }
        (BuiltPlant::Spherical(SphericalPlant::Dynamic(p)), Factory::Torque(cascade))
            if obstacles.is_none() =>
        {
            SphericalLanes::new(*p, cascade, integrator).map(|k| LaneKernel::Spherical(Box::new(k)))
        }
        _ => None,
    }
}

/// The spec of a planar plant (for a planar law's `model`).
pub fn planar_spec(plant: &PlanarPlant) -> PlantSpec {
    PlantSpec::of(&BuiltPlant::Planar(*plant))
}

/// The spec of a spherical robot (for a law's `robot`).
pub fn robot_spec(robot: &SphericalRobot<f64>) -> SphericalRobotSpec {
    SphericalRobotSpec::of(robot)
}
