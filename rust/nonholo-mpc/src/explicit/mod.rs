//! Explicit MPC builder (spec `mpc-apf.md` §10): the multi-parametric QP of the condensed
//! tracking MPC (§9.2) solved off line over a parameter box, giving the piecewise-affine law
//! `u*(x) = F_i x + g_i` on critical regions `CR_i` that `nonholo::explicit` evaluates.
//!
//! Algorithm (§10.2, geometric exploration):
//! 1. the **oracle** ([`ExactBoxQp`], a primal active-set method with exact face solves) gives
//!    the active set `A(x)` at a point;
//! 2. the **critical region** of `A` comes from the KKT conditions ([`region`], §10.1): primal
//!    rows of the inactive bounds, dual rows `λ_A(x) ≥ 0`, the box rows;
//! 3. its **Chebyshev ball** (LP, [`lp`]) decides full dimension (`r ≥ r_min`; else the set is
//!    dual-degenerate: perturb the seed, do not store it); redundant rows are removed (quick
//!    box filter + LP test);
//! 4. from the Chebyshev centre of every non-box **facet**, a point `ε_step` outside is queued;
//! 5. a mandatory **coverage repair** samples the box uniformly (plus both sides of every facet
//!    centre) and restarts the exploration from any uncovered point.
//!
//! Reference counts reproduced (tests in `tests/explicit_mpc.rs`): 66 regions for the default
//! problem (Euler and ZOH, three tolerance pairs), 1357 for `ω_max = 0.6`. For the T50 variant
//! the exploration finds the prototype's 813 and the repair 8 thinner ones (821): see
//! [`BuildSettings::repair_step`].
//!
//! Regions are deduplicated by active set; for this strictly convex mpQP with LICQ the
//! full-dimensional regions are unique, so their count (66 for the default problem, §10.3) is an
//! implementation-independent regression value.

pub mod law;
pub mod lp;
pub mod oracle;
pub mod region;

pub use law::{BuildOutput, BuildStats, ExplicitMpcLaw, Facet, LawIoError, LawMeta, Region};
pub use oracle::{BoxQpSolution, ExactBoxQp, QpError};
pub use region::{HalfSpace, ParamBox, RowTag};

use crate::condensed::{CondensedError, CondensedQp, MpcWeights, NU, NX};
use crate::error_model::{aux_bounds, discretize, Discretization};
use crate::linalg::SMatrix;
use nonholo::math::SplitMix64;
use nonholo::models::UnicycleBounds;
use region::{affine_law, chebyshev_ball, facet_ball, region_rows, remove_redundant};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::{HashSet, VecDeque};

/// The problem data of one explicit law (§9.1, §10.1): the operating point, the model, the
/// weights and bounds, and the parameter box `X`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ExplicitProblem {
    /// Reference linear velocity `v_r` (m/s). Default 0.45.
    pub v_r: f64,
    /// Reference angular velocity `ω_r` (rad/s). Default −0.3.
    pub omega_r: f64,
    /// Sampling period `T` (s). Default 0.02.
    pub period: f64,
    /// Discretisation of the error model (§8.5). Default Euler.
    pub discretization: Discretization,
    /// Weights, horizon and input bounds (§9.1 defaults; flat in serialized data).
    #[serde(flatten)]
    pub weights: MpcWeights,
    /// Parameter box `X`, lower corner. Default `(−1.5, −1.5, −π/2)`.
    pub box_lo: [f64; NX],
    /// Upper corner. Default `(1.5, 1.5, π/2)`.
    pub box_hi: [f64; NX],
}

impl Default for ExplicitProblem {
    fn default() -> Self {
        let h = core::f64::consts::FRAC_PI_2;
        Self {
            v_r: 0.45,
            omega_r: -0.3,
            period: 0.02,
            discretization: Discretization::Euler,
            weights: MpcWeights::default(),
            box_lo: [-1.5, -1.5, -h],
            box_hi: [1.5, 1.5, h],
        }
    }
}

