//! Simulation: `simulate`, `BatchSim`, and the metrics of a recorded trajectory.

use std::collections::BTreeMap;

use numpy::{dtype, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;

use nonholo::integrate::Integrator;
use nonholo::models::Dynamics;
use nonholo::reference::AnyReference;
use nonholo_sim::collision::Collider;
use nonholo_sim::metrics::{trajectory_metrics as metrics_of, MetricSettings};
use nonholo_sim::systems::{PlanarController, PlanarPlant};
use nonholo_sim::trajectory::Contacts;
use nonholo_sim::{BatchSim, Halt, SimSettings, Trajectory};

use crate::controllers::extract_controller;
use crate::convert::{array, count, detached, f64_array, fmt_shape, positive, rows, type_name};
use crate::errors::{CoreResultExt, ParameterError, ShapeError, UnsupportedError};
use crate::models::{extract_plant, plant_object};
use crate::references::extract_reference;
use crate::spherical::{PySphericalRobot, SphericalSim};

type Sim = BatchSim<PlanarPlant, PlanarController, AnyReference<f64>, 3, 2>;

/// The most `(recorded steps + 1) × environments` one rollout may record (about 7 GB of
/// arrays); larger requests are refused up front instead of exhausting memory.
const MAX_RECORDED: usize = 1 << 27;

/// The Python `Trajectory` class (`nonholo._trajectory.Trajectory`), imported once.
fn trajectory_class(py: Python<'_>) -> PyResult<&Bound<'_, PyAny>> {
    static CLASS: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    CLASS.import(py, "nonholo._trajectory", "Trajectory")
}

/// Moves a recorded Rust trajectory into a Python `Trajectory` (the buffers are handed to NumPy
/// without a copy).
pub(crate) fn trajectory_to_py(py: Python<'_>, traj: Trajectory) -> PyResult<Bound<'_, PyAny>> {
    let Trajectory {
        n_envs,
        nx,
        nu,
        dt,
        t,
        x,
        u,
        status,
        mode,
        err,
        reference,
        state_names,
        input_names,
        halts,
        contacts,
    } = traj;
    let t1 = t.len();
    let steps = t1.saturating_sub(1);
    let kw = PyDict::new(py);
    kw.set_item("t", array(py, t, &[t1])?)?;
    kw.set_item("x", array(py, x, &[t1, n_envs, nx])?)?;
    kw.set_item("u", array(py, u, &[steps, n_envs, nu])?)?;
    kw.set_item("status", array(py, status, &[steps, n_envs])?)?;
    kw.set_item("mode", array(py, mode, &[steps, n_envs])?)?;
    kw.set_item("err", array(py, err, &[t1, n_envs, 2])?)?;
    kw.set_item("reference", array(py, reference, &[t1, 2])?)?;
    kw.set_item("dt", dt)?;
    kw.set_item("state_names", state_names)?;
    kw.set_item("input_names", input_names)?;
    let halts: Vec<(usize, usize, String)> = halts.into_iter().map(|h| (h.env, h.step, h.reason)).collect();
    kw.set_item("halts", halts)?;
    if let Some(c) = contacts {
        let d = PyDict::new(py);
        d.set_item("robot_radius", c.robot_radius)?;
        d.set_item("clearance", array(py, c.clearance, &[t1, n_envs])?)?;
        d.set_item("min_clearance", array(py, c.min_clearance, &[n_envs])?)?;
        let collisions: Vec<f64> = c.collisions.iter().map(|&k| k as f64).collect();
        d.set_item("collisions", array(py, collisions, &[n_envs])?)?;
        d.set_item("time_in_collision", array(py, c.time_in_collision, &[n_envs])?)?;
        let events: Vec<(usize, usize, f64, usize)> = c
            .events
            .iter()
            .map(|e| {
                let other = match e.other {
                    Collider::Obstacle(i) | Collider::Robot(i) => i,
                };
                (e.env, e.step, e.time, other)
            })
            .collect();
        d.set_item("events", events)?;
        kw.set_item("contacts", d)?;
    }
    trajectory_class(py)?.call((), Some(&kw))
}

/// Checks a rollout's size before allocating it.
fn check_size(steps: usize, stride: usize, n_envs: usize) -> PyResult<()> {
    let recorded = (steps / stride).saturating_add(1);
    if recorded.saturating_mul(n_envs.max(1)) > MAX_RECORDED {
        return Err(ParameterError::new_err(format!(
            "rollout too large: {recorded} recorded samples x {n_envs} environments exceeds {MAX_RECORDED}; \
             use a larger `stride` or fewer steps"
        )));
    }
    Ok(())
}

/// A batch simulation of either plant family (their state sizes differ).
enum AnySim {
    /// Unicycle / differential drive (and a copy of the plant, for the `model` getter).
    Planar(Box<Sim>, PlanarPlant),
    /// The spherical robot (`spherical.rs`).
    Spherical(SphericalSim, PySphericalRobot),
}

impl AnySim {
    fn rollout(&mut self, steps: usize, stride: usize) -> nonholo::error::Result<Trajectory> {
        match self {
            Self::Planar(s, _) => s.rollout(steps, stride),
            Self::Spherical(s, _) => s.rollout(steps, stride),
        }
    }

    fn n_envs(&self) -> usize {
        match self {
            Self::Planar(s, _) => s.n_envs(),
            Self::Spherical(s, _) => s.n_envs(),
        }
    }

    fn time(&self) -> f64 {
        match self {
            Self::Planar(s, _) => s.time(),
            Self::Spherical(s, _) => s.time(),
        }
    }

    fn settings(&self) -> &SimSettings {
        match self {
            Self::Planar(s, _) => s.settings(),
            Self::Spherical(s, _) => s.settings(),
        }
    }

    /// Current states, row-major, and the state size.
    fn states(&self) -> (Vec<f64>, usize) {
        match self {
            Self::Planar(s, _) => {
                let n = s.n_envs();
                let mut out = Vec::with_capacity(n * 3);
                for i in 0..n {
                    out.extend_from_slice(s.state(i).as_slice());
                }
                (out, 3)
            }
            Self::Spherical(s, _) => s.states(),
        }
    }

    fn model_name(&self) -> &'static str {
        match self {
            Self::Planar(_, p) => p.info().name,
            Self::Spherical(_, m) => m.info_name(),
        }
    }
}

/// Builds a batch simulation from Python arguments (validated; nothing built on error). A
/// `SphericalRobot` model dispatches to the spherical batch (`spherical.rs`).
#[allow(clippy::too_many_arguments)]
fn build_sim(
    model: &Bound<'_, PyAny>,
    controller: &Bound<'_, PyAny>,
    reference: &Bound<'_, PyAny>,
    x0: &Bound<'_, PyAny>,
    dt: f64,
    integrator: &str,
    parallel: bool,
) -> PyResult<AnySim> {
    let spherical = model.cast::<PySphericalRobot>().ok().map(|m| m.get().clone());
    let planar = if spherical.is_some() { None } else { Some(extract_plant(model, "model")?) };
    let r = extract_reference(reference, "reference")?;
    let integrator = Integrator::from_name(integrator).py()?;
    positive("dt", dt)?;
    let settings = SimSettings { dt, integrator, t0: 0.0, parallel };
    match (spherical, planar) {
        (Some(m), _) => Ok(AnySim::Spherical(SphericalSim::build(&m, controller, r, x0, settings)?, m)),
        (None, Some(plant)) => {
            let ctrl = extract_controller(controller, "controller")?;
            let xs = rows::<3>(x0, "x0")?;
            Ok(AnySim::Planar(Box::new(BatchSim::new(plant, ctrl, r, &xs.rows, settings).py()?), plant))
        }
        (None, None) => Err(UnsupportedError::new_err("`model`: no plant")),
    }
}

/// Closed-loop simulation of ``model`` under ``controller`` tracking ``reference`` from ``x0``
/// (``(nx,)`` or ``(N, nx)``; a 1-D ``x0`` is one environment, so ``x`` is ``(T+1, 1, nx)``).
/// ``nx`` is 3 for ``Unicycle`` / ``DiffDrive``; a ``SphericalRobot`` has ``nx`` = 7 under a
/// ``TorqueCascade`` (torque inputs) or 5 under ``TaylorPredictive`` / ``SphericalFl``
/// (velocity inputs), and an environment whose state leaves the model's valid domain is halted
/// (``halts``, status ``"halted"``). A spherical law with obstacles also fills ``contacts``.
///
/// Give either ``steps`` or ``duration`` (then ``steps = round(duration / dt)``). Every
/// ``stride``-th step is recorded. The controller's memory is not used or changed: each
/// environment gets a fresh copy. ``parallel`` spreads environments over threads; the result is
/// bit for bit the same either way. The GIL is released during the rollout.
#[pyfunction]
#[pyo3(signature = (
    model, controller, reference, x0, *, dt = 0.01, duration = None, steps = None,
    integrator = "rk4", stride = 1, parallel = true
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
    steps: Option<i64>,
    integrator: &str,
    stride: i64,
    parallel: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let dt = positive("dt", dt)?;
    let steps = match (duration, steps) {
        (None, None) => return Err(ParameterError::new_err("give `steps` or `duration`")),
        (Some(_), Some(_)) => return Err(ParameterError::new_err("give `steps` or `duration`, not both")),
        (None, Some(s)) => count("steps", s, 0)?,
        (Some(d), None) => {
            if !d.is_finite() || d < 0.0 {
                return Err(ParameterError::new_err(format!("`duration` must be finite and >= 0, got {d}")));
            }
            let s = (d / dt).round();
            if s > usize::MAX as f64 / 2.0 {
                return Err(ParameterError::new_err(format!("`duration` is too long for dt = {dt}")));
            }
            s as usize
        }
    };
    let stride = count("stride", stride, 1)?;
    let mut sim = build_sim(model, controller, reference, x0, dt, integrator, parallel)?;
    check_size(steps, stride, sim.n_envs())?;
    let traj = detached(py, || sim.rollout(steps, stride))?.py()?;
    trajectory_to_py(py, traj)
}

/// ``N`` environments stepped together: one plant, one reference, one controller copy (with its
/// own memory) and state per environment. Successive :meth:`rollout` calls continue from the
/// current states and time.
#[pyclass(module = "nonholo._native", name = "BatchSim", skip_from_py_object)]
pub struct PyBatchSim {
    inner: AnySim,
}

#[pymethods]
impl PyBatchSim {
    #[new]
    #[pyo3(signature = (model, controller, reference, x0, *, dt = 0.01, integrator = "rk4", parallel = true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &Bound<'_, PyAny>,
        controller: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
        x0: &Bound<'_, PyAny>,
        dt: f64,
        integrator: &str,
        parallel: bool,
    ) -> PyResult<Self> {
        Ok(Self { inner: build_sim(model, controller, reference, x0, dt, integrator, parallel)? })
    }

    /// Advances every environment ``steps`` steps and returns the recorded ``Trajectory``
    /// (every ``stride``-th step; its first sample is the current state). The GIL is released.
    #[pyo3(signature = (steps, stride = 1))]
    fn rollout<'py>(&mut self, py: Python<'py>, steps: i64, stride: i64) -> PyResult<Bound<'py, PyAny>> {
        let steps = count("steps", steps, 0)?;
        let stride = count("stride", stride, 1)?;
        check_size(steps, stride, self.inner.n_envs())?;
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

    /// Whether environments run in parallel.
    #[getter]
    fn parallel(&self) -> bool {
        self.inner.settings().parallel
    }

    /// Current states, ``(N, nx)`` (a copy; ``nx`` = 3 planar, 5 or 7 spherical).
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.inner.n_envs();
        let (out, nx) = self.inner.states();
        array(py, out, &[n, nx])
    }

    /// The plant model (a copy).
    #[getter]
    fn model<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.inner {
            AnySim::Planar(_, p) => plant_object(py, p),
            AnySim::Spherical(_, m) => Ok(Bound::new(py, m.clone())?.into_any()),
        }
    }

    fn __repr__(&self) -> String {
        let s = self.inner.settings();
        format!(
            "BatchSim(model={}, n_envs={}, dt={:?}, integrator={:?}, time={:?})",
            self.inner.model_name(),
            self.inner.n_envs(),
            s.dt,
            s.integrator.name(),
            self.inner.time()
        )
    }
}

