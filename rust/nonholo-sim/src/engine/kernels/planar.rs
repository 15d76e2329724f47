//! The planar kernel: feedback linearisation of the look-ahead point, with or without the
//! potential field of FL + APF over static circles, `W` environments per step through the
//! core's lane forms of the field, the law, the saturation and the integrator, and the
//! obstacle monitor over the same circles; structure of arrays inside a chunk.

use nonholo::control::{ControlStatus, Controller, FeedbackLinearization, FIELD_ACTIVE_THRESHOLD};
use nonholo::integrate::Integrator;
use nonholo::math::{wrap_angle_lanes, F64Lanes, Lane, Mask};
use nonholo::models::{Dynamics, SaturateLanes, Unicycle};
use nonholo::obstacles::{ObstacleField, Shape};
use nonholo::potential::Potential;
use nonholo::reference::{RefSample, Reference};

use super::super::agent::Agent;
use super::super::batch::CHUNK;
use super::super::monitor::Collider;
use super::super::references::SampledAt;
use super::super::step::{plant_status, Scratch};
use super::{write_lane_outputs, ChunkJob, ChunkOut, Isa, LaneStep, RunLanes, Scalar, SoaStates};
use crate::system::PlanarPlant;

/// The lane kernel for a planar plant (unicycle or differential drive) under feedback
/// linearisation, optionally with the FL + APF field over the world's static circles.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PlanarLanes {
    /// The plant, as the enum (its saturation and kinematics are the variant's).
    plant: PlanarPlant,
    /// The law, with its model as the enum.
    fl: FeedbackLinearization<f64, PlanarPlant>,
    /// The FL + APF law's profile and robot radius (`None`: plain feedback linearisation).
    potential: Option<(Potential<f64>, f64)>,
    /// The world's obstacles as circles `[x, y, radius]` in obstacle order (all static
    /// circles; empty without obstacles).
    circles: Vec<[f64; 3]>,
    step: LaneStep,
}

/// The world's obstacles as static circles, `Some(empty)` without obstacles, `None` when some
/// obstacle is not a static circle (no kernel then).
fn static_circles(obstacles: Option<&ObstacleField>) -> Option<Vec<[f64; 3]>> {
    let Some(field) = obstacles else { return Some(Vec::new()) };
    field
        .obstacles()
        .iter()
        .enumerate()
        .map(|(i, o)| match o.shape {
            Shape::Circle { radius } if o.motion.is_static() => {
                let p = field.pose_at(i, 0.0).position;
                Some([p[0], p[1], radius])
            }
            _ => None,
        })
        .collect()
}

impl PlanarLanes {
    /// The kernel for `plant` under `fl` (with FL + APF's `potential` and robot radius) in a
    /// world with `obstacles`, integrated by `integrator`; `None` when the combination has no
    /// lane form (exact arcs, obstacles that are not static circles). Every environment's
    /// controller equals `fl` (the registry builds them from one spec) and keeps no memory
    /// that changes its commands, so one copy serves the chunk.
    pub(crate) fn new(
        plant: PlanarPlant,
        fl: FeedbackLinearization<f64, PlanarPlant>,
        potential: Option<(Potential<f64>, f64)>,
        obstacles: Option<&ObstacleField>,
        integrator: Integrator,
    ) -> Option<Self> {
        let step = match integrator {
            Integrator::Rk4 => LaneStep::Rk4,
            Integrator::Euler => LaneStep::Euler,
            Integrator::Exact => return None,
        };
        Some(Self { plant, fl, potential, circles: static_circles(obstacles)?, step })
    }

    /// True when `obstacles` are the circles the kernel was built for.
    pub(crate) fn handles(&self, obstacles: Option<&ObstacleField>) -> bool {
        static_circles(obstacles).is_some_and(|c| c == self.circles)
    }

