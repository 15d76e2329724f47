//! What a formation run records: [`FormationTrajectory`] (per-step arrays, optional) and
//! [`RobotMetrics`] (accumulated while running, so a batch that records nothing still has its
//! metrics).

use nonholo::formation::{RobotStep, Slot};

/// How much of a run is kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Record {
    /// Every step's arrays (poses, targets, wheels, weights, flags, `p`, `q`, clearances).
    #[default]
    Full,
    /// The final poses and the metrics only (large batches).
    Final,
}

/// Metric settings (formation §15).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FormationMetricSettings {
    /// Start of the settled window \[s\] (10).
    pub settle_time: f64,
    /// Start of the control-noise window \[s\] (5).
    pub noise_time: f64,
}

impl Default for FormationMetricSettings {
    fn default() -> Self {
        Self { settle_time: 10.0, noise_time: 5.0 }
    }
}

/// One robot's metrics over a run (formation §15, §17, §18).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotMetrics {
    /// Mean of `e_x² + e_y²` over every step (the report's "average tracking error") \[m²\].
    pub mse: f64,
    /// Mean of `e_x²` \[m²\].
    pub mse_x: f64,
    /// Mean of `e_y²` \[m²\].
    pub mse_y: f64,
    /// The same mean over `t ≥ settle_time` \[m²\] (NaN when the run is shorter).
    pub mse_settled: f64,
    /// Max `‖e‖` over `t ≥ settle_time` \[m\].
    pub max_error_settled: f64,
    /// Minimum clearance to another robot, `‖p_i − p_j‖ − 2b` \[m\] (`∞` alone).
    pub min_robot_clearance: f64,
    /// Minimum clearance to an enlarged obstacle (signed distance of the robot disc) \[m\]
    /// (`∞` without obstacles).
    pub min_obstacle_clearance: f64,
    /// Max `|ω|` of the saturated command [rad/s].
    pub max_command: f64,
    /// Max `|ω|` of the filtered wheels [rad/s].
    pub max_wheel: f64,
    /// RMS of `Δω_f / T_s` over `t ≥ noise_time` [rad/s²] (\[N\] control noise).
    pub noise: f64,
    /// Steps stopped by the priority rule.
    pub stopped_steps: u64,
    /// Longest stop \[s\].
    pub longest_stop: f64,
    /// Steps with a saturated wheel.
    pub saturated_steps: u64,
}

/// The running sums behind [`RobotMetrics`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct MetricSums {
    n: u64,
    ex2: f64,
    ey2: f64,
    n_settled: u64,
    e2_settled: f64,
    max_settled: f64,
    min_robot: Option<f64>,
    min_obstacle: Option<f64>,
    max_command: f64,
    max_wheel: f64,
    n_noise: u64,
    noise2: f64,
    stopped: u64,
    run: u64,
    longest: u64,
    saturated: u64,
}

impl MetricSums {
    /// Adds one step: the pose the robot had at the step, what it did, its clearances, the
    /// previous filtered wheels.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn add(
        &mut self,
        settings: &FormationMetricSettings,
        t: f64,
        dt: f64,
        pose: [f64; 3],
        step: &RobotStep,
        prev_wheels: [f64; 2],
        robot_clearance: f64,
        obstacle_clearance: f64,
    ) {
        let (ex, ey) = (step.target[0] - pose[0], step.target[1] - pose[1]);
        self.n += 1;
        self.ex2 += ex * ex;
        self.ey2 += ey * ey;
        if t >= settings.settle_time - 1e-9 {
            self.n_settled += 1;
            self.e2_settled += ex * ex + ey * ey;
            // Coordinates are bounded (starts ≤ 1e9): no overflow, so no `hypot`.
            self.max_settled = self.max_settled.max((ex * ex + ey * ey).sqrt());
        }
        self.clearances(robot_clearance, obstacle_clearance);
        for j in 0..2 {
            self.max_command = self.max_command.max(step.command[j].abs());
            self.max_wheel = self.max_wheel.max(step.wheels[j].abs());
        }
        if t >= settings.noise_time - 1e-9 {
            for (w, prev) in step.wheels.iter().zip(prev_wheels) {
                let rate = (w - prev) / dt;
                self.noise2 += rate * rate;
            }
            self.n_noise += 2;
        }
        if step.stopped {
            self.stopped += 1;
            self.run += 1;
            self.longest = self.longest.max(self.run);
        } else {
            self.run = 0;
        }
        self.saturated += u64::from(step.saturated);
    }

    /// Adds the clearances of a pose (every step's start, and the final pose).
    pub(crate) fn clearances(&mut self, robot: f64, obstacle: f64) {
        self.min_robot = Some(self.min_robot.map_or(robot, |m| m.min(robot)));
        self.min_obstacle = Some(self.min_obstacle.map_or(obstacle, |m| m.min(obstacle)));
    }

    /// The metrics.
    pub(crate) fn finish(&self, dt: f64) -> RobotMetrics {
        let n = self.n.max(1) as f64;
        let mean = |s: f64, k: u64| if k == 0 { f64::NAN } else { s / k as f64 };
        RobotMetrics {
            mse: (self.ex2 + self.ey2) / n,
            mse_x: self.ex2 / n,
            mse_y: self.ey2 / n,
            mse_settled: mean(self.e2_settled, self.n_settled),
            max_error_settled: if self.n_settled == 0 { f64::NAN } else { self.max_settled },
            min_robot_clearance: self.min_robot.unwrap_or(f64::INFINITY),
            min_obstacle_clearance: self.min_obstacle.unwrap_or(f64::INFINITY),
            max_command: self.max_command,
            max_wheel: self.max_wheel,
            noise: mean(self.noise2, self.n_noise).sqrt(),
            stopped_steps: self.stopped,
            longest_stop: self.longest as f64 * dt,
            saturated_steps: self.saturated,
        }
    }
}

