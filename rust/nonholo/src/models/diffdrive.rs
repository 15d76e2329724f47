//! Differential-drive robot: a unicycle whose inputs are realised by two wheel speeds
//! (spec `formation.md` §2).

use crate::error::{check_scale, Error, Result};
use crate::math::{Lane, Real, SMatrix, Vector2, Vector3};
use crate::models::{Dynamics, Linearize, ModelInfo, SaturateLanes, Unicycle, UnicycleBounds};

/// Differential-drive kinematics. State `[x, y, θ]`, input `[v, ω]` (like [`Unicycle`]); the
/// wheel speeds `[ω_R, ω_L]` [rad/s] map to and from `(v, ω)` by
///
/// $$v = \frac{r_w(\omega_R + \omega_L)}{2},\quad \omega = \frac{r_w(\omega_R - \omega_L)}{2b},
/// \qquad \omega_R = \frac{v + b\omega}{r_w},\quad \omega_L = \frac{v - b\omega}{r_w}$$
///
/// with wheel radius `r_w` and half-width `b`. Saturation clips each wheel speed to
/// `±wheel_speed_max` (scaling both wheels together, so the path curvature is kept).
///
/// ```
/// use nonholo::prelude::*;
/// let dd = DiffDrive::new(0.025, 0.06, 27.0).unwrap();
/// let w = dd.wheel_speeds(&Vector2::new(0.3, 1.0));
/// let back = dd.body_velocity(&w);
/// assert!((back - Vector2::new(0.3, 1.0)).norm() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct DiffDrive<T> {
    /// Wheel radius `r_w` \[m\].
    pub wheel_radius: T,
    /// Half the distance between the wheels `b` \[m\].
    pub half_width: T,
    /// Per-wheel speed limit [rad/s] (may be infinite).
    pub wheel_speed_max: T,
}

impl<T: Real> Default for DiffDrive<T> {
    /// `r_w = 0.025 m`, `b = 0.06 m`, 27 rad/s (spec `formation.md` §2 follower values).
    fn default() -> Self {
        Self { wheel_radius: T::c(0.025), half_width: T::c(0.06), wheel_speed_max: T::c(27.0) }
    }
}

impl<T: Real> DiffDrive<T> {
    /// A differential-drive robot.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] when a radius or width is not in
    /// `[1e-9, 1e9]` ([`crate::error::check_scale`]), or the speed limit is not positive
    /// (infinity is allowed).
    pub fn new(wheel_radius: T, half_width: T, wheel_speed_max: T) -> Result<Self> {
        check_scale("wheel_radius", wheel_radius)?;
        check_scale("half_width", half_width)?;
        if wheel_speed_max.is_nan() {
            return Err(Error::NonFinite { field: "wheel_speed_max" });
        }
        if wheel_speed_max <= T::zero() {
            return Err(Error::InvalidParameter { field: "wheel_speed_max", reason: "must be > 0" });
        }
        Ok(Self { wheel_radius, half_width, wheel_speed_max })
    }

    /// Wheel speeds `[ω_R, ω_L]` for a body velocity `[v, ω]`.
    #[inline]
    pub fn wheel_speeds(&self, u: &Vector2<T>) -> Vector2<T> {
        Vector2::from(self.wheel_speeds_lanes::<T>([u[0], u[1]]))
    }

    /// [`DiffDrive::wheel_speeds`] per lane (one robot per lane); the one definition.
    #[inline(always)]
    pub fn wheel_speeds_lanes<L: Lane<T>>(&self, u: [L; 2]) -> [L; 2] {
        let bw = L::splat(self.half_width) * u[1];
        let r = L::splat(self.wheel_radius);
        [(u[0] + bw) / r, (u[0] - bw) / r]
    }