    /// Runs `job` (one chunk, one block of steps) on the widest instruction set the CPU has.
    pub(crate) fn run_chunk<P, C, R, const NX: usize, const NU: usize>(&self, job: ChunkJob<'_, P, C, R, NX>)
    where
        P: Dynamics<f64, NX, NU>,
        C: Controller<f64, NX, NU>,
        R: Reference<f64>,
    {
        self.run_chunk_on::<P, C, R, NX, NU>(Isa::detect(), job);
    }

    /// [`PlanarLanes::run_chunk`] on a given instruction set, dispatching the plant's and the
    /// controller model's variants once (so their bounds are loop invariants of the kernel).
    pub(super) fn run_chunk_on<P, C, R, const NX: usize, const NU: usize>(
        &self,
        isa: Isa,
        job: ChunkJob<'_, P, C, R, NX>,
    ) where
        P: Dynamics<f64, NX, NU>,
        C: Controller<f64, NX, NU>,
        R: Reference<f64>,
    {
        macro_rules! call {
            ($q:expr, $m:expr) => {
                isa.run(Call::<_, _, _, _, _, NX, NU> { q: $q, m: $m, kernel: self, job })
            };
        }
        match (&self.plant, self.fl.model()) {
            (PlanarPlant::Unicycle(q), PlanarPlant::Unicycle(m)) => call!(q, m),
            (PlanarPlant::Unicycle(q), PlanarPlant::DiffDrive(m)) => call!(q, m),
            (PlanarPlant::DiffDrive(q), PlanarPlant::Unicycle(m)) => call!(q, m),
            (PlanarPlant::DiffDrive(q), PlanarPlant::DiffDrive(m)) => call!(q, m),
        }
    }
}

/// One chunk's kernel call with the plant's variant `Q` and the controller model's variant `M`
/// settled: what the instruction-set entry points run.
struct Call<'a, Q, M, P, C, R, const NX: usize, const NU: usize> {
    q: &'a Q,
    m: &'a M,
    kernel: &'a PlanarLanes,
    job: ChunkJob<'a, P, C, R, NX>,
}

/// A chunk's states as structure of arrays (so `W` consecutive environments load as lanes),
/// which environments are halted, and the centre distances the monitor computed at each
/// environment's current position (`norms[o·CHUNK + e]` for circle `o`; valid where `fresh[e]`):
/// the FL + APF field at the next step starts from them, as the peers' loops share them.
struct Soa {
    x: [f64; CHUNK],
    y: [f64; CHUNK],
    th: [f64; CHUNK],
    halted: [bool; CHUNK],
    norms: Vec<f64>,
    fresh: [bool; CHUNK],
}

impl SoaStates for Soa {
    fn copy_in<C, const NX: usize>(&mut self, e: usize, env: &Agent<C, NX>) {
        (self.x[e], self.y[e], self.th[e], self.halted[e]) = (env.x[0], env.x[1], env.x[2], env.halted);
    }

    fn copy_out<C, const NX: usize>(&self, e: usize, env: &mut Agent<C, NX>) {
        (env.x[0], env.x[1], env.x[2]) = (self.x[e], self.y[e], self.th[e]);
    }
}

impl<Q, M, P, C, R, const NX: usize, const NU: usize> RunLanes for Call<'_, Q, M, P, C, R, NX, NU>
where
    Q: SaturateLanes<f64, 2>,
    M: SaturateLanes<f64, 2>,
    P: Dynamics<f64, NX, NU>,
    C: Controller<f64, NX, NU>,
    R: Reference<f64>,
{
    /// Runs one chunk for one block of steps. `#[inline(always)]` so the caller's instruction
    /// set (the AVX2 entry point or the baseline one) compiles the whole loop, lane maths
    /// included.
    #[inline(always)]
    fn run<const W: usize>(self) {
        let Call { q, m, kernel, job } = self;
        let ChunkJob { plant, reference, settings, world, env0, k0, block, envs, mut out } = job;
        let n = envs.len();
        assert!(n <= CHUNK && NX == 3 && NU == 2);
        // The distance cache only serves the field (one slot per circle and environment).
        let cached = if kernel.potential.is_some() { kernel.circles.len() * CHUNK } else { 0 };
        let mut soa = Soa {
            x: [0.0; CHUNK],
            y: [0.0; CHUNK],
            th: [0.0; CHUNK],
            halted: [false; CHUNK],
            norms: vec![0.0; cached],
            fresh: [false; CHUNK],
        };
        for (e, env) in envs.iter().enumerate() {
            soa.copy_in(e, env);
        }
        let mut scratch = Scratch::<NX, NU>::new(1);
        let groups = n / W * W;
        for j in 0..block {
            let k = k0 + j;
            let t = settings.t0 + k as f64 * settings.dt;
            let cached = SampledAt::new(reference, t);
            let last = j + 1 == block;
            let lanes = Group {
                q,
                m,
                kernel,
                r: cached.cached(),
                dt: settings.dt,
                monitor: (world.robot_radius, env0, k + 1, t + settings.dt),
                last,
            };
            let scalar = Scalar { plant, reference: &cached, settings, world, env0, t, k, last };
            for i in (0..groups).step_by(W) {
                // A halted environment stays halted: its group runs one at a time from then on.
                let redo = if soa.halted[i..i + W].iter().any(|&h| h) {
                    u32::MAX
                } else {
                    lanes.step::<C, NX, W>(&mut soa, &mut envs[i..i + W], i, &mut out)
                };
                for l in (0..W).filter(|l| redo & (1 << l) != 0) {
                    scalar.run(&mut envs[i + l], &mut soa, i + l, &mut out, &mut scratch);
                    soa.fresh[i + l] = false;
                }
            }
            // The tail that fills no lane group.
            for (e, env) in envs.iter_mut().enumerate().skip(groups) {
                scalar.run(env, &mut soa, e, &mut out, &mut scratch);
                soa.fresh[e] = false;
            }
        }
        for (e, env) in envs.iter_mut().enumerate() {
            soa.copy_out(e, env);
        }
    }
}

