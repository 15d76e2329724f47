//! Formations as a first-class system (spec `formation.md`; the method: `docs/formation.md`):
//! [`FormationSpec`] (serde data: TOML `[formation]` tables, Python dicts), [`FormationSim`]
//! (`N` formations × `K` robots over threads, bit-identical to single runs), the recorded
//! [`FormationTrajectory`] with per-robot [`RobotMetrics`] and convoy windows, and
//! [`FormationScenario`] (a base formation and its compared variants, built-ins
//! `formation-*`).

mod record;
mod scenario;
mod sim;
mod spec;

pub use record::{ConvoyWindow, FormationMetricSettings, FormationTrajectory, Record, RobotMetrics};
pub use scenario::{builtin_formation_scenarios, FormationRun, FormationScenario, FormationScenarioResult};
pub use sim::{FormationSim, MAX_FORMATIONS, MAX_RECORDED, MAX_STEPS};
pub use spec::{FormationSpec, PlanSpec, Preset, SPEC_STARTS};
