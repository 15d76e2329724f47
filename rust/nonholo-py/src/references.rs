//! Reference trajectories: `Circle`, `Diamond`, `Spiral`, `Lemniscate`, `Waypoints`.

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use nonholo::reference::{
    AnyReference, Circle, Diamond, DiamondTiming, Lemniscate, Reference, Spiral, Waypoints, MAX_WAYPOINTS,
};

use crate::convert::{array, detached, f64_array, finite, fmt_shape, pair, type_name};
use crate::errors::{CoreResultExt, ParameterError, ShapeError, UnsupportedError};
use crate::models::fr;

/// The reference behind a Python reference object.
///
/// # Errors
/// `UnsupportedError` for any other object.
pub(crate) fn extract_reference(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<AnyReference<f64>> {
    if let Ok(r) = obj.cast::<PyCircle>() {
        Ok(AnyReference::Circle(r.get().inner))
    } else if let Ok(r) = obj.cast::<PyDiamond>() {
        Ok(AnyReference::Diamond(r.get().inner))
    } else if let Ok(r) = obj.cast::<PySpiral>() {
        Ok(AnyReference::Spiral(r.get().inner))
    } else if let Ok(r) = obj.cast::<PyLemniscate>() {
        Ok(AnyReference::Lemniscate(r.get().inner))
    } else if let Ok(r) = obj.cast::<PyWaypoints>() {
        Ok(AnyReference::Waypoints(r.get().inner.clone()))
    } else {
        Err(UnsupportedError::new_err(format!(
            "`{name}` must be a Circle, Diamond, Spiral, Lemniscate or Waypoints, got {}",
            type_name(obj)
        )))
    }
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
        return Ok(Times::Scalar(finite("t", t)?));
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

/// One `#[pymethods]` block per class: `sample` plus the class's own items.
macro_rules! reference_class {
    ($ty:ty, { $($own:tt)* }) => {
        #[pymethods]
        impl $ty {
            $($own)*

            /// Samples the reference: ``(pos, vel, acc)``, each ``(2,)`` for a scalar ``t`` and
            /// ``(T, 2)`` for an array ``t`` of shape ``(T,)``.
            fn sample<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Triple<'py>> {
                sample_impl(py, &self.inner, t)
            }
        }
    };
}

fn center_repr(c: &nonholo::math::Vector2<f64>) -> String {
    format!("({}, {})", fr(c[0]), fr(c[1]))
}

fn center_tuple(c: &nonholo::math::Vector2<f64>) -> (f64, f64) {
    (c[0], c[1])
}

/// A circle of radius ``radius`` about ``center``, travelled at angular rate ``omega``
/// (counter-clockwise for ``omega > 0``) from phase ``phase``::
///
///     r(t) = center + radius * [cos(omega t + phase), sin(omega t + phase)]
#[pyclass(module = "nonholo._native", name = "Circle", frozen, eq, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyCircle {
    inner: Circle<f64>,
}

reference_class!(PyCircle, {
    #[new]
    #[pyo3(signature = (radius, omega, center = None, phase = 0.0))]
    fn new(radius: f64, omega: f64, center: Option<&Bound<'_, PyAny>>, phase: f64) -> PyResult<Self> {
        let c = center.map(|c| pair(c, "center")).transpose()?.unwrap_or([0.0, 0.0]);
        Ok(Self { inner: Circle::new(radius, omega, c, phase).py()? })
    }

    /// Radius [m].
    #[getter]
    fn radius(&self) -> f64 {
        self.inner.radius
    }

    /// Angular rate [rad/s] (sign = direction).
    #[getter]
    fn omega(&self) -> f64 {
        self.inner.omega
    }

    /// Centre ``(x, y)`` [m].
    #[getter]
    fn center(&self) -> (f64, f64) {
        center_tuple(&self.inner.center)
    }

    /// Phase at ``t = 0`` [rad].
    #[getter]
    fn phase(&self) -> f64 {
        self.inner.phase
    }

    fn __repr__(&self) -> String {
        let c = &self.inner;
        format!(
            "Circle(radius={}, omega={}, center={}, phase={})",
            fr(c.radius),
            fr(c.omega),
            center_repr(&c.center),
            fr(c.phase)
        )
    }

    fn __getnewargs__(&self) -> (f64, f64, (f64, f64), f64) {
        let c = &self.inner;
        (c.radius, c.omega, center_tuple(&c.center), c.phase)
    }
});

fn timing_name(t: DiamondTiming) -> &'static str {
    match t {
        DiamondTiming::Smooth => "smooth",
        DiamondTiming::ConstantSpeed => "constant_speed",
    }
}

