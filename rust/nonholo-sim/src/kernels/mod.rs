//! Lane kernels: `BatchSim` steps of several environments at once, one per SIMD lane.
//!
//! Why: a batch step is the same branch-free arithmetic (sin/cos polynomials, the control law,
//! the integrator) on independent environments, so laying a few of them side by side lets the
//! compiler use packed SIMD for all of it. The maths is not written again here: the kernels call
//! the core's generic forms ([`nonholo::math::Lane`]) with [`nonholo::math::F64Lanes`], the same
//! functions the scalar `Controller`/`Dynamics` paths call with one `f64`, so each lane's result
//! is the scalar result bit for bit.
//!
//! Input saturation runs over the lanes too (the models' lane form of their clip, which their
//! scalar `saturate` also calls), and each lane's status comes from its clip flags through the
//! scalar status rules. Any environment that is halted, or whose law output or next state is
//! not finite, re-runs its whole step through `step_env`, the single definition of a step, so
//! halts and errors are exactly the scalar ones.
//!
//! The build targets baseline x86-64, so AVX2 is detected at run time; the AVX2 and the
//! baseline paths run the same operations in the same order (no fused multiply-add), hence
//! give the same bits, as does any lane width.

mod planar_fl;
mod spherical;

pub(crate) use spherical::SphericalLanes;

use std::any::Any;

use nonholo::control::{Controller, FeedbackLinearization};
use nonholo::error::Error;
use nonholo::integrate::Integrator;
use nonholo::models::{DiffDrive, Dynamics, Unicycle};
use nonholo::reference::Reference;

use super::{Env, SimSettings};
use crate::systems::{PlanarController, PlanarPlant};

/// Environments per lane group, on every instruction set: two AVX2 or four SSE2 registers per
/// quantity, so independent polynomial chains overlap their latencies. Measured on the batch
/// bench: 8 beats 4 by ~25 % (AVX2) and 2 by ~50 % (SSE2); 16 spills registers.
const LANES: usize = 8;

/// A chunk's states as a lane kernel holds them (structure of arrays).
pub(crate) trait SoaStates {
    /// Copies environment `e`'s state and halted flag into the arrays.
    fn copy_in<C, const NX: usize>(&mut self, e: usize, env: &Env<C, NX>);
    /// Copies the arrays' state of environment `e` into `env`.
    fn copy_out<C, const NX: usize>(&self, e: usize, env: &mut Env<C, NX>);
}

/// The scalar step of one environment of a chunk (halted, failing or tail environments):
/// `step_env` itself, with the structure-of-arrays state copied in and out.
pub(crate) struct Scalar<'a, P, R> {
    pub(crate) plant: &'a P,
    pub(crate) reference: &'a super::SampledAt<'a, R>,
    pub(crate) settings: &'a SimSettings,
    pub(crate) t: f64,
    pub(crate) k: usize,
    pub(crate) last: bool,
}

impl<P, R: Reference<f64>> Scalar<'_, P, R> {
    #[inline(never)]
    pub(crate) fn run<C, S: SoaStates, const NX: usize, const NU: usize>(
        &self,
        env: &mut Env<C, NX>,
        soa: &mut S,
        e: usize,
        out: &mut ChunkOut<'_>,
    ) where
        P: Dynamics<f64, NX, NU>,
        C: Controller<f64, NX, NU>,
    {
        soa.copy_out(e, env);
        let o = super::step_env(self.plant, self.reference, self.settings, self.t, env);
        soa.copy_in(e, env);
        if let Some(err) = o.halt {
            out.halts[e] = Some((self.k, err));
        }
        if self.last {
            out.u[e * NU..(e + 1) * NU].copy_from_slice(o.u.as_slice());
            out.status[e] = o.status.code();
        }
    }
}

