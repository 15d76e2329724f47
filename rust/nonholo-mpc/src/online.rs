//! Online linear MPC of the unicycle tracking error (spec `mpc-apf.md` §8–§9, §11.2–§11.3),
//! solved every step by clarabel 0.11 and polished to the exact optimum.
//!
//! Per step: (re-)linearise the error model about the reference (§8.4–§8.5; LTI at `t`, fixed, or
//! LTV along the horizon, §11.3), update the QP in place (`update_P`/`update_A` for the model,
//! `update_q`/`update_b` for the error and the bounds), solve, polish ([`crate::polish`]), map
//! `u*₀` to `(v, ω)` (§11.2) and clip to the physical limits (§2). The [`Controller`] impl is in
//! this module too.
//!
//! [`Controller`]: nonholo::control::Controller

use crate::condensed::{MpcWeights, NU, NX};
use crate::dual_active::{DualActiveSet, DualOutcome};
use crate::error_model::{aux_bounds, discretize, tracking_error, Discretization};
use crate::polish::{PolishOutcome, Polisher, Row, POLISH_MAX_CORRECTIONS};

/// Active-set corrections the hot start tries before the exact active-set step takes over.
/// One: in closed loop a set that changed by one row is fixed without the step (which starts
/// cold); on random points none would save 11 % of the instructions, measured, but the closed
/// loop's p99 at N = 30 rose to DAQP's.
const HOT_START_CORRECTIONS: usize = 1;

/// How far (relative, `(1 + |w_i|)`) an interior-point iterate may exceed a rate row and still
/// be applied (after its projection onto the input box): clarabel's own feasibility tolerance
/// scale.
const ITERATE_TOL: f64 = 1e-6;
use crate::prediction::{Prediction, StageModel};
use crate::qp::{standard_qp, ClarabelQp, Formulation, QpStatus, SolverOptions, StandardQp};
use nonholo::control::{Command, Context, ControlStatus, Controller};
use nonholo::error::{check_finite, check_magnitude, check_positive, Error, Result};
use nonholo::math::{all_finite, Vector2, Vector3};
use nonholo::models::UnicycleBounds;
use nonholo::reference::{RefSample, Reference};
use std::time::Instant;

/// Which `(v_r, ω_r)` the prediction model is linearised about (§8.4, §11.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Linearization {
    /// One model from [`MpcSettings::nominal`], never changed (the spec's circle, §8.5; the
    /// explicit law of §10 is built for exactly this QP).
    Fixed,
    /// One model from the reference's `(v_r, ω_r)` at the current time, used over the whole
    /// horizon (LTI per step). On the circle this equals `Fixed`. The default.
    #[default]
    AtTime,
    /// LTV: `A_k = I + T A_c(v_r(t + kT), ω_r(t + kT))` along the horizon (§11.3 option 2).
    AlongHorizon,
}

/// Where the box on the auxiliary inputs comes from (§9.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputBounds {
    /// The constant box `weights.u_min … weights.u_max` (spec default `(−0.15, −1.5) … (0.45, 0.9)`,
    /// the physical limits mapped at `v_r = 0.45`, `ω_r = −0.3`, `cos e₃ ≈ 1`).
    #[default]
    Fixed,
    /// The same mapping at each stage's reference: `u̲_k = (v_{r,k} − v_max, ω_{r,k} − ω_max)`,
    /// `ū_k = (v_{r,k} − v_min, ω_{r,k} + ω_max)` from [`MpcSettings::limits`] (§11.3: "the bounds
    /// on `u` shift too"). Equal to `Fixed` on the default circle.
    FromLimits,
}

