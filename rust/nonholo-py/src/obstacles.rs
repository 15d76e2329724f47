//! Obstacles: `Obstacle` (shape × motion, the motion in `motions.rs`) and
//! `ObstacleField` (time-dependent queries for a robot disc, batched over points).
//!
//! Batch queries validate and copy the points, then run with the GIL released; large batches
//! are split across threads in contiguous chunks. Every point is answered by the same call as a
//! single query, so a batch equals the loop of single calls bit for bit, whatever the split.

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyFloat, PyList, PyTuple};

use nonholo::math::{wrap_angle, Vector2};
use nonholo::obstacles::{Motion, Nearest, Obstacle, ObstacleField, Shape};

use crate::convert::{
    array, detached, f64_array, finite, fmt_shape, pair, par_map, rows, rows_like, type_name, within_world,
    F64Array,
};
use crate::errors::{CoreResultExt, ParameterError, ShapeError, UnsupportedError};
use crate::models::fr;
use crate::motions::PyMotion;

// ---- helpers ----

/// A finite, non-negative scalar argument (robot radius, horizon).
fn non_negative(name: &str, v: f64) -> PyResult<f64> {
    finite(name, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(ParameterError::new_err(format!("`{name}` must be >= 0, got {v}")))
    }
}

/// `(x, y)` as Python writes a tuple of floats.
pub(crate) fn pair_repr(p: [f64; 2]) -> String {
    format!("({}, {})", fr(p[0]), fr(p[1]))
}

/// `[[x, y], ...]`.
pub(crate) fn points_repr(ps: &[[f64; 2]]) -> String {
    let items: Vec<String> = ps.iter().map(|p| format!("[{}, {}]", fr(p[0]), fr(p[1]))).collect();
    format!("[{}]", items.join(", "))
}

