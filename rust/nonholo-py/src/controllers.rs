//! Planar controllers: `FeedbackLinearization`, `PidHeading`, `FlApf` (FL + potential field)
//! and `MpcApf` (the MPC + APF supervisor), thin builders of a [`ControllerSpec`] whose `model`
//! is the law's internal model; `control()` evaluates the registry's controller.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use nonholo::control::{ControlStatus, PidHeading};
use nonholo_sim::system::{BuiltController, ControllerSpec, PlanarController, PlanarPlant, PlantSpec};

use crate::convert::{array, detached, finite, positive, rows, rows_out, type_name, F64Array};
use crate::errors::{CoreResultExt, ShapeError, UnsupportedError};
use crate::evaluate::{any_reference, build, command_out, control_rows, World};
use crate::models::plant_object;
use crate::references::extract_reference;
use crate::spec::{from_checked_kwargs, spec_class, ArrayField, Dim, PySpec};

/// The `gains` setting of the feedback-linearising laws.
const GAINS: &[ArrayField] = &[("gains", &[Dim::Fixed(2)])];

/// The names of the status codes, indexed by code (`status[k, i]` of a trajectory).
pub(crate) const STATUS_NAMES: [ControlStatus; 6] = [
    ControlStatus::Ok,
    ControlStatus::Saturated,
    ControlStatus::SolverMaxIter,
    ControlStatus::Infeasible,
    ControlStatus::Fallback,
    ControlStatus::Halted,
];

/// The spec of a planar model object (`Unicycle` / `DiffDrive`).
///
/// # Errors
/// `UnsupportedError` for anything else.
pub(crate) fn model_spec(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<PlantSpec> {
    if let Ok(m) = obj.cast::<crate::models::PyUnicycle>() {
        Ok(m.get().spec)
    } else if let Ok(m) = obj.cast::<crate::models::PyDiffDrive>() {
        Ok(m.get().spec)
    } else {
        Err(UnsupportedError::new_err(format!(
            "`{name}` must be a Unicycle or a DiffDrive, got {}",
            type_name(obj)
        )))
    }
}

/// The internal model a planar law spec names (`None`: the system's plant).
fn own_model(spec: &ControllerSpec) -> Option<PlantSpec> {
    match spec {
        ControllerSpec::FeedbackLinearization(s) => s.model,
        ControllerSpec::PidHeading(s) => s.model,
        ControllerSpec::FlApf(s) => s.model,
        ControllerSpec::MpcApf(s) => s.model,
        ControllerSpec::Nmpc(s) => s.model,
        _ => None,
    }
}

/// The model a planar law is evaluated with outside a system: its own, else an unbounded
/// unicycle.
fn law_model(spec: &ControllerSpec) -> PlantSpec {
    own_model(spec).unwrap_or(PlantSpec::Unicycle(Default::default()))
}

/// `spec` with its internal model set.
fn with_model(mut spec: ControllerSpec, model: PlantSpec) -> ControllerSpec {
    match &mut spec {
        ControllerSpec::FeedbackLinearization(s) => s.model = Some(model),
        ControllerSpec::PidHeading(s) => s.model = Some(model),
        ControllerSpec::FlApf(s) => s.model = Some(model),
        ControllerSpec::MpcApf(s) => s.model = Some(model),
        ControllerSpec::Nmpc(s) => s.model = Some(model),
        _ => {}
    }
    spec
}

/// The registry's planar controller of `spec` (checked against a placeholder reference).
fn planar(
    spec: &ControllerSpec,
    world: &World,
    reference: Option<nonholo::reference::AnyReference<f64>>,
    dt: f64,
    what: &str,
) -> PyResult<PlanarController> {
    match build(law_model(spec), spec, reference.unwrap_or_else(any_reference), dt, world, what)? {
        BuiltController::Planar(c) => Ok(c),
        _ => Err(UnsupportedError::new_err(format!("{what}: not a planar controller"))),
    }
}

/// A planar law class: the spec (with the model), `new(model, **settings)`, the `model`
/// getter, the standard spec methods, and the class's own items.
macro_rules! planar_law {
    ($ty:ident, $class:literal, $kind:literal, $arrays:expr, $optional:expr, { $($own:tt)* }) => {
        impl PySpec for $ty {
            type Spec = ControllerSpec;
            const CLASS: &'static str = $class;
            const TAG: Option<(&'static str, &'static str)> = Some(("kind", $kind));
            const ARRAYS: &'static [ArrayField] = $arrays;
            const OPTIONAL: &'static [&'static str] = $optional;
            fn spec(&self) -> &ControllerSpec {
                &self.spec
            }
            fn from_spec(_py: Python<'_>, spec: ControllerSpec) -> PyResult<Self> {
                Self::checked(spec)
            }
            fn repr_lead(&self, py: Python<'_>) -> PyResult<(Vec<String>, Vec<&'static str>)> {
                let lead = match own_model(&self.spec) {
                    Some(m) => vec![plant_object(py, &m)?.repr()?.to_string()],
                    None => vec!["model=None".to_owned()],
                };
                Ok((lead, vec!["model"]))
            }
        }

        spec_class!($ty, {
            $($own)*

            #[new]
            #[pyo3(signature = (model, **settings))]
            fn new(py: Python<'_>, model: &Bound<'_, PyAny>, settings: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
                let m = model_spec(model, "model")?;
                let spec: ControllerSpec = from_checked_kwargs(settings, Self::ARRAYS, Self::TAG, $class)?;
                Self::from_spec(py, with_model(spec, m))
            }

            /// The law's own model of the plant, whose input bounds it respects (a copy); ``None``
            /// for a law read from a file without one: in a system it uses the plant.
            #[getter]
            fn model<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
                own_model(&self.spec).map(|m| plant_object(py, &m)).transpose()
            }
        });
    };
}

