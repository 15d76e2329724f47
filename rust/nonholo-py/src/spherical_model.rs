//! The pendulum-driven spherical robot as a Python model (spec `spherical.md` §2):
//! `SphericalRobot`, Model O / Model L with velocity or torque inputs, a thin builder of the
//! `model = "spherical"` plant spec, with its batched model maps.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use nonholo::error::Error;
use nonholo::integrate::Integrator;
use nonholo::math::SMatrix;
use nonholo::models::{Dynamics, SphericalParams, SphericalRobot};
use nonholo_sim::system::{
    BuiltPlant, PlantSpec, SphericalInputs, SphericalPlant, SphericalRobotSpec, SphericalSpec,
};

use crate::convert::{array, detached, positive, rows, rows_like, rows_out, type_name, F64Array, Rows};
use crate::errors::{CoreResultExt, ParameterError, SolverError, UnsupportedError};
use crate::spec::{from_value_args, spec_class, PySpec};

/// A core error raised for row `i` of a batch argument `name` (the class follows
/// [`crate::errors::core_err`]; the message names the row).
fn row_err(e: Error, name: &str, i: usize, batched: bool) -> PyErr {
    let at = if batched { format!("`{name}[{i}]`") } else { format!("`{name}`") };
    let msg = format!("{at}: {e}");
    match e {
        Error::InvalidParameter { .. } | Error::NonFinite { .. } => ParameterError::new_err(msg),
        Error::Unsupported { .. } => UnsupportedError::new_err(msg),
        Error::Singular { .. } => SolverError::new_err(msg),
    }
}

/// `R × C` matrices in C order, shaped `(R, C)` or `(N, R, C)` like the input rows.
fn matrices_out<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    mats: impl Iterator<Item = SMatrix<f64, R, C>>,
    n: usize,
    batched: bool,
) -> PyResult<F64Array<'py>> {
    let mut out = Vec::with_capacity(n * R * C);
    for m in mats {
        // nalgebra is column-major; NumPy wants C order (row-major).
        for i in 0..R {
            for j in 0..C {
                out.push(m[(i, j)]);
            }
        }
    }
    rows_out(py, out, n, &[R, C], batched)
}

/// A float per row: a Python float for one row, a float64 array `(N,)` for a batch.
fn scalars_out<'py>(py: Python<'py>, v: Vec<f64>, batched: bool) -> PyResult<Bound<'py, PyAny>> {
    if batched {
        let n = v.len();
        Ok(array(py, v, &[n])?.into_any())
    } else {
        Ok(v.first().copied().unwrap_or(0.0).into_pyobject(py)?.into_any())
    }
}

fn names(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// The pendulum-driven spherical robot (spec ``spherical.md`` §2).
///
/// ``variant`` is ``"level"`` (Model O, §2.2, the default: the pendulum's platform stays level at
/// heading ``platform_heading``; ``G`` is invertible everywhere) or ``"lean"`` (Model L, §2.1:
/// the axle leans by ``phi`` and forward rolling while leaned turns the heading; valid for
/// ``|cos phi| > 0.05``). ``inputs`` is ``"torque"`` (state ``[x, y, psi, beta, phi, beta_dot,
/// phi_dot]``, input ``[tau_beta, tau_phi]``, ``dz/dt = [S(q) v, Mbar^-1 (tau - nbar)]``) or
/// ``"velocity"`` (state ``[x, y, psi, beta, phi]``, input ``[beta_dot, phi_dot]``,
/// ``dq/dt = S(q) v``). ``variant`` and ``inputs`` may be given positionally; the other
/// parameters (keywords) are those of §9: ``radius`` (0.15 m), ``shell_mass`` (1 kg),
/// ``shell_inertia`` (0.014 kg m^2), ``pendulum_mass`` (1 kg), ``pendulum_offset`` (0.05 m),
/// ``frame_inertia`` (0.002 kg m^2), ``gravity`` (9.81), ``platform_heading`` (0 rad), and
/// ``tau_max`` (``inf``), which clips each torque in :meth:`saturate` and in simulations
/// (torque plant only). The object is its spec (``to_dict()``: ``model = "spherical"``).
///
/// The model maps take configurations ``q = [x, y, psi, beta, phi]`` ``(5,)`` or ``(N, 5)``.
#[pyclass(module = "nonholo._native", name = "SphericalRobot", frozen, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PySphericalRobot {
    pub(crate) spec: PlantSpec,
    pub(crate) plant: SphericalPlant,
}

