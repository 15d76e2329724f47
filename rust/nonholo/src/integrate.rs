//! Fixed-step integrators under a zero-order hold on the input.

use crate::error::{check_positive, Error, Result};
use crate::math::{all_finite, wrap_angle, Real, SVector};
use crate::models::Dynamics;

/// A fixed-step integration method. The input `u` is held constant over the step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Integrator {
    /// Explicit Euler, $x^+ = x + \Delta t\, f(t, x, u)$ (first order).
    Euler = 0,
    /// Classical fourth-order Runge–Kutta (default).
    #[default]
    Rk4 = 1,
    /// The model's closed-form step ([`Dynamics::exact_step`]), e.g. unicycle arcs.
    Exact = 2,
}

impl Integrator {
    /// Parses `"euler"`, `"rk4"` or `"exact"`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for any other name.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "euler" => Ok(Self::Euler),
            "rk4" => Ok(Self::Rk4),
            "exact" => Ok(Self::Exact),
            _ => Err(Error::InvalidParameter {
                field: "integrator",
                reason: "expected 'euler', 'rk4' or 'exact'",
            }),
        }
    }

    /// The lower-case name (inverse of [`Integrator::from_name`]).
    pub fn name(self) -> &'static str {
        match self {
            Self::Euler => "euler",
            Self::Rk4 => "rk4",
            Self::Exact => "exact",
        }
    }

    /// Checks that this method can integrate `model` (exact steps exist only for some models).
    ///
    /// # Errors
    /// [`Error::Unsupported`] for [`Integrator::Exact`] on a model without a closed form.
    pub fn check_model<T: Real, const NX: usize, const NU: usize, M: Dynamics<T, NX, NU>>(
        self,
        model: &M,
    ) -> Result<()> {
        if self == Self::Exact
            && model.exact_step(T::zero(), &SVector::zeros(), &SVector::zeros(), T::one()).is_none()
        {
            return Err(Error::Unsupported { what: "exact integration for this model" });
        }
        Ok(())
    }

    /// One checked step: validates `dt`, `x`, `u`, integrates, wraps angle states.
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::InvalidParameter`] for a bad `dt`, state or input,
    /// [`Error::Unsupported`] for an exact step the model lacks, and [`Error::NonFinite`]
    /// (`"next state"`) if the result overflowed.
    pub fn step<T: Real, const NX: usize, const NU: usize, M: Dynamics<T, NX, NU>>(
        self,
        model: &M,
        t: T,
        x: &SVector<T, NX>,
        u: &SVector<T, NU>,
        dt: T,
    ) -> Result<SVector<T, NX>> {
        check_positive("dt", dt)?;
        if !all_finite(x) {
            return Err(Error::NonFinite { field: "state" });
        }
        if !all_finite(u) {
            return Err(Error::NonFinite { field: "input" });
        }
        let next = match self {
            Self::Exact => model
                .exact_step(t, x, u, dt)
                .ok_or(Error::Unsupported { what: "exact integration for this model" })?,
            _ => self.step_unchecked(model, t, x, u, dt),
        };
        if all_finite(&next) {
            Ok(next)
        } else {
            Err(Error::NonFinite { field: "next state" })
        }
    }

    /// One step without checks (the batch kernels validate once, up front). For
    /// [`Integrator::Exact`] on a model without a closed form this falls back to RK4; use
    /// [`Integrator::check_model`] at construction to refuse that case.
    #[inline]
    pub fn step_unchecked<T: Real, const NX: usize, const NU: usize, M: Dynamics<T, NX, NU>>(
        self,
        model: &M,
        t: T,
        x: &SVector<T, NX>,
        u: &SVector<T, NU>,
        dt: T,
    ) -> SVector<T, NX> {
        let mut next = match self {
            Self::Euler => x + model.derivative(t, x, u) * dt,
            Self::Rk4 => model.rk4_step(t, x, u, dt),
            Self::Exact => match model.exact_step(t, x, u, dt) {
                Some(n) => return n,
                None => model.rk4_step(t, x, u, dt),
            },
        };
        for &i in model.info().angle_states {
            next[i] = wrap_angle(next[i]);
        }
        next
    }
}

/// Classical RK4: $x^+ = x + \tfrac{\Delta t}{6}(k_1 + 2k_2 + 2k_3 + k_4)$ (the generic form;
/// models reach it through [`Dynamics::rk4_step`]).
#[inline]
pub fn rk4<T: Real, const NX: usize, const NU: usize, M: Dynamics<T, NX, NU>>(
    model: &M,
    t: T,
    x: &SVector<T, NX>,
    u: &SVector<T, NU>,
    dt: T,
) -> SVector<T, NX> {
    let half = dt * T::c(0.5);
    let k1 = model.derivative(t, x, u);
    let k2 = model.derivative(t + half, &(x + k1 * half), u);
    let k3 = model.derivative(t + half, &(x + k2 * half), u);
    let k4 = model.derivative(t + dt, &(x + k3 * dt), u);
    x + (k1 + (k2 + k3) * T::c(2.0) + k4) * (dt / T::c(6.0))
}