/// Feedback linearisation of the point ``p = [x + l cos θ, y + l sin θ]`` a distance
/// ``l = lookahead`` ahead of the axle (spec ``spherical.md`` §3.2)::
///
///     [v, ω] = D(θ)^-1 (dr/dt + K (r - p)),   D(θ) = [[cos θ, -l sin θ], [sin θ, l cos θ]]
///
/// Settings (keywords): ``lookahead`` (0.1 m), ``gains`` ``(k1, k2)`` ((2, 2) 1/s). The
/// point's error decays as ``e(t) = e(0) exp(-K t)`` while the input stays within the model's
/// bounds; the command is then clipped (status 1, "saturated"). Stateless.
#[pyclass(module = "nonholo._native", name = "FeedbackLinearization", frozen, skip_from_py_object)]
#[derive(Debug)]
pub struct PyFeedbackLinearization {
    spec: ControllerSpec,
    law: nonholo::control::FeedbackLinearization<f64, PlanarPlant>,
}

impl PyFeedbackLinearization {
    fn checked(spec: ControllerSpec) -> PyResult<Self> {
        match planar(&spec, &World::default(), None, 0.01, Self::CLASS)? {
            PlanarController::FeedbackLinearization(law) => Ok(Self { spec, law }),
            _ => Err(UnsupportedError::new_err("FeedbackLinearization: not this kind")),
        }
    }
}

planar_law!(PyFeedbackLinearization, "FeedbackLinearization", "feedback_linearization", GAINS, &[], {
    /// Evaluates the law at time ``t`` for ``x`` ``(3,)`` or ``(N, 3)``: returns ``(u, status)``
    /// with ``u`` ``(2,)``/``(N, 2)`` and ``status`` an int / uint8 array ``(N,)``
    /// (see ``STATUS_NAMES``). ``dt`` is unused by this law (kept for a uniform signature).
    #[pyo3(signature = (x, t, reference, dt = 0.01))]
    fn control<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
        let xs = rows::<3>(x, "x")?;
        let (t, dt) = (finite("t", t)?, positive("dt", dt)?);
        let r = extract_reference(reference, "reference")?;
        let mut ctrl = [self.law.clone()];
        let (u, s) = detached(py, || control_rows(&mut ctrl, &xs.rows, t, &r, dt, None))?.py()?;
        command_out(py, &xs, u, s)
    }

    /// The controlled point ``[x + l cos θ, y + l sin θ]``: ``(2,)`` or ``(N, 2)``.
    fn lookahead_point<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<F64Array<'py>> {
        let xs = rows::<3>(x, "x")?;
        let out: Vec<f64> = xs
            .rows
            .iter()
            .flat_map(|xi| {
                let p = self.law.lookahead_point(xi);
                [p[0], p[1]]
            })
            .collect();
        rows_out(py, out, xs.len(), &[2], xs.batched)
    }

    /// Clears the controller's memory (this law has none).
    fn reset(&self) {}
});

/// Feedback linearisation with an artificial potential field (FL + APF, spec ``spherical.md``
/// §3.2 and §5): the look-ahead-point law of :class:`FeedbackLinearization` on the error
/// modified by the repulsive field of the obstacles it senses::
///
///     e_bar = (r - p) + F,   F = sum_i m(s_i) n_i,   [v, ω] = D(θ)^-1 (dr/dt + K e_bar)
///
/// with ``s_i`` the signed distance of the robot disc (on the axle) to obstacle ``i`` and
/// ``n_i`` its outward normal. Settings: ``lookahead``, ``gains`` (as FL), ``potential``:
/// ``{"kind": "tanh", "eta": 4.0, "sigma": 2.0}`` (the default, Eq. 35,
/// ``m(s) = eta / (1 + exp(2 sigma s))``) or ``{"kind": "firas", "eta": 0.5, "rho0": 1.0,
/// "rho_min": 1e-3}``. The obstacles come from the simulation (``simulate(..., obstacles=)``)
/// or, for :meth:`control`, the ``obstacles`` argument. Mode 1 while ``|F| > 1e-3 m``.
#[pyclass(module = "nonholo._native", name = "FlApf", frozen, skip_from_py_object)]
#[derive(Debug)]
pub struct PyFlApf {
    spec: ControllerSpec,
}

impl PyFlApf {
    fn checked(spec: ControllerSpec) -> PyResult<Self> {
        planar(&spec, &World::default(), None, 0.01, Self::CLASS)?;
        Ok(Self { spec })
    }
}

