//! The spherical robot's laws (spec `spherical.md` §3–§5): `TaylorPredictive` (the paper's
//! "MPC"), `SphericalFl` (the paper's "FLC") and the torque layer `TorqueCascade`, thin
//! builders of their [`ControllerSpec`]; `control()` evaluates the registry's controller among
//! the given obstacles.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use nonholo::control::{Controller, SphericalLaw, TorqueCascade};
use nonholo::error::Error;
use nonholo::math::Vector2;
use nonholo::models::SphericalDynamic;
use nonholo::reference::AnyReference;
use nonholo_sim::system::{
    BuiltController, ControllerSpec, PlantSpec, SphericalInputs, SphericalRobotSpec, SphericalSpec,
    SphericalTorqueController, SphericalVelocityController, TorqueCascadeSpec,
};

use crate::convert::{detached, finite, positive, rows, rows_out, type_name, F64Array, Rows};
use crate::errors::{ParameterError, SolverError, UnsupportedError};
use crate::evaluate::{any_reference, build, command_out, control_rows, World};
use crate::references::extract_reference;
use crate::spec::{from_kwargs, spec_class, PySpec};
use crate::spherical_model::{extract_robot, PySphericalRobot};

/// A core error raised for row `i` of a batch argument `name` (the class follows
/// [`crate::errors::core_err`]; the message names the row).
fn row_err(e: Error, name: &str, i: usize, batched: bool) -> PyErr {
    let at = if batched { format!("`{name}[{i}]`") } else { format!("`{name}`") };
    let msg = format!("{at}: {e}");
    match e {
        Error::InvalidParameter { .. } | Error::NonFinite { .. } => ParameterError::new_err(msg),
        Error::Unsupported { .. } => UnsupportedError::new_err(msg),
        Error::Singular { .. } => SolverError::new_err(msg),
    }
}

/// The plant a law is evaluated on: the robot with `inputs`.
fn plant_of(robot: SphericalRobotSpec, inputs: SphericalInputs) -> PlantSpec {
    PlantSpec::Spherical(SphericalSpec { robot, inputs, tau_max: f64::INFINITY })
}

/// The robot of a kinematic law spec (none set: Model O with the defaults).
fn law_robot(spec: &ControllerSpec) -> SphericalRobotSpec {
    match spec {
        ControllerSpec::TaylorPredictive(s) => s.robot,
        ControllerSpec::SphericalFl(s) => s.robot,
        ControllerSpec::SphericalNmpc(s) => s.robot,
        ControllerSpec::TorqueCascade(c) => c.robot.or_else(|| Some(law_robot(&c.law))),
        _ => None,
    }
    .unwrap_or_default()
}

/// `tracking_point="lean_aware"` / `"centre"` as the tagged table the spec reads; a dict of
/// parameters without `kind` is the lean-aware point's (the only one with parameters).
fn tracking_point_shorthand(settings: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
    if let Some(s) = settings {
        if let Some(tp) = s.get_item("tracking_point")? {
            if let Ok(name) = tp.cast::<PyString>() {
                let kind = match name.to_cow()?.as_ref() {
                    "center" => "centre".to_owned(),
                    other => other.to_owned(),
                };
                let d = PyDict::new(s.py());
                d.set_item("kind", kind)?;
                s.set_item("tracking_point", d)?;
            } else if let Ok(params) = tp.cast::<PyDict>() {
                if !params.contains("kind")? {
                    let d = params.copy()?;
                    d.set_item("kind", "lean_aware")?;
                    s.set_item("tracking_point", d)?;
                }
            }
        }
    }
    Ok(())
}

/// The registry's kinematic law of `spec` among `world`.
fn kinematic(spec: &ControllerSpec, world: &World, what: &str) -> PyResult<SphericalLaw<f64>> {
    let plant = plant_of(law_robot(spec), SphericalInputs::Velocity);
    match build(plant, spec, any_reference(), 0.01, world, what)? {
        BuiltController::Kinematic(SphericalVelocityController::Law(l)) => Ok(l),
        _ => Err(UnsupportedError::new_err(format!("{what}: not a kinematic law"))),
    }
}

