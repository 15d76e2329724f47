//! Reference trajectories: `Circle`, `Diamond`, `Spiral`, `Lemniscate`, `Waypoints`, thin
//! builders of the core's [`AnyReference`] (its serde form is the spec: `to_dict()`,
//! `from_dict`, pickling, scenario `[reference]` tables).

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use nonholo::reference::{AnyReference, Reference};

use crate::convert::{array, detached, f64_array, fmt_shape, type_name, within_world};
use crate::errors::{ParameterError, ShapeError, UnsupportedError};
use crate::spec::{from_value_args, spec_class, ArrayField, Dim, PySpec};

/// The `center` setting of the analytic references.
const CENTER: &[ArrayField] = &[("center", &[Dim::Fixed(2)])];

/// The reference behind a Python reference object.
///
/// # Errors
/// `UnsupportedError` for any other object.
pub(crate) fn extract_reference(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<AnyReference<f64>> {
    macro_rules! try_class {
        ($($ty:ty),*) => {$(
            if let Ok(r) = obj.cast::<$ty>() {
                return Ok(r.get().spec.clone());
            }
        )*};
    }
    try_class!(PyCircle, PyDiamond, PySpiral, PyLemniscate, PyWaypoints);
    Err(UnsupportedError::new_err(format!(
        "`{name}` must be a Circle, Diamond, Spiral, Lemniscate or Waypoints, got {}",
        type_name(obj)
    )))
}

/// A Python reference object for a reference.
pub(crate) fn reference_object<'py>(py: Python<'py>, r: &AnyReference<f64>) -> PyResult<Bound<'py, PyAny>> {
    let spec = r.clone();
    Ok(match r {
        AnyReference::Circle(_) => Bound::new(py, PyCircle { spec })?.into_any(),
        AnyReference::Diamond(_) => Bound::new(py, PyDiamond { spec })?.into_any(),
        AnyReference::Spiral(_) => Bound::new(py, PySpiral { spec })?.into_any(),
        AnyReference::Lemniscate(_) => Bound::new(py, PyLemniscate { spec })?.into_any(),
        AnyReference::Waypoints(_) => Bound::new(py, PyWaypoints { spec })?.into_any(),
    })
}

/// Times to sample: a scalar, or a 1-D array.
enum Times {
    Scalar(f64),
    Array(Vec<f64>),
}

fn times(obj: &Bound<'_, PyAny>) -> PyResult<Times> {
    let is_array_like = obj.cast::<PyUntypedArray>().is_ok()
        || obj.cast::<pyo3::types::PyList>().is_ok()
        || obj.cast::<pyo3::types::PyTuple>().is_ok();
    if !is_array_like {
        let t: f64 = obj.extract().map_err(|_| {
            ShapeError::new_err(format!(
                "`t`: expected a float or a float64 array of shape (T,), got {}",
                type_name(obj)
            ))
        })?;
        return Ok(Times::Scalar(within_world("t", t)?));
    }
    let arr = f64_array(obj, "t", "() or (T,)")?;
    let v: Vec<f64> = arr.to_owned_array().iter().copied().collect();
    let out = match arr.ndim() {
        0 => Times::Scalar(v[0]),
        1 => Times::Array(v),
        _ => {
            return Err(ShapeError::new_err(format!(
                "`t`: expected shape () or (T,), got {}",
                fmt_shape(arr.shape())
            )))
        }
    };
    let all = match &out {
        Times::Scalar(t) => std::slice::from_ref(t),
        Times::Array(v) => v.as_slice(),
    };
    if let Some(i) = all.iter().position(|t| !t.is_finite()) {
        let at = if matches!(out, Times::Array(_)) { format!("`t[{i}]`") } else { "`t`".into() };
        return Err(ParameterError::new_err(format!("{at} contains NaN or infinity")));
    }
    if let Some(i) = all.iter().position(|t| t.abs() > nonholo::error::MAX_MAGNITUDE) {
        let at = if matches!(out, Times::Array(_)) { format!("`t[{i}]`") } else { "`t`".into() };
        return Err(ParameterError::new_err(format!("{at}: magnitude above 1e9 (the world bound)")));
    }
    Ok(out)
}

