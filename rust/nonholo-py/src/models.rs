//! Plant models: `Unicycle` and `DiffDrive`.

use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use nonholo::integrate::Integrator;
use nonholo::models::{DiffDrive, Dynamics, Linearize, Unicycle, UnicycleBounds};
use nonholo_sim::systems::PlanarPlant;

use crate::convert::{array, detached, positive, rows, rows_like, rows_out, type_name};
use crate::errors::{CoreResultExt, UnsupportedError};

/// Unicycle kinematics with box input bounds.
///
/// State ``[x, y, theta]``, input ``[v, omega]``::
///
///     dx/dt = v cos(theta),  dy/dt = v sin(theta),  dtheta/dt = omega
///
/// ``v`` is clipped to ``[v_min, v_max]`` and ``|omega|`` to ``omega_max`` by :meth:`saturate`
/// (infinite bounds mean no limit).
#[pyclass(module = "nonholo._native", name = "Unicycle", frozen, eq, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyUnicycle {
    pub(crate) inner: Unicycle<f64>,
}

/// Differential-drive robot: unicycle kinematics whose inputs are realised by two wheel speeds.
///
/// ``wheel_speeds(u)`` maps ``[v, omega]`` to ``[w_R, w_L]`` [rad/s], ``body_velocity(w)`` maps
/// back. :meth:`saturate` scales both wheel speeds together so the larger meets
/// ``wheel_speed_max`` (the path curvature is kept).
#[pyclass(module = "nonholo._native", name = "DiffDrive", frozen, eq, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyDiffDrive {
    pub(crate) inner: DiffDrive<f64>,
}

/// The plant behind a Python model object.
///
/// # Errors
/// `UnsupportedError` when `obj` is not a `Unicycle` or `DiffDrive`.
pub(crate) fn extract_plant(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<PlanarPlant> {
    if let Ok(m) = obj.cast::<PyUnicycle>() {
        Ok(PlanarPlant::Unicycle(m.get().inner))
    } else if let Ok(m) = obj.cast::<PyDiffDrive>() {
        Ok(PlanarPlant::DiffDrive(m.get().inner))
    } else {
        Err(UnsupportedError::new_err(format!(
            "`{name}` must be a Unicycle or a DiffDrive, got {}",
            type_name(obj)
        )))
    }
}

/// A Python model object for a plant.
pub(crate) fn plant_object<'py>(py: Python<'py>, plant: &PlanarPlant) -> PyResult<Bound<'py, PyAny>> {
    Ok(match plant {
        PlanarPlant::Unicycle(m) => Bound::new(py, PyUnicycle { inner: *m })?.into_any(),
        PlanarPlant::DiffDrive(m) => Bound::new(py, PyDiffDrive { inner: *m })?.into_any(),
    })
}

/// `repr` of a plant (used by the controllers' `repr`).
pub(crate) fn plant_repr(plant: &PlanarPlant) -> String {
    match plant {
        PlanarPlant::Unicycle(m) => PyUnicycle { inner: *m }.__repr__(),
        PlanarPlant::DiffDrive(m) => PyDiffDrive { inner: *m }.__repr__(),
    }
}

/// Formats a float like Python's `repr` (`inf`, `-inf`, `0.5`, `2.0`).
pub(crate) fn fr(v: f64) -> String {
    if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_string()
    } else if v.is_nan() {
        "nan".to_string()
    } else {
        format!("{v:?}")
    }
}

// ---- shared kernels (generic over the model, so both classes run the same code) ----

fn step_impl<'py, M: Dynamics<f64, 3, 2> + Sync>(
    py: Python<'py>,
    m: &M,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
    dt: f64,
    integrator: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let integ = Integrator::from_name(integrator).py()?;
    positive("dt", dt)?;
    integ.check_model(m).py()?;
    let xs = rows::<3>(x, "x")?;
    let us = rows_like::<2, 3>(u, "u", &xs, "x")?;
    let out = detached(py, || -> nonholo::error::Result<Vec<f64>> {
        let mut out = Vec::with_capacity(xs.len() * 3);
        for (xi, ui) in xs.rows.iter().zip(&us.rows) {
            out.extend_from_slice(integ.step(m, 0.0, xi, ui, dt)?.as_slice());
        }
        Ok(out)
    })?
    .py()?;
    rows_out(py, out, xs.len(), &[3], xs.batched)
}

