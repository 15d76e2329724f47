//! Time-parameterised reference trajectories with analytic derivatives.
//!
//! Every reference returns, at time `t`, the position and its first two derivatives
//! ([`RefSample`]); heading, speed and turn rate follow from them.

mod circle;
mod diamond;
mod lemniscate;
mod spiral;
mod waypoints;

pub use circle::Circle;
pub use diamond::{Diamond, DiamondTiming};
pub use lemniscate::Lemniscate;
pub use spiral::Spiral;
pub use waypoints::{Waypoints, MAX_WAYPOINTS, MIN_SPACING};

use crate::math::{Real, Vector2};

/// The reference at one instant: position, velocity and acceleration (world frame, SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefSample<T> {
    /// Position `r(t)` \[m\].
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
    /// Samples the reference at time `t` \[s\].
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        tag = "kind",
        rename_all = "snake_case",
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub enum AnyReference<T> {
    /// See [`Circle`].
    Circle(Circle<T>),
    /// See [`Diamond`].
    Diamond(Diamond<T>),
    /// See [`Spiral`].
    Spiral(Spiral<T>),
    /// See [`Lemniscate`].
    Lemniscate(Lemniscate<T>),
    /// See [`Waypoints`] (the largest variant: its waypoints are stored inline).
    Waypoints(Waypoints<T>),
}

impl<T: Real> Reference<T> for AnyReference<T> {
    #[inline]
    fn sample(&self, t: T) -> RefSample<T> {
        match self {
            Self::Circle(r) => r.sample(t),
            Self::Diamond(r) => r.sample(t),
            Self::Spiral(r) => r.sample(t),
            Self::Lemniscate(r) => r.sample(t),
            Self::Waypoints(r) => r.sample(t),
        }
    }
}

impl<T: Real> AnyReference<T> {
    /// The reference rebuilt through its constructor, which checks every parameter (a
    /// deserialised or hand-built value may hold any numbers; waypoints are checked when
    /// built).
    ///
    /// # Errors
    /// The constructor's error, naming the field.
    pub fn validated(self) -> crate::error::Result<Self> {
        let c = |v: Vector2<T>| [v[0], v[1]];
        Ok(match self {
            Self::Circle(r) => Circle::new(r.radius, r.omega, c(r.center), r.phase)?.into(),
            Self::Diamond(r) => Diamond::new(r.a, r.omega, c(r.center), r.timing)?.into(),
            Self::Spiral(r) => Spiral::new(r.r0, r.c, r.omega, c(r.center))?.into(),
            Self::Lemniscate(r) => Lemniscate::new(r.a, r.omega, c(r.center))?.into(),
            w @ Self::Waypoints(_) => w,
        })
    }

    /// The `kind` of the reference (`"circle"`, `"diamond"`, …).
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Circle(_) => "circle",
            Self::Diamond(_) => "diamond",
            Self::Spiral(_) => "spiral",
            Self::Lemniscate(_) => "lemniscate",
            Self::Waypoints(_) => "waypoints",
        }
    }
}

macro_rules! impl_from_for_any {
    ($($name:ident),*) => {$(
        impl<T> From<$name<T>> for AnyReference<T> {
            #[inline]
            fn from(r: $name<T>) -> Self {
                Self::$name(r)
            }
        }
    )*};
}
impl_from_for_any!(Circle, Diamond, Spiral, Lemniscate, Waypoints);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn any_reference_dispatches_to_each_variant() {
        let refs: [AnyReference<f64>; 5] = [
            Circle::new(2.0, 0.5, [0.0, 0.0], 0.0).unwrap().into(),
            Diamond::new(3.0, 0.4, [1.0, 0.0], DiamondTiming::ConstantSpeed).unwrap().into(),
            Spiral::new(1.0, 0.15, 0.2, [0.0, 1.0]).unwrap().into(),
            Lemniscate::new(2.0, 0.3, [0.0, 0.0]).unwrap().into(),
            Waypoints::new(&[[0.0, 0.0], [1.0, 2.0], [3.0, 1.0]], &[0.0, 1.0, 2.0], true).unwrap().into(),
        ];
        for r in &refs {
            for t in [0.0, 0.7, 1.9] {
                let direct = match r {
                    AnyReference::Circle(x) => x.sample(t),
                    AnyReference::Diamond(x) => x.sample(t),
                    AnyReference::Spiral(x) => x.sample(t),
                    AnyReference::Lemniscate(x) => x.sample(t),
                    AnyReference::Waypoints(x) => x.sample(t),
                };
                assert_eq!(r.sample(t), direct);
            }
        }
        assert!(matches!(refs[1], AnyReference::Diamond(_)));
        assert!((refs[1].sample(0.0).pos - Vector2::new(4.0, 0.0)).norm() < 1e-12);
        assert!((refs[4].sample(1.0).pos - Vector2::new(1.0, 2.0)).norm() < 1e-12);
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
