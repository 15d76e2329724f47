//! [`FormationSim`]: `N` formations of `K` robots (formation §3 per step), spread over threads;
//! formations never interact, so a batch equals `N` single runs bit for bit.

use std::sync::Arc;

use nonholo::formation::{
    AmongObstacles, FormationDynamics, FormationModel, PlanPoint, RobotStep, SphericalFormationModel,
};
use nonholo::math::Vector2;
use nonholo::obstacles::ObstacleField;
use rayon::prelude::*;

use super::record::{ConvoyWindow, FormationMetricSettings, FormationTrajectory, MetricSums, Record};
use super::spec::FormationSpec;
use crate::engine::kernels::{self, Isa, RunLanes};
use crate::system::SpecError;

/// The most values a [`Record::Full`] batch may hold (`T·N·K·` the per-robot values, ~2 GB).
pub const MAX_RECORDED: usize = 1 << 28;

/// The most steps of a run.
pub const MAX_STEPS: usize = 10_000_000;

/// The most formations of a batch.
pub const MAX_FORMATIONS: usize = 10_000_000;

/// Formations per lane group of the formation step: the lane kernels' group (one AVX-512
/// register, two AVX2 ones).
const LANES: usize = kernels::LANES;

/// The most steps whose plan points a batch tabulates before its formations run (~3.7 MB);
/// later steps compute theirs in each formation.
const MAX_PLAN_TABLE: usize = 1 << 16;

/// `N` formations sharing one model and one obstacle field, each from its own start poses:
/// differential-drive robots, or spherical ones (`spec.spherical`).
///
/// ```
/// use nonholo_sim::formation::{FormationSim, FormationSpec, Record};
/// let spec = FormationSpec::default();
/// let sim = FormationSim::new(&spec, None).unwrap();
/// let run = sim.rollout(4000, Record::Full, true).unwrap();
/// // FLC, no obstacles: every robot within 0.15 m of its virtual robot after 10 s.
/// assert!(run.metrics.iter().all(|m| m.max_error_settled < 0.15));
/// ```
pub struct FormationSim {
    kind: Kind,
    field: Arc<ObstacleField>,
    starts: Vec<Vec<[f64; 3]>>,
    metrics: FormationMetricSettings,
}

/// The formation's robots.
enum Kind {
    DiffDrive(Box<FormationModel>),
    Spherical(Box<SphericalFormationModel>),
}

/// One formation's run, before the batch is assembled.
struct OneRun {
    pose: Vec<f64>,
    target: Vec<f64>,
    command: Vec<f64>,
    wheels: Vec<f64>,
    weights: Vec<f64>,
    flags: Vec<u8>,
    robot_clearance: Vec<f64>,
    obstacle_clearance: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    convoy: Vec<u8>,
    sums: Vec<MetricSums>,
    windows: Vec<ConvoyWindow>,
}

impl FormationSim {
    /// The formations of `spec`, one per row of `starts` (`None`: one formation at
    /// `spec.starts`).
    ///
    /// # Errors
    /// [`SpecError`] naming the field (`starts[e]` for a bad start row).
    pub fn new(spec: &FormationSpec, starts: Option<Vec<Vec<[f64; 3]>>>) -> Result<Self, SpecError> {
        let field = Arc::new(spec.field()?);
        let kind = if spec.spherical.is_some() {
            Kind::Spherical(Box::new(spec.spherical_model(field.clone())?))
        } else {
            Kind::DiffDrive(Box::new(spec.model()?))
        };
        let starts = match starts {
            Some(rows) => {
                if rows.is_empty() || rows.len() > MAX_FORMATIONS {
                    return Err(SpecError::invalid(
                        "starts",
                        format!("needs 1..={MAX_FORMATIONS} formations"),
                    ));
                }
                for (e, row) in rows.iter().enumerate() {
                    spec.check_starts(row, &format!("starts[{e}]"))?;
                }
                rows
            }
            None => {
                spec.check_starts(&spec.starts, "starts")?;
                vec![spec.starts.clone()]
            }
        };
        Ok(Self { kind, field, starts, metrics: FormationMetricSettings::default() })
    }