/// `(K, 2)` float64 points.
pub(crate) fn point_list(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; 2]>> {
    let arr = f64_array(obj, name, "(K, 2)")?;
    if arr.ndim() != 2 || arr.shape()[1] != 2 {
        return Err(ShapeError::new_err(format!(
            "`{name}`: expected shape (K, 2), got {}",
            fmt_shape(arr.shape())
        )));
    }
    let flat: Vec<f64> = arr.to_owned_array().iter().copied().collect();
    Ok(flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
}

// ---- Obstacle ----

/// One obstacle: a convex shape in its own frame and how that frame moves. Build one with
/// :meth:`circle`, :meth:`box`, :meth:`polygon` or :meth:`capsule`; give ``position`` (static,
/// default the origin) or ``motion`` (a :class:`Motion`), not both. ``angle`` [rad] is the
/// constant orientation of boxes, polygons and capsules (wrapped to ``(-π, π]``).
///
/// Shapes are validated: radii and half extents must be ``> 0``, a capsule's ``half_length``
/// ``>= 0``, a polygon needs at least 3 points, convex, with no three consecutive collinear and
/// no self-intersection (it is stored counter-clockwise).
#[pyclass(module = "nonholo._native", name = "Obstacle", frozen, eq, skip_from_py_object)]
#[derive(Debug, Clone)]
pub struct PyObstacle {
    inner: Obstacle,
    motion: Option<PyMotion>,
}

impl PartialEq for PyObstacle {
    fn eq(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
}

impl PyObstacle {
    /// The Python object of a core obstacle (validated).
    pub(crate) fn of(inner: Obstacle) -> PyResult<Self> {
        let shape = inner.shape.clone().validated().py()?;
        inner.motion.validate().py()?;
        let motion = PyMotion::of(&inner.motion);
        Ok(Self { inner: Obstacle { shape, motion: inner.motion }, motion })
    }

    fn build(
        shape: Shape,
        position: Option<&Bound<'_, PyAny>>,
        angle: f64,
        motion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let shape = shape.validated().py()?;
        // Angles wrap to (−π, π] like every angle of the package (NaN/inf is refused below).
        let angle = if angle.is_finite() { wrap_angle(angle) } else { angle };
        let motion = match motion {
            None => None,
            Some(m) => Some(
                m.cast::<PyMotion>()
                    .map_err(|_| {
                        UnsupportedError::new_err(format!(
                            "`motion` must be a Motion or None, got {}",
                            type_name(m)
                        ))
                    })?
                    .get()
                    .clone(),
            ),
        };
        let law = match (&motion, position) {
            (Some(_), Some(_)) => {
                return Err(ParameterError::new_err(
                    "give `position` (a static obstacle) or `motion`, not both",
                ))
            }
            (Some(m), None) => m.with_angle(angle),
            (None, p) => {
                let position = p.map(|p| pair(p, "position")).transpose()?.unwrap_or([0.0, 0.0]);
                Motion::Static { position, angle }
            }
        };
        law.validate().py()?;
        Ok(Self { inner: Obstacle { shape, motion: law }, motion })
    }

    fn angle_of(m: &Motion) -> f64 {
        match m {
            Motion::Static { angle, .. }
            | Motion::ConstantVelocity { angle, .. }
            | Motion::Waypoints { angle, .. }
            | Motion::Circular { angle, .. }
            | Motion::Sinusoid { angle, .. }
            | Motion::AlongReference { angle, .. } => *angle,
        }
    }

    /// `position=…` or `motion=…` for the `repr`.
    fn placement_repr(&self, py: Python<'_>) -> PyResult<String> {
        Ok(match (&self.motion, &self.inner.motion) {
            (Some(m), _) => format!("motion={}", m.__repr__(py)?),
            (None, Motion::Static { position, .. }) => format!("position={}", pair_repr(*position)),
            (None, other) => format!("motion={other:?}"),
        })
    }
}

#[pymethods]
impl PyObstacle {
    /// The obstacle as a dict (``{"shape": {...}, "motion": {...}}``, the form of a scenario
    /// file's ``[[obstacles]]`` entry).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::spec::dict_of(py, &self.inner)
    }

    /// The obstacle of a dict (``to_dict()`` output), validated.
    #[classmethod]
    fn from_dict(_cls: &Bound<'_, pyo3::types::PyType>, d: &Bound<'_, PyAny>) -> PyResult<Self> {
        let inner: Obstacle = crate::spec::from_dict(d, "Obstacle", "")?;
        Self::of(inner)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyAny>,))> {
        let py = slf.py();
        Ok((slf.get_type().getattr("from_dict")?, (crate::spec::dict_of(py, &slf.get().inner)?,)))
    }

    /// A disc of ``radius`` [m] centred at ``position`` (or moving with ``motion``).
    #[staticmethod]
    #[pyo3(signature = (radius, position = None, *, motion = None))]
    fn circle(
        radius: f64,
        position: Option<&Bound<'_, PyAny>>,
        motion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Self::build(Shape::Circle { radius }, position, 0.0, motion)
    }

    /// A box with ``half_extents`` ``(hx, hy)`` [m] along its axes, centred at ``position`` and
    /// rotated by ``angle``.
    #[staticmethod]
    #[pyo3(name = "box", signature = (half_extents, position = None, angle = 0.0, *, motion = None))]
    fn box_(
        half_extents: &Bound<'_, PyAny>,
        position: Option<&Bound<'_, PyAny>>,
        angle: f64,
        motion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let half_extents = pair(half_extents, "half_extents")?;
        Self::build(Shape::Box { half_extents }, position, angle, motion)
    }

    /// A convex polygon with ``vertices`` ``(K, 2)`` [m] in its own frame (either orientation),
    /// placed at ``position`` (default: the origin, so the vertices are world coordinates) and
    /// rotated by ``angle`` about that point.
    #[staticmethod]
    #[pyo3(signature = (vertices, position = None, angle = 0.0, *, motion = None))]
    fn polygon(
        vertices: &Bound<'_, PyAny>,
        position: Option<&Bound<'_, PyAny>>,
        angle: f64,
        motion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let vertices = point_list(vertices, "vertices")?;
        Self::build(Shape::ConvexPolygon { vertices }, position, angle, motion)
    }

    /// A capsule: the segment from ``(-half_length, 0)`` to ``(half_length, 0)`` in its own
    /// frame inflated by ``radius``, centred at ``position`` and rotated by ``angle``.
    #[staticmethod]
    #[pyo3(signature = (half_length, radius, position = None, angle = 0.0, *, motion = None))]
    fn capsule(
        half_length: f64,
        radius: f64,
        position: Option<&Bound<'_, PyAny>>,
        angle: f64,
        motion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Self::build(Shape::Capsule { half_length, radius }, position, angle, motion)
    }

    /// ``"circle"``, ``"box"``, ``"polygon"`` or ``"capsule"``.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner.shape {
            Shape::Circle { .. } => "circle",
            Shape::Box { .. } => "box",
            Shape::ConvexPolygon { .. } => "polygon",
            Shape::Capsule { .. } => "capsule",
        }
    }

    /// Orientation [rad] (constant).
    #[getter]
    fn angle(&self) -> f64 {
        Self::angle_of(&self.inner.motion)
    }

    /// The motion law, ``None`` for a static obstacle.
    #[getter]
    fn motion(&self) -> Option<PyMotion> {
        self.motion.clone()
    }

    /// True for a static obstacle.
    #[getter]
    fn is_static(&self) -> bool {
        self.inner.motion.is_static()
    }

    /// Radius of the smallest disc about the obstacle's frame origin that contains it [m].
    #[getter]
    fn bounding_radius(&self) -> f64 {
        self.inner.shape.bounding_radius()
    }

    /// Pose ``[x, y, angle]`` at time ``t``, ``(3,)``.
    #[pyo3(signature = (t = 0.0))]
    fn pose<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let p = self.inner.motion.pose_at(finite("t", t)?);
        array(py, vec![p.position[0], p.position[1], p.angle], &[3])
    }

    /// Velocity ``[vx, vy]`` [m/s] at time ``t``, ``(2,)`` (right derivative at waypoint knots).
    #[pyo3(signature = (t = 0.0))]
    fn velocity<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v = self.inner.motion.velocity_at(finite("t", t)?);
        array(py, vec![v[0], v[1]], &[2])
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let place = self.placement_repr(py)?;
        let angle = fr(self.angle());
        Ok(match &self.inner.shape {
            Shape::Circle { radius } => format!("Obstacle.circle({}, {place})", fr(*radius)),
            Shape::Box { half_extents } => {
                format!("Obstacle.box({}, {place}, angle={angle})", pair_repr(*half_extents))
            }
            Shape::ConvexPolygon { vertices } => {
                format!("Obstacle.polygon({}, {place}, angle={angle})", points_repr(vertices))
            }
            Shape::Capsule { half_length, radius } => {
                format!("Obstacle.capsule({}, {}, {place}, angle={angle})", fr(*half_length), fr(*radius))
            }
        })
    }
}

