//! Systems from Python: `System` (a thin builder of the [`SystemSpec`]: plant, agents with
//! their controllers, references, obstacles, robot radius, step, integrator, control
//! application), `simulate`, `BatchSim` (N environments stepped together) and `registry()`.
//! Every run goes through the system layer's build, the same as a scenario file's.

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use nonholo::integrate::Integrator;
use nonholo_sim::engine::{ControlApplication, Shift, MAX_RECORDED};
use nonholo_sim::system::registry::{CONTROLLERS, PLANTS};
use nonholo_sim::system::{AgentSpec, Batch, BuiltSystem, ControllerSpec, PlantSpec, SystemSpec};

use crate::controllers::{controller_object, controller_spec};
use crate::convert::{
    array, count, detached, f64_array, fmt_shape, positive, saturating_int, saturating_int_opt, seed_opt,
    type_name,
};
use crate::errors::{CoreResultExt, ParameterError, ShapeError, UnsupportedError};
use crate::models::plant_object;
use crate::obstacles::{extract_obstacles, PyObstacleField};
use crate::references::{extract_reference, reference_object};
use crate::spec::{dict_of, from_dict, spec_err, spec_repr, PySpec};
use crate::trajectory::trajectory_to_py;

/// The spec of a model object (`Unicycle`, `DiffDrive`, `SphericalRobot`).
///
/// # Errors
/// `UnsupportedError` for anything else.
pub(crate) fn plant_spec(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<PlantSpec> {
    if let Ok(m) = obj.cast::<crate::spherical_model::PySphericalRobot>() {
        return Ok(m.get().spec);
    }
    crate::controllers::model_spec(obj, name).map_err(|_| {
        UnsupportedError::new_err(format!(
            "`{name}` must be a Unicycle, a DiffDrive or a SphericalRobot, got {}",
            type_name(obj)
        ))
    })
}

/// A system (one environment): the plant model shared by its agents, each agent's controller
/// and reference, the obstacles (sensed by the controllers, checked by the monitor), the robot
/// disc radius, the step ``dt``, the ``integrator`` and how the control is applied over a step
/// (``control="held"``, the zero-order hold, or ``"every_stage"``: the controller evaluated
/// inside every RK stage, spec ``spherical.md`` §7). The same data as a scenario file's system
/// (``to_dict()``, ``System.from_dict``, ``to_toml()``, ``System.from_toml``, pickling).
///
/// ``controller`` is one controller (one agent) or a list of them (one agent each, leader
/// first); ``reference`` one reference, or a list (one per agent); ``agents`` (instead of
/// ``controller``) a list of dicts ``{"controller": ..., "reference": ..., "time_offset": ...,
/// "offset": (dx, dy), "name": ...}`` for per-agent references and phases.
#[pyclass(module = "nonholo._native", name = "System", frozen, skip_from_py_object)]
#[derive(Debug, Clone)]
pub struct PySystem {
    spec: SystemSpec,
}

impl PySpec for PySystem {
    type Spec = SystemSpec;
    const CLASS: &'static str = "System";
    const TAG: Option<(&'static str, &'static str)> = None;
    fn spec(&self) -> &SystemSpec {
        &self.spec
    }
    fn from_spec(_py: Python<'_>, spec: SystemSpec) -> PyResult<Self> {
        let nx = state_size(&spec.plant);
        // Check everything but the starts (a system need not carry its agents' x0).
        let mut probe = spec.clone();
        for a in &mut probe.agents {
            a.x0 = vec![0.0; nx];
        }
        probe.build(&Batch::default()).map_err(|e| spec_err(e, "System"))?;
        Ok(Self { spec })
    }
}

/// The state size of a plant spec.
fn state_size(plant: &PlantSpec) -> usize {
    nonholo_sim::scenario::state_names(plant).len()
}

/// One agent of keyword or dict form.
fn agent_of(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<AgentSpec> {
    if let Ok(d) = obj.cast::<PyDict>() {
        let controller = d
            .get_item("controller")?
            .ok_or_else(|| ParameterError::new_err(format!("`{name}`: needs a `controller`")))?;
        let mut agent = AgentSpec {
            name: d.get_item("name")?.map(|n| n.extract()).transpose()?,
            controller: controller_spec(&controller, &format!("{name}.controller"))?,
            x0: Vec::new(),
            reference: d
                .get_item("reference")?
                .filter(|r| !r.is_none())
                .map(|r| extract_reference(&r, "reference"))
                .transpose()?,
            shift: Shift::default(),
        };
        if let Some(t) = d.get_item("time_offset")? {
            agent.shift.time_offset = t.extract()?;
        }
        if let Some(o) = d.get_item("offset")? {
            agent.shift.offset = o.extract()?;
        }
        for key in d.keys() {
            let k: String = key.extract()?;
            if !["controller", "name", "reference", "time_offset", "offset"].contains(&k.as_str()) {
                return Err(ParameterError::new_err(format!(
                    "`{name}.{k}`: unknown field, expected one of controller, reference, time_offset, offset, name"
                )));
            }
        }
        return Ok(agent);
    }
    Ok(AgentSpec {
        name: None,
        controller: controller_spec(obj, name)?,
        x0: Vec::new(),
        reference: None,
        shift: Shift::default(),
    })
}

/// The system of Python arguments.
#[allow(clippy::too_many_arguments)]
fn system_of(
    model: &Bound<'_, PyAny>,
    controller: Option<&Bound<'_, PyAny>>,
    reference: &Bound<'_, PyAny>,
    agents: Option<&Bound<'_, PyAny>>,
    obstacles: Option<&Bound<'_, PyAny>>,
    robot_radius: f64,
    dt: f64,
    integrator: &str,
    control: &str,
) -> PyResult<SystemSpec> {
    let plant = plant_spec(model, "model")?;
    let mut list: Vec<AgentSpec> = match (controller, agents) {
        (Some(_), Some(_)) => return Err(ParameterError::new_err("give `controller` or `agents`, not both")),
        (None, None) => return Err(ParameterError::new_err("give `controller` (or `agents`)")),
        (Some(c), None) if c.cast::<PyList>().is_ok() => c
            .try_iter()?
            .enumerate()
            .map(|(i, c)| agent_of(&c?, &format!("controller[{i}]")))
            .collect::<PyResult<_>>()?,
        (Some(c), None) => vec![agent_of(c, "controller")?],
        (None, Some(a)) => a
            .try_iter()?
            .enumerate()
            .map(|(i, c)| agent_of(&c?, &format!("agents[{i}]")))
            .collect::<PyResult<_>>()?,
    };
    let shared = if let Ok(l) = reference.cast::<PyList>() {
        if l.len() != list.len() {
            return Err(ShapeError::new_err(format!(
                "`reference`: a list needs one reference per agent ({}), got {}",
                list.len(),
                l.len()
            )));
        }
        for (a, r) in list.iter_mut().zip(l.iter()) {
            a.reference = Some(extract_reference(&r, "reference")?);
        }
        list[0].reference.clone().unwrap_or_else(crate::evaluate::any_reference)
    } else {
        extract_reference(reference, "reference")?
    };
    let integrator = Integrator::from_name(integrator).py()?;
    let control = match control {
        "held" => ControlApplication::Held,
        "every_stage" => ControlApplication::EveryStage,
        other => {
            return Err(ParameterError::new_err(format!(
                "`control` must be \"held\" or \"every_stage\", got {other:?}"
            )))
        }
    };
    Ok(SystemSpec {
        plant,
        reference: shared,
        agents: std::mem::take(&mut list),
        obstacles: extract_obstacles(obstacles)?,
        robot_radius,
        dt,
        integrator,
        control,
    })
}

/// The start states of `x0` for `k` agents of `nx` states: `(nx,)` one environment of one
/// agent, `(N, nx)` with one agent, `(K, nx)` one environment of `K`, `(N, K, nx)`.
fn starts(x0: &Bound<'_, PyAny>, k: usize, nx: usize) -> PyResult<(Vec<f64>, usize)> {
    let expected =
        if k == 1 { format!("({nx},) or (N, {nx})") } else { format!("({k}, {nx}) or (N, {k}, {nx})") };
    let arr = f64_array(x0, "x0", &expected)?;
    let shape = arr.shape().to_vec();
    let ok = match shape.as_slice() {
        [n] => k == 1 && *n == nx,
        [a, b] => *b == nx && (k == 1 || *a == k),
        [_, a, b] => *a == k && *b == nx,
        _ => false,
    };
    if !ok {
        return Err(ShapeError::new_err(format!(
            "`x0`: expected shape {expected}, got {}",
            fmt_shape(&shape)
        )));
    }
    let v: Vec<f64> = arr.to_owned_array().iter().copied().collect();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        let row = i / (k * nx);
        return Err(ParameterError::new_err(format!("`x0[{row}]` contains NaN or infinity")));
    }
    let n = v.len() / (k * nx);
    Ok((v, n))
}

/// Per-environment shifts of a `shifts` argument: `(N,)` time offsets, or `(N, 3)` rows
/// `(time_offset, dx, dy)`.
fn shifts_of(obj: Option<&Bound<'_, PyAny>>, n: usize) -> PyResult<Option<Vec<Shift>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(None) };
    let arr = f64_array(obj, "shifts", "(N,) or (N, 3)")?;
    let shape = arr.shape().to_vec();
    let v: Vec<f64> = arr.to_owned_array().iter().copied().collect();
    let out: Vec<Shift> = match shape.as_slice() {
        [m] if *m == n => v.iter().map(|&t| Shift { time_offset: t, offset: [0.0, 0.0] }).collect(),
        [m, 3] if *m == n => {
            v.chunks_exact(3).map(|c| Shift { time_offset: c[0], offset: [c[1], c[2]] }).collect()
        }
        _ => {
            return Err(ShapeError::new_err(format!(
                "`shifts`: expected shape ({n},) or ({n}, 3), got {}",
                fmt_shape(&shape)
            )))
        }
    };
    Ok(Some(out))
}

/// Steps from `duration` or `steps`.
fn steps_of(dt: f64, duration: Option<f64>, steps: Option<i64>) -> PyResult<usize> {
    match (duration, steps) {
        (None, None) => Err(ParameterError::new_err("give `steps` or `duration`")),
        (Some(_), Some(_)) => Err(ParameterError::new_err("give `steps` or `duration`, not both")),
        (None, Some(s)) => count("steps", s, 0),
        (Some(d), None) => {
            if !d.is_finite() || d < 0.0 {
                return Err(ParameterError::new_err(format!("`duration` must be finite and >= 0, got {d}")));
            }
            let s = (d / dt).round();
            if s > MAX_RECORDED as f64 * 64.0 {
                return Err(ParameterError::new_err(format!("`duration` is too long for dt = {dt}")));
            }
            Ok(s as usize)
        }
    }
}

/// Checks a rollout's size before allocating it.
fn check_size(steps: usize, stride: usize, robots: usize) -> PyResult<()> {
    let recorded = (steps / stride).saturating_add(1);
    if recorded.saturating_mul(robots.max(1)) > MAX_RECORDED {
        return Err(ParameterError::new_err(format!(
            "rollout too large: {recorded} recorded samples x {robots} robots exceeds {MAX_RECORDED}; \
             use a larger `stride` or fewer steps"
        )));
    }
    Ok(())
}

/// The batch of a system over `x0` (and `shifts`).
fn batch_of(
    spec: &SystemSpec,
    x0: &Bound<'_, PyAny>,
    shifts: Option<&Bound<'_, PyAny>>,
    parallel: bool,
) -> PyResult<BuiltSystem> {
    let (starts, n) = starts(x0, spec.agents.len(), state_size(&spec.plant))?;
    let batch = Batch { starts: Some(starts), shifts: shifts_of(shifts, n)?, parallel, scalar_only: false };
    spec.build(&batch).map_err(|e| spec_err(e, "System"))
}

#[pymethods]
impl PySystem {
    #[new]
    #[pyo3(signature = (
        model, controller = None, reference = None, *, agents = None, obstacles = None, robot_radius = 0.0,
        dt = 0.01, integrator = "rk4", control = "held"
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model: &Bound<'_, PyAny>,
        controller: Option<&Bound<'_, PyAny>>,
        reference: Option<&Bound<'_, PyAny>>,
        agents: Option<&Bound<'_, PyAny>>,
        obstacles: Option<&Bound<'_, PyAny>>,
        robot_radius: f64,
        dt: f64,
        integrator: &str,
        control: &str,
    ) -> PyResult<Self> {
        let reference = reference.ok_or_else(|| ParameterError::new_err("give `reference`"))?;
        let spec = system_of(
            model,
            controller,
            reference,
            agents,
            obstacles,
            robot_radius,
            dt,
            integrator,
            control,
        )?;
        Self::from_spec(py, spec)
    }

    /// A batch of the system: one environment per start state (``x0``: ``(nx,)`` / ``(N, nx)``
    /// with one agent, ``(K, nx)`` / ``(N, K, nx)`` with ``K``), each environment's references
    /// shifted by ``shifts`` (``(N,)`` time offsets or ``(N, 3)`` rows ``(time_offset, dx,
    /// dy)``).
    #[pyo3(signature = (x0, *, shifts = None, parallel = true))]
    fn batch(
        &self,
        x0: &Bound<'_, PyAny>,
        shifts: Option<&Bound<'_, PyAny>>,
        parallel: bool,
    ) -> PyResult<PyBatchSim> {
        Ok(PyBatchSim::of(batch_of(&self.spec, x0, shifts, parallel)?, self.spec.clone()))
    }

    /// Simulates the system from ``x0`` (see :meth:`batch`) for ``steps`` steps or
    /// ``duration`` seconds, recording every ``stride``-th step; returns a ``Trajectory``. The
    /// GIL is released during the rollout.
    #[pyo3(signature = (x0, *, duration = None, steps = None, stride = 1, shifts = None, parallel = true))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        x0: &Bound<'py, PyAny>,
        duration: Option<f64>,
        #[pyo3(from_py_with = saturating_int_opt)] steps: Option<i64>,
        #[pyo3(from_py_with = saturating_int)] stride: i64,
        shifts: Option<&Bound<'py, PyAny>>,
        parallel: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut sim = self.batch(x0, shifts, parallel)?;
        let steps = steps_of(self.spec.dt, duration, steps)?;
        sim.rollout(py, steps as i64, stride)
    }

    /// The system as TOML text (what :meth:`from_toml` reads).
    fn to_toml(&self) -> PyResult<String> {
        let v = crate::spec::value_of(&self.spec)?;
        toml::to_string(&v).map_err(|e| ParameterError::new_err(format!("cannot write TOML: {e}")))
    }

    /// The system of TOML text (``to_toml()`` output, or a scenario file's system fields).
    #[staticmethod]
    fn from_toml(py: Python<'_>, source: &str) -> PyResult<Self> {
        let v: toml::Value =
            toml::from_str(source).map_err(|e| ParameterError::new_err(format!("System: {e}")))?;
        let spec: SystemSpec =
            nonholo_sim::system::checked::from_value(v, "", "").map_err(|e| spec_err(e, "System"))?;
        Self::from_spec(py, spec)
    }

    /// The spec as a dict (what :meth:`from_dict` reads).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        dict_of(py, &self.spec)
    }

    /// The system of a dict (``to_dict()`` output).
    #[classmethod]
    fn from_dict(
        _cls: &Bound<'_, pyo3::types::PyType>,
        py: Python<'_>,
        d: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        Self::from_spec(py, from_dict(d, "System", "")?)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyAny>,))> {
        crate::spec::reduce(slf)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<Self>().is_ok_and(|o| o.get().spec == self.spec)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        spec_repr(py, self)
    }

    /// The plant model (a model object).
    #[getter]
    fn model<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        plant_object(py, &self.spec.plant)
    }

    /// The agents' controllers (controller objects), leader first.
    #[getter]
    fn controllers<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.spec.agents.iter().map(|a| controller_object(py, &a.controller)).collect()
    }

    /// The shared reference (a reference object).
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        reference_object(py, &self.spec.reference)
    }

    /// The obstacles (an ``ObstacleField``).
    #[getter]
    fn obstacles(&self) -> PyResult<PyObstacleField> {
        PyObstacleField::of(self.spec.obstacles.clone())
    }

    /// Agents per environment.
    #[getter]
    fn n_agents(&self) -> usize {
        self.spec.agents.len()
    }

    /// Robot disc radius [m].
    #[getter]
    fn robot_radius(&self) -> f64 {
        self.spec.robot_radius
    }

    /// Step [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.spec.dt
    }

    /// Integrator name.
    #[getter]
    fn integrator(&self) -> &'static str {
        self.spec.integrator.name()
    }

    /// ``"held"`` or ``"every_stage"``.
    #[getter]
    fn control(&self) -> &'static str {
        self.spec.control.name()
    }
}