    /// The same batch with metric settings `metrics`.
    pub fn with_metrics(mut self, metrics: FormationMetricSettings) -> Self {
        self.metrics = metrics;
        self
    }

    /// The differential-drive model (`None` for spherical robots).
    pub fn model(&self) -> Option<&FormationModel> {
        match &self.kind {
            Kind::DiffDrive(m) => Some(m),
            Kind::Spherical(_) => None,
        }
    }

    /// The spherical-robot model (`None` for differential drives).
    pub fn spherical(&self) -> Option<&SphericalFormationModel> {
        match &self.kind {
            Kind::Spherical(m) => Some(m),
            Kind::DiffDrive(_) => None,
        }
    }

    /// Robots per formation `K`.
    pub fn robots(&self) -> usize {
        self.starts[0].len()
    }

    /// The obstacles.
    pub fn field(&self) -> &ObstacleField {
        &self.field
    }

    /// Formations `N`.
    pub fn len(&self) -> usize {
        self.starts.len()
    }

    /// True without formations (never: [`FormationSim::new`] needs one).
    pub fn is_empty(&self) -> bool {
        self.starts.is_empty()
    }

    /// Runs every formation for `steps` steps.
    ///
    /// # Errors
    /// [`SpecError::Invalid`] at `steps` for 0 or more than [`MAX_STEPS`] steps, or when a full
    /// record would exceed [`MAX_RECORDED`] values.
    pub fn rollout(
        &self,
        steps: usize,
        record: Record,
        parallel: bool,
    ) -> Result<FormationTrajectory, SpecError> {
        if steps == 0 || steps > MAX_STEPS {
            return Err(SpecError::invalid("steps", format!("must be in 1..={MAX_STEPS}")));
        }
        let (n, k) = (self.starts.len(), self.robots());
        if record == Record::Full {
            let values = steps.saturating_mul(n).saturating_mul(k).saturating_mul(24);
            if values > MAX_RECORDED {
                return Err(SpecError::invalid(
                    "steps",
                    format!("a full record of {n} formations x {steps} steps is too large; use record = \"final\""),
                ));
            }
        }
        Ok(match &self.kind {
            Kind::DiffDrive(model) => {
                self.batch(&AmongObstacles { model: &**model, field: &self.field }, steps, record, parallel)
            }
            Kind::Spherical(model) => self.batch(&**model, steps, record, parallel),
        })
    }

    /// Every formation of `model`. The leader's plan is the same in every formation: its
    /// points are computed once for the batch (up to [`MAX_PLAN_TABLE`] steps).
    fn batch<M: FormationDynamics + Sync>(
        &self,
        model: &M,
        steps: usize,
        record: Record,
        parallel: bool,
    ) -> FormationTrajectory {
        let plan: Vec<PlanPoint> =
            (0..steps.min(MAX_PLAN_TABLE)).map(|k| model.plan_point(k as u64)).collect();
        // Groups of `LANES` formations step together; the rest one by one (the same bits).
        let run = |group: &[Vec<[f64; 3]>]| {
            if group.len() == LANES {
                let mut runs = Vec::new();
                let call = GroupCall { sim: self, model, group, steps, record, plan: &plan, runs: &mut runs };
                Isa::detect().run(call);
                runs
            } else {
                group
                    .iter()
                    .flat_map(|one| {
                        self.run_group::<M, 1>(model, core::slice::from_ref(one), steps, record, &plan)
                    })
                    .collect()
            }
        };
        let groups = self.starts.chunks(LANES);
        let runs: Vec<OneRun> = if parallel {
            groups.collect::<Vec<_>>().into_par_iter().flat_map_iter(run).collect()
        } else {
            groups.flat_map(run).collect()
        };
        self.assemble(runs, steps, record, model.dt())
    }

