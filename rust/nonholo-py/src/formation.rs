//! Formations (`nonholo_sim::formation`): `Formation` (a `FormationSpec`), `FormationScenario`,
//! `simulate_formation` (N formations × K robots, the GIL released, arrays handed to NumPy)
//! and the built-in formation scenarios.

use std::path::Path;

use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use nonholo_sim::formation::{
    builtin_formation_scenarios, ConvoyWindow, FormationScenario, FormationSim, FormationSpec,
    FormationTrajectory, Record, RobotMetrics,
};
use nonholo_sim::system::SpecError;

use crate::convert::{array, detached, f64_array, fmt_shape};
use crate::errors::{ParameterError, ShapeError};
use crate::spec::{spec_class, spec_err, PySpec};

/// A leader–follower formation (spec formation; see docs/formation.md).
///
/// Differential-drive robots (the default): the tracking controller ``ttc`` (``"npi"``,
/// ``"flc"`` (default), ``"pp"``, ``"dp"``, ``"pn"``) with its §13 gains, the ``preset`` the
/// rest starts from (``"spec"``: improved supervisor, consistent nPI weights, tie-break,
/// crossing rule; ``"report"``: the report's behaviour), and any field of a ``[formation]``
/// table as a keyword (``mode``, ``pn_fix``, ``robots``, ``followers``, ``starts``,
/// ``wheel_radius``, ``half_width``, ``dt``, ``filter_tau``, ``tie_break``, ``crossing``,
/// ``vac``, ``supervisor``, ``priority``, ``plan``, ``obstacles``).
///
/// Spherical robots: ``spherical={...}`` (the ``[formation.spherical]`` table: ``robot``,
/// ``horizon``, ``control_weight``, ``gains``, ``fd_step``, ``tau_max``,
/// ``obstacle_repulsion``, ``vehicle_repulsion``, ``max_error``; ``{}`` for every default) and
/// no ``ttc``; then ``mode``, ``followers``, ``starts``, ``dt``, ``vac``, ``supervisor``,
/// ``priority``, ``plan`` and ``obstacles`` apply. An unknown key or a bad value is a
/// ``ParameterError`` naming the field.
#[pyclass(module = "nonholo._native", name = "Formation", frozen, skip_from_py_object)]
#[derive(Debug, Clone)]
pub struct PyFormation {
    inner: FormationSpec,
}

impl PySpec for PyFormation {
    type Spec = FormationSpec;
    const CLASS: &'static str = "Formation";
    const TAG: Option<(&'static str, &'static str)> = None;
    const OPTIONAL: &'static [&'static str] = &[
        "mode",
        "pn_fix",
        "wheel_radius",
        "half_width",
        "dt",
        "filter_tau",
        "tie_break",
        "crossing",
        "vac",
        "supervisor",
        "priority",
        "ttc",
        "spherical",
    ];
    fn spec(&self) -> &FormationSpec {
        &self.inner
    }
    fn from_spec(_py: Python<'_>, spec: FormationSpec) -> PyResult<Self> {
        spec.validate().map_err(|e| spec_err(e, "Formation"))?;
        spec.field().map_err(|e| spec_err(e, "Formation"))?;
        spec.check_starts(&spec.starts, "starts").map_err(|e| spec_err(e, "Formation"))?;
        Ok(Self { inner: spec })
    }
}

spec_class!(PyFormation, {
    #[new]
    #[pyo3(signature = (ttc = None, **kwargs))]
    fn new(py: Python<'_>, ttc: Option<&str>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let table = PyDict::new(py);
        if let Some(k) = kwargs {
            table.update(k.as_mapping())?;
        }
        // A differential-drive formation names its controller (FLC unless given); a
        // spherical one has none.
        match ttc {
            Some(ttc) => table.set_item("ttc", ttc)?,
            None if !table.contains("spherical")? => table.set_item("ttc", "flc")?,
            None => {}
        }
        let spec: FormationSpec = crate::spec::from_kwargs(Some(&table), None, "Formation")?;
        Self::from_spec(py, spec)
    }

    /// Robots per formation ``K`` (the leader and the followers).
    #[getter]
    fn n_robots(&self) -> usize {
        self.inner.n_robots()
    }

    /// ``True`` for a formation of spherical robots.
    #[getter]
    fn is_spherical(&self) -> bool {
        self.inner.spherical.is_some()
    }

    /// The default label of a run: the controller's name (``"FLC"``) or ``"SPHERICAL"``.
    #[getter]
    fn label(&self) -> String {
        self.inner.label()
    }
});

