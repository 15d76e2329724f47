//! Controllers: `FeedbackLinearization` and `PidHeading`.

use numpy::PyArrayDyn;
use pyo3::prelude::*;

use nonholo::control::{
    Command, Context, ControlStatus, Controller, FeedbackLinearization, FlSettings, PidHeading, PidSettings,
};
use nonholo::math::Vector3;
use nonholo::reference::AnyReference;
use nonholo_sim::systems::{PlanarController, PlanarPlant};

use crate::convert::{array, detached, finite, positive, rows, rows_out, type_name, Rows};
use crate::errors::{CoreResultExt, ShapeError, UnsupportedError};
use crate::models::{extract_plant, fr, plant_object, plant_repr};
use crate::references::extract_reference;

/// The names of the status codes, indexed by code (`status[k, i]` of a trajectory).
pub(crate) const STATUS_NAMES: [ControlStatus; 6] = [
    ControlStatus::Ok,
    ControlStatus::Saturated,
    ControlStatus::SolverMaxIter,
    ControlStatus::Infeasible,
    ControlStatus::Fallback,
    ControlStatus::Halted,
];

/// A fresh simulator controller for a Python controller object (memory reset).
///
/// # Errors
/// `UnsupportedError` for an object that is not one of the controller classes.
pub(crate) fn extract_controller(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<PlanarController> {
    if let Ok(c) = obj.cast::<PyFeedbackLinearization>() {
        Ok(PlanarController::FeedbackLinearization(c.get().inner.clone()))
    } else if let Ok(c) = obj.cast::<PyPidHeading>() {
        let c = c.try_borrow()?;
        PlanarController::pid_heading(c.model, c.settings).py()
    } else if let Ok(c) = obj.cast::<crate::mpc::PyLinearMpc>() {
        c.try_borrow()?.planar_controller()
    } else {
        Err(UnsupportedError::new_err(format!(
            "`{name}` must be a FeedbackLinearization, a PidHeading or a LinearMpc, got {}",
            type_name(obj)
        )))
    }
}

/// Evaluates one controller per row (or one controller for every row when `shared`).
pub(crate) fn control_rows<C: Controller<f64, 3, 2> + Send>(
    ctrls: &mut [C],
    xs: &[Vector3<f64>],
    t: f64,
    reference: &AnyReference<f64>,
    dt: f64,
) -> nonholo::error::Result<(Vec<f64>, Vec<u8>)> {
    let mut u = Vec::with_capacity(xs.len() * 2);
    let mut status = Vec::with_capacity(xs.len());
    let shared = ctrls.len() == 1 && xs.len() != 1;
    for (i, x) in xs.iter().enumerate() {
        let c = if shared { &mut ctrls[0] } else { &mut ctrls[i] };
        let Command { u: ui, status: si } = c.control(&Context { t, x, reference, dt })?;
        u.extend_from_slice(ui.as_slice());
        status.push(si.code());
    }
    Ok((u, status))
}

/// `(u, status)` in the caller's layout: `(2,)` + int, or `(N, 2)` + uint8 `(N,)` (rows of any
/// state size `NX`; every controller's binding returns its commands through this).
pub(crate) fn command_out<'py, const NX: usize>(
    py: Python<'py>,
    xs: &Rows<NX>,
    u: Vec<f64>,
    status: Vec<u8>,
) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyAny>)> {
    let u = rows_out(py, u, xs.len(), &[2], xs.batched)?;
    let s = if xs.batched {
        let n = status.len();
        array(py, status, &[n])?.into_any()
    } else {
        status.first().copied().unwrap_or(0).into_pyobject(py)?.into_any()
    };
    Ok((u, s))
}

/// Feedback linearisation of the point ``p = [x + l cos θ, y + l sin θ]`` a distance
/// ``l = lookahead`` ahead of the axle (spec ``spherical.md`` §3.2)::
///
///     [v, ω] = D(θ)^-1 (dr/dt + K (r - p)),   D(θ) = [[cos θ, -l sin θ], [sin θ, l cos θ]]
///
/// The point's error decays as ``e(t) = e(0) exp(-K t)`` while the input stays within the
/// model's bounds; the command is then clipped (status 1, "saturated"). Stateless.
#[pyclass(module = "nonholo._native", name = "FeedbackLinearization", frozen, skip_from_py_object)]
#[derive(Debug, Clone)]
pub struct PyFeedbackLinearization {
    model: PlanarPlant,
    inner: FeedbackLinearization<f64, PlanarPlant>,
}