/// A follower's convoy window: when `|q| < |q⁰|` began and ended, and the part with
/// `|q| ≤ 0.01` \[s\] (`end` is the last step inside; `None` while never).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ConvoyWindow {
    /// First and last time with `|q| < |q⁰|`.
    pub narrowed: Option<(f64, f64)>,
    /// First and last time with `|q| ≤ 0.01`.
    pub closed: Option<(f64, f64)>,
    /// The largest `p` \[m\].
    pub max_p: f64,
    /// Steps in the convoy mode.
    pub convoy_steps: u64,
}

impl ConvoyWindow {
    /// Adds one step's slot.
    pub(crate) fn add(&mut self, t: f64, slot: &Slot) {
        let widen = |w: &mut Option<(f64, f64)>| *w = Some(w.map_or((t, t), |(a, _)| (a, t)));
        if slot.q.abs() < slot.q0.abs() - 1e-12 {
            widen(&mut self.narrowed);
        }
        if slot.q.abs() <= 0.01 && slot.q0.abs() > 0.01 {
            widen(&mut self.closed);
        }
        self.max_p = self.max_p.max(slot.p);
        self.convoy_steps += u64::from(slot.convoy);
    }
}

/// A batch of `N` formations of `K` robots over `T` steps. Arrays are flat, C order:
/// per-step ones `(T, N, K, ·)`, poses `(T + 1, N, K, 3)`, follower ones `(T, N, K − 1)`.
/// With [`Record::Final`] only `pose` (then `(1, N, K, 3)`: the final poses), `metrics` and
/// `convoy` are filled.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FormationTrajectory {
    /// Steps `T`.
    pub steps: usize,
    /// Formations `N`.
    pub n: usize,
    /// Robots per formation `K`.
    pub k: usize,
    /// The period \[s\].
    pub dt: f64,
    /// Spherical robots: then `command` holds the torques `[τ_β, τ_φ]`, `wheels` the rolling
    /// rates `[β̇, φ̇]`, `weights` `(1, |F_O|/η_O, |F_V|/η_V)` and the poses' θ is the
    /// direction of travel ([`nonholo::formation::RobotStep`]).
    pub spherical: bool,
    /// Poses `(T + 1, N, K, 3)`.
    pub pose: Vec<f64>,
    /// Virtual robots `(T, N, K, 3)`.
    pub target: Vec<f64>,
    /// Saturated commands `[ω_R, ω_L]` `(T, N, K, 2)`.
    pub command: Vec<f64>,
    /// Filtered wheel speeds `(T, N, K, 2)`.
    pub wheels: Vec<f64>,
    /// CC weights `(T, N, K, 3)`.
    pub weights: Vec<f64>,
    /// Flags `(T, N, K)`: bit 0 stopped, bit 1 saturated, bit 2 the crossing rule acted.
    pub flags: Vec<u8>,
    /// Clearance to the nearest other robot at each step's start `(T + 1, N, K)`.
    pub robot_clearance: Vec<f64>,
    /// Clearance to the nearest enlarged obstacle at each step's start `(T + 1, N, K)`.
    pub obstacle_clearance: Vec<f64>,
    /// Followers' `p` `(T, N, K − 1)`.
    pub p: Vec<f64>,
    /// Followers' `q` `(T, N, K − 1)`.
    pub q: Vec<f64>,
    /// Followers' convoy flag `(T, N, K − 1)`.
    pub convoy: Vec<u8>,
    /// Metrics per robot `(N, K)`.
    pub metrics: Vec<RobotMetrics>,
    /// Convoy windows per follower `(N, K − 1)`.
    pub windows: Vec<ConvoyWindow>,
}

impl FormationTrajectory {
    /// The times of the poses, `k·dt` for `k = 0..=T`.
    pub fn times(&self) -> Vec<f64> {
        (0..=self.steps).map(|k| k as f64 * self.dt).collect()
    }
}
