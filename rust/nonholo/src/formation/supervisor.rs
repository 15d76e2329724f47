//! The formation supervisor (formation §5): switches followers between the nominal formation
//! and a convoy behind the leader when their virtual robots would collide with an obstacle.

use alloc::vec::Vec;

use super::history::PathHistory;
use super::params::{SupervisorMode, SupervisorParams};
use crate::obstacles::ObstacleField;

/// A follower's formation slot: its nominal offsets, its current ones, and its mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slot {
    /// Nominal `p⁰` \[m\] (≥ 0: behind the leader along its path).
    pub p0: f64,
    /// Nominal `q⁰` \[m\] (> 0: left of the path).
    pub q0: f64,
    /// Current `p` \[m\].
    pub p: f64,
    /// Current `q` \[m\].
    pub q: f64,
    /// In the convoy (`true`) or the formation.
    pub convoy: bool,
}

impl Slot {
    /// A slot at its nominal offsets, in formation.
    pub fn new(p0: f64, q0: f64) -> Self {
        Self { p0, q0, p: p0, q: q0, convoy: false }
    }
}

/// Where the supervisor tests virtual robots: the leader's history, the obstacles at time `t`
/// and the robot disc radius.
struct Probe<'a> {
    history: &'a PathHistory,
    field: &'a ObstacleField,
    radius: f64,
    t: f64,
}

impl Probe<'_> {
    /// True when the virtual robot at offsets `(p, q)`, sampled at `samples` points of arc
    /// `σ ∈ [0, span]` ahead of it, comes within `margin` of an obstacle.
    fn blocked(&self, (p, q): (f64, f64), span: f64, samples: usize, margin: f64) -> bool {
        (0..samples).any(|j| {
            let sigma = if samples > 1 { span * j as f64 / (samples - 1) as f64 } else { 0.0 };
            let [x, y, _] = self.history.virtual_pose(p, q, sigma);
            self.field.signed_distance(&crate::math::Vector2::new(x, y), self.radius, self.t) < margin
        })
    }
}

/// One supervisor step (formation §5) over the followers' `slots` at time `t`, after
/// `dt` seconds.
///
/// - Entry: a follower in formation whose virtual robot with its lateral offset restored,
///   `(p, q⁰)`, collides (margin `m_in`; improved mode: sampled over `σ ∈ [0, min(L_in, p)]`)
///   joins the convoy (`q → 0`).
/// - Exit: a follower in the convoy returns when `(p, q⁰)` and `(p⁰, q⁰)` are both free by
///   `m_out` (improved mode: over the whole known future `σ ∈ [0, p]`).
/// - Convoy order: by index; the `k`-th member's target is `p⁰_(1) + (k − 1)Δp`.
/// - Report mode applies the targets at once; improved mode moves `q` and `p` towards them at
///   at most `q_rate`, `p_rate`.
#[allow(clippy::too_many_arguments)]
pub fn supervise(
    params: &SupervisorParams,
    slots: &mut [Slot],
    history: &PathHistory,
    obstacles: Option<&ObstacleField>,
    radius: f64,
    t: f64,
    dt: f64,
    order: &mut Vec<usize>,
) {
    let improved = params.mode == SupervisorMode::Improved;
    if let Some(field) = obstacles.filter(|f| !f.is_empty()) {
        let probe = Probe { history, field, radius, t };
        for slot in slots.iter_mut() {
            if !slot.convoy {
                let span = if improved { params.lookahead.min(slot.p) } else { 0.0 };
                let n = if improved { params.entry_samples } else { 1 };
                slot.convoy = probe.blocked((slot.p, slot.q0), span, n, params.margin_in);
            } else {
                let n = if improved { params.exit_samples } else { 1 };
                let free = |p: f64| {
                    let span = if improved { p } else { 0.0 };
                    !probe.blocked((p, slot.q0), span, n, params.margin_out)
                };
                if free(slot.p) && free(slot.p0) {
                    slot.convoy = false;
                }
            }
        }
    }
    order.clear();
    order.extend((0..slots.len()).filter(|&i| slots[i].convoy));
    let head = order.first().map(|&i| slots[i].p0);
    for (i, slot) in slots.iter_mut().enumerate() {
        let (p_target, q_target) = if slot.convoy {
            let rank = order.iter().position(|&j| j == i).unwrap_or(0) as f64;
            (head.unwrap_or(slot.p0) + rank * params.spacing, 0.0)
        } else {
            (slot.p0, slot.q0)
        };
        if improved {
            slot.p = approach(slot.p, p_target, params.p_rate * dt);
            slot.q = approach(slot.q, q_target, params.q_rate * dt);
        } else {
            slot.p = p_target;
            slot.q = q_target;
        }
    }
}

/// `from` moved towards `to` by at most `step`.
fn approach(from: f64, to: f64, step: f64) -> f64 {
    from + (to - from).clamp(-step, step)
}
