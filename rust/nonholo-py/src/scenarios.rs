//! Scenarios from Python: `Scenario` (a thin builder of [`nonholo_sim::scenario::Scenario`]:
//! the same data as a TOML file, as a dict, a pickle), the built-in list, loading and running.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList};

use nonholo::error::Error;
use nonholo_sim::scenario::{builtin_scenarios, Scenario, ScenarioError, ScenarioResult};

use crate::convert::{detached, type_name};
use crate::errors::{ParameterError, SolverError, UnsupportedError};
use crate::spec::{spec_class, PySpec};
use crate::system::PySystem;
use crate::trajectory::trajectory_to_py;

/// Maps a scenario error: the message starts with the field path (`reference.radius: must be
/// > 0`), which is also set as the exception's `path` attribute.
fn scenario_err(py: Python<'_>, e: ScenarioError) -> PyErr {
    let msg = e.to_string();
    let err = match &e {
        ScenarioError::Core { source: Error::Singular { .. }, .. } => SolverError::new_err(msg),
        ScenarioError::Core { source: Error::Unsupported { .. }, .. } => UnsupportedError::new_err(msg),
        _ => ParameterError::new_err(msg),
    };
    // Best effort: the attribute is a convenience, the message already carries the path.
    let _ = err.value(py).setattr("path", e.path());
    err
}