// ---- metrics ----

/// A float64 attribute of a trajectory object, with its expected shape checked.
fn attr_f64(
    traj: &Bound<'_, PyAny>,
    name: &str,
    shape: &[Option<usize>],
) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let obj = traj.getattr(name)?;
    let arr = f64_array(&obj, name, &shape_text(shape))?;
    let got = arr.shape().to_vec();
    check_shape(name, &got, shape)?;
    Ok((arr.to_owned_array().iter().copied().collect(), got))
}

fn shape_text(shape: &[Option<usize>]) -> String {
    let dims: Vec<String> =
        shape.iter().map(|d| d.map(|n| n.to_string()).unwrap_or_else(|| "*".into())).collect();
    if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    }
}

fn check_shape(name: &str, got: &[usize], want: &[Option<usize>]) -> PyResult<()> {
    let ok = got.len() == want.len() && got.iter().zip(want).all(|(g, w)| w.is_none_or(|w| w == *g));
    if ok {
        Ok(())
    } else {
        Err(ShapeError::new_err(format!(
            "`trajectory.{name}`: expected shape {}, got {}",
            shape_text(want),
            fmt_shape(got)
        )))
    }
}

/// Rebuilds the Rust trajectory from a Python `Trajectory` (copies; every shape checked, since
/// the metrics index the buffers by the shape).
fn trajectory_from_py(traj: &Bound<'_, PyAny>) -> PyResult<Trajectory> {
    let (t, tshape) = attr_f64(traj, "t", &[None])?;
    let t1 = tshape[0];
    if t1 == 0 {
        return Err(ShapeError::new_err("`trajectory.t`: expected at least one sample, got shape (0,)"));
    }
    let (x, xshape) = attr_f64(traj, "x", &[Some(t1), None, None])?;
    let (n, nx) = (xshape[1], xshape[2]);
    let (u, ushape) = attr_f64(traj, "u", &[Some(t1 - 1), Some(n), None])?;
    let nu = ushape[2];
    let (err, _) = attr_f64(traj, "err", &[Some(t1), Some(n), Some(2)])?;
    let (reference, _) = attr_f64(traj, "reference", &[Some(t1), Some(2)])?;
    let status = attr_u8(traj, "status", &[Some(t1 - 1), Some(n)])?;
    let mode = attr_u8(traj, "mode", &[Some(t1 - 1), Some(n)])?;
    let dt: f64 = traj.getattr("dt")?.extract()?;
    let state_names: Vec<String> = traj.getattr("state_names")?.extract()?;
    let input_names: Vec<String> = traj.getattr("input_names")?.extract()?;
    if input_names.len() != nu {
        return Err(ShapeError::new_err(format!(
            "`trajectory.input_names`: expected {nu} names (u has {nu} columns), got {}",
            input_names.len()
        )));
    }
    let halts_obj = traj.getattr("halts")?;
    let halts_list: Vec<(usize, usize, String)> = halts_obj.extract()?;
    let halts = halts_list.into_iter().map(|(env, step, reason)| Halt { env, step, reason }).collect();
    let contacts = contacts_from_py(traj, n)?;
    Ok(Trajectory {
        n_envs: n,
        nx,
        nu,
        dt,
        t,
        x,
        u,
        status,
        mode,
        err,
        reference,
        state_names,
        input_names,
        halts,
        contacts,
    })
}