/// What every lane group of one step shares.
struct Group<'a, Q, M> {
    /// The plant's variant.
    q: &'a Q,
    /// The controller model's variant (`fl.model()` unwrapped).
    m: &'a M,
    kernel: &'a PlanarLanes,
    r: &'a RefSample<f64>,
    dt: f64,
    /// The monitor's robot radius, the chunk's first environment, and the step and time the
    /// new states are observed at.
    monitor: (f64, usize, usize, f64),
    last: bool,
}

impl<Q: SaturateLanes<f64, 2>, M: SaturateLanes<f64, 2>> Group<'_, Q, M> {
    /// The FL + APF field on the lanes of environments `i..i + W` at `(x, y)` (`None` for plain
    /// feedback linearisation or without obstacles, as the scalar law): `Σ_i F_i` in obstacle
    /// order, from the monitor's centre distances where all `W` are fresh.
    #[inline(always)]
    fn force<const W: usize>(
        &self,
        x: F64Lanes<W>,
        y: F64Lanes<W>,
        soa: &Soa,
        i: usize,
    ) -> Option<(F64Lanes<W>, F64Lanes<W>)> {
        let (potential, radius) = self.kernel.potential.as_ref()?;
        if self.kernel.circles.is_empty() {
            return None;
        }
        let fresh = soa.fresh[i..i + W].iter().all(|&f| f);
        let (mut fx, mut fy) = (F64Lanes::splat(0.0), F64Lanes::splat(0.0));
        for (o, &[cx, cy, r]) in self.kernel.circles.iter().enumerate() {
            let (dx, dy) = (x - F64Lanes::splat(cx), y - F64Lanes::splat(cy));
            let norm =
                if fresh { F64Lanes::load(&soa.norms, o * CHUNK + i) } else { (dx * dx + dy * dy).sqrt() };
            let (ix, iy) = potential.offset_force_lanes(dx, dy, norm, r + radius);
            (fx, fy) = (fx + ix, fy + iy);
        }
        Some((fx, fy))
    }

    /// One lane group's step (environments `i..i + W`): the field, the law, both saturations
    /// and the integrator over lanes, then the monitor. Commits every lane whose step completed
    /// with a finite state; returns the bit mask of the lanes that must re-run through the
    /// scalar step instead (non-finite law output or next state).
    #[inline(always)]
    fn step<C, const NX: usize, const W: usize>(
        &self,
        soa: &mut Soa,
        envs: &mut [Agent<C, NX>],
        i: usize,
        out: &mut ChunkOut<'_>,
    ) -> u32 {
        let (x, y, th) =
            (F64Lanes::<W>::load(&soa.x, i), F64Lanes::load(&soa.y, i), F64Lanes::load(&soa.th, i));
        // One sin/cos of the heading serves the law and the integrator's first stage.
        let sin_cos = th.sin_cos();
        let force = self.force(x, y, soa, i);
        let fl = &self.kernel.fl;
        let (v, w) = fl.law_with_force_lanes(x, y, sin_cos, &self.r.pos, &self.r.vel, force);
        let mut modes = [0u8; W];
        if let Some((fx, fy)) = force {
            let norm = (fx * fx + fy * fy).sqrt();
            let active = norm.gt(F64Lanes::splat(FIELD_ACTIVE_THRESHOLD));
            for (l, mode) in modes.iter_mut().enumerate() {
                *mode = u8::from(active.lane(l));
            }
        }
        // Both saturations over all lanes (the models' lane form of their clip: on each lane
        // the scalar numbers and flags), then each lane's status from the flags by the scalar
        // rules; clipping is common in transients, so it stays packed.
        let (by_model, c1) = self.m.saturate_lanes([v, w]);
        let (by_plant, c2) = self.q.saturate_lanes(by_model);
        let mut codes = [ControlStatus::Ok.code(); W];
        // Where nothing clips, `by_plant` is `[v, w]` bit for bit; using the law's lanes then
        // lets the compiler keep the selects off the common path.
        let u = if (c1 | c2).any() {
            for (l, code) in codes.iter_mut().enumerate() {
                *code = plant_status(fl.clip_status(c1.lane(l)), c2.lane(l)).code();
            }
            by_plant
        } else {
            [v, w]
        };
        // A non-finite law output is an error of the scalar step (which re-runs those lanes);
        // the lanes are independent, so the others are unaffected.
        let mut redo = 0u32;
        if !(v.all(f64::is_finite) && w.all(f64::is_finite)) {
            for l in 0..W {
                if !(v.0[l].is_finite() && w.0[l].is_finite()) {
                    redo |= 1 << l;
                }
            }
        }
        let next = match self.kernel.step {
            LaneStep::Rk4 => Unicycle::rk4_fused_lanes([x, y, th], sin_cos, u, self.dt),
            LaneStep::Euler => Unicycle::euler_lanes([x, y, th], sin_cos, u, self.dt),
        };
        let next = [next[0], next[1], wrap_angle_lanes(next[2])];
        if !next.iter().all(|c| c.all(f64::is_finite)) {
            for l in 0..W {
                if !next.iter().all(|c| c.0[l].is_finite()) {
                    redo |= 1 << l;
                }
            }
        }
        if redo == 0 {
            next[0].store(&mut soa.x, i);
            next[1].store(&mut soa.y, i);
            next[2].store(&mut soa.th, i);
        } else {
            for l in (0..W).filter(|l| redo & (1 << l) == 0) {
                (soa.x[i + l], soa.y[i + l], soa.th[i + l]) = (next[0].0[l], next[1].0[l], next[2].0[l]);
            }
        }
        self.observe(next[0], next[1], soa, envs, i, redo);
        if self.last {
            write_lane_outputs(out, i, redo, &u, &codes, &modes);
        }
        redo
    }

    /// The obstacle monitor on the committed lanes' new positions: the clearance of the robot
    /// disc to the nearest circle, `min_i ((‖p − c_i‖ − R_i) − r)` — the numbers of the scalar
    /// monitor's exact circle contact — recorded in each environment's log; the centre
    /// distances kept for the next step's field (fresh on the committed lanes).
    #[inline(always)]
    fn observe<C, const NX: usize, const W: usize>(
        &self,
        x: F64Lanes<W>,
        y: F64Lanes<W>,
        soa: &mut Soa,
        envs: &mut [Agent<C, NX>],
        i: usize,
        redo: u32,
    ) {
        let circles = &self.kernel.circles;
        if circles.is_empty() {
            return;
        }
        let (radius, env0, step, time) = self.monitor;
        let mut best = F64Lanes::<W>::splat(f64::INFINITY);
        let mut which = [0usize; W];
        let keep = !soa.norms.is_empty();
        for (o, &[cx, cy, r]) in circles.iter().enumerate() {
            let (dx, dy) = (x - F64Lanes::splat(cx), y - F64Lanes::splat(cy));
            let norm = (dx * dx + dy * dy).sqrt();
            if keep {
                norm.store(&mut soa.norms, o * CHUNK + i);
            }
            let c = (norm - F64Lanes::splat(r)) - F64Lanes::splat(radius);
            let closer = c.lt(best);
            if closer.any() {
                for (l, w) in which.iter_mut().enumerate() {
                    if closer.lane(l) {
                        *w = o;
                    }
                }
                best = F64Lanes::select(closer, c, best);
            }
        }
        for l in 0..W {
            soa.fresh[i + l] = redo & (1 << l) == 0;
        }
        for l in (0..W).filter(|l| redo & (1 << l) == 0) {
            let who = (env0 + i + l, 0);
            envs[l].contacts.record(who, best.0[l], Some(Collider::Obstacle(which[l])), step, time);
        }
    }
}
