//! The planar feedback-linearisation kernel: `W` environments per step through the core's lane
//! forms of the law, the saturation and the integrator, structure of arrays inside a chunk.

use nonholo::control::{ControlStatus, Controller, FeedbackLinearization};
use nonholo::math::{wrap_angle_lanes, F64Lanes, Lane, Mask};
use nonholo::models::{Dynamics, SaturateLanes, Unicycle};
use nonholo::reference::{RefSample, Reference};

use super::super::{plant_status, SampledAt, CHUNK};
use super::{write_lane_outputs, Call, ChunkJob, ChunkOut, LaneStep, RunLanes, Scalar, SoaStates};
use crate::systems::PlanarPlant;

/// A chunk's states as structure of arrays (so `W` consecutive environments load as lanes),
/// and which environments are halted.
struct Soa {
    x: [f64; CHUNK],
    y: [f64; CHUNK],
    th: [f64; CHUNK],
    halted: [bool; CHUNK],
}

impl SoaStates for Soa {
    fn copy_in<C, const NX: usize>(&mut self, e: usize, env: &super::super::Env<C, NX>) {
        (self.x[e], self.y[e], self.th[e], self.halted[e]) = (env.x[0], env.x[1], env.x[2], env.halted);
    }

    fn copy_out<C, const NX: usize>(&self, e: usize, env: &mut super::super::Env<C, NX>) {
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
        let Call { q, m, fl, step, job } = self;
        let ChunkJob { plant, reference, settings, k0, block, envs, mut out } = job;
        let n = envs.len();
        assert!(n <= CHUNK && NX == 3 && NU == 2);
        let mut soa = Soa { x: [0.0; CHUNK], y: [0.0; CHUNK], th: [0.0; CHUNK], halted: [false; CHUNK] };
        for (e, env) in envs.iter().enumerate() {
            (soa.x[e], soa.y[e], soa.th[e], soa.halted[e]) = (env.x[0], env.x[1], env.x[2], env.halted);
        }
        let groups = n / W * W;
        for j in 0..block {
            let k = k0 + j;
            let t = settings.t0 + k as f64 * settings.dt;
            let cached = SampledAt::new(reference, t);
            let last = j + 1 == block;
            let lanes = Group { q, m, fl, step, r: cached.cached(), dt: settings.dt, last };
            let scalar = Scalar { plant, reference: &cached, settings, t, k, last };
            for i in (0..groups).step_by(W) {
                // A halted environment stays halted: its group runs one at a time from then on.
                let redo = if soa.halted[i..i + W].iter().any(|&h| h) {
                    u32::MAX
                } else {
                    lanes.step::<NU, W>(&mut soa, i, &mut out)
                };
                for l in (0..W).filter(|l| redo & (1 << l) != 0) {
                    scalar.run(&mut envs[i + l], &mut soa, i + l, &mut out);
                }
            }
            // The tail that fills no lane group.
            for (e, env) in envs.iter_mut().enumerate().skip(groups) {
                scalar.run(env, &mut soa, e, &mut out);
            }
        }
        for (e, env) in envs.iter_mut().enumerate() {
            (env.x[0], env.x[1], env.x[2]) = (soa.x[e], soa.y[e], soa.th[e]);
        }
    }
}

/// What every lane group of one step shares.
struct Group<'a, Q, M> {
    /// The plant's variant.
    q: &'a Q,
    /// The controller model's variant (`fl.model()` unwrapped).
    m: &'a M,
    fl: &'a FeedbackLinearization<f64, PlanarPlant>,
    step: LaneStep,
    r: &'a RefSample<f64>,
    dt: f64,
    last: bool,
}

impl<Q: SaturateLanes<f64, 2>, M: SaturateLanes<f64, 2>> Group<'_, Q, M> {
    /// One lane group's step (environments `i..i + W`): the law, both saturations and the
    /// integrator over lanes. Commits every lane whose step completed with a finite state;
    /// returns the bit mask of the lanes that must re-run through the scalar step instead
    /// (non-finite law output or next state).
    #[inline(always)]
    fn step<const NU: usize, const W: usize>(&self, soa: &mut Soa, i: usize, out: &mut ChunkOut<'_>) -> u32 {
        let (x, y, th) =
            (F64Lanes::<W>::load(&soa.x, i), F64Lanes::load(&soa.y, i), F64Lanes::load(&soa.th, i));
        // One sin/cos of the heading serves the law and the integrator's first stage.
        let sin_cos = th.sin_cos();
        let (v, w) = self.fl.law_lanes(x, y, sin_cos, &self.r.pos, &self.r.vel);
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
                *code = plant_status(self.fl.clip_status(c1.lane(l)), c2.lane(l)).code();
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
        let next = match self.step {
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
        if self.last {
            write_lane_outputs(out, i, redo, &u, &codes);
        }
        redo
    }
}