/// The registry's torque controller of `spec` among `world` (a cascade of a paper's law or of
/// the NMPC).
fn torque_controller(
    spec: &ControllerSpec,
    world: &World,
    what: &str,
) -> PyResult<SphericalTorqueController> {
    let plant = plant_of(law_robot(spec), SphericalInputs::Torque);
    match build(plant, spec, any_reference(), 0.01, world, what)? {
        BuiltController::Torque(c) => Ok(c),
        _ => Err(UnsupportedError::new_err(format!("{what}: not a torque cascade"))),
    }
}

/// The registry's torque cascade of a paper's law of `spec` among `world` (evaluated by hand:
/// a cascade of the NMPC keeps memory, it runs in a simulation).
fn cascade(spec: &ControllerSpec, world: &World, what: &str) -> PyResult<TorqueCascade<SphericalLaw<f64>>> {
    match torque_controller(spec, world, what)? {
        SphericalTorqueController::Cascade(c) => Ok(c),
        SphericalTorqueController::Nmpc(_) => Err(UnsupportedError::new_err(format!(
            "{what}: a cascade of SphericalNmpc keeps memory (its plan); run it in simulate, BatchSim or System"
        ))),
    }
}

/// The registry's spherical NMPC of `spec` among `world` for `reference` and `dt`.
fn spherical_nmpc(
    spec: &ControllerSpec,
    world: &World,
    reference: Option<AnyReference<f64>>,
    dt: f64,
    what: &str,
) -> PyResult<SphericalVelocityController> {
    let plant = plant_of(law_robot(spec), SphericalInputs::Velocity);
    match build(plant, spec, reference.unwrap_or_else(any_reference), dt, world, what)? {
        BuiltController::Kinematic(c @ SphericalVelocityController::Nmpc(_)) => Ok(c),
        _ => Err(UnsupportedError::new_err(format!("{what}: not a spherical NMPC"))),
    }
}

/// Evaluates `ctrl` on each row (the spherical laws keep no memory between calls).
fn evaluate_rows<C: Controller<f64, NX, 2> + Send, const NX: usize>(
    py: Python<'_>,
    ctrl: C,
    xs: &Rows<NX>,
    t: f64,
    reference: &AnyReference<f64>,
    dt: f64,
    world: &World,
) -> PyResult<(Vec<f64>, Vec<u8>)> {
    let field = world.field()?;
    let mut all = [ctrl];
    detached(py, || {
        let mut u = Vec::with_capacity(xs.len() * 2);
        let mut status = Vec::with_capacity(xs.len());
        for (i, x) in xs.rows.iter().enumerate() {
            let (ui, si) = control_rows(&mut all, std::slice::from_ref(x), t, reference, dt, field.as_ref())
                .map_err(|e| (i, e))?;
            u.extend(ui);
            status.extend(si);
        }
        Ok((u, status))
    })?
    .map_err(|(i, e)| row_err(e, "x", i, xs.batched))
}

