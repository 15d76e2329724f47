//! The engine: batch stepping of `N` environments × `K` agents ([`BatchSim`]), one robot by
//! hand ([`Simulator`]), the lane kernels, the recorded [`Trajectory`] and the collision
//! monitors.
//!
//! Everything here is generic over the plant `P`, the controller `C` and the reference `R`;
//! which concrete types (and which lane kernel) a run uses is decided by the system layer
//! ([`crate::system`]).

mod agent;
mod batch;
pub(crate) mod kernels;
pub mod monitor;
mod references;
pub mod rows;
mod settings;
mod simulator;
mod step;
mod trajectory;

pub use agent::StepOut;
pub use batch::{BatchSim, InputStep, MAX_RECORDED, MAX_ROBOTS};
pub(crate) use kernels::{LaneKernel, PlanarLanes, SphericalLanes};
pub use references::{Shift, Shifted};
pub use settings::{ControlApplication, SimSettings};
pub use simulator::Simulator;
pub use trajectory::{Contacts, Halt, Trajectory};
