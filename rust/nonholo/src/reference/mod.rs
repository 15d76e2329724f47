//! Time-parameterised reference trajectories with analytic derivatives.
//!
//! Every reference returns, at time `t`, the position and its first two derivatives
//! ([`RefSample`]); heading, speed and turn rate follow from them.

mod circle;

pub use circle::Circle;

use crate::math::{Real, Vector2};

/// The reference at one instant: position, velocity and acceleration (world frame, SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefSample<T> {
    /// Position `r(t)` [m].
    pub pos: Vector2<T>,
    /// Velocity `ṙ(t)` [m/s].
    pub vel: Vector2<T>,
    /// Acceleration `r̈(t)` [m/s²].
    pub acc: Vector2<T>,
}

impl<T: Real> RefSample<T> {
    /// Heading of the velocity, `θ_r = atan2(ẏ_r, ẋ_r)` (0 when at rest).
    #[inline]
    pub fn heading(&self) -> T {
        self.vel[1].atan2(self.vel[0])
    }

    /// Speed `v_r = |ṙ|`.
    #[inline]
    pub fn speed(&self) -> T {
        self.vel.norm()
    }

    /// Turn rate of the velocity direction, $\omega_r = (\dot x\ddot y - \dot y \ddot x)/|\dot r|^2$
    /// (0 when at rest).
    #[inline]
    pub fn turn_rate(&self) -> T {
        let v2 = self.vel.norm_squared();
        if v2 > T::c(1e-24) {
            (self.vel[0] * self.acc[1] - self.vel[1] * self.acc[0]) / v2
        } else {
            T::zero()
        }
    }
}

/// A trajectory `t ↦ (r, ṙ, r̈)`. Implementations are pure functions of `t`.
pub trait Reference<T: Real> {
    /// Samples the reference at time `t` [s].
    fn sample(&self, t: T) -> RefSample<T>;
}

impl<T: Real, R: Reference<T> + ?Sized> Reference<T> for &R {
    #[inline]
    fn sample(&self, t: T) -> RefSample<T> {
        (**self).sample(t)
    }
}

/// Any built-in reference, as one enum (dispatch once per call in the batch kernels and the
/// bindings, no allocation).
#[derive(Debug, Clone, PartialEq)]
pub enum AnyReference<T> {
    /// See [`Circle`].
    Circle(Circle<T>),
}

impl<T: Real> Reference<T> for AnyReference<T> {
    #[inline]
    fn sample(&self, t: T) -> RefSample<T> {
        match self {
            Self::Circle(r) => r.sample(t),
        }
    }
}

#[cfg(test)]
pub(crate) mod testing {
    //! Shared checks for reference implementations.
    use super::*;

    /// Asserts that `vel` and `acc` equal central differences of `pos` and `vel` at `ts`.
    pub fn assert_derivatives<R: Reference<f64>>(r: &R, ts: impl IntoIterator<Item = f64>, tol: f64) {
        let h = 1e-5;
        for t in ts {
            let s = r.sample(t);
            let (a, b) = (r.sample(t - h), r.sample(t + h));
            let fd_vel = (b.pos - a.pos) / (2.0 * h);
            let fd_acc = (b.vel - a.vel) / (2.0 * h);
            assert!(
                (fd_vel - s.vel).norm() < tol * (1.0 + s.vel.norm()),
                "vel at t={t}: {fd_vel} vs {}",
                s.vel
            );
            assert!(
                (fd_acc - s.acc).norm() < tol * (1.0 + s.acc.norm()),
                "acc at t={t}: {fd_acc} vs {}",
                s.acc
            );
        }
    }
}