planar_law!(PyFlApf, "FlApf", "fl_apf", GAINS, &[], {
    /// Evaluates the law at time ``t`` for ``x`` ``(3,)`` or ``(N, 3)`` among ``obstacles`` (an
    /// ``ObstacleField``, a list of ``Obstacle`` or None) for a robot disc of ``robot_radius``:
    /// ``(u, status)`` as :meth:`FeedbackLinearization.control`.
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
        let xs = rows::<3>(x, "x")?;
        let (t, dt) = (finite("t", t)?, positive("dt", dt)?);
        let r = extract_reference(reference, "reference")?;
        let world = World::of(obstacles, robot_radius)?;
        let field = world.field()?;
        let mut ctrl = [planar(&self.spec, &world, Some(r.clone()), dt, Self::CLASS)?];
        let (u, s) = detached(py, || control_rows(&mut ctrl, &xs.rows, t, &r, dt, field.as_ref()))?.py()?;
        command_out(py, &xs, u, s)
    }

    /// Clears the controller's memory (this law has none).
    fn reset(&self) {}
});

/// PID control of the heading at constant speed ``speed`` (spec ``mpc-apf.md`` §7), pursuing
/// the reference position: ``θ_d = atan2(y_r - y, x_r - x)``, ``e = wrap(θ_d - θ)``,
/// ``I = clip(I + e dt, ±i_max)``, ``ω = kp e + ki I + kd wrap(e - e_prev)/dt``. Settings:
/// ``kp`` (4), ``ki`` (0.2), ``kd`` (0.05), ``i_max`` (0.5), ``speed`` (0.45 m/s).
///
/// The loop has memory (integral, previous error) for each row of ``x``: it is sized by the
/// first call (``(3,)`` counts as one row); a later call with another number of rows raises
/// ``ShapeError`` until :meth:`reset`. A failed call leaves the memory unchanged.
#[pyclass(module = "nonholo._native", name = "PidHeading", skip_from_py_object)]
#[derive(Debug)]
pub struct PyPidHeading {
    spec: ControllerSpec,
    template: PidHeading<f64, PlanarPlant>,
    /// One controller per row, empty until the first call.
    memory: Vec<PidHeading<f64, PlanarPlant>>,
}

impl PyPidHeading {
    fn checked(spec: ControllerSpec) -> PyResult<Self> {
        match planar(&spec, &World::default(), None, 0.01, Self::CLASS)? {
            PlanarController::PidHeading(template) => Ok(Self { spec, template, memory: Vec::new() }),
            _ => Err(UnsupportedError::new_err("PidHeading: not this kind")),
        }
    }
}

planar_law!(PyPidHeading, "PidHeading", "pid_heading", &[], &[], {
    /// Evaluates the law at time ``t`` for ``x`` ``(3,)`` or ``(N, 3)`` with control period
    /// ``dt``, advancing each row's memory: returns ``(u, status)`` with ``u`` ``(2,)``/``(N, 2)``
    /// and ``status`` an int / uint8 array ``(N,)``.
    #[pyo3(signature = (x, t, reference, dt = 0.01))]
    fn control<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
        let xs = rows::<3>(x, "x")?;
        let (t, dt) = (finite("t", t)?, positive("dt", dt)?);
        let r = extract_reference(reference, "reference")?;
        let n = xs.len();
        if !self.memory.is_empty() && self.memory.len() != n {
            return Err(ShapeError::new_err(format!(
                "`x`: this PidHeading holds memory for {} row(s), got {} (shape {}); call reset() to resize",
                self.memory.len(),
                n,
                crate::convert::fmt_shape(&xs.shape())
            )));
        }
        // Work on a copy so that a failed call leaves the memory as it was.
        let mut scratch =
            if self.memory.is_empty() { vec![self.template.clone(); n] } else { self.memory.clone() };
        let (u, s) = detached(py, || control_rows(&mut scratch, &xs.rows, t, &r, dt, None))?.py()?;
        if n > 0 {
            self.memory = scratch;
        }
        command_out(py, &xs, u, s)
    }

    /// Clears the memory of every row (and forgets the number of rows).
    fn reset(&mut self) {
        self.memory.clear();
    }

    /// Number of rows the memory is sized for (0 before the first call / after ``reset()``).
    #[getter]
    fn n_rows(&self) -> usize {
        self.memory.len()
    }

    /// Integral of the heading error per row [rad·s], ``(n_rows,)`` (a copy).
    #[getter]
    fn integral<'py>(&self, py: Python<'py>) -> PyResult<F64Array<'py>> {
        let v: Vec<f64> = self.memory.iter().map(|c| c.state().integral).collect();
        let n = v.len();
        array(py, v, &[n])
    }

    /// Heading error at the previous call per row [rad], ``(n_rows,)`` (a copy).
    #[getter]
    fn prev_error<'py>(&self, py: Python<'py>) -> PyResult<F64Array<'py>> {
        let v: Vec<f64> = self.memory.iter().map(|c| c.state().prev_error).collect();
        let n = v.len();
        array(py, v, &[n])
    }
});