/// Settings of [`LinearMpc`]. `Default` is the spec's problem (§9.1, §13): `N = 10`, `T = 0.02`,
/// Euler, `Q = diag(1, 1, 0.5)`, `R = I`, `P = diag(20, 100, 15)`, box `(−0.15, −1.5) … (0.45, 0.9)`,
/// `v ∈ [0, 0.6]`, `|ω| ≤ 1.2`, no `Δu` bound, polish and hot start on.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct MpcSettings {
    /// Horizon, weights and the constant input box (flat in serialized data: `horizon`, `q`,
    /// `r`, `p`, `u_min`, `u_max`).
    #[serde(flatten)]
    pub weights: MpcWeights,
    /// Sampling period `T` \[s\] of the model (the controller should be called every `T`).
    pub period: f64,
    /// Euler (default) or exact zero-order hold (§8.5).
    pub discretization: Discretization,
    /// Condensed (default, measured faster) or sparse.
    pub formulation: Formulation,
    /// LTI at `t` (default), fixed, or LTV along the horizon.
    pub linearization: Linearization,
    /// `(v_r, ω_r)` of the fixed model and of the model built at construction. Default `(0.45, −0.3)`.
    pub nominal: [f64; 2],
    /// Constant (default) or reference-tracking input box.
    pub input_bounds: InputBounds,
    /// Optional rate bound `|u_k − u_{k−1}| ≤ du_max` per input (`u_{−1}` = the previous applied
    /// input in auxiliary coordinates). Default `None`.
    pub du_max: Option<[f64; 2]>,
    /// Physical limits applied as the final clip (§2). Default `v ∈ [0, 0.6]`, `|ω| ≤ 1.2`.
    pub limits: UnicycleBounds<f64>,
    /// Polish clarabel's answer to the exact optimum (default `true`).
    pub polish: bool,
    /// Active-set hot start (default `true`): first try the exact KKT solve of the previous
    /// step's active set (with the polish's corrections); when it verifies (primal and dual
    /// feasible: the exact optimum), clarabel is skipped and the step reports `iterations = 0`;
    /// otherwise clarabel solves as usual. The answer is the same exact optimum either way
    /// (`tests/online_mpc.rs`); only the work changes (~20× less on a closed loop, where the
    /// active set rarely changes between steps). `false` runs clarabel every step.
    pub hot_start: bool,
    /// Exact dual active-set step (default `true`): when the hot start fails (or is off), the
    /// Goldfarb–Idnani dual active-set method ([`crate::dual_active`]), from the unconstrained
    /// minimiser, finds the optimal active set, whose KKT solve is verified as the
    /// polish's; clarabel runs only when that fails (never observed on the MPC's box and rate
    /// rows). Needs the condensed prediction (any formulation keeps it with this on).
    pub active_set: bool,
    /// clarabel iteration limit. Default 100.
    pub max_iter: u32,
    /// clarabel gap and feasibility tolerances (`tol_gap_abs = tol_gap_rel = tol_feas`). Default
    /// `1e-8` (clarabel's own default).
    pub tol: f64,
    /// clarabel time limit per solve \[s\]. Default `∞`.
    pub time_limit: f64,
}

impl Default for MpcSettings {
    fn default() -> Self {
        Self {
            weights: MpcWeights::default(),
            period: 0.02,
            discretization: Discretization::Euler,
            formulation: Formulation::default(),
            linearization: Linearization::default(),
            nominal: [0.45, -0.3],
            input_bounds: InputBounds::default(),
            du_max: None,
            limits: UnicycleBounds { v_min: 0.0, v_max: 0.6, omega_max: 1.2 },
            polish: true,
            hot_start: true,
            active_set: true,
            max_iter: 100,
            tol: 1e-8,
            time_limit: f64::INFINITY,
        }
    }
}

impl MpcSettings {
    /// Checks every field.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field: `horizon` (0 or above
    /// [`crate::condensed::MAX_HORIZON`]),
    /// `q`/`p` (negative), `r` (not positive), `u_min` (above `u_max`), `period`, `nominal`,
    /// `du_max` (not positive), `limits` (invalid, or infinite with `InputBounds::FromLimits`),
    /// `max_iter` (0), `tol`, `time_limit`.
    pub fn validate(&self) -> Result<()> {
        let w = &self.weights;
        if w.horizon == 0 {
            return Err(Error::InvalidParameter { field: "horizon", reason: "must be >= 1" });
        }
        if w.horizon > crate::condensed::MAX_HORIZON {
            return Err(Error::InvalidParameter { field: "horizon", reason: "must be at most 1000" });
        }
        for (field, vals) in [("q", &w.q[..]), ("p", &w.p[..]), ("r", &w.r[..])] {
            for &v in vals {
                check_finite(field, v)?;
                if v < 0.0 || (field == "r" && v == 0.0) {
                    let reason = if field == "r" { "must be > 0" } else { "must be >= 0" };
                    return Err(Error::InvalidParameter { field, reason });
                }
            }
        }
        for i in 0..NU {
            check_finite("u_min", w.u_min[i])?;
            check_finite("u_max", w.u_max[i])?;
            if w.u_min[i] > w.u_max[i] {
                return Err(Error::InvalidParameter { field: "u_min", reason: "must be <= u_max" });
            }
        }
        check_positive("period", self.period)?;
        check_finite("nominal", self.nominal[0])?;
        check_finite("nominal", self.nominal[1])?;
        if let Some(du) = self.du_max {
            check_positive("du_max", du[0])?;
            check_positive("du_max", du[1])?;
        }
        self.limits.validate()?;
        if self.input_bounds == InputBounds::FromLimits {
            let l = &self.limits;
            if !(l.v_min.is_finite() && l.v_max.is_finite() && l.omega_max.is_finite()) {
                return Err(Error::InvalidParameter {
                    field: "limits",
                    reason: "must be finite for FromLimits",
                });
            }
        }
        if self.max_iter == 0 {
            return Err(Error::InvalidParameter { field: "max_iter", reason: "must be >= 1" });
        }
        check_positive("tol", self.tol)?;
        if self.time_limit.is_nan() || self.time_limit <= 0.0 {
            return Err(Error::InvalidParameter { field: "time_limit", reason: "must be > 0" });
        }
        Ok(())
    }
}

/// Which path of [`LinearMpc::solve`] gave the answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolveMethod {
    /// No answer yet, or the data were not finite.
    #[default]
    None,
    /// The previous step's active set, solved exactly and verified.
    HotStart,
    /// The dual active-set method's active set, solved exactly and verified.
    ActiveSet,
    /// clarabel (polished when [`QpSolution::polished`]).
    Clarabel,
}