/// A square rotated by 45° with vertices ``(±a, 0)``, ``(0, ±a)`` about ``center``, one lap per
/// ``2π/|omega|`` starting at ``center + (a, 0)``.
///
/// ``timing="smooth"`` (spec Eq. 52: ``x = a cos φ |cos φ|``, ``y = a sin φ |sin φ|``, at rest at
/// the vertices) or ``"constant_speed"`` (straight edges at constant speed; the velocity jumps at
/// the vertices).
#[pyclass(module = "nonholo._native", name = "Diamond", frozen, eq, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyDiamond {
    inner: Diamond<f64>,
}

reference_class!(PyDiamond, {
    #[new]
    #[pyo3(signature = (a, omega, center = None, timing = "smooth"))]
    fn new(a: f64, omega: f64, center: Option<&Bound<'_, PyAny>>, timing: &str) -> PyResult<Self> {
        let c = center.map(|c| pair(c, "center")).transpose()?.unwrap_or([0.0, 0.0]);
        let timing = match timing {
            "smooth" => DiamondTiming::Smooth,
            "constant_speed" => DiamondTiming::ConstantSpeed,
            other => {
                return Err(ParameterError::new_err(format!(
                    "invalid parameter `timing`: expected 'smooth' or 'constant_speed', got {other:?}"
                )))
            }
        };
        Ok(Self { inner: Diamond::new(a, omega, c, timing).py()? })
    }

    /// Half-diagonal (centre-to-vertex distance) [m].
    #[getter]
    fn a(&self) -> f64 {
        self.inner.a
    }

    /// Lap rate [rad/s] (sign = direction).
    #[getter]
    fn omega(&self) -> f64 {
        self.inner.omega
    }

    /// Centre ``(x, y)`` [m].
    #[getter]
    fn center(&self) -> (f64, f64) {
        center_tuple(&self.inner.center)
    }

    /// ``"smooth"`` or ``"constant_speed"``.
    #[getter]
    fn timing(&self) -> &'static str {
        timing_name(self.inner.timing)
    }

    /// Lap period ``2π/|omega|`` [s].
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }

    fn __repr__(&self) -> String {
        let d = &self.inner;
        format!(
            "Diamond(a={}, omega={}, center={}, timing={:?})",
            fr(d.a),
            fr(d.omega),
            center_repr(&d.center),
            timing_name(d.timing)
        )
    }

    fn __getnewargs__(&self) -> (f64, f64, (f64, f64), &'static str) {
        let d = &self.inner;
        (d.a, d.omega, center_tuple(&d.center), timing_name(d.timing))
    }
});

/// An Archimedean spiral about ``center`` (spec ``spherical.md`` Eq. 54)::
///
///     r(t) = center + (r0 + c t) [cos(omega t), sin(omega t)]
///
/// ``r0 >= 0`` [m], radial rate ``c`` [m/s] (``> 0`` when ``r0 = 0``), angular rate ``omega``.
#[pyclass(module = "nonholo._native", name = "Spiral", frozen, eq, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PySpiral {
    inner: Spiral<f64>,
}

reference_class!(PySpiral, {
    #[new]
    #[pyo3(signature = (r0, c, omega, center = None))]
    fn new(r0: f64, c: f64, omega: f64, center: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let ctr = center.map(|c| pair(c, "center")).transpose()?.unwrap_or([0.0, 0.0]);
        Ok(Self { inner: Spiral::new(r0, c, omega, ctr).py()? })
    }

    /// Initial radius [m].
    #[getter]
    fn r0(&self) -> f64 {
        self.inner.r0
    }

    /// Radial rate [m/s].
    #[getter]
    fn c(&self) -> f64 {
        self.inner.c
    }

    /// Angular rate [rad/s].
    #[getter]
    fn omega(&self) -> f64 {
        self.inner.omega
    }

    /// Centre ``(x, y)`` [m].
    #[getter]
    fn center(&self) -> (f64, f64) {
        center_tuple(&self.inner.center)
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Spiral(r0={}, c={}, omega={}, center={})",
            fr(s.r0),
            fr(s.c),
            fr(s.omega),
            center_repr(&s.center)
        )
    }

    fn __getnewargs__(&self) -> (f64, f64, f64, (f64, f64)) {
        let s = &self.inner;
        (s.r0, s.c, s.omega, center_tuple(&s.center))
    }
});

/// A figure eight, the lemniscate of Gerono, about ``center`` (the crossing point)::
///
///     r(t) = center + [a sin(omega t), (a / 2) sin(2 omega t)]
///
/// half-width ``a > 0`` [m], one lap per ``2π/|omega|`` (``omega != 0``).
#[pyclass(module = "nonholo._native", name = "Lemniscate", frozen, eq, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyLemniscate {
    inner: Lemniscate<f64>,
}

