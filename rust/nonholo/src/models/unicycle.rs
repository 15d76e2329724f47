//! The unicycle kinematic model (spec `mpc-apf.md` §2, Eq. K).

use crate::error::{Error, Result};
use crate::math::{clamp, wrap_angle, Real, SMatrix, Vector2, Vector3};
use crate::models::{Dynamics, Linearize, ModelInfo};

/// Box bounds on the unicycle inputs: `v ∈ [v_min, v_max]`, `|ω| ≤ ω_max`.
///
/// Infinite bounds are allowed (no limit); NaN is not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnicycleBounds<T> {
    /// Minimum linear speed [m/s] (may be negative for reversing robots).
    pub v_min: T,
    /// Maximum linear speed [m/s].
    pub v_max: T,
    /// Maximum absolute turn rate [rad/s].
    pub omega_max: T,
}

impl<T: Real> Default for UnicycleBounds<T> {
    /// Unbounded: `v ∈ (−∞, ∞)`, `|ω| < ∞`.
    fn default() -> Self {
        let inf = T::c(f64::INFINITY);
        Self { v_min: -inf, v_max: inf, omega_max: inf }
    }
}

impl<T: Real> UnicycleBounds<T> {
    /// Checks `v_min ≤ v_max`, `ω_max > 0`, no NaN.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] or [`Error::NonFinite`] naming the field.
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [("v_min", self.v_min), ("v_max", self.v_max), ("omega_max", self.omega_max)] {
            if v.is_nan() {
                return Err(Error::NonFinite { field });
            }
        }
        if self.v_min > self.v_max {
            return Err(Error::InvalidParameter { field: "v_min", reason: "must be <= v_max" });
        }
        if self.omega_max <= T::zero() {
            return Err(Error::InvalidParameter { field: "omega_max", reason: "must be > 0" });
        }
        Ok(())
    }

    /// Clips `[v, ω]` into the box; the flag says whether anything was clipped.
    #[inline]
    pub fn clip(&self, u: &Vector2<T>) -> (Vector2<T>, bool) {
        let (v, sv) = clamp(u[0], self.v_min, self.v_max);
        let (w, sw) = clamp(u[1], -self.omega_max, self.omega_max);
        (Vector2::new(v, w), sv || sw)
    }
}

/// Unicycle kinematics, state `[x, y, θ]`, input `[v, ω]`:
///
/// $$\dot x = v\cos\theta,\quad \dot y = v\sin\theta,\quad \dot\theta = \omega$$
///
/// (spec `mpc-apf.md` §2; `formation.md` §2). The exact zero-order-hold step along circular arcs
/// is available through [`Dynamics::exact_step`].
///
/// ```
/// use nonholo::prelude::*;
/// let m = Unicycle::<f64>::default();
/// let xd = m.derivative(0.0, &Vector3::new(0.0, 0.0, 0.0), &Vector2::new(1.0, 0.5));
/// assert_eq!(xd, Vector3::new(1.0, 0.0, 0.5));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unicycle<T> {
    /// Input bounds applied by [`Dynamics::saturate`] (the plant's physical limits).
    pub bounds: UnicycleBounds<T>,
}

impl<T: Real> Default for Unicycle<T> {
    /// Unbounded inputs.
    fn default() -> Self {
        Self { bounds: UnicycleBounds::default() }
    }
}

impl<T: Real> Unicycle<T> {
    /// A unicycle with the given input bounds.
    ///
    /// # Errors
    /// When the bounds do not [validate](UnicycleBounds::validate).
    pub fn new(bounds: UnicycleBounds<T>) -> Result<Self> {
        bounds.validate()?;
        Ok(Self { bounds })
    }

