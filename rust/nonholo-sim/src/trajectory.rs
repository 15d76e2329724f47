//! The recorded outcome of a rollout, in the array conventions of `DESIGN.md`.

/// A recorded rollout of `n_envs` environments over `steps` steps, every `stride`-th step kept.
///
/// Flat, C-order buffers (batch-first inside each time slice):
/// `t (T+1)`, `x (T+1, N, nx)`, `u (T, N, nu)`, `status (T, N)`, `mode (T, N)`, `err (T+1, N, 2)` where
/// `T` is the number of recorded steps. `err` is the tracking error `r(t) − p` of the point each
/// controller tracks ([`nonholo::control::Controller::tracked_point`]); `reference (T+1, 2)` is the
/// reference position. Input `u[k]` is the one applied over `[t[k], t[k+1])`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Number of environments `N`.
    pub n_envs: usize,
    /// State dimension.
    pub nx: usize,
    /// Input dimension.
    pub nu: usize,
    /// Sample period between recorded entries [s] (`dt · stride`).
    pub dt: f64,
    /// Times, `T + 1` entries.
    pub t: Vec<f64>,
    /// States, `(T+1) · N · nx`.
    pub x: Vec<f64>,
    /// Inputs, `T · N · nu`.
    pub u: Vec<f64>,
    /// Control status codes ([`nonholo::control::ControlStatus`]), `T · N`.
    pub status: Vec<u8>,
    /// Controller branch codes ([`nonholo::control::Controller::mode`], e.g. a supervisor's
    /// TRACK/AVOID), `T · N`; all 0 for single-law controllers.
    pub mode: Vec<u8>,
    /// Tracking errors `r − p`, `(T+1) · N · 2`.
    pub err: Vec<f64>,
    /// Reference positions, `(T+1) · 2`.
    pub reference: Vec<f64>,
    /// State component names (from the plant's [`nonholo::models::ModelInfo`]).
    pub state_names: Vec<String>,
    /// Input component names (e.g. `v`, `omega`), used for metric keys.
    pub input_names: Vec<String>,
    /// Collision monitoring, when the simulation had obstacles.
    pub contacts: Option<Contacts>,
    /// Environments halted by the simulator: `(env, step, reason)`.
    pub halts: Vec<Halt>,
}

/// What the collision monitor saw during a rollout (the robot is a disc of `robot_radius`; every
/// simulated step is checked, not only the recorded ones).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Contacts {
    /// Robot disc radius \[m\].
    pub robot_radius: f64,
    /// Clearance (signed distance to the nearest obstacle) at each recorded sample, `(T+1) · N`.
    pub clearance: Vec<f64>,
    /// Per environment: smallest clearance over every step \[m\].
    pub min_clearance: Vec<f64>,
    /// Per environment: number of contact onsets.
    pub collisions: Vec<u32>,
    /// Per environment: time in contact (steps with clearance ≤ 0, times `dt`) \[s\].
    pub time_in_collision: Vec<f64>,
    /// Contact onsets, by environment then time.
    pub events: Vec<crate::collision::CollisionEvent>,
}

/// Why and when the simulator halted an environment.
#[derive(Debug, Clone, PartialEq)]
pub struct Halt {
    /// Environment index.
    pub env: usize,
    /// Simulation step at which it halted.
    pub step: usize,
    /// The error's message.
    pub reason: String,
}

impl Trajectory {
    /// Number of recorded steps `T` (the length of `u` along time).
    pub fn steps(&self) -> usize {
        self.t.len().saturating_sub(1)
    }

    /// One environment's series of component `i` of the state, `T + 1` values.
    pub fn state_series(&self, env: usize, i: usize) -> Vec<f64> {
        (0..self.t.len()).map(|k| self.x[(k * self.n_envs + env) * self.nx + i]).collect()
    }

    /// One environment's series of input component `i`, `T` values.
    pub fn input_series(&self, env: usize, i: usize) -> Vec<f64> {
        (0..self.steps()).map(|k| self.u[(k * self.n_envs + env) * self.nu + i]).collect()
    }

    /// One environment's tracking-error component (`0` = e_x, `1` = e_y), `T + 1` values.
    pub fn error_series(&self, env: usize, axis: usize) -> Vec<f64> {
        (0..self.t.len()).map(|k| self.err[(k * self.n_envs + env) * 2 + axis]).collect()
    }
}