/// Closed-loop simulation of ``model`` under ``controller`` tracking ``reference`` from ``x0``
/// (``(nx,)`` or ``(N, nx)``; a 1-D ``x0`` is one environment, so ``x`` is ``(T+1, 1, nx)``):
/// ``System(model, controller, reference, obstacles=..., ...).simulate(x0, ...)``. ``nx`` is 3
/// for ``Unicycle`` / ``DiffDrive``; a ``SphericalRobot`` has ``nx`` = 7 under a
/// ``TorqueCascade`` (torque inputs) or 5 under ``TaylorPredictive`` / ``SphericalFl``
/// (velocity inputs). With ``obstacles`` the controllers sense them and the monitor fills
/// ``contacts`` (clearance of the robot disc of ``robot_radius``). ``controller`` may be a list
/// (one agent each): then ``x0`` is ``(K, nx)`` or ``(N, K, nx)`` and the arrays get an agent
/// axis.
///
/// Give either ``steps`` or ``duration`` (then ``steps = round(duration / dt)``). Every
/// ``stride``-th step is recorded. ``control="every_stage"`` evaluates the controller inside
/// every RK stage (memoryless controllers only). Each environment gets fresh controller memory.
/// ``parallel`` spreads environments over threads; the result is bit for bit the same either
/// way. The GIL is released during the rollout.
#[pyfunction]
#[pyo3(signature = (
    model, controller, reference, x0, *, dt = 0.01, duration = None, steps = None,
    integrator = "rk4", control = "held", stride = 1, parallel = true, obstacles = None,
    robot_radius = 0.0, shifts = None
))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    controller: &Bound<'py, PyAny>,
    reference: &Bound<'py, PyAny>,
    x0: &Bound<'py, PyAny>,
    dt: f64,
    duration: Option<f64>,
    #[pyo3(from_py_with = saturating_int_opt)] steps: Option<i64>,
    integrator: &str,
    control: &str,
    #[pyo3(from_py_with = saturating_int)] stride: i64,
    parallel: bool,
    obstacles: Option<&Bound<'py, PyAny>>,
    robot_radius: f64,
    shifts: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let dt = positive("dt", dt)?;
    let steps = steps_of(dt, duration, steps)?;
    let spec = system_of(
        model,
        Some(controller),
        reference,
        None,
        obstacles,
        robot_radius,
        dt,
        integrator,
        control,
    )?;
    let mut sim = PyBatchSim::of(batch_of(&spec, x0, shifts, parallel)?, spec);
    sim.rollout(py, steps as i64, stride)
}