fn derivative_impl<'py, M: Dynamics<f64, 3, 2> + Sync>(
    py: Python<'py>,
    m: &M,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let xs = rows::<3>(x, "x")?;
    let us = rows_like::<2, 3>(u, "u", &xs, "x")?;
    let out = detached(py, || {
        let mut out = Vec::with_capacity(xs.len() * 3);
        for (xi, ui) in xs.rows.iter().zip(&us.rows) {
            out.extend_from_slice(m.derivative(0.0, xi, ui).as_slice());
        }
        out
    })?;
    rows_out(py, out, xs.len(), &[3], xs.batched)
}

type ArrayPair<'py> = (Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>);

fn jacobians_impl<'py, M: Linearize<f64, 3, 2> + Sync>(
    py: Python<'py>,
    m: &M,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
) -> PyResult<ArrayPair<'py>> {
    let xs = rows::<3>(x, "x")?;
    let us = rows_like::<2, 3>(u, "u", &xs, "x")?;
    let (a, b) = detached(py, || {
        let n = xs.len();
        let (mut a_out, mut b_out) = (Vec::with_capacity(n * 9), Vec::with_capacity(n * 6));
        for (xi, ui) in xs.rows.iter().zip(&us.rows) {
            let (a, b) = m.jacobians(0.0, xi, ui);
            // nalgebra is column-major; NumPy wants C order (row-major).
            for i in 0..3 {
                for j in 0..3 {
                    a_out.push(a[(i, j)]);
                }
                for j in 0..2 {
                    b_out.push(b[(i, j)]);
                }
            }
        }
        (a_out, b_out)
    })?;
    Ok((rows_out(py, a, xs.len(), &[3, 3], xs.batched)?, rows_out(py, b, xs.len(), &[3, 2], xs.batched)?))
}

fn saturate_impl<'py, M: Dynamics<f64, 3, 2> + Sync>(
    py: Python<'py>,
    m: &M,
    u: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyAny>)> {
    let us = rows::<2>(u, "u")?;
    let (out, clipped) = detached(py, || {
        let mut out = Vec::with_capacity(us.len() * 2);
        let mut clipped = Vec::with_capacity(us.len());
        for ui in &us.rows {
            let (s, c) = m.saturate(ui);
            out.extend_from_slice(s.as_slice());
            clipped.push(c);
        }
        (out, clipped)
    })?;
    let u_out = rows_out(py, out, us.len(), &[2], us.batched)?;
    let flags = if us.batched {
        let n = clipped.len();
        array(py, clipped, &[n])?.into_any()
    } else {
        pyo3::types::PyBool::new(py, clipped.first().copied().unwrap_or(false)).to_owned().into_any()
    };
    Ok((u_out, flags))
}

fn names(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// One `#[pymethods]` block per class: the shared methods plus the class's own items.
macro_rules! model_class {
    ($ty:ty, { $($own:tt)* }) => {
        #[pymethods]
        impl $ty {
            $($own)*

            /// One integration step ``x(t + dt)`` with the input ``u`` held constant.
            ///
            /// ``x`` is ``(3,)`` or ``(N, 3)``, ``u`` ``(2,)`` or ``(N, 2)`` batched like ``x``;
            /// ``integrator`` is ``"euler"``, ``"rk4"`` or ``"exact"`` (closed-form arcs). The
            /// input is not saturated (call :meth:`saturate` first). A batch gives bit for bit
            /// the rows of single calls. The GIL is released while computing.
            #[pyo3(signature = (x, u, dt, integrator = "rk4"))]
            fn step<'py>(
                &self,
                py: Python<'py>,
                x: &Bound<'py, PyAny>,
                u: &Bound<'py, PyAny>,
                dt: f64,
                integrator: &str,
            ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
                step_impl(py, &self.inner, x, u, dt, integrator)
            }

            /// The state derivative ``f(x, u)``, shaped like ``x``.
            fn derivative<'py>(
                &self,
                py: Python<'py>,
                x: &Bound<'py, PyAny>,
                u: &Bound<'py, PyAny>,
            ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
                derivative_impl(py, &self.inner, x, u)
            }

            /// Analytic Jacobians ``(A, B) = (df/dx, df/du)``: ``(3, 3)`` and ``(3, 2)``, or
            /// ``(N, 3, 3)`` and ``(N, 3, 2)`` for a batch.
            fn jacobians<'py>(
                &self,
                py: Python<'py>,
                x: &Bound<'py, PyAny>,
                u: &Bound<'py, PyAny>,
            ) -> PyResult<ArrayPair<'py>> {
                jacobians_impl(py, &self.inner, x, u)
            }

            /// Clips ``u`` into the model's bounds: returns ``(u_clipped, clipped)`` where
            /// ``clipped`` is a bool for ``(2,)`` input and a bool array ``(N,)`` for a batch.
            fn saturate<'py>(
                &self,
                py: Python<'py>,
                u: &Bound<'py, PyAny>,
            ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyAny>)> {
                saturate_impl(py, &self.inner, u)
            }

            /// Model name (``"unicycle"`` or ``"diffdrive"``).
            #[getter]
            fn name(&self) -> &'static str {
                self.inner.info().name
            }

            /// State component names, ``["x", "y", "theta"]``.
            #[getter]
            fn state_names(&self) -> Vec<String> {
                names(&self.inner.info().state_names)
            }

            /// Input component names, ``["v", "omega"]``.
            #[getter]
            fn input_names(&self) -> Vec<String> {
                names(&self.inner.info().input_names)
            }

            /// State units (SI), ``["m", "m", "rad"]``.
            #[getter]
            fn state_units(&self) -> Vec<String> {
                names(&self.inner.info().state_units)
            }

            /// Input units (SI), ``["m/s", "rad/s"]``.
            #[getter]
            fn input_units(&self) -> Vec<String> {
                names(&self.inner.info().input_units)
            }
        }
    };
}

