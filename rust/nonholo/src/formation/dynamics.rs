//! [`FormationDynamics`]: what a simulator needs of a kind of formation (the differential-drive
//! formation of the spec, the spherical-robot formation), so one batch runner, one record and
//! one set of metrics serve both.

use super::model::{FormationModel, FormationState, RobotStep};
use super::plan::PlanPoint;
use super::supervisor::Slot;
use crate::error::Result;
use crate::obstacles::ObstacleField;
use crate::reference::Reference;

/// A formation of `K` robots advanced one period at a time among the obstacles it was built
/// with. Robots are seen as poses `(x, y, θ)` (θ: the heading, or the direction of travel for
/// robots without one) with two actuator values each.
pub trait FormationDynamics {
    /// One formation's state.
    type State;

    /// Robots per formation `K`.
    fn robots(&self) -> usize;

    /// The period `T_s` \[s\].
    fn dt(&self) -> f64;

    /// The robots' collision radius \[m\].
    fn radius(&self) -> f64;

    /// The time of step `k` \[s\].
    #[inline]
    fn time(&self, k: u64) -> f64 {
        k as f64 * self.dt()
    }

    /// A formation at the start poses `starts` (leader first) with room for `steps` steps.
    ///
    /// # Errors
    /// [`crate::error::Error::InvalidParameter`] for the wrong number of poses,
    /// [`crate::error::Error::NonFinite`] for a non-finite one.
    fn start(&self, starts: &[[f64; 3]], steps: usize) -> Result<Self::State>;

    /// The step index `k` of `state` (the steps it has taken).
    fn step_index(&self, state: &Self::State) -> u64;

    /// The leader's plan at step `k` (the same for every formation of a batch).
    fn plan_point(&self, k: u64) -> PlanPoint;

    /// Advances `state` one period, the leader tracking `plan` (this model's
    /// [`FormationDynamics::plan_point`] at the state's step), and writes each robot's
    /// [`RobotStep`] into `out`.
    fn step_planned(&self, state: &mut Self::State, plan: &PlanPoint, out: &mut [RobotStep]);

    /// [`FormationDynamics::step_planned`] of `W` formations at the same step (`states`),
    /// robot `i` of formation `l` written to `out[l·K + i]`; each formation's result is the one
    /// it gets alone. The default steps them one by one; a model with a lane step overrides it.
    ///
    /// # Panics
    /// When `states` does not hold `W` formations or `out` `W·K` entries.
    #[inline]
    fn step_group<const W: usize>(
        &self,
        states: &mut [Self::State],
        plan: &PlanPoint,
        out: &mut [RobotStep],
    ) {
        assert!(states.len() == W, "W formations");
        let k = self.robots();
        for (state, out) in states.iter_mut().zip(out.chunks_exact_mut(k)) {
            self.step_planned(state, plan, out);
        }
    }

    /// Advances `state` one period and writes each robot's [`RobotStep`] into `out`.
    #[inline]
    fn step(&self, state: &mut Self::State, out: &mut [RobotStep]) {
        let plan = self.plan_point(self.step_index(state));
        self.step_planned(state, &plan, out);
    }

    /// Robot `i`'s pose `(x, y, θ)`.
    fn pose(&self, state: &Self::State, i: usize) -> [f64; 3];

    /// Robot `i`'s two actuator values (the filtered wheel speeds `[ω_R, ω_L]` of a
    /// differential drive; the rolling rates `[β̇, φ̇]` of a spherical robot).
    fn actuators(&self, state: &Self::State, i: usize) -> [f64; 2];

    /// The followers' formation slots.
    fn slots<'s>(&self, state: &'s Self::State) -> &'s [Slot];
}

/// A differential-drive [`FormationModel`] among an obstacle field: its
/// [`FormationDynamics`].
#[derive(Debug, Clone, Copy)]
pub struct AmongObstacles<'a, R = super::plan::ArcPlan> {
    /// The model.
    pub model: &'a FormationModel<R>,
    /// The obstacles (queried at each step's time).
    pub field: &'a ObstacleField,
}

impl<R: Reference<f64>> FormationDynamics for AmongObstacles<'_, R> {
    type State = FormationState;

    fn robots(&self) -> usize {
        self.model.params().len()
    }

    fn dt(&self) -> f64 {
        self.model.params().dt
    }

    fn radius(&self) -> f64 {
        self.model.params().half_width
    }

    fn start(&self, starts: &[[f64; 3]], steps: usize) -> Result<FormationState> {
        self.model.start(starts, steps)
    }

    fn step_index(&self, state: &FormationState) -> u64 {
        state.step
    }

    fn plan_point(&self, k: u64) -> PlanPoint {
        PlanPoint::of(self.model.plan(), self.model.time(k))
    }

    #[inline]
    fn step_planned(&self, state: &mut FormationState, plan: &PlanPoint, out: &mut [RobotStep]) {
        self.model.step_planned(state, Some(self.field), plan, out);
    }

    #[inline(always)]
    fn step_group<const W: usize>(
        &self,
        states: &mut [FormationState],
        plan: &PlanPoint,
        out: &mut [RobotStep],
    ) {
        self.model.step_lanes::<W>(states, Some(self.field), plan, out);
    }

    #[inline]
    fn pose(&self, state: &FormationState, i: usize) -> [f64; 3] {
        state.robots[i].pose
    }

    #[inline]
    fn actuators(&self, state: &FormationState, i: usize) -> [f64; 2] {
        state.robots[i].wheels
    }

    fn slots<'s>(&self, state: &'s FormationState) -> &'s [Slot] {
        &state.slots
    }
}