/// One stateful controller per row of ``x``, built by the first ``control`` call for its
/// reference, period and world; later calls must pass the same ones and the same number of
/// rows until ``reset`` (else ``ParameterError`` / ``ShapeError``, memory unchanged).
#[derive(Debug)]
pub(crate) struct RowMemory<C = PlanarController, const NX: usize = 3> {
    pub(crate) memory: Vec<C>,
    bound: Option<(nonholo::reference::AnyReference<f64>, f64, World)>,
}

impl<C, const NX: usize> Default for RowMemory<C, NX> {
    fn default() -> Self {
        Self { memory: Vec::new(), bound: None }
    }
}

impl<C: nonholo::control::Controller<f64, NX, 2> + Send, const NX: usize> RowMemory<C, NX> {
    /// One step of every row's controller, each built by `make(world, reference, dt)` on the
    /// first call (`class`: for the messages).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn control<'py>(
        &mut self,
        py: Python<'py>,
        class: &str,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        dt: f64,
        obstacles: Option<&Bound<'py, PyAny>>,
        robot_radius: f64,
        make: impl Fn(&World, nonholo::reference::AnyReference<f64>, f64) -> PyResult<C>,
    ) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
        let xs = rows::<NX>(x, "x")?;
        let (t, dt) = (finite("t", t)?, positive("dt", dt)?);
        let r = extract_reference(reference, "reference")?;
        let world = World::of(obstacles, robot_radius)?;
        let field = world.field()?;
        let n = xs.len();
        if let Some((r0, dt0, w0)) = &self.bound {
            if self.memory.len() != n {
                return Err(ShapeError::new_err(format!(
                    "`x`: this {class} holds memory for {} row(s), got {n} (shape {}); call reset() to resize",
                    self.memory.len(),
                    crate::convert::fmt_shape(&xs.shape())
                )));
            }
            if *r0 != r
                || *dt0 != dt
                || w0.obstacles != world.obstacles
                || w0.robot_radius != world.robot_radius
            {
                return Err(crate::errors::ParameterError::new_err(format!(
                    "{class}.control: the controllers were built for another reference, dt or obstacles; call reset() first"
                )));
            }
        } else if n > 0 {
            let mut built = Vec::with_capacity(n);
            for _ in 0..n {
                built.push(make(&world, r.clone(), dt)?);
            }
            self.memory = built;
            self.bound = Some((r.clone(), dt, world.clone()));
        }
        let memory = &mut self.memory;
        let result = detached(py, || control_rows(memory, &xs.rows, t, &r, dt, field.as_ref()))?;
        let (u, s) = result.py()?;
        command_out(py, &xs, u, s)
    }

    pub(crate) fn reset(&mut self) {
        self.memory.clear();
        self.bound = None;
    }

    /// Row `row`'s controller (`ParameterError` before the first call or past the rows).
    pub(crate) fn row(&self, row: usize) -> PyResult<&C> {
        self.memory.get(row).ok_or_else(|| {
            crate::errors::ParameterError::new_err(format!(
                "`row`: no step for row {row} ({} row(s) so far; call control() first)",
                self.memory.len()
            ))
        })
    }
}

impl RowMemory {
    /// [`RowMemory::control`] with each row's controller the registry's planar controller of
    /// `spec`.
    #[allow(clippy::too_many_arguments)]
    fn control_planar<'py>(
        &mut self,
        py: Python<'py>,
        spec: &ControllerSpec,
        class: &str,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        dt: f64,
        obstacles: Option<&Bound<'py, PyAny>>,
        robot_radius: f64,
    ) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
        self.control(py, class, x, t, reference, dt, obstacles, robot_radius, |w, r, dt| {
            planar(spec, w, Some(r), dt, class)
        })
    }
}

/// An NMPC's last plan as arrays: predicted states `(horizon + 1, NX)` and inputs
/// `(horizon, 2)`.
pub(crate) fn plan_arrays<'py, M: nonholo_mpc::nmpc::NmpcModel<NX, 2>, const NX: usize>(
    py: Python<'py>,
    c: &nonholo_mpc::nmpc::Nmpc<M, NX, 2>,
) -> PyResult<(F64Array<'py>, F64Array<'py>)> {
    let (xs, us) = c.plan();
    let states: Vec<f64> = xs.iter().flat_map(|x| x.iter().copied()).collect();
    let inputs: Vec<f64> = us.iter().flat_map(|u| u.iter().copied()).collect();
    Ok((array(py, states, &[xs.len(), NX])?, array(py, inputs, &[us.len(), 2])?))
}

/// An NMPC's last outcome as the dict of ``Nmpc.info``.
pub(crate) fn info_dict<'py>(
    py: Python<'py>,
    i: nonholo_mpc::nmpc::NmpcInfo,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("status", i.status.name())?;
    d.set_item("sqp_iterations", i.sqp_iterations)?;
    d.set_item("qp_iterations", i.qp_iterations)?;
    d.set_item("max_slack", i.max_slack)?;
    d.set_item("step", i.step)?;
    d.set_item("solve_time", i.solve_time_ns as f64 * 1e-9)?;
    Ok(d)
}

