//! Planar plant models: `Unicycle` and `DiffDrive`, thin builders of a [`PlantSpec`] with the
//! batch calls (`step`, `derivative` through the lane kernels and threads, `jacobians`,
//! `saturate`).

use numpy::{PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use nonholo::integrate::Integrator;
use nonholo::models::{Dynamics, Linearize};
use nonholo_sim::engine::rows::{derivative_rows, step_rows};
use nonholo_sim::system::{BuiltPlant, PlanarPlant, PlantSpec};

use crate::convert::{array, detached, positive, rows, rows_like, rows_out, F64Array};
use crate::errors::{CoreResultExt, ParameterError, UnsupportedError};
use crate::spec::{from_value_args, spec_class, PySpec};

/// Unicycle kinematics with box input bounds (spec ``mpc-apf.md`` §2).
///
/// State ``[x, y, theta]``, input ``[v, omega]``::
///
///     dx/dt = v cos(theta),  dy/dt = v sin(theta),  dtheta/dt = omega
///
/// Parameters (keywords, or positionally in this order): ``v_min`` (default ``-inf``),
/// ``v_max`` (``inf``), ``omega_max`` (``inf``) [m/s, rad/s]. ``v`` is clipped to
/// ``[v_min, v_max]`` and ``|omega|`` to ``omega_max`` by :meth:`saturate` (infinite bounds
/// mean no limit). The object is its spec (``to_dict()``, ``Unicycle.from_dict``, pickling).
#[pyclass(module = "nonholo._native", name = "Unicycle", frozen, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyUnicycle {
    pub(crate) spec: PlantSpec,
    pub(crate) plant: PlanarPlant,
}

/// Differential-drive robot: unicycle kinematics whose inputs are realised by two wheel speeds
/// (spec ``formation.md`` §2).
///
/// Parameters (keywords, or positionally in this order): ``wheel_radius`` (0.025 m),
/// ``half_width`` (0.06 m), ``wheel_speed_max`` (27 rad/s). ``wheel_speeds(u)`` maps
/// ``[v, omega]`` to ``[w_R, w_L]`` [rad/s], ``body_velocity(w)`` maps back. :meth:`saturate`
/// scales both wheel speeds together so the larger meets ``wheel_speed_max`` (the path
/// curvature is kept).
#[pyclass(module = "nonholo._native", name = "DiffDrive", frozen, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyDiffDrive {
    pub(crate) spec: PlantSpec,
    pub(crate) plant: PlanarPlant,
}

/// Builds a planar plant from its spec.
fn planar(spec: PlantSpec) -> PyResult<PlanarPlant> {
    match spec.build().map_err(crate::errors::core_err)? {
        BuiltPlant::Planar(p) => Ok(p),
        BuiltPlant::Spherical(_) => Err(UnsupportedError::new_err("expected a planar plant")),
    }
}

impl PySpec for PyUnicycle {
    type Spec = PlantSpec;
    const CLASS: &'static str = "Unicycle";
    const TAG: Option<(&'static str, &'static str)> = Some(("model", "unicycle"));
    fn spec(&self) -> &PlantSpec {
        &self.spec
    }
    fn from_spec(_py: Python<'_>, spec: PlantSpec) -> PyResult<Self> {
        Ok(Self { plant: planar(spec)?, spec })
    }
}

impl PySpec for PyDiffDrive {
    type Spec = PlantSpec;
    const CLASS: &'static str = "DiffDrive";
    const TAG: Option<(&'static str, &'static str)> = Some(("model", "diffdrive"));
    fn spec(&self) -> &PlantSpec {
        &self.spec
    }
    fn from_spec(_py: Python<'_>, spec: PlantSpec) -> PyResult<Self> {
        Ok(Self { plant: planar(spec)?, spec })
    }
}

/// A Python model object for a planar plant spec.
pub(crate) fn plant_object<'py>(py: Python<'py>, spec: &PlantSpec) -> PyResult<Bound<'py, PyAny>> {
    Ok(match spec {
        PlantSpec::Unicycle(_) => Bound::new(py, PyUnicycle::from_spec(py, *spec)?)?.into_any(),
        PlantSpec::DiffDrive(_) => Bound::new(py, PyDiffDrive::from_spec(py, *spec)?)?.into_any(),
        PlantSpec::Spherical(_) => {
            Bound::new(py, crate::spherical_model::PySphericalRobot::from_spec(py, *spec)?)?.into_any()
        }
    })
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

/// The rows of `x` and `u` as flat row-major numbers: borrowed from the arrays when both are
/// C-contiguous float64 with matching `(N, 3)` / `(N, 2)` (or `(3,)` / `(2,)`) shapes (the
/// usual case: no copy; the batch call checks the numbers are finite), else read and checked
/// row by row by [`rows`], which names the offending argument and row. A batch call that fails
/// on borrowed rows re-reads them that way for its error ([`FlatRows::error`]).
enum FlatRows<'py> {
    Borrowed { x: PyReadonlyArrayDyn<'py, f64>, u: PyReadonlyArrayDyn<'py, f64>, n: usize, batched: bool },
    Copied { x: Vec<f64>, u: Vec<f64>, n: usize, batched: bool },
}