    /// The exact arc step (zero-order hold on `[v, ω]` over `dt`); `|ω| ≤ 1e-9` uses the
    /// straight-line limit. Writing `θ⁺ = θ + ω dt`:
    ///
    /// $$x^+ = x + \tfrac{v}{\omega}(\sin\theta^+ - \sin\theta),\quad
    ///   y^+ = y - \tfrac{v}{\omega}(\cos\theta^+ - \cos\theta)$$
    ///
    /// evaluated in the cancellation-free form `2 v/ω · sin(ω dt/2)` along the mid-heading.
    #[inline]
    pub fn arc_step(x: &Vector3<T>, u: &Vector2<T>, dt: T) -> Vector3<T> {
        let (v, w) = (u[0], u[1]);
        let half = w * dt * T::c(0.5);
        // chord length: v dt · sinc(ω dt / 2); the mid-heading carries it.
        let chord = if half.abs() > T::c(1e-4) {
            v * dt * half.sin() / half
        } else {
            // Taylor series of sin(h)/h, exact to rounding for |h| ≤ 1e-4.
            v * dt * (T::one() - half * half / T::c(6.0))
        };
        let mid = x[2] + half;
        Vector3::new(x[0] + chord * mid.cos(), x[1] + chord * mid.sin(), wrap_angle(x[2] + w * dt))
    }
}

impl<T: Real> Dynamics<T, 3, 2> for Unicycle<T> {
    #[inline]
    fn derivative(&self, _t: T, x: &Vector3<T>, u: &Vector2<T>) -> Vector3<T> {
        let (s, c) = x[2].sincos();
        Vector3::new(u[0] * c, u[0] * s, u[1])
    }

    fn info(&self) -> ModelInfo<3, 2> {
        ModelInfo {
            name: "unicycle",
            state_names: ["x", "y", "theta"],
            state_units: ["m", "m", "rad"],
            input_names: ["v", "omega"],
            input_units: ["m/s", "rad/s"],
            angle_states: &[2],
        }
    }

    #[inline]
    fn saturate(&self, u: &Vector2<T>) -> (Vector2<T>, bool) {
        self.bounds.clip(u)
    }

    #[inline]
    fn exact_step(&self, _t: T, x: &Vector3<T>, u: &Vector2<T>, dt: T) -> Option<Vector3<T>> {
        Some(Self::arc_step(x, u, dt))
    }

    #[inline]
    fn rk4_step(&self, _t: T, x: &Vector3<T>, u: &Vector2<T>, dt: T) -> Vector3<T> {
        Self::rk4_fused(x, u, dt)
    }
}

impl<T: Real> Unicycle<T> {
    /// RK4 for the unicycle, bitwise equal to the generic [`crate::integrate::rk4`]: under a held
    /// input the heading of stages 2 and 3 is the same number `θ + ω·dt/2`, so its sin/cos is
    /// computed once (three pairs instead of four). The integrators dispatch here.
    #[inline]
    pub fn rk4_fused(x: &Vector3<T>, u: &Vector2<T>, dt: T) -> Vector3<T> {
        let (v, w) = (u[0], u[1]);
        let half = dt * T::c(0.5);
        let (s1, c1) = x[2].sincos();
        let (s2, c2) = (x[2] + w * half).sincos();
        let (s4, c4) = (x[2] + w * dt).sincos();
        // Stage derivatives exactly as the generic form builds them: k = (v cos, v sin, ω).
        let (k1x, k1y) = (v * c1, v * s1);
        let (k2x, k2y) = (v * c2, v * s2);
        let (k4x, k4y) = (v * c4, v * s4);
        let two = T::c(2.0);
        let sixth = dt / T::c(6.0);
        Vector3::new(
            x[0] + (k1x + (k2x + k2x) * two + k4x) * sixth,
            x[1] + (k1y + (k2y + k2y) * two + k4y) * sixth,
            x[2] + (w + (w + w) * two + w) * sixth,
        )
    }
}

impl<T: Real> Linearize<T, 3, 2> for Unicycle<T> {
    /// $$A = \begin{bmatrix}0&0&-v\sin\theta\\0&0&v\cos\theta\\0&0&0\end{bmatrix},\quad
    ///   B = \begin{bmatrix}\cos\theta&0\\ \sin\theta&0\\0&1\end{bmatrix}$$
    fn jacobians(&self, _t: T, x: &Vector3<T>, u: &Vector2<T>) -> (SMatrix<T, 3, 3>, SMatrix<T, 3, 2>) {
        let (s, c) = x[2].sincos();
        let z = T::zero();
        let a = SMatrix::<T, 3, 3>::new(z, z, -u[0] * s, z, z, u[0] * c, z, z, z);
        let b = SMatrix::<T, 3, 2>::new(c, z, s, z, z, T::one());
        (a, b)
    }
}