type Triple<'py> = (Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>);

fn sample_impl<'py, R: Reference<f64> + Sync>(
    py: Python<'py>,
    r: &R,
    t: &Bound<'py, PyAny>,
) -> PyResult<Triple<'py>> {
    let (ts, shape): (Vec<f64>, Vec<usize>) = match times(t)? {
        Times::Scalar(t) => (vec![t], vec![2]),
        Times::Array(v) => {
            let n = v.len();
            (v, vec![n, 2])
        }
    };
    let (p, v, a) = detached(py, || {
        let n = ts.len();
        let (mut p, mut v, mut a) =
            (Vec::with_capacity(2 * n), Vec::with_capacity(2 * n), Vec::with_capacity(2 * n));
        for &t in &ts {
            let s = r.sample(t);
            p.extend_from_slice(s.pos.as_slice());
            v.extend_from_slice(s.vel.as_slice());
            a.extend_from_slice(s.acc.as_slice());
        }
        (p, v, a)
    })?;
    Ok((array(py, p, &shape)?, array(py, v, &shape)?, array(py, a, &shape)?))
}

/// One class per reference kind: the spec, `sample`, the positional parameters, and the
/// class's own items.
macro_rules! reference_class {
    ($ty:ident, $class:literal, $kind:literal, $positional:expr, $arrays:expr, { $($own:tt)* }) => {
        impl PySpec for $ty {
            type Spec = AnyReference<f64>;
            const CLASS: &'static str = $class;
            const TAG: Option<(&'static str, &'static str)> = Some(("kind", $kind));
            const ARRAYS: &'static [ArrayField] = $arrays;
            fn spec(&self) -> &AnyReference<f64> {
                &self.spec
            }
            fn from_spec(_py: Python<'_>, spec: AnyReference<f64>) -> PyResult<Self> {
                Ok(Self { spec: spec.validated().map_err(crate::errors::core_err)? })
            }
        }

        spec_class!($ty, {
            $($own)*

            #[new]
            #[pyo3(signature = (*args, **kwargs))]
            fn new(py: Python<'_>, args: &Bound<'_, PyTuple>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
                let spec = from_value_args::<AnyReference<f64>>(args, kwargs, $positional, Self::ARRAYS, Self::TAG, $class)?;
                Self::from_spec(py, spec)
            }

            /// Samples the reference: ``(pos, vel, acc)``, each ``(2,)`` for a scalar ``t`` and
            /// ``(T, 2)`` for an array ``t`` of shape ``(T,)``.
            fn sample<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Triple<'py>> {
                sample_impl(py, &self.spec, t)
            }
        });
    };
}

/// A circle of radius ``radius`` about ``center``, travelled at angular rate ``omega``
/// (counter-clockwise for ``omega > 0``) from phase ``phase``::
///
///     r(t) = center + radius * [cos(omega t + phase), sin(omega t + phase)]
///
/// Parameters (positional in this order, or keywords): ``radius`` [m], ``omega`` [rad/s],
/// ``center`` (default ``(0, 0)``), ``phase`` (default 0) [rad].
#[pyclass(module = "nonholo._native", name = "Circle", frozen, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyCircle {
    spec: AnyReference<f64>,
}

reference_class!(PyCircle, "Circle", "circle", &["radius", "omega", "center", "phase"], CENTER, {});

