//! The pendulum-driven spherical robot (spec `spherical.md`): the plant `SphericalRobot`
//! (Model O / Model L, velocity or torque inputs), the kinematic laws `TaylorPredictive` and
//! `SphericalFl`, the torque layer `TorqueCascade`, and the batch simulation of spherical plants
//! (`simulate` / `BatchSim` in `sim.rs` dispatch here on the plant family).
//!
//! Thin: every formula is the core's (`nonholo::models::SphericalRobot`,
//! `nonholo::control::spherical`), every rollout `nonholo_sim::BatchSim`'s.

use std::sync::Arc;

use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use nonholo::control::{
    Avoidance, Command, Context, Controller, ObstacleFeedback, SphericalFl, SphericalFlSettings,
    SphericalLaw, TaylorPredictive, TaylorSettings, TorqueCascade, TorqueSettings, TrackingPoint,
};
use nonholo::error::Error;
use nonholo::integrate::Integrator;
use nonholo::math::{SMatrix, SVector, Vector2};
use nonholo::models::{
    Dynamics, SphericalDynamic, SphericalKinematic, SphericalModel, SphericalParams, SphericalRobot,
};
use nonholo::obstacles::ObstacleField;
use nonholo::potential::TanhRepulsion;
use nonholo::reference::AnyReference;
use nonholo_sim::scenario::SphericalPlant;
use nonholo_sim::{BatchSim, SimSettings, Trajectory};

use crate::controllers::command_out;
use crate::convert::{array, detached, finite, positive, rows, rows_like, rows_out, type_name, Rows};
use crate::errors::{CoreResultExt, ParameterError, SolverError, UnsupportedError};
use crate::models::fr;
use crate::obstacles::PyObstacleField;
use crate::references::extract_reference;

type F64Array<'py> = Bound<'py, PyArrayDyn<f64>>;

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

// ---------------------------------------------------------------------------------------------
// The plant
// ---------------------------------------------------------------------------------------------

/// The pendulum-driven spherical robot (spec ``spherical.md`` §2).
///
/// ``model`` is ``"level"`` (Model O, §2.2, the default: the pendulum's platform stays level at
/// heading ``platform_heading``; ``G`` is invertible everywhere) or ``"lean"`` (Model L, §2.1:
/// the axle leans by ``phi`` and forward rolling while leaned turns the heading; valid for
/// ``|cos phi| > 0.05``). ``inputs`` is ``"torque"`` (state ``[x, y, psi, beta, phi, beta_dot,
/// phi_dot]``, input ``[tau_beta, tau_phi]``, ``dz/dt = [S(q) v, Mbar^-1 (tau - nbar)]``) or
/// ``"velocity"`` (state ``[x, y, psi, beta, phi]``, input ``[beta_dot, phi_dot]``,
/// ``dq/dt = S(q) v``). The parameters are those of §9 (defaults in the signature);
/// ``tau_max`` clips each torque in :meth:`saturate` and in simulations (torque plant only).
///
/// The model maps take configurations ``q = [x, y, psi, beta, phi]`` ``(5,)`` or ``(N, 5)``.
#[pyclass(module = "nonholo._native", name = "SphericalRobot", frozen, eq, skip_from_py_object)]
#[derive(Debug, Clone, PartialEq)]
pub struct PySphericalRobot {
    pub(crate) plant: SphericalPlant,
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