/// ``N`` environments stepped together: one system (plant, agents, references, obstacles,
/// settings), fresh controller memory and its own states per environment (built like
/// :func:`simulate`, or by :meth:`System.batch`). Successive :meth:`rollout` calls continue
/// from the current states and time.
#[pyclass(module = "nonholo._native", name = "BatchSim", skip_from_py_object)]
pub struct PyBatchSim {
    inner: BuiltSystem,
    spec: SystemSpec,
    /// The step-by-step loop's episode bookkeeping ([`Episodes`]).
    episodes: Episodes,
}

/// The step-by-step loop's state beside the engine: the seed of the start-state noise, the
/// resets since it was set, the optional step limit and the steps since the last reset.
#[derive(Debug, Clone, Copy, Default)]
struct Episodes {
    seed: u64,
    resets: u64,
    max_steps: Option<usize>,
    steps: usize,
}

impl PyBatchSim {
    fn of(inner: BuiltSystem, spec: SystemSpec) -> Self {
        Self { inner, spec, episodes: Episodes::default() }
    }

    /// The shape of an `(N·K, width)` per-robot array as Python sees it: `(N, width)` with one
    /// agent, `(N, K, width)` with several (`width` 0: no last axis).
    fn robot_shape(&self, width: usize) -> Vec<usize> {
        let (n, k) = (self.inner.n_envs(), self.inner.n_agents());
        let mut shape = if k == 1 { vec![n] } else { vec![n, k] };
        if width > 0 {
            shape.push(width);
        }
        shape
    }