/// A formation scenario: a base formation and the variants compared on it, each run from every
/// start row (``docs/scenarios.md``, "Formation scenarios"). Load one with
/// :func:`load_formation_scenario`.
#[pyclass(module = "nonholo._native", name = "FormationScenario", frozen, skip_from_py_object)]
#[derive(Debug, Clone)]
pub struct PyFormationScenario {
    inner: FormationScenario,
}

impl PySpec for PyFormationScenario {
    type Spec = FormationScenario;
    const CLASS: &'static str = "FormationScenario";
    const TAG: Option<(&'static str, &'static str)> = None;
    fn spec(&self) -> &FormationScenario {
        &self.inner
    }
    fn from_spec(_py: Python<'_>, spec: FormationScenario) -> PyResult<Self> {
        spec.validate().map_err(|e| spec_err(e, ""))?;
        Ok(Self { inner: spec })
    }
    fn repr_lead(&self, _py: Python<'_>) -> PyResult<(Vec<String>, Vec<&'static str>)> {
        let labels: Vec<String> =
            self.inner.variants().map(|v| v.into_iter().map(|(l, _)| l).collect()).unwrap_or_default();
        let lead = vec![
            format!("name={:?}", self.inner.name),
            format!("variants={labels:?}"),
            format!("duration={:?}", self.inner.duration),
        ];
        Ok((lead, vec!["name", "description", "duration", "formation", "variants", "starts", "metrics"]))
    }
}

spec_class!(PyFormationScenario, {
    /// Parses and validates a formation scenario written in TOML.
    #[staticmethod]
    fn from_toml(source: &str) -> PyResult<Self> {
        Ok(Self { inner: FormationScenario::from_toml_str(source).map_err(|e| spec_err(e, ""))? })
    }

    /// The scenario as TOML text.
    fn to_toml(&self) -> PyResult<String> {
        self.inner.to_toml_string().map_err(|e| spec_err(e, ""))
    }

    /// The compared variants as ``(label, Formation)`` pairs.
    fn variants(&self) -> PyResult<Vec<(String, PyFormation)>> {
        let v = self.inner.variants().map_err(|e| spec_err(e, ""))?;
        Ok(v.into_iter().map(|(l, spec)| (l, PyFormation { inner: spec })).collect())
    }

    /// The start rows, ``(N, K, 3)`` as nested lists (empty: each variant's ``starts``).
    #[getter]
    fn starts(&self) -> Vec<Vec<[f64; 3]>> {
        self.inner.starts.clone()
    }

    /// Steps of each run (``round(duration / dt)``).
    #[getter]
    fn steps(&self) -> PyResult<usize> {
        let v = self.inner.variants().map_err(|e| spec_err(e, ""))?;
        Ok(v.first().map_or(0, |(_, s)| self.inner.steps_for(s)))
    }

    /// Runs every variant (GIL released); ``[(label, result dict), ...]`` (see
    /// :func:`simulate_formation` for the dict).
    fn run<'py>(&self, py: Python<'py>) -> PyResult<Vec<(String, Bound<'py, PyDict>)>> {
        let inner = self.inner.clone();
        let result = detached(py, move || inner.run())?.map_err(|e| spec_err(e, ""))?;
        result.runs.into_iter().map(|r| Ok((r.label, trajectory_dict(py, r.trajectory)?))).collect()
    }
});

/// Start rows from ``None`` (the formation's ``starts``), a ``(K, 3)`` or an ``(N, K, 3)``
/// float64 array.
fn start_rows(obj: Option<&Bound<'_, PyAny>>, k: usize) -> PyResult<Option<Vec<Vec<[f64; 3]>>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(None) };
    let expected = format!("({k}, 3) or (N, {k}, 3)");
    let arr = f64_array(obj, "starts", &expected)?;
    let shape = arr.shape().to_vec();
    let ok = match shape.as_slice() {
        [kk, 3] => *kk == k,
        [n, kk, 3] => *kk == k && *n > 0,
        _ => false,
    };
    if !ok {
        return Err(ShapeError::new_err(format!(
            "`starts`: expected shape {expected}, got {}",
            fmt_shape(&shape)
        )));
    }
    let flat: Vec<f64> = arr.readonly().as_array().iter().copied().collect();
    Ok(Some(
        flat.chunks_exact(k * 3)
            .map(|row| row.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect())
            .collect(),
    ))
}

