//! Every kernel equals the scalar step (`step_env`) bit for bit on every instruction set:
//! states, halted flags, last inputs, statuses, modes, halts and the obstacle monitor's logs.

use std::sync::Arc;

use nonholo::control::{
    ControlStatus, FeedbackLinearization, FlApf, FlApfSettings, FlSettings, SphericalLaw, TaylorPredictive,
    TaylorSettings, TorqueCascade, TorqueSettings,
};
use nonholo::error::Error;
use nonholo::integrate::Integrator;
use nonholo::math::{SVector, Vector3};
use nonholo::models::{
    DiffDrive, SphericalDynamic, SphericalModel, SphericalParams, SphericalRobot, Unicycle, UnicycleBounds,
};
use nonholo::obstacles::{Obstacle, ObstacleField, Shape};
use nonholo::potential::{Firas, Potential, TanhRepulsion};
use nonholo::reference::{AnyReference, Circle, Reference, Spiral, Waypoints};

use super::*;
use crate::engine::batch::CHUNK;
use crate::engine::monitor::ContactLog;
use crate::system::{PlanarController, PlanarPlant};

/// What one chunk produced: per environment the state bits, halted flag, contact log; the last
/// inputs, statuses, modes, halts.
type Outcome =
    (Vec<Vec<u64>>, Vec<bool>, Vec<ContactLog>, Vec<u64>, Vec<u8>, Vec<u8>, Vec<Option<(usize, Error)>>);

fn outcome<C, const NX: usize>(
    envs: &[Agent<C, NX>],
    u: &[f64],
    s: &[u8],
    m: &[u8],
    h: &[Option<(usize, Error)>],
) -> Outcome {
    (
        envs.iter().map(|e| e.x.iter().map(|v| v.to_bits()).collect()).collect(),
        envs.iter().map(|e| e.halted).collect(),
        envs.iter().map(|e| e.contacts.clone()).collect(),
        u.iter().map(|v| v.to_bits()).collect(),
        s.to_vec(),
        m.to_vec(),
        h.to_vec(),
    )
}

/// The definition: `step_env` on every environment for `block` steps from step 3, then the
/// monitor, as `BatchSim` does without a kernel.
fn run_scalar<P, C, R, const NX: usize, const NU: usize>(
    plant: &P,
    reference: &R,
    mut envs: Vec<Agent<C, NX>>,
    settings: &SimSettings,
    world: World<'_>,
    block: usize,
) -> Outcome
where
    P: Dynamics<f64, NX, NU>,
    C: Controller<f64, NX, NU>,
    R: Reference<f64>,
{
    let n = envs.len();
    let (mut u, mut s, mut m, mut h) = (vec![0.0; NU * n], vec![0u8; n], vec![0u8; n], vec![None; n]);
    let mut scratch = Scratch::<NX, NU>::new(1);
    let mut positions = [nonholo::math::Vector2::zeros()];
    for k in 3..3 + block {
        let t = settings.t0 + k as f64 * settings.dt;
        let cached = [SampledAt::new(reference, t)];
        let frame = Frame { plant, settings, t, obstacles: world.obstacles };
        for (i, env) in envs.iter_mut().enumerate() {
            let mut o = [StepOut::halted(None)];
            step_env(
                &frame,
                &EnvRefs { cached: &cached, shift: None },
                std::slice::from_mut(env),
                &mut scratch,
                &mut o,
            );
            if let Some(e) = o[0].halt {
                h[i] = Some((k, e));
            }
            u[NU * i..NU * i + NU].copy_from_slice(o[0].u.as_slice());
            s[i] = o[0].status.code();
            m[i] = o[0].mode;
            let (field, radius) = (world.obstacles, world.robot_radius);
            observe_env_with(
                std::slice::from_mut(env),
                i,
                field,
                radius,
                k + 1,
                t + settings.dt,
                &mut positions,
            );
        }
    }
    outcome(&envs, &u, &s, &m, &h)
}