// ---- ObstacleField ----

/// A set of obstacles with time-dependent queries for a robot disc of ``radius`` (default 0: a
/// point) at time ``t``. Static obstacles sit in a bounding-volume hierarchy; moving ones are
/// checked one by one.
///
/// ``points`` is ``(2,)`` (scalar / 1-D results) or ``(N, 2)`` (arrays of length ``N``). The
/// signed distance is the gap to the nearest obstacle, negative (minus the penetration depth)
/// inside one; where obstacles overlap, the smallest (deepest) value counts. Batches release
/// the GIL, spread over the cores, and equal the loop of single calls bit for bit.
#[pyclass(module = "nonholo._native", name = "ObstacleField", frozen, skip_from_py_object)]
pub struct PyObstacleField {
    pub(crate) field: ObstacleField,
    items: Vec<PyObstacle>,
}

impl PyObstacleField {
    /// The field of core obstacles.
    pub(crate) fn of(obstacles: Vec<Obstacle>) -> PyResult<Self> {
        let items = obstacles.iter().cloned().map(PyObstacle::of).collect::<PyResult<Vec<_>>>()?;
        let field = ObstacleField::new(items.iter().map(|o| o.inner.clone()).collect()).py()?;
        Ok(Self { field, items })
    }

    /// Shared argument checks of the distance queries.
    fn disc_args(radius: f64, t: f64) -> PyResult<(f64, f64)> {
        Ok((within_world("radius", non_negative("radius", radius)?)?, within_world("t", t)?))
    }
}