    fn inputs_name(&self) -> &'static str {
        match self.plant {
            SphericalPlant::Kinematic(_) => "velocity",
            SphericalPlant::Dynamic(_) => "torque",
        }
    }

    fn tau_limit(&self) -> f64 {
        match &self.plant {
            SphericalPlant::Kinematic(_) => f64::INFINITY,
            SphericalPlant::Dynamic(p) => p.tau_max(),
        }
    }

    /// The same robot model with torque inputs (what a torque cascade's layer uses).
    fn torque_robot(robot: SphericalRobot<f64>) -> Self {
        Self { plant: SphericalPlant::Dynamic(SphericalDynamic::new(robot)) }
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

#[pymethods]
impl PySphericalRobot {
    #[new]
    #[pyo3(signature = (
        model = "level", inputs = "torque", radius = 0.15, shell_mass = 1.0, shell_inertia = 0.014,
        pendulum_mass = 1.0, pendulum_offset = 0.05, frame_inertia = 0.002, gravity = 9.81,
        platform_heading = 0.0, tau_max = f64::INFINITY
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &str,
        inputs: &str,
        radius: f64,
        shell_mass: f64,
        shell_inertia: f64,
        pendulum_mass: f64,
        pendulum_offset: f64,
        frame_inertia: f64,
        gravity: f64,
        platform_heading: f64,
        tau_max: f64,
    ) -> PyResult<Self> {
        let kind = SphericalModel::from_name(model).py()?;
        let params = SphericalParams {
            radius,
            shell_mass,
            shell_inertia,
            pendulum_mass,
            pendulum_offset,
            frame_inertia,
            gravity,
            platform_heading,
        };
        let robot = SphericalRobot::new(kind, params).py()?;
        let plant = match inputs {
            "torque" => SphericalPlant::Dynamic(SphericalDynamic::new(robot).with_tau_max(tau_max).py()?),
            "velocity" => {
                if tau_max != f64::INFINITY {
                    return Err(ParameterError::new_err(
                        "invalid parameter `tau_max`: applies to inputs='torque' only (leave it inf)",
                    ));
                }
                SphericalPlant::Kinematic(SphericalKinematic::new(robot))
            }
            other => {
                return Err(ParameterError::new_err(format!(
                    "invalid parameter `inputs`: expected 'torque' or 'velocity', got {other:?}"
                )))
            }
        };
        Ok(Self { plant })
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

    /// Model (``"level"`` or ``"lean"``).
    #[getter]
    fn model(&self) -> &'static str {
        self.robot().model().name()
    }

    /// Inputs (``"torque"`` or ``"velocity"``).
    #[getter]
    fn inputs(&self) -> &'static str {
        self.inputs_name()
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

    /// Shell radius ``R`` [m].
    #[getter]
    fn radius(&self) -> f64 {
        self.params().radius
    }

    /// Shell mass ``m_s`` [kg].
    #[getter]
    fn shell_mass(&self) -> f64 {
        self.params().shell_mass
    }

    /// Shell inertia ``I_s`` [kg m^2].
    #[getter]
    fn shell_inertia(&self) -> f64 {
        self.params().shell_inertia
    }

    /// Pendulum mass ``m_p`` [kg].
    #[getter]
    fn pendulum_mass(&self) -> f64 {
        self.params().pendulum_mass
    }

    /// Pendulum offset ``l`` below the centre [m] (Model L).
    #[getter]
    fn pendulum_offset(&self) -> f64 {
        self.params().pendulum_offset
    }

    /// Frame inertia ``I_f`` [kg m^2] (Model L).
    #[getter]
    fn frame_inertia(&self) -> f64 {
        self.params().frame_inertia
    }

    /// Gravity [m/s^2].
    #[getter]
    fn gravity(&self) -> f64 {
        self.params().gravity
    }

    /// Platform heading ``psi0`` of Model O [rad].
    #[getter]
    fn platform_heading(&self) -> f64 {
        self.params().platform_heading
    }

    /// Torque limit [N m] (``inf`` = off).
    #[getter]
    fn tau_max(&self) -> f64 {
        self.tau_limit()
    }

    /// Rolling inertia ``J0 = I_s + (m_s + m_p) R^2`` [kg m^2] (Model O: ``Mbar = J0 I2``).
    #[getter]
    fn rolling_inertia(&self) -> f64 {
        self.params().rolling_inertia()
    }

    fn __repr__(&self) -> String {
        let p = self.params();
        format!(
            "SphericalRobot(model='{}', inputs='{}', radius={}, shell_mass={}, shell_inertia={}, \
             pendulum_mass={}, pendulum_offset={}, frame_inertia={}, gravity={}, platform_heading={}, \
             tau_max={})",
            self.model(),
            self.inputs_name(),
            fr(p.radius),
            fr(p.shell_mass),
            fr(p.shell_inertia),
            fr(p.pendulum_mass),
            fr(p.pendulum_offset),
            fr(p.frame_inertia),
            fr(p.gravity),
            fr(p.platform_heading),
            fr(self.tau_limit())
        )
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let p = self.params();
        let head =
            [self.model().into_pyobject(py)?.into_any(), self.inputs_name().into_pyobject(py)?.into_any()];
        let nums = [
            p.radius,
            p.shell_mass,
            p.shell_inertia,
            p.pendulum_mass,
            p.pendulum_offset,
            p.frame_inertia,
            p.gravity,
            p.platform_heading,
            self.tau_limit(),
        ];
        let mut items: Vec<Bound<'py, PyAny>> = head.into_iter().collect();
        for v in nums {
            items.push(v.into_pyobject(py)?.into_any());
        }
        PyTuple::new(py, items)
    }
}

/// The `SphericalRobot` behind a Python object.
fn extract_robot<'a>(obj: &'a Bound<'_, PyAny>, name: &str) -> PyResult<&'a PySphericalRobot> {
    let b = obj.cast::<PySphericalRobot>().map_err(|_| {
        UnsupportedError::new_err(format!("`{name}` must be a SphericalRobot, got {}", type_name(obj)))
    })?;
    Ok(b.get())
}

// ---------------------------------------------------------------------------------------------
// Kinematic laws
// ---------------------------------------------------------------------------------------------

/// The obstacle term's settings, kept for the getters.
#[derive(Debug, Clone, Copy, PartialEq)]
struct AvoidSettings {
    robot_radius: f64,
    eta: f64,
    sigma: f64,
}