impl SolveMethod {
    /// `"none"`, `"hot_start"`, `"active_set"` or `"clarabel"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::HotStart => "hot_start",
            Self::ActiveSet => "active_set",
            Self::Clarabel => "clarabel",
        }
    }
}

/// The answer of one MPC QP.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// The input sequence `U = (u_{1,0}, u_{2,0}, u_{1,1}, …)` (`2N`, §9.2 order). Zero when the
    /// solve gave no usable iterate (see [`QpSolution::is_usable`]).
    pub u: Vec<f64>,
    /// The MPC cost `J(U; x)` of §9.1 (`+∞` when not usable).
    pub cost: f64,
    /// clarabel's outcome.
    pub status: QpStatus,
    /// clarabel iterations (0 when the hot start or the active-set step answered).
    pub iterations: u32,
    /// The path that gave the answer.
    pub method: SolveMethod,
    /// `U` is the polished, KKT-verified exact optimum.
    pub polished: bool,
    /// When polished: the active inequality rows (§9.2 numbering: `i < 2N` upper bound of `U_i`,
    /// `2N + i` lower bound; then the `Δu` rows if enabled), sorted. Empty otherwise.
    pub active: Vec<usize>,
}

impl QpSolution {
    fn empty(horizon: usize, rows: usize) -> Self {
        Self {
            u: vec![0.0; NU * horizon],
            cost: f64::INFINITY,
            status: QpStatus::Unsolved,
            iterations: 0,
            method: SolveMethod::None,
            polished: false,
            active: Vec::with_capacity(rows),
        }
    }

    /// True when `u` is a minimiser (polished, or clarabel converged or stopped at its limit
    /// with a finite iterate).
    pub fn is_usable(&self) -> bool {
        self.polished || self.status.has_iterate()
    }

    /// The first input `u*₀`.
    pub fn first(&self) -> [f64; 2] {
        [self.u[0], self.u[1]]
    }
}

/// What the last [`LinearMpc`] step did (for logs and tests).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolveInfo {
    /// clarabel's outcome (or `NonFiniteData`).
    pub status: QpStatus,
    /// clarabel iterations.
    pub iterations: u32,
    /// The path that gave the answer.
    pub method: SolveMethod,
    /// Wall time \[ns\] of the step: linearise (in `control`) + update + solve + polish.
    pub solve_time_ns: u64,
    /// The answer was polished to the exact optimum.
    pub polished: bool,
    /// The status reported with the command (after a [`Controller::control`] step).
    pub control_status: ControlStatus,
    /// The command came from the fallback (shifted previous plan, or `u = 0`).
    pub fallback: bool,
}

/// Relative tolerance under which a new `(v_r, ω_r)` counts as the operating point the models were
/// built at, so the prediction is not rebuilt: a reference of constant speed and turn rate (the
/// spec's circle) returns them with last-bit noise from its trigonometry, and rebuilding `H⁻¹`
/// for that noise was most of an LTI step's time. The models then differ from the exact
/// re-linearisation by ≤ 1e-12 relative, far below any physical change.
pub const RELINEARIZE_TOL: f64 = 1e-12;

/// Whether every stage's `(v_r, ω_r)` in `next` equals `current` within [`RELINEARIZE_TOL`].
fn same_operating_points(current: &[[f64; 2]], next: &[[f64; 2]]) -> bool {
    current.iter().zip(next).all(|(a, b)| {
        (0..2).all(|i| (a[i] - b[i]).abs() <= RELINEARIZE_TOL * a[i].abs().max(b[i].abs()).max(1.0))
    })
}

/// [`Controller::mode`] code: clarabel's answer, unpolished.
pub const MODE_QP: u8 = 0;
/// [`Controller::mode`] code: the polished exact optimum.
pub const MODE_POLISHED: u8 = 1;
/// [`Controller::mode`] code: the fallback input.
pub const MODE_FALLBACK: u8 = 2;