/// The MPC + APF supervisor of spec ``mpc-apf.md`` §12: MPC tracking (TRACK, the explicit law
/// by default) switched to a potential-field heading loop toward a virtual goal (AVOID) when an
/// obstacle enters the forward detection ellipse, and back on arrival or timeout.
///
/// Settings (every default the spec's §13 value): ``track_law`` (``"explicit"``, ``"online"``
/// or ``"unconstrained"``), ``box_clip``, ``box_lo`` / ``box_hi`` (the explicit law's error
/// box), ``v_r`` / ``omega_r`` (the model's operating point; default: the reference's at
/// ``t = 0``), ``discretization``, ``horizon``, ``q``, ``r``, ``p``, ``u_min`` / ``u_max``
/// (default: the model's limits mapped at the operating point, §9.1), ``repulsion`` (``a``,
/// ``b``, ``eta``, ``rho0``, ``rho_min``), ``attraction`` (``xi``), ``goal`` (``d_f``, ``d_l``,
/// ``rho_g``), ``pid`` (``kp``, ``ki``, ``kd``, ``i_max``, ``speed`` = the AVOID speed
/// ``v_c``), ``arrival_tolerance``, ``avoid_timeout``, ``safety_radius``. The MPC period is the
/// simulation step and the obstacles are the simulation's: use it in :func:`simulate`,
/// :class:`BatchSim` or a :class:`System`, or step it by hand with :meth:`control`. Mode
/// codes: 0 TRACK explicit, 1 TRACK fallback QP, 2 AVOID, 3 TRACK online QP, 4 TRACK
/// unconstrained.
#[pyclass(module = "nonholo._native", name = "MpcApf", skip_from_py_object)]
#[derive(Debug)]
pub struct PyMpcApf {
    spec: ControllerSpec,
    /// One supervisor per row, built by the first :meth:`control` call.
    rows: RowMemory,
}

impl PyMpcApf {
    fn checked(spec: ControllerSpec) -> PyResult<Self> {
        // The supervisor's settings are checked now; the TRACK law is built in a system.
        if let ControllerSpec::MpcApf(s) = &spec {
            let settings = &s.settings;
            settings.supervisor.validate().py()?;
        }
        Ok(Self { spec, rows: RowMemory::default() })
    }
}

planar_law!(
    PyMpcApf,
    "MpcApf",
    "mpc_apf",
    &[
        ("q", &[Dim::Fixed(3)]),
        ("r", &[Dim::Fixed(2)]),
        ("p", &[Dim::Fixed(3)]),
        ("u_min", &[Dim::Fixed(2)]),
        ("u_max", &[Dim::Fixed(2)]),
        ("box_lo", &[Dim::Fixed(3)]),
        ("box_hi", &[Dim::Fixed(3)]),
    ],
    &["v_r", "omega_r", "u_min", "u_max"],
    {
        /// One supervisor step at time ``t`` for ``x`` ``(3,)`` or ``(N, 3)`` among ``obstacles``
        /// (robot disc ``robot_radius``), the MPC period ``dt``: ``(u, status)`` as
        /// :meth:`FeedbackLinearization.control`. Each row keeps its own supervisor (mode,
        /// virtual goal, PID memory, TRACK law), built by the first call for its ``reference``,
        /// ``dt`` and obstacles; later calls must pass the same ones and the same number of rows
        /// until :meth:`reset` (else ``ParameterError`` / ``ShapeError``, memory unchanged).
        #[pyo3(signature = (x, t, reference, dt = 0.01, obstacles = None, robot_radius = 0.0))]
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
            self.rows.control_planar(
                py,
                &self.spec,
                Self::CLASS,
                x,
                t,
                reference,
                dt,
                obstacles,
                robot_radius,
            )
        }

        /// Forgets every row's supervisor (and the reference, period and obstacles they were
        /// built for).
        fn reset(&mut self) {
            self.rows.reset();
        }

        /// Number of rows with a supervisor (0 before the first call / after ``reset()``).
        #[getter]
        fn n_rows(&self) -> usize {
            self.rows.memory.len()
        }

        /// The AVOID episodes of row ``row``'s supervisor so far (``docs/mpc.md``, episode log),
        /// one dict each: ``t_detect``, ``p_detect`` (robot position), ``heading`` (the frozen
        /// ellipse angle φ*), ``obstacle_index``, ``obstacle`` (its frozen position), ``goal``
        /// (the virtual goal), ``goal_rho``, ``t_end`` / ``ended_by`` (``"arrival"`` or
        /// ``"timeout"``; ``None`` while running), ``e_handover`` (the error at the hand-over),
        /// ``path_length``, ``samples``, ``min_distance`` (to the obstacle centre). ``ShapeError``
        /// for a row that has no supervisor.
        #[pyo3(signature = (row = 0))]
        fn episodes<'py>(
            &self,
            py: Python<'py>,
            #[pyo3(from_py_with = crate::convert::row_index)] row: usize,
        ) -> PyResult<Bound<'py, PyList>> {
            let n = self.rows.memory.len();
            let Some(PlanarController::MpcApf(sup)) = self.rows.memory.get(row) else {
                return Err(ShapeError::new_err(format!(
                    "`row`: {row} has no supervisor ({n} row(s); call control first)"
                )));
            };
            let out = PyList::empty(py);
            for e in sup.episodes() {
                let d = PyDict::new(py);
                d.set_item("t_detect", e.t_detect)?;
                d.set_item("p_detect", (e.p_detect[0], e.p_detect[1]))?;
                d.set_item("heading", e.heading)?;
                d.set_item("obstacle_index", e.obstacle_index)?;
                d.set_item("obstacle", (e.obstacle[0], e.obstacle[1]))?;
                d.set_item("goal", (e.goal[0], e.goal[1]))?;
                d.set_item("goal_rho", e.goal_rho)?;
                d.set_item("t_end", e.t_end)?;
                d.set_item(
                    "ended_by",
                    e.ended_by.map(|b| match b {
                        nonholo_mpc::supervisor::EpisodeEnd::Arrival => "arrival",
                        nonholo_mpc::supervisor::EpisodeEnd::Timeout => "timeout",
                    }),
                )?;
                d.set_item("e_handover", e.e_handover.map(|v| (v[0], v[1], v[2])))?;
                d.set_item("path_length", e.path_length)?;
                d.set_item("samples", e.samples)?;
                d.set_item("min_distance", e.min_distance)?;
                out.append(d)?;
            }
            Ok(out)
        }
    }
);

