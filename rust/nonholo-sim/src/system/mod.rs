//! The system layer: how a run is put together.
//!
//! - [`SystemSpec`]: the one description of a run (plant, agents with their controllers, start
//!   states and references, obstacles, robot radius, simulation settings) as serde data;
//!   scenario files, the Python classes and campaigns all produce it;
//! - [`registry`]: the closed set of plants and controllers, their metadata (summary, mode
//!   names), the factories that build one controller per robot and the lane-kernel choice;
//! - [`SystemSpec::build`]: spec → [`BuiltSystem`], the engine's batch for the plant family;
//! - [`checked`]: specs from dynamic data (TOML tables, Python dicts) with the path of every
//!   error and unknown keys refused.

mod build;
pub mod checked;
mod controller;
mod error;
mod plant;
pub mod registry;
mod spec;

pub(crate) use build::build_field;
pub use build::{BuiltController, BuiltSystem, KinematicSim, Paths, PlanarSim, StepReport, TorqueSim};
pub use controller::{
    ControllerSpec, Planar, PlanarController, SafetyFilterSpec, SphericalLawSpec, SphericalNmpcSpec,
    SphericalTorqueController, SphericalVelocityController, TorqueCascadeSpec,
};
pub(crate) use error::join;
pub use error::SpecError;
pub use plant::{
    BuiltPlant, PlanarPlant, PlantSpec, SphericalInputs, SphericalPlant, SphericalRobotSpec, SphericalSpec,
};
pub use spec::{AgentReference, AgentSpec, Batch, SystemSpec};