    /// A per-robot argument (`states`, `actions`) of `width` components, as flat numbers.
    fn robot_rows(&self, obj: &Bound<'_, PyAny>, name: &str, width: usize) -> PyResult<Vec<f64>> {
        let shape = self.robot_shape(width);
        let expected = fmt_shape(&shape);
        let arr = f64_array(obj, name, &expected)?;
        if arr.shape() != shape.as_slice() {
            return Err(ShapeError::new_err(format!(
                "`{name}`: expected shape {expected}, got {}",
                fmt_shape(arr.shape())
            )));
        }
        let v: Vec<f64> = arr.to_owned_array().iter().copied().collect();
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(ParameterError::new_err(format!(
                "`{name}[{}]` contains NaN or infinity",
                i / (width * self.inner.n_agents())
            )));
        }
        Ok(v)
    }

    /// The observation: the current states, shaped like [`PyBatchSim::states`].
    fn observation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, self.inner.states(), &self.robot_shape(self.inner.nx()))
    }

    /// `info["clearance"]` (with obstacles) and `info["robot_clearance"]` (with agents) at the
    /// current states.
    fn clearance_items(&self, py: Python<'_>, info: &Bound<'_, PyDict>) -> PyResult<()> {
        let robots = self.inner.n_envs() * self.inner.n_agents();
        let (obstacle, robot): (Vec<f64>, Vec<f64>) = (0..robots).map(|r| self.inner.clearances(r)).unzip();
        if !self.spec.obstacles.is_empty() {
            info.set_item("clearance", array(py, obstacle, &self.robot_shape(0))?)?;
        }
        if self.inner.n_agents() > 1 {
            info.set_item("robot_clearance", array(py, robot, &self.robot_shape(0))?)?;
        }
        Ok(())
    }

    /// Per-environment `any` of a per-robot flag.
    fn per_env(&self, flags: &[bool]) -> Vec<bool> {
        flags.chunks(self.inner.n_agents()).map(|c| c.iter().any(|&f| f)).collect()
    }
}