reference_class!(PyLemniscate, {
    #[new]
    #[pyo3(signature = (a, omega, center = None))]
    fn new(a: f64, omega: f64, center: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let c = center.map(|c| pair(c, "center")).transpose()?.unwrap_or([0.0, 0.0]);
        Ok(Self { inner: Lemniscate::new(a, omega, c).py()? })
    }

    /// Half-width [m].
    #[getter]
    fn a(&self) -> f64 {
        self.inner.a
    }

    /// Lap rate [rad/s].
    #[getter]
    fn omega(&self) -> f64 {
        self.inner.omega
    }

    /// Centre ``(x, y)`` [m].
    #[getter]
    fn center(&self) -> (f64, f64) {
        center_tuple(&self.inner.center)
    }

    /// Lap period ``2π/|omega|`` [s].
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }

    fn __repr__(&self) -> String {
        let l = &self.inner;
        format!("Lemniscate(a={}, omega={}, center={})", fr(l.a), fr(l.omega), center_repr(&l.center))
    }

    fn __getnewargs__(&self) -> (f64, f64, (f64, f64)) {
        let l = &self.inner;
        (l.a, l.omega, center_tuple(&l.center))
    }
});

/// A reference through timed waypoints: ``points`` ``(n, 2)`` at strictly increasing ``times``
/// ``(n,)``, ``2 <= n <= 64``; piecewise linear, or the natural cubic spline with
/// ``smooth=True``. Outside ``[times[0], times[-1]]`` the reference rests at the end points.
#[pyclass(module = "nonholo._native", name = "Waypoints", frozen, eq, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyWaypoints {
    inner: Waypoints<f64>,
}

reference_class!(PyWaypoints, {
    #[new]
    #[pyo3(signature = (points, times, smooth = false))]
    fn new(points: &Bound<'_, PyAny>, times: &Bound<'_, PyAny>, smooth: bool) -> PyResult<Self> {
        let p = f64_array(points, "points", "(n, 2)")?;
        if p.ndim() != 2 || p.shape()[1] != 2 {
            return Err(ShapeError::new_err(format!(
                "`points`: expected shape (n, 2), got {}",
                fmt_shape(p.shape())
            )));
        }
        let flat: Vec<f64> = p.to_owned_array().iter().copied().collect();
        let pts: Vec<[f64; 2]> = flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
        let t = f64_array(times, "times", "(n,)")?;
        if t.ndim() != 1 || t.shape()[0] != pts.len() {
            return Err(ShapeError::new_err(format!(
                "`times`: expected shape ({},) to match `points`, got {}",
                pts.len(),
                fmt_shape(t.shape())
            )));
        }
        if pts.len() > MAX_WAYPOINTS {
            return Err(ParameterError::new_err(format!(
                "invalid parameter `points`: at most {MAX_WAYPOINTS} waypoints, got {}",
                pts.len()
            )));
        }
        let ts: Vec<f64> = t.to_owned_array().iter().copied().collect();
        Ok(Self { inner: Waypoints::new(&pts, &ts, smooth).py()? })
    }

    /// Waypoints, ``(n, 2)`` (a copy).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let pts = self.inner.points();
        let flat: Vec<f64> = pts.iter().flat_map(|p| [p[0], p[1]]).collect();
        array(py, flat, &[pts.len(), 2])
    }

    /// Waypoint times, ``(n,)`` (a copy).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let ts = self.inner.times().to_vec();
        let n = ts.len();
        array(py, ts, &[n])
    }

    /// True for the natural cubic spline, false for piecewise-linear interpolation.
    #[getter]
    fn smooth(&self) -> bool {
        self.inner.is_smooth()
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        let w = &self.inner;
        let pts: Vec<String> = w.points().iter().map(|p| format!("[{}, {}]", fr(p[0]), fr(p[1]))).collect();
        let ts: Vec<String> = w.times().iter().map(|t| fr(*t)).collect();
        let smooth = if w.is_smooth() { "True" } else { "False" };
        format!("Waypoints(points=[{}], times=[{}], smooth={smooth})", pts.join(", "), ts.join(", "))
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let points = self.points(py)?;
        let times = self.times(py)?;
        PyTuple::new(
            py,
            [
                points.into_any(),
                times.into_any(),
                pyo3::types::PyBool::new(py, self.inner.is_smooth()).to_owned().into_any(),
            ],
        )
    }
});

pub(crate) fn register_references(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCircle>()?;
    m.add_class::<PyDiamond>()?;
    m.add_class::<PySpiral>()?;
    m.add_class::<PyLemniscate>()?;
    m.add_class::<PyWaypoints>()?;
    Ok(())
}