/// The obstacle term of a law: the field object (for the getter) and the core's [`Avoidance`]
/// (none without obstacles or for an empty field, as in scenario files).
fn avoidance(
    obstacles: Option<&Bound<'_, PyAny>>,
    s: AvoidSettings,
) -> PyResult<(Option<Py<PyAny>>, Option<Avoidance>)> {
    let rep = TanhRepulsion { eta: s.eta, sigma: s.sigma };
    rep.validate().py()?;
    let radius = finite("robot_radius", s.robot_radius)?;
    if radius < 0.0 {
        return Err(ParameterError::new_err(format!("`robot_radius` must be >= 0, got {radius}")));
    }
    let Some(obj) = obstacles.filter(|o| !o.is_none()) else { return Ok((None, None)) };
    let py = obj.py();
    // An ObstacleField, or a sequence of Obstacle (built into one by the class itself).
    let field_obj = if obj.cast::<PyObstacleField>().is_ok() {
        obj.clone()
    } else {
        py.get_type::<PyObstacleField>().call1((obj,))?
    };
    let field: &ObstacleField = &field_obj.cast::<PyObstacleField>()?.get().field;
    let av = if field.is_empty() {
        None
    } else {
        Some(Avoidance::new(Arc::new(field.clone()), radius).py()?.with_repulsion(rep).py()?)
    };
    Ok((Some(field_obj.unbind()), av))
}

/// `tracking_point`: ``"centre"`` (default), ``"lean_aware"`` (the measured defaults) or a
/// dict overriding some of ``lookahead``, ``window``, ``max_angle``, ``speed_floor``.
fn tracking_point(obj: &Bound<'_, PyAny>) -> PyResult<TrackingPoint<f64>> {
    if let Ok(s) = obj.extract::<String>() {
        return match s.as_str() {
            "centre" | "center" => Ok(TrackingPoint::Centre),
            "lean_aware" => Ok(TrackingPoint::lean_aware()),
            other => Err(ParameterError::new_err(format!(
                "invalid parameter `tracking_point`: expected 'centre', 'lean_aware' or a dict, got {other:?}"
            ))),
        };
    }
    let Ok(d) = obj.cast::<PyDict>() else {
        return Err(ParameterError::new_err(format!(
            "invalid parameter `tracking_point`: expected 'centre', 'lean_aware' or a dict, got {}",
            type_name(obj)
        )));
    };
    let TrackingPoint::LeanAware { mut lookahead, mut window, mut max_angle, mut speed_floor } =
        TrackingPoint::<f64>::lean_aware()
    else {
        return Err(SolverError::new_err("internal error: lean-aware defaults"));
    };
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            ParameterError::new_err("invalid parameter `tracking_point`: keys must be strings")
        })?;
        let slot = match key.as_str() {
            "lookahead" => &mut lookahead,
            "window" => &mut window,
            "max_angle" => &mut max_angle,
            "speed_floor" => &mut speed_floor,
            "kind" => {
                let kind: String = v.extract().unwrap_or_default();
                if kind != "lean_aware" {
                    return Err(ParameterError::new_err(format!(
                        "invalid parameter `tracking_point`: a dict describes kind 'lean_aware', got {kind:?}"
                    )));
                }
                continue;
            }
            other => {
                return Err(ParameterError::new_err(format!(
                    "invalid parameter `tracking_point`: unknown key {other:?} (expected lookahead, \
                     window, max_angle, speed_floor)"
                )))
            }
        };
        *slot = v.extract::<f64>().map_err(|_| {
            ParameterError::new_err(format!("invalid parameter `tracking_point[{key:?}]`: expected a float"))
        })?;
    }
    Ok(TrackingPoint::LeanAware { lookahead, window, max_angle, speed_floor })
}

/// The getter view of a tracking point: ``"centre"`` or the lean-aware dict.
fn tracking_point_obj<'py>(py: Python<'py>, p: TrackingPoint<f64>) -> PyResult<Bound<'py, PyAny>> {
    match p {
        TrackingPoint::Centre => Ok("centre".into_pyobject(py)?.into_any()),
        TrackingPoint::LeanAware { lookahead, window, max_angle, speed_floor } => {
            let d = PyDict::new(py);
            d.set_item("kind", "lean_aware")?;
            d.set_item("lookahead", lookahead)?;
            d.set_item("window", window)?;
            d.set_item("max_angle", max_angle)?;
            d.set_item("speed_floor", speed_floor)?;
            Ok(d.into_any())
        }
    }
}