    /// `W` formations stepped together (`plan`: the plan points of the first steps), one run
    /// each.
    #[inline(always)]
    fn run_group<M: FormationDynamics, const W: usize>(
        &self,
        model: &M,
        starts: &[Vec<[f64; 3]>],
        steps: usize,
        record: Record,
        plan: &[PlanPoint],
    ) -> Vec<OneRun> {
        let k = self.robots();
        let dt = model.dt();
        let full = record == Record::Full;
        let rows = if full { steps } else { 0 };
        let mut runs: Vec<OneRun> = (0..W)
            .map(|_| OneRun {
                pose: Vec::with_capacity(if full { (steps + 1) * k * 3 } else { k * 3 }),
                target: Vec::with_capacity(rows * k * 3),
                command: Vec::with_capacity(rows * k * 2),
                wheels: Vec::with_capacity(rows * k * 2),
                weights: Vec::with_capacity(rows * k * 3),
                flags: Vec::with_capacity(rows * k),
                robot_clearance: Vec::with_capacity((rows + 1) * k),
                obstacle_clearance: Vec::with_capacity((rows + 1) * k),
                p: Vec::with_capacity(rows * (k - 1)),
                q: Vec::with_capacity(rows * (k - 1)),
                convoy: Vec::with_capacity(rows * (k - 1)),
                sums: vec![MetricSums::default(); k],
                windows: vec![ConvoyWindow::default(); k - 1],
            })
            .collect();
        // Start poses are validated by `new`: `start` cannot fail.
        let mut states: Vec<M::State> = starts
            .iter()
            .map(|s| match model.start(s, steps) {
                Ok(s) => s,
                Err(_) => unreachable!("start poses are checked by FormationSim::new"),
            })
            .collect();
        let mut out = vec![RobotStep::default(); W * k];
        let mut clear = vec![(0.0, 0.0); k];
        let mut before = vec![([0.0; 3], [0.0; 2]); W * k];
        let mut clears = vec![(0.0, 0.0); W * k];
        for step in 0..steps {
            let t = model.time(step as u64);
            for (l, state) in states.iter().enumerate() {
                self.clearances(model, state, t, &mut clears[l * k..(l + 1) * k]);
                for i in 0..k {
                    before[l * k + i] = (model.pose(state, i), model.actuators(state, i));
                }
            }
            let point = plan.get(step).copied().unwrap_or_else(|| model.plan_point(step as u64));
            model.step_group::<W>(&mut states, &point, &mut out);
            for (l, (run, state)) in runs.iter_mut().zip(&states).enumerate() {
                let (out, before, clear) =
                    (&out[l * k..(l + 1) * k], &before[l * k..(l + 1) * k], &clears[l * k..(l + 1) * k]);
                for i in 0..k {
                    let (pose, wheels) = before[i];
                    run.sums[i].add(&self.metrics, t, dt, pose, &out[i], wheels, clear[i].0, clear[i].1);
                }
                for (w, slot) in run.windows.iter_mut().zip(model.slots(state)) {
                    w.add(t, slot);
                }
                if full {
                    for i in 0..k {
                        run.pose.extend_from_slice(&before[i].0);
                        run.target.extend_from_slice(&out[i].target);
                        run.command.extend_from_slice(&out[i].command);
                        run.wheels.extend_from_slice(&out[i].wheels);
                        run.weights.extend_from_slice(&out[i].weights);
                        run.flags.push(
                            u8::from(out[i].stopped)
                                | (u8::from(out[i].saturated) << 1)
                                | (u8::from(out[i].crossing) << 2),
                        );
                        run.robot_clearance.push(clear[i].0);
                        run.obstacle_clearance.push(clear[i].1);
                    }
                    for slot in model.slots(state) {
                        run.p.push(slot.p);
                        run.q.push(slot.q);
                        run.convoy.push(u8::from(slot.convoy));
                    }
                }
            }
        }
        let t = model.time(steps as u64);
        for (run, state) in runs.iter_mut().zip(&states) {
            self.clearances(model, state, t, &mut clear);
            for (i, &(robot, obstacle)) in clear.iter().enumerate() {
                run.pose.extend_from_slice(&model.pose(state, i));
                run.sums[i].clearances(robot, obstacle);
                if full {
                    run.robot_clearance.push(robot);
                    run.obstacle_clearance.push(obstacle);
                }
            }
        }
        runs
    }