impl ExplicitProblem {
    /// Checks the scalars and the box (the weights are checked by [`CondensedQp::new`]).
    ///
    /// # Errors
    /// [`BuildError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), BuildError> {
        let bad =
            |field: &'static str, reason: &'static str| Err(BuildError::InvalidParameter { field, reason });
        if !self.v_r.is_finite() {
            return bad("v_r", "must be finite");
        }
        if !self.omega_r.is_finite() {
            return bad("omega_r", "must be finite");
        }
        if !(self.period.is_finite() && self.period > 0.0) {
            return bad("period", "must be finite and > 0");
        }
        if !(0..NX).all(|i| self.box_lo[i].is_finite() && self.box_hi[i].is_finite()) {
            return bad("box", "must be finite");
        }
        if !(0..NX).all(|i| self.box_lo[i] < self.box_hi[i]) {
            return bad("box", "box_lo must be < box_hi");
        }
        Ok(())
    }

    /// The discrete model `(A, B)` (§8.5).
    pub fn model(&self) -> (SMatrix<f64, NX, NX>, SMatrix<f64, NX, NU>) {
        discretize(self.v_r, self.omega_r, self.period, self.discretization)
    }

    /// The condensed QP (§9.2).
    ///
    /// # Errors
    /// [`BuildError::Condensed`] for bad weights.
    pub fn condensed(&self) -> Result<CondensedQp, BuildError> {
        let (a, b) = self.model();
        CondensedQp::new(&a, &b, &self.weights).map_err(BuildError::Condensed)
    }

    /// The parameter box.
    pub fn param_box(&self) -> ParamBox {
        ParamBox { lo: self.box_lo, hi: self.box_hi }
    }

    /// SHA-256 of the problem data: the little-endian bytes of `v_r, ω_r, T, N`, the
    /// discretisation tag, `A`, `B` (row-major), `diag Q, diag R, diag P, u̲, ū`, the box, after
    /// the domain string `nonholo-explicit-mpc/v1`.
    pub fn hash(&self) -> [u8; 32] {
        let mut h = Sha256::new();
        h.update(b"nonholo-explicit-mpc/v1");
        let mut f = |v: f64| h.update(v.to_le_bytes());
        f(self.v_r);
        f(self.omega_r);
        f(self.period);
        f(self.weights.horizon as f64);
        f(match self.discretization {
            Discretization::Euler => 0.0,
            Discretization::ZeroOrderHold => 1.0,
        });
        let (a, b) = self.model();
        for i in 0..NX {
            (0..NX).for_each(|j| f(a[(i, j)]));
        }
        for i in 0..NX {
            (0..NU).for_each(|j| f(b[(i, j)]));
        }
        let w = &self.weights;
        for v in w.q.iter().chain(&w.r).chain(&w.p).chain(&w.u_min).chain(&w.u_max) {
            f(*v);
        }
        for v in self.box_lo.iter().chain(&self.box_hi) {
            f(*v);
        }
        h.finalize().into()
    }
}

impl ExplicitProblem {
    /// This problem moved to the operating point `(v_r, ω_r)`: the model and the auxiliary
    /// bounds (from `limits`) follow the velocities; weights, horizon, period and box stay.
    pub fn at_operating_point(&self, v_r: f64, omega_r: f64, limits: &UnicycleBounds<f64>) -> Self {
        let (u_min, u_max) = aux_bounds(limits, v_r, omega_r);
        Self { v_r, omega_r, weights: MpcWeights { u_min, u_max, ..self.weights.clone() }, ..self.clone() }
    }
}

/// Everything one explicit-MPC build takes, as one serde-able value (the keyword arguments of
/// the Python `ExplicitMpc.build`): the problem, the builder's tolerances, and optionally the
/// physical `limits` whose §9.1 mapping at `(v_r, ω_r)` replaces `u_min` / `u_max`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct BuildSpec {
    /// The problem (flat: `v_r`, `omega_r`, `period`, `discretization`, `horizon`, `q`, `r`,
    /// `p`, `u_min`, `u_max`, `box_lo`, `box_hi`).
    #[serde(flatten)]
    pub problem: ExplicitProblem,
    /// The builder's tolerances and budgets (flat).
    #[serde(flatten)]
    pub settings: BuildSettings,
    /// Physical limits `{ v_min, v_max, omega_max }`: when given, the input box is their
    /// mapping at the operating point (§9.1, [`aux_bounds`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<UnicycleBounds<f64>>,
}