impl<'py> FlatRows<'py> {
    fn read(x: &Bound<'py, PyAny>, u: &Bound<'py, PyAny>) -> PyResult<Self> {
        if let Some(borrowed) = Self::borrow(x, u) {
            return Ok(borrowed);
        }
        let xs = rows::<3>(x, "x")?;
        let us = rows_like::<2, 3>(u, "u", &xs, "x")?;
        Ok(Self::Copied {
            x: xs.rows.iter().flat_map(|v| [v[0], v[1], v[2]]).collect(),
            u: us.rows.iter().flat_map(|v| [v[0], v[1]]).collect(),
            n: xs.len(),
            batched: xs.batched,
        })
    }

    fn borrow(x: &Bound<'py, PyAny>, u: &Bound<'py, PyAny>) -> Option<Self> {
        let (xa, ua) = (
            x.extract::<PyReadonlyArrayDyn<'py, f64>>().ok()?,
            u.extract::<PyReadonlyArrayDyn<'py, f64>>().ok()?,
        );
        let (n, batched) = match (xa.shape(), ua.shape()) {
            (&[n, 3], &[m, 2]) if n == m => (n, true),
            (&[3], &[2]) => (1, false),
            _ => return None,
        };
        // Within the world bound (NaN fails too): anything else is read row by row, whose
        // error names the argument and the row.
        let bounded = |a: &PyReadonlyArrayDyn<'py, f64>| {
            a.as_slice().is_ok_and(|s| s.iter().all(|v| v.abs() <= nonholo::error::MAX_MAGNITUDE))
        };
        (bounded(&xa) && bounded(&ua)).then_some(Self::Borrowed { x: xa, u: ua, n, batched })
    }

    /// The error of a batch call that failed on these rows: the row-by-row reading's when it
    /// finds a bad row (it names the argument and the row), else the call's own.
    fn error(x: &Bound<'py, PyAny>, u: &Bound<'py, PyAny>, err: nonholo::error::Error) -> PyErr {
        match rows::<3>(x, "x").and_then(|xs| rows_like::<2, 3>(u, "u", &xs, "x")) {
            Err(precise) => precise,
            Ok(_) => crate::errors::core_err(err),
        }
    }

    /// `(x, u)` as flat slices.
    fn slices(&self) -> (&[f64], &[f64]) {
        match self {
            // `borrow` checked both are contiguous
            Self::Borrowed { x, u, .. } => (x.as_slice().unwrap_or(&[]), u.as_slice().unwrap_or(&[])),
            Self::Copied { x, u, .. } => (x, u),
        }
    }

    /// Rows and whether the input was a batch.
    fn shape(&self) -> (usize, bool) {
        match self {
            Self::Borrowed { n, batched, .. } | Self::Copied { n, batched, .. } => (*n, *batched),
        }
    }
}

fn step_impl<'py>(
    py: Python<'py>,
    m: &PlanarPlant,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
    dt: f64,
    integrator: &str,
) -> PyResult<F64Array<'py>> {
    let integ = Integrator::from_name(integrator).py()?;
    positive("dt", dt)?;
    let rows = FlatRows::read(x, u)?;
    let (xf, uf) = rows.slices();
    let out = detached(py, || step_rows(m, integ, xf, uf, dt))?.map_err(|e| FlatRows::error(x, u, e))?;
    let (n, batched) = rows.shape();
    rows_out(py, out, n, &[3], batched)
}

fn derivative_impl<'py>(
    py: Python<'py>,
    m: &PlanarPlant,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
) -> PyResult<F64Array<'py>> {
    let rows = FlatRows::read(x, u)?;
    let (xf, uf) = rows.slices();
    let out = detached(py, || derivative_rows(m, xf, uf))?.map_err(|e| FlatRows::error(x, u, e))?;
    let (n, batched) = rows.shape();
    rows_out(py, out, n, &[3], batched)
}

type ArrayPair<'py> = (F64Array<'py>, F64Array<'py>);

fn jacobians_impl<'py>(
    py: Python<'py>,
    m: &PlanarPlant,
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
                (0..3).for_each(|j| a_out.push(a[(i, j)]));
                (0..2).for_each(|j| b_out.push(b[(i, j)]));
            }
        }
        (a_out, b_out)
    })?;
    Ok((rows_out(py, a, xs.len(), &[3, 3], xs.batched)?, rows_out(py, b, xs.len(), &[3, 2], xs.batched)?))
}

fn saturate_impl<'py>(
    py: Python<'py>,
    m: &PlanarPlant,
    u: &Bound<'py, PyAny>,
) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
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