    /// Each robot's clearance to the nearest other robot and to the nearest enlarged obstacle
    /// (each pair's distance computed once: it is the same both ways).
    fn clearances<M: FormationDynamics>(&self, model: &M, state: &M::State, t: f64, out: &mut [(f64, f64)]) {
        let b = model.radius();
        let field = (!self.field.is_empty()).then_some(&*self.field);
        for (i, slot) in out.iter_mut().enumerate() {
            let r = model.pose(state, i);
            let obstacle =
                field.map_or(f64::INFINITY, |f| f.signed_distance(&Vector2::new(r[0], r[1]), b, t));
            *slot = (f64::INFINITY, obstacle);
        }
        for i in 0..out.len() {
            let r = model.pose(state, i);
            for j in i + 1..out.len() {
                let o = model.pose(state, j);
                let (dx, dy) = (o[0] - r[0], o[1] - r[1]);
                let d = (dx * dx + dy * dy).sqrt() - 2.0 * b;
                out[i].0 = out[i].0.min(d);
                out[j].0 = out[j].0.min(d);
            }
        }
    }

    /// The batch arrays `(T, N, K, ·)` from the formations' `(T, K, ·)` ones.
    fn assemble(&self, runs: Vec<OneRun>, steps: usize, record: Record, dt: f64) -> FormationTrajectory {
        let (n, k) = (runs.len(), self.robots());
        let rows = if record == Record::Full { steps } else { 0 };
        let f = k - 1;
        let pose_rows = if record == Record::Full { steps + 1 } else { 1 };
        let clear_rows = if record == Record::Full { steps + 1 } else { 0 };
        FormationTrajectory {
            steps,
            n,
            k,
            dt,
            spherical: matches!(self.kind, Kind::Spherical(_)),
            pose: to_batch(&runs, pose_rows, k * 3, &|r| &r.pose),
            target: to_batch(&runs, rows, k * 3, &|r| &r.target),
            command: to_batch(&runs, rows, k * 2, &|r| &r.command),
            wheels: to_batch(&runs, rows, k * 2, &|r| &r.wheels),
            weights: to_batch(&runs, rows, k * 3, &|r| &r.weights),
            flags: to_batch(&runs, rows, k, &|r| &r.flags),
            robot_clearance: to_batch(&runs, clear_rows, k, &|r| &r.robot_clearance),
            obstacle_clearance: to_batch(&runs, clear_rows, k, &|r| &r.obstacle_clearance),
            p: if f > 0 { to_batch(&runs, rows, f, &|r| &r.p) } else { Vec::new() },
            q: if f > 0 { to_batch(&runs, rows, f, &|r| &r.q) } else { Vec::new() },
            convoy: if f > 0 { to_batch(&runs, rows, f, &|r| &r.convoy) } else { Vec::new() },
            metrics: runs.iter().flat_map(|r| r.sums.iter().map(|s| s.finish(dt))).collect(),
            windows: runs.iter().flat_map(|r| r.windows.iter().copied()).collect(),
        }
    }
}

/// One group of [`LANES`] formations, run in the build for the CPU's instruction set (the
/// lane arithmetic packed into AVX2 or AVX-512 registers; no fused multiply-add, so every
/// build gives the same bits).
struct GroupCall<'a, M> {
    sim: &'a FormationSim,
    model: &'a M,
    group: &'a [Vec<[f64; 3]>],
    steps: usize,
    record: Record,
    plan: &'a [PlanPoint],
    runs: &'a mut Vec<OneRun>,
}

impl<M: FormationDynamics> RunLanes for GroupCall<'_, M> {
    #[inline(always)]
    fn run<const W: usize>(self) {
        *self.runs = self.sim.run_group::<M, W>(self.model, self.group, self.steps, self.record, self.plan);
    }
}

/// The batch layout `(rows, N, per)` of the formations' `(rows, per)` buffers `get(run)`.
fn to_batch<T: Copy + Default>(
    runs: &[OneRun],
    rows: usize,
    per: usize,
    get: &dyn Fn(&OneRun) -> &[T],
) -> Vec<T> {
    let n = runs.len();
    let mut all = vec![T::default(); rows * n * per];
    for (e, r) in runs.iter().enumerate() {
        for (t, chunk) in get(r).chunks_exact(per).enumerate() {
            all[(t * n + e) * per..][..per].copy_from_slice(chunk);
        }
    }
    all
}