#[pymethods]
impl PyBatchSim {
    #[new]
    #[pyo3(signature = (
        model, controller, reference, x0, *, dt = 0.01, integrator = "rk4", control = "held", parallel = true,
        obstacles = None, robot_radius = 0.0, shifts = None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &Bound<'_, PyAny>,
        controller: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
        x0: &Bound<'_, PyAny>,
        dt: f64,
        integrator: &str,
        control: &str,
        parallel: bool,
        obstacles: Option<&Bound<'_, PyAny>>,
        robot_radius: f64,
        shifts: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let dt = positive("dt", dt)?;
        let spec = system_of(
            model,
            Some(controller),
            reference,
            None,
            obstacles,
            robot_radius,
            dt,
            integrator,
            control,
        )?;
        Ok(Self::of(batch_of(&spec, x0, shifts, parallel)?, spec))
    }

    /// Advances every environment ``steps`` steps and returns the recorded ``Trajectory``
    /// (every ``stride``-th step; its first sample is the current state). The GIL is released.
    #[pyo3(signature = (steps, stride = 1))]
    fn rollout<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = saturating_int)] steps: i64,
        #[pyo3(from_py_with = saturating_int)] stride: i64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let steps = count("steps", steps, 0)?;
        let stride = count("stride", stride, 1)?;
        check_size(steps, stride, self.inner.n_envs() * self.inner.n_agents())?;
        let sim = &mut self.inner;
        let traj = detached(py, || sim.rollout(steps, stride))?.py()?;
        trajectory_to_py(py, traj)
    }

    /// Current simulation time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    /// Number of environments ``N``.
    #[getter]
    fn n_envs(&self) -> usize {
        self.inner.n_envs()
    }

    /// Number of environments ``N`` (Gymnasium's name for :attr:`n_envs`).
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.n_envs()
    }

    /// Back to ``t0``: every robot at its start state (the ``x0`` the batch was built with), fresh
    /// controller memory, no halt, fresh collision monitors, the step count of :attr:`max_steps`
    /// at 0. Returns ``(obs, info)``: ``obs`` the states (as :attr:`states`), ``info`` ``{"t",
    /// "seed", "clearance" (with obstacles), "robot_clearance" (with agents)}``.
    ///
    /// ``noise`` (``(nx,)`` standard deviations, one per state component, 0 keeps a component)
    /// perturbs each robot's start state by a normal draw (angles wrapped) from the SplitMix64
    /// stream of robot ``r`` of the episode seed. ``seed`` sets the base seed (as Gymnasium's
    /// ``reset(seed=...)``); later resets without a seed continue with new, reproducible
    /// episode seeds (the base seed is 0 until one is given). ``states`` (shaped as
    /// :attr:`states`) starts the episode from those states instead (after the noise-free
    /// reset). Bad arguments raise ``ParameterError`` / ``ShapeError`` and change nothing.
    #[pyo3(signature = (seed = None, *, states = None, noise = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = seed_opt)] seed: Option<u64>,
        states: Option<&Bound<'py, PyAny>>,
        noise: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyDict>)> {
        let nx = self.inner.nx();
        let sigma = match noise.filter(|n| !n.is_none()) {
            Some(n) => {
                let arr = f64_array(n, "noise", format!("({nx},)"))?;
                if arr.shape() != [nx] {
                    return Err(ShapeError::new_err(format!(
                        "`noise`: expected shape ({nx},), got {}",
                        fmt_shape(arr.shape())
                    )));
                }
                Some(arr.to_owned_array().iter().copied().collect::<Vec<f64>>())
            }
            None => None,
        };
        let start = match states.filter(|s| !s.is_none()) {
            Some(s) => Some(self.robot_rows(s, "states", nx)?),
            None => None,
        };
        let mut ep = self.episodes;
        if let Some(s) = seed {
            ep.seed = s;
            ep.resets = 0;
        }
        let episode_seed = nonholo::math::SplitMix64::stream(ep.seed, ep.resets).next_u64();
        if start.is_some() && sigma.is_some() {
            return Err(ParameterError::new_err("`reset`: give `states` or `noise`, not both"));
        }
        // Every check before anything changes.
        if let Some(x) = &start {
            self.inner.check_states(x).py()?;
        }
        let inner = &mut self.inner;
        detached(py, || inner.reset(episode_seed, sigma.as_deref()))?.py()?;
        if let Some(x) = start {
            self.inner.set_states(&x).py()?;
        }
        ep.resets += 1;
        ep.steps = 0;
        self.episodes = ep;
        let info = PyDict::new(py);
        info.set_item("t", self.inner.time())?;
        info.set_item("seed", episode_seed)?;
        self.clearance_items(py, &info)?;
        Ok((self.observation(py)?, info))
    }

    /// Advances every environment one step with ``actions`` held over it in place of the
    /// controllers (``(N, nu)``, ``(N, K, nu)`` with agents; float32 and integer arrays convert
    /// exactly, as every array argument): the plant's saturation, the integrator, the halting
    /// rule and the collision monitors are those of :meth:`rollout`, so the inputs a controller
    /// would choose give the rollout's states bit for bit. The controllers are not called.
    ///
    /// Returns ``(obs, info)``: ``obs`` the new states; ``info`` ``{"t", "u" (the applied inputs
    /// after saturation), "status" (uint8 codes, ``nonholo.STATUS_NAMES``), "halted" (per
    /// robot), "terminated" ``(N,)`` (a robot of the environment is halted or touches an
    /// obstacle or another agent), "truncated" ``(N,)`` (:attr:`max_steps` steps since the last
    /// reset, not terminated), "halts" (``(env, agent, reason)`` of robots halted at this
    /// step), "clearance" (with obstacles), "robot_clearance" (with agents)}``. Environments are
    /// not reset automatically: halted robots stay where they stopped until :meth:`reset` or
    /// :attr:`states` moves them.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyDict>)> {
        let u = self.robot_rows(actions, "actions", self.inner.nu())?;
        let inner = &mut self.inner;
        let report = detached(py, || inner.step_inputs(&u))?.py()?;
        self.episodes.steps += 1;
        let k = self.inner.n_agents();
        let terminated = self.per_env(
            &report.halted.iter().zip(&report.in_contact).map(|(&h, &c)| h || c).collect::<Vec<_>>(),
        );
        let limit = self.episodes.max_steps.is_some_and(|m| self.episodes.steps >= m);
        let truncated: Vec<bool> = terminated.iter().map(|&t| limit && !t).collect();
        let info = PyDict::new(py);
        info.set_item("t", self.inner.time())?;
        info.set_item("u", array(py, report.u, &self.robot_shape(self.inner.nu()))?)?;
        info.set_item("status", array(py, report.status, &self.robot_shape(0))?)?;
        info.set_item("halted", array(py, report.halted, &self.robot_shape(0))?)?;
        info.set_item("terminated", array(py, terminated, &[self.inner.n_envs()])?)?;
        info.set_item("truncated", array(py, truncated, &[self.inner.n_envs()])?)?;
        let halts = PyList::empty(py);
        for (robot, reason) in report.halts {
            halts.append((robot / k, robot % k, reason))?;
        }
        info.set_item("halts", halts)?;
        self.clearance_items(py, &info)?;
        Ok((self.observation(py)?, info))
    }

    /// The step limit of :meth:`step`'s ``truncated`` flags (steps since the last
    /// :meth:`reset`; ``None``, the default, never truncates).
    #[getter]
    fn max_steps(&self) -> Option<usize> {
        self.episodes.max_steps
    }

    #[setter]
    fn set_max_steps(&mut self, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let value = match value {
            // Beyond i64 (no meaningful limit either way): refused, naming the field.
            Some(v) => match saturating_int_opt(v)? {
                Some(i64::MAX | i64::MIN) => {
                    return Err(ParameterError::new_err(format!(
                        "`max_steps`: must be in 1..2**63-1, got {v}"
                    )))
                }
                other => other,
            },
            None => None,
        };
        self.episodes.max_steps = value.map(|v| count("max_steps", v, 1)).transpose()?;
        Ok(())
    }

    /// Agents per environment ``K``.
    #[getter]
    fn n_agents(&self) -> usize {
        self.inner.n_agents()
    }

    /// Time step [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.settings().dt
    }

    /// Integration method name.
    #[getter]
    fn integrator(&self) -> &'static str {
        self.inner.settings().integrator.name()
    }

    /// ``"held"`` or ``"every_stage"``.
    #[getter]
    fn control(&self) -> &'static str {
        self.inner.settings().control.name()
    }

    /// Whether environments run in parallel.
    #[getter]
    fn parallel(&self) -> bool {
        self.inner.settings().parallel
    }

    /// True when rollouts run the registry's lane kernel (several environments per SIMD
    /// register: planar plants under FL or FL + APF among static circles, Model O's torque
    /// plant under its cascade without obstacles; one agent, unshifted references, held
    /// control). The results are the same bits either way.
    #[getter]
    fn uses_lanes(&self) -> bool {
        self.inner.uses_lanes()
    }

    /// Current states, ``(N, nx)`` (``(N, K, nx)`` with several agents; a copy). Settable:
    /// assigning an array of that shape moves every robot there (and clears halts; time,
    /// controller memory and the monitors' statistics are kept). Bad values raise
    /// ``ShapeError`` / ``ParameterError`` and change nothing.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.observation(py)
    }

    #[setter]
    fn set_states(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let x = self.robot_rows(value, "states", self.inner.nx())?;
        self.inner.set_states(&x).py()
    }

    /// The start states (the ``x0`` :meth:`reset` returns to), shaped as :attr:`states`.
    #[getter]
    fn start_states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, self.inner.start_states(), &self.robot_shape(self.inner.nx()))
    }

    /// The system the batch runs.
    #[getter]
    fn system(&self) -> PySystem {
        PySystem { spec: self.spec.clone() }
    }

    /// The plant model (a copy).
    #[getter]
    fn model<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        plant_object(py, &self.spec.plant)
    }

    fn __repr__(&self) -> String {
        let s = self.inner.settings();
        format!(
            "BatchSim(model={}, n_envs={}, n_agents={}, dt={:?}, integrator={:?}, time={:?}, uses_lanes={})",
            self.spec.plant.model(),
            self.inner.n_envs(),
            self.inner.n_agents(),
            s.dt,
            s.integrator.name(),
            self.inner.time(),
            if self.inner.uses_lanes() { "True" } else { "False" }
        )
    }
}

