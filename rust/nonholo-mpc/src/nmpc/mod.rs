//! Nonlinear MPC with obstacle constraints: sequential quadratic programming over clarabel QPs
//! (`docs/nmpc.md`).
//!
//! Per control step: warm start (the previous plan shifted by the steps since it was computed,
//! rolled out from the measured state; a cold start follows the reference inputs), then up to
//! [`NmpcSettings::max_sqp_iter`] Gauss–Newton SQP iterations. Each linearises the RK4
//! prediction at the iterate ([`rk4_linearized`], multiple shooting) and every stage's nearest
//! obstacles at the stage's predicted position and time (signed distance and outward normal
//! from [`ObstacleField::contact`], so circles, boxes, capsules and polygons, static or moving
//! along their known motion), updates the one QP (`ocp.rs`) in place and solves it. The obstacle
//! constraints are soft with an exact L1 penalty, so every QP is feasible.

mod cascade;
pub mod course;
mod estimate;
mod model;
mod ocp;
mod riccati;
mod settings;
#[cfg(test)]
mod tests;

pub use cascade::NmpcCascade;
pub use estimate::{ObstaclePrediction, MAX_TRACKED};
pub use model::{rk4_linearized, ModelDefaults, NmpcModel};
pub use settings::{NmpcSettings, QpSolver, MAX_HORIZON, MAX_OBSTACLES_PER_STAGE};

use crate::linalg::{SMatrix, SVector};
use crate::qp::QpStatus;
use crate::qp::SolverOptions;
use estimate::Estimator;
use nonholo::control::{Command, Context, ControlStatus, Controller};
use nonholo::error::Result;
use nonholo::math::{all_finite, wrap_angle, Vector2};
use nonholo::obstacles::ObstacleField;
use nonholo::reference::Reference;
use ocp::{Layout, OcpQp};
use riccati::{Fixed, ObstacleRow, RiccatiIpm, Stage};
use std::time::Instant;

/// A slack above this \[m\] means the plan violates an obstacle constraint (reported as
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
    /// Lower-case name (`"solved"`, `"budget"`, …).
    pub fn name(self) -> &'static str {
        match self {
            Self::Unsolved => "unsolved",
            Self::Solved => "solved",
            Self::Budget => "budget",
            Self::Softened => "softened",
            Self::FallbackPlan => "fallback_plan",
            Self::Braking => "braking",
        }
    }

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
    /// The largest slack of the plan \[m\] (0 when every constraint holds).
    pub max_slack: f64,
    /// The largest input change of the last SQP iteration.
    pub step: f64,
    /// Wall time of the step \[ns\].
    pub solve_time_ns: u64,
    /// The SQP started from a detour ([`NmpcSettings::escape`]).
    pub detour: bool,
}

/// The QP solver of an [`Nmpc`].
enum Backend<const NX: usize, const NU: usize> {
    Riccati(Box<RiccatiIpm<NX, NU>>),
    Clarabel(Box<OcpQp>),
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
    backend: Backend<NX, NU>,
    /// The QP of the current SQP iterate, stage by stage (both backends read it).
    stages: Vec<Stage<NX, NU>>,
    fixed: Fixed<NX, NU>,
    /// The iterate: `x_0 … x_N` and `u_0 … u_{N−1}`.
    xs: Vec<SVector<f64, NX>>,
    us: Vec<SVector<f64, NU>>,
    /// Reference states at `t_1 … t_N` and inputs at `t_0 … t_{N−1}`.
    x_ref: Vec<SVector<f64, NX>>,
    u_ref: Vec<SVector<f64, NU>>,
    /// The last solved plan `u_0 … u_{N−1}` (computed at `plan_time`): what the next warm start
    /// and the fallback shift. Kept apart from the iterate, which a detour's guess or a failed
    /// SQP overwrites.
    plan: Vec<SVector<f64, NU>>,
    has_plan: bool,
    plan_time: f64,
    u_prev: Option<SVector<f64, NU>>,
    /// The detour in progress: its side (`+1` left, `−1` right) and the steps it still lasts.
    detour: Option<(f64, usize)>,
    /// Velocity estimates of the moving obstacles ([`ObstaclePrediction::ConstantVelocity`]).
    estimator: Box<Estimator>,
    info: NmpcInfo,
    mode: u8,
}

