//! # nonholo-sim
//!
//! The simulation layer (std), in three parts:
//!
//! - [`engine`]: batch stepping of `N` environments × `K` agents ([`BatchSim`]), one robot by
//!   hand ([`Simulator`]), the lane kernels, the recorded [`Trajectory`] and the collision
//!   monitors;
//! - [`system`]: the one description of a run ([`SystemSpec`]), the registry of plants and
//!   controllers, and the build of a spec into a batch;
//! - [`scenario`]: TOML scenario files (metadata + a system + the controllers compared) and the
//!   built-in paper scenarios; [`metrics`] over recorded trajectories.
#![warn(missing_docs)]

pub mod engine;
pub mod formation;
pub mod metrics;
pub mod scenario;
pub mod system;

pub use engine::{
    BatchSim, Contacts, ControlApplication, Halt, Shift, SimSettings, Simulator, StepOut, Trajectory,
};
pub use system::{BuiltSystem, SystemSpec};
