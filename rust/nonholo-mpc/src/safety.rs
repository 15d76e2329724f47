//! [`SafetyFilter`]: a control-barrier-function QP on clarabel that wraps any planar controller
//! and changes its command as little as possible to keep every sensed obstacle's barrier
//! non-negative (`docs/nmpc.md`, "Safety filter").
//!
//! The barrier is on the look-ahead point `p_l = p + l (cos θ, sin θ)` (both inputs move it:
//! `ṗ_l = D(θ) u` with `D = [(cos θ, sin θ), l (−sin θ, cos θ)]`, `u = (v, ω)`): for obstacle
//! `i`, `h_i = d_i(p_l, t) − margin` with `d_i` the signed distance of a disc of radius
//! `robot_radius + l` about `p_l`, which covers the robot's disc about `p`, so `h_i ≥ 0` keeps
//! the robot's disc `margin` clear. With `n_i` the outward normal and `c_i` the obstacle's
//! velocity, `ḣ_i = n_iᵀ (D u − c_i)` and the QP is
//!
//! ```text
//! min (u − u_nom)ᵀ W (u − u_nom) + ρ s   s.t.  n_iᵀ D u + s ≥ n_iᵀ c_i − α h_i,  u_min ≤ u ≤ u_max,  s ≥ 0
//! ```
//!
//! When the inner command (clipped to the box) already satisfies every row it is returned
//! unchanged, without a solve.

use crate::linalg::{Vector2, Vector3};
use crate::qp::{Csc, QpStatus, SolverOptions};
use clarabel::solver::{DefaultSolver, IPSolver, SupportedConeT};
use nonholo::control::{Command, Context, ControlStatus, Controller};
use nonholo::error::{check_finite, check_positive, Error, Result};
use nonholo::obstacles::ObstacleField;

/// The most obstacles one filter step constrains.
pub const MAX_BARRIERS: usize = 16;

/// Settings of [`SafetyFilter`]. Defaults: look-ahead 0.1 m, `α = 2 1/s`, robot radius 0.2 m,
/// margin 0.05 m, `W = diag(1, 0.1)`, the 8 nearest obstacles within 2 m, `|v| ≤ 1`, `|ω| ≤ 2`,
/// slack weight `10⁴`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct SafetySettings {
    /// Look-ahead distance `l` \[m\] of the barrier's point (> 0).
    pub lookahead: f64,
    /// Class-K gain `α` \[1/s\] of `ḣ ≥ −α h` (> 0).
    pub alpha: f64,
    /// The robot's disc radius \[m\] (> 0).
    pub robot_radius: f64,
    /// Clearance the barrier keeps \[m\] (≥ 0).
    pub margin: f64,
    /// Weights of the command change `(v, ω)` (> 0).
    pub weights: [f64; 2],
    /// Obstacles constrained per step (`1..=`[`MAX_BARRIERS`]).
    pub max_obstacles: usize,
    /// Obstacles farther than this signed distance \[m\] are not constrained.
    pub sensing_range: f64,
    /// Input box `u_min … u_max` (finite).
    pub u_min: [f64; 2],
    /// Upper corner of the input box.
    pub u_max: [f64; 2],
    /// Weight of the barrier slack (used only when no input in the box keeps every barrier).
    pub slack_weight: f64,
}

impl Default for SafetySettings {
    fn default() -> Self {
        Self {
            lookahead: 0.1,
            alpha: 2.0,
            robot_radius: 0.2,
            margin: 0.05,
            weights: [1.0, 0.1],
            max_obstacles: 8,
            sensing_range: 2.0,
            u_min: [-1.0, -2.0],
            u_max: [1.0, 2.0],
            slack_weight: 1e4,
        }
    }
}

impl SafetySettings {
    /// Checks every field.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field.
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [
            ("lookahead", self.lookahead),
            ("alpha", self.alpha),
            ("robot_radius", self.robot_radius),
            ("sensing_range", self.sensing_range),
            ("slack_weight", self.slack_weight),
            ("weights", self.weights[0]),
            ("weights", self.weights[1]),
        ] {
            check_positive(field, v)?;
            if v > 1e9 {
                return Err(Error::InvalidParameter { field, reason: "must be at most 1e9" });
            }
        }
        check_finite("margin", self.margin)?;
        if !(0.0..=1e9).contains(&self.margin) {
            return Err(Error::InvalidParameter { field: "margin", reason: "must be in [0, 1e9]" });
        }
        for i in 0..2 {
            check_finite("u_min", self.u_min[i])?;
            check_finite("u_max", self.u_max[i])?;
            if self.u_min[i] > self.u_max[i] {
                return Err(Error::InvalidParameter { field: "u_min", reason: "must be <= u_max" });
            }
        }
        if self.max_obstacles == 0 || self.max_obstacles > MAX_BARRIERS {
            return Err(Error::InvalidParameter { field: "max_obstacles", reason: "must be in 1..=16" });
        }
        Ok(())
    }
}