/// The uint8 array attribute `name` of a Python `Trajectory`, shape-checked, copied out.
fn attr_u8(traj: &Bound<'_, PyAny>, name: &str, want: &[Option<usize>]) -> PyResult<Vec<u8>> {
    let obj = traj.getattr(name)?;
    let arr = obj.cast::<PyUntypedArray>().map_err(|_| {
        ShapeError::new_err(format!("`trajectory.{name}`: expected a uint8 array, got {}", type_name(&obj)))
    })?;
    if !arr.dtype().is_equiv_to(&dtype::<u8>(traj.py())) {
        return Err(ShapeError::new_err(format!("`trajectory.{name}`: expected dtype uint8")));
    }
    check_shape(name, arr.shape(), want)?;
    Ok(obj.cast::<PyArrayDyn<u8>>()?.to_owned_array().iter().copied().collect())
}

/// The per-environment collision statistics of `trajectory.contacts` (what the metrics read),
/// or `None` when it is `None`.
fn contacts_from_py(traj: &Bound<'_, PyAny>, n: usize) -> PyResult<Option<Contacts>> {
    let obj = traj.getattr("contacts")?;
    if obj.is_none() {
        return Ok(None);
    }
    let per_env = |key: &str| -> PyResult<Vec<f64>> {
        let v: Vec<f64> = obj.get_item(key)?.extract()?;
        if v.len() != n {
            return Err(ShapeError::new_err(format!(
                "`trajectory.contacts[{key:?}]`: expected shape ({n},), got ({},)",
                v.len()
            )));
        }
        Ok(v)
    };
    Ok(Some(Contacts {
        robot_radius: obj.get_item("robot_radius")?.extract()?,
        min_clearance: per_env("min_clearance")?,
        collisions: per_env("collisions")?.iter().map(|&k| k as u32).collect(),
        time_in_collision: per_env("time_in_collision")?,
        ..Contacts::default()
    }))
}

