//! [`NmpcSettings`]: the optimal-control problem and the solver budget of [`super::Nmpc`].

use super::estimate::ObstaclePrediction;
use super::model::ModelDefaults;
use nonholo::error::{check_finite, check_positive, Error, Result};

/// The longest horizon `N` (a larger one is a [`Error::InvalidParameter`], never an allocation).
pub const MAX_HORIZON: usize = 1000;

/// The most obstacles constrained per stage.
pub const MAX_OBSTACLES_PER_STAGE: usize = 16;

/// The largest magnitude of a weight, bound or distance setting (keeps every QP entry finite).
const MAX_VALUE: f64 = 1e9;

/// Which QP solver an [`super::Nmpc`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QpSolver {
    /// The structured interior point when it applies (no `du_max`), else clarabel. The default.
    #[default]
    Auto,
    /// nonholo's interior point with a Riccati recursion over the stages (no `Δu` rows).
    Riccati,
    /// clarabel on the sparse QP (every constraint, including `Δu`).
    Clarabel,
}

impl QpSolver {
    /// The solver `Auto` stands for (`du`: rate bounds are set).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`qp_solver`) for `Riccati` with rate bounds.
    pub fn resolve(self, du: bool) -> Result<Self> {
        match (self, du) {
            (Self::Riccati, true) => Err(Error::InvalidParameter {
                field: "qp_solver",
                reason: "the riccati solver has no du_max rows: use clarabel",
            }),
            (Self::Auto, true) | (Self::Clarabel, _) => Ok(Self::Clarabel),
            _ => Ok(Self::Riccati),
        }
    }
}

/// Settings of [`super::Nmpc`] (`docs/nmpc.md`). Vectors are per state (`q`, `p`) or per input
/// (`r`, `u_min`, `u_max`, `du_max`); [`super::Nmpc::new`] checks their lengths against the model.
///
/// `Default` is the problem of the NMPC benchmark: `N = 20`, `dt = 0.05 s`, the model's weights
/// and input box (`q`, `r`, `p`, `u_min`, `u_max` empty: [`super::NmpcModel::defaults`], for the
/// unicycle `Q = P = diag(10, 10, 0.1)`, `R = diag(0.1, 0.1)`, `|v| ≤ 1`, `|ω| ≤ 2`), robot
/// radius 0.2 m, margin 0.1 m, 4 obstacles per stage sensed within 2 m, L1 penalty 1000, SQP
/// with at most 5 iterations, QPs by the structured interior point.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct NmpcSettings {
    /// Horizon `N` (stages), `1..=`[`MAX_HORIZON`].
    pub horizon: usize,
    /// Discretisation step `Δt` \[s\] of the RK4 prediction (call the controller every `Δt`).
    pub dt: f64,
    /// Stage state weights `Q` (diagonal, ≥ 0; empty: the model's).
    pub q: Vec<f64>,
    /// Stage input weights `R` on `u − u_ref` (diagonal, > 0; empty: the model's).
    pub r: Vec<f64>,
    /// Terminal state weights `P` (diagonal, ≥ 0; empty: the model's).
    pub p: Vec<f64>,
    /// Input lower bounds (finite; empty: the model's).
    pub u_min: Vec<f64>,
    /// Input upper bounds (finite, ≥ `u_min`; empty: the model's).
    pub u_max: Vec<f64>,
    /// Optional rate bounds `|u_k − u_{k−1}| ≤ du_max` (`u_{−1}`: the previous command).
    pub du_max: Option<Vec<f64>>,
    /// Robot disc radius \[m\] (the obstacle constraint is on this disc's signed distance).
    pub robot_radius: f64,
    /// Clearance the constraint asks for \[m\]: `signed distance of the disc ≥ margin`.
    pub margin: f64,
    /// Growth of the margin along the horizon \[m/s\]: stage `k` asks for
    /// `margin + margin_growth · k Δt` (the uncertainty of a predicted obstacle; 0 = none).
    pub margin_growth: f64,
    /// How moving obstacles are predicted: along their known motion (default) or by a
    /// constant-velocity fit to their observed positions ([`ObstaclePrediction`]).
    pub prediction: ObstaclePrediction,
    /// Obstacles constrained per stage: the nearest ones at the stage's predicted pose and time
    /// (`1..=`[`MAX_OBSTACLES_PER_STAGE`]).
    pub max_obstacles: usize,
    /// Obstacles farther than this signed distance \[m\] from a stage's predicted disc are not
    /// constrained at that stage.
    pub sensing_range: f64,
    /// Escape the deadlock in front of an obstacle centred on the path (default `true`): when
    /// a plan barely moves (less than 5 cm over the horizon) while the reference runs ahead
    /// (more than 30 cm) and an obstacle row binds the first stage, the next `horizon` steps
    /// linearise the obstacles `escape_offset` to the side away from the obstacle (ties:
    /// left), which tilts their rows towards that side and keeps them safe (`docs/nmpc.md`).
    pub escape: bool,
    /// The detour's sideways offset of the linearisation point \[m\] (> 0).
    pub escape_offset: f64,
    /// Weight `ρ` of the exact L1 penalty on the constraint slacks (> 0; large enough that the
    /// slack is 0 whenever the hard constraint is feasible).
    pub slack_weight: f64,
    /// SQP iterations per control step (1 = real-time iteration).
    pub max_sqp_iter: u32,
    /// The SQP stops when the largest input change of an iteration is below this.
    pub sqp_tol: f64,
    /// The QP solver (default [`QpSolver::Auto`]).
    pub qp_solver: QpSolver,
    /// The QP solver's iteration limit per QP (200: at 50, a detour's QPs near moving obstacles
    /// ran out of iterations at a third of the steps of some campaign scenes, and the fallback
    /// plan then ran out; most QPs converge in 10–30).
    pub qp_max_iter: u32,
    /// The QP solver's tolerance (clarabel: gap and feasibility; Riccati: residuals relative to
    /// the gradient's scale, and the mean complementarity).
    pub qp_tol: f64,
    /// Wall-time budget per control step \[s\] (also clarabel's time limit per QP): no further
    /// SQP iteration starts once it is spent. `∞` = none.
    pub time_limit: f64,
}

