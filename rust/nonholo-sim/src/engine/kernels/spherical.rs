//! The spherical-robot kernel: Model O's torque plant (`SphericalDynamic`, level platform)
//! under a torque cascade whose law is Model O's centre-point law without obstacles
//! ([`LevelCascade`]), with RK4: `W` environments per step through the core's lane forms of the
//! cascade ([`LevelCascade::motion_lanes`], [`LevelCascade::torque_lanes`]), the two clamps and
//! the integrator ([`SphericalDynamic::level_rk4_lanes`]), structure of arrays inside a chunk.
//! Model O needs no trigonometry of the state, so the whole step is packed arithmetic.

use nonholo::control::{ControlStatus, Controller, KinematicLaw, LevelCascade, TorqueCascade};
use nonholo::integrate::Integrator;
use nonholo::math::{all_finite, clamp_lanes, wrap_angle_lanes, F64Lanes, Lane, Mask};
use nonholo::models::{Dynamics, SaturateLanes, SphericalDynamic, SphericalModel};
use nonholo::reference::{RefSample, Reference};

use super::super::agent::Agent;
use super::super::batch::CHUNK;
use super::super::references::SampledAt;
use super::super::step::{plant_status, Scratch};
use super::{write_lane_outputs, ChunkJob, ChunkOut, Isa, RunLanes, Scalar, SoaStates};

/// The lane kernel for Model O's torque plant under a [`LevelCascade`] with RK4.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SphericalLanes {
    plant: SphericalDynamic<f64>,
    cascade: LevelCascade<f64>,
}

impl SphericalLanes {
    /// The kernel for `plant` under `cascade` integrated by `integrator`, or `None` when the
    /// combination has no lane form (another integrator, Model L, a law that is not Model O's
    /// centre-point law without obstacles). Every environment's controller equals `cascade`
    /// (the registry builds them from one spec), and the cascade's output does not depend on
    /// its memory (the last record, for logs), so one copy of its constants serves the batch.
    /// (The environments' records are not updated by the lane steps; a batch never exposes
    /// its controllers.)
    pub(crate) fn new<K: KinematicLaw<f64>>(
        plant: SphericalDynamic<f64>,
        cascade: &TorqueCascade<K, f64>,
        integrator: Integrator,
    ) -> Option<Self> {
        if integrator != Integrator::Rk4 || plant.robot().model() != SphericalModel::Level {
            return None;
        }
        Some(Self { plant, cascade: *cascade.level()? })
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

    /// [`SphericalLanes::run_chunk`] on a given instruction set.
    pub(super) fn run_chunk_on<P, C, R, const NX: usize, const NU: usize>(
        &self,
        isa: Isa,
        job: ChunkJob<'_, P, C, R, NX>,
    ) where
        P: Dynamics<f64, NX, NU>,
        C: Controller<f64, NX, NU>,
        R: Reference<f64>,
    {
        isa.run(Call::<P, C, R, NX, NU> { kernel: self, job });
    }
}

/// One chunk's kernel call.
struct Call<'a, P, C, R, const NX: usize, const NU: usize> {
    kernel: &'a SphericalLanes,
    job: ChunkJob<'a, P, C, R, NX>,
}

/// A chunk's states as structure of arrays, and which environments are halted.
struct Soa {
    z: [[f64; CHUNK]; 7],
    halted: [bool; CHUNK],
}

impl SoaStates for Soa {
    fn copy_in<C, const NX: usize>(&mut self, e: usize, env: &Agent<C, NX>) {
        for (c, zc) in self.z.iter_mut().enumerate() {
            zc[e] = env.x[c];
        }
        self.halted[e] = env.halted;
    }

    fn copy_out<C, const NX: usize>(&self, e: usize, env: &mut Agent<C, NX>) {
        for (c, zc) in self.z.iter().enumerate() {
            env.x[c] = zc[e];
        }
    }
}

/// True when position, velocity and acceleration of `r` are finite (the laws' requirement).
fn sample_finite(r: &RefSample<f64>) -> bool {
    all_finite(&r.pos) && all_finite(&r.vel) && all_finite(&r.acc)
}