impl PySpec for PySphericalRobot {
    type Spec = PlantSpec;
    const CLASS: &'static str = "SphericalRobot";
    const TAG: Option<(&'static str, &'static str)> = Some(("model", "spherical"));
    fn spec(&self) -> &PlantSpec {
        &self.spec
    }
    fn from_spec(_py: Python<'_>, spec: PlantSpec) -> PyResult<Self> {
        match spec.build().py()? {
            BuiltPlant::Spherical(plant) => Ok(Self { spec, plant }),
            BuiltPlant::Planar(_) => {
                Err(UnsupportedError::new_err("SphericalRobot: expected model = \"spherical\""))
            }
        }
    }
}

impl PySphericalRobot {
    /// The robot model (also what the controllers invert).
    pub(crate) fn robot(&self) -> &SphericalRobot<f64> {
        match &self.plant {
            SphericalPlant::Kinematic(p) => &p.robot,
            SphericalPlant::Dynamic(p) => p.robot(),
        }
    }

    fn params(&self) -> &SphericalParams<f64> {
        self.robot().params()
    }

    /// A robot object for a law's robot spec, with `inputs`.
    pub(crate) fn of_robot(spec: SphericalRobotSpec, inputs: SphericalInputs) -> PyResult<Self> {
        let spec = PlantSpec::Spherical(SphericalSpec { robot: spec, inputs, tau_max: f64::INFINITY });
        match spec.build().py()? {
            BuiltPlant::Spherical(plant) => Ok(Self { spec, plant }),
            BuiltPlant::Planar(_) => Err(SolverError::new_err("internal error: spherical spec")),
        }
    }

    /// The robot's spec (model and parameters: what a law's `robot` holds).
    pub(crate) fn robot_spec(&self) -> SphericalRobotSpec {
        SphericalRobotSpec::of(self.robot())
    }

    /// `Dynamics::info` of the plant.
    pub(crate) fn info_name(&self) -> &'static str {
        match &self.plant {
            SphericalPlant::Kinematic(p) => p.info().name,
            SphericalPlant::Dynamic(p) => p.info().name,
        }
    }

    fn configurations(q: &Bound<'_, PyAny>) -> PyResult<Rows<5>> {
        rows::<5>(q, "q")
    }
}

/// Dispatches `$body` on the plant with `$p` bound to the typed plant and `$nx` its state size.
macro_rules! with_plant {
    ($self:expr, |$p:ident, $nx:ident| $body:expr) => {
        match &$self.plant {
            SphericalPlant::Kinematic($p) => {
                const $nx: usize = 5;
                $body
            }
            SphericalPlant::Dynamic($p) => {
                const $nx: usize = 7;
                $body
            }
        }
    };
}

fn step_impl<'py, const NX: usize, M: Dynamics<f64, NX, 2> + Sync>(
    py: Python<'py>,
    m: &M,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
    dt: f64,
    integrator: &str,
) -> PyResult<F64Array<'py>> {
    let integ = Integrator::from_name(integrator).py()?;
    positive("dt", dt)?;
    integ.check_model(m).py()?;
    let xs = rows::<NX>(x, "x")?;
    let us = rows_like::<2, NX>(u, "u", &xs, "x")?;
    let out = detached(py, || -> nonholo::error::Result<Vec<f64>> {
        let mut out = Vec::with_capacity(xs.len() * NX);
        for (xi, ui) in xs.rows.iter().zip(&us.rows) {
            out.extend_from_slice(integ.step(m, 0.0, xi, ui, dt)?.as_slice());
        }
        Ok(out)
    })?
    .py()?;
    rows_out(py, out, xs.len(), &[NX], xs.batched)
}

fn derivative_impl<'py, const NX: usize, M: Dynamics<f64, NX, 2> + Sync>(
    py: Python<'py>,
    m: &M,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
) -> PyResult<F64Array<'py>> {
    let xs = rows::<NX>(x, "x")?;
    let us = rows_like::<2, NX>(u, "u", &xs, "x")?;
    let out = detached(py, || {
        let mut out = Vec::with_capacity(xs.len() * NX);
        for (xi, ui) in xs.rows.iter().zip(&us.rows) {
            out.extend_from_slice(m.derivative(0.0, xi, ui).as_slice());
        }
        out
    })?;
    rows_out(py, out, xs.len(), &[NX], xs.batched)
}

fn saturate_impl<'py, const NX: usize, M: Dynamics<f64, NX, 2>>(
    py: Python<'py>,
    m: &M,
    u: &Bound<'py, PyAny>,
) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
    let us = rows::<2>(u, "u")?;
    let mut out = Vec::with_capacity(us.len() * 2);
    let mut clipped = Vec::with_capacity(us.len());
    for ui in &us.rows {
        let (s, c) = m.saturate(ui);
        out.extend_from_slice(s.as_slice());
        clipped.push(c);
    }
    let u_out = rows_out(py, out, us.len(), &[2], us.batched)?;
    let flags = if us.batched {
        let n = clipped.len();
        array(py, clipped, &[n])?.into_any()
    } else {
        pyo3::types::PyBool::new(py, clipped.first().copied().unwrap_or(false)).to_owned().into_any()
    };
    Ok((u_out, flags))
}