/// The kernel on `isa` over the same chunk.
#[allow(clippy::too_many_arguments)]
fn run_kernel<P, C, R, const NX: usize, const NU: usize>(
    isa: Isa,
    kernel: &LaneKernel,
    plant: &P,
    reference: &R,
    mut envs: Vec<Agent<C, NX>>,
    settings: &SimSettings,
    world: World<'_>,
    block: usize,
) -> Outcome
where
    P: Dynamics<f64, NX, NU>,
    C: Controller<f64, NX, NU>,
    R: Reference<f64>,
{
    let n = envs.len();
    let (mut u, mut s, mut m, mut h) = (vec![0.0; NU * n], vec![0u8; n], vec![0u8; n], vec![None; n]);
    let out = ChunkOut { u: &mut u, status: &mut s, mode: &mut m, halts: &mut h };
    let job = ChunkJob { plant, reference, settings, world, env0: 0, k0: 3, block, envs: &mut envs, out };
    match kernel {
        LaneKernel::Planar(k) => k.run_chunk_on::<P, C, R, NX, NU>(isa, job),
        LaneKernel::Spherical(k) => k.run_chunk_on::<P, C, R, NX, NU>(isa, job),
    }
    outcome(&envs, &u, &s, &m, &h)
}

/// Planar starts: saturating inputs, a law that overflows (halts), headings beyond the sin/cos
/// kernel and outside (−π, π], an environment halted from the start, robots inside obstacles.
fn planar_envs(ctrl: &PlanarController) -> Vec<Agent<PlanarController, 3>> {
    (0..CHUNK - 3)
        .map(|i| {
            let a = i as f64 * 0.731;
            let x = match i {
                7 => Vector3::new(1e308, 0.0, 0.0), // the law overflows: halts
                9 => Vector3::new(0.5, 0.5, 3e6),   // beyond the sin/cos kernel
                10 => Vector3::new(2.0, 0.0, 40.0), // wrapped after one step
                12 => Vector3::new(0.9, 0.1, 0.2),  // inside the first circle
                _ => Vector3::new(2.0 * a.cos() + 0.3, 1.5 * a.sin(), 3.0 * (3.0 * a).sin()),
            };
            let controller = match ctrl {
                PlanarController::FeedbackLinearization(c) => {
                    PlanarController::FeedbackLinearization(c.clone())
                }
                PlanarController::FlApf(c) => PlanarController::FlApf(c.clone()),
                _ => unreachable!(),
            };
            Agent { halted: i == 11, ..Agent::new(controller, x) }
        })
        .collect()
}