/// What the last [`SafetyFilter`] step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SafetyInfo {
    /// The command was changed.
    pub intervened: bool,
    /// Barrier rows in the QP.
    pub barriers: usize,
    /// The smallest barrier value `h_i` at the step \[m\] (`∞` without obstacles).
    pub min_barrier: f64,
    /// The QP's slack (> 0: no input in the box keeps every barrier).
    pub slack: f64,
    /// clarabel's outcome (`Unsolved` when no solve was needed).
    pub qp_status: QpStatus,
}

/// [`Controller::mode`] code: the inner command, unchanged.
pub const MODE_PASS: u8 = 0;
/// [`Controller::mode`] code: the filter changed the command.
pub const MODE_FILTERED: u8 = 1;

/// A control-barrier-function safety filter around `inner` (module docs).
pub struct SafetyFilter<C> {
    inner: C,
    settings: SafetySettings,
    solver: DefaultSolver<f64>,
    a_nz: Vec<f64>,
    /// Slots of the two input coefficients of barrier row `j` at `2j`.
    slots: Vec<usize>,
    q: Vec<f64>,
    b: Vec<f64>,
    info: SafetyInfo,
}

impl<C: core::fmt::Debug> core::fmt::Debug for SafetyFilter<C> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SafetyFilter")
            .field("inner", &self.inner)
            .field("settings", &self.settings)
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

impl<C: Controller<f64, 3, 2>> SafetyFilter<C> {
    /// The filter around `inner` (its QP built once).
    ///
    /// # Errors
    /// [`SafetySettings::validate`]'s.
    pub fn new(inner: C, settings: SafetySettings) -> Result<Self> {
        settings.validate()?;
        let m = settings.max_obstacles;
        // Variables (v, ω, s); rows: m barriers, 4 box rows, s ≥ 0.
        let rows = m + 5;
        let p = [(0, 0, 2.0 * settings.weights[0]), (1, 1, 2.0 * settings.weights[1])];
        let (pm, _) = Csc::from_triplets(3, 3, &p);
        let mut t = Vec::new();
        let mut slot_t = Vec::with_capacity(2 * m);
        for j in 0..m {
            slot_t.push(t.len());
            t.push((j, 0, -1.0));
            slot_t.push(t.len());
            t.push((j, 1, -1.0));
            t.push((j, 2, -1.0));
        }
        t.extend([(m, 0, 1.0), (m + 1, 0, -1.0), (m + 2, 1, 1.0), (m + 3, 1, -1.0), (m + 4, 2, -1.0)]);
        let (am, slots) = Csc::from_triplets(rows, 3, &t);
        let mut b = vec![0.0; rows];
        b[m..m + 4].copy_from_slice(&[
            settings.u_max[0],
            -settings.u_min[0],
            settings.u_max[1],
            -settings.u_min[1],
        ]);
        let q = vec![0.0, 0.0, settings.slack_weight];
        // clarabel's own tolerances (1e-8), at most 50 iterations.
        let opts = SolverOptions { max_iter: 50, tol: 1e-8, time_limit: f64::INFINITY }.clarabel();
        let solver = DefaultSolver::new(
            &pm.to_clarabel(),
            &q,
            &am.to_clarabel(),
            &b,
            &[SupportedConeT::NonnegativeConeT(rows)],
            opts,
        )
        .map_err(|_| Error::InvalidParameter {
            field: "settings",
            reason: "clarabel refused the filter's QP",
        })?;
        Ok(Self {
            inner,
            settings,
            solver,
            a_nz: am.nzval,
            slots: slot_t.iter().map(|&k| slots[k]).collect(),
            q,
            b,
            info: SafetyInfo::default(),
        })
    }

    /// The wrapped controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The settings.
    pub fn settings(&self) -> &SafetySettings {
        &self.settings
    }

    /// What the last step did.
    pub fn info(&self) -> SafetyInfo {
        self.info
    }