spec_class!(PySphericalRobot, {
    #[new]
    #[pyo3(signature = (*args, **kwargs))]
    fn new(py: Python<'_>, args: &Bound<'_, PyTuple>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let spec =
            from_value_args::<PlantSpec>(args, kwargs, &["variant", "inputs"], &[], Self::TAG, Self::CLASS)?;
        Self::from_spec(py, spec)
    }

    /// One integration step ``x(t + dt)`` with the input ``u`` held constant.
    ///
    /// ``x`` is ``(nx,)`` or ``(N, nx)`` (``nx`` = 7 for torque inputs, 5 for velocity inputs),
    /// ``u`` ``(2,)`` or ``(N, 2)`` batched like ``x``; ``integrator`` is ``"euler"`` or
    /// ``"rk4"``. The input is not saturated (call :meth:`saturate` first) and the valid domain
    /// is not checked (see :meth:`lean_margin`). The GIL is released while computing.
    #[pyo3(signature = (x, u, dt, integrator = "rk4"))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        dt: f64,
        integrator: &str,
    ) -> PyResult<F64Array<'py>> {
        with_plant!(self, |p, NX| step_impl::<NX, _>(py, p, x, u, dt, integrator))
    }

    /// The state derivative ``f(x, u)``, shaped like ``x`` (GIL released).
    fn derivative<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<F64Array<'py>> {
        with_plant!(self, |p, NX| derivative_impl::<NX, _>(py, p, x, u))
    }

    /// Clips torques to ``|tau_j| <= tau_max``: returns ``(u_clipped, clipped)``, ``clipped`` a
    /// bool for ``(2,)`` input and a bool array ``(N,)`` for a batch (velocity inputs: no bounds).
    fn saturate<'py>(
        &self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
        with_plant!(self, |p, NX| saturate_impl::<NX, _>(py, p, u))
    }

    /// ``S(q)`` ``(5, 2)`` (or ``(N, 5, 2)``) of ``dq/dt = S(q) v`` (Eq. 4–5; Model O constant).
    fn s_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<F64Array<'py>> {
        let qs = Self::configurations(q)?;
        let r = self.robot();
        matrices_out(py, qs.rows.iter().map(|q| r.s_matrix(q)), qs.len(), qs.batched)
    }

    /// The position map ``G(q)`` ``(2, 2)`` (rows 1–2 of ``S``): ``d[x, y]/dt = G(q) v``;
    /// ``det G = -R^2 cos(phi)`` (Model L), ``-R^2`` (Model O).
    fn position_map<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<F64Array<'py>> {
        let qs = Self::configurations(q)?;
        let r = self.robot();
        matrices_out(py, qs.rows.iter().map(|q| r.position_map(q)), qs.len(), qs.batched)
    }

    /// ``G(q)^-1`` ``(2, 2)``; ``SolverError`` outside the valid domain (Model L,
    /// ``|cos phi| <= 0.05``).
    fn position_map_inverse<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<F64Array<'py>> {
        let qs = Self::configurations(q)?;
        let r = self.robot();
        let mut mats = Vec::with_capacity(qs.len());
        for (i, qi) in qs.rows.iter().enumerate() {
            mats.push(r.position_map_inverse(qi).map_err(|e| row_err(e, "q", i, qs.batched))?);
        }
        matrices_out(py, mats.into_iter(), qs.len(), qs.batched)
    }

    /// The constraint matrix ``A(q)`` ``(3, 5)`` of ``A(q) dq/dt = 0`` (rolling without slip, no
    /// spin; Eq. 2–3), with ``A S = 0``.
    fn constraint_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<F64Array<'py>> {
        let qs = Self::configurations(q)?;
        let r = self.robot();
        matrices_out(py, qs.rows.iter().map(|q| r.constraint_matrix(q)), qs.len(), qs.batched)
    }

    /// The mass matrix ``M(q)`` ``(5, 5)`` of the unconstrained Lagrangian (Eq. 8).
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<F64Array<'py>> {
        let qs = Self::configurations(q)?;
        let r = self.robot();
        matrices_out(py, qs.rows.iter().map(|q| r.mass_matrix(q)), qs.len(), qs.batched)
    }

    /// ``n(q, dq/dt)`` ``(5,)``: Coriolis/centripetal + gravity (Eq. 9; zero for Model O).
    fn bias<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qdot: &Bound<'py, PyAny>,
    ) -> PyResult<F64Array<'py>> {
        let qs = Self::configurations(q)?;
        let qd = rows_like::<5, 5>(qdot, "qdot", &qs, "q")?;
        let r = self.robot();
        let mut out = Vec::with_capacity(qs.len() * 5);
        for (qi, qdi) in qs.rows.iter().zip(&qd.rows) {
            out.extend_from_slice(r.bias(qi, qdi).as_slice());
        }
        rows_out(py, out, qs.len(), &[5], qs.batched)
    }

    /// The input matrix ``B = [0; I2]`` ``(5, 2)`` (Eq. 10; ``S^T B = I2``).
    fn input_matrix<'py>(&self, py: Python<'py>) -> PyResult<F64Array<'py>> {
        matrices_out(py, std::iter::once(self.robot().input_matrix()), 1, false)
    }

    /// The reduced mass matrix ``Mbar(q) = S^T M S`` ``(2, 2)`` (Eq. 15, diagonal; Model O
    /// ``J0 I2``).
    fn reduced_mass<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<F64Array<'py>> {
        let qs = Self::configurations(q)?;
        let r = self.robot();
        matrices_out(py, qs.rows.iter().map(|q| r.reduced_mass(q)), qs.len(), qs.batched)
    }

    /// The reduced bias ``nbar(q, v) = S^T (M dS/dt v + n)`` ``(2,)`` at ``dq/dt = S v``
    /// (Eq. 15; zero for Model O); ``v = [beta_dot, phi_dot]`` batched like ``q``.
    fn reduced_bias<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<F64Array<'py>> {
        let qs = Self::configurations(q)?;
        let vs = rows_like::<2, 5>(v, "v", &qs, "q")?;
        let r = self.robot();
        let mut out = Vec::with_capacity(qs.len() * 2);
        for (qi, vi) in qs.rows.iter().zip(&vs.rows) {
            out.extend_from_slice(r.reduced_bias(qi, vi).as_slice());
        }
        rows_out(py, out, qs.len(), &[2], qs.batched)
    }

    /// Mechanical energy ``1/2 v^T Mbar(q) v + U(q)`` [J] (a float, or ``(N,)``).
    fn energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let qs = Self::configurations(q)?;
        let vs = rows_like::<2, 5>(v, "v", &qs, "q")?;
        let r = self.robot();
        let e = qs.rows.iter().zip(&vs.rows).map(|(q, v)| r.kinetic_energy(q, v) + r.potential_energy(q));
        scalars_out(py, e.collect(), qs.batched)
    }

    /// The distance to Model L's singularity ``|cos phi|`` (valid when ``> 0.05``); ``1`` for
    /// Model O. A float, or ``(N,)``.
    fn lean_margin<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let qs = Self::configurations(q)?;
        let r = self.robot();
        scalars_out(py, qs.rows.iter().map(|q| r.lean_margin(q)).collect(), qs.batched)
    }

    /// Plant name (``"spherical_dynamic"`` or ``"spherical_kinematic"``).
    #[getter]
    fn name(&self) -> &'static str {
        self.info_name()
    }

    /// State size (7 for torque inputs, 5 for velocity inputs).
    #[getter]
    fn nx(&self) -> usize {
        match self.plant {
            SphericalPlant::Kinematic(_) => 5,
            SphericalPlant::Dynamic(_) => 7,
        }
    }

    /// State component names.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        with_plant!(self, |p, _NX| names(&p.info().state_names))
    }

    /// Input component names.
    #[getter]
    fn input_names(&self) -> Vec<String> {
        with_plant!(self, |p, _NX| names(&p.info().input_names))
    }

    /// State units (SI).
    #[getter]
    fn state_units(&self) -> Vec<String> {
        with_plant!(self, |p, _NX| names(&p.info().state_units))
    }

    /// Input units (SI).
    #[getter]
    fn input_units(&self) -> Vec<String> {
        with_plant!(self, |p, _NX| names(&p.info().input_units))
    }

    /// Rolling inertia ``J0 = I_s + (m_s + m_p) R^2`` [kg m^2] (Model O: ``Mbar = J0 I2``).
    #[getter]
    fn rolling_inertia(&self) -> f64 {
        self.params().rolling_inertia()
    }
});

/// The `SphericalRobot` behind a Python object.
pub(crate) fn extract_robot<'a>(obj: &'a Bound<'_, PyAny>, name: &str) -> PyResult<&'a PySphericalRobot> {
    let b = obj.cast::<PySphericalRobot>().map_err(|_| {
        UnsupportedError::new_err(format!("`{name}` must be a SphericalRobot, got {}", type_name(obj)))
    })?;
    Ok(b.get())
}

pub(crate) fn register_spherical_model(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySphericalRobot>()
}