/// A kinematic law class: the spec (with its robot), `new(robot, **settings)`, `control`,
/// `repulsive_force`, the `robot` getter and the standard spec methods.
macro_rules! kinematic_law {
    ($ty:ident, $class:literal, $kind:literal) => {
        impl PySpec for $ty {
            type Spec = ControllerSpec;
            const CLASS: &'static str = $class;
            const TAG: Option<(&'static str, &'static str)> = Some(("kind", $kind));
            const OPTIONAL: &'static [&'static str] = &["robot"];
            fn spec(&self) -> &ControllerSpec {
                &self.spec
            }
            fn from_spec(_py: Python<'_>, spec: ControllerSpec) -> PyResult<Self> {
                kinematic(&spec, &World::default(), $class)?;
                Ok(Self { spec, inputs: SphericalInputs::Velocity })
            }
            fn repr_lead(&self, py: Python<'_>) -> PyResult<(Vec<String>, Vec<&'static str>)> {
                let robot = PySphericalRobot::of_robot(law_robot(&self.spec), self.inputs)?;
                Ok((vec![Bound::new(py, robot)?.repr()?.to_string()], vec!["robot"]))
            }
        }

        spec_class!($ty, {
            #[new]
            #[pyo3(signature = (robot, **settings))]
            fn new(
                py: Python<'_>,
                robot: &Bound<'_, PyAny>,
                settings: Option<&Bound<'_, PyDict>>,
            ) -> PyResult<Self> {
                let r = extract_robot(robot, "robot")?;
                tracking_point_shorthand(settings)?;
                let mut spec: ControllerSpec = from_kwargs(settings, Self::TAG, $class)?;
                match &mut spec {
                    ControllerSpec::TaylorPredictive(s) => s.robot = Some(r.robot_spec()),
                    ControllerSpec::SphericalFl(s) => s.robot = Some(r.robot_spec()),
                    _ => {}
                }
                let inputs = match r.plant {
                    nonholo_sim::system::SphericalPlant::Kinematic(_) => SphericalInputs::Velocity,
                    nonholo_sim::system::SphericalPlant::Dynamic(_) => SphericalInputs::Torque,
                };
                Ok(Self { inputs, ..Self::from_spec(py, spec)? })
            }

            /// Evaluates ``v_d = [beta_dot_d, phi_dot_d]`` at time ``t`` for configurations
            /// ``x = [x, y, psi, beta, phi]`` ``(5,)`` or ``(N, 5)`` among ``obstacles`` (an
            /// ``ObstacleField``, a list of ``Obstacle`` or None; the robot disc of
            /// ``robot_radius``): ``(u, status)``, status always 0 (no input bounds). ``dt`` is
            /// unused (uniform signature).
            #[pyo3(signature = (x, t, reference, dt = 0.01, obstacles = None, robot_radius = 0.0))]
            #[allow(clippy::too_many_arguments)]
            fn control<'py>(
                &self,
                py: Python<'py>,
                x: &Bound<'py, PyAny>,
                t: f64,
                reference: &Bound<'py, PyAny>,
                dt: f64,
                obstacles: Option<&Bound<'py, PyAny>>,
                robot_radius: f64,
            ) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
                let xs = rows::<5>(x, "x")?;
                let (t, dt) = (finite("t", t)?, positive("dt", dt)?);
                let r = extract_reference(reference, "reference")?;
                let world = World::of(obstacles, robot_radius)?;
                let law = kinematic(&self.spec, &world, $class)?;
                let (u, s) = evaluate_rows(py, law, &xs, t, &r, dt, &world)?;
                command_out(py, &xs, u, s)
            }

            /// The repulsive force ``F`` [m] (Eq. 35–36) of ``obstacles`` on the robot disc
            /// (``robot_radius``) at each configuration's centre at time ``t``: ``(2,)`` or
            /// ``(N, 2)``; zero without obstacles or with ``avoid_obstacles=False``.
            #[pyo3(signature = (q, t = 0.0, obstacles = None, robot_radius = 0.0))]
            fn repulsive_force<'py>(
                &self,
                py: Python<'py>,
                q: &Bound<'py, PyAny>,
                t: f64,
                obstacles: Option<&Bound<'py, PyAny>>,
                robot_radius: f64,
            ) -> PyResult<F64Array<'py>> {
                let qs = rows::<5>(q, "q")?;
                let t = finite("t", t)?;
                let law = kinematic(&self.spec, &World::of(obstacles, robot_radius)?, $class)?;
                let av = match &law {
                    SphericalLaw::Taylor(l) => l.avoidance(),
                    SphericalLaw::Fl(l) => l.avoidance(),
                };
                let out: Vec<f64> = qs
                    .rows
                    .iter()
                    .flat_map(|qi| {
                        let f = av.map_or_else(Vector2::zeros, |a| a.force(&Vector2::new(qi[0], qi[1]), t));
                        [f[0], f[1]]
                    })
                    .collect();
                rows_out(py, out, qs.len(), &[2], qs.batched)
            }

            /// Clears the controller's memory (this law has none).
            fn reset(&self) {}

            /// The robot model the law inverts (a copy).
            #[getter]
            fn robot(&self) -> PyResult<PySphericalRobot> {
                PySphericalRobot::of_robot(law_robot(&self.spec), self.inputs)
            }
        });
    };
}