/// Linear MPC on the unicycle tracking-error model (spec `mpc-apf.md` §8–§9):
///
/// $$\min_U \sum_{k=0}^{N-1}\big(e_k^\top Q e_k + u_k^\top R u_k\big) + e_N^\top P e_N
///   \ \text{s.t.}\ e_0 = x,\ e_{k+1} = A_k e_k + B_k u_k,\ \underline u_k \le u_k \le \overline u_k,
///   \ |u_k - u_{k-1}| \le \Delta u_{\max}\ (\text{optional}),$$
///
/// then `v = v_r cos e₃ − u*₁`, `ω = ω_r − u*₂` (§11.2) clipped to [`MpcSettings::limits`].
///
/// The QP is built once (clarabel, presolve/zero-dropping off) and updated in place. After
/// construction, [`Controller::control`] and [`LinearMpc::solve`] allocate nothing in this crate.
/// clarabel 0.11's `solve` itself makes one small heap allocation per call (its timer tree:
/// `reset_timer("solve")` drops the nested sub-timer maps, which the iteration loop re-creates);
/// `tests/online_mpc.rs` counts allocations per step and checks that this is the only one.
///
/// Statuses of [`Controller::control`]: `Ok`; `Saturated` (the physical clip changed the command,
/// or `u*₀` lies on its box); `SolverMaxIter` (clarabel's iteration limit, its last iterate
/// used, not polished); `Infeasible` (e.g. a `Δu` bound inconsistent with the box) and
/// `Fallback` (solver failure, or a non-finite state or reference), both with the fallback
/// command: the previous plan shifted by the steps since it was computed, else `u = 0` (pure
/// feed-forward `v = v_r cos e₃`, `ω = ω_r`), clipped. Never NaN, never a panic. A non-finite
/// state is a `Fallback` status (not an `Err`), so a supervisor can keep the robot moving safely.
///
/// With [`MpcSettings::hot_start`], the exact KKT solve of the previous step's active set is
/// tried first and clarabel runs only when it fails its check (same answers, far less work).
///
/// Modes ([`Controller::mode`]): [`MODE_QP`], [`MODE_POLISHED`], [`MODE_FALLBACK`].
pub struct LinearMpc {
    settings: MpcSettings,
    horizon: usize,
    /// `(v_r, ω_r)` each stage's model was built from.
    model_refs: Vec<[f64; 2]>,
    /// `(v_r, ω_r)` each stage's input box was built from (`InputBounds::FromLimits`).
    bound_refs: Vec<[f64; 2]>,
    /// Scratch for the next step's references (no allocation in `control`).
    next_refs: Vec<[f64; 2]>,
    models: Vec<StageModel>,
    pred: Prediction,
    /// `pred` does not hold the current models (sparse formulation without polish).
    pred_stale: bool,
    /// `H` was positive definite at the last `pred` update.
    pred_ok: bool,
    rows: Vec<Row>,
    w: Vec<f64>,
    w_dirty: bool,
    qp: ClarabelQp,
    polisher: Polisher,
    dual: DualActiveSet,
    c: Vec<f64>,
    /// Active set of the last exact answer (hot start), and whether there is one.
    hot_mask: Vec<bool>,
    hot_valid: bool,
    solution: QpSolution,
    info: SolveInfo,
    /// `u_{−1}` of the `Δu` rows (auxiliary coordinates).
    u_prev: Option<[f64; 2]>,
    plan: Vec<f64>,
    plan_age: usize,
    has_plan: bool,
    mode: u8,
}

impl core::fmt::Debug for LinearMpc {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("LinearMpc")
            .field("settings", &self.settings)
            .field("model_refs", &self.model_refs)
            .field("u_prev", &self.u_prev)
            .field("last_solve", &self.info)
            .finish_non_exhaustive()
    }
}

