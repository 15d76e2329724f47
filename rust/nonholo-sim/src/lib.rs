//! # nonholo-sim
//!
//! The simulation layer (std): [`Simulator`] for one environment, [`BatchSim`] for many (rayon),
//! the recorded [`Trajectory`], metrics and scenario files.
#![warn(missing_docs)]

pub mod batch;
pub mod collision;
pub mod metrics;
pub mod scenario;
pub mod simulator;
pub mod systems;
pub mod trajectory;

pub use batch::{BatchSim, SimSettings, StepOut};
pub use simulator::Simulator;
pub use trajectory::{Contacts, Halt, Trajectory};