/// The last step's two inputs and status codes of the lanes `l` of group `i` not marked in
/// `redo` (those are re-run by [`Scalar`], which writes their outputs itself).
#[inline(always)]
pub(crate) fn write_lane_outputs<const W: usize>(
    out: &mut ChunkOut<'_>,
    i: usize,
    redo: u32,
    u: &[nonholo::math::F64Lanes<W>; 2],
    codes: &[u8; W],
) {
    for l in (0..W).filter(|l| redo & (1 << l) == 0) {
        out.u[(i + l) * 2] = u[0].0[l];
        out.u[(i + l) * 2 + 1] = u[1].0[l];
        out.status[i + l] = codes[l];
    }
}

/// Where a chunk's last-step inputs, statuses and new halts go (slices of the chunk).
pub(crate) struct ChunkOut<'a> {
    /// Inputs of the block's last step, `NU` per environment.
    pub(crate) u: &'a mut [f64],
    /// Status codes of the block's last step.
    pub(crate) status: &'a mut [u8],
    /// `(step, error)` of environments halted during the block.
    pub(crate) halts: &'a mut [Option<(usize, Error)>],
}

/// One chunk's work for a block of steps: everything a kernel reads and writes.
pub(crate) struct ChunkJob<'a, P, C, R, const NX: usize> {
    /// The batch's plant (for the scalar fallback step).
    pub(crate) plant: &'a P,
    /// The batch's reference.
    pub(crate) reference: &'a R,
    /// The batch's settings.
    pub(crate) settings: &'a SimSettings,
    /// Index of the block's first step.
    pub(crate) k0: usize,
    /// Steps in the block.
    pub(crate) block: usize,
    /// The chunk's environments (at most `CHUNK`).
    pub(crate) envs: &'a mut [Env<C, NX>],
    /// The chunk's outputs.
    pub(crate) out: ChunkOut<'a>,
}

/// The integrators with a lane form (the exact arcs use the platform `sin`, which has none).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LaneStep {
    Rk4,
    Euler,
}

/// The lane kernel of a batch, when its plant, controller and integrator have one.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum LaneKernel {
    /// Planar plants under feedback linearisation.
    Planar(PlanarFlLanes),
    /// Model O's torque plant under Model O's torque cascade (boxed: its constants are large).
    Spherical(Box<SphericalLanes>),
}