#[pymethods]
impl PyObstacleField {
    /// A field of ``obstacles`` (a sequence of :class:`Obstacle`; may be empty).
    #[new]
    fn new(obstacles: &Bound<'_, PyAny>) -> PyResult<Self> {
        let iter = obstacles.try_iter().map_err(|_| {
            UnsupportedError::new_err(format!(
                "`obstacles` must be a sequence of Obstacle, got {}",
                type_name(obstacles)
            ))
        })?;
        let mut items = Vec::new();
        for (i, o) in iter.enumerate() {
            let o = o?;
            let ob = o.cast::<PyObstacle>().map_err(|_| {
                UnsupportedError::new_err(format!(
                    "`obstacles[{i}]` must be an Obstacle, got {}",
                    type_name(&o)
                ))
            })?;
            items.push(ob.get().clone());
        }
        let field = ObstacleField::new(items.iter().map(|o| o.inner.clone()).collect()).py()?;
        Ok(Self { field, items })
    }

    /// Signed distance of the disc to the nearest obstacle at time ``t``: a float for
    /// ``points`` ``(2,)``, ``(N,)`` for ``(N, 2)``; ``inf`` for an empty field.
    #[pyo3(signature = (points, radius = 0.0, t = 0.0))]
    fn signed_distance<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        radius: f64,
        t: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let ps = rows::<2>(points, "points")?;
        let (r, t) = Self::disc_args(radius, t)?;
        let field = &self.field;
        let d = detached(py, || par_map(&ps.rows, |p| field.signed_distance(p, r, t)))?;
        if ps.batched {
            let n = d.len();
            Ok(array(py, d, &[n])?.into_any())
        } else {
            Ok(PyFloat::new(py, d[0]).into_any())
        }
    }

    /// The nearest obstacle at time ``t``: ``(distance, index, point, normal)`` — the signed
    /// distance, the obstacle's index (int64), the nearest point of its boundary and its unit
    /// outward normal there. ``(N,)``, ``(N,)``, ``(N, 2)``, ``(N, 2)`` for ``points``
    /// ``(N, 2)``; a float, an int and two ``(2,)`` arrays for ``(2,)``. An empty field gives
    /// ``inf``, ``-1`` and NaN point and normal.
    #[pyo3(signature = (points, radius = 0.0, t = 0.0))]
    fn nearest<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        radius: f64,
        t: f64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let ps = rows::<2>(points, "points")?;
        let (r, t) = Self::disc_args(radius, t)?;
        let field = &self.field;
        let (dist, index, point, normal) = detached(py, || {
            let found: Vec<Option<Nearest>> = par_map(&ps.rows, |p| field.nearest(p, r, t));
            let n = found.len();
            let (mut dist, mut index) = (Vec::with_capacity(n), Vec::with_capacity(n));
            let (mut point, mut normal) = (Vec::with_capacity(2 * n), Vec::with_capacity(2 * n));
            for f in &found {
                match f {
                    Some(nb) => {
                        let c = &nb.contact;
                        dist.push(c.distance);
                        index.push(nb.obstacle as i64);
                        point.extend_from_slice(&[c.point[0], c.point[1]]);
                        normal.extend_from_slice(&[c.normal[0], c.normal[1]]);
                    }
                    None => {
                        dist.push(f64::INFINITY);
                        index.push(-1);
                        point.extend_from_slice(&[f64::NAN; 2]);
                        normal.extend_from_slice(&[f64::NAN; 2]);
                    }
                }
            }
            (dist, index, point, normal)
        })?;
        let n = dist.len();
        if ps.batched {
            PyTuple::new(
                py,
                [
                    array(py, dist, &[n])?.into_any(),
                    array(py, index, &[n])?.into_any(),
                    array(py, point, &[n, 2])?.into_any(),
                    array(py, normal, &[n, 2])?.into_any(),
                ],
            )
        } else {
            PyTuple::new(
                py,
                [
                    PyFloat::new(py, dist[0]).into_any(),
                    index[0].into_pyobject(py)?.into_any(),
                    array(py, point, &[2])?.into_any(),
                    array(py, normal, &[2])?.into_any(),
                ],
            )
        }
    }

    /// Indices (ascending) of the obstacles whose signed distance to the disc at ``point``
    /// ``(2,)`` is at most ``max_distance`` at time ``t``.
    #[pyo3(signature = (point, radius = 0.0, t = 0.0, *, max_distance))]
    fn within(
        &self,
        point: &Bound<'_, PyAny>,
        radius: f64,
        t: f64,
        max_distance: f64,
    ) -> PyResult<Vec<usize>> {
        let p = pair(point, "point")?;
        let (r, t) = Self::disc_args(radius, t)?;
        let max_distance = finite("max_distance", max_distance)?;
        let mut out = Vec::new();
        self.field.for_each_within(&Vector2::new(p[0], p[1]), r, t, max_distance, |i, _| out.push(i));
        out.sort_unstable();
        Ok(out)
    }

    /// First contact of discs starting at ``points`` with constant ``velocities`` over
    /// ``[t, t + horizon]``, each obstacle moving with its velocity at ``t``: ``(toi, index)``,
    /// the time from ``t`` [s] (``inf`` when free) and the obstacle hit (int64, ``-1`` when
    /// free). ``0`` means already in contact. ``(N,)`` arrays for ``points`` ``(N, 2)``
    /// (``velocities`` batched alike), a float and an int for ``(2,)``.
    #[pyo3(signature = (points, velocities, radius = 0.0, t = 0.0, *, horizon))]
    fn time_to_contact<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        velocities: &Bound<'py, PyAny>,
        radius: f64,
        t: f64,
        horizon: f64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let ps = rows::<2>(points, "points")?;
        let vs = rows_like::<2, 2>(velocities, "velocities", &ps, "points")?;
        let (r, t) = Self::disc_args(radius, t)?;
        let horizon = within_world("horizon", non_negative("horizon", horizon)?)?;
        let field = &self.field;
        let pv: Vec<(Vector2<f64>, Vector2<f64>)> =
            ps.rows.iter().copied().zip(vs.rows.iter().copied()).collect();
        let hits = detached(py, || {
            par_map(&pv, |(p, v)| field.time_to_contact(p, r, v, t, horizon))
                .into_iter()
                .collect::<Result<Vec<_>, _>>()
        })?
        .py()?;
        let toi: Vec<f64> = hits.iter().map(|h| h.map_or(f64::INFINITY, |(s, _)| s)).collect();
        let index: Vec<i64> = hits.iter().map(|h| h.map_or(-1, |(_, i)| i as i64)).collect();
        if ps.batched {
            let n = toi.len();
            PyTuple::new(py, [array(py, toi, &[n])?.into_any(), array(py, index, &[n])?.into_any()])
        } else {
            PyTuple::new(py, [PyFloat::new(py, toi[0]).into_any(), index[0].into_pyobject(py)?.into_any()])
        }
    }

    /// Poses ``[x, y, angle]`` of all obstacles at time ``t``, ``(K, 3)``.
    #[pyo3(signature = (t = 0.0))]
    fn poses<'py>(&self, py: Python<'py>, t: f64) -> PyResult<F64Array<'py>> {
        let t = finite("t", t)?;
        let k = self.field.len();
        let mut out = Vec::with_capacity(3 * k);
        for i in 0..k {
            let p = self.field.pose_at(i, t);
            out.extend_from_slice(&[p.position[0], p.position[1], p.angle]);
        }
        array(py, out, &[k, 3])
    }

    /// Velocities ``[vx, vy]`` [m/s] of all obstacles at time ``t``, ``(K, 2)``.
    #[pyo3(signature = (t = 0.0))]
    fn velocities<'py>(&self, py: Python<'py>, t: f64) -> PyResult<F64Array<'py>> {
        let t = finite("t", t)?;
        let k = self.field.len();
        let mut out = Vec::with_capacity(2 * k);
        for i in 0..k {
            let v = self.field.velocity_at(i, t);
            out.extend_from_slice(&[v[0], v[1]]);
        }
        array(py, out, &[k, 2])
    }

    /// The obstacles (polygons counter-clockwise), a new list.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.items.iter().cloned())
    }

    /// True when some obstacle moves.
    #[getter]
    fn has_moving(&self) -> bool {
        self.field.has_moving()
    }

    fn __len__(&self) -> usize {
        self.items.len()
    }

    /// The obstacles as dicts (see :meth:`Obstacle.to_dict`).
    fn to_list<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::spec::dict_of(py, &self.field.obstacles().to_vec())
    }

    /// The field of a list of obstacle dicts (``to_list()`` output).
    #[classmethod]
    fn from_list(_cls: &Bound<'_, pyo3::types::PyType>, items: &Bound<'_, PyAny>) -> PyResult<Self> {
        let obstacles: Vec<Obstacle> = crate::spec::from_dict(items, "ObstacleField", "")?;
        Self::of(obstacles)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyAny>,))> {
        let py = slf.py();
        Ok((
            slf.get_type().getattr("from_list")?,
            (crate::spec::dict_of(py, &slf.get().field.obstacles().to_vec())?,),
        ))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        const FULL: usize = 6;
        if self.items.len() <= FULL {
            let items: Vec<String> = self.items.iter().map(|o| o.__repr__(py)).collect::<PyResult<_>>()?;
            return Ok(format!("ObstacleField([{}])", items.join(", ")));
        }
        let mut counts = [0usize; 4];
        for o in &self.items {
            counts[match o.inner.shape {
                Shape::Circle { .. } => 0,
                Shape::Box { .. } => 1,
                Shape::ConvexPolygon { .. } => 2,
                Shape::Capsule { .. } => 3,
            }] += 1;
        }
        let moving = self.items.iter().filter(|o| !o.inner.motion.is_static()).count();
        Ok(format!(
            "<ObstacleField: {} obstacles ({} circle, {} box, {} polygon, {} capsule; {moving} moving)>",
            self.items.len(),
            counts[0],
            counts[1],
            counts[2],
            counts[3]
        ))
    }
}

/// The obstacles of an argument: `None` (none), an `ObstacleField`, or a sequence of
/// `Obstacle`.
///
/// # Errors
/// `UnsupportedError` for anything else.
pub(crate) fn extract_obstacles(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Obstacle>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(Vec::new()) };
    if let Ok(f) = obj.cast::<PyObstacleField>() {
        return Ok(f.get().field.obstacles().to_vec());
    }
    let iter = obj.try_iter().map_err(|_| {
        UnsupportedError::new_err(format!(
            "`obstacles` must be an ObstacleField, a sequence of Obstacle or None, got {}",
            type_name(obj)
        ))
    })?;
    iter.enumerate()
        .map(|(i, o)| {
            let o = o?;
            o.cast::<PyObstacle>().map(|b| b.get().inner.clone()).map_err(|_| {
                UnsupportedError::new_err(format!(
                    "`obstacles[{i}]` must be an Obstacle, got {}",
                    type_name(&o)
                ))
            })
        })
        .collect()
}

pub(crate) fn register_obstacles(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyObstacle>()?;
    m.add_class::<PyObstacleField>()?;
    Ok(())
}
