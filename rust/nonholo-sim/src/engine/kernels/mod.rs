//! Lane kernels: `BatchSim` steps of several environments at once, one per SIMD lane.
//!
//! Why: a batch step is the same branch-free arithmetic (sin/cos and exp polynomials, the
//! control law, the integrator) on independent environments, so laying a few of them side by
//! side lets the compiler use packed SIMD for all of it. The maths is not written again here:
//! the kernels call the core's generic forms ([`nonholo::math::Lane`]) with
//! [`nonholo::math::F64Lanes`], the same functions the scalar `Controller`/`Dynamics` paths call
//! with one `f64`, so each lane's result is the scalar result bit for bit.
//!
//! Input saturation runs over the lanes too (the models' lane form of their clip, which their
//! scalar `saturate` also calls), and each lane's status comes from its clip flags through the
//! scalar status rules. Any environment that is halted, or whose law output or next state is
//! not finite, re-runs its whole step through `step_env`, the single definition of a step, so
//! halts and errors are exactly the scalar ones.
//!
//! The kernels are chosen explicitly by the system registry (`crate::system`), which knows the
//! plant, the controller and the world; a combination without a kernel runs the scalar step
//! and says so (`BatchSim::uses_lanes`).
//!
//! The build targets baseline x86-64, so AVX2 is detected at run time; the AVX2 and the
//! baseline paths run the same operations in the same order (no fused multiply-add), hence
//! give the same bits, as does any lane width.

mod planar;
mod spherical;

pub(crate) use planar::PlanarLanes;
pub(crate) use spherical::SphericalLanes;

use nonholo::control::Controller;
use nonholo::error::Error;
use nonholo::models::Dynamics;
use nonholo::obstacles::ObstacleField;
use nonholo::reference::Reference;

use super::agent::{Agent, StepOut};
use super::batch::observe_env_with;
use super::references::SampledAt;
use super::settings::SimSettings;
use super::step::{step_env, EnvRefs, Frame, Scratch};

/// Environments per lane group, on every instruction set: two AVX2 or four SSE2 registers per
/// quantity, so independent polynomial chains overlap their latencies. Measured on the batch
/// bench: 8 beats 4 by ~25 % (AVX2) and 2 by ~50 % (SSE2); 16 spills registers.
pub(crate) const LANES: usize = 8;

/// A chunk's states as a lane kernel holds them (structure of arrays).
pub(crate) trait SoaStates {
    /// Copies environment `e`'s state and halted flag into the arrays.
    fn copy_in<C, const NX: usize>(&mut self, e: usize, env: &Agent<C, NX>);
    /// Copies the arrays' state of environment `e` into `env`.
    fn copy_out<C, const NX: usize>(&self, e: usize, env: &mut Agent<C, NX>);
}

/// The world a kernel's chunk lives in: the obstacles the controllers sense and the monitor
/// checks, and the robot disc radius of the monitor.
#[derive(Clone, Copy)]
pub(crate) struct World<'a> {
    pub(crate) obstacles: Option<&'a ObstacleField>,
    pub(crate) robot_radius: f64,
}

/// The scalar step of one environment of a chunk (halted, failing or tail environments):
/// `step_env` itself, with the structure-of-arrays state copied in and out, then the monitor.
pub(crate) struct Scalar<'a, 'r, P, R> {
    pub(crate) plant: &'a P,
    pub(crate) reference: &'a SampledAt<'r, R>,
    pub(crate) settings: &'a SimSettings,
    pub(crate) world: World<'a>,
    /// Index of the chunk's first environment.
    pub(crate) env0: usize,
    pub(crate) t: f64,
    pub(crate) k: usize,
    pub(crate) last: bool,
}

impl<P, R: Reference<f64>> Scalar<'_, '_, P, R> {
    #[inline(never)]
    pub(crate) fn run<C, S: SoaStates, const NX: usize, const NU: usize>(
        &self,
        env: &mut Agent<C, NX>,
        soa: &mut S,
        e: usize,
        out: &mut ChunkOut<'_>,
        scratch: &mut Scratch<NX, NU>,
    ) where
        P: Dynamics<f64, NX, NU>,
        C: Controller<f64, NX, NU>,
    {
        soa.copy_out(e, env);
        let frame =
            Frame { plant: self.plant, settings: self.settings, t: self.t, obstacles: self.world.obstacles };
        let refs = EnvRefs { cached: core::slice::from_ref(self.reference), shift: None };
        let mut o = [StepOut::halted(None)];
        step_env(&frame, &refs, core::slice::from_mut(env), scratch, &mut o);
        let [o] = o;
        let mut positions = [nonholo::math::Vector2::zeros()];
        let (step, time) = (self.k + 1, self.t + self.settings.dt);
        let (field, radius) = (self.world.obstacles, self.world.robot_radius);
        observe_env_with(
            core::slice::from_mut(env),
            self.env0 + e,
            field,
            radius,
            step,
            time,
            &mut positions,
        );
        soa.copy_in(e, env);
        if let Some(err) = o.halt {
            out.halts[e] = Some((self.k, err));
        }
        if self.last {
            out.u[e * NU..(e + 1) * NU].copy_from_slice(o.u.as_slice());
            out.status[e] = o.status.code();
            out.mode[e] = o.mode;
        }
    }
}

