//! Spherical-robot control (spec `spherical.md` §3–§6, §10, §11 T6–T18).

use std::sync::Arc;

use nonholo::control::{
    Avoidance, Context, ControlStatus, Controller, KinematicLaw, SphericalFl, SphericalFlSettings,
    SphericalLaw, TaylorPredictive, TaylorSettings, TorqueCascade, TorqueSettings, TrackingPoint,
};
use nonholo::error::Error;
use nonholo::math::{SVector, Vector2};
use nonholo::models::{Dynamics, SphericalDynamic, SphericalModel, SphericalParams, SphericalRobot};
use nonholo::obstacles::{Obstacle, ObstacleField, Shape};
use nonholo::reference::{Diamond, DiamondTiming, Reference, Spiral};

type Z = SVector<f64, 7>;
const TAU: f64 = std::f64::consts::TAU;

fn robot(model: SphericalModel) -> SphericalRobot<f64> {
    SphericalRobot::new(model, SphericalParams::default()).unwrap()
}

// ---- spec §6 scenarios ---------------------------------------------------------------------

fn diamond() -> Diamond<f64> {
    Diamond::new(10.0, TAU / 80.0, [0.0, 0.0], DiamondTiming::Smooth).unwrap()
}
fn spiral() -> Spiral<f64> {
    Spiral::new(1.0, 0.15, TAU / 30.0, [0.0, 0.0]).unwrap()
}
/// Circles of radius `D_i` (the inflated sizes; the robot disc radius is then 0).
fn circles(list: &[([f64; 2], f64)]) -> Arc<ObstacleField> {
    Arc::new(
        ObstacleField::new(
            list.iter().map(|&(c, d)| Obstacle::fixed(Shape::Circle { radius: d }, c)).collect(),
        )
        .unwrap(),
    )
}
fn diamond_obstacles() -> Arc<ObstacleField> {
    circles(&[
        ([5.212, 5.212], 1.0),
        ([-2.788, 6.788], 1.0),
        ([-7.712, 2.712], 1.2),
        ([-4.788, -4.788], 1.0),
        ([3.212, -7.212], 0.8),
        ([7.288, -2.288], 0.5),
    ])
}
fn spiral_obstacles() -> Arc<ObstacleField> {
    circles(&[([0.712, 1.963], 0.5), ([-2.537, 1.078], 0.6), ([-2.129, -3.617], 0.6), ([4.581, -2.010], 0.8)])
}
const DIAMOND_STARTS: [[f64; 2]; 3] = [[13.0, -3.0], [8.0, 2.0], [10.0, -1.0]];
const SPIRAL_STARTS: [[f64; 2]; 3] = [[3.0, -2.0], [-1.0, -1.0], [2.5, 1.0]];

#[derive(Clone, Copy, Debug, PartialEq)]
enum Law {
    Flc,
    Mpc,
}

fn kinematic_law(
    law: Law,
    robot: SphericalRobot<f64>,
    point: TrackingPoint<f64>,
    obstacles: Option<&Arc<ObstacleField>>,
) -> SphericalLaw<f64> {
    let mut l: SphericalLaw<f64> = match law {
        Law::Flc => SphericalFl::new(robot, SphericalFlSettings::default())
            .unwrap()
            .with_tracking_point(point)
            .unwrap()
            .into(),
        Law::Mpc => TaylorPredictive::new(robot, TaylorSettings::default())
            .unwrap()
            .with_tracking_point(point)
            .unwrap()
            .into(),
    };
    if let Some(field) = obstacles {
        let a = Avoidance::new(field.clone(), 0.0).unwrap();
        l = match l {
            SphericalLaw::Fl(f) => f.with_avoidance(a).into(),
            SphericalLaw::Taylor(t) => t.with_avoidance(a).into(),
        };
    }
    l
}

/// Outcome of one closed-loop torque run.
#[derive(Debug, Clone)]
struct Run {
    /// `(t, error)` when the law or the plant refused the state.
    failure: Option<(f64, Error)>,
    t_end: f64,
    final_error: f64,
    /// max |e| over t ≥ 5 s.
    max_error_after_5s: f64,
    rms_error: [f64; 2],
    min_clearance: f64,
    max_abs_phi: f64,
    min_lean_margin: f64,
    max_abs_tau: f64,
    rms_tau: [f64; 2],
    any_nan: bool,
    mode_steps: usize,
}