/// Evaluates a controller on each row of `x` (one clone for all rows: the spherical laws keep
/// no memory between calls): `(u, status)` per row.
fn control_rows<const NX: usize, C: Controller<f64, NX, 2> + Clone + Send + Sync>(
    py: Python<'_>,
    ctrl: &C,
    xs: &Rows<NX>,
    t: f64,
    reference: &AnyReference<f64>,
    dt: f64,
) -> PyResult<(Vec<f64>, Vec<u8>)> {
    let res = detached(py, || {
        let mut c = ctrl.clone();
        let mut u = Vec::with_capacity(xs.len() * 2);
        let mut status = Vec::with_capacity(xs.len());
        for (i, x) in xs.rows.iter().enumerate() {
            match c.control(&Context { t, x, reference, dt }) {
                Ok(Command { u: ui, status: si }) => {
                    u.extend_from_slice(ui.as_slice());
                    status.push(si.code());
                }
                Err(e) => return Err((i, e)),
            }
        }
        Ok((u, status))
    })?;
    res.map_err(|(i, e)| row_err(e, "x", i, xs.batched))
}

/// The shared `control` of both kinematic laws.
fn law_control<'py, C: Controller<f64, 5, 2> + Clone + Send + Sync>(
    py: Python<'py>,
    law: &C,
    x: &Bound<'py, PyAny>,
    t: f64,
    reference: &Bound<'py, PyAny>,
    dt: f64,
) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
    let xs = rows::<5>(x, "x")?;
    let t = finite("t", t)?;
    let dt = positive("dt", dt)?;
    let r = extract_reference(reference, "reference")?;
    let (u, s) = control_rows(py, law, &xs, t, &r, dt)?;
    command_out(py, &xs, u, s)
}

/// The repulsive force `F(p, t)` of a law's obstacle term on each configuration's centre.
fn force_rows<'py>(
    py: Python<'py>,
    av: Option<&Avoidance>,
    q: &Bound<'py, PyAny>,
    t: f64,
) -> PyResult<F64Array<'py>> {
    let qs = rows::<5>(q, "q")?;
    let t = finite("t", t)?;
    let mut out = Vec::with_capacity(qs.len() * 2);
    for qi in &qs.rows {
        let f = av.map_or_else(Vector2::zeros, |a| a.force(&Vector2::new(qi[0], qi[1]), t));
        out.extend_from_slice(f.as_slice());
    }
    rows_out(py, out, qs.len(), &[2], qs.batched)
}

/// The Taylor-series predictive law (the paper's "MPC", spec ``spherical.md`` §3.1, Eq. 19–25)::
///
///     e(t+h) ~ e + h de/dt = Ebar - h G(q) u,   Ebar = e + h dr/dt,   e = r - p
///     u = argmin 1/2 |e(t+h)|^2 + 1/2 w_u |u|^2 = (h^2 G^T G + w_u I)^-1 h G^T Ebar
///
/// (``horizon`` = ``h`` [s], ``control_weight`` = ``w_u``). With ``w_u = 0`` the closed loop is
/// ``de/dt = -e/h`` and the law equals :class:`SphericalFl` with gains ``1/h``. With
/// ``obstacles`` (an :class:`ObstacleField` or a sequence of :class:`Obstacle`) the error is
/// shifted by the bounded repulsive field ``F`` (Eq. 35–38: gain ``eta`` [m], steepness
/// ``sigma`` [1/m], robot disc ``robot_radius`` [m]). ``tracking_point`` is ``"centre"`` (the
/// paper's law) or ``"lean_aware"`` / a dict of its parameters (Model L only).
///
/// :meth:`control` evaluates ``v_d = [beta_dot_d, phi_dot_d]`` for the velocity plant (status
/// always 0); wrap the law in :class:`TorqueCascade` for the torque plant. Stateless.
#[pyclass(module = "nonholo._native", name = "TaylorPredictive", frozen, skip_from_py_object)]
pub struct PyTaylorPredictive {
    robot: PySphericalRobot,
    inner: TaylorPredictive<f64>,
    obstacles: Option<Py<PyAny>>,
    avoid: AvoidSettings,
}

