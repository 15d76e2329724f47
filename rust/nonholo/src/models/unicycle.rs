//! The unicycle kinematic model (spec `mpc-apf.md` §2, Eq. K).

use crate::error::{Error, Result};
use crate::math::{clamp_lanes, wrap_angle, Lane, Real, SMatrix, Vector2, Vector3};
use crate::models::{Dynamics, Linearize, ModelInfo, SaturateLanes};

/// Box bounds on the unicycle inputs: `v ∈ [v_min, v_max]`, `|ω| ≤ ω_max`.
///
/// Infinite bounds are allowed (no limit); NaN is not.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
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
        let ([v, w], clipped) = self.clip_lanes::<T>([u[0], u[1]]);
        (Vector2::new(v, w), clipped)
    }

    /// [`UnicycleBounds::clip`] per lane (one robot per lane), with the lanes clipped; the one
    /// definition of the clip.
    #[inline(always)]
    pub fn clip_lanes<L: Lane<T>>(&self, u: [L; 2]) -> ([L; 2], L::Mask) {
        let (v, sv) = clamp_lanes(u[0], L::splat(self.v_min), L::splat(self.v_max));
        let (w, sw) = clamp_lanes(u[1], L::splat(-self.omega_max), L::splat(self.omega_max));
        ([v, w], sv | sw)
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
        Vector3::from(Self::kinematics_lanes(x[2].sincos(), [u[0], u[1]]))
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
        let next = Self::rk4_fused_lanes([x[0], x[1], x[2]], x[2].sincos(), [u[0], u[1]], dt);
        Vector3::from(next)
    }

    /// The kinematics `[v cos θ, v sin θ, ω]` from `(sin θ, cos θ)` and `u = [v, ω]`, per lane
    /// (the one definition: [`Dynamics::derivative`] and the fused steps call it).
    #[inline(always)]
    pub fn kinematics_lanes<L: Lane<T>>(sin_cos: (L, L), u: [L; 2]) -> [L; 3] {
        let (s, c) = sin_cos;
        [u[0] * c, u[0] * s, u[1]]
    }

    /// [`Unicycle::rk4_fused`] over lanes (one robot per lane), with the stage-1
    /// `(sin θ, cos θ)` given, so a batch kernel shares it with the control law that already
    /// computed it. The one definition of the fused step; bit for bit the scalar result on
    /// each lane. The heading is not wrapped (the integrator does that).
    #[inline(always)]
    pub fn rk4_fused_lanes<L: Lane<T>>(x: [L; 3], sin_cos: (L, L), u: [L; 2], dt: T) -> [L; 3] {
        let w = u[1];
        let half = L::splat(dt * T::c(0.5));
        let k1 = Self::kinematics_lanes(sin_cos, u);
        // Stages 2 and 3 share the heading θ + ω·dt/2, hence one sin/cos pair for both.
        let k2 = Self::kinematics_lanes((x[2] + w * half).sin_cos(), u);
        let k4 = Self::kinematics_lanes((x[2] + w * L::splat(dt)).sin_cos(), u);
        let two = L::splat(T::c(2.0));
        let sixth = L::splat(dt / T::c(6.0));
        // Exactly the generic form's x + (k1 + (k2 + k3)·2 + k4)·dt/6 with k3 = k2.
        let rk = |i: usize| x[i] + (k1[i] + (k2[i] + k2[i]) * two + k4[i]) * sixth;
        [rk(0), rk(1), rk(2)]
    }

    /// The explicit Euler step `x + f(x, u)·dt` over lanes, with `(sin θ, cos θ)` given (shared
    /// with the control law); bit for bit [`crate::integrate::Integrator::Euler`] on each lane,
    /// heading not wrapped.
    #[inline(always)]
    pub fn euler_lanes<L: Lane<T>>(x: [L; 3], sin_cos: (L, L), u: [L; 2], dt: T) -> [L; 3] {
        let k = Self::kinematics_lanes(sin_cos, u);
        let dt = L::splat(dt);
        [x[0] + k[0] * dt, x[1] + k[1] * dt, x[2] + k[2] * dt]
    }
}

impl<T: Real> SaturateLanes<T, 2> for Unicycle<T> {
    #[inline(always)]
    fn saturate_lanes<L: Lane<T>>(&self, u: [L; 2]) -> ([L; 2], L::Mask) {
        self.bounds.clip_lanes(u)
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