/// The Taylor-series predictive law (the paper's "MPC", spec ``spherical.md`` §3.1, Eq. 19–25)::
///
///     e(t+h) ~ e + h de/dt = Ebar - h G(q) u,   Ebar = e + h dr/dt,   e = r - p
///     u = argmin 1/2 |e(t+h)|^2 + 1/2 w_u |u|^2 = (h^2 G^T G + w_u I)^-1 h G^T Ebar
///
/// Settings: ``horizon`` = ``h`` (0.5 s), ``control_weight`` = ``w_u`` (0). With ``w_u = 0``
/// the closed loop is ``de/dt = -e/h`` and the law equals :class:`SphericalFl` with gains
/// ``1/h``. Among obstacles (a simulation's, or :meth:`control`'s ``obstacles``) the error is
/// shifted by the bounded repulsive field ``F`` (Eq. 35–38) of ``repulsion`` =
/// ``{"eta": 4.0, "sigma": 2.0}`` unless ``avoid_obstacles=False``. ``tracking_point`` is
/// ``"centre"`` (the paper's law) or ``"lean_aware"`` / ``{"kind": "lean_aware", ...}`` with
/// some of ``lookahead``, ``window``, ``max_angle``, ``speed_floor`` (Model L only).
///
/// Wrap the law in :class:`TorqueCascade` for the torque plant. Stateless.
#[pyclass(module = "nonholo._native", name = "TaylorPredictive", frozen, skip_from_py_object)]
#[derive(Debug)]
pub struct PyTaylorPredictive {
    spec: ControllerSpec,
    inputs: SphericalInputs,
}

kinematic_law!(PyTaylorPredictive, "TaylorPredictive", "taylor_predictive");

/// Feedback linearisation of the spherical robot (the paper's "FLC", spec ``spherical.md``
/// §3.2, Eq. 39–46): ``u = G(q)^-1 (dr/dt + K e)``; among obstacles Eq. 47,
/// ``u = G^-1 (dr/dt + K tanh(e_bar))`` (``obstacle_feedback="tanh"``, the default) or
/// ``K e_bar`` (``"linear"``). Settings: ``gains`` ((2, 2) 1/s), ``obstacle_feedback``,
/// ``repulsion``, ``avoid_obstacles``, ``tracking_point`` (as :class:`TaylorPredictive`).
/// Stateless.
#[pyclass(module = "nonholo._native", name = "SphericalFl", frozen, skip_from_py_object)]
#[derive(Debug)]
pub struct PySphericalFl {
    spec: ControllerSpec,
    inputs: SphericalInputs,
}

kinematic_law!(PySphericalFl, "SphericalFl", "spherical_fl");

/// The Lyapunov-based torque layer (spec ``spherical.md`` §4, Eq. 26–33) around a kinematic law
/// ``v_d = kappa(t, q)`` (:class:`TaylorPredictive` or :class:`SphericalFl`)::
///
///     e_v = v_d - v,   tau = Mbar(q) (dv_d/dt + K e_v) + nbar(q, v),   K = diag(gains)
///
/// so with the exact model ``de_v/dt = -K e_v``. ``dv_d/dt`` is the total derivative along the
/// motion, by central differences with step ``fd_step``::
///
///     dv_d/dt ~ [kappa(t+eps, q) - kappa(t-eps, q)]/(2 eps)
///             + [kappa(t, q + eps S(q) v) - kappa(t, q - eps S(q) v)]/(2 eps)
///
/// Settings: ``gains`` ((10, 10) 1/s), ``fd_step`` (1e-6), ``tau_max`` (``inf``: clamps each
/// torque, status 1 "saturated"), ``robot`` (default: the law's) — the torque layer's own
/// model, for model-mismatch runs. :meth:`control` takes states ``[x, y, psi, beta, phi,
/// beta_dot, phi_dot]``. Stateless.
#[pyclass(module = "nonholo._native", name = "TorqueCascade", frozen, skip_from_py_object)]
#[derive(Debug)]
pub struct PyTorqueCascade {
    spec: ControllerSpec,
}