impl BuildSpec {
    /// The problem with the limits applied.
    pub fn resolved_problem(&self) -> ExplicitProblem {
        match &self.limits {
            None => self.problem.clone(),
            Some(l) => self.problem.at_operating_point(self.problem.v_r, self.problem.omega_r, l),
        }
    }
}

/// Builds one law per node of `grid` (§11.3 option 1), node `i` at
/// `template.at_operating_point(grid.node(i), limits)`, in node order (as
/// [`nonholo::explicit::ScheduledLaw`] expects). `progress(node, p)` reports each build.
///
/// # Errors
/// The first node's [`BuildError`].
pub fn build_schedule(
    grid: &nonholo::explicit::SchedulingGrid,
    template: &ExplicitProblem,
    limits: &UnicycleBounds<f64>,
    settings: &BuildSettings,
    mut progress: impl FnMut(usize, Progress),
) -> Result<Vec<ExplicitMpcLaw>, BuildError> {
    (0..grid.n_nodes())
        .map(|i| {
            let (v_r, omega_r) = grid.node(i).unwrap_or((template.v_r, template.omega_r));
            let problem = template.at_operating_point(v_r, omega_r, limits);
            build(&problem, settings, |p| progress(i, p)).map(|o| o.law)
        })
        .collect()
}

/// Tolerances and budgets of the builder (§10.2 defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BuildSettings {
    /// Step out of a facet centre along its normal. Default `1e-5`.
    pub eps_step: f64,
    /// Minimum Chebyshev radius of a stored (full-dimensional) region. Default `1e-7`.
    pub r_min: f64,
    /// Membership tolerance of the exploration's "already covered" test. Default `1e-9`.
    pub tol_in: f64,
    /// Redundancy tolerance of the LP test. Default `1e-9`.
    pub tol_red: f64,
    /// Facets with a Chebyshev radius below this are not stepped out of. Default `1e-9`.
    pub facet_min_radius: f64,
    /// Perturbation scale for a dual-degenerate seed (3 points, Gaussian). Default `1e-6`.
    pub perturbation: f64,
    /// Step of the repair's facet step-out points (both sides of every facet centre). Default
    /// `1e-7`. The spec's text steps by `ε_step`; a step far below it lands in regions thinner
    /// than `ε_step`, which the exploration jumps over (variant T50: 8 regions of radius
    /// 2–6·10⁻⁶, so 821 regions where the prototype reports 813). `repair_step = eps_step`
    /// restores the spec's version.
    pub repair_step: f64,
    /// Uniform samples of the coverage repair (`M_cov`). Default `100_000`.
    pub coverage_samples: usize,
    /// Rounds of coverage repair at most. Default 5.
    pub max_coverage_rounds: usize,
    /// Abort above this many regions. Default `20_000`.
    pub max_regions: usize,
    /// Seed of the perturbations and coverage samples. Default `0x5eed`.
    pub seed: u64,
}

impl Default for BuildSettings {
    fn default() -> Self {
        Self {
            eps_step: 1e-5,
            r_min: 1e-7,
            tol_in: 1e-9,
            tol_red: 1e-9,
            facet_min_radius: 1e-9,
            perturbation: 1e-6,
            repair_step: 1e-7,
            coverage_samples: 100_000,
            max_coverage_rounds: 5,
            max_regions: 20_000,
            seed: 0x5eed,
        }
    }
}

