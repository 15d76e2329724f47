//! Nonlinear MPC with obstacle constraints: sequential quadratic programming over clarabel QPs
//! (`docs/nmpc.md`).
//!
//! Per control step: warm start (the previous plan shifted by the steps since it was computed,
//! rolled out from the measured state; a cold start follows the reference inputs), then up to
//! [`NmpcSettings::max_sqp_iter`] Gauss–Newton SQP iterations. Each linearises the RK4
//! prediction at the iterate ([`rk4_linearized`], multiple shooting) and every stage's nearest
//! obstacles at the stage's predicted position and time (signed distance and outward normal
//! from [`ObstacleField::contact`], so circles, boxes, capsules and polygons, static or moving
//! along their known motion), updates the one QP ([`ocp`]) in place and solves it. The obstacle
//! constraints are soft with an exact L1 penalty, so every QP is feasible.

mod model;
mod ocp;
mod settings;
#[cfg(test)]
mod tests;

pub use model::{rk4_linearized, NmpcModel};
pub use settings::{NmpcSettings, MAX_HORIZON, MAX_OBSTACLES_PER_STAGE};

use crate::linalg::SVector;
use crate::qp::QpStatus;
use nonholo::control::{Command, Context, ControlStatus, Controller};
use nonholo::error::Result;
use nonholo::math::{all_finite, wrap_angle, Vector2};
use nonholo::obstacles::ObstacleField;
use nonholo::reference::Reference;
use ocp::{Layout, OcpQp, QpOptions};
use std::time::Instant;

/// A slack above this [m] means the plan violates an obstacle constraint (reported as
/// [`NmpcStatus::Softened`]).
pub const SLACK_TOL: f64 = 1e-4;

/// How the last [`Nmpc`] step ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NmpcStatus {
    /// No step yet.
    #[default]
    Unsolved,
    /// The SQP converged: the last iteration changed no input by more than
    /// [`NmpcSettings::sqp_tol`].
    Solved,
    /// The iteration or time budget ended the SQP first; the last QP's plan is used (the normal
    /// outcome of a real-time iteration).
    Budget,
    /// The plan needs a slack above [`SLACK_TOL`]: no input keeps every constraint of the
    /// linearised problem (e.g. the robot starts inside an obstacle's margin). The soft plan is
    /// used: it moves out of the violation as fast as the L1 penalty allows.
    Softened,
    /// The first QP failed (or hit clarabel's limits): the previous plan, shifted, is used.
    FallbackPlan,
    /// The first QP failed and there is no previous plan (or the state is not finite): the
    /// zero input, clipped into the box, is used (braking for the unicycle).
    Braking,
}

impl NmpcStatus {
    /// The [`ControlStatus`] a command with this outcome carries.
    pub fn control_status(self, qp: QpStatus) -> ControlStatus {
        match self {
            Self::Solved | Self::Budget | Self::Unsolved => ControlStatus::Ok,
            Self::Softened => ControlStatus::Infeasible,
            Self::FallbackPlan | Self::Braking => {
                if qp == QpStatus::MaxIterations {
                    ControlStatus::SolverMaxIter
                } else {
                    ControlStatus::Fallback
                }
            }
        }
    }
}

/// What the last [`Nmpc`] step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NmpcInfo {
    /// How the step ended.
    pub status: NmpcStatus,
    /// The last QP's outcome.
    pub qp_status: QpStatus,
    /// SQP iterations run (QPs solved).
    pub sqp_iterations: u32,
    /// clarabel iterations, summed over the QPs.
    pub qp_iterations: u32,
    /// The largest slack of the plan [m] (0 when every constraint holds).
    pub max_slack: f64,
    /// The largest input change of the last SQP iteration.
    pub step: f64,
    /// Wall time of the step [ns].
    pub solve_time_ns: u64,
}

/// [`Controller::mode`] code: the command comes from the QP plan.
pub const MODE_PLAN: u8 = 0;
/// [`Controller::mode`] code: the fallback command.
pub const MODE_FALLBACK: u8 = 1;

