//! Recorded trajectories between Rust and Python: a rollout's buffers handed to the Python
//! `Trajectory` (no copy), a Python `Trajectory` read back for the metrics, and
//! `trajectory_metrics`.
//!
//! Shapes: with one agent per environment, `x (T+1, N, nx)`, `u (T, N, nu)`, … as always; with
//! `K > 1` agents the agent axis follows the environment axis: `x (T+1, N, K, nx)`.

use std::collections::BTreeMap;

use numpy::{dtype, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;

use nonholo_sim::engine::monitor::Collider;
use nonholo_sim::metrics::{trajectory_metrics as metrics_of, MetricSettings};
use nonholo_sim::{Contacts, Halt, Trajectory};

use crate::convert::{array, detached, f64_array, fmt_shape, type_name};
use crate::errors::{CoreResultExt, ShapeError};

/// The Python `Trajectory` class (`nonholo._trajectory.Trajectory`), imported once.
fn trajectory_class(py: Python<'_>) -> PyResult<&Bound<'_, PyAny>> {
    static CLASS: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    CLASS.import(py, "nonholo._trajectory", "Trajectory")
}

/// The robots' axes of an array: `[N]` with one agent, `[N, K]` with several.
fn robot_axes(n_envs: usize, n_agents: usize) -> Vec<usize> {
    if n_agents == 1 {
        vec![n_envs]
    } else {
        vec![n_envs, n_agents]
    }
}

/// `lead ++ robots ++ tail`.
fn shape(lead: &[usize], robots: &[usize], tail: &[usize]) -> Vec<usize> {
    [lead, robots, tail].concat()
}

/// A monitor's record as the dict of `Trajectory.contacts` / `Trajectory.robot_contacts`.
fn contacts_to_py<'py>(
    py: Python<'py>,
    c: Contacts,
    t1: usize,
    robots: &[usize],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("robot_radius", c.robot_radius)?;
    d.set_item("clearance", array(py, c.clearance, &shape(&[t1], robots, &[]))?)?;
    d.set_item("min_clearance", array(py, c.min_clearance, robots)?)?;
    let collisions: Vec<f64> = c.collisions.iter().map(|&k| k as f64).collect();
    d.set_item("collisions", array(py, collisions, robots)?)?;
    d.set_item("time_in_collision", array(py, c.time_in_collision, robots)?)?;
    let events: Vec<(usize, usize, usize, f64, usize)> = c
        .events
        .iter()
        .map(|e| {
            let other = match e.other {
                Collider::Obstacle(i) | Collider::Robot(i) => i,
            };
            (e.env, e.agent, e.step, e.time, other)
        })
        .collect();
    d.set_item("events", events)?;
    Ok(d)
}

/// Moves a recorded Rust trajectory into a Python `Trajectory` (the buffers are handed to NumPy
/// without a copy).
pub(crate) fn trajectory_to_py(py: Python<'_>, traj: Trajectory) -> PyResult<Bound<'_, PyAny>> {
    let Trajectory {
        n_envs,
        n_agents,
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
        per_robot_reference,
        state_names,
        state_units,
        input_names,
        input_units,
        halts,
        contacts,
        robot_contacts,
    } = traj;
    let t1 = t.len();
    let steps = t1.saturating_sub(1);
    let robots = robot_axes(n_envs, n_agents);
    let kw = PyDict::new(py);
    kw.set_item("t", array(py, t, &[t1])?)?;
    kw.set_item("x", array(py, x, &shape(&[t1], &robots, &[nx]))?)?;
    kw.set_item("u", array(py, u, &shape(&[steps], &robots, &[nu]))?)?;
    kw.set_item("status", array(py, status, &shape(&[steps], &robots, &[]))?)?;
    kw.set_item("mode", array(py, mode, &shape(&[steps], &robots, &[]))?)?;
    kw.set_item("err", array(py, err, &shape(&[t1], &robots, &[2]))?)?;
    let ref_shape = if per_robot_reference { shape(&[t1], &robots, &[2]) } else { vec![t1, 2] };
    kw.set_item("reference", array(py, reference, &ref_shape)?)?;
    kw.set_item("dt", dt)?;
    kw.set_item("state_names", state_names)?;
    kw.set_item("input_names", input_names)?;
    kw.set_item("state_units", state_units)?;
    kw.set_item("input_units", input_units)?;
    kw.set_item("n_agents", n_agents)?;
    let halts: Vec<(usize, usize, String, usize)> =
        halts.into_iter().map(|h| (h.env, h.step, h.reason, h.agent)).collect();
    kw.set_item("halts", halts)?;
    if let Some(c) = contacts {
        kw.set_item("contacts", contacts_to_py(py, c, t1, &robots)?)?;
    }
    if let Some(c) = robot_contacts {
        kw.set_item("robot_contacts", contacts_to_py(py, c, t1, &robots)?)?;
    }
    trajectory_class(py)?.call((), Some(&kw))
}

// ---- metrics ----

/// A float64 attribute of a trajectory object, with its expected shape checked.
fn attr_f64(
    traj: &Bound<'_, PyAny>,
    name: &str,
    shape: &[Option<usize>],
) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let obj = traj.getattr(name)?;
    let arr = f64_array(&obj, name, shape_text(shape))?;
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
/// the metrics index the buffers by the shape). The agent axis, when there is one, is folded
/// into the robots.
fn trajectory_from_py(traj: &Bound<'_, PyAny>) -> PyResult<Trajectory> {
    let (t, tshape) = attr_f64(traj, "t", &[None])?;
    let t1 = tshape[0];
    if t1 == 0 {
        return Err(ShapeError::new_err("`trajectory.t`: expected at least one sample, got shape (0,)"));
    }
    let k: usize = traj.getattr("n_agents").and_then(|v| v.extract()).unwrap_or(1).max(1);
    let agent = |tail: &[Option<usize>]| -> Vec<Option<usize>> {
        if k == 1 {
            tail.to_vec()
        } else {
            [&tail[..2], &[Some(k)], &tail[2..]].concat()
        }
    };
    let (x, xshape) = attr_f64(traj, "x", &agent(&[Some(t1), None, None]))?;
    let (n, nx) = (xshape[1], xshape[xshape.len() - 1]);
    let (u, ushape) = attr_f64(traj, "u", &agent(&[Some(t1 - 1), Some(n), None]))?;
    let nu = ushape[ushape.len() - 1];
    let (err, _) = attr_f64(traj, "err", &agent(&[Some(t1), Some(n), Some(2)]))?;
    let ref_obj = traj.getattr("reference")?;
    let per_robot = f64_array(&ref_obj, "reference", "(T+1, 2)")?.ndim() > 2;
    let ref_shape = if per_robot { agent(&[Some(t1), Some(n), Some(2)]) } else { vec![Some(t1), Some(2)] };
    let (reference, _) = attr_f64(traj, "reference", &ref_shape)?;
    let status = attr_u8(traj, "status", &agent(&[Some(t1 - 1), Some(n)]))?;
    let mode = attr_u8(traj, "mode", &agent(&[Some(t1 - 1), Some(n)]))?;
    let dt: f64 = traj.getattr("dt")?.extract()?;
    let state_names: Vec<String> = traj.getattr("state_names")?.extract()?;
    let input_names: Vec<String> = traj.getattr("input_names")?.extract()?;
    if input_names.len() != nu {
        return Err(ShapeError::new_err(format!(
            "`trajectory.input_names`: expected {nu} names (u has {nu} columns), got {}",
            input_names.len()
        )));
    }
    let halts_list: Vec<(usize, usize, String, usize)> = traj
        .getattr("halts")?
        .try_iter()?
        .map(|h| {
            let h = h?;
            let v: Vec<Bound<'_, PyAny>> = h.try_iter()?.collect::<PyResult<_>>()?;
            let agent = if v.len() > 3 { v[3].extract()? } else { 0 };
            Ok((v[0].extract()?, v[1].extract()?, v[2].extract()?, agent))
        })
        .collect::<PyResult<_>>()?;
    let halts =
        halts_list.into_iter().map(|(env, step, reason, agent)| Halt { env, agent, step, reason }).collect();
    let contacts = contacts_from_py(traj, "contacts", n * k)?;
    let robot_contacts = contacts_from_py(traj, "robot_contacts", n * k)?;
    Ok(Trajectory {
        n_envs: n,
        n_agents: k,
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
        per_robot_reference: per_robot,
        state_names,
        state_units: Vec::new(),
        input_names,
        input_units: Vec::new(),
        halts,
        contacts,
        robot_contacts,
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

/// The per-robot collision statistics of `trajectory.<attr>` (what the metrics read), or `None`
/// when it is `None` or absent.
fn contacts_from_py(traj: &Bound<'_, PyAny>, attr: &str, n: usize) -> PyResult<Option<Contacts>> {
    let Ok(obj) = traj.getattr(attr) else { return Ok(None) };
    if obj.is_none() {
        return Ok(None);
    }
    let per_robot = |key: &str| -> PyResult<Vec<f64>> {
        let item = obj.get_item(key)?;
        let arr = f64_array(&item, key, "(N,)")?;
        let v: Vec<f64> = arr.to_owned_array().iter().copied().collect();
        if v.len() != n {
            return Err(ShapeError::new_err(format!(
                "`trajectory.{attr}[{key:?}]`: expected {n} values, got shape {}",
                fmt_shape(arr.shape())
            )));
        }
        Ok(v)
    };
    Ok(Some(Contacts {
        robot_radius: obj.get_item("robot_radius")?.extract()?,
        min_clearance: per_robot("min_clearance")?,
        collisions: per_robot("collisions")?.iter().map(|&k| k as u32).collect(),
        time_in_collision: per_robot("time_in_collision")?,
        ..Contacts::default()
    }))
}

/// The metrics of every robot of a ``Trajectory``: a dict from metric name to a float64 array
/// ``(N,)`` — ``(N, K)`` with several agents per environment — computed in Rust by
/// ``nonholo_sim::metrics::trajectory_metrics``.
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
    let robots = robot_axes(traj.n_envs, traj.n_agents);
    let per_robot: Vec<BTreeMap<String, f64>> =
        detached(py, || (0..traj.n_robots()).map(|r| metrics_of(&traj, r, &settings)).collect::<Vec<_>>())?;
    let out = PyDict::new(py);
    let keys: Vec<String> = per_robot.first().map(|m| m.keys().cloned().collect()).unwrap_or_default();
    for key in keys {
        let col: Vec<f64> = per_robot.iter().map(|m| m.get(&key).copied().unwrap_or(f64::NAN)).collect();
        out.set_item(key, array(py, col, &robots)?)?;
    }
    Ok(out)
}

pub(crate) fn register_trajectory(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(pyo3::wrap_pyfunction!(trajectory_metrics, m)?)?;
    Ok(())
}