impl<P, C, R, const NX: usize, const NU: usize> RunLanes for Call<'_, P, C, R, NX, NU>
where
    P: Dynamics<f64, NX, NU>,
    C: Controller<f64, NX, NU>,
    R: Reference<f64>,
{
    /// Runs one chunk for one block of steps (`#[inline(always)]`: the caller's instruction set
    /// compiles the whole loop). At the kernels' width of 8 (measured: ~6 % faster than 4).
    #[inline(always)]
    fn run<const W: usize>(self) {
        let Call { kernel, job } = self;
        let ChunkJob { plant, reference, settings, world, env0, k0, block, envs, mut out } = job;
        let n = envs.len();
        assert!(n <= CHUNK && NX == 7 && NU == 2);
        let mut soa = Soa { z: [[0.0; CHUNK]; 7], halted: [false; CHUNK] };
        for (e, env) in envs.iter().enumerate() {
            soa.copy_in(e, env);
        }
        let mut scratch = Scratch::<NX, NU>::new(1);
        let groups = n / W * W;
        let eps = kernel.cascade.fd_step();
        for j in 0..block {
            let k = k0 + j;
            let t = settings.t0 + k as f64 * settings.dt;
            let cached = SampledAt::new(reference, t);
            let last = j + 1 == block;
            // The times the cascade asks for, memoised for the scalar steps too.
            let r = [cached.sample(t), cached.sample(t + eps), cached.sample(t - eps)];
            let scalar = Scalar { plant, reference: &cached, settings, world, env0, t, k, last };
            // A non-finite reference sample is an error of every environment's step: all run
            // the scalar step, which reports it.
            let lanes_ok = r.iter().all(sample_finite);
            let group = Group { kernel, r: [&r[0], &r[1], &r[2]], dt: settings.dt, last };
            for i in (0..groups).step_by(W) {
                let redo = if !lanes_ok || soa.halted[i..i + W].iter().any(|&h| h) {
                    u32::MAX
                } else {
                    group.step::<NU, W>(&mut soa, i, &mut out)
                };
                for l in (0..W).filter(|l| redo & (1 << l) != 0) {
                    scalar.run(&mut envs[i + l], &mut soa, i + l, &mut out, &mut scratch);
                }
            }
            for (e, env) in envs.iter_mut().enumerate().skip(groups) {
                scalar.run(env, &mut soa, e, &mut out, &mut scratch);
            }
        }
        for (e, env) in envs.iter_mut().enumerate() {
            soa.copy_out(e, env);
        }
    }
}

/// What every lane group of one step shares.
struct Group<'a> {
    kernel: &'a SphericalLanes,
    /// `r(t)`, `r(t + ε)`, `r(t − ε)`, checked finite.
    r: [&'a RefSample<f64>; 3],
    dt: f64,
    last: bool,
}

/// The lanes of `ls` whose value is not finite, as a bit mask.
#[inline(always)]
fn non_finite<const W: usize>(ls: &[F64Lanes<W>]) -> u32 {
    let mut redo = 0u32;
    if !ls.iter().all(|c| c.all(f64::is_finite)) {
        for l in 0..W {
            if !ls.iter().all(|c| c.0[l].is_finite()) {
                redo |= 1 << l;
            }
        }
    }
    redo
}

impl Group<'_> {
    /// One lane group's step (environments `i..i + W`): the cascade, both clamps and RK4 over
    /// lanes. Commits every lane whose step completed with a finite state; returns the bit
    /// mask of the lanes that must re-run through the scalar step instead (any non-finite
    /// input, intermediate the scalar step checks, or next state).
    #[inline(always)]
    fn step<const NU: usize, const W: usize>(&self, soa: &mut Soa, i: usize, out: &mut ChunkOut<'_>) -> u32 {
        let z: [F64Lanes<W>; 7] = core::array::from_fn(|c| F64Lanes::load(&soa.z[c], i));
        let q = [z[0], z[1], z[2], z[3], z[4]];
        let v = [z[5], z[6]];
        let cascade = &self.kernel.cascade;
        let motion = cascade.motion_lanes(q, v, self.r);
        let tau = cascade.torque_lanes(&motion, v);
        // What the scalar step checks: the state, the perturbed configurations, the law's
        // output, v̇_d (finite only when the four perturbed laws are) and the torque.
        let mut redo = non_finite(&z)
            | non_finite(&motion.q_plus)
            | non_finite(&motion.q_minus)
            | non_finite(&motion.velocity)
            | non_finite(&motion.rate)
            | non_finite(&tau);
        // The cascade's clamp (`Controller::control`), then the plant's (`Dynamics::saturate`).
        let lim = cascade.tau_max();
        let (lo, hi) = (F64Lanes::splat(-lim), F64Lanes::splat(lim));
        let (a, ca) = clamp_lanes(tau[0], lo, hi);
        let (b, cb) = clamp_lanes(tau[1], lo, hi);
        let c1 = ca | cb;
        let (u, c2) = self.kernel.plant.saturate_lanes([a, b]);
        let mut codes = [ControlStatus::Ok.code(); W];
        if (c1 | c2).any() {
            for (l, code) in codes.iter_mut().enumerate() {
                let status = if c1.lane(l) { ControlStatus::Saturated } else { ControlStatus::Ok };
                *code = plant_status(status, c2.lane(l)).code();
            }
        }
        let mut next = self.kernel.plant.level_rk4_lanes(z, u, self.dt);
        for c in [2, 3, 4] {
            next[c] = wrap_angle_lanes(next[c]);
        }
        redo |= non_finite(&next);
        if redo == 0 {
            for (c, lane) in next.iter().enumerate() {
                lane.store(&mut soa.z[c], i);
            }
        } else {
            for l in (0..W).filter(|l| redo & (1 << l) == 0) {
                for (c, lane) in next.iter().enumerate() {
                    soa.z[c][i + l] = lane.0[l];
                }
            }
        }
        if self.last {
            // The cascade without obstacles has no repulsion: mode 0.
            write_lane_outputs(out, i, redo, &u, &codes, &[0; W]);
        }
        redo
    }
}
