//! `Motion`: how an obstacle moves (a pure function of time), the motion laws of
//! `nonholo::obstacles::Motion` as Python values.

use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use nonholo::obstacles::Motion;

use crate::convert::{f64_array, fmt_shape, pair};
use crate::errors::{CoreResultExt, ShapeError};
use crate::models::fr;
use crate::obstacles::{pair_repr, point_list, points_repr};
use crate::references::extract_reference;

/// How an obstacle moves: a pure function of time for its position (its orientation is the
/// obstacle's constant ``angle``). Build one with a static method and pass it as
/// ``motion=`` to an :class:`Obstacle` constructor; ``motion=None`` means static.
///
/// - :meth:`constant_velocity`: ``p(t) = origin + velocity (t - t0)``
/// - :meth:`waypoints`: piecewise linear through ``positions`` at increasing ``times``, holding
///   at the ends (or repeating with period ``times[-1] - times[0]`` when ``looping``)
/// - :meth:`circular`: ``p(t) = center + radius [cos(omega t + phase), sin(omega t + phase)]``
/// - :meth:`sinusoid`: ``p(t) = center + amplitude sin(omega t + phase)`` (vector amplitude)
/// - :meth:`along_reference`: ``p(t) = r(time_offset + time_scale t) + offset`` for a reference
///   ``r``; ``time_scale = -1`` runs it backwards (spec ``spherical.md`` §6: the diamond's
///   moving obstacle is ``r(40 - t) + (0.2, 0.2)``).
#[pyclass(module = "nonholo._native", name = "Motion", frozen, eq, skip_from_py_object)]
#[derive(Debug, Clone)]
pub struct PyMotion {
    /// The motion law with `angle = 0` (the obstacle sets its angle).
    pub(crate) inner: Motion,
}

impl PartialEq for PyMotion {
    fn eq(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
}

impl PyMotion {
    fn checked(inner: Motion) -> PyResult<Self> {
        inner.validate().py()?;
        Ok(Self { inner })
    }

    /// The `Motion` object of an obstacle's motion law (its angle dropped: the obstacle keeps
    /// it), or `None` for a static obstacle.
    pub(crate) fn of(law: &Motion) -> Option<Self> {
        if matches!(law, Motion::Static { .. }) {
            return None;
        }
        Some(Self { inner: Self { inner: law.clone() }.with_angle(0.0) })
    }

    /// The motion with the obstacle's orientation.
    pub(crate) fn with_angle(&self, angle: f64) -> Motion {
        let mut m = self.inner.clone();
        match &mut m {
            Motion::Static { angle: a, .. }
            | Motion::ConstantVelocity { angle: a, .. }
            | Motion::Waypoints { angle: a, .. }
            | Motion::Circular { angle: a, .. }
            | Motion::Sinusoid { angle: a, .. }
            | Motion::AlongReference { angle: a, .. } => *a = angle,
        }
        m
    }
}

#[pymethods]
impl PyMotion {
    /// Constant velocity: ``p(t) = origin + velocity (t - t0)``.
    #[staticmethod]
    #[pyo3(signature = (origin, velocity, t0 = 0.0))]
    fn constant_velocity(origin: &Bound<'_, PyAny>, velocity: &Bound<'_, PyAny>, t0: f64) -> PyResult<Self> {
        let origin = pair(origin, "origin")?;
        let velocity = pair(velocity, "velocity")?;
        Self::checked(Motion::ConstantVelocity { origin, velocity, t0, angle: 0.0 })
    }

    /// Piecewise linear through ``positions`` ``(n, 2)`` at strictly increasing ``times``
    /// ``(n,)``, ``n >= 2``. Before ``times[0]`` it waits at the first point, after
    /// ``times[-1]`` at the last, or with ``looping=True`` it repeats with period
    /// ``times[-1] - times[0]`` (jumping back unless the last point repeats the first).
    #[staticmethod]
    #[pyo3(signature = (times, positions, looping = false))]
    fn waypoints(times: &Bound<'_, PyAny>, positions: &Bound<'_, PyAny>, looping: bool) -> PyResult<Self> {
        let positions = point_list(positions, "positions")?;
        let t = f64_array(times, "times", "(n,)")?;
        if t.ndim() != 1 || t.shape()[0] != positions.len() {
            return Err(ShapeError::new_err(format!(
                "`times`: expected shape ({},) to match `positions`, got {}",
                positions.len(),
                fmt_shape(t.shape())
            )));
        }
        let times: Vec<f64> = t.to_owned_array().iter().copied().collect();
        Self::checked(Motion::Waypoints { times, positions, looping, angle: 0.0 })
    }