/// The registry of plants and controllers: ``{"controllers": [{"kind", "summary", "drives",
/// "modes", "has_memory", "defaults"}], "plants": [{"model", "summary", "defaults"}]}``, where
/// ``defaults`` is the spec with every default (a dict ``from_dict`` reads) and ``drives`` is
/// ``"planar"``, ``"spherical_velocity"`` or ``"spherical_torque"``.
#[pyfunction]
fn registry(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    let controllers = PyList::empty(py);
    for k in CONTROLLERS {
        let d = PyDict::new(py);
        d.set_item("kind", k.kind)?;
        d.set_item("summary", k.summary)?;
        d.set_item(
            "drives",
            match k.drives {
                nonholo_sim::system::registry::Drives::Planar => "planar",
                nonholo_sim::system::registry::Drives::SphericalVelocity => "spherical_velocity",
                nonholo_sim::system::registry::Drives::SphericalTorque => "spherical_torque",
            },
        )?;
        d.set_item("modes", k.modes.to_vec())?;
        d.set_item("has_memory", k.has_memory)?;
        let spec = ControllerSpec::default_of(k.kind).ok_or_else(|| ParameterError::new_err("registry"))?;
        d.set_item("defaults", dict_of(py, &spec)?)?;
        controllers.append(d)?;
    }
    out.set_item("controllers", controllers)?;
    let plants = PyList::empty(py);
    for p in PLANTS {
        let d = PyDict::new(py);
        d.set_item("model", p.model)?;
        d.set_item("summary", p.summary)?;
        let spec: PlantSpec = nonholo_sim::system::checked::from_value(
            toml::Value::Table(
                [("model".to_owned(), toml::Value::String(p.model.to_owned()))].into_iter().collect(),
            ),
            "",
            "model",
        )
        .map_err(|e| spec_err(e, "registry"))?;
        d.set_item("defaults", dict_of(py, &spec)?)?;
        plants.append(d)?;
    }
    out.set_item("plants", plants)?;
    Ok(out)
}

pub(crate) fn register_system(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySystem>()?;
    m.add_class::<PyBatchSim>()?;
    m.add_function(pyo3::wrap_pyfunction!(simulate, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(registry, m)?)?;
    Ok(())
}