impl Default for NmpcSettings {
    fn default() -> Self {
        Self {
            horizon: 20,
            dt: 0.05,
            q: Vec::new(),
            r: Vec::new(),
            p: Vec::new(),
            u_min: Vec::new(),
            u_max: Vec::new(),
            du_max: None,
            robot_radius: 0.2,
            margin: 0.1,
            margin_growth: 0.0,
            prediction: ObstaclePrediction::Known,
            max_obstacles: 4,
            sensing_range: 2.0,
            escape: true,
            escape_offset: 0.5,
            slack_weight: 1e3,
            max_sqp_iter: 5,
            sqp_tol: 1e-4,
            qp_solver: QpSolver::Auto,
            qp_max_iter: 200,
            qp_tol: 1e-7,
            time_limit: f64::INFINITY,
        }
    }
}

impl NmpcSettings {
    /// The settings with each of `q`, `r`, `p`, `u_min`, `u_max` that is empty taken from
    /// `defaults` (the model's, [`super::NmpcModel::defaults`]).
    pub fn with_model_defaults(mut self, defaults: &ModelDefaults) -> Self {
        for (v, d) in [
            (&mut self.q, &defaults.q),
            (&mut self.r, &defaults.r),
            (&mut self.p, &defaults.p),
            (&mut self.u_min, &defaults.u_min),
            (&mut self.u_max, &defaults.u_max),
        ] {
            if v.is_empty() {
                v.clone_from(d);
            }
        }
        self
    }