    /// Uniform circular motion
    /// ``p(t) = center + radius [cos(omega t + phase), sin(omega t + phase)]``, ``radius > 0``.
    #[staticmethod]
    #[pyo3(signature = (center, radius, omega, phase = 0.0))]
    fn circular(center: &Bound<'_, PyAny>, radius: f64, omega: f64, phase: f64) -> PyResult<Self> {
        let center = pair(center, "center")?;
        Self::checked(Motion::Circular { center, radius, omega, phase, angle: 0.0 })
    }

    /// Harmonic oscillation ``p(t) = center + amplitude sin(omega t + phase)`` (``amplitude``
    /// is a vector ``(ax, ay)``).
    #[staticmethod]
    #[pyo3(signature = (center, amplitude, omega, phase = 0.0))]
    fn sinusoid(
        center: &Bound<'_, PyAny>,
        amplitude: &Bound<'_, PyAny>,
        omega: f64,
        phase: f64,
    ) -> PyResult<Self> {
        let center = pair(center, "center")?;
        let amplitude = pair(amplitude, "amplitude")?;
        Self::checked(Motion::Sinusoid { center, amplitude, omega, phase, angle: 0.0 })
    }

    /// Along a reference trajectory (``Circle``, ``Diamond``, ``Spiral``, ``Lemniscate`` or
    /// ``Waypoints``) with a time map: ``p(t) = r(time_offset + time_scale t) + offset``.
    #[staticmethod]
    #[pyo3(signature = (reference, time_offset = 0.0, time_scale = 1.0, offset = None))]
    fn along_reference(
        reference: &Bound<'_, PyAny>,
        time_offset: f64,
        time_scale: f64,
        offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let r = extract_reference(reference, "reference")?;
        let offset = offset.map(|o| pair(o, "offset")).transpose()?.unwrap_or([0.0, 0.0]);
        Self::checked(Motion::AlongReference {
            reference: Box::new(r),
            time_offset,
            time_scale,
            offset,
            angle: 0.0,
        })
    }

    /// ``"static"``, ``"constant_velocity"``, ``"waypoints"``, ``"circular"``, ``"sinusoid"`` or
    /// ``"along_reference"``.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner {
            Motion::Static { .. } => "static",
            Motion::ConstantVelocity { .. } => "constant_velocity",
            Motion::Waypoints { .. } => "waypoints",
            Motion::Circular { .. } => "circular",
            Motion::Sinusoid { .. } => "sinusoid",
            Motion::AlongReference { .. } => "along_reference",
        }
    }

    pub(crate) fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(match &self.inner {
            Motion::Static { position, .. } => format!("Motion.static({})", pair_repr(*position)),
            Motion::ConstantVelocity { origin, velocity, t0, .. } => format!(
                "Motion.constant_velocity(origin={}, velocity={}, t0={})",
                pair_repr(*origin),
                pair_repr(*velocity),
                fr(*t0)
            ),
            Motion::Waypoints { times, positions, looping, .. } => {
                let ts: Vec<String> = times.iter().map(|t| fr(*t)).collect();
                format!(
                    "Motion.waypoints(times=[{}], positions={}, looping={})",
                    ts.join(", "),
                    points_repr(positions),
                    if *looping { "True" } else { "False" }
                )
            }
            Motion::Circular { center, radius, omega, phase, .. } => format!(
                "Motion.circular(center={}, radius={}, omega={}, phase={})",
                pair_repr(*center),
                fr(*radius),
                fr(*omega),
                fr(*phase)
            ),
            Motion::Sinusoid { center, amplitude, omega, phase, .. } => format!(
                "Motion.sinusoid(center={}, amplitude={}, omega={}, phase={})",
                pair_repr(*center),
                pair_repr(*amplitude),
                fr(*omega),
                fr(*phase)
            ),
            Motion::AlongReference { reference, time_offset, time_scale, offset, .. } => format!(
                "Motion.along_reference({}, time_offset={}, time_scale={}, offset={})",
                crate::references::reference_object(py, reference)?.repr()?,
                fr(*time_offset),
                fr(*time_scale),
                pair_repr(*offset)
            ),
        })
    }
}

pub(crate) fn register_motions(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyMotion>()
}
