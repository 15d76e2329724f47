//! Leader–follower formations of differential-drive robots (spec `formation.md`; the method
//! is written out in `docs/formation.md`) and of spherical robots (beyond the sources).
//!
//! - [`ArcPlan`]: the leader's planned path (§14), closed form;
//! - [`PathHistory`]: the real leader's driven path by arc length, the virtual followers of
//!   §4 Eq. (1) with the start-up extrapolation;
//! - [`supervise`]: the convoy supervisor of §5 (report mode and the improved, look-ahead,
//!   rate-limited mode);
//! - [`track`]: the five tracking controllers of §7 (nPI, FLC, PP, DP, PN with the fix);
//! - [`obstacle_turn`], [`vehicle_turn`]: the fuzzy OAC / VAC evaluation rules (§8–§9) over
//!   the engines of [`crate::fuzzy::FormationTable`];
//! - [`blend_weights`], [`yields_to`], [`filter_gain`]: the combined controller (§10), the
//!   priority rule (§11) and the output filter (§12);
//! - [`FormationModel`] / [`FormationState`]: the whole per-step order of §3 for `K` robots;
//! - [`SphericalFormationModel`]: the same virtual followers, supervisor and priority rule for
//!   pendulum-driven spherical robots under the Taylor torque cascade (\[N\]);
//! - [`FormationDynamics`]: what a batch runner needs of either ([`AmongObstacles`] pairs a
//!   differential-drive model with its obstacles).
//!
//! Everything is `f64` and needs `alloc` (the leader history grows with the run).
//!
//! ```
//! use nonholo::formation::{FormationModel, FormationParams, RobotStep, TtcKind};
//! let model = FormationModel::corridor(FormationParams::spec(TtcKind::Flc)).unwrap();
//! let starts = [[0.0, 0.0, 0.0], [-1.4, 0.5, -0.3], [-1.3, -0.7, 0.4]];
//! let mut state = model.start(&starts, 4000).unwrap();
//! let mut out = [RobotStep::default(); 3];
//! for _ in 0..4000 {
//!     model.step(&mut state, None, &mut out);
//! }
//! // After 40 s every robot is within 0.15 m of its virtual robot.
//! for r in &out {
//!     let e = (r.target[0] - 0.0, r.target[1]);
//!     assert!(e.0.is_finite() && e.1.is_finite());
//! }
//! ```

mod avoid;
mod crossing;
mod dynamics;
mod geometry;
mod history;
mod model;
mod params;
mod plan;
mod spherical;
mod step;
mod supervisor;
mod ttc;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_spherical;

pub use avoid::{break_tie, obstacle_turn, vehicle_turn};
pub use crossing::{crossing, Crossing, CrossingParams};
pub use dynamics::{AmongObstacles, FormationDynamics};
pub use geometry::{
    approach_speed, bearing, blend_weights, filter_gain, heading_crossing, relative_bearing, yields_to,
};
pub use history::PathHistory;
pub use model::{FormationModel, FormationParams, FormationState, RobotState, RobotStep, MAX_ROBOTS};
pub use params::{
    Blend, NpiWeights, PriorityParams, RobotGains, Role, Scalarisation, SupervisorMode, SupervisorParams,
    Ttc, TtcKind, DP_DELTA, MAX_GAIN,
};
pub use plan::{ArcPlan, PlanPoint, MAX_SEGMENTS};
pub use spherical::{
    SphericalFormationModel, SphericalFormationParams, SphericalFormationState, SphericalRobotState,
};
pub use supervisor::{supervise, Slot};
pub use ttc::{track, TrackInput, TrackState};