#[pymethods]
impl PyTaylorPredictive {
    #[new]
    #[pyo3(signature = (
        robot, horizon = 0.5, control_weight = 0.0, tracking_point = None, obstacles = None,
        robot_radius = 0.0, eta = 4.0, sigma = 2.0
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        robot: &Bound<'_, PyAny>,
        horizon: f64,
        control_weight: f64,
        tracking_point: Option<&Bound<'_, PyAny>>,
        obstacles: Option<&Bound<'_, PyAny>>,
        robot_radius: f64,
        eta: f64,
        sigma: f64,
    ) -> PyResult<Self> {
        let robot = extract_robot(robot, "robot")?.clone();
        let law = TaylorPredictive::new(*robot.robot(), TaylorSettings { horizon, control_weight }).py()?;
        let point = tracking_point.map_or(Ok(TrackingPoint::Centre), self::tracking_point)?;
        let law = law.with_tracking_point(point).py()?;
        let avoid = AvoidSettings { robot_radius, eta, sigma };
        let (obstacles, av) = avoidance(obstacles, avoid)?;
        let inner = match av {
            Some(a) => law.with_avoidance(a),
            None => law,
        };
        Ok(Self { robot, inner, obstacles, avoid })
    }

    /// Evaluates ``v_d`` at time ``t`` for configurations ``x`` ``(5,)`` or ``(N, 5)``: returns
    /// ``(u, status)`` with ``u`` ``(2,)``/``(N, 2)`` and ``status`` an int / uint8 array
    /// ``(N,)``. ``SolverError`` for a configuration outside Model L's valid domain. ``dt`` is
    /// unused (uniform signature).
    #[pyo3(signature = (x, t, reference, dt = 0.01))]
    fn control<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
        law_control(py, &self.inner, x, t, reference, dt)
    }

    /// The repulsive force ``F`` [m] on the centre of each configuration ``q`` at time ``t``
    /// (``(2,)`` or ``(N, 2)``; zeros without obstacles).
    #[pyo3(signature = (q, t = 0.0))]
    fn repulsive_force<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        t: f64,
    ) -> PyResult<F64Array<'py>> {
        force_rows(py, self.inner.avoidance(), q, t)
    }

    /// Clears the controller's memory (this law has none).
    fn reset(&self) {}

    /// Prediction horizon ``h`` [s].
    #[getter]
    fn horizon(&self) -> f64 {
        self.inner.settings().horizon
    }

    /// Input weight ``w_u``.
    #[getter]
    fn control_weight(&self) -> f64 {
        self.inner.settings().control_weight
    }

    /// ``"centre"`` or the lean-aware point's parameters (a dict).
    #[getter]
    fn tracking_point<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        tracking_point_obj(py, self.inner.tracking_point())
    }

    /// The obstacle field the law avoids (``None`` without).
    #[getter]
    fn obstacles(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.obstacles.as_ref().map(|o| o.clone_ref(py))
    }

    /// Robot disc radius of the obstacle term [m].
    #[getter]
    fn robot_radius(&self) -> f64 {
        self.avoid.robot_radius
    }

    /// Repulsion gain ``eta`` [m].
    #[getter]
    fn eta(&self) -> f64 {
        self.avoid.eta
    }

    /// Repulsion steepness ``sigma`` [1/m].
    #[getter]
    fn sigma(&self) -> f64 {
        self.avoid.sigma
    }

    /// The robot model the law inverts (a copy).
    #[getter]
    fn robot(&self) -> PySphericalRobot {
        self.robot.clone()
    }

    fn __repr__(&self) -> String {
        let s = self.inner.settings();
        format!(
            "TaylorPredictive({}, horizon={}, control_weight={}, obstacles={})",
            self.robot.__repr__(),
            fr(s.horizon),
            fr(s.control_weight),
            if self.obstacles.is_some() { "ObstacleField(...)" } else { "None" }
        )
    }
}

/// Feedback linearisation of the position (the paper's "FLC", spec ``spherical.md`` §3.2,
/// Eq. 39–46)::
///
///     u = G(q)^-1 [dx_r/dt + k1 e_x, dy_r/dt + k2 e_y],   e = r - p
///
/// so ``e(t) = e(0) exp(-k t)`` per axis, ``dV/dt = -k1 e_x^2 - k2 e_y^2`` for ``V = |e|^2/2``.
/// With ``obstacles`` the modified error ``ebar = e + F`` enters as ``k tanh(ebar)``
/// (``obstacle_feedback="tanh"``, Eq. 47, default) or ``k ebar`` (``"linear"``). Other arguments
/// as :class:`TaylorPredictive`. Stateless.
#[pyclass(module = "nonholo._native", name = "SphericalFl", frozen, skip_from_py_object)]
pub struct PySphericalFl {
    robot: PySphericalRobot,
    inner: SphericalFl<f64>,
    obstacles: Option<Py<PyAny>>,
    avoid: AvoidSettings,
}