fn known_names() -> String {
    builtin_scenarios().iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// Resolves a built-in name, a path (str or `os.PathLike`) or a `Scenario` object.
fn resolve(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    if let Ok(s) = obj.cast::<PyScenario>() {
        return Ok(s.get().inner.clone());
    }
    if let Ok(n) = obj.extract::<String>() {
        if let Some(s) = Scenario::builtin(&n) {
            return Ok(s);
        }
    }
    let Ok(path) = obj.extract::<PathBuf>() else {
        return Err(UnsupportedError::new_err(format!(
            "`name_or_path` must be a scenario name, a path or a Scenario, got {}",
            type_name(obj)
        )));
    };
    if path.is_file() {
        return Scenario::from_path(&path).map_err(|e| scenario_err(py, e));
    }
    let what =
        if path.exists() { "is not a file" } else { "is neither a built-in scenario nor an existing file" };
    Err(ParameterError::new_err(format!(
        "unknown scenario {:?}: {what}; known scenarios: {}",
        path.display().to_string(),
        known_names()
    )))
}

/// A scenario: metadata (name, description, duration, seed, metrics), one system (plant,
/// reference, obstacles, agents, step, integrator, control application) and what is compared
/// (several controllers, each run on every start state).
///
/// Load one with :func:`load_scenario` (a built-in name or a TOML file),
/// :meth:`Scenario.from_toml` or :meth:`Scenario.from_dict` (the TOML file as a dict, e.g. an
/// edited ``to_dict()``); :meth:`run` simulates it. The format is described in
/// ``docs/scenarios.md``; unknown keys and wrong types are errors naming the field.
#[pyclass(module = "nonholo._native", name = "Scenario", frozen, skip_from_py_object)]
#[derive(Debug, Clone)]
pub struct PyScenario {
    inner: Scenario,
}

impl PySpec for PyScenario {
    type Spec = Scenario;
    const CLASS: &'static str = "Scenario";
    const TAG: Option<(&'static str, &'static str)> = None;
    fn spec(&self) -> &Scenario {
        &self.inner
    }
    fn from_spec(py: Python<'_>, spec: Scenario) -> PyResult<Self> {
        spec.validate().map_err(|e| scenario_err(py, e))?;
        Ok(Self { inner: spec })
    }
    fn repr_lead(&self, _py: Python<'_>) -> PyResult<(Vec<String>, Vec<&'static str>)> {
        let lead = vec![
            format!("name={:?}", self.inner.name),
            format!("model={:?}", self.inner.plant.model()),
            format!("controllers={:?}", self.controllers()),
            format!("n_robots={}", self.n_robots()),
            format!("n_agents={}", self.inner.n_agents()),
            format!("dt={:?}", self.inner.dt),
            format!("duration={:?}", self.inner.duration),
        ];
        // The repr is a summary: the lead only.
        let all = [
            "name",
            "description",
            "dt",
            "duration",
            "integrator",
            "control",
            "seed",
            "robot_radius",
            "plant",
            "reference",
            "controllers",
            "initial",
            "agents",
            "obstacles",
            "metrics",
        ];
        Ok((lead, all.to_vec()))
    }
}

spec_class!(PyScenario, {
    /// Parses and validates a scenario written in TOML.
    #[staticmethod]
    fn from_toml(py: Python<'_>, source: &str) -> PyResult<Self> {
        Ok(Self { inner: Scenario::from_toml_str(source).map_err(|e| scenario_err(py, e))? })
    }

    /// The scenario as TOML text (what :meth:`from_toml` reads back).
    fn to_toml(&self, py: Python<'_>) -> PyResult<String> {
        self.inner.to_toml_string().map_err(|e| scenario_err(py, e))
    }

    /// Runs every controller on every robot; returns a ``ScenarioResult``. The GIL is released.
    fn run<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        run_to_py(py, &self.inner)
    }

    /// Every controller's system, as ``(label, System)`` pairs in file order (the agents'
    /// ``x0`` are those of the first start state; the scenario runs every start).
    fn systems(&self, py: Python<'_>) -> PyResult<Vec<(String, PySystem)>> {
        self.inner
            .systems()
            .into_iter()
            .map(|(label, spec)| Ok((label, PySystem::from_spec(py, spec)?)))
            .collect()
    }

    /// The start state of every environment, ``(N, K * nx)`` (``initial.states`` rows, then
    /// the random ones).
    #[getter]
    fn starts(&self, py: Python<'_>) -> PyResult<Vec<Vec<f64>>> {
        let batch = self.inner.batch().map_err(|e| scenario_err(py, e))?;
        let width = nonholo_sim::scenario::state_names(&self.inner.plant).len() * self.inner.n_agents();
        Ok(batch.starts.unwrap_or_default().chunks(width.max(1)).map(<[f64]>::to_vec).collect())
    }

    /// Short identifier.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// One-line description.
    #[getter]
    fn description(&self) -> &str {
        &self.inner.description
    }

    /// Step [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt
    }

    /// Simulated time [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }

    /// Number of steps, ``round(duration / dt)``.
    #[getter]
    fn steps(&self) -> usize {
        self.inner.steps()
    }

    /// Integrator name.
    #[getter]
    fn integrator(&self) -> &'static str {
        self.inner.integrator.name()
    }

    /// ``"held"`` or ``"every_stage"``.
    #[getter]
    fn control(&self) -> &'static str {
        self.inner.control.name()
    }

    /// Seed of the seeded parts (random starts), recorded in the results.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    /// Plant model name (``"unicycle"``, ``"diffdrive"``, ``"spherical"``).
    #[getter]
    fn model(&self) -> &'static str {
        self.inner.plant.model()
    }

    /// Controller labels, in file order (the full tables are in ``to_dict()["controllers"]``).
    #[getter]
    fn controllers(&self) -> Vec<String> {
        self.inner.controllers.iter().map(|c| c.label().to_owned()).collect()
    }

    /// Number of environments (start states).
    #[getter]
    fn n_robots(&self) -> usize {
        self.inner.initial.states.len() + self.inner.initial.random.as_ref().map_or(0, |r| r.count)
    }

    /// Agents per environment.
    #[getter]
    fn n_agents(&self) -> usize {
        self.inner.n_agents()
    }
});

/// `nonholo._trajectory.ScenarioResult` / `RunResult`, imported once.
fn result_classes(py: Python<'_>) -> PyResult<(&Bound<'_, PyAny>, &Bound<'_, PyAny>)> {
    static RESULT: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    static RUN: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    Ok((
        RESULT.import(py, "nonholo._trajectory", "ScenarioResult")?,
        RUN.import(py, "nonholo._trajectory", "RunResult")?,
    ))
}

fn run_to_py<'py>(py: Python<'py>, scenario: &Scenario) -> PyResult<Bound<'py, PyAny>> {
    let result = detached(py, || scenario.run())?.map_err(|e| scenario_err(py, e))?;
    result_to_py(py, result)
}