/// The last step's two inputs, status codes and modes of the lanes `l` of group `i` not
/// marked in `redo` (those are re-run by [`Scalar`], which writes their outputs itself).
#[inline(always)]
pub(crate) fn write_lane_outputs<const W: usize>(
    out: &mut ChunkOut<'_>,
    i: usize,
    redo: u32,
    u: &[nonholo::math::F64Lanes<W>; 2],
    codes: &[u8; W],
    modes: &[u8; W],
) {
    for l in (0..W).filter(|l| redo & (1 << l) == 0) {
        out.u[(i + l) * 2] = u[0].0[l];
        out.u[(i + l) * 2 + 1] = u[1].0[l];
        out.status[i + l] = codes[l];
        out.mode[i + l] = modes[l];
    }
}

/// Where a chunk's last-step inputs, statuses, modes and new halts go (slices of the chunk).
pub(crate) struct ChunkOut<'a> {
    /// Inputs of the block's last step, `NU` per environment.
    pub(crate) u: &'a mut [f64],
    /// Status codes of the block's last step.
    pub(crate) status: &'a mut [u8],
    /// Mode codes of the block's last step.
    pub(crate) mode: &'a mut [u8],
    /// `(step, error)` of environments halted during the block.
    pub(crate) halts: &'a mut [Option<(usize, Error)>],
}

/// One chunk's work for a block of steps: everything a kernel reads and writes.
pub(crate) struct ChunkJob<'a, P, C, R, const NX: usize> {
    /// The batch's plant (for the scalar fallback step).
    pub(crate) plant: &'a P,
    /// The batch's reference (one agent, unshifted).
    pub(crate) reference: &'a R,
    /// The batch's settings.
    pub(crate) settings: &'a SimSettings,
    /// The obstacles and the monitor's robot radius.
    pub(crate) world: World<'a>,
    /// Index of the chunk's first environment.
    pub(crate) env0: usize,
    /// Index of the block's first step.
    pub(crate) k0: usize,
    /// Steps in the block.
    pub(crate) block: usize,
    /// The chunk's environments (at most `CHUNK`, one agent each).
    pub(crate) envs: &'a mut [Agent<C, NX>],
    /// The chunk's outputs.
    pub(crate) out: ChunkOut<'a>,
}

/// The integrators with a lane form (the exact arcs use the platform `sin`, which has none).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LaneStep {
    Rk4,
    Euler,
}

/// The lane kernel of a batch (chosen by the registry).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum LaneKernel {
    /// Planar plants under feedback linearisation, with or without a potential field over
    /// static circles (boxed: the circles).
    Planar(Box<PlanarLanes>),
    /// Model O's torque plant under Model O's torque cascade (boxed: its constants are large).
    Spherical(Box<SphericalLanes>),
}

impl LaneKernel {
    /// True when the kernel was built for this world (the obstacles it senses and monitors).
    pub(crate) fn handles(&self, obstacles: Option<&ObstacleField>) -> bool {
        match self {
            Self::Planar(k) => k.handles(obstacles),
            Self::Spherical(_) => obstacles.is_none(),
        }
    }

    /// Runs `job` (one chunk, one block of steps).
    pub(crate) fn run_chunk<P, C, R, const NX: usize, const NU: usize>(&self, job: ChunkJob<'_, P, C, R, NX>)
    where
        P: Dynamics<f64, NX, NU>,
        C: Controller<f64, NX, NU>,
        R: Reference<f64>,
    {
        match self {
            Self::Planar(k) => k.run_chunk::<P, C, R, NX, NU>(job),
            Self::Spherical(k) => k.run_chunk::<P, C, R, NX, NU>(job),
        }
    }
}

/// A kernel call that can run at any lane width (so each instruction set's entry point picks
/// its own and compiles the whole call inline).
pub(crate) trait RunLanes {
    /// Runs with `W` environments per lane group.
    fn run<const W: usize>(self);
}

/// The instruction sets with a kernel build.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Isa {
    /// Whatever the build targets (SSE2 on x86-64).
    Baseline,
    /// AVX2, detected at run time.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// AVX-512 (foundation), detected at run time: a lane group of 8 is one register (measured:
    /// 1.45× AVX2 on plain FL, 1.44× on FL + APF, `benches/benches/batch.rs`).
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    /// The widest set this CPU supports (std caches the detection).
    #[inline]
    pub(crate) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") {
                return Self::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") {
                return Self::Avx2;
            }
        }
        Self::Baseline
    }

    /// Every set this CPU supports (for the tests).
    #[cfg(test)]
    pub(crate) fn available() -> Vec<Self> {
        let mut isas = vec![Self::Baseline];
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") {
                isas.push(Self::Avx2);
            }
            if std::is_x86_feature_detected!("avx512f") {
                isas.push(Self::Avx512);
            }
        }
        isas
    }

    /// Runs `call` in the build for this instruction set.
    #[inline]
    pub(crate) fn run(self, call: impl RunLanes) {
        match self {
            Self::Baseline => run_baseline(call),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Avx2` is only constructed after detecting AVX2 on this CPU.
            Self::Avx2 => unsafe { run_avx2(call) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Avx512` is only constructed after detecting AVX-512F on this CPU.
            Self::Avx512 => unsafe { run_avx512(call) },
        }
    }
}

/// The kernel compiled for AVX2 (no FMA: the bits must equal the baseline's).
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2(call: impl RunLanes) {
    call.run::<LANES>();
}

/// The kernel compiled for AVX-512F (no FMA either).
///
/// # Safety
/// The CPU must support AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn run_avx512(call: impl RunLanes) {
    call.run::<LANES>();
}

/// The kernel for any x86-64 (SSE2) or other target.
fn run_baseline(call: impl RunLanes) {
    call.run::<LANES>();
}

#[cfg(test)]
mod tests;