impl LaneKernel {
    /// The kernel for this plant, controller and integrator, or `None`.
    pub(crate) fn detect<const NX: usize, const NU: usize>(
        plant: &dyn Any,
        controller: &dyn Any,
        integrator: Integrator,
    ) -> Option<Self> {
        PlanarFlLanes::detect::<NX, NU>(plant, controller, integrator).map(Self::Planar).or_else(|| {
            SphericalLanes::detect::<NX, NU>(plant, controller, integrator)
                .map(|k| Self::Spherical(Box::new(k)))
        })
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

/// The lane kernel for a planar plant (unicycle or differential drive) under
/// [`FeedbackLinearization`]: the law's `sin θ`, `cos θ` also serve the integrator's first stage.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PlanarFlLanes {
    /// The plant, as the enum (a typed `Unicycle`/`DiffDrive` plant is wrapped; its saturation
    /// and kinematics are the variant's, so the bits are unchanged).
    plant: PlanarPlant,
    /// The law, with its model as the enum (same reasoning).
    fl: FeedbackLinearization<f64, PlanarPlant>,
    step: LaneStep,
}

impl PlanarFlLanes {
    /// The kernel for this plant, controller and integrator, or `None` when the combination has
    /// no lane form (then `BatchSim` steps environments one at a time). Every environment
    /// starts from a clone of `controller`, and feedback linearisation keeps no memory, so
    /// one copy of the law serves the whole batch.
    pub(crate) fn detect<const NX: usize, const NU: usize>(
        plant: &dyn Any,
        controller: &dyn Any,
        integrator: Integrator,
    ) -> Option<Self> {
        if NX != 3 || NU != 2 {
            return None;
        }
        let step = match integrator {
            Integrator::Rk4 => LaneStep::Rk4,
            Integrator::Euler => LaneStep::Euler,
            Integrator::Exact => return None,
        };
        Some(Self { plant: as_planar_plant(plant)?, fl: as_planar_fl(controller)?, step })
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

    /// [`PlanarFlLanes::run_chunk`] on a given instruction set, dispatching the plant's and the
    /// controller model's variants once (so their bounds are loop invariants of the kernel).
    fn run_chunk_on<P, C, R, const NX: usize, const NU: usize>(
        &self,
        isa: Isa,
        job: ChunkJob<'_, P, C, R, NX>,
    ) where
        P: Dynamics<f64, NX, NU>,
        C: Controller<f64, NX, NU>,
        R: Reference<f64>,
    {
        let (fl, step) = (&self.fl, self.step);
        macro_rules! call {
            ($q:expr, $m:expr) => {
                isa.run(Call::<_, _, _, _, _, NX, NU> { q: $q, m: $m, fl, step, job })
            };
        }
        match (&self.plant, fl.model()) {
            (PlanarPlant::Unicycle(q), PlanarPlant::Unicycle(m)) => call!(q, m),
            (PlanarPlant::Unicycle(q), PlanarPlant::DiffDrive(m)) => call!(q, m),
            (PlanarPlant::DiffDrive(q), PlanarPlant::Unicycle(m)) => call!(q, m),
            (PlanarPlant::DiffDrive(q), PlanarPlant::DiffDrive(m)) => call!(q, m),
        }
    }
}

/// One chunk's kernel call with the plant's variant `Q` and the controller model's variant `M`
/// settled: what the instruction-set entry points run.
pub(crate) struct Call<'a, Q, M, P, C, R, const NX: usize, const NU: usize> {
    /// The plant variant (its lane saturation).
    pub(crate) q: &'a Q,
    /// The controller model's variant (its lane saturation).
    pub(crate) m: &'a M,
    /// The law.
    pub(crate) fl: &'a FeedbackLinearization<f64, PlanarPlant>,
    /// The integrator.
    pub(crate) step: LaneStep,
    /// The chunk and block.
    pub(crate) job: ChunkJob<'a, P, C, R, NX>,
}

/// A kernel call that can run at any lane width (so each instruction set's entry point picks
/// its own and compiles the whole call inline).
pub(crate) trait RunLanes {
    /// Runs with `W` environments per lane group.
    fn run<const W: usize>(self);
}

/// The instruction sets with a kernel build.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Isa {
    /// Whatever the build targets (SSE2 on x86-64).
    Baseline,
    /// AVX2, detected at run time.
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Isa {
    /// The widest set this CPU supports (std caches the detection).
    #[inline]
    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            return Self::Avx2;
        }
        Self::Baseline
    }

    /// Runs `call` in the build for this instruction set.
    #[inline]
    fn run(self, call: impl RunLanes) {
        match self {
            Self::Baseline => run_baseline(call),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Avx2` is only constructed after detecting AVX2 on this CPU.
            Self::Avx2 => unsafe { run_avx2(call) },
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

/// The kernel for any x86-64 (SSE2) or other target.
fn run_baseline(call: impl RunLanes) {
    call.run::<LANES>();
}

/// The plant as a [`PlanarPlant`], if it is one of the planar models.
fn as_planar_plant(plant: &dyn Any) -> Option<PlanarPlant> {
    if let Some(p) = plant.downcast_ref::<PlanarPlant>() {
        Some(*p)
    } else if let Some(m) = plant.downcast_ref::<Unicycle<f64>>() {
        Some(PlanarPlant::Unicycle(*m))
    } else {
        plant.downcast_ref::<DiffDrive<f64>>().map(|m| PlanarPlant::DiffDrive(*m))
    }
}

/// The controller as feedback linearisation over a [`PlanarPlant`] model, if it is one.
fn as_planar_fl(controller: &dyn Any) -> Option<FeedbackLinearization<f64, PlanarPlant>> {
    /// The same law over the enum-wrapped model (`new` recomputes `1/ℓ`: the same number).
    fn rewrap<M: Dynamics<f64, 3, 2>>(
        fl: &FeedbackLinearization<f64, M>,
        model: PlanarPlant,
    ) -> Option<FeedbackLinearization<f64, PlanarPlant>> {
        FeedbackLinearization::new(model, *fl.settings()).ok()
    }
    if let Some(c) = controller.downcast_ref::<PlanarController>() {
        match c {
            PlanarController::FeedbackLinearization(fl) => Some(fl.clone()),
            _ => None,
        }
    } else if let Some(fl) = controller.downcast_ref::<FeedbackLinearization<f64, PlanarPlant>>() {
        Some(fl.clone())
    } else if let Some(fl) = controller.downcast_ref::<FeedbackLinearization<f64, Unicycle<f64>>>() {
        rewrap(fl, PlanarPlant::Unicycle(*fl.model()))
    } else {
        let fl = controller.downcast_ref::<FeedbackLinearization<f64, DiffDrive<f64>>>()?;
        rewrap(fl, PlanarPlant::DiffDrive(*fl.model()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::{step_env, SampledAt, CHUNK};
    use nonholo::control::{ControlStatus, FlSettings, SphericalLaw, TorqueCascade};
    use nonholo::math::Vector3;
    use nonholo::models::UnicycleBounds;
    use nonholo::reference::Circle;

    type Envs = Vec<Env<PlanarController, 3>>;

    /// What one chunk produced: states, halted flags, last inputs, statuses, halts.
    type Outcome = (Vec<[u64; 3]>, Vec<bool>, Vec<u64>, Vec<u8>, Vec<Option<(usize, Error)>>);

    fn outcome(envs: &Envs, u: &[f64], s: &[u8], h: &[Option<(usize, Error)>]) -> Outcome {
        (
            envs.iter().map(|e| [e.x[0].to_bits(), e.x[1].to_bits(), e.x[2].to_bits()]).collect(),
            envs.iter().map(|e| e.halted).collect(),
            u.iter().map(|v| v.to_bits()).collect(),
            s.to_vec(),
            h.to_vec(),
        )
    }

    /// Runs the kernel on `isa` over one chunk for `block` steps.
    fn run_lanes(
        isa: Isa,
        lanes: &PlanarFlLanes,
        plant: &PlanarPlant,
        mut envs: Envs,
        settings: &SimSettings,
        block: usize,
    ) -> Outcome {
        let n = envs.len();
        let reference = Circle::new(2.0, 0.4, [0.0, 0.0], 0.0).unwrap();
        let (mut u, mut s, mut h) = (vec![0.0; 2 * n], vec![0u8; n], vec![None; n]);
        let out = ChunkOut { u: &mut u, status: &mut s, halts: &mut h };
        let job = ChunkJob { plant, reference: &reference, settings, k0: 3, block, envs: &mut envs, out };
        lanes.run_chunk_on::<_, _, _, 3, 2>(isa, job);
        outcome(&envs, &u, &s, &h)
    }

    /// The definition: `step_env` on every environment.
    fn run_scalar(plant: &PlanarPlant, mut envs: Envs, settings: &SimSettings, block: usize) -> Outcome {
        let n = envs.len();
        let reference = Circle::new(2.0, 0.4, [0.0, 0.0], 0.0).unwrap();
        let (mut u, mut s, mut h) = (vec![0.0; 2 * n], vec![0u8; n], vec![None; n]);
        for k in 3..3 + block {
            let t = settings.t0 + k as f64 * settings.dt;
            let cached = SampledAt::new(&reference, t);
            for (i, env) in envs.iter_mut().enumerate() {
                let o = step_env(plant, &cached, settings, t, env);
                if let Some(e) = o.halt {
                    h[i] = Some((k, e));
                }
                u[2 * i..2 * i + 2].copy_from_slice(o.u.as_slice());
                s[i] = o.status.code();
            }
        }
        outcome(&envs, &u, &s, &h)
    }

    /// Both instruction-set paths (and their lane widths) equal the scalar step bit for bit,
    /// with saturating inputs, halted and halting environments, and headings outside the
    /// sin/cos kernel's range.
    #[test]
    fn every_instruction_set_equals_the_scalar_step() {
        let bounded = Unicycle::new(UnicycleBounds { v_min: -1.0, v_max: 1.0, omega_max: 3.0 }).unwrap();
        let plants = [PlanarPlant::Unicycle(bounded), PlanarPlant::DiffDrive(DiffDrive::default())];
        let mut isas = vec![Isa::Baseline];
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            isas.push(Isa::Avx2);
        }
        for plant in &plants {
            for integrator in [Integrator::Rk4, Integrator::Euler] {
                let ctrl = PlanarController::feedback_linearization(*plant, FlSettings::default()).unwrap();
                let lanes = PlanarFlLanes::detect::<3, 2>(plant, &ctrl, integrator).unwrap();
                let envs: Envs = (0..CHUNK - 3)
                    .map(|i| {
                        let a = i as f64 * 0.731;
                        let x = match i {
                            7 => Vector3::new(1e308, 0.0, 0.0), // the law overflows: halts
                            9 => Vector3::new(0.5, 0.5, 3e6),   // beyond the sin/cos kernel
                            10 => Vector3::new(2.0, 0.0, 40.0), // wrapped after one step
                            _ => Vector3::new(2.0 * a.cos() + 0.3, 1.5 * a.sin(), 3.0 * (3.0 * a).sin()),
                        };
                        Env { halted: i == 11, ..Env::new(ctrl.clone(), x) }
                    })
                    .collect();
                let settings = SimSettings { integrator, t0: 0.1, ..SimSettings::default() };
                let expected = run_scalar(plant, envs.clone(), &settings, 40);
                assert!(expected.3.contains(&ControlStatus::Saturated.code()));
                assert!(expected.3.contains(&ControlStatus::Ok.code()));
                assert!(expected.4[7].is_some() && expected.1[11]);
                for &isa in &isas {
                    let got = run_lanes(isa, &lanes, plant, envs.clone(), &settings, 40);
                    assert!(got == expected, "{isa:?} {plant:?} {integrator:?}");
                }
            }
        }
    }

    type SphEnvs = Vec<Env<TorqueCascade<SphericalLaw<f64>>, 7>>;
    type SphOutcome = (Vec<[u64; 7]>, Vec<bool>, Vec<u64>, Vec<u8>, Vec<Option<(usize, Error)>>);

    fn sph_outcome(envs: &SphEnvs, u: &[f64], s: &[u8], h: &[Option<(usize, Error)>]) -> SphOutcome {
        (
            envs.iter().map(|e| core::array::from_fn(|c| e.x[c].to_bits())).collect(),
            envs.iter().map(|e| e.halted).collect(),
            u.iter().map(|v| v.to_bits()).collect(),
            s.to_vec(),
            h.to_vec(),
        )
    }

    /// The spherical kernel (Model O torque plant, torque cascade of the Taylor law, RK4) on
    /// both instruction sets equals `step_env` on every environment bit for bit: platform
    /// headings off zero, power-of-two and other horizons, input weights, both torque clamps
    /// active, halted and halting environments, angles outside (−π, π], and a reference that
    /// stops (held at its last waypoint).
    #[test]
    fn spherical_kernel_equals_the_scalar_step() {
        use nonholo::control::{TaylorPredictive, TaylorSettings, TorqueSettings};
        use nonholo::math::SVector;
        use nonholo::models::{SphericalDynamic, SphericalModel, SphericalParams, SphericalRobot};
        use nonholo::reference::{AnyReference, Spiral, Waypoints};

        let mut isas = vec![Isa::Baseline];
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            isas.push(Isa::Avx2);
        }
        // A spiral, and a waypoint line that ends (then holds still).
        let refs: [AnyReference<f64>; 2] = [
            Spiral::new(1.0, 0.15, 0.2, [0.0, 0.0]).unwrap().into(),
            Waypoints::new(&[[0.0, 0.0], [1.0, 0.5]], &[0.0, 0.3], false).unwrap().into(),
        ];
        let mut ran = 0;
        for (psi0, h, w, tau_max) in
            [(0.0, 0.5, 0.0, f64::INFINITY), (0.7, 0.4, 0.0, 0.02), (-2.9, 0.5, 1e-3, 0.05)]
        {
            let params = SphericalParams { platform_heading: psi0, ..SphericalParams::default() };
            let robot = SphericalRobot::new(SphericalModel::Level, params).unwrap();
            let plant = SphericalDynamic::new(robot).with_tau_max(0.03).unwrap();
            let law = TaylorPredictive::new(robot, TaylorSettings { horizon: h, control_weight: w }).unwrap();
            let settings = TorqueSettings { tau_max, ..TorqueSettings::default() };
            let cascade = TorqueCascade::new(SphericalLaw::from(law), settings).unwrap();
            let lanes = SphericalLanes::detect::<7, 2>(&plant, &cascade, Integrator::Rk4).unwrap();
            assert!(SphericalLanes::detect::<7, 2>(&plant, &cascade, Integrator::Euler).is_none());
            let envs: SphEnvs = (0..CHUNK - 3)
                .map(|i| {
                    let a = i as f64 * 0.731;
                    let mut z = SVector::<f64, 7>::from_fn(|c, _| 2.0 * (a * (c + 1) as f64).sin());
                    match i {
                        7 => z[5] = 1e308,     // the torque overflows: halts
                        9 => z[3] = 40.0,      // wrapped after one step
                        13 => z[6] = f64::NAN, // not finite: halts at once
                        _ => {}
                    }
                    Env { halted: i == 11, ..Env::new(cascade.clone(), z) }
                })
                .collect();
            for reference in &refs {
                let sim = SimSettings { dt: 5e-3, t0: 0.1, ..SimSettings::default() };
                // The scalar definition.
                let expected = {
                    let mut envs = envs.clone();
                    let n = envs.len();
                    let (mut u, mut s, mut hs) = (vec![0.0; 2 * n], vec![0u8; n], vec![None; n]);
                    for k in 3..3 + 40 {
                        let t = sim.t0 + k as f64 * sim.dt;
                        let cached = SampledAt::new(reference, t);
                        for (i, env) in envs.iter_mut().enumerate() {
                            let o = step_env(&plant, &cached, &sim, t, env);
                            if let Some(e) = o.halt {
                                hs[i] = Some((k, e));
                            }
                            u[2 * i..2 * i + 2].copy_from_slice(o.u.as_slice());
                            s[i] = o.status.code();
                        }
                    }
                    sph_outcome(&envs, &u, &s, &hs)
                };
                assert!(expected.4[7].is_some() && expected.4[13].is_some() && expected.1[11]);
                assert!(expected.3.contains(&ControlStatus::Saturated.code()));
                for &isa in &isas {
                    let mut envs = envs.clone();
                    let n = envs.len();
                    let (mut u, mut s, mut hs) = (vec![0.0; 2 * n], vec![0u8; n], vec![None; n]);
                    let out = ChunkOut { u: &mut u, status: &mut s, halts: &mut hs };
                    let job = ChunkJob {
                        plant: &plant,
                        reference,
                        settings: &sim,
                        k0: 3,
                        block: 40,
                        envs: &mut envs,
                        out,
                    };
                    lanes.run_chunk_on::<_, _, _, 7, 2>(isa, job);
                    let got = sph_outcome(&envs, &u, &s, &hs);
                    assert!(got == expected, "{isa:?} psi0 {psi0} h {h} w {w}");
                    ran += 1;
                }
            }
        }
        assert!(ran >= 6);
    }
}