impl<M: NmpcModel<NX, NU>, const NX: usize, const NU: usize> Nmpc<M, NX, NU> {
    /// The controller of `model` with `settings` (their empty weights and bounds the model's,
    /// [`NmpcModel::defaults`]), its QP built once.
    ///
    /// # Errors
    /// [`NmpcSettings::validate`]'s; [`nonholo::error::Error::InvalidParameter`] when clarabel
    /// refuses the QP.
    pub fn new(model: M, settings: NmpcSettings) -> Result<Self> {
        let settings = settings.with_model_defaults(&model.defaults());
        settings.validate(NX, NU)?;
        let n = settings.horizon;
        let backend = match settings.qp_solver.resolve(settings.du_max.is_some())? {
            QpSolver::Clarabel => {
                let layout = Layout {
                    nx: NX,
                    nu: NU,
                    horizon: n,
                    slots: settings.max_obstacles,
                    du_rows: settings.du_max.is_some(),
                };
                let opts = SolverOptions {
                    max_iter: settings.qp_max_iter,
                    tol: settings.qp_tol,
                    time_limit: settings.time_limit,
                };
                Backend::Clarabel(Box::new(OcpQp::new(
                    layout,
                    (&settings.r, &settings.q, &settings.p),
                    (&settings.u_min, &settings.u_max),
                    settings.du_max.as_deref(),
                    settings.slack_weight,
                    model.position(),
                    opts,
                )?))
            }
            _ => Backend::Riccati(Box::new(RiccatiIpm::new(n))),
        };
        let vec = |v: &[f64]| SVector::<f64, NX>::from_fn(|i, _| 2.0 * v[i]);
        let fixed = Fixed {
            ru: SVector::from_fn(|i, _| 2.0 * settings.r[i]),
            qx: vec(&settings.q),
            px: vec(&settings.p),
            lb: SVector::from_fn(|i, _| settings.u_min[i]),
            ub: SVector::from_fn(|i, _| settings.u_max[i]),
            rho: settings.slack_weight,
            position: model.position(),
        };
        Ok(Self {
            model,
            backend,
            stages: vec![Stage::default(); n],
            fixed,
            xs: vec![SVector::zeros(); n + 1],
            us: vec![SVector::zeros(); n],
            x_ref: vec![SVector::zeros(); n],
            u_ref: vec![SVector::zeros(); n],
            plan: vec![SVector::zeros(); n],
            has_plan: false,
            plan_time: 0.0,
            u_prev: None,
            detour: None,
            estimator: Box::default(),
            info: NmpcInfo::default(),
            mode: MODE_PLAN,
            settings,
        })
    }