    /// The safe command for `nominal` at pose `x` and time `t` among `field`.
    pub fn filter(
        &mut self,
        x: &Vector3<f64>,
        t: f64,
        nominal: Vector2<f64>,
        field: Option<&ObstacleField>,
    ) -> Vector2<f64> {
        let s = &self.settings;
        let clip = |u: Vector2<f64>| {
            Vector2::new(u[0].clamp(s.u_min[0], s.u_max[0]), u[1].clamp(s.u_min[1], s.u_max[1]))
        };
        let nominal = if nominal.iter().all(|v| v.is_finite()) { nominal } else { Vector2::zeros() };
        let u_nom = clip(nominal);
        let (sn, cs) = x[2].sin_cos();
        let l = s.lookahead;
        let p_l = Vector2::new(x[0] + l * cs, x[1] + l * sn);
        // Rows `a_jᵀ u ≥ c_j` with a_j = Dᵀ n_j, c_j = n_jᵀ v_obs − α h_j, the nearest first.
        let mut rows = [(f64::INFINITY, [0.0; 2], 0.0); MAX_BARRIERS];
        let m = s.max_obstacles;
        let mut min_h = f64::INFINITY;
        if let Some(f) = field.filter(|f| !f.is_empty()) {
            f.for_each_within(&p_l, s.robot_radius + l, t, s.sensing_range, |i, c| {
                let h = c.distance - s.margin;
                min_h = min_h.min(h);
                if h < rows[m - 1].0 {
                    let (n, v) = (c.normal, f.velocity_at(i, t));
                    let a = [n[0] * cs + n[1] * sn, l * (-n[0] * sn + n[1] * cs)];
                    let row = (h, a, n[0] * v[0] + n[1] * v[1] - s.alpha * h);
                    let mut at = m - 1;
                    while at > 0 && rows[at - 1].0 > h {
                        rows[at] = rows[at - 1];
                        at -= 1;
                    }
                    rows[at] = row;
                }
            });
        }
        let count = rows[..m].iter().take_while(|r| r.0.is_finite()).count();
        let holds = |u: &Vector2<f64>| rows[..count].iter().all(|&(_, a, c)| a[0] * u[0] + a[1] * u[1] >= c);
        self.info = SafetyInfo { barriers: count, min_barrier: min_h, ..SafetyInfo::default() };
        if holds(&u_nom) {
            return u_nom;
        }
        for (j, &(_, a, c)) in rows[..m].iter().enumerate() {
            let (a, c) = if j < count { (a, c) } else { ([0.0; 2], 0.0) };
            self.a_nz[self.slots[2 * j]] = -a[0];
            self.a_nz[self.slots[2 * j + 1]] = -a[1];
            self.b[j] = -c;
        }
        self.q[0] = -2.0 * s.weights[0] * u_nom[0];
        self.q[1] = -2.0 * s.weights[1] * u_nom[1];
        let ok = self.solver.update_A(&self.a_nz).is_ok()
            && self.solver.update_q(&self.q).is_ok()
            && self.solver.update_b(&self.b).is_ok();
        if ok {
            self.solver.solve();
        }
        let sol = &self.solver.solution;
        let status = if ok { QpStatus::from_clarabel(sol.status) } else { QpStatus::Failed };
        self.info.qp_status = status;
        self.info.intervened = true;
        let u = Vector2::new(sol.x[0], sol.x[1]);
        if matches!(status, QpStatus::Solved | QpStatus::AlmostSolved) && u.iter().all(|v| v.is_finite()) {
            self.info.slack = sol.x[2].max(0.0);
            clip(u)
        } else {
            // No answer: stop (inside the box), the safe default of a unicycle.
            self.info.slack = f64::INFINITY;
            clip(Vector2::zeros())
        }
    }
}

impl<C: Controller<f64, 3, 2>> Controller<f64, 3, 2> for SafetyFilter<C> {
    /// The inner command, filtered. A non-finite inner command is filtered from `u = 0`.
    fn control(&mut self, ctx: &Context<'_, f64, 3>) -> Result<Command<f64, 2>> {
        let cmd = self.inner.control(ctx)?;
        let u = self.filter(ctx.x, ctx.t, cmd.u, ctx.obstacles);
        let status = if self.info.slack > 1e-6 {
            ControlStatus::Infeasible
        } else if self.info.intervened {
            match cmd.status {
                ControlStatus::Ok | ControlStatus::Saturated => ControlStatus::Ok,
                other => other,
            }
        } else {
            cmd.status
        };
        Ok(Command { u, status })
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.info = SafetyInfo::default();
    }

    fn mode(&self) -> u8 {
        if self.info.intervened {
            MODE_FILTERED
        } else {
            MODE_PASS
        }
    }

    fn is_memoryless(&self) -> bool {
        self.inner.is_memoryless()
    }