/// Runs ``N`` formations of ``formation`` for ``steps`` steps (the GIL released, formations
/// spread over threads when ``parallel``; a batch equals ``N`` single runs bit for bit).
///
/// ``starts``: ``None`` (one formation at ``formation.starts``), ``(K, 3)`` or ``(N, K, 3)``
/// poses, leader first. ``record``: ``"full"`` (every array) or ``"final"`` (final poses and
/// metrics only: large batches). Returns a dict: ``t (T+1,)``, ``dt``, ``spherical`` (bool),
/// ``pose (T+1, N, K, 3)``, ``target``/``weights (T, N, K, 3)``, ``command``/``wheels
/// (T, N, K, 2)`` (``[ω_R, ω_L]`` rad/s; for spherical robots the torques ``[τ_β, τ_φ]`` N·m
/// and the rolling rates ``[β̇, φ̇]`` rad/s, the weights ``(1, |F_O|/η_O, |F_V|/η_V)`` and
/// θ the direction of travel), ``stopped``/``saturated``/``crossing (T, N, K)`` bool,
/// ``robot_clearance``/
/// ``obstacle_clearance (T+1, N, K)``, ``p``/``q (T, N, K−1)``, ``convoy (T, N, K−1)`` bool,
/// ``metrics`` (name → ``(N, K)`` array) and ``windows (N, K−1, 6)`` (each follower's convoy
/// window: narrowed from / to, closed from / to [s] (NaN: never), the largest ``p`` [m], the
/// steps in the convoy).
#[pyfunction]
#[pyo3(signature = (formation, steps = 4000, starts = None, record = "full", parallel = true))]
fn simulate_formation<'py>(
    py: Python<'py>,
    formation: &Bound<'py, PyFormation>,
    #[pyo3(from_py_with = crate::convert::saturating_int)] steps: i64,
    starts: Option<&Bound<'py, PyAny>>,
    record: &str,
    parallel: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = formation.get().inner.clone();
    let record = match record {
        "full" => Record::Full,
        "final" => Record::Final,
        other => {
            return Err(ParameterError::new_err(format!(
                "`record`: expected \"full\" or \"final\", got {other:?}"
            )))
        }
    };
    let steps = usize::try_from(steps)
        .ok()
        .filter(|&s| (1..=nonholo_sim::formation::MAX_STEPS).contains(&s))
        .ok_or_else(|| {
            ParameterError::new_err(format!(
                "`steps`: must be in 1..={}, got {steps}",
                nonholo_sim::formation::MAX_STEPS
            ))
        })?;
    let rows = start_rows(starts, spec.n_robots())?;
    let sim = FormationSim::new(&spec, rows).map_err(|e| spec_err(e, "simulate_formation"))?;
    let tr = detached(py, move || sim.rollout(steps, record, parallel))?
        .map_err(|e: SpecError| spec_err(e, "simulate_formation"))?;
    trajectory_dict(py, tr)
}

/// The trajectory as the dict documented at [`simulate_formation`].
fn trajectory_dict(py: Python<'_>, tr: FormationTrajectory) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    let (t, n, k) = (tr.steps, tr.n, tr.k);
    let full = !tr.target.is_empty() || t == 0;
    d.set_item(
        "t",
        array(py, if full { tr.times() } else { vec![t as f64 * tr.dt] }, &[if full { t + 1 } else { 1 }])?,
    )?;
    d.set_item("dt", tr.dt)?;
    d.set_item("spherical", tr.spherical)?;
    let pose_rows = tr.pose.len() / (n * k * 3).max(1);
    d.set_item("pose", array(py, tr.pose, &[pose_rows, n, k, 3])?)?;
    if full {
        let rows = t;
        d.set_item("target", array(py, tr.target, &[rows, n, k, 3])?)?;
        d.set_item("weights", array(py, tr.weights, &[rows, n, k, 3])?)?;
        d.set_item("command", array(py, tr.command, &[rows, n, k, 2])?)?;
        d.set_item("wheels", array(py, tr.wheels, &[rows, n, k, 2])?)?;
        for (name, bit) in [("stopped", 1u8), ("saturated", 2), ("crossing", 4)] {
            let flags: Vec<bool> = tr.flags.iter().map(|f| f & bit != 0).collect();
            d.set_item(name, array(py, flags, &[rows, n, k])?)?;
        }
        d.set_item("robot_clearance", array(py, tr.robot_clearance, &[rows + 1, n, k])?)?;
        d.set_item("obstacle_clearance", array(py, tr.obstacle_clearance, &[rows + 1, n, k])?)?;
        d.set_item("p", array(py, tr.p, &[rows, n, k - 1])?)?;
        d.set_item("q", array(py, tr.q, &[rows, n, k - 1])?)?;
        let convoy: Vec<bool> = tr.convoy.iter().map(|&c| c != 0).collect();
        d.set_item("convoy", array(py, convoy, &[rows, n, k - 1])?)?;
    }
    d.set_item("metrics", metrics_dict(py, &tr.metrics, n, k)?)?;
    // One row per follower window, not a dict each: a batch of 10,000 formations built 20,000
    // dicts (and the garbage collector's passes over them) in a twelfth of the call's time.
    let windows: Vec<f64> = tr.windows.iter().flat_map(window_row).collect();
    d.set_item("windows", array(py, windows, &[n, k - 1, 6])?)?;
    Ok(d)
}