impl PySpec for PyTorqueCascade {
    type Spec = ControllerSpec;
    const CLASS: &'static str = "TorqueCascade";
    const TAG: Option<(&'static str, &'static str)> = Some(("kind", "torque_cascade"));
    const OPTIONAL: &'static [&'static str] = &["robot"];
    fn spec(&self) -> &ControllerSpec {
        &self.spec
    }
    fn from_spec(_py: Python<'_>, spec: ControllerSpec) -> PyResult<Self> {
        torque_controller(&spec, &World::default(), Self::CLASS)?;
        Ok(Self { spec })
    }
    fn repr_lead(&self, py: Python<'_>) -> PyResult<(Vec<String>, Vec<&'static str>)> {
        let ControllerSpec::TorqueCascade(c) = &self.spec else { return Ok((Vec::new(), Vec::new())) };
        let law = crate::controllers::controller_object(py, &c.law)?;
        Ok((vec![law.repr()?.to_string()], vec!["law"]))
    }
}

spec_class!(PyTorqueCascade, {
    #[new]
    #[pyo3(signature = (law, robot = None, **settings))]
    fn new(
        py: Python<'_>,
        law: &Bound<'_, PyAny>,
        robot: Option<&Bound<'_, PyAny>>,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let law_spec = crate::controllers::controller_spec(law, "law")?;
        if !matches!(
            law_spec,
            ControllerSpec::TaylorPredictive(_)
                | ControllerSpec::SphericalFl(_)
                | ControllerSpec::SphericalNmpc(_)
        ) {
            return Err(UnsupportedError::new_err(format!(
                "`law` must be a TaylorPredictive, a SphericalFl or a SphericalNmpc, got {}",
                type_name(law)
            )));
        }
        let kw = PyDict::new(py);
        if let Some(s) = settings {
            kw.update(s.as_mapping())?;
        }
        if kw.contains("law")? {
            return Err(ParameterError::new_err("TorqueCascade: give the law positionally"));
        }
        kw.set_item("law", crate::spec::dict_of(py, &law_spec)?)?;
        let mut spec: ControllerSpec = from_kwargs(Some(&kw), Self::TAG, Self::CLASS)?;
        if let (ControllerSpec::TorqueCascade(c), Some(r)) = (&mut spec, robot.filter(|r| !r.is_none())) {
            c.robot = Some(extract_robot(r, "robot")?.robot_spec());
        }
        Self::from_spec(py, spec)
    }

    /// Evaluates the torque at time ``t`` for states ``x`` ``(7,)`` or ``(N, 7)`` among
    /// ``obstacles`` (robot disc ``robot_radius``): returns ``(tau, status)`` with ``tau``
    /// ``(2,)``/``(N, 2)`` and ``status`` an int / uint8 array ``(N,)`` (1 where ``tau_max``
    /// clipped). ``dt`` is unused (uniform signature).
    #[pyo3(signature = (x, t, reference, dt = 0.01, obstacles = None, robot_radius = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn control<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        dt: f64,
        obstacles: Option<&Bound<'py, PyAny>>,
        robot_radius: f64,
    ) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
        let xs = rows::<7>(x, "x")?;
        let (t, dt) = (finite("t", t)?, positive("dt", dt)?);
        let r = extract_reference(reference, "reference")?;
        let world = World::of(obstacles, robot_radius)?;
        let c = cascade(&self.spec, &world, Self::CLASS)?;
        let (u, s) = evaluate_rows(py, c, &xs, t, &r, dt, &world)?;
        command_out(py, &xs, u, s)
    }

    /// ``(v_d, dv_d/dt)`` at time ``t`` for states ``x`` ``(7,)`` or ``(N, 7)``, each ``(2,)`` /
    /// ``(N, 2)``: the kinematic law's output and its finite-difference total derivative.
    #[pyo3(signature = (x, t, reference, obstacles = None, robot_radius = 0.0))]
    fn desired_motion<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        obstacles: Option<&Bound<'py, PyAny>>,
        robot_radius: f64,
    ) -> PyResult<(F64Array<'py>, F64Array<'py>)> {
        let xs = rows::<7>(x, "x")?;
        let t = finite("t", t)?;
        let r = extract_reference(reference, "reference")?;
        let c = cascade(&self.spec, &World::of(obstacles, robot_radius)?, Self::CLASS)?;
        let (mut vd, mut vdd) = (Vec::with_capacity(xs.len() * 2), Vec::with_capacity(xs.len() * 2));
        for (i, z) in xs.rows.iter().enumerate() {
            let (q, v) = SphericalDynamic::split(z);
            let (out, acc) = c.desired_motion(t, &q, &v, &r).map_err(|e| row_err(e, "x", i, xs.batched))?;
            vd.extend_from_slice(out.velocity.as_slice());
            vdd.extend_from_slice(acc.as_slice());
        }
        Ok((rows_out(py, vd, xs.len(), &[2], xs.batched)?, rows_out(py, vdd, xs.len(), &[2], xs.batched)?))
    }

    /// Clears the controller's memory (this layer keeps only its last record).
    fn reset(&self) {}

    /// The kinematic law (a copy).
    #[getter]
    fn law<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let ControllerSpec::TorqueCascade(TorqueCascadeSpec { law, .. }) = &self.spec else {
            return Err(UnsupportedError::new_err("not a torque cascade"));
        };
        crate::controllers::controller_object(py, law)
    }

    /// The torque layer's robot model (a copy, torque inputs).
    #[getter]
    fn robot(&self) -> PyResult<PySphericalRobot> {
        PySphericalRobot::of_robot(law_robot(&self.spec), SphericalInputs::Torque)
    }
});