/// Nonlinear MPC with soft obstacle constraints along the horizon (``docs/nmpc.md``): per step,
/// Gauss-Newton SQP on the RK4 prediction of ``model``, each QP solved by a structured interior
/// point (a Riccati recursion over the stages) or clarabel; the obstacles' signed distance and
/// normal are linearised at every stage's predicted position and time (moving obstacles along
/// their known motion); the obstacle constraints are soft with an exact L1 penalty.
///
/// Settings (keywords; defaults the NMPC benchmark's unicycle problem): ``horizon`` (20),
/// ``dt`` (0.05 s, the prediction step: call it every ``dt``), ``q`` / ``p`` (state and terminal
/// weights, (10, 10, 0.1)), ``r`` (input weights on ``u - u_ref``, (0.1, 0.1)), ``u_min`` /
/// ``u_max`` ((-1, -2) / (1, 2)), ``du_max`` (None), ``robot_radius`` (0.2 m), ``margin``
/// (0.1 m), ``margin_growth`` (0 m/s), ``prediction`` (``{"kind": "known"}``: moving obstacles
/// along their motion; ``{"kind": "constant_velocity", "window": 0.5, "growth": 0.1}``: from
/// their observed positions only), ``max_obstacles`` (4 per stage), ``sensing_range``
/// (2 m), ``escape`` (True: a detour past an obstacle centred on the path) and ``escape_offset``
/// (0.5 m), ``slack_weight`` (1000), ``max_sqp_iter`` (5; 1 = real-time iteration), ``sqp_tol``
/// (1e-4), ``qp_solver`` (``"auto"``, ``"riccati"`` or ``"clarabel"``), ``qp_max_iter`` (200),
/// ``qp_tol`` (1e-7), ``time_limit`` (inf s). Statuses: 0 ok, 3 infeasible (the soft plan
/// violates a constraint, e.g. a start inside an obstacle's margin), 2 / 4 the fallback (the
/// previous plan shifted, else braking). Mode codes: 0 plan, 1 fallback.
#[pyclass(module = "nonholo._native", name = "Nmpc", skip_from_py_object)]
#[derive(Debug)]
pub struct PyNmpc {
    spec: ControllerSpec,
    /// One controller per row, built by the first :meth:`control` call.
    rows: RowMemory,
}

impl PyNmpc {
    /// The class of `spec` (its empty weights and bounds the planar models' defaults, so the
    /// getters and `to_dict` show the values used).
    fn checked(mut spec: ControllerSpec) -> PyResult<Self> {
        if let ControllerSpec::Nmpc(s) = &mut spec {
            s.settings = s.settings.clone().with_model_defaults(&nonholo_mpc::nmpc::ModelDefaults::planar());
        }
        planar(&spec, &World::default(), None, 0.01, Self::CLASS)?;
        Ok(Self { spec, rows: RowMemory::default() })
    }
}