impl BuildSettings {
    /// Checks that every tolerance is finite and positive and `eps_step > tol_in`.
    ///
    /// # Errors
    /// [`BuildError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), BuildError> {
        let pos = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(BuildError::InvalidParameter { field, reason: "must be finite and > 0" })
            }
        };
        pos("eps_step", self.eps_step)?;
        pos("r_min", self.r_min)?;
        pos("tol_in", self.tol_in)?;
        pos("tol_red", self.tol_red)?;
        pos("facet_min_radius", self.facet_min_radius)?;
        pos("perturbation", self.perturbation)?;
        pos("repair_step", self.repair_step)?;
        if self.eps_step <= self.tol_in {
            return Err(BuildError::InvalidParameter { field: "eps_step", reason: "must exceed tol_in" });
        }
        Ok(())
    }
}

/// Progress of a build, passed to the callback after each stored region and each repair round.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Regions stored so far.
    pub regions: usize,
    /// Points waiting in the exploration queue.
    pub queued: usize,
    /// Points taken from the queue so far.
    pub visited: usize,
}

/// Why a build failed.
#[derive(Debug, Clone, PartialEq)]
pub enum BuildError {
    /// A problem or settings field is invalid.
    InvalidParameter {
        /// The field.
        field: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// The condensed QP refused the weights.
    Condensed(CondensedError),
    /// The oracle failed at a point.
    Oracle {
        /// The error.
        error: QpError,
        /// The point.
        x: [f64; NX],
    },
    /// More regions than `max_regions`.
    TooManyRegions(usize),
}

impl core::fmt::Display for BuildError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::InvalidParameter { field, reason } => write!(f, "invalid parameter `{field}`: {reason}"),
            Self::Condensed(e) => write!(f, "{e}"),
            Self::Oracle { error, x } => write!(f, "QP oracle failed at {x:?}: {error}"),
            Self::TooManyRegions(n) => write!(f, "more than {n} regions (raise max_regions)"),
        }
    }
}

impl std::error::Error for BuildError {}

/// A region during the build.
pub(crate) struct Built {
    pub active: Vec<usize>,
    pub rows: Vec<HalfSpace>,
    pub gain: crate::linalg::DMatrix<f64>,
    pub offset: crate::linalg::DVector<f64>,
    pub center: [f64; NX],
    pub radius: f64,
    pub facets: Vec<(usize, [f64; NX], f64)>,
}

impl Built {
    fn contains(&self, x: &[f64; NX], tol: f64) -> bool {
        self.rows.iter().all(|r| r.violation(x) <= tol)
    }
}

struct Explorer<'s> {
    qp: ExactBoxQp,
    x_box: ParamBox,
    settings: &'s BuildSettings,
    regions: Vec<Built>,
    seen: HashSet<Vec<usize>>,
    queue: VecDeque<[f64; NX]>,
    /// The probes' uniforms and normals (seeded: the build is deterministic).
    rng: SplitMix64,
    stats: BuildStats,
}