impl LinearMpc {
    /// Builds the QP for `settings` (model at [`MpcSettings::nominal`]) and the solver.
    ///
    /// # Errors
    /// When `settings` do not [validate](MpcSettings::validate), or clarabel refuses the problem.
    pub fn new(settings: MpcSettings) -> Result<Self> {
        settings.validate()?;
        let horizon = settings.weights.horizon;
        let nominal = settings.nominal;
        let (a, b) = discretize(nominal[0], nominal[1], settings.period, settings.discretization);
        let models = vec![StageModel { a, b }; horizon];
        let mut pred = Prediction::new(horizon);
        let pred_ok = pred.update(&models, &settings.weights).is_ok();
        let rows = inequality_rows(horizon, settings.du_max.is_some());
        let mut mpc_w = vec![0.0; rows.len()];
        let bound_refs = vec![nominal; horizon];
        fill_rhs(&settings, &bound_refs, None, &mut mpc_w);
        let (std_qp, slots) = standard_qp(
            settings.formulation,
            &models,
            &settings.weights,
            &pred,
            &rows,
            &mpc_w,
            &Vector3::zeros(),
        );
        let opts =
            SolverOptions { max_iter: settings.max_iter, tol: settings.tol, time_limit: settings.time_limit };
        let qp = ClarabelQp::new(&std_qp, slots, horizon, opts)?;
        let n = NU * horizon;
        Ok(Self {
            horizon,
            model_refs: vec![nominal; horizon],
            bound_refs,
            next_refs: vec![nominal; horizon],
            models,
            pred,
            pred_stale: false,
            pred_ok,
            polisher: Polisher::new(n, rows.len()),
            dual: DualActiveSet::new(n, rows.len()),
            solution: QpSolution::empty(horizon, rows.len()),
            hot_mask: vec![false; rows.len()],
            hot_valid: false,
            w: mpc_w,
            w_dirty: false,
            rows,
            qp,
            c: vec![0.0; n],
            info: SolveInfo::default(),
            u_prev: None,
            plan: vec![0.0; n],
            plan_age: 0,
            has_plan: false,
            mode: MODE_QP,
            settings,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &MpcSettings {
        &self.settings
    }

    /// The horizon `N`.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// The current prediction models `(A_k, B_k)`, `k = 0 … N−1`.
    pub fn models(&self) -> &[StageModel] {
        &self.models
    }

    /// The inequality rows `G` (on `U`) and their current right-hand side `w`.
    pub fn constraints(&self) -> (&[Row], &[f64]) {
        (&self.rows, &self.w)
    }

    /// What the last solve / control step did.
    pub fn last_solve(&self) -> SolveInfo {
        self.info
    }

    /// The last QP answer.
    pub fn last_solution(&self) -> &QpSolution {
        &self.solution
    }

    /// The input `u_{−1}` the `Δu` rows start from (auxiliary coordinates; `None`: no bound on
    /// `u_0`).
    pub fn previous_input(&self) -> Option<[f64; 2]> {
        self.u_prev
    }

    /// Sets `u_{−1}` (see [`LinearMpc::previous_input`]); `control` sets it to the applied input.
    ///
    /// # Errors
    /// [`Error::NonFinite`] (`"previous_input"`); the object is unchanged.
    pub fn set_previous_input(&mut self, u: Option<[f64; 2]>) -> Result<()> {
        if let Some(u) = u {
            check_finite("previous_input", u[0])?;
            check_finite("previous_input", u[1])?;
        }
        self.u_prev = u;
        self.refresh_rhs();
        Ok(())
    }

    /// Uses one model built at `(v_r, ω_r)` for every stage (and, with
    /// [`InputBounds::FromLimits`], that box). `control` overrides it unless the linearisation is
    /// [`Linearization::Fixed`].
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::InvalidParameter`] (`"v_r"`, `"w_r"`: beyond the world
    /// bound, [`nonholo::error::MAX_MAGNITUDE`]); the object is unchanged.
    pub fn set_model(&mut self, v_r: f64, w_r: f64) -> Result<()> {
        check_magnitude("v_r", v_r)?;
        check_magnitude("w_r", w_r)?;
        self.next_refs.fill([v_r, w_r]);
        self.apply_next_refs(true, true);
        Ok(())
    }

    /// Uses stage `k`'s model (and box, with [`InputBounds::FromLimits`]) built at `refs[k]`
    /// (LTV, §11.3).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`"refs"`) unless `refs.len() == N`; [`Error::NonFinite`]
    /// (`"refs"`). The object is unchanged.
    pub fn set_models(&mut self, refs: &[[f64; 2]]) -> Result<()> {
        if refs.len() != self.horizon {
            return Err(Error::InvalidParameter { field: "refs", reason: "needs one (v_r, w_r) per stage" });
        }
        for &v in refs.iter().flatten() {
            check_magnitude("refs", v)?;
        }
        self.next_refs.copy_from_slice(refs);
        self.apply_next_refs(true, true);
        Ok(())
    }

    /// Solves the MPC QP at error `x` with the current models, bounds and `u_{−1}`; no
    /// allocation. A non-finite `x` gives status [`QpStatus::NonFiniteData`].
    pub fn solve(&mut self, x: &Vector3<f64>) -> &QpSolution {
        let start = Instant::now();
        self.solve_inner(x);
        self.info = SolveInfo {
            status: self.solution.status,
            iterations: self.solution.iterations,
            method: self.solution.method,
            solve_time_ns: start.elapsed().as_nanos() as u64,
            polished: self.solution.polished,
            control_status: ControlStatus::Ok,
            fallback: false,
        };
        &self.solution
    }

    /// Re-linearises the prediction as [`MpcSettings::linearization`] says, for the reference
    /// `reference` at time `t` whose sample there is `r` (§8.4, §11.3): [`Linearization::Fixed`]
    /// keeps the models (only the `InputBounds::FromLimits` box follows `r`),
    /// [`Linearization::AtTime`] uses `(v_r, ω_r)` of `r` for every stage,
    /// [`Linearization::AlongHorizon`] samples the reference at `t + kT`. No allocation. Returns
    /// `false` (nothing changed) when a sampled `(v_r, ω_r)` is not finite.
    pub fn relinearize(&mut self, reference: &dyn Reference<f64>, t: f64, r: &RefSample<f64>) -> bool {
        let (v_r, w_r) = (r.speed(), r.turn_rate());
        if !(v_r.is_finite() && w_r.is_finite()) {
            return false;
        }
        match self.settings.linearization {
            Linearization::AlongHorizon => {
                let period = self.settings.period;
                for (k, slot) in self.next_refs.iter_mut().enumerate() {
                    let s = if k == 0 { *r } else { reference.sample(t + k as f64 * period) };
                    *slot = [s.speed(), s.turn_rate()];
                }
                if !self.next_refs.iter().flatten().all(|v| v.is_finite()) {
                    return false;
                }
            }
            _ => self.next_refs.fill([v_r, w_r]),
        }
        let models = self.settings.linearization != Linearization::Fixed;
        self.apply_next_refs(models, true);
        true
    }

    /// [`LinearMpc::solve`] returning an owned copy (allocates): the exact condensed-QP answer
    /// `U*(x)` for a given error parameter `x`, as the explicit-MPC tests compare against.
    pub fn solve_condensed(&mut self, x: &Vector3<f64>) -> QpSolution {
        self.solve(x).clone()
    }

    /// The QP at error `x` in standard form, for `formulation`, with the current models and
    /// bounds (allocates; for exports and benchmarks against other solvers).
    pub fn standard_qp(&mut self, formulation: Formulation, x: &Vector3<f64>) -> StandardQp {
        self.refresh_prediction();
        standard_qp(formulation, &self.models, &self.settings.weights, &self.pred, &self.rows, &self.w, x).0
    }

    /// The condensed data (`H`, `F`, `Y`, `H⁻¹`) of the current models.
    pub fn prediction(&mut self) -> &Prediction {
        self.refresh_prediction();
        &self.pred
    }

    fn refresh_prediction(&mut self) {
        if self.pred_stale {
            self.pred_ok = self.pred.update(&self.models, &self.settings.weights).is_ok();
            self.pred_stale = false;
        }
    }

    /// The prediction data are needed every step (condensed QP data, or the polish).
    fn needs_prediction(&self) -> bool {
        self.settings.formulation == Formulation::Condensed
            || self.settings.polish
            || self.settings.hot_start
            || self.settings.active_set
    }

    /// Moves `next_refs` into the models (`models`) and/or the input box (`bounds`).
    fn apply_next_refs(&mut self, models: bool, bounds: bool) {
        if bounds
            && self.settings.input_bounds == InputBounds::FromLimits
            && self.bound_refs != self.next_refs
        {
            self.bound_refs.copy_from_slice(&self.next_refs);
            self.refresh_rhs();
        }
        if !models || same_operating_points(&self.model_refs, &self.next_refs) {
            return;
        }
        self.model_refs.copy_from_slice(&self.next_refs);
        let (period, disc) = (self.settings.period, self.settings.discretization);
        for (m, r) in self.models.iter_mut().zip(&self.model_refs) {
            let (a, b) = discretize(r[0], r[1], period, disc);
            *m = StageModel { a, b };
        }
        if self.needs_prediction() {
            self.pred_ok = self.pred.update(&self.models, &self.settings.weights).is_ok();
            self.pred_stale = false;
        } else {
            self.pred_stale = true;
        }
        self.qp.set_models(&self.models, &self.pred);
    }

    fn refresh_rhs(&mut self) {
        fill_rhs(&self.settings, &self.bound_refs, self.u_prev, &mut self.w);
        self.w_dirty = true;
    }

    fn solve_inner(&mut self, x: &Vector3<f64>) {
        let sol = &mut self.solution;
        sol.polished = false;
        sol.active.clear();
        sol.method = SolveMethod::None;
        if !all_finite(x) {
            sol.u.fill(0.0);
            sol.cost = f64::INFINITY;
            sol.status = QpStatus::NonFiniteData;
            sol.iterations = 0;
            return;
        }
        let pred_current = !self.pred_stale && self.pred_ok;
        if !self.pred_stale {
            self.pred.gradient(x, &mut self.c);
        }
        if self.settings.hot_start && pred_current && self.hot_valid {
            let mask = &self.hot_mask;
            // With the active-set step behind it, the hot start tries one correction at most.
            let corrections =
                if self.settings.active_set { HOT_START_CORRECTIONS } else { POLISH_MAX_CORRECTIONS };
            let out = self.polisher.polish_with(
                &self.pred.h_inv,
                &self.c,
                &self.rows,
                &self.w,
                |i| mask[i],
                corrections,
            );
            if let PolishOutcome::Exact { .. } = out {
                self.accept_exact(x, SolveMethod::HotStart);
                return;
            }
        }
        if self.settings.active_set && pred_current {
            // Cold, from the unconstrained minimiser: once the hot start has failed, the previous
            // set is a worse start than none (measured: 1.7× slower at N = 30 on random points,
            // its negative multipliers dropped in rounds).
            let h_inv = self.pred.h_inv.as_slice();
            let out = self.dual.solve(h_inv, &self.c, &self.rows, &self.w, |_| false);
            // Optimal: its final set's exact KKT solve passed the polish's acceptance test.
            if let DualOutcome::Optimal { .. } = out {
                self.accept_exact(x, SolveMethod::ActiveSet);
                return;
            }
        }
        let sol = &mut self.solution;
        self.qp.set_x(x, &self.c, &self.models[0].a);
        if self.w_dirty {
            self.qp.set_w(&self.w);
            self.w_dirty = false;
        }
        let (mut status, iterations) = self.qp.solve();
        if status == QpStatus::Infeasible && crate::polish::box_only_feasible(&self.rows, &self.w) {
            // A non-empty input box is always feasible: the solver lost accuracy (issue 13).
            status = QpStatus::Failed;
        }
        sol.status = status;
        sol.iterations = iterations;
        sol.method = SolveMethod::Clarabel;
        let finite_iterate = self.qp.inputs().iter().all(|v| v.is_finite());
        let mut usable = status.has_iterate() && finite_iterate;
        if usable {
            sol.u.copy_from_slice(self.qp.inputs());
            // An iterate stopped early (an iteration or time limit) can lie outside the box:
            // projected onto it, and refused when a rate row is still violated (issue 13).
            crate::polish::clip_to_box(&self.rows, &self.w, &mut sol.u);
            usable = self
                .rows
                .iter()
                .zip(&self.w)
                .all(|(r, &w)| r.dot(&sol.u) - w <= ITERATE_TOL * (1.0 + w.abs()));
        }
        if !usable {
            sol.u.fill(0.0);
        }
        if self.settings.polish && pred_current && status != QpStatus::Infeasible {
            let (z, s) = (self.qp.duals(), self.qp.slacks());
            if z.iter().chain(s).all(|v| v.is_finite()) {
                let out =
                    self.polisher.polish(&self.pred.h_inv, &self.c, &self.rows, &self.w, |i| z[i] > s[i]);
                if let PolishOutcome::Exact { .. } = out {
                    sol.u.copy_from_slice(self.polisher.solution());
                    sol.active.extend_from_slice(self.polisher.active_set());
                    sol.polished = true;
                }
            }
        }
        sol.cost = if !(sol.polished || usable) {
            f64::INFINITY
        } else if pred_current {
            self.pred.cost(x, &sol.u)
        } else {
            rollout_cost(&self.settings.weights, &self.models, x, &sol.u)
        };
        self.remember_active_set();
    }

    /// Takes the verified exact optimum as the answer: the polisher's (hot start) or the dual
    /// active-set method's.
    fn accept_exact(&mut self, x: &Vector3<f64>, method: SolveMethod) {
        let sol = &mut self.solution;
        let (u, active) = match method {
            SolveMethod::ActiveSet => (self.dual.solution(), self.dual.active_set()),
            _ => (self.polisher.solution(), self.polisher.active_set()),
        };
        sol.u.copy_from_slice(u);
        sol.active.extend_from_slice(active);
        sol.polished = true;
        sol.status = QpStatus::Solved;
        sol.iterations = 0;
        sol.method = method;
        sol.cost = self.pred.cost(x, &sol.u);
        self.remember_active_set();
    }

    /// Stores the last exact answer's active set for the hot start (none if not polished).
    fn remember_active_set(&mut self) {
        self.hot_valid = self.solution.polished;
        if self.hot_valid {
            self.hot_mask.fill(false);
            for &i in &self.solution.active {
                self.hot_mask[i] = true;
            }
        }
    }

    /// The fallback auxiliary input: the previous plan shifted by the steps since it was
    /// computed, else zero.
    fn fallback_input(&mut self) -> [f64; 2] {
        self.plan_age += 1;
        if self.has_plan && self.plan_age < self.horizon {
            let k = NU * self.plan_age;
            [self.plan[k], self.plan[k + 1]]
        } else {
            [0.0, 0.0]
        }
    }

    /// Whether `u₀` of the last solution lies on its box (within `1e-9`).
    fn first_input_on_box(&self) -> bool {
        let n = NU * self.horizon;
        (0..NU).any(|i| {
            let u = self.solution.u[i];
            (u - self.w[i]).abs() <= 1e-9 * (1.0 + self.w[i].abs())
                || (u + self.w[n + i]).abs() <= 1e-9 * (1.0 + self.w[n + i].abs())
        })
    }
}

/// Rows `G` of §9.2 (`U_i ≤ ū`, then `−U_i ≤ −u̲`), then, with `du`, `U_i − U_{i−2} ≤ Δ` and
/// `−(U_i − U_{i−2}) ≤ Δ` (`U_{−2}, U_{−1}` = `u_{−1}` on the right-hand side).
fn inequality_rows(horizon: usize, du: bool) -> Vec<Row> {
    let n = NU * horizon;
    let mut rows: Vec<Row> =
        (0..n).map(|i| Row::single(i, 1.0)).chain((0..n).map(|i| Row::single(i, -1.0))).collect();
    if du {
        for sign in [1.0, -1.0] {
            for i in 0..n {
                rows.push(if i < NU { Row::single(i, sign) } else { Row::pair(i, sign, i - NU, -sign) });
            }
        }
    }
    rows
}

/// Right-hand side `w` of [`inequality_rows`] for the stage references `bound_refs` and `u_{−1}`.
fn fill_rhs(settings: &MpcSettings, bound_refs: &[[f64; 2]], u_prev: Option<[f64; 2]>, w: &mut [f64]) {
    let n = NU * bound_refs.len();
    let lim = &settings.limits;
    for (k, r) in bound_refs.iter().enumerate() {
        let (lo, hi) = match settings.input_bounds {
            InputBounds::Fixed => (settings.weights.u_min, settings.weights.u_max),
            InputBounds::FromLimits => aux_bounds(lim, r[0], r[1]),
        };
        for i in 0..NU {
            w[NU * k + i] = hi[i];
            w[n + NU * k + i] = -lo[i];
        }
    }
    if let Some(du) = settings.du_max {
        for i in 0..n {
            let d = du[i % NU];
            let (up, down) = match (i < NU, u_prev) {
                (true, Some(p)) => (d + p[i], d - p[i]),
                // No u_{−1}: the first rows are the box loosened by 1 (never active).
                (true, None) => (w[i] + 1.0, w[n + i] + 1.0),
                (false, _) => (d, d),
            };
            w[2 * n + i] = up;
            w[3 * n + i] = down;
        }
    }
}

/// The cost `J` of the inputs `u` from `e_0 = x`, the errors rolled out through the stage
/// models (any formulation: the condensed iterate holds no errors, and reading them from it
/// once indexed past its end, issue 13).
fn rollout_cost(weights: &MpcWeights, models: &[StageModel], x: &Vector3<f64>, u: &[f64]) -> f64 {
    let mut j: f64 = (0..NX).map(|i| weights.q[i] * x[i] * x[i]).sum();
    let mut e = *x;
    let horizon = models.len();
    for (k, m) in models.iter().enumerate() {
        let uk = nalgebra::Vector2::new(u[NU * k], u[NU * k + 1]);
        j += (0..NU).map(|i| weights.r[i] * uk[i].powi(2)).sum::<f64>();
        e = m.a * e + m.b * uk;
        let d = if k + 1 == horizon { &weights.p } else { &weights.q };
        j += (0..NX).map(|i| d[i] * e[i].powi(2)).sum::<f64>();
    }
    j
}

impl Controller<f64, 3, 2> for LinearMpc {
    /// One MPC step (type docs): error (§8.1), re-linearisation, solve + polish, `(v, ω)`
    /// (§11.2), physical clip (§2). Never returns `Err`: every failure is a fallback command.
    /// The prediction uses [`MpcSettings::period`]; `ctx.dt` is not read (call the controller
    /// every `period` seconds, as the spec's zero-order hold assumes).
    fn control(&mut self, ctx: &Context<'_, f64, 3>) -> Result<Command<f64, 2>> {
        let start = Instant::now();
        let r = ctx.reference.sample(ctx.t);
        let (v_r, w_r) = (r.speed(), r.turn_rate());
        let q_r = Vector3::new(r.pos[0], r.pos[1], r.heading());
        let e = tracking_error(ctx.x, &q_r);
        let data_ok = all_finite(&e) && v_r.is_finite() && w_r.is_finite();
        if data_ok {
            if self.relinearize(ctx.reference, ctx.t, &r) {
                self.solve_inner(&e);
            } else {
                self.solve_inner(&Vector3::from_element(f64::NAN));
            }
        } else {
            self.solve_inner(&Vector3::from_element(f64::NAN));
        }
        let usable = self.solution.is_usable();
        let (u_aux, fallback) =
            if usable { (self.solution.first(), false) } else { (self.fallback_input(), true) };
        // Safe stand-ins for non-finite data (the fallback must stay finite).
        let (v_rs, w_rs) = (if v_r.is_finite() { v_r } else { 0.0 }, if w_r.is_finite() { w_r } else { 0.0 });
        let cos_e3 = if e[2].is_finite() { e[2].cos() } else { 1.0 };
        let raw = Vector2::new(v_rs * cos_e3 - u_aux[0], w_rs - u_aux[1]);
        let (u, clipped) = self.settings.limits.clip(&raw);
        let status = if fallback {
            if self.solution.status == QpStatus::Infeasible {
                ControlStatus::Infeasible
            } else {
                ControlStatus::Fallback
            }
        } else if self.solution.status == QpStatus::MaxIterations && !self.solution.polished {
            ControlStatus::SolverMaxIter
        } else if clipped || self.first_input_on_box() {
            ControlStatus::Saturated
        } else {
            ControlStatus::Ok
        };
        if usable {
            self.plan.copy_from_slice(&self.solution.u);
            self.plan_age = 0;
            self.has_plan = true;
        }
        // u_{−1} of the next step: the applied input in auxiliary coordinates (§8.3).
        let applied = [v_rs * cos_e3 - u[0], w_rs - u[1]];
        let next_prev = if data_ok { Some(applied) } else { None };
        if self.settings.du_max.is_some() && next_prev != self.u_prev {
            self.u_prev = next_prev;
            self.refresh_rhs();
        } else {
            self.u_prev = next_prev;
        }
        self.mode = if fallback {
            MODE_FALLBACK
        } else if self.solution.polished {
            MODE_POLISHED
        } else {
            MODE_QP
        };
        self.info = SolveInfo {
            status: self.solution.status,
            iterations: self.solution.iterations,
            method: self.solution.method,
            solve_time_ns: start.elapsed().as_nanos() as u64,
            polished: self.solution.polished,
            control_status: status,
            fallback,
        };
        Ok(Command { u, status })
    }

    fn reset(&mut self) {
        self.has_plan = false;
        self.hot_valid = false;
        self.plan_age = 0;
        self.mode = MODE_QP;
        if self.u_prev.is_some() {
            self.u_prev = None;
            self.refresh_rhs();
        }
    }

    fn mode(&self) -> u8 {
        self.mode
    }
}