    /// The settings (the model's defaults filled in).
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
        self.estimator.clear();
        self.detour = None;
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
        let field = obstacles.filter(|f| !f.is_empty());
        if let (Some(f), ObstaclePrediction::ConstantVelocity { window, .. }) =
            (field, self.settings.prediction)
        {
            if t.is_finite() {
                self.estimator.observe(f, t, window);
            }
        }
        let command = if ok {
            self.warm_start(t, x);
            info.detour = self.detour.is_some();
            if let Some((side, left)) = self.detour {
                if left == self.settings.horizon {
                    self.start_detour(side);
                }
            }
            self.iterate(t, x, field, &mut info, start)
        } else {
            None
        };
        let u = match command {
            Some(u) => {
                self.mode = MODE_PLAN;
                self.plan.copy_from_slice(&self.us);
                self.has_plan = true;
                self.plan_time = t;
                // A detour lasts one horizon of steps; a new deadlock starts another.
                self.detour = match (self.detour, self.settings.escape) {
                    (_, false) => None,
                    (Some((side, left)), true) if left > 1 => Some((side, left - 1)),
                    (_, true) => self.deadlock_side().map(|side| (side, self.settings.horizon)),
                };
                u
            }
            None => {
                self.mode = MODE_FALLBACK;
                // A detour whose first SQP failed is tried on the other side next step (its
                // guess may cut through another obstacle); the fallback meanwhile follows the
                // last solved plan.
                self.detour = self.detour.map(|(side, _)| (-side, self.settings.horizon));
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
        match self.plan_shift(t) {
            Some(s) => self.load_plan(s),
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

    /// The measured position `p_0` and the way to the reference's end, `x_r(t_N) − p_0`, with
    /// its length (the deadlock's test and the detour's direction).
    fn reference_lead(&self) -> ([f64; 2], [f64; 2], f64) {
        let ([px, py], n) = (self.model.position(), self.settings.horizon);
        let p0 = [self.xs[0][px], self.xs[0][py]];
        let ahead = [self.x_ref[n - 1][px] - p0[0], self.x_ref[n - 1][py] - p0[1]];
        (p0, ahead, ahead[0].hypot(ahead[1]))
    }

    /// The side to detour to when the plan is stuck in front of an obstacle (see
    /// [`NmpcSettings::escape`]): the plan moves less than 5 cm over the horizon, the reference
    /// is more than 30 cm ahead, and an obstacle row binds the first stage; `None` otherwise.
    fn deadlock_side(&self) -> Option<f64> {
        let [px, py] = self.model.position();
        let n = self.settings.horizon;
        let (p0, ahead, lead) = self.reference_lead();
        let moved = (self.xs[n][px] - p0[0]).hypot(self.xs[n][py] - p0[1]);
        let first = &self.stages[0];
        if moved >= 0.05 || lead <= 0.3 || first.count == 0 {
            return None;
        }
        // The binding obstacle lies along −n from the robot: pass on the side away from it.
        let nrm = first.rows[0].n;
        let cross = ahead[0] * -nrm[1] - ahead[1] * -nrm[0];
        Some(if cross > 1e-3 * lead { -1.0 } else { 1.0 })
    }

    /// The first iterate of a detour: the reference inputs (so the prediction moves: a
    /// unicycle linearised at rest cannot move sideways) and the predicted positions moved
    /// sideways, ramping to [`NmpcSettings::escape_offset`] over the first half of the
    /// horizon, their headings along the detour.
    fn start_detour(&mut self, side: f64) {
        let [px, py] = self.model.position();
        let n = self.settings.horizon;
        for k in 0..n {
            self.us[k] = self.clip(&self.u_ref[k]);
        }
        let (p0, ahead, lead) = self.reference_lead();
        if lead.is_nan() || lead <= 0.0 {
            return;
        }
        let (dir, left) = ([ahead[0] / lead, ahead[1] / lead], [-ahead[1] / lead, ahead[0] / lead]);
        let half = (n as f64 / 2.0).max(1.0);
        let step = lead / n as f64;
        for k in 1..=n {
            let f = k as f64;
            let s = side * self.settings.escape_offset * (f / half).min(1.0);
            self.xs[k][px] = p0[0] + f * step * dir[0] + s * left[0];
            self.xs[k][py] = p0[1] + f * step * dir[1] + s * left[1];
        }
        if let Some(h) = self.model.heading() {
            for k in 1..=n {
                let prev = [self.xs[k - 1][px], self.xs[k - 1][py]];
                let d = [self.xs[k][px] - prev[0], self.xs[k][py] - prev[1]];
                let target = d[1].atan2(d[0]);
                // Continuous from the previous stage's heading.
                self.xs[k][h] = self.xs[k - 1][h] + wrap_angle(target - self.xs[k - 1][h]);
            }
        }
    }

    /// The iterate's inputs: the last solved plan shifted by `s` steps, its last input held.
    fn load_plan(&mut self, s: usize) {
        let n = self.settings.horizon;
        self.us.copy_from_slice(&self.plan);
        self.us.rotate_left(s);
        let last = self.us[n - 1 - s];
        for u in &mut self.us[n - s..] {
            *u = last;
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
        if let (Some(du), Backend::Clarabel(qp)) = (self.settings.du_max.as_deref(), &mut self.backend) {
            qp.set_du_start(du, self.u_prev.as_ref().map(|u| u.as_slice()));
        }
        let mut solved_once = false;
        for _ in 0..self.settings.max_sqp_iter {
            self.linearize(t, field);
            let (status, iters) = self.solve_qp(x);
            info.qp_status = status;
            info.qp_iterations += iters;
            info.sqp_iterations += 1;
            if !matches!(status, QpStatus::Solved | QpStatus::AlmostSolved) {
                break;
            }
            let Some(step) = self.accept(x) else { break };
            solved_once = true;
            info.step = step;
            info.max_slack = self.max_slack();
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
        if info.max_slack > SLACK_TOL {
            info.status = NmpcStatus::Softened;
            if self.soft_step_enters_margin(t, field) {
                // No input keeps the linearised constraints and the soft plan's first step goes
                // deeper into an obstacle's margin (the campaign: full speed through a box the
                // robot had stopped in front of): brake instead, no plan kept.
                self.has_plan = false;
                return None;
            }
        }
        Some(self.clip(&self.us[0]))
    }

    /// True when the plan's first step ends closer to an obstacle than the margin and closer
    /// than braking would leave the robot (true distances of the field at the next step's time
    /// with known motion, where the obstacles are now otherwise). A soft plan that leaves a
    /// margin it started in, or escapes an obstacle closing in, passes.
    fn soft_step_enters_margin(&self, t: f64, field: Option<&ObstacleField>) -> bool {
        let Some(f) = field else { return false };
        let s = &self.settings;
        let [px, py] = self.model.position();
        let t1 = match s.prediction {
            ObstaclePrediction::Known => t + s.dt,
            ObstaclePrediction::ConstantVelocity { .. } => t,
        };
        // Both at the next step's time: moving there against staying put (braking), so an
        // obstacle closing in on the robot never makes it stop instead of escape.
        let stay = f.signed_distance(&Vector2::new(self.xs[0][px], self.xs[0][py]), s.robot_radius, t1);
        let go = f.signed_distance(&Vector2::new(self.xs[1][px], self.xs[1][py]), s.robot_radius, t1);
        go < s.margin && go < stay
    }

    /// The QP of the current iterate, stage by stage: references (angles unwrapped to the
    /// iterate), linearised dynamics, and each stage's nearest obstacles.
    fn linearize(&mut self, t: f64, field: Option<&ObstacleField>) {
        let s = &self.settings;
        let (n, dt) = (s.horizon, s.dt);
        let angles = self.model.info().angle_states;
        let pos = self.model.position();
        let mut near = [(f64::INFINITY, [0.0; 2], 0.0); MAX_OBSTACLES_PER_STAGE];
        let m = s.max_obstacles;
        // During a detour every obstacle row is linearised `escape_offset` to the detour's side
        // of the iterate. The signed distance to a convex obstacle is a convex function, so its
        // linearisation anywhere, `d(q) + ∇d(q)ᵀ(p − q)`, never exceeds `d(p)`: the row stays a
        // supporting half-plane (safe), only tilted towards the side, which removes the
        // stationary point behind an obstacle centred on the path.
        let detour_shift = match self.detour {
            Some((side, _)) => {
                let (_, ahead, lead) = self.reference_lead();
                if lead > 0.0 {
                    Vector2::new(-ahead[1], ahead[0]) * (side * s.escape_offset / lead)
                } else {
                    Vector2::zeros()
                }
            }
            None => Vector2::zeros(),
        };
        for k in 0..n {
            let st = &mut self.stages[k];
            let w = if k + 1 == n { &s.p } else { &s.q };
            let mut xr = self.x_ref[k];
            for &a in angles {
                xr[a] = self.xs[k + 1][a] + wrap_angle(xr[a] - self.xs[k + 1][a]);
            }
            st.gx = SVector::from_fn(|i, _| -2.0 * w[i] * xr[i]);
            st.gu = SVector::from_fn(|i, _| -2.0 * s.r[i] * self.u_ref[k][i]);
            let tk = t + k as f64 * dt;
            let (xn, a, b) = rk4_linearized(&self.model, tk, &self.xs[k], &self.us[k], dt);
            // `x_0` is the measured state, not a variable: `c_0 = F(x_0, ū_0) − B_0 ū_0`, and the
            // stage-0 `A_0 x_0` term is already in `F`.
            st.c = xn - b * self.us[k] - if k > 0 { a * self.xs[k] } else { SVector::zeros() };
            st.a = if k > 0 { a } else { SMatrix::zeros() };
            st.b = b;
            near[..m].fill((f64::INFINITY, [0.0; 2], 0.0));
            // The point the obstacles are linearised at: the iterate's, or during a detour the
            // iterate's moved sideways (any point gives a safe row: see `detour_shift`).
            let p_bar = Vector2::new(self.xs[k + 1][pos[0]], self.xs[k + 1][pos[1]]) + detour_shift;
            // Keeps the `m` rows of smallest clearance beyond their margin.
            let mut keep = |d: f64, n: [f64; 2], extra: f64| {
                if d.is_finite() && d - extra < near[m - 1].0 - near[m - 1].2 {
                    let mut at = m - 1;
                    while at > 0 && near[at - 1].0 - near[at - 1].2 > d - extra {
                        near[at] = near[at - 1];
                        at -= 1;
                    }
                    near[at] = (d, n, extra);
                }
            };
            let tk1 = tk + dt;
            match (field, s.prediction) {
                (Some(f), ObstaclePrediction::Known) => {
                    f.for_each_within(&p_bar, s.robot_radius, tk1, s.sensing_range, |_, c| {
                        keep(c.distance, [c.normal[0], c.normal[1]], 0.0)
                    });
                }
                (Some(f), ObstaclePrediction::ConstantVelocity { growth, .. }) => {
                    f.for_each_static_within(&p_bar, s.robot_radius, s.sensing_range, |_, c| {
                        keep(c.distance, [c.normal[0], c.normal[1]], 0.0)
                    });
                    // A moving obstacle where its fitted velocity takes it: its shape at `t`
                    // seen from the stage's point moved back by the predicted displacement.
                    let ahead = tk1 - t;
                    for &i in f.moving_indices() {
                        let v = self.estimator.velocity_of(i);
                        let seen = Vector2::new(p_bar[0] - v[0] * ahead, p_bar[1] - v[1] * ahead);
                        let c = f.contact(i, &seen, s.robot_radius, t);
                        if c.distance <= s.sensing_range {
                            keep(c.distance, [c.normal[0], c.normal[1]], growth * ahead);
                        }
                    }
                }
                (None, _) => {}
            }
            let margin = s.margin + s.margin_growth * (k + 1) as f64 * dt;
            st.count = 0;
            for &(d, nrm, extra) in near[..m].iter().take_while(|(d, _, _)| d.is_finite()) {
                // d̄ + nᵀ(p − p̄) ≥ margin − s  ⟺  nᵀp + s ≥ nᵀp̄ − d̄ + margin.
                let h = nrm[0] * p_bar[0] + nrm[1] * p_bar[1] - d + margin + extra;
                st.rows[st.count] = ObstacleRow { n: nrm, h };
                st.count += 1;
            }
        }
    }

    /// Solves the QP of `self.stages` with the backend.
    fn solve_qp(&mut self, x: &SVector<f64, NX>) -> (QpStatus, u32) {
        match &mut self.backend {
            Backend::Riccati(ipm) => {
                let r = ipm.solve(
                    &self.fixed,
                    &self.stages,
                    x,
                    (&self.us, &self.xs),
                    self.settings.qp_max_iter,
                    self.settings.qp_tol,
                );
                (r.status, r.iterations)
            }
            Backend::Clarabel(qp) => {
                qp.load(&self.stages);
                qp.solve()
            }
        }
    }

    /// The QP's stage `k`: `(u_k, x_{k+1}, slacks)` (`slots` slacks for clarabel).
    fn qp_stage(&self, k: usize) -> (SVector<f64, NU>, SVector<f64, NX>, &[f64]) {
        match &self.backend {
            Backend::Riccati(ipm) => {
                let (u, x, s) = ipm.stage(k);
                (*u, *x, &s[..self.stages[k].count])
            }
            Backend::Clarabel(qp) => {
                let l = qp.layout;
                let z = qp.iterate();
                let u = SVector::from_fn(|i, _| z[l.u(k, i)]);
                let x = SVector::from_fn(|i, _| z[l.x(k, i)]);
                (u, x, &z[l.s(k, 0)..l.s(k, 0) + l.slots])
            }
        }
    }

    /// The largest slack of the QP's answer.
    fn max_slack(&self) -> f64 {
        (0..self.settings.horizon).fold(0.0f64, |m, k| self.qp_stage(k).2.iter().fold(m, |m, &s| m.max(s)))
    }

    /// Takes the QP's answer as the new iterate; returns the largest input change (`None`
    /// when the answer is not finite).
    fn accept(&mut self, x: &SVector<f64, NX>) -> Option<f64> {
        let n = self.settings.horizon;
        if !(0..n).all(|k| {
            let (u, xk, s) = self.qp_stage(k);
            all_finite(&u) && all_finite(&xk) && s.iter().all(|v| v.is_finite())
        }) {
            return None;
        }
        let mut step = 0.0f64;
        self.xs[0] = *x;
        for k in 0..n {
            let (u, xk, _) = self.qp_stage(k);
            step = step.max((u - self.us[k]).amax());
            self.us[k] = u;
            self.xs[k + 1] = xk;
        }
        Some(step)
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
        if let Some(s) = shifted {
            // The last *solved* plan, shifted: the iterate may hold a detour's guess or a failed
            // SQP's step, never checked against the obstacles (issue 13's campaign: a detour
            // whose first QP hit its limit drove the guess's reference inputs into a box).
            self.load_plan(s);
            for k in 0..self.settings.horizon {
                self.us[k] = self.clip(&self.us[k]);
            }
            self.rollout(t, x);
            info.status = NmpcStatus::FallbackPlan;
            let u = self.us[0];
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

impl<M: core::fmt::Debug, const NX: usize, const NU: usize> core::fmt::Debug for Nmpc<M, NX, NU> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Nmpc")
            .field("model", &self.model)
            .field("settings", &self.settings)
            .field("info", &self.info)
            .finish_non_exhaustive()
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
