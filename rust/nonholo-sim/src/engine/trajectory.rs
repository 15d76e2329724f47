//! The recorded outcome of a rollout, in the array conventions of `DESIGN.md`.

/// A recorded rollout of `n_envs` environments of `n_agents` agents each over `steps` steps,
/// every `stride`-th step kept.
///
/// Flat, C-order buffers with the robots batch-first inside each time slice, a robot being
/// `(env, agent)` at index `env · n_agents + agent` (so with one agent the robot is the
/// environment): `t (T+1)`, `x (T+1, N·K, nx)`, `u (T, N·K, nu)`, `status (T, N·K)`,
/// `mode (T, N·K)`, `err (T+1, N·K, 2)` where `T` is the number of recorded steps. `err` is the
/// tracking error `r(t) − p` of the point each controller tracks
/// ([`nonholo::control::Controller::tracked_point`]) against its own reference; `reference` is
/// `(T+1, 2)` when every robot tracks the same reference, else `(T+1, N·K, 2)`
/// ([`Trajectory::per_robot_reference`]). Input `u[k]` is the one applied over
/// `[t[k], t[k+1])`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Number of environments `N`.
    pub n_envs: usize,
    /// Agents per environment `K` (≥ 1).
    pub n_agents: usize,
    /// State dimension.
    pub nx: usize,
    /// Input dimension.
    pub nu: usize,
    /// Sample period between recorded entries \[s\] (`dt · stride`).
    pub dt: f64,
    /// Times, `T + 1` entries.
    pub t: Vec<f64>,
    /// States, `(T+1) · N·K · nx`.
    pub x: Vec<f64>,
    /// Inputs, `T · N·K · nu`.
    pub u: Vec<f64>,
    /// Control status codes ([`nonholo::control::ControlStatus`]), `T · N·K`.
    pub status: Vec<u8>,
    /// Controller branch codes ([`nonholo::control::Controller::mode`], e.g. a supervisor's
    /// TRACK/AVOID), `T · N·K`; all 0 for single-law controllers.
    pub mode: Vec<u8>,
    /// Tracking errors `r − p`, `(T+1) · N·K · 2`.
    pub err: Vec<f64>,
    /// Reference positions, `(T+1) · 2`, or `(T+1) · N·K · 2` when
    /// [`Trajectory::per_robot_reference`].
    pub reference: Vec<f64>,
    /// True when the robots track different references (per-agent references or
    /// per-environment shifts), so `reference` holds one position per robot.
    pub per_robot_reference: bool,
    /// State component names (from the plant's [`nonholo::models::ModelInfo`]).
    pub state_names: Vec<String>,
    /// Their units.
    pub state_units: Vec<String>,
    /// Input component names (e.g. `v`, `omega`), used for metric keys.
    pub input_names: Vec<String>,
    /// Their units.
    pub input_units: Vec<String>,
    /// Collision monitoring against the obstacles, when the simulation had obstacles.
    pub contacts: Option<Contacts>,
    /// Collision monitoring between the agents of each environment, when they are several.
    pub robot_contacts: Option<Contacts>,
    /// Robots halted by the simulator: `(env, agent, step, reason)`.
    pub halts: Vec<Halt>,
}

/// What a collision monitor saw during a rollout (the robot is a disc of `robot_radius`; every
/// simulated step is checked, not only the recorded ones). Per robot `(env, agent)`, at index
/// `env · n_agents + agent`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Contacts {
    /// Robot disc radius \[m\].
    pub robot_radius: f64,
    /// Clearance (signed distance to the nearest obstacle, or to the nearest other robot's
    /// disc) at each recorded sample, `(T+1) · N·K`.
    pub clearance: Vec<f64>,
    /// Per robot: smallest clearance over every step \[m\].
    pub min_clearance: Vec<f64>,
    /// Per robot: number of contact onsets.
    pub collisions: Vec<u32>,
    /// Per robot: time in contact (steps with clearance ≤ 0, times `dt`) \[s\].
    pub time_in_collision: Vec<f64>,
    /// Contact onsets, by robot then time.
    pub events: Vec<super::monitor::CollisionEvent>,
}

/// Why and when the simulator halted a robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Halt {
    /// Environment index.
    pub env: usize,
    /// Agent index in the environment.
    pub agent: usize,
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

    /// Number of robots `N · K`.
    pub fn n_robots(&self) -> usize {
        self.n_envs * self.n_agents
    }

    /// The robot index of agent `agent` of environment `env`.
    pub fn robot(&self, env: usize, agent: usize) -> usize {
        env * self.n_agents + agent
    }

    /// One robot's series of component `i` of the state, `T + 1` values.
    pub fn state_series(&self, robot: usize, i: usize) -> Vec<f64> {
        let n = self.n_robots();
        (0..self.t.len()).map(|k| self.x[(k * n + robot) * self.nx + i]).collect()
    }

    /// One robot's series of input component `i`, `T` values.
    pub fn input_series(&self, robot: usize, i: usize) -> Vec<f64> {
        let n = self.n_robots();
        (0..self.steps()).map(|k| self.u[(k * n + robot) * self.nu + i]).collect()
    }

    /// One robot's tracking-error component (`0` = e_x, `1` = e_y), `T + 1` values.
    pub fn error_series(&self, robot: usize, axis: usize) -> Vec<f64> {
        let n = self.n_robots();
        (0..self.t.len()).map(|k| self.err[(k * n + robot) * 2 + axis]).collect()
    }
}