/// A convoy window as `[narrowed from, to, closed from, to, max p, convoy steps]` (NaN: never).
fn window_row(w: &ConvoyWindow) -> [f64; 6] {
    let [a, b] = w.narrowed.map_or([f64::NAN; 2], |(a, b)| [a, b]);
    let [c, e] = w.closed.map_or([f64::NAN; 2], |(c, e)| [c, e]);
    [a, b, c, e, w.max_p, w.convoy_steps as f64]
}

/// Metric name → `(N, K)` array.
fn metrics_dict<'py>(
    py: Python<'py>,
    m: &[RobotMetrics],
    n: usize,
    k: usize,
) -> PyResult<Bound<'py, PyDict>> {
    type Get = fn(&RobotMetrics) -> f64;
    let fields: [(&str, Get); 13] = [
        ("mse", |m| m.mse),
        ("mse_x", |m| m.mse_x),
        ("mse_y", |m| m.mse_y),
        ("mse_settled", |m| m.mse_settled),
        ("max_error_settled", |m| m.max_error_settled),
        ("min_robot_clearance", |m| m.min_robot_clearance),
        ("min_obstacle_clearance", |m| m.min_obstacle_clearance),
        ("max_command", |m| m.max_command),
        ("max_wheel", |m| m.max_wheel),
        ("noise", |m| m.noise),
        ("stopped_time", |m| m.stopped_steps as f64),
        ("longest_stop", |m| m.longest_stop),
        ("saturated_steps", |m| m.saturated_steps as f64),
    ];
    let d = PyDict::new(py);
    for (name, get) in fields {
        d.set_item(name, array(py, m.iter().map(get).collect::<Vec<f64>>(), &[n, k])?)?;
    }
    Ok(d)
}

/// A convoy window as a dict (times in seconds, `None` when never).
/// ``[(name, description), ...]`` of the built-in formation scenarios.
#[pyfunction]
fn list_formation_scenarios() -> Vec<(&'static str, &'static str)> {
    builtin_formation_scenarios()
}

/// A built-in formation scenario by name, or a TOML file.
#[pyfunction]
fn load_formation_scenario(name_or_path: &Bound<'_, PyAny>) -> PyResult<PyFormationScenario> {
    let text: String = name_or_path.str()?.extract()?;
    if let Some(sc) = FormationScenario::builtin(&text) {
        return Ok(PyFormationScenario { inner: sc });
    }
    let path = Path::new(&text);
    if path.is_file() {
        let src = std::fs::read_to_string(path)
            .map_err(|e| ParameterError::new_err(format!("cannot read {text:?}: {e}")))?;
        let sc = FormationScenario::from_toml_str(&src).map_err(|e| spec_err(e, &text))?;
        return Ok(PyFormationScenario { inner: sc });
    }
    let names: Vec<&str> = builtin_formation_scenarios().into_iter().map(|(n, _)| n).collect();
    Err(ParameterError::new_err(format!(
        "unknown formation scenario {text:?}: neither a built-in nor an existing file; built-ins: {}",
        names.join(", ")
    )))
}

pub(crate) fn register_formation(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFormation>()?;
    m.add_class::<PyFormationScenario>()?;
    m.add_function(wrap_pyfunction!(simulate_formation, m)?)?;
    m.add_function(wrap_pyfunction!(list_formation_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(load_formation_scenario, m)?)?;
    Ok(())
}