planar_law!(
    PyNmpc,
    "Nmpc",
    "nmpc",
    &[
        ("q", &[Dim::Fixed(3)]),
        ("r", &[Dim::Fixed(2)]),
        ("p", &[Dim::Fixed(3)]),
        ("u_min", &[Dim::Fixed(2)]),
        ("u_max", &[Dim::Fixed(2)]),
        ("du_max", &[Dim::Fixed(2)]),
    ],
    &["du_max"],
    {
        /// One NMPC step at time ``t`` for ``x`` ``(3,)`` or ``(N, 3)`` among ``obstacles``
        /// (an ``ObstacleField``, a list of ``Obstacle`` or None): ``(u, status)`` as
        /// :meth:`FeedbackLinearization.control`. Each row keeps its controller (plan, warm
        /// start), built by the first call for its ``reference`` and obstacles; later calls
        /// must pass the same ones and the same number of rows until :meth:`reset`. ``dt`` and
        /// ``robot_radius`` describe the caller's world (the NMPC predicts with its own ``dt``
        /// and ``robot_radius``).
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
            self.rows.control_planar(
                py,
                &self.spec,
                Self::CLASS,
                x,
                t,
                reference,
                dt,
                obstacles,
                robot_radius,
            )
        }

        /// The last plan of row ``row``: predicted states ``(horizon + 1, 3)`` (from the
        /// measured state) and inputs ``(horizon, 2)``.
        #[pyo3(signature = (row = 0))]
        fn plan<'py>(
            &self,
            py: Python<'py>,
            #[pyo3(from_py_with = crate::convert::row_index)] row: usize,
        ) -> PyResult<(F64Array<'py>, F64Array<'py>)> {
            let PlanarController::Nmpc(c) = self.rows.row(row)? else {
                return Err(UnsupportedError::new_err("Nmpc: not this kind"));
            };
            plan_arrays(py, c)
        }

        /// What the last step of row ``row`` did: a dict with ``status`` (``"solved"``,
        /// ``"budget"``, ``"softened"``, ``"fallback_plan"``, ``"braking"``), ``sqp_iterations``,
        /// ``qp_iterations``, ``max_slack`` [m], ``step`` and ``solve_time`` [s].
        #[pyo3(signature = (row = 0))]
        fn info<'py>(
            &self,
            py: Python<'py>,
            #[pyo3(from_py_with = crate::convert::row_index)] row: usize,
        ) -> PyResult<Bound<'py, PyDict>> {
            let PlanarController::Nmpc(c) = self.rows.row(row)? else {
                return Err(UnsupportedError::new_err("Nmpc: not this kind"));
            };
            info_dict(py, c.info())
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
    }
);

/// A control-barrier-function safety filter (``docs/nmpc.md``) around a planar controller
/// ``inner``: each step it changes ``inner``'s command ``u_nom = (v, ω)`` as little as possible
/// (weights ``W``) so that every sensed obstacle's barrier ``h = d(p_l) − margin`` on the
/// look-ahead point ``p_l = p + l (cos θ, sin θ)`` keeps ``dh/dt ≥ −α h``; the command is
/// unchanged (mode 0) when no barrier binds, filtered (mode 1) otherwise, status 3 when no input
/// in the box keeps every barrier. Settings: ``lookahead`` (0.1 m), ``alpha`` (2 1/s),
/// ``robot_radius`` (0.2 m), ``margin`` (0.05 m), ``weights`` ((1, 0.1)), ``max_obstacles``
/// (8), ``sensing_range`` (2 m), ``u_min`` / ``u_max`` ((-1, -2) / (1, 2)), ``slack_weight``
/// (1e4).
#[pyclass(module = "nonholo._native", name = "SafetyFilter", skip_from_py_object)]
#[derive(Debug)]
pub struct PySafetyFilter {
    spec: ControllerSpec,
    /// One filter (and inner controller) per row, built by the first :meth:`control` call.
    rows: RowMemory,
}

impl PySpec for PySafetyFilter {
    type Spec = ControllerSpec;
    const CLASS: &'static str = "SafetyFilter";
    const TAG: Option<(&'static str, &'static str)> = Some(("kind", "safety_filter"));
    const ARRAYS: &'static [ArrayField] =
        &[("weights", &[Dim::Fixed(2)]), ("u_min", &[Dim::Fixed(2)]), ("u_max", &[Dim::Fixed(2)])];
    fn spec(&self) -> &ControllerSpec {
        &self.spec
    }
    fn from_spec(_py: Python<'_>, spec: ControllerSpec) -> PyResult<Self> {
        planar(&spec, &World::default(), None, 0.01, Self::CLASS)?;
        Ok(Self { spec, rows: RowMemory::default() })
    }
    fn repr_lead(&self, py: Python<'_>) -> PyResult<(Vec<String>, Vec<&'static str>)> {
        let ControllerSpec::SafetyFilter(c) = &self.spec else { return Ok((Vec::new(), Vec::new())) };
        let inner = controller_object(py, &c.inner)?;
        Ok((vec![inner.repr()?.to_string()], vec!["inner"]))
    }
}

