//! # nonholo — core
//!
//! Models, integrators, references and closed-form controllers for nonholonomic mobile robots
//! (unicycle / differential-drive robots and the pendulum-driven spherical robot).
//!
//! The crate is `#![no_std]`; the `alloc` and `std` features (default) only add conveniences.
//! Every type is generic over the scalar [`math::Real`] (`f32` or `f64`).
//!
//! Layers (see `ARCHITECTURE.md`):
//! - [`math`]: the one math vocabulary (scalar bound, vector aliases, angle wrapping);
//! - [`models`]: plant models ([`models::Unicycle`], [`models::DiffDrive`], the spherical robot
//!   [`models::SphericalRobot`] as [`models::SphericalKinematic`] / [`models::SphericalDynamic`])
//!   behind [`models::Dynamics`];
//! - [`integrate`]: Euler, RK4 and exact unicycle arcs;
//! - [`reference`](mod@reference): time-parameterised trajectories with analytic derivatives;
//! - [`control`]: controllers behind [`control::Controller`], returning a [`control::Command`]
//!   whose [`control::ControlStatus`] carries solver outcomes as data;
//! - [`error`]: the small `Copy` error type of the core.
//!
//! ```
//! use nonholo::prelude::*;
//! let model = Unicycle::<f64>::default();
//! let reference = Circle::new(2.0, 0.5, [0.0, 0.0], 0.0).unwrap();
//! let mut ctrl = FeedbackLinearization::new(model.clone(), FlSettings::default()).unwrap();
//! let mut x = Vector3::new(2.5, 0.0, 1.0);
//! let dt = 0.01;
//! for k in 0..2000 {
//!     let t = k as f64 * dt;
//!     let cmd = ctrl.control(&Context::new(t, &x, &reference)).unwrap();
//!     x = Integrator::Rk4.step(&model, t, &x, &cmd.u, dt).unwrap();
//! }
//! let p = ctrl.lookahead_point(&x);
//! let r = reference.sample(2000.0 * dt).pos;
//! assert!((p - r).norm() < 1e-3);
//! ```
#![no_std]
#![warn(missing_docs)]

/// The README's Rust example (its other blocks are Python, shell and TOML: not Rust), compiled
/// and run by `cargo test --doc`.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod control;
pub mod error;
pub mod explicit;
#[cfg(feature = "alloc")]
pub mod formation;
pub mod fuzzy;
pub mod integrate;
pub mod math;
pub mod models;
#[cfg(feature = "alloc")]
pub mod obstacles;
pub mod potential;
pub mod reference;

/// The names most programs need, in one import.
pub mod prelude {
    pub use crate::control::{
        Command, Context, ControlStatus, Controller, FeedbackLinearization, FlSettings, KinematicLaw,
        PidHeading, PidSettings, SphericalFl, SphericalFlSettings, TaylorPredictive, TaylorSettings,
        TorqueCascade, TorqueSettings, TrackingPoint,
    };
    pub use crate::error::{Error, Result};
    pub use crate::integrate::Integrator;
    pub use crate::math::{Real, Vector2, Vector3};
    pub use crate::models::{
        DiffDrive, Dynamics, Linearize, SphericalDynamic, SphericalKinematic, SphericalModel,
        SphericalParams, SphericalRobot, Unicycle, UnicycleBounds,
    };
    pub use crate::reference::{
        AnyReference, Circle, Diamond, DiamondTiming, Lemniscate, RefSample, Reference, Spiral, Waypoints,
    };
}