/// Nonlinear MPC of a [`NmpcModel`] with soft obstacle constraints (module docs):
///
/// $$\min \sum_{k=0}^{N-1}\|x_{k+1}-x_{r}(t_{k+1})\|^2_{Q_k} + \|u_k-u_r(t_k)\|^2_R + \rho\,\mathbf 1^\top s
///   \ \text{s.t.}\ x_0 = x,\ x_{k+1} = F_{\Delta t}(x_k, u_k),\ u_{\min}\le u_k\le u_{\max},
///   \ d_j(p_{k+1}, t_{k+1}) \ge \text{margin}_{k+1} - s_{kj},\ s\ge 0,$$
///
/// `F_Δt` the RK4 step, `Q_{N−1} = P`, `d_j` the signed distance of the robot's disc to obstacle
/// `j`, `margin_k = margin + margin_growth · kΔt`.
///
/// The QP is built once in [`Nmpc::new`]; [`Nmpc::step`] updates it in place and allocates
/// nothing in this crate.
///
/// ```
/// use nonholo::models::Unicycle;
/// use nonholo::obstacles::{Obstacle, ObstacleField, Shape};
/// use nonholo::reference::Waypoints;
/// use nonholo_mpc::nmpc::{Nmpc, NmpcSettings, NmpcStatus};
/// use nonholo_mpc::linalg::Vector3;
/// // A straight path at 0.4 m/s with a disc just beside it.
/// let path = Waypoints::new(&[[0.0, 0.0], [8.0, 0.0]], &[0.0, 20.0], false).unwrap();
/// let field = ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 0.3 }, [1.0, 0.2])]).unwrap();
/// let mut mpc = Nmpc::new(Unicycle::default(), NmpcSettings::default()).unwrap();
/// let u = mpc.step(0.0, &Vector3::new(0.0, 0.0, 0.0), &path, Some(&field));
/// assert!(u[0] <= 1.0 && u[1].abs() <= 2.0);
/// assert_ne!(mpc.info().status, NmpcStatus::Braking);
/// // Every predicted disc keeps the 0.1 m margin.
/// let (states, _) = mpc.plan();
/// for (k, x) in states.iter().enumerate().skip(1) {
///     let d = field.signed_distance(&[x[0], x[1]].into(), 0.2, k as f64 * 0.05);
///     assert!(d > 0.1 - 1e-3, "stage {k}: {d}");
/// }
/// ```
pub struct Nmpc<M, const NX: usize, const NU: usize> {
    model: M,
    settings: NmpcSettings,
    qp: OcpQp,
    /// The iterate: `x_0 … x_N` and `u_0 … u_{N−1}`.
    xs: Vec<SVector<f64, NX>>,
    us: Vec<SVector<f64, NU>>,
    /// Reference states at `t_1 … t_N` and inputs at `t_0 … t_{N−1}`.
    x_ref: Vec<SVector<f64, NX>>,
    u_ref: Vec<SVector<f64, NU>>,
    has_plan: bool,
    plan_time: f64,
    u_prev: Option<SVector<f64, NU>>,
    info: NmpcInfo,
    mode: u8,
}