#[pymethods]
impl PyFeedbackLinearization {
    #[new]
    #[pyo3(signature = (model, lookahead = 0.1, gains = (2.0, 2.0)))]
    fn new(model: &Bound<'_, PyAny>, lookahead: f64, gains: (f64, f64)) -> PyResult<Self> {
        let plant = extract_plant(model, "model")?;
        let settings = FlSettings { lookahead, gains: [gains.0, gains.1] };
        Ok(Self { model: plant, inner: FeedbackLinearization::new(plant, settings).py()? })
    }

    /// Evaluates the law at time ``t`` for ``x`` ``(3,)`` or ``(N, 3)``: returns ``(u, status)``
    /// with ``u`` ``(2,)``/``(N, 2)`` and ``status`` an int / uint8 array ``(N,)``
    /// (see ``STATUS_NAMES``). ``dt`` is unused by this law (kept for a uniform signature).
    #[pyo3(signature = (x, t, reference, dt = 0.01))]
    fn control<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyAny>)> {
        let xs = rows::<3>(x, "x")?;
        let t = finite("t", t)?;
        let dt = positive("dt", dt)?;
        let r = extract_reference(reference, "reference")?;
        let mut ctrl = [self.inner.clone()];
        let (u, s) = detached(py, || control_rows(&mut ctrl, &xs.rows, t, &r, dt))?.py()?;
        command_out(py, &xs, u, s)
    }

    /// The controlled point ``[x + l cos θ, y + l sin θ]``: ``(2,)`` or ``(N, 2)``.
    fn lookahead_point<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let xs = rows::<3>(x, "x")?;
        let mut out = Vec::with_capacity(xs.len() * 2);
        for xi in &xs.rows {
            out.extend_from_slice(self.inner.lookahead_point(xi).as_slice());
        }
        rows_out(py, out, xs.len(), &[2], xs.batched)
    }

    /// Clears the controller's memory (this law has none).
    fn reset(&self) {}

    /// Look-ahead distance ``l`` [m].
    #[getter]
    fn lookahead(&self) -> f64 {
        self.inner.settings().lookahead
    }

    /// Gains ``(k1, k2)`` [1/s].
    #[getter]
    fn gains(&self) -> (f64, f64) {
        let g = self.inner.settings().gains;
        (g[0], g[1])
    }

    /// The model whose input bounds the law respects (a copy).
    #[getter]
    fn model<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        plant_object(py, &self.model)
    }

    fn __repr__(&self) -> String {
        let s = self.inner.settings();
        format!(
            "FeedbackLinearization({}, lookahead={}, gains=({}, {}))",
            plant_repr(&self.model),
            fr(s.lookahead),
            fr(s.gains[0]),
            fr(s.gains[1])
        )
    }
}

/// PID control of the heading at constant speed ``speed`` (spec ``mpc-apf.md`` §7), pursuing
/// the reference position: ``θ_d = atan2(y_r - y, x_r - x)``, ``e = wrap(θ_d - θ)``,
/// ``I = clip(I + e dt, ±i_max)``, ``ω = kp e + ki I + kd wrap(e - e_prev)/dt``.
///
/// The loop has memory (integral, previous error) for each row of ``x``: it is sized by the
/// first call (``(3,)`` counts as one row); a later call with another number of rows raises
/// ``ShapeError`` until :meth:`reset`. A failed call leaves the memory unchanged.
#[pyclass(module = "nonholo._native", name = "PidHeading", skip_from_py_object)]
#[derive(Debug, Clone)]
pub struct PyPidHeading {
    model: PlanarPlant,
    settings: PidSettings<f64>,
    template: PidHeading<f64, PlanarPlant>,
    /// One controller per row, empty until the first call.
    memory: Vec<PidHeading<f64, PlanarPlant>>,
}