#[pymethods]
impl PySphericalFl {
    #[new]
    #[pyo3(signature = (
        robot, gains = (2.0, 2.0), obstacle_feedback = "tanh", tracking_point = None, obstacles = None,
        robot_radius = 0.0, eta = 4.0, sigma = 2.0
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        robot: &Bound<'_, PyAny>,
        gains: (f64, f64),
        obstacle_feedback: &str,
        tracking_point: Option<&Bound<'_, PyAny>>,
        obstacles: Option<&Bound<'_, PyAny>>,
        robot_radius: f64,
        eta: f64,
        sigma: f64,
    ) -> PyResult<Self> {
        let robot = extract_robot(robot, "robot")?.clone();
        let obstacle_feedback = match obstacle_feedback {
            "tanh" => ObstacleFeedback::Tanh,
            "linear" => ObstacleFeedback::Linear,
            other => {
                return Err(ParameterError::new_err(format!(
                    "invalid parameter `obstacle_feedback`: expected 'tanh' or 'linear', got {other:?}"
                )))
            }
        };
        let settings = SphericalFlSettings { gains: [gains.0, gains.1], obstacle_feedback };
        let law = SphericalFl::new(*robot.robot(), settings).py()?;
        let point = tracking_point.map_or(Ok(TrackingPoint::Centre), self::tracking_point)?;
        let law = law.with_tracking_point(point).py()?;
        let avoid = AvoidSettings { robot_radius, eta, sigma };
        let (obstacles, av) = avoidance(obstacles, avoid)?;
        let inner = match av {
            Some(a) => law.with_avoidance(a),
            None => law,
        };
        Ok(Self { robot, inner, obstacles, avoid })
    }

    /// Evaluates ``v_d`` (see :meth:`TaylorPredictive.control`).
    #[pyo3(signature = (x, t, reference, dt = 0.01))]
    fn control<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
        law_control(py, &self.inner, x, t, reference, dt)
    }

    /// The repulsive force ``F`` [m] (see :meth:`TaylorPredictive.repulsive_force`).
    #[pyo3(signature = (q, t = 0.0))]
    fn repulsive_force<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        t: f64,
    ) -> PyResult<F64Array<'py>> {
        force_rows(py, self.inner.avoidance(), q, t)
    }

    /// Clears the controller's memory (this law has none).
    fn reset(&self) {}

    /// Gains ``(k1, k2)`` [1/s].
    #[getter]
    fn gains(&self) -> (f64, f64) {
        let g = self.inner.settings().gains;
        (g[0], g[1])
    }

    /// ``"tanh"`` or ``"linear"``.
    #[getter]
    fn obstacle_feedback(&self) -> &'static str {
        match self.inner.settings().obstacle_feedback {
            ObstacleFeedback::Tanh => "tanh",
            ObstacleFeedback::Linear => "linear",
        }
    }

    /// ``"centre"`` or the lean-aware point's parameters (a dict).
    #[getter]
    fn tracking_point<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        tracking_point_obj(py, self.inner.tracking_point())
    }

    /// The obstacle field the law avoids (``None`` without).
    #[getter]
    fn obstacles(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.obstacles.as_ref().map(|o| o.clone_ref(py))
    }

    /// Robot disc radius of the obstacle term [m].
    #[getter]
    fn robot_radius(&self) -> f64 {
        self.avoid.robot_radius
    }

    /// Repulsion gain ``eta`` [m].
    #[getter]
    fn eta(&self) -> f64 {
        self.avoid.eta
    }

    /// Repulsion steepness ``sigma`` [1/m].
    #[getter]
    fn sigma(&self) -> f64 {
        self.avoid.sigma
    }

    /// The robot model the law inverts (a copy).
    #[getter]
    fn robot(&self) -> PySphericalRobot {
        self.robot.clone()
    }

    fn __repr__(&self) -> String {
        let g = self.inner.settings().gains;
        format!(
            "SphericalFl({}, gains=({}, {}), obstacle_feedback='{}', obstacles={})",
            self.robot.__repr__(),
            fr(g[0]),
            fr(g[1]),
            self.obstacle_feedback(),
            if self.obstacles.is_some() { "ObstacleField(...)" } else { "None" }
        )
    }
}