/// Continuous-time closed loop (spec §7): classical RK4, the controller evaluated in every
/// stage; stops at the first `Err` of the controller or of `check_state`.
fn run_cascade<K: KinematicLaw<f64>>(
    plant: &SphericalDynamic<f64>,
    ctrl: &mut TorqueCascade<K>,
    reference: &dyn Reference<f64>,
    clearance: Option<&Arc<ObstacleField>>,
    z0: Z,
    dt: f64,
    t_end: f64,
) -> Run {
    let steps = (t_end / dt).round() as usize;
    let mut z = z0;
    let mut run = Run {
        failure: None,
        t_end,
        final_error: f64::NAN,
        max_error_after_5s: 0.0,
        rms_error: [0.0; 2],
        min_clearance: f64::INFINITY,
        max_abs_phi: 0.0,
        min_lean_margin: f64::INFINITY,
        max_abs_tau: 0.0,
        rms_tau: [0.0; 2],
        any_nan: false,
        mode_steps: 0,
    };
    let mut n = 0usize;
    let mut f = |t: f64, z: &Z, ctrl: &mut TorqueCascade<K>| -> Result<(Z, Vector2<f64>), Error> {
        let cmd = ctrl.control(&Context::new(t, z, reference).with_dt(dt))?;
        let (u, _) = plant.saturate(&cmd.u);
        Ok((plant.derivative(t, z, &u), u))
    };
    for k in 0..=steps {
        let t = k as f64 * dt;
        let e = reference.sample(t).pos - Vector2::new(z[0], z[1]);
        run.any_nan |= !z.iter().all(|c| c.is_finite());
        if let Some(field) = clearance {
            run.min_clearance =
                run.min_clearance.min(field.signed_distance(&Vector2::new(z[0], z[1]), 0.0, t));
        }
        run.max_abs_phi = run.max_abs_phi.max(z[4].abs());
        run.min_lean_margin =
            run.min_lean_margin.min(plant.robot().lean_margin(&SphericalDynamic::split(&z).0));
        if t >= 5.0 {
            run.max_error_after_5s = run.max_error_after_5s.max(e.norm());
        }
        run.final_error = e.norm();
        if k == steps {
            break;
        }
        let stage = (|| {
            let (k1, u) = f(t, &z, ctrl)?;
            let mode = ctrl.mode();
            let (k2, _) = f(t + dt / 2.0, &(z + k1 * (dt / 2.0)), ctrl)?;
            let (k3, _) = f(t + dt / 2.0, &(z + k2 * (dt / 2.0)), ctrl)?;
            let (k4, _) = f(t + dt, &(z + k3 * dt), ctrl)?;
            let next = z + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0);
            plant.check_state(&next)?;
            Ok::<_, Error>((next, u, mode))
        })();
        match stage {
            Ok((next, u, mode)) => {
                for j in 0..2 {
                    run.rms_error[j] += e[j] * e[j];
                    run.rms_tau[j] += u[j] * u[j];
                }
                run.max_abs_tau = run.max_abs_tau.max(u[0].abs()).max(u[1].abs());
                run.mode_steps += usize::from(mode == 1);
                n += 1;
                z = next;
            }
            Err(err) => {
                run.failure = Some((t, err));
                run.t_end = t;
                break;
            }
        }
    }
    for j in 0..2 {
        run.rms_error[j] = (run.rms_error[j] / n.max(1) as f64).sqrt();
        run.rms_tau[j] = (run.rms_tau[j] / n.max(1) as f64).sqrt();
    }
    run
}

/// Model L start heading: along the reference direction at t = 0 (spec §6: π/2 for the
/// diamond, whose start speed is zero).
fn start_heading(reference: &dyn Reference<f64>, is_diamond: bool) -> f64 {
    if is_diamond {
        TAU / 4.0
    } else {
        reference.sample(0.0).heading()
    }
}

fn z_start(robot: &SphericalRobot<f64>, p: [f64; 2], heading: f64) -> Z {
    SphericalDynamic::join(&robot.initial_configuration(Vector2::new(p[0], p[1]), heading), &Vector2::zeros())
}

#[allow(clippy::too_many_arguments)]
fn scenario_run(
    model: SphericalModel,
    law: Law,
    point: TrackingPoint<f64>,
    is_diamond: bool,
    with_obstacles: bool,
    start: [f64; 2],
    dt: f64,
) -> Run {
    let robot = robot(model);
    let (reference, field, t_end): (Box<dyn Reference<f64>>, _, f64) = if is_diamond {
        (Box::new(diamond()), diamond_obstacles(), 80.0)
    } else {
        (Box::new(spiral()), spiral_obstacles(), 40.0)
    };
    let obstacles = with_obstacles.then_some(&field);
    let k = kinematic_law(law, robot, point, obstacles);
    let mut ctrl = TorqueCascade::new(k, TorqueSettings::default()).unwrap();
    let plant = SphericalDynamic::new(robot);
    let z0 = z_start(&robot, start, start_heading(reference.as_ref(), is_diamond));
    run_cascade(&plant, &mut ctrl, reference.as_ref(), Some(&field), z0, dt, t_end)
}

#[test]
#[ignore]
fn explore_model_l() {
    let points: Vec<(String, TrackingPoint<f64>)> = std::env::var("POINTS")
        .unwrap_or("centre".into())
        .split(',')
        .map(|s| {
            if s == "centre" {
                (s.to_string(), TrackingPoint::Centre)
            } else {
                let mut it = s.split(':').map(|x| x.parse::<f64>().unwrap());
                let (l, w, a) = (it.next().unwrap(), it.next().unwrap(), it.next().unwrap());
                (
                    s.to_string(),
                    TrackingPoint::LeanAware {
                        lookahead: l,
                        window: w,
                        max_angle: a.to_radians(),
                        speed_floor: 0.01,
                    },
                )
            }
        })
        .collect();
    let obstacles = std::env::var("OBST").map(|s| s == "1").unwrap_or(true);
    for (name, point) in &points {
        for (is_diamond, starts) in [(true, &DIAMOND_STARTS[..2]), (false, &SPIRAL_STARTS[..2])] {
            for &s in starts {
                for law in [Law::Flc, Law::Mpc] {
                    let r = scenario_run(SphericalModel::Lean, law, *point, is_diamond, obstacles, s, 2e-3);
                    println!(
                        "{name:>10} {} {:?} {law:?}: fail {:?} final {:.2e} max>5s {:.3} rms ({:.3},{:.3}) clr {:.3} |phi| {:.2} tau {:.1} rms tau ({:.2},{:.2})",
                        if is_diamond { "diamond" } else { "spiral " },
                        s,
                        r.failure.map(|(t, _)| t),
                        r.final_error,
                        r.max_error_after_5s,
                        r.rms_error[0],
                        r.rms_error[1],
                        r.min_clearance,
                        r.max_abs_phi,
                        r.max_abs_tau,
                        r.rms_tau[0],
                        r.rms_tau[1]
                    );
                }
            }
        }
    }
}