fn result_to_py(py: Python<'_>, result: ScenarioResult) -> PyResult<Bound<'_, PyAny>> {
    let json = result.to_json();
    let obstacles = obstacle_outlines(py, &result)?;
    let ScenarioResult {
        name,
        description,
        seed,
        control,
        n_agents,
        runs,
        trajectories,
        robot_radius,
        mode_names,
        ..
    } = result;
    let (result_cls, run_cls) = result_classes(py)?;
    let py_runs = PyList::empty(py);
    for r in runs {
        let kw = PyDict::new(py);
        kw.set_item("controller", r.controller)?;
        kw.set_item("kind", r.kind)?;
        kw.set_item("robot", r.robot)?;
        let metrics = PyDict::new(py);
        for (k, v) in r.metrics {
            metrics.set_item(k, v)?;
        }
        kw.set_item("metrics", metrics)?;
        kw.set_item("agent", r.agent)?;
        kw.set_item("wrappers", r.wrappers)?;
        py_runs.append(run_cls.call((), Some(&kw))?)?;
    }
    let trajs = PyDict::new(py);
    for (label, traj) in trajectories {
        trajs.set_item(label, trajectory_to_py(py, traj)?)?;
    }
    let kw = PyDict::new(py);
    kw.set_item("name", name)?;
    kw.set_item("description", description)?;
    kw.set_item("runs", py_runs)?;
    kw.set_item("trajectories", trajs)?;
    kw.set_item("seed", seed)?;
    kw.set_item("json", json)?;
    kw.set_item("obstacles", obstacles)?;
    kw.set_item("robot_radius", robot_radius)?;
    kw.set_item("control", control)?;
    kw.set_item("n_agents", n_agents)?;
    kw.set_item("mode_names", mode_names)?;
    result_cls.call((), Some(&kw))
}

/// Instants at which moving obstacles are drawn.
const OUTLINE_INSTANTS: usize = 6;

/// Per obstacle: `{"outlines": [(M, 2) arrays], "times": [...], "moving": bool}`, world
/// coordinates; a static obstacle has one outline, a moving one `OUTLINE_INSTANTS` over the run.
fn obstacle_outlines<'py>(py: Python<'py>, result: &ScenarioResult) -> PyResult<Bound<'py, PyList>> {
    let field = &result.obstacles;
    let t_end = result.trajectories.first().and_then(|(_, t)| t.t.last().copied()).unwrap_or(0.0);
    let out = PyList::empty(py);
    for i in 0..field.len() {
        let moving = !field.obstacles()[i].motion.is_static();
        let n = if moving { OUTLINE_INSTANTS } else { 1 };
        let times: Vec<f64> =
            (0..n).map(|k| if n == 1 { 0.0 } else { t_end * k as f64 / (n - 1) as f64 }).collect();
        let outlines = PyList::empty(py);
        for &t in &times {
            let mut pts = Vec::new();
            field.outline(i, t, 64, &mut pts);
            outlines.append(numpy::PyArray2::from_vec2(
                py,
                &pts.iter().map(|p| p.to_vec()).collect::<Vec<_>>(),
            )?)?;
        }
        let entry = PyDict::new(py);
        entry.set_item("outlines", outlines)?;
        entry.set_item("times", times)?;
        entry.set_item("moving", moving)?;
        out.append(entry)?;
    }
    Ok(out)
}

/// The built-in scenarios as ``(name, description)`` pairs.
#[pyfunction]
fn list_scenarios() -> Vec<(&'static str, &'static str)> {
    builtin_scenarios()
}

/// The TOML source of the built-in scenario ``name`` (a starting point for your own file).
///
/// Raises ``ParameterError`` for an unknown name, listing the known ones.
#[pyfunction]
fn builtin_source(name: &str) -> PyResult<&'static str> {
    Scenario::builtin_source(name).ok_or_else(|| {
        ParameterError::new_err(format!("unknown scenario {name:?}; known scenarios: {}", known_names()))
    })
}

/// Loads a scenario: a built-in name (see :func:`list_scenarios`) or the path of a TOML file.
///
/// Raises ``ParameterError`` for an unknown name (listing the known ones) or a bad file (the
/// message and the ``path`` attribute name the field, e.g. ``reference.radius``).
#[pyfunction]
fn load_scenario(py: Python<'_>, name_or_path: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
    Ok(PyScenario { inner: resolve(py, name_or_path)? })
}

/// Loads (as :func:`load_scenario`; a ``Scenario`` is also accepted) and runs a scenario;
/// returns a ``ScenarioResult``. The GIL is released during the run.
#[pyfunction]
fn run_scenario<'py>(py: Python<'py>, name_or_path: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let scenario = resolve(py, name_or_path)?;
    run_to_py(py, &scenario)
}

pub(crate) fn register_scenarios(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScenario>()?;
    m.add_function(pyo3::wrap_pyfunction!(list_scenarios, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(builtin_source, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(load_scenario, m)?)?;
    m.add_function(pyo3::wrap_pyfunction!(run_scenario, m)?)?;
    Ok(())
}