#[pymethods]
impl PyPidHeading {
    #[new]
    #[pyo3(signature = (model, kp = 4.0, ki = 0.2, kd = 0.05, i_max = 0.5, speed = 0.45))]
    fn new(model: &Bound<'_, PyAny>, kp: f64, ki: f64, kd: f64, i_max: f64, speed: f64) -> PyResult<Self> {
        let plant = extract_plant(model, "model")?;
        let settings = PidSettings { kp, ki, kd, i_max, speed };
        let template = PidHeading::new(plant, settings).py()?;
        Ok(Self { model: plant, settings, template, memory: Vec::new() })
    }

    /// Evaluates the law at time ``t`` for ``x`` ``(3,)`` or ``(N, 3)`` with control period
    /// ``dt``, advancing each row's memory: returns ``(u, status)`` with ``u`` ``(2,)``/``(N, 2)``
    /// and ``status`` an int / uint8 array ``(N,)``.
    #[pyo3(signature = (x, t, reference, dt = 0.01))]
    fn control<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        t: f64,
        reference: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyAny>)> {
        let xs = rows::<3>(x, "x")?;
        let t = finite("t", t)?;
        let dt = positive("dt", dt)?;
        let r = extract_reference(reference, "reference")?;
        let n = xs.len();
        if !self.memory.is_empty() && self.memory.len() != n {
            return Err(ShapeError::new_err(format!(
                "`x`: this PidHeading holds memory for {} row(s), got {} (shape {}); call reset() to \
                 resize",
                self.memory.len(),
                n,
                crate::convert::fmt_shape(&xs.shape())
            )));
        }
        // Work on a copy so that a failed call leaves the memory as it was.
        let mut scratch =
            if self.memory.is_empty() { vec![self.template.clone(); n] } else { self.memory.clone() };
        let (u, s) = detached(py, || control_rows(&mut scratch, &xs.rows, t, &r, dt))?.py()?;
        if n > 0 {
            self.memory = scratch;
        }
        command_out(py, &xs, u, s)
    }

    /// Clears the memory of every row (and forgets the number of rows).
    fn reset(&mut self) {
        self.memory.clear();
    }

    /// Number of rows the memory is sized for (0 before the first call / after ``reset()``).
    #[getter]
    fn n_rows(&self) -> usize {
        self.memory.len()
    }

    /// Integral of the heading error per row [rad·s], ``(n_rows,)`` (a copy).
    #[getter]
    fn integral<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self.memory.iter().map(|c| c.state().integral).collect();
        let n = v.len();
        array(py, v, &[n])
    }

    /// Heading error at the previous call per row [rad], ``(n_rows,)`` (a copy).
    #[getter]
    fn prev_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self.memory.iter().map(|c| c.state().prev_error).collect();
        let n = v.len();
        array(py, v, &[n])
    }

    /// Proportional gain.
    #[getter]
    fn kp(&self) -> f64 {
        self.settings.kp
    }

    /// Integral gain.
    #[getter]
    fn ki(&self) -> f64 {
        self.settings.ki
    }

    /// Derivative gain.
    #[getter]
    fn kd(&self) -> f64 {
        self.settings.kd
    }

    /// Anti-windup clamp on the integral [rad·s].
    #[getter]
    fn i_max(&self) -> f64 {
        self.settings.i_max
    }

    /// Constant linear speed [m/s].
    #[getter]
    fn speed(&self) -> f64 {
        self.settings.speed
    }

    /// The model whose input bounds the law respects (a copy).
    #[getter]
    fn model<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        plant_object(py, &self.model)
    }

    fn __repr__(&self) -> String {
        let s = &self.settings;
        format!(
            "PidHeading({}, kp={}, ki={}, kd={}, i_max={}, speed={})",
            plant_repr(&self.model),
            fr(s.kp),
            fr(s.ki),
            fr(s.kd),
            fr(s.i_max),
            fr(s.speed)
        )
    }
}

pub(crate) fn register_controllers(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFeedbackLinearization>()?;
    m.add_class::<PyPidHeading>()?;
    let names: Vec<&str> = STATUS_NAMES.iter().map(|s| s.name()).collect();
    m.add("STATUS_NAMES", pyo3::types::PyTuple::new(m.py(), names)?)?;
    Ok(())
}