impl<M: NmpcModel<NX, NU>, const NX: usize, const NU: usize> Nmpc<M, NX, NU> {
    /// The controller of `model` with `settings`, its QP built once.
    ///
    /// # Errors
    /// [`NmpcSettings::validate`]'s; [`nonholo::error::Error::InvalidParameter`] when clarabel
    /// refuses the QP.
    pub fn new(model: M, settings: NmpcSettings) -> Result<Self> {
        settings.validate(NX, NU)?;
        let n = settings.horizon;
        let layout = Layout {
            nx: NX,
            nu: NU,
            horizon: n,
            slots: settings.max_obstacles,
            du_rows: settings.du_max.is_some(),
        };
        let opts = QpOptions {
            max_iter: settings.qp_max_iter,
            tol: settings.qp_tol,
            time_limit: settings.time_limit,
        };
        let qp = OcpQp::new(
            layout,
            (&settings.r, &settings.q, &settings.p),
            (&settings.u_min, &settings.u_max),
            settings.du_max.as_deref(),
            settings.slack_weight,
            model.position(),
            opts,
        )?;
        Ok(Self {
            model,
            qp,
            xs: vec![SVector::zeros(); n + 1],
            us: vec![SVector::zeros(); n],
            x_ref: vec![SVector::zeros(); n],
            u_ref: vec![SVector::zeros(); n],
            has_plan: false,
            plan_time: 0.0,
            u_prev: None,
            info: NmpcInfo::default(),
            mode: MODE_PLAN,
            settings,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &NmpcSettings {
        &self.settings
    }

    /// The prediction model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// What the last step did.
    pub fn info(&self) -> NmpcInfo {
        self.info
    }

    /// The last plan: predicted states `x_0 … x_N` and inputs `u_0 … u_{N−1}` (the fallback's
    /// when the step fell back).
    pub fn plan(&self) -> (&[SVector<f64, NX>], &[SVector<f64, NU>]) {
        (&self.xs, &self.us)
    }

    /// Forgets the plan and the previous command (the next step starts cold).
    pub fn clear(&mut self) {
        self.has_plan = false;
        self.u_prev = None;
        self.mode = MODE_PLAN;
    }

    /// One NMPC step at time `t` from state `x` tracking `reference` among `obstacles`: the
    /// input to apply now (inside the box, always finite) and the outcome in
    /// [`Nmpc::info`].
    pub fn step(
        &mut self,
        t: f64,
        x: &SVector<f64, NX>,
        reference: &dyn Reference<f64>,
        obstacles: Option<&ObstacleField>,
    ) -> SVector<f64, NU> {
        let start = Instant::now();
        let mut info = NmpcInfo::default();
        let ok = t.is_finite() && all_finite(x) && self.references(t, reference);
        let command = if ok {
            self.warm_start(t, x);
            self.iterate(t, x, obstacles.filter(|f| !f.is_empty()), &mut info, start)
        } else {
            None
        };
        let u = match command {
            Some(u) => {
                self.mode = MODE_PLAN;
                self.has_plan = true;
                self.plan_time = t;
                u
            }
            None => {
                self.mode = MODE_FALLBACK;
                self.fallback(t, x, ok, &mut info)
            }
        };
        self.u_prev = Some(u);
        info.solve_time_ns = start.elapsed().as_nanos() as u64;
        self.info = info;
        u
    }

    /// Samples the reference over the horizon; false when a sample is not finite.
    fn references(&mut self, t: f64, reference: &dyn Reference<f64>) -> bool {
        let (dt, n) = (self.settings.dt, self.settings.horizon);
        for j in 0..=n {
            let (x, u) = self.model.reference(&reference.sample(t + j as f64 * dt));
            if !all_finite(&x) || !all_finite(&u) {
                return false;
            }
            if j < n {
                self.u_ref[j] = u;
            }
            if j > 0 {
                self.x_ref[j - 1] = x;
            }
        }
        true
    }

    /// The first iterate: the previous plan shifted (or the reference inputs), clipped, rolled
    /// out from `x`.
    fn warm_start(&mut self, t: f64, x: &SVector<f64, NX>) {
        let n = self.settings.horizon;
        let shift = self.plan_shift(t);
        match shift {
            Some(s) => {
                self.us.rotate_left(s);
                let last = self.us[n - 1 - s];
                for u in &mut self.us[n - s..] {
                    *u = last;
                }
            }
            None => self.us.copy_from_slice(&self.u_ref),
        }
        for k in 0..n {
            self.us[k] = self.clip(&self.us[k]);
        }
        self.rollout(t, x);
        if !self.xs.iter().all(all_finite) {
            for u in &mut self.us {
                *u = SVector::zeros();
            }
            for k in 0..n {
                self.us[k] = self.clip(&self.us[k]);
            }
            self.rollout(t, x);
        }
    }

    /// Steps since the plan was made (`None`: no usable plan).
    fn plan_shift(&self, t: f64) -> Option<usize> {
        if !self.has_plan || t < self.plan_time {
            return None;
        }
        let steps = ((t - self.plan_time) / self.settings.dt).round().max(0.0);
        (steps < self.settings.horizon as f64).then_some(steps as usize)
    }

    fn rollout(&mut self, t: f64, x: &SVector<f64, NX>) {
        let dt = self.settings.dt;
        self.xs[0] = *x;
        for k in 0..self.settings.horizon {
            self.xs[k + 1] = self.model.rk4_step(t + k as f64 * dt, &self.xs[k], &self.us[k], dt);
        }
    }

    fn clip(&self, u: &SVector<f64, NU>) -> SVector<f64, NU> {
        SVector::from_fn(|i, _| u[i].max(self.settings.u_min[i]).min(self.settings.u_max[i]))
    }

    /// The SQP iterations; the command, or `None` when the first QP failed.
    fn iterate(
        &mut self,
        t: f64,
        x: &SVector<f64, NX>,
        field: Option<&ObstacleField>,
        info: &mut NmpcInfo,
        start: Instant,
    ) -> Option<SVector<f64, NU>> {
        if let Some(du) = self.settings.du_max.as_deref() {
            self.qp.set_du_start(du, self.u_prev.as_ref().map(|u| u.as_slice()));
        }
        let mut solved_once = false;
        for _ in 0..self.settings.max_sqp_iter {
            self.linearize(t, field);
            let (status, iters) = self.qp.solve();
            info.qp_status = status;
            info.qp_iterations += iters;
            info.sqp_iterations += 1;
            if !matches!(status, QpStatus::Solved | QpStatus::AlmostSolved)
                || !self.qp.iterate().iter().all(|v| v.is_finite())
            {
                break;
            }
            let step = self.accept(x);
            solved_once = true;
            info.step = step;
            if step < self.settings.sqp_tol {
                info.status = NmpcStatus::Solved;
                break;
            }
            info.status = NmpcStatus::Budget;
            if start.elapsed().as_secs_f64() >= self.settings.time_limit {
                break;
            }
        }
        if !solved_once {
            return None;
        }
        let l = self.qp.layout;
        let z = self.qp.iterate();
        info.max_slack = (0..l.horizon)
            .flat_map(|k| (0..l.slots).map(move |j| (k, j)))
            .fold(0.0, |m: f64, (k, j)| m.max(z[l.s(k, j)]));
        if info.max_slack > SLACK_TOL {
            info.status = NmpcStatus::Softened;
        }
        Some(self.clip(&self.us[0]))
    }

    /// Writes the QP of the current iterate: references (angles unwrapped to the iterate),
    /// linearised dynamics, and each stage's nearest obstacles.
    fn linearize(&mut self, t: f64, field: Option<&ObstacleField>) {
        let s = &self.settings;
        let (n, dt, l) = (s.horizon, s.dt, self.qp.layout);
        let angles = self.model.info().angle_states;
        for k in 0..n {
            let w = if k + 1 == n { &s.p } else { &s.q };
            let mut xr = self.x_ref[k];
            for &a in angles {
                xr[a] = self.xs[k + 1][a] + wrap_angle(xr[a] - self.xs[k + 1][a]);
            }
            for i in 0..NX {
                self.qp.q[l.x(k, i)] = -2.0 * w[i] * xr[i];
            }
            for i in 0..NU {
                self.qp.q[l.u(k, i)] = -2.0 * s.r[i] * self.u_ref[k][i];
            }
            let tk = t + k as f64 * dt;
            let (xn, a, b) = rk4_linearized(&self.model, tk, &self.xs[k], &self.us[k], dt);
            // `x_0` is the measured state, not a variable: stage 0 has no `A_0` term.
            let mut c = xn - b * self.us[k];
            if k > 0 {
                c -= a * self.xs[k];
                self.qp.set_a(k, |i, j| a[(i, j)]);
            }
            self.qp.set_b(k, |i, j| b[(i, j)]);
            for i in 0..NX {
                self.qp.b[k * NX + i] = c[i];
            }
        }
        let pos = self.model.position();
        let mut near = [(f64::INFINITY, [0.0; 2]); MAX_OBSTACLES_PER_STAGE];
        for k in 0..n {
            let m = l.slots;
            near[..m].fill((f64::INFINITY, [0.0; 2]));
            let p_bar = Vector2::new(self.xs[k + 1][pos[0]], self.xs[k + 1][pos[1]]);
            let tk = t + (k + 1) as f64 * dt;
            if let Some(f) = field {
                f.for_each_within(&p_bar, s.robot_radius, tk, s.sensing_range, |_, c| {
                    if c.distance.is_finite() && c.distance < near[m - 1].0 {
                        let mut at = m - 1;
                        while at > 0 && near[at - 1].0 > c.distance {
                            near[at] = near[at - 1];
                            at -= 1;
                        }
                        near[at] = (c.distance, [c.normal[0], c.normal[1]]);
                    }
                });
            }
            let margin = s.margin + s.margin_growth * (k + 1) as f64 * dt;
            for (j, &(d, nrm)) in near[..m].iter().enumerate() {
                let row = l.obstacle_row(k, j);
                if d.is_finite() {
                    self.qp.set_normal(k, j, nrm);
                    self.qp.b[row] = d - (nrm[0] * p_bar[0] + nrm[1] * p_bar[1]) - margin;
                } else {
                    self.qp.set_normal(k, j, [0.0; 2]);
                    self.qp.b[row] = 0.0;
                }
            }
        }
    }

    /// Takes the QP's answer as the new iterate; returns the largest input change.
    fn accept(&mut self, x: &SVector<f64, NX>) -> f64 {
        let l = self.qp.layout;
        let z = self.qp.iterate();
        let mut step = 0.0f64;
        self.xs[0] = *x;
        for k in 0..l.horizon {
            for i in 0..NU {
                step = step.max((z[l.u(k, i)] - self.us[k][i]).abs());
                self.us[k][i] = z[l.u(k, i)];
            }
            for i in 0..NX {
                self.xs[k + 1][i] = z[l.x(k, i)];
            }
        }
        step
    }

    /// The command when the QP gave none: the previous plan shifted, else the zero input
    /// clipped (and the plan it belongs to).
    fn fallback(
        &mut self,
        t: f64,
        x: &SVector<f64, NX>,
        data_ok: bool,
        info: &mut NmpcInfo,
    ) -> SVector<f64, NU> {
        let shifted = if data_ok { self.plan_shift(t) } else { None };
        if shifted.is_some() {
            // `warm_start` already shifted and rolled out the previous plan into the iterate.
            info.status = NmpcStatus::FallbackPlan;
            let u = self.clip(&self.us[0]);
            if all_finite(&u) {
                return u;
            }
        }
        info.status = NmpcStatus::Braking;
        let zero = self.clip(&SVector::zeros());
        for u in &mut self.us {
            *u = zero;
        }
        if data_ok {
            self.rollout(t, x);
        }
        self.has_plan = false;
        zero
    }
}

impl<M: NmpcModel<NX, NU>, const NX: usize, const NU: usize> Controller<f64, NX, NU> for Nmpc<M, NX, NU> {
    /// [`Nmpc::step`] at `ctx.t` with the obstacles the context senses. Never `Err`: a
    /// non-finite state or reference gives the braking command with status `Fallback`.
    fn control(&mut self, ctx: &Context<'_, f64, NX>) -> Result<Command<f64, NU>> {
        let u = self.step(ctx.t, ctx.x, ctx.reference, ctx.obstacles);
        Ok(Command { u, status: self.info.status.control_status(self.info.qp_status) })
    }

    fn reset(&mut self) {
        self.clear();
    }

    fn mode(&self) -> u8 {
        self.mode
    }
}