/// Nonlinear MPC on the spherical robot's kinematics ``dq/dt = S(q) v`` (``docs/nmpc.md``): the
/// :class:`Nmpc` of the unicycle with the robot's state ``[x, y, psi, beta, phi]`` and inputs
/// ``v = [beta_dot, phi_dot]``, obstacle constraints on the shell's disc along the horizon.
/// Settings as :class:`Nmpc`; ``q``, ``p`` default to ``(10, 10, 0, 0, 0)`` (the position
/// only), ``r`` to ``R^2`` per input, ``u_min`` / ``u_max`` to ``-/+ 3 / R`` rad/s
/// (3 m/s of rolling). :meth:`control` steps it for the velocity plant; wrap it in
/// :class:`TorqueCascade` for the torque plant (its plan's first two inputs give ``v_d`` and
/// ``dv_d/dt``), run in ``simulate``, ``BatchSim`` or ``System``.
#[pyclass(module = "nonholo._native", name = "SphericalNmpc", skip_from_py_object)]
#[derive(Debug)]
pub struct PySphericalNmpc {
    spec: ControllerSpec,
    /// One controller per row, built by the first :meth:`control` call.
    rows: crate::controllers::RowMemory<SphericalVelocityController, 5>,
}

impl PySpec for PySphericalNmpc {
    type Spec = ControllerSpec;
    const CLASS: &'static str = "SphericalNmpc";
    const TAG: Option<(&'static str, &'static str)> = Some(("kind", "spherical_nmpc"));
    const OPTIONAL: &'static [&'static str] = &["robot", "du_max"];
    fn spec(&self) -> &ControllerSpec {
        &self.spec
    }
    fn from_spec(_py: Python<'_>, mut spec: ControllerSpec) -> PyResult<Self> {
        if let ControllerSpec::SphericalNmpc(s) = &mut spec {
            let robot = s.robot.unwrap_or_default().build().map_err(crate::errors::core_err)?;
            let defaults = nonholo_mpc::nmpc::ModelDefaults::spherical(robot.params().radius);
            s.settings = s.settings.clone().with_model_defaults(&defaults);
        }
        spherical_nmpc(&spec, &World::default(), None, 0.01, Self::CLASS)?;
        Ok(Self { spec, rows: Default::default() })
    }
    fn repr_lead(&self, py: Python<'_>) -> PyResult<(Vec<String>, Vec<&'static str>)> {
        let robot = PySphericalRobot::of_robot(law_robot(&self.spec), SphericalInputs::Velocity)?;
        Ok((vec![Bound::new(py, robot)?.repr()?.to_string()], vec!["robot"]))
    }
}