/// The metrics of every environment of a ``Trajectory``: a dict from metric name to a float64
/// array ``(N,)`` (computed in Rust by ``nonholo_sim::metrics::trajectory_metrics``).
#[pyfunction]
#[pyo3(signature = (trajectory, settle_threshold = 0.05))]
fn trajectory_metrics<'py>(
    py: Python<'py>,
    trajectory: &Bound<'py, PyAny>,
    settle_threshold: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let settings = MetricSettings { settle_threshold };
    settings.validate().py()?;
    let traj = trajectory_from_py(trajectory)?;
    let per_env: Vec<BTreeMap<String, f64>> =
        detached(py, || (0..traj.n_envs).map(|env| metrics_of(&traj, env, &settings)).collect::<Vec<_>>())?;
    let out = PyDict::new(py);
    let keys: Vec<String> = match per_env.first() {
        Some(m) => m.keys().cloned().collect(),
        // No environment: still report the keys (of an empty-shaped result) so callers can rely on them.
        None => Vec::new(),
    };
    for key in keys {
        let col: Vec<f64> = per_env.iter().map(|m| m.get(&key).copied().unwrap_or(f64::NAN)).collect();
        let n = col.len();
        out.set_item(key, array(py, col, &[n])?)?;
    }
    Ok(out)
}

pub(crate) fn register_sim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(pyo3::wrap_pyfunction!(simulate, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(trajectory_metrics, m)?)?;
    m.add_class::<PyBatchSim>()?;
    Ok(())
}