/// The kinematic law behind a Python law object.
fn extract_law(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<SphericalLaw<f64>> {
    if let Ok(l) = obj.cast::<PyTaylorPredictive>() {
        Ok(SphericalLaw::Taylor(l.get().inner.clone()))
    } else if let Ok(l) = obj.cast::<PySphericalFl>() {
        Ok(SphericalLaw::Fl(l.get().inner.clone()))
    } else {
        Err(UnsupportedError::new_err(format!(
            "`{name}` must be a TaylorPredictive or a SphericalFl, got {}",
            type_name(obj)
        )))
    }
}

// ---------------------------------------------------------------------------------------------
// Torque layer
// ---------------------------------------------------------------------------------------------

/// The Lyapunov-based torque layer (spec ``spherical.md`` §4, Eq. 26–33) around a kinematic law
/// ``v_d = kappa(t, q)`` (:class:`TaylorPredictive` or :class:`SphericalFl`)::
///
///     e_v = v_d - v,   tau = Mbar(q) (dv_d/dt + K e_v) + nbar(q, v),   K = diag(gains)
///
/// so with the exact model ``de_v/dt = -K e_v``. ``dv_d/dt`` is the total derivative along the
/// motion, by central differences with step ``fd_step``::
///
///     dv_d/dt ~ [kappa(t+eps, q) - kappa(t-eps, q)]/(2 eps)
///             + [kappa(t, q + eps S(q) v) - kappa(t, q - eps S(q) v)]/(2 eps)
///
/// ``tau_max`` clamps each torque (status 1, "saturated"); ``robot`` (default: the law's) is
/// the torque layer's own model, for model-mismatch runs. :meth:`control` takes states
/// ``[x, y, psi, beta, phi, beta_dot, phi_dot]``. Stateless.
#[pyclass(module = "nonholo._native", name = "TorqueCascade", frozen, skip_from_py_object)]
pub struct PyTorqueCascade {
    law: Py<PyAny>,
    inner: TorqueCascade<SphericalLaw<f64>>,
}

#[pymethods]
impl PyTorqueCascade {
    #[new]
    #[pyo3(signature = (law, gains = (10.0, 10.0), fd_step = 1e-6, tau_max = f64::INFINITY, robot = None))]
    fn new(
        law: &Bound<'_, PyAny>,
        gains: (f64, f64),
        fd_step: f64,
        tau_max: f64,
        robot: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let kinematic = extract_law(law, "law")?;
        let settings = TorqueSettings { gains: [gains.0, gains.1], fd_step, tau_max };
        let mut inner = TorqueCascade::new(kinematic, settings).py()?;
        if let Some(r) = robot.filter(|r| !r.is_none()) {
            inner = inner.with_robot(*extract_robot(r, "robot")?.robot());
        }
        Ok(Self { law: law.clone().unbind(), inner })
    }

    /// Evaluates the torque at time ``t`` for states ``x`` ``(7,)`` or ``(N, 7)``: returns
    /// ``(tau, status)`` with ``tau`` ``(2,)``/``(N, 2)`` and ``status`` an int / uint8 array
    /// ``(N,)`` (1 where ``tau_max`` clipped). ``dt`` is unused (uniform signature).
    #[pyo3(signature = (x, t, reference, dt = 0.01))]
    fn control<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<(F64Array<'py>, Bound<'py, PyAny>)> {
        let xs = rows::<7>(x, "x")?;
        let t = finite("t", t)?;
        let dt = positive("dt", dt)?;
        let r = extract_reference(reference, "reference")?;
        let (u, s) = control_rows(py, &self.inner, &xs, t, &r, dt)?;
        command_out(py, &xs, u, s)
    }

    /// ``(v_d, dv_d/dt)`` at time ``t`` for states ``x`` ``(7,)`` or ``(N, 7)``, each ``(2,)`` /
    /// ``(N, 2)``: the kinematic law's output and its finite-difference total derivative.
    fn desired_motion<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
    ) -> PyResult<(F64Array<'py>, F64Array<'py>)> {
        let xs = rows::<7>(x, "x")?;
        let t = finite("t", t)?;
        let r = extract_reference(reference, "reference")?;
        let (mut vd, mut vdd) = (Vec::with_capacity(xs.len() * 2), Vec::with_capacity(xs.len() * 2));
        for (i, z) in xs.rows.iter().enumerate() {
            let (q, v) = SphericalDynamic::split(z);
            let (out, acc) =
                self.inner.desired_motion(t, &q, &v, &r).map_err(|e| row_err(e, "x", i, xs.batched))?;
            vd.extend_from_slice(out.velocity.as_slice());
            vdd.extend_from_slice(acc.as_slice());
        }
        Ok((rows_out(py, vd, xs.len(), &[2], xs.batched)?, rows_out(py, vdd, xs.len(), &[2], xs.batched)?))
    }

    /// Clears the controller's memory (this layer keeps only its last record).
    fn reset(&self) {}

    /// The kinematic law (the object given).
    #[getter]
    fn law(&self, py: Python<'_>) -> Py<PyAny> {
        self.law.clone_ref(py)
    }

    /// Kinetic gains ``(k_beta, k_phi)`` [1/s].
    #[getter]
    fn gains(&self) -> (f64, f64) {
        let g = self.inner.settings().gains;
        (g[0], g[1])
    }

    /// Central-difference step of ``dv_d/dt``.
    #[getter]
    fn fd_step(&self) -> f64 {
        self.inner.settings().fd_step
    }

    /// Torque clamp [N m] (``inf`` = off).
    #[getter]
    fn tau_max(&self) -> f64 {
        self.inner.settings().tau_max
    }

    /// The torque layer's robot model (a copy, torque inputs).
    #[getter]
    fn robot(&self) -> PySphericalRobot {
        PySphericalRobot::torque_robot(*self.inner.robot())
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let s = self.inner.settings();
        Ok(format!(
            "TorqueCascade({}, gains=({}, {}), fd_step={}, tau_max={})",
            self.law.bind(py).repr()?,
            fr(s.gains[0]),
            fr(s.gains[1]),
            fr(s.fd_step),
            fr(s.tau_max)
        ))
    }
}

// ---------------------------------------------------------------------------------------------
// Simulation (called by `sim.rs`)
// ---------------------------------------------------------------------------------------------

type KinematicSim = BatchSim<SphericalKinematic<f64>, SphericalLaw<f64>, AnyReference<f64>, 5, 2>;
type DynamicSim = BatchSim<SphericalDynamic<f64>, TorqueCascade<SphericalLaw<f64>>, AnyReference<f64>, 7, 2>;