spec_class!(PySphericalNmpc, {
    #[new]
    #[pyo3(signature = (robot, **settings))]
    fn new(py: Python<'_>, robot: &Bound<'_, PyAny>, settings: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let r = extract_robot(robot, "robot")?;
        let mut spec: ControllerSpec = from_kwargs(settings, Self::TAG, Self::CLASS)?;
        if let ControllerSpec::SphericalNmpc(s) = &mut spec {
            s.robot = Some(r.robot_spec());
        }
        Self::from_spec(py, spec)
    }

    /// One NMPC step at time ``t`` for configurations ``x = [x, y, psi, beta, phi]`` ``(5,)``
    /// or ``(N, 5)`` among ``obstacles``: ``(u, status)`` as :meth:`Nmpc.control` (per-row
    /// memory, the same reference and obstacles until :meth:`reset`).
    #[pyo3(signature = (x, t, reference, dt = 0.05, obstacles = None, robot_radius = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn control<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        dt: f64,
        obstacles: Option<&Bound<'py, PyAny>>,
        robot_radius: f64,
    ) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
        let spec = &self.spec;
        self.rows.control(py, Self::CLASS, x, t, reference, dt, obstacles, robot_radius, |w, r, dt| {
            spherical_nmpc(spec, w, Some(r), dt, Self::CLASS)
        })
    }

    /// The last plan of row ``row``: predicted configurations ``(horizon + 1, 5)`` and inputs
    /// ``(horizon, 2)``.
    #[pyo3(signature = (row = 0))]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::row_index)] row: usize,
    ) -> PyResult<(F64Array<'py>, F64Array<'py>)> {
        let SphericalVelocityController::Nmpc(c) = self.rows.row(row)? else {
            return Err(UnsupportedError::new_err("SphericalNmpc: not this kind"));
        };
        crate::controllers::plan_arrays(py, c)
    }

    /// What the last step of row ``row`` did (as :meth:`Nmpc.info`).
    #[pyo3(signature = (row = 0))]
    fn info<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::row_index)] row: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let SphericalVelocityController::Nmpc(c) = self.rows.row(row)? else {
            return Err(UnsupportedError::new_err("SphericalNmpc: not this kind"));
        };
        crate::controllers::info_dict(py, c.info())
    }

    /// Forgets every row's controller (plan, warm start) and what they were built for.
    fn reset(&mut self) {
        self.rows.reset();
    }

    /// Number of rows with a controller (0 before the first call / after ``reset()``).
    #[getter]
    fn n_rows(&self) -> usize {
        self.rows.memory.len()
    }

    /// The robot model the NMPC predicts with (a copy, velocity inputs).
    #[getter]
    fn robot(&self) -> PyResult<PySphericalRobot> {
        PySphericalRobot::of_robot(law_robot(&self.spec), SphericalInputs::Velocity)
    }
});

pub(crate) fn register_spherical_laws(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySphericalNmpc>()?;
    m.add_class::<PyTaylorPredictive>()?;
    m.add_class::<PySphericalFl>()?;
    m.add_class::<PyTorqueCascade>()?;
    Ok(())
}
