//! Evaluating controllers outside a simulation (`control()` of the Python law objects): the
//! controller is built from its spec by the same registry a simulation uses, for the given
//! reference and world, then evaluated row by row.

use numpy::PyArrayDyn;
use pyo3::prelude::*;

use nonholo::control::{Command, Context, Controller};
use nonholo::math::SVector;
use nonholo::obstacles::{Obstacle, ObstacleField};
use nonholo::reference::{AnyReference, Reference};
use nonholo_sim::system::{BuiltController, ControllerSpec, PlantSpec, SystemSpec};

use crate::convert::{array, rows_out, Rows};
use crate::errors::CoreResultExt;
use crate::spec::spec_err;

/// The world a standalone evaluation senses: obstacles and the robot disc radius.
#[derive(Debug, Clone, Default)]
pub(crate) struct World {
    pub(crate) obstacles: Vec<Obstacle>,
    pub(crate) robot_radius: f64,
}

impl World {
    /// The world of the `obstacles` / `robot_radius` arguments.
    ///
    /// # Errors
    /// As [`crate::obstacles::extract_obstacles`].
    pub(crate) fn of(obstacles: Option<&Bound<'_, PyAny>>, robot_radius: f64) -> PyResult<Self> {
        Ok(Self { obstacles: crate::obstacles::extract_obstacles(obstacles)?, robot_radius })
    }

    /// The field (for the contexts).
    ///
    /// # Errors
    /// An invalid obstacle.
    pub(crate) fn field(&self) -> PyResult<Option<ObstacleField>> {
        if self.obstacles.is_empty() {
            return Ok(None);
        }
        ObstacleField::new(self.obstacles.clone()).py().map(Some)
    }
}

/// A placeholder reference for checking a spec at construction (a law's own settings do not
/// depend on it; the MPC + APF operating point does, and is checked again in a system).
pub(crate) fn any_reference() -> AnyReference<f64> {
    AnyReference::Circle(
        nonholo::reference::Circle::new(1.5, -0.3, [0.0, 0.0], 0.0).unwrap_or_else(|_| unreachable!()),
    )
}

/// Controller `spec` on `plant`, built by the registry for `reference`, step `dt` and `world`.
///
/// # Errors
/// `ParameterError` / `UnsupportedError` naming `what` and the field.
pub(crate) fn build(
    plant: PlantSpec,
    spec: &ControllerSpec,
    reference: AnyReference<f64>,
    dt: f64,
    world: &World,
    what: &str,
) -> PyResult<BuiltController> {
    let mut system = SystemSpec::single(plant, spec.clone(), reference, Vec::new());
    system.dt = dt;
    system.obstacles = world.obstacles.clone();
    system.robot_radius = world.robot_radius;
    system.build_controller(0).map_err(|e| spec_err(e, what))
}

/// Evaluates one controller per row (or `ctrls[0]` for every row when it is the only one),
/// sensing `obstacles`.
///
/// # Errors
/// The first row's core error.
pub(crate) fn control_rows<C: Controller<f64, NX, 2>, const NX: usize>(
    ctrls: &mut [C],
    xs: &[SVector<f64, NX>],
    t: f64,
    reference: &dyn Reference<f64>,
    dt: f64,
    obstacles: Option<&ObstacleField>,
) -> nonholo::error::Result<(Vec<f64>, Vec<u8>)> {
    let mut u = Vec::with_capacity(xs.len() * 2);
    let mut status = Vec::with_capacity(xs.len());
    let shared = ctrls.len() == 1 && xs.len() != 1;
    for (i, x) in xs.iter().enumerate() {
        let c = if shared { &mut ctrls[0] } else { &mut ctrls[i] };
        let ctx = Context::new(t, x, reference).with_dt(dt).with_obstacles(obstacles);
        let Command { u: ui, status: si } = c.control(&ctx)?;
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