    fn tracked_point(&self, x: &Vector3<f64>) -> Vector2<f64> {
        self.inner.tracked_point(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nonholo::control::{FeedbackLinearization, FlSettings};
    use nonholo::math::SplitMix64;
    use nonholo::models::{Dynamics, Unicycle, UnicycleBounds};
    use nonholo::obstacles::{Obstacle, Shape};
    use nonholo::reference::{Reference, Waypoints};

    fn fl() -> FeedbackLinearization<f64, Unicycle<f64>> {
        let bounds = UnicycleBounds { v_min: -1.0, v_max: 1.0, omega_max: 2.0 };
        FeedbackLinearization::new(Unicycle { bounds }, FlSettings::default()).unwrap()
    }

    /// Steps FL (filtered or not) along `path` among `field`; the smallest clearance of the
    /// robot's 0.2 m disc and how many steps the filter changed the command.
    fn run(field: &ObstacleField, path: &dyn Reference<f64>, filtered: bool, steps: usize) -> (f64, usize) {
        let dt = 0.02;
        let plant = Unicycle { bounds: UnicycleBounds { v_min: -1.0, v_max: 1.0, omega_max: 2.0 } };
        let mut filter = SafetyFilter::new(fl(), SafetySettings::default()).unwrap();
        let mut plain = fl();
        let mut x = Vector3::new(0.0, 0.0, 0.0);
        let (mut clearance, mut changed) = (f64::INFINITY, 0);
        for k in 0..steps {
            let t = k as f64 * dt;
            let ctx = Context::new(t, &x, path).with_dt(dt).with_obstacles(Some(field));
            let cmd = if filtered { filter.control(&ctx).unwrap() } else { plain.control(&ctx).unwrap() };
            assert!(cmd.u.iter().all(|v| v.is_finite()));
            changed += usize::from(filtered && filter.mode() == MODE_FILTERED);
            x = plant.rk4_step(t, &x, &plant.saturate(&cmd.u).0, dt);
            clearance = clearance.min(field.signed_distance(&Vector2::new(x[0], x[1]), 0.2, t + dt));
        }
        (clearance, changed)
    }

    #[test]
    fn on_random_obstacle_fields_the_filter_prevents_every_collision() {
        let path = Waypoints::new(&[[0.0, 0.0], [6.0, 0.0]], &[0.0, 12.0], false).unwrap();
        let mut g = SplitMix64::new(11);
        let (mut unsafe_runs, mut interventions) = (0, 0);
        for _ in 0..20 {
            let obstacles = (0..4)
                .map(|_| {
                    let shape = if g.range(0.0, 1.0) < 0.5 {
                        Shape::Circle { radius: g.range(0.15, 0.4) }
                    } else {
                        Shape::Box { half_extents: [g.range(0.1, 0.3), g.range(0.1, 0.3)] }
                    };
                    Obstacle::fixed(shape, [g.range(1.0, 5.5), g.range(-0.3, 0.3)])
                })
                .collect();
            let field = ObstacleField::new(obstacles).unwrap();
            let (bare, _) = run(&field, &path, false, 700);
            unsafe_runs += usize::from(bare < 0.0);
            let (clearance, changed) = run(&field, &path, true, 700);
            interventions += changed;
            // A safe input always exists among static obstacles (stop): no collision, and the
            // barrier's margin holds up to the discretisation.
            assert!(clearance >= 0.0, "collision: clearance {clearance}");
        }
        assert!(unsafe_runs > 5, "the fields must challenge the bare law: {unsafe_runs} of 20 collide");
        assert!(interventions > 0);
    }

    #[test]
    fn without_an_active_barrier_the_command_is_the_inner_one_bit_for_bit() {
        let path = Waypoints::new(&[[0.0, 0.0], [6.0, 0.0]], &[0.0, 12.0], false).unwrap();
        let field =
            ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 0.3 }, [3.0, 3.0])]).unwrap();
        let mut filter = SafetyFilter::new(fl(), SafetySettings::default()).unwrap();
        let mut plain = fl();
        let mut x = Vector3::new(0.0, 0.1, 0.2);
        for k in 0..200 {
            let t = k as f64 * 0.02;
            let ctx = Context::new(t, &x, &path).with_dt(0.02).with_obstacles(Some(&field));
            let (a, b) = (filter.control(&ctx).unwrap(), plain.control(&ctx).unwrap());
            assert_eq!(a, b, "step {k}");
            assert_eq!(filter.mode(), MODE_PASS);
            x = Unicycle::<f64>::default().rk4_step(t, &x, &a.u, 0.02);
        }
    }

    #[test]
    fn bad_settings_are_typed_errors() {
        let bad = |s: SafetySettings| SafetyFilter::new(fl(), s).err().unwrap();
        let d = SafetySettings::default;
        assert!(matches!(
            bad(SafetySettings { alpha: 0.0, ..d() }),
            Error::InvalidParameter { field: "alpha", .. }
        ));
        assert!(matches!(
            bad(SafetySettings { max_obstacles: 99, ..d() }),
            Error::InvalidParameter { field: "max_obstacles", .. }
        ));
        assert!(matches!(
            bad(SafetySettings { u_min: [2.0, -1.0], ..d() }),
            Error::InvalidParameter { field: "u_min", .. }
        ));
        assert!(matches!(
            bad(SafetySettings { margin: f64::NAN, ..d() }),
            Error::NonFinite { field: "margin" }
        ));
    }
}