impl Explorer<'_> {
    fn covered(&self, x: &[f64; NX]) -> bool {
        self.regions.iter().any(|r| r.contains(x, self.settings.tol_in))
    }

    fn run(&mut self, progress: &mut dyn FnMut(Progress)) -> Result<(), BuildError> {
        while let Some(x) = self.queue.pop_front() {
            self.stats.visited += 1;
            if self.covered(&x) {
                continue;
            }
            self.stats.oracle_calls += 1;
            let sol = self.qp.solve(&x).map_err(|error| BuildError::Oracle { error, x })?;
            if !self.seen.insert(sol.active.clone()) {
                continue;
            }
            let full = affine_law(&self.qp, &sol.active).and_then(|law| {
                let rows = region_rows(&self.qp, &sol.active, &law, &self.x_box)?;
                self.stats.lps += 1;
                let (c, r) = chebyshev_ball(&rows, &self.x_box)?;
                (r >= self.settings.r_min).then_some((law, rows, c, r))
            });
            let Some((law, mut rows, center, radius)) = full else {
                // Lower-dimensional (dual-degenerate) set: not stored; perturb the seed.
                self.stats.degenerate += 1;
                for _ in 0..3 {
                    let p: [f64; NX] =
                        core::array::from_fn(|i| x[i] + self.settings.perturbation * self.rng.normal());
                    self.queue.push_back(self.x_box.clip(&p));
                }
                continue;
            };
            self.stats.lps += remove_redundant(&mut rows, &self.x_box, self.settings.tol_red);
            let mut facets = Vec::new();
            for j in 0..rows.len() {
                if matches!(rows[j].tag, RowTag::Box(_)) {
                    continue;
                }
                self.stats.lps += 1;
                let Some((xf, rf)) = facet_ball(&rows, j, &self.x_box) else { continue };
                if rf < self.settings.facet_min_radius {
                    continue;
                }
                facets.push((j, xf, rf));
                let out: [f64; NX] = core::array::from_fn(|i| xf[i] + self.settings.eps_step * rows[j].a[i]);
                if self.x_box.contains(&out) {
                    self.queue.push_back(out);
                }
            }
            self.regions.push(Built {
                active: sol.active,
                rows,
                gain: law.gain,
                offset: law.offset,
                center,
                radius,
                facets,
            });
            if self.regions.len() > self.settings.max_regions {
                return Err(BuildError::TooManyRegions(self.settings.max_regions));
            }
            progress(Progress {
                regions: self.regions.len(),
                queued: self.queue.len(),
                visited: self.stats.visited,
            });
        }
        Ok(())
    }

    /// Uniform samples plus both step-out points (at `repair_step`) of every facet centre, those
    /// that no region covers.
    fn uncovered(&mut self) -> Vec<[f64; NX]> {
        let mut pts = Vec::new();
        for _ in 0..self.settings.coverage_samples {
            let x: [f64; NX] = core::array::from_fn(|i| {
                self.x_box.lo[i] + (self.x_box.hi[i] - self.x_box.lo[i]) * self.rng.uniform()
            });
            pts.push(x);
        }
        // A step far below ε_step lands in a thin neighbour that ε_step jumps over.
        let step = self.settings.repair_step;
        for r in &self.regions {
            for (j, xf, _) in &r.facets {
                for s in [1.0, -1.0] {
                    let p: [f64; NX] = core::array::from_fn(|i| xf[i] + s * step * r.rows[*j].a[i]);
                    if self.x_box.contains(&p) {
                        pts.push(p);
                    }
                }
            }
        }
        pts.retain(|p| !self.covered(p));
        pts
    }
}

/// Builds the explicit law of `problem` (§10.2), reporting progress to `progress`.
///
/// # Errors
/// [`BuildError`] for invalid data, an oracle failure or too many regions.
pub fn build(
    problem: &ExplicitProblem,
    settings: &BuildSettings,
    mut progress: impl FnMut(Progress),
) -> Result<BuildOutput, BuildError> {
    let start = std::time::Instant::now();
    problem.validate()?;
    settings.validate()?;
    let cq = problem.condensed()?;
    let qp = ExactBoxQp::new(&cq).map_err(|error| BuildError::Oracle { error, x: [0.0; NX] })?;
    let x_box = problem.param_box();
    let mut ex = Explorer {
        qp,
        x_box,
        settings,
        regions: Vec::new(),
        seen: HashSet::new(),
        queue: VecDeque::new(),
        rng: SplitMix64::new(settings.seed),
        stats: BuildStats::default(),
    };
    ex.queue.push_back(core::array::from_fn(|i| 0.5 * (x_box.lo[i] + x_box.hi[i])));
    ex.run(&mut progress)?;
    ex.stats.regions_before_repair = ex.regions.len();
    for _ in 0..settings.max_coverage_rounds {
        let holes = ex.uncovered();
        if holes.is_empty() {
            break;
        }
        ex.stats.repair_rounds += 1;
        ex.stats.repair_points += holes.len();
        ex.queue.extend(holes);
        ex.run(&mut progress)?;
    }
    ex.stats.uncovered_after_repair = ex.uncovered().len();
    ex.stats.elapsed_s = start.elapsed().as_secs_f64();
    let stats = ex.stats.clone();
    let law = ExplicitMpcLaw::assemble(problem, settings, &ex.regions, &x_box);
    Ok(BuildOutput { law, stats })
}