    /// Body velocity `[v, ω]` for wheel speeds `[ω_R, ω_L]`.
    #[inline]
    pub fn body_velocity(&self, w: &Vector2<T>) -> Vector2<T> {
        let half = T::c(0.5) * self.wheel_radius;
        Vector2::new(half * (w[0] + w[1]), half * (w[0] - w[1]) / self.half_width)
    }

    /// The largest body-velocity box with equal share for both inputs inside the wheel-speed
    /// limit: with `V = r_w ω_max` and `W = r_w ω_max / b` the reachable set is the diamond
    /// `|v|/V + |ω|/W ≤ 1`, and `|v| ≤ V/2, |ω| ≤ W/2` lies in it. The box the MPC mappings
    /// (spec `mpc-apf.md` §9.1) use for a differential drive; unbounded for an unbounded drive.
    ///
    /// ```
    /// use nonholo::models::DiffDrive;
    /// let b = DiffDrive::<f64>::default().inscribed_bounds(); // r_w = 0.025, b = 0.06, 27 rad/s
    /// assert!((b.v_max - 0.3375).abs() < 1e-15 && (b.v_min + 0.3375).abs() < 1e-15);
    /// assert!((b.omega_max - 5.625).abs() < 1e-12);
    /// ```
    pub fn inscribed_bounds(&self) -> UnicycleBounds<T> {
        let half = T::c(0.5) * self.wheel_radius * self.wheel_speed_max;
        UnicycleBounds { v_min: -half, v_max: half, omega_max: half / self.half_width }
    }

    /// The equivalent unicycle (same kinematics; its own bounds are not used).
    #[inline]
    fn unicycle(&self) -> Unicycle<T> {
        Unicycle { bounds: UnicycleBounds::default() }
    }
}

impl<T: Real> Dynamics<T, 3, 2> for DiffDrive<T> {
    #[inline]
    fn derivative(&self, t: T, x: &Vector3<T>, u: &Vector2<T>) -> Vector3<T> {
        self.unicycle().derivative(t, x, u)
    }

    fn info(&self) -> ModelInfo<3, 2> {
        ModelInfo { name: "diffdrive", ..self.unicycle().info() }
    }

    /// Scales both wheel speeds by the same factor so the larger one meets the limit.
    #[inline]
    fn saturate(&self, u: &Vector2<T>) -> (Vector2<T>, bool) {
        let ([v, w], clipped) = self.saturate_lanes::<T>([u[0], u[1]]);
        (Vector2::new(v, w), clipped)
    }

    #[inline]
    fn exact_step(&self, _t: T, x: &Vector3<T>, u: &Vector2<T>, dt: T) -> Option<Vector3<T>> {
        Some(Unicycle::arc_step(x, u, dt))
    }

    #[inline]
    fn rk4_step(&self, _t: T, x: &Vector3<T>, u: &Vector2<T>, dt: T) -> Vector3<T> {
        Unicycle::rk4_fused(x, u, dt)
    }
}

impl<T: Real> SaturateLanes<T, 2> for DiffDrive<T> {
    /// Per lane: when the larger wheel speed `p = max(|ω_R|, |ω_L|)` exceeds the limit, both
    /// inputs are scaled by `ω_max / p` (computed on every lane, kept where clipped).
    #[inline(always)]
    fn saturate_lanes<L: Lane<T>>(&self, u: [L; 2]) -> ([L; 2], L::Mask) {
        let w = self.wheel_speeds_lanes(u);
        let peak = w[0].abs().max(w[1].abs());
        let limit = L::splat(self.wheel_speed_max);
        let within = peak.le(limit);
        let scale = limit / peak;
        ([L::select(within, u[0], u[0] * scale), L::select(within, u[1], u[1] * scale)], !within)
    }
}

impl<T: Real> Linearize<T, 3, 2> for DiffDrive<T> {
    fn jacobians(&self, t: T, x: &Vector3<T>, u: &Vector2<T>) -> (SMatrix<T, 3, 3>, SMatrix<T, 3, 2>) {
        self.unicycle().jacobians(t, x, u)
    }
}