/// The planar kernel (feedback linearisation, and FL + APF with tanh and FIRAS over static
/// circles, monitor included) equals the scalar step bit for bit for both plants and both
/// integrators.
#[test]
fn planar_kernels_equal_the_scalar_step() {
    let bounded = Unicycle::new(UnicycleBounds { v_min: -1.0, v_max: 1.0, omega_max: 3.0 }).unwrap();
    let plants = [PlanarPlant::Unicycle(bounded), PlanarPlant::DiffDrive(DiffDrive::default())];
    let circles: Vec<Obstacle> = [([1.0, 0.0], 0.3), ([-1.2, 0.8], 0.5), ([0.2, -1.4], 0.25)]
        .into_iter()
        .map(|(p, r)| Obstacle::fixed(Shape::Circle { radius: r }, p))
        .collect();
    let field = Arc::new(ObstacleField::new(circles).unwrap());
    let reference = Circle::new(2.0, 0.4, [0.0, 0.0], 0.0).unwrap();
    let potentials = [
        Potential::Tanh(TanhRepulsion { eta: 1.5, sigma: 2.0 }),
        Potential::Firas(Firas { eta: 0.3, rho0: 0.8, rho_min: 1e-3 }),
    ];
    let mut ran = 0;
    for plant in &plants {
        for integrator in [Integrator::Rk4, Integrator::Euler] {
            let settings = SimSettings { integrator, t0: 0.1, ..SimSettings::default() };
            let fl = FeedbackLinearization::new(*plant, FlSettings::default()).unwrap();
            // (controller, the potential its lanes sense with the robot radius, with obstacles)
            type Case = (PlanarController, Option<(Potential<f64>, f64)>, bool);
            let mut cases: Vec<Case> =
                vec![(PlanarController::FeedbackLinearization(fl.clone()), None, false)];
            // Plain FL monitored among the circles, and FL + APF sensing them.
            cases.push((PlanarController::FeedbackLinearization(fl.clone()), None, true));
            for potential in potentials {
                let law =
                    FlApf::new(*plant, FlApfSettings { fl: FlSettings::default(), potential }, 0.1).unwrap();
                cases.push((PlanarController::FlApf(law), Some((potential, 0.1)), true));
            }
            for (ctrl, potential, with_obstacles) in cases {
                let obstacles = with_obstacles.then_some(&*field);
                let world = World { obstacles, robot_radius: 0.15 };
                let kernel = LaneKernel::Planar(Box::new(
                    PlanarLanes::new(*plant, fl.clone(), potential, obstacles, integrator).unwrap(),
                ));
                assert!(kernel.handles(obstacles) && kernel.handles(None) != with_obstacles);
                let envs = planar_envs(&ctrl);
                let expected = run_scalar::<_, _, _, 3, 2>(plant, &reference, envs, &settings, world, 40);
                assert!(expected.4.contains(&ControlStatus::Saturated.code()));
                assert!(expected.6[7].is_some() && expected.1[11]);
                if potential.is_some() {
                    assert!(expected.5.contains(&1), "the field is active somewhere");
                }
                if with_obstacles {
                    assert!(expected.2[12].collisions >= 1, "robot 12 starts inside a circle");
                }
                for isa in Isa::available() {
                    let envs = planar_envs(&ctrl);
                    let got = run_kernel::<_, _, _, 3, 2>(
                        isa, &kernel, plant, &reference, envs, &settings, world, 40,
                    );
                    assert!(got == expected, "{isa:?} {plant:?} {integrator:?} potential {potential:?}");
                    ran += 1;
                }
            }
        }
    }
    assert!(ran >= 16);
    // No kernel for exact arcs or obstacles that are not static circles.
    let fl = FeedbackLinearization::new(plants[0], FlSettings::default()).unwrap();
    assert!(PlanarLanes::new(plants[0], fl.clone(), None, None, Integrator::Exact).is_none());
    let boxes =
        ObstacleField::new(vec![Obstacle::fixed(Shape::Box { half_extents: [0.2, 0.2] }, [0.0, 0.0])])
            .unwrap();
    assert!(PlanarLanes::new(plants[0], fl, None, Some(&boxes), Integrator::Rk4).is_none());
}

/// The spherical kernel (Model O torque plant, torque cascade of the Taylor law, RK4) on
/// both instruction sets equals `step_env` on every environment bit for bit: platform
/// headings off zero, power-of-two and other horizons, input weights, both torque clamps
/// active, halted and halting environments, angles outside (−π, π], and a reference that
/// stops (held at its last waypoint).
#[test]
fn spherical_kernel_equals_the_scalar_step() {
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
        let kernel =
            LaneKernel::Spherical(Box::new(SphericalLanes::new(plant, &cascade, Integrator::Rk4).unwrap()));
        assert!(SphericalLanes::new(plant, &cascade, Integrator::Euler).is_none());
        let envs = || -> Vec<Agent<TorqueCascade<SphericalLaw<f64>>, 7>> {
            (0..CHUNK - 3)
                .map(|i| {
                    let a = i as f64 * 0.731;
                    let mut z = SVector::<f64, 7>::from_fn(|c, _| 2.0 * (a * (c + 1) as f64).sin());
                    match i {
                        7 => z[5] = 1e308,     // the torque overflows: halts
                        9 => z[3] = 40.0,      // wrapped after one step
                        13 => z[6] = f64::NAN, // not finite: halts at once
                        _ => {}
                    }
                    Agent { halted: i == 11, ..Agent::new(cascade.clone(), z) }
                })
                .collect()
        };
        for reference in &refs {
            let sim = SimSettings { dt: 5e-3, t0: 0.1, ..SimSettings::default() };
            let world = World { obstacles: None, robot_radius: 0.0 };
            let expected = run_scalar::<_, _, _, 7, 2>(&plant, reference, envs(), &sim, world, 40);
            assert!(expected.6[7].is_some() && expected.6[13].is_some() && expected.1[11]);
            assert!(expected.4.contains(&ControlStatus::Saturated.code()));
            for isa in Isa::available() {
                let got =
                    run_kernel::<_, _, _, 7, 2>(isa, &kernel, &plant, reference, envs(), &sim, world, 40);
                assert!(got == expected, "{isa:?} psi0 {psi0} h {h} w {w}");
                ran += 1;
            }
        }
    }
    assert!(ran >= 6);
}