/// A batch simulation of a spherical plant: the velocity plant under a kinematic law, or the
/// torque plant under a torque cascade (both `nonholo_sim::BatchSim`).
pub(crate) enum SphericalSim {
    /// Velocity inputs, state `[x, y, ψ, β, φ]`.
    Kinematic(Box<KinematicSim>),
    /// Torque inputs, state `[x, y, ψ, β, φ, β̇, φ̇]`.
    Dynamic(Box<DynamicSim>),
}

/// The obstacles a law avoids, for the batch's collision monitor.
fn monitor(law: &SphericalLaw<f64>) -> Option<(Arc<ObstacleField>, f64)> {
    let av = match law {
        SphericalLaw::Taylor(l) => l.avoidance(),
        SphericalLaw::Fl(l) => l.avoidance(),
    }?;
    Some((av.field_arc().clone(), av.robot_radius()))
}

impl SphericalSim {
    /// A batch of `model` under `controller` from the rows of `x0`. When the law avoids
    /// obstacles, the batch monitors the same obstacles (clearance and contacts in the
    /// trajectory; the dynamics are unchanged).
    ///
    /// # Errors
    /// `UnsupportedError` for a controller that does not fit the plant's inputs, `ShapeError`
    /// / `ParameterError` for `x0`, core errors for the settings.
    pub(crate) fn build(
        model: &PySphericalRobot,
        controller: &Bound<'_, PyAny>,
        reference: AnyReference<f64>,
        x0: &Bound<'_, PyAny>,
        settings: SimSettings,
    ) -> PyResult<Self> {
        match &model.plant {
            SphericalPlant::Kinematic(plant) => {
                if controller.cast::<PyTorqueCascade>().is_ok() {
                    return Err(UnsupportedError::new_err(
                        "`controller`: a TorqueCascade drives inputs='torque'; this SphericalRobot has \
                         inputs='velocity' (pass the kinematic law itself)",
                    ));
                }
                let law = extract_law(controller, "controller")?;
                let mon = monitor(&law);
                let xs = rows::<5>(x0, "x0")?;
                let mut sim = BatchSim::new(*plant, law, reference, &xs.rows, settings).py()?;
                if let Some((field, radius)) = mon {
                    sim = sim.with_obstacles(field, radius).py()?;
                }
                Ok(Self::Kinematic(Box::new(sim)))
            }
            SphericalPlant::Dynamic(plant) => {
                let Ok(c) = controller.cast::<PyTorqueCascade>() else {
                    return Err(UnsupportedError::new_err(format!(
                        "`controller`: a SphericalRobot with inputs='torque' needs a TorqueCascade, got {} \
                         (wrap the law: TorqueCascade(law))",
                        type_name(controller)
                    )));
                };
                let cascade = c.get().inner.clone();
                let mon = monitor(cascade.law());
                let xs = rows::<7>(x0, "x0")?;
                let mut sim = BatchSim::new(*plant, cascade, reference, &xs.rows, settings).py()?;
                if let Some((field, radius)) = mon {
                    sim = sim.with_obstacles(field, radius).py()?;
                }
                Ok(Self::Dynamic(Box::new(sim)))
            }
        }
    }

    /// See `BatchSim::rollout`.
    pub(crate) fn rollout(&mut self, steps: usize, stride: usize) -> nonholo::error::Result<Trajectory> {
        match self {
            Self::Kinematic(s) => s.rollout(steps, stride),
            Self::Dynamic(s) => s.rollout(steps, stride),
        }
    }

    /// Number of environments.
    pub(crate) fn n_envs(&self) -> usize {
        match self {
            Self::Kinematic(s) => s.n_envs(),
            Self::Dynamic(s) => s.n_envs(),
        }
    }

    /// Current time.
    pub(crate) fn time(&self) -> f64 {
        match self {
            Self::Kinematic(s) => s.time(),
            Self::Dynamic(s) => s.time(),
        }
    }

    /// The settings.
    pub(crate) fn settings(&self) -> &SimSettings {
        match self {
            Self::Kinematic(s) => s.settings(),
            Self::Dynamic(s) => s.settings(),
        }
    }

    /// The current states, row-major, and the state size.
    pub(crate) fn states(&self) -> (Vec<f64>, usize) {
        fn flat<const NX: usize>(n: usize, state: impl Fn(usize) -> SVector<f64, NX>) -> Vec<f64> {
            let mut out = Vec::with_capacity(n * NX);
            for i in 0..n {
                out.extend_from_slice(state(i).as_slice());
            }
            out
        }
        match self {
            Self::Kinematic(s) => (flat(s.n_envs(), |i| *s.state(i)), 5),
            Self::Dynamic(s) => (flat(s.n_envs(), |i| *s.state(i)), 7),
        }
    }
}

pub(crate) fn register_spherical(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySphericalRobot>()?;
    m.add_class::<PyTaylorPredictive>()?;
    m.add_class::<PySphericalFl>()?;
    m.add_class::<PyTorqueCascade>()?;
    Ok(())
}