    /// Checks every field for a model with `nx` states and `nu` inputs.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field.
    pub fn validate(&self, nx: usize, nu: usize) -> Result<()> {
        if self.horizon == 0 || self.horizon > MAX_HORIZON {
            return Err(Error::InvalidParameter { field: "horizon", reason: "must be in 1..=1000" });
        }
        check_positive("dt", self.dt)?;
        if self.dt > 10.0 {
            return Err(Error::InvalidParameter { field: "dt", reason: "must be at most 10 s" });
        }
        let lengths: [(&'static str, &[f64], usize); 5] = [
            ("q", &self.q, nx),
            ("p", &self.p, nx),
            ("r", &self.r, nu),
            ("u_min", &self.u_min, nu),
            ("u_max", &self.u_max, nu),
        ];
        for (field, v, n) in lengths {
            if v.len() != n {
                let reason = if n == nx { "needs one value per state" } else { "needs one value per input" };
                return Err(Error::InvalidParameter { field, reason });
            }
            for &x in v {
                check_finite(field, x)?;
                if x.abs() > MAX_VALUE {
                    return Err(Error::InvalidParameter { field, reason: "magnitude must be at most 1e9" });
                }
            }
        }
        for (field, v) in [("q", &self.q), ("p", &self.p)] {
            if v.iter().any(|&x| x < 0.0) {
                return Err(Error::InvalidParameter { field, reason: "must be >= 0" });
            }
        }
        if self.r.iter().any(|&x| x <= 0.0) {
            return Err(Error::InvalidParameter { field: "r", reason: "must be > 0" });
        }
        if self.u_min.iter().zip(&self.u_max).any(|(lo, hi)| lo > hi) {
            return Err(Error::InvalidParameter { field: "u_min", reason: "must be <= u_max" });
        }
        if let Some(du) = &self.du_max {
            if du.len() != nu {
                return Err(Error::InvalidParameter { field: "du_max", reason: "needs one value per input" });
            }
            for &x in du {
                check_positive("du_max", x)?;
                if x > MAX_VALUE {
                    return Err(Error::InvalidParameter { field: "du_max", reason: "must be at most 1e9" });
                }
            }
        }
        check_positive("robot_radius", self.robot_radius)?;
        for (field, v) in [("margin", self.margin), ("margin_growth", self.margin_growth)] {
            check_finite(field, v)?;
            if !(0.0..=MAX_VALUE).contains(&v) {
                return Err(Error::InvalidParameter { field, reason: "must be in [0, 1e9]" });
            }
        }
        if self.robot_radius > MAX_VALUE {
            return Err(Error::InvalidParameter { field: "robot_radius", reason: "must be at most 1e9" });
        }
        self.prediction.validate()?;
        if self.max_obstacles == 0 || self.max_obstacles > MAX_OBSTACLES_PER_STAGE {
            return Err(Error::InvalidParameter { field: "max_obstacles", reason: "must be in 1..=16" });
        }
        check_positive("sensing_range", self.sensing_range)?;
        check_positive("slack_weight", self.slack_weight)?;
        check_positive("escape_offset", self.escape_offset)?;
        if self.escape_offset > 1e3 {
            return Err(Error::InvalidParameter { field: "escape_offset", reason: "must be at most 1000 m" });
        }
        if self.slack_weight > MAX_VALUE || self.sensing_range > MAX_VALUE {
            let field = if self.slack_weight > MAX_VALUE { "slack_weight" } else { "sensing_range" };
            return Err(Error::InvalidParameter { field, reason: "must be at most 1e9" });
        }
        if self.max_sqp_iter == 0 || self.max_sqp_iter > 1000 {
            return Err(Error::InvalidParameter { field: "max_sqp_iter", reason: "must be in 1..=1000" });
        }
        check_positive("sqp_tol", self.sqp_tol)?;
        if self.qp_max_iter == 0 || self.qp_max_iter > 10_000 {
            return Err(Error::InvalidParameter { field: "qp_max_iter", reason: "must be in 1..=10000" });
        }
        check_positive("qp_tol", self.qp_tol)?;
        self.qp_solver.resolve(self.du_max.is_some())?;
        if self.time_limit.is_nan() || self.time_limit <= 0.0 {
            return Err(Error::InvalidParameter { field: "time_limit", reason: "must be > 0" });
        }
        Ok(())
    }
}
