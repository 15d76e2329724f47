//! Plant models: plain parameter structs with the continuous-time dynamics behind [`Dynamics`].
//!
//! A model is data; the integrators ([`crate::integrate`]) and controllers ([`crate::control`])
//! are separate, so the plant simulated and the model inside a controller can differ.

mod diffdrive;
mod spherical;
mod unicycle;

pub use diffdrive::DiffDrive;
pub use spherical::{
    SphericalDynamic, SphericalKinematic, SphericalModel, SphericalParams, SphericalRobot, VALID_LEAN_MARGIN,
};
pub use unicycle::{Unicycle, UnicycleBounds};

use crate::math::{Lane, Real, SMatrix, SVector};

/// Static description of a model: names, units and input bounds (for plots, docs, bindings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelInfo<const NX: usize, const NU: usize> {
    /// Model name (e.g. `"unicycle"`).
    pub name: &'static str,
    /// State component names, e.g. `["x", "y", "theta"]`.
    pub state_names: [&'static str; NX],
    /// State component units (SI), e.g. `["m", "m", "rad"]`.
    pub state_units: [&'static str; NX],
    /// Input component names, e.g. `["v", "omega"]`.
    pub input_names: [&'static str; NU],
    /// Input component units (SI).
    pub input_units: [&'static str; NU],
    /// Indices of state components that are angles (wrapped to (−π, π] after each step).
    pub angle_states: &'static [usize],
}

/// Continuous-time dynamics `ẋ = f(t, x, u)` of a plant with `NX` states and `NU` inputs.
pub trait Dynamics<T: Real, const NX: usize, const NU: usize> {
    /// The state derivative `f(t, x, u)`.
    fn derivative(&self, t: T, x: &SVector<T, NX>, u: &SVector<T, NU>) -> SVector<T, NX>;

    /// Names, units and angle components.
    fn info(&self) -> ModelInfo<NX, NU>;

    /// Clips an input into the model's bounds; returns the clipped input and whether it changed.
    fn saturate(&self, u: &SVector<T, NU>) -> (SVector<T, NU>, bool);

    /// One classical RK4 step under a zero-order hold (see [`crate::integrate::rk4`]). Models
    /// may override it with an algebraically *and bitwise* identical form that shares work
    /// between stages (the unicycle evaluates one sin/cos pair fewer).
    #[inline]
    fn rk4_step(&self, t: T, x: &SVector<T, NX>, u: &SVector<T, NU>, dt: T) -> SVector<T, NX>
    where
        Self: Sized,
    {
        crate::integrate::rk4(self, t, x, u, dt)
    }

    /// The exact zero-order-hold step, where the model has one in closed form (unicycle arcs).
    /// `None` means "not available"; [`crate::integrate::Integrator::Exact`] then refuses.
    fn exact_step(&self, _t: T, _x: &SVector<T, NX>, _u: &SVector<T, NU>, _dt: T) -> Option<SVector<T, NX>> {
        None
    }

    /// Checks that `x` lies in the model's valid domain (e.g. the spherical robot's Model L
    /// needs `|cos φ| > 0.05`). The simulator calls it after every step and halts an
    /// environment whose state leaves the domain, reporting the error as a status (never a
    /// NaN). Default: every finite state is valid.
    ///
    /// # Errors
    /// [`crate::error::Error::Singular`] (or another variant) describing why `x` is invalid.
    #[inline]
    fn check_state(&self, _x: &SVector<T, NX>) -> crate::error::Result<()> {
        Ok(())
    }
}

/// Input saturation over lanes ([`crate::math::Lane`]): the one definition behind
/// [`Dynamics::saturate`] of the models that have it, so batch kernels clip `W` robots at once
/// with the scalar bits.
pub trait SaturateLanes<T: Real, const NU: usize> {
    /// Clips `u` (one robot per lane) into the model's bounds and returns the lanes that were
    /// clipped; on each lane the same numbers and flag as [`Dynamics::saturate`].
    fn saturate_lanes<L: Lane<T>>(&self, u: [L; NU]) -> ([L; NU], L::Mask);
}

/// Analytic Jacobians `A = ∂f/∂x`, `B = ∂f/∂u` of a [`Dynamics`] model.
pub trait Linearize<T: Real, const NX: usize, const NU: usize>: Dynamics<T, NX, NU> {
    /// Returns `(A, B)` evaluated at `(t, x, u)`.
    fn jacobians(
        &self,
        t: T,
        x: &SVector<T, NX>,
        u: &SVector<T, NU>,
    ) -> (SMatrix<T, NX, NX>, SMatrix<T, NX, NU>);
}