/// A square rotated by 45° with vertices ``(±a, 0)``, ``(0, ±a)`` about ``center``, one lap per
/// ``2π/|omega|`` starting at ``center + (a, 0)``.
///
/// ``timing="smooth"`` (spec Eq. 52: ``x = a cos φ |cos φ|``, ``y = a sin φ |sin φ|``, at rest at
/// the vertices; the default) or ``"constant_speed"`` (straight edges at constant speed; the
/// velocity jumps at the vertices). Parameters: ``a`` [m], ``omega`` [rad/s], ``center``,
/// ``timing``.
#[pyclass(module = "nonholo._native", name = "Diamond", frozen, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyDiamond {
    spec: AnyReference<f64>,
}

reference_class!(PyDiamond, "Diamond", "diamond", &["a", "omega", "center", "timing"], CENTER, {
    /// Lap period ``2π/|omega|`` [s].
    #[getter]
    fn period(&self) -> f64 {
        let AnyReference::Diamond(d) = &self.spec else { return f64::NAN };
        d.period()
    }
});

/// An Archimedean spiral about ``center`` (spec ``spherical.md`` Eq. 54)::
///
///     r(t) = center + (r0 + c t) [cos(omega t), sin(omega t)]
///
/// ``r0 >= 0`` [m], radial rate ``c`` [m/s] (``> 0`` when ``r0 = 0``), angular rate ``omega``
/// [rad/s], ``center``.
#[pyclass(module = "nonholo._native", name = "Spiral", frozen, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PySpiral {
    spec: AnyReference<f64>,
}

reference_class!(PySpiral, "Spiral", "spiral", &["r0", "c", "omega", "center"], CENTER, {});

/// A figure eight, the lemniscate of Gerono, about ``center`` (the crossing point)::
///
///     r(t) = center + [a sin(omega t), (a / 2) sin(2 omega t)]
///
/// half-width ``a > 0`` [m], one lap per ``2π/|omega|`` (``omega != 0``).
#[pyclass(module = "nonholo._native", name = "Lemniscate", frozen, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyLemniscate {
    spec: AnyReference<f64>,
}

reference_class!(PyLemniscate, "Lemniscate", "lemniscate", &["a", "omega", "center"], CENTER, {
    /// Lap period ``2π/|omega|`` [s].
    #[getter]
    fn period(&self) -> f64 {
        let AnyReference::Lemniscate(l) = &self.spec else { return f64::NAN };
        l.period()
    }
});

/// A reference through timed waypoints: ``points`` ``(n, 2)`` at strictly increasing ``times``
/// ``(n,)``, ``2 <= n <= 64``; the natural cubic spline (``smooth=True``, the default, as in
/// scenario files) or piecewise linear. Outside ``[times[0], times[-1]]`` the reference rests
/// at the end points.
#[pyclass(module = "nonholo._native", name = "Waypoints", frozen, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyWaypoints {
    spec: AnyReference<f64>,
}

reference_class!(
    PyWaypoints,
    "Waypoints",
    "waypoints",
    &["points", "times", "smooth"],
    &[("points", &[Dim::Named("n"), Dim::Fixed(2)]), ("times", &[Dim::Named("n")])],
    {
        fn __len__(&self) -> usize {
            match &self.spec {
                AnyReference::Waypoints(w) => w.len(),
                _ => 0,
            }
        }

        /// Waypoints, ``(n, 2)`` (a copy).
        #[getter]
        fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
            let AnyReference::Waypoints(w) = &self.spec else { return array(py, Vec::new(), &[0, 2]) };
            let flat: Vec<f64> = w.points().iter().flat_map(|p| [p[0], p[1]]).collect();
            array(py, flat, &[w.len(), 2])
        }

        /// Waypoint times, ``(n,)`` (a copy).
        #[getter]
        fn times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
            let AnyReference::Waypoints(w) = &self.spec else { return array(py, Vec::new(), &[0]) };
            array(py, w.times().to_vec(), &[w.len()])
        }
    }
);

pub(crate) fn register_references(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCircle>()?;
    m.add_class::<PyDiamond>()?;
    m.add_class::<PySpiral>()?;
    m.add_class::<PyLemniscate>()?;
    m.add_class::<PyWaypoints>()?;
    Ok(())
}