/// The shared methods of the planar model classes, then the class's own items.
macro_rules! model_class {
    ($ty:ty, $positional:expr, { $($own:tt)* }) => {
        spec_class!($ty, {
            $($own)*

            #[new]
            #[pyo3(signature = (*args, **kwargs))]
            fn new(py: Python<'_>, args: &Bound<'_, PyTuple>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
                let spec = from_value_args::<PlantSpec>(args, kwargs, $positional, &[], <Self as PySpec>::TAG, <Self as PySpec>::CLASS)?;
                Self::from_spec(py, spec)
            }

            /// One integration step ``x(t + dt)`` with the input ``u`` held constant.
            ///
            /// ``x`` is ``(3,)`` or ``(N, 3)``, ``u`` ``(2,)`` or ``(N, 2)`` batched like ``x``;
            /// ``integrator`` is ``"euler"``, ``"rk4"`` or ``"exact"`` (closed-form arcs). The
            /// input is not saturated (call :meth:`saturate` first). A batch runs 8 rows per
            /// SIMD lane group over the threads and gives bit for bit the rows of single calls.
            /// The GIL is released while computing.
            #[pyo3(signature = (x, u, dt, integrator = "rk4"))]
            fn step<'py>(
                &self,
                py: Python<'py>,
                x: &Bound<'py, PyAny>,
                u: &Bound<'py, PyAny>,
                dt: f64,
                integrator: &str,
            ) -> PyResult<F64Array<'py>> {
                step_impl(py, &self.plant, x, u, dt, integrator)
            }

            /// The state derivative ``f(x, u)``, shaped like ``x`` (lanes and threads, as
            /// :meth:`step`).
            fn derivative<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>, u: &Bound<'py, PyAny>) -> PyResult<F64Array<'py>> {
                derivative_impl(py, &self.plant, x, u)
            }

            /// Analytic Jacobians ``(A, B) = (df/dx, df/du)``: ``(3, 3)`` and ``(3, 2)``, or
            /// ``(N, 3, 3)`` and ``(N, 3, 2)`` for a batch.
            fn jacobians<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>, u: &Bound<'py, PyAny>) -> PyResult<ArrayPair<'py>> {
                jacobians_impl(py, &self.plant, x, u)
            }

            /// Clips ``u`` into the model's bounds: returns ``(u_clipped, clipped)`` where
            /// ``clipped`` is a bool for ``(2,)`` input and a bool array ``(N,)`` for a batch.
            fn saturate<'py>(&self, py: Python<'py>, u: &Bound<'py, PyAny>) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
                saturate_impl(py, &self.plant, u)
            }

            /// Model name (``"unicycle"`` or ``"diffdrive"``).
            #[getter]
            fn name(&self) -> &'static str {
                self.plant.info().name
            }

            /// State component names, ``["x", "y", "theta"]``.
            #[getter]
            fn state_names(&self) -> Vec<String> {
                names(&self.plant.info().state_names)
            }

            /// Input component names, ``["v", "omega"]``.
            #[getter]
            fn input_names(&self) -> Vec<String> {
                names(&self.plant.info().input_names)
            }

            /// State units (SI), ``["m", "m", "rad"]``.
            #[getter]
            fn state_units(&self) -> Vec<String> {
                names(&self.plant.info().state_units)
            }

            /// Input units (SI), ``["m/s", "rad/s"]``.
            #[getter]
            fn input_units(&self) -> Vec<String> {
                names(&self.plant.info().input_units)
            }
        });
    };
}

model_class!(PyUnicycle, &["v_min", "v_max", "omega_max"], {});

model_class!(PyDiffDrive, &["wheel_radius", "half_width", "wheel_speed_max"], {
    /// Wheel speeds ``[w_R, w_L]`` [rad/s] for body velocities ``u = [v, omega]``
    /// (``(2,)`` or ``(N, 2)``).
    fn wheel_speeds<'py>(&self, py: Python<'py>, u: &Bound<'py, PyAny>) -> PyResult<F64Array<'py>> {
        let PlanarPlant::DiffDrive(m) = self.plant else {
            return Err(ParameterError::new_err("not a diff-drive"));
        };
        let us = rows::<2>(u, "u")?;
        let out: Vec<f64> =
            us.rows.iter().flat_map(|ui| m.wheel_speeds(ui).iter().copied().collect::<Vec<_>>()).collect();
        rows_out(py, out, us.len(), &[2], us.batched)
    }

    /// Body velocities ``[v, omega]`` for wheel speeds ``w = [w_R, w_L]`` (``(2,)`` or
    /// ``(N, 2)``).
    fn body_velocity<'py>(&self, py: Python<'py>, w: &Bound<'py, PyAny>) -> PyResult<F64Array<'py>> {
        let PlanarPlant::DiffDrive(m) = self.plant else {
            return Err(ParameterError::new_err("not a diff-drive"));
        };
        let ws = rows::<2>(w, "w")?;
        let out: Vec<f64> =
            ws.rows.iter().flat_map(|wi| m.body_velocity(wi).iter().copied().collect::<Vec<_>>()).collect();
        rows_out(py, out, ws.len(), &[2], ws.batched)
    }
});

pub(crate) fn register_models(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyUnicycle>()?;
    m.add_class::<PyDiffDrive>()?;
    Ok(())
}