model_class!(PyUnicycle, {
    #[new]
    #[pyo3(signature = (v_min = f64::NEG_INFINITY, v_max = f64::INFINITY, omega_max = f64::INFINITY))]
    fn new(v_min: f64, v_max: f64, omega_max: f64) -> PyResult<Self> {
        Ok(Self { inner: Unicycle::new(UnicycleBounds { v_min, v_max, omega_max }).py()? })
    }

    /// Minimum linear speed [m/s].
    #[getter]
    fn v_min(&self) -> f64 {
        self.inner.bounds.v_min
    }

    /// Maximum linear speed [m/s].
    #[getter]
    fn v_max(&self) -> f64 {
        self.inner.bounds.v_max
    }

    /// Maximum absolute turn rate [rad/s].
    #[getter]
    fn omega_max(&self) -> f64 {
        self.inner.bounds.omega_max
    }

    fn __repr__(&self) -> String {
        let b = &self.inner.bounds;
        format!("Unicycle(v_min={}, v_max={}, omega_max={})", fr(b.v_min), fr(b.v_max), fr(b.omega_max))
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let b = &self.inner.bounds;
        PyTuple::new(py, [b.v_min, b.v_max, b.omega_max])
    }
});

model_class!(PyDiffDrive, {
    #[new]
    #[pyo3(signature = (wheel_radius = 0.025, half_width = 0.06, wheel_speed_max = 27.0))]
    fn new(wheel_radius: f64, half_width: f64, wheel_speed_max: f64) -> PyResult<Self> {
        Ok(Self { inner: DiffDrive::new(wheel_radius, half_width, wheel_speed_max).py()? })
    }

    /// Wheel radius [m].
    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.inner.wheel_radius
    }

    /// Half the distance between the wheels [m].
    #[getter]
    fn half_width(&self) -> f64 {
        self.inner.half_width
    }

    /// Per-wheel speed limit [rad/s].
    #[getter]
    fn wheel_speed_max(&self) -> f64 {
        self.inner.wheel_speed_max
    }

    /// Wheel speeds ``[w_R, w_L]`` [rad/s] for body velocities ``u = [v, omega]``
    /// (``(2,)`` or ``(N, 2)``).
    fn wheel_speeds<'py>(
        &self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let us = rows::<2>(u, "u")?;
        let m = self.inner;
        let mut out = Vec::with_capacity(us.len() * 2);
        for ui in &us.rows {
            out.extend_from_slice(m.wheel_speeds(ui).as_slice());
        }
        rows_out(py, out, us.len(), &[2], us.batched)
    }

    /// Body velocities ``[v, omega]`` for wheel speeds ``w = [w_R, w_L]`` (``(2,)`` or ``(N, 2)``).
    fn body_velocity<'py>(
        &self,
        py: Python<'py>,
        w: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let ws = rows::<2>(w, "w")?;
        let m = self.inner;
        let mut out = Vec::with_capacity(ws.len() * 2);
        for wi in &ws.rows {
            out.extend_from_slice(m.body_velocity(wi).as_slice());
        }
        rows_out(py, out, ws.len(), &[2], ws.batched)
    }

    fn __repr__(&self) -> String {
        let m = &self.inner;
        format!(
            "DiffDrive(wheel_radius={}, half_width={}, wheel_speed_max={})",
            fr(m.wheel_radius),
            fr(m.half_width),
            fr(m.wheel_speed_max)
        )
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let m = &self.inner;
        PyTuple::new(py, [m.wheel_radius, m.half_width, m.wheel_speed_max])
    }
});

pub(crate) fn register_models(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyUnicycle>()?;
    m.add_class::<PyDiffDrive>()?;
    Ok(())
}