spec_class!(PySafetyFilter, {
    #[new]
    #[pyo3(signature = (inner, **settings))]
    fn new(py: Python<'_>, inner: &Bound<'_, PyAny>, settings: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let inner_spec = controller_spec(inner, "inner")?;
        let kw = PyDict::new(py);
        if let Some(s) = settings {
            kw.update(s.as_mapping())?;
        }
        if kw.contains("inner")? {
            return Err(crate::errors::ParameterError::new_err(
                "SafetyFilter: give the inner controller positionally",
            ));
        }
        kw.set_item("inner", crate::spec::dict_of(py, &inner_spec)?)?;
        let spec: ControllerSpec = from_checked_kwargs(Some(&kw), Self::ARRAYS, Self::TAG, Self::CLASS)?;
        Self::from_spec(py, spec)
    }

    /// The wrapped controller (a copy).
    #[getter]
    fn inner<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let ControllerSpec::SafetyFilter(c) = &self.spec else {
            return Err(UnsupportedError::new_err("SafetyFilter: not this kind"));
        };
        controller_object(py, &c.inner)
    }

    /// One filtered step at time ``t`` for ``x`` ``(3,)`` or ``(N, 3)`` among ``obstacles``:
    /// ``(u, status)`` as :meth:`FeedbackLinearization.control`. Each row keeps its filter
    /// and inner controller, built by the first call for its ``reference`` and obstacles.
    #[pyo3(signature = (x, t, reference, dt = 0.01, obstacles = None, robot_radius = 0.0))]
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
        {
            self.rows.control_planar(
                py,
                &self.spec,
                Self::CLASS,
                x,
                t,
                reference,
                dt,
                obstacles,
                robot_radius,
            )
        }
    }

    /// Whether the last step of row ``row`` changed the command.
    #[pyo3(signature = (row = 0))]
    fn intervened(&self, #[pyo3(from_py_with = crate::convert::row_index)] row: usize) -> PyResult<bool> {
        match self.rows.row(row)? {
            PlanarController::SafetyFilter(c) => Ok(c.info().intervened),
            _ => Err(UnsupportedError::new_err("SafetyFilter: not this kind")),
        }
    }

    /// Forgets every row's filter and inner controller.
    fn reset(&mut self) {
        self.rows.reset();
    }

    /// Number of rows with a filter (0 before the first call / after ``reset()``).
    #[getter]
    fn n_rows(&self) -> usize {
        self.rows.memory.len()
    }
});

/// The spec of any controller object.
///
/// # Errors
/// `UnsupportedError` for an object that is not one of the controller classes.
pub(crate) fn controller_spec(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<ControllerSpec> {
    macro_rules! try_class {
        ($($ty:ty),*) => {$(
            if let Ok(c) = obj.cast::<$ty>() {
                return Ok(PySpec::spec(&*c.borrow()).clone());
            }
        )*};
    }
    try_class!(PyFeedbackLinearization, PyFlApf, PyPidHeading, PyMpcApf, PyNmpc, PySafetyFilter);
    try_class!(
        crate::linear_mpc::PyLinearMpc,
        crate::spherical_laws::PyTaylorPredictive,
        crate::spherical_laws::PySphericalFl,
        crate::spherical_laws::PySphericalNmpc,
        crate::spherical_laws::PyTorqueCascade
    );
    Err(UnsupportedError::new_err(format!(
        "`{name}` must be a controller (FeedbackLinearization, PidHeading, FlApf, LinearMpc, MpcApf, \
         Nmpc, SafetyFilter, TaylorPredictive, SphericalFl, SphericalNmpc or TorqueCascade), got {}",
        type_name(obj)
    )))
}

/// The Python object of a controller spec (for `law` getters and `System.agents`).
pub(crate) fn controller_object<'py>(py: Python<'py>, spec: &ControllerSpec) -> PyResult<Bound<'py, PyAny>> {
    let s = spec.clone();
    Ok(match spec {
        ControllerSpec::FeedbackLinearization(_) => {
            Bound::new(py, PyFeedbackLinearization::from_spec(py, s)?)?.into_any()
        }
        ControllerSpec::PidHeading(_) => Bound::new(py, PyPidHeading::from_spec(py, s)?)?.into_any(),
        ControllerSpec::FlApf(_) => Bound::new(py, PyFlApf::from_spec(py, s)?)?.into_any(),
        ControllerSpec::MpcApf(_) => Bound::new(py, PyMpcApf::from_spec(py, s)?)?.into_any(),
        ControllerSpec::Nmpc(_) => Bound::new(py, PyNmpc::from_spec(py, s)?)?.into_any(),
        ControllerSpec::SafetyFilter(_) => Bound::new(py, PySafetyFilter::from_spec(py, s)?)?.into_any(),
        ControllerSpec::SphericalNmpc(_) => {
            Bound::new(py, crate::spherical_laws::PySphericalNmpc::from_spec(py, s)?)?.into_any()
        }
        ControllerSpec::LinearMpc(_) => {
            Bound::new(py, crate::linear_mpc::PyLinearMpc::from_spec(py, s)?)?.into_any()
        }
        ControllerSpec::TaylorPredictive(_) => {
            Bound::new(py, crate::spherical_laws::PyTaylorPredictive::from_spec(py, s)?)?.into_any()
        }
        ControllerSpec::SphericalFl(_) => {
            Bound::new(py, crate::spherical_laws::PySphericalFl::from_spec(py, s)?)?.into_any()
        }
        ControllerSpec::TorqueCascade(_) => {
            Bound::new(py, crate::spherical_laws::PyTorqueCascade::from_spec(py, s)?)?.into_any()
        }
    })
}

pub(crate) fn register_controllers(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFeedbackLinearization>()?;
    m.add_class::<PyFlApf>()?;
    m.add_class::<PyPidHeading>()?;
    m.add_class::<PyMpcApf>()?;
    m.add_class::<PyNmpc>()?;
    m.add_class::<PySafetyFilter>()?;
    let names: Vec<&str> = STATUS_NAMES.iter().map(|s| s.name()).collect();
    m.add("STATUS_NAMES", PyTuple::new(m.py(), names)?)?;
    Ok(())
}
