//! Spherical-robot control (spec `spherical.md` §3–§6, §10, §11 T6–T18).

use nonholo::math::SplitMix64;
use std::sync::Arc;

use nonholo::control::{
    velocity_lyapunov, Avoidance, Context, ControlStatus, Controller, KinematicLaw, ObstacleFeedback,
    SphericalFl, SphericalFlSettings, SphericalLaw, TaylorPredictive, TaylorSettings, TorqueCascade,
    TorqueSettings, TrackingPoint,
};
use nonholo::error::Error;
use nonholo::integrate::Integrator;
use nonholo::math::{Matrix2, SVector, Vector2};
use nonholo::models::{
    Dynamics, SphericalDynamic, SphericalKinematic, SphericalModel, SphericalParams, SphericalRobot,
};
use nonholo::obstacles::{Motion, Obstacle, ObstacleField, Shape};
use nonholo::reference::{AnyReference, Diamond, DiamondTiming, RefSample, Reference, Spiral};

type Q = SVector<f64, 5>;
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
    /// max |φ| over the last 10 s.
    late_abs_phi: f64,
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
        late_abs_phi: 0.0,
        min_lean_margin: f64::INFINITY,
        max_abs_tau: 0.0,
        rms_tau: [0.0; 2],
        any_nan: false,
        mode_steps: 0,
    };
    let mut n = 0usize;
    let f = |t: f64, z: &Z, ctrl: &mut TorqueCascade<K>| -> Result<(Z, Vector2<f64>), Error> {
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
        if t >= t_end - 10.0 {
            run.late_abs_phi = run.late_abs_phi.max(z[4].abs());
        }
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

/// Which obstacles a §6 scenario uses.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Obstacles {
    None,
    Static,
    /// The moving obstacle of spec §6: on the diamond `r_diamond(40 − t) + (0.2, 0.2)`, on the
    /// spiral `r_spiral(12) + (0.2, 0.2) + (0.4, −0.3)(t − 12)`; D = 0.6.
    Moving,
}

fn moving_spiral_obstacle() -> Arc<ObstacleField> {
    let at12 = spiral().sample(12.0).pos;
    let motion = Motion::ConstantVelocity {
        origin: [at12[0] + 0.2, at12[1] + 0.2],
        velocity: [0.4, -0.3],
        t0: 12.0,
        angle: 0.0,
    };
    Arc::new(ObstacleField::new(vec![Obstacle { shape: Shape::Circle { radius: 0.6 }, motion }]).unwrap())
}

fn moving_diamond_obstacle() -> Arc<ObstacleField> {
    let motion = Motion::AlongReference {
        reference: Box::new(AnyReference::Diamond(diamond())),
        time_offset: 40.0,
        time_scale: -1.0,
        offset: [0.2, 0.2],
        angle: 0.0,
    };
    Arc::new(ObstacleField::new(vec![Obstacle { shape: Shape::Circle { radius: 0.6 }, motion }]).unwrap())
}

struct Scenario {
    model: SphericalModel,
    law: Law,
    point: TrackingPoint<f64>,
    diamond: bool,
    obstacles: Obstacles,
    start: [f64; 2],
    dt: f64,
}

impl Scenario {
    fn run(&self) -> Run {
        let robot = robot(self.model);
        let (reference, t_end): (Box<dyn Reference<f64>>, f64) =
            if self.diamond { (Box::new(diamond()), 80.0) } else { (Box::new(spiral()), 40.0) };
        let field = match (self.obstacles, self.diamond) {
            (Obstacles::Moving, true) => moving_diamond_obstacle(),
            (Obstacles::Moving, false) => moving_spiral_obstacle(),
            (_, true) => diamond_obstacles(),
            (_, false) => spiral_obstacles(),
        };
        let active = (self.obstacles != Obstacles::None).then_some(&field);
        let k = kinematic_law(self.law, robot, self.point, active);
        let mut ctrl = TorqueCascade::new(k, TorqueSettings::default()).unwrap();
        let plant = SphericalDynamic::new(robot);
        let z0 = z_start(&robot, self.start, start_heading(reference.as_ref(), self.diamond));
        run_cascade(&plant, &mut ctrl, reference.as_ref(), active, z0, self.dt, t_end)
    }

    fn name(&self) -> String {
        format!(
            "{:?} {} {:?} {:?} from {:?} ({:?})",
            self.model,
            if self.diamond { "diamond" } else { "spiral" },
            self.obstacles,
            self.law,
            self.start,
            self.point
        )
    }
}

fn print_run(name: &str, r: &Run) {
    println!(
        "{name}: failure {:?}, final |e| {:.2e}, max |e| after 5 s {:.3}, RMS e ({:.3}, {:.3}), \
         clearance {:.3}, max |phi| {:.3}, max |tau| {:.1}, RMS tau ({:.3}, {:.3}), field-active steps {}",
        r.failure.map(|(t, e)| (t, e.to_string())),
        r.final_error,
        r.max_error_after_5s,
        r.rms_error[0],
        r.rms_error[1],
        r.min_clearance,
        r.max_abs_phi,
        r.max_abs_tau,
        r.rms_tau[0],
        r.rms_tau[1],
        r.mode_steps
    );
}

/// A straight reference `r(t) = p0 + v t` (constant velocity).
struct Line {
    p0: Vector2<f64>,
    v: Vector2<f64>,
}

impl Reference<f64> for Line {
    fn sample(&self, t: f64) -> RefSample<f64> {
        RefSample { pos: self.p0 + self.v * t, vel: self.v, acc: Vector2::zeros() }
    }
}

/// Kinematic closed loop (velocity inputs), RK4 with the law evaluated in every stage.
fn run_kinematic<C: Controller<f64, 5, 2>>(
    plant: &SphericalKinematic<f64>,
    ctrl: &mut C,
    reference: &dyn Reference<f64>,
    q0: Q,
    dt: f64,
    steps: usize,
    mut each: impl FnMut(f64, &Q),
) -> Q {
    let mut q = q0;
    let mut f = |t: f64, q: &Q| {
        let u = ctrl.control(&Context::new(t, q, reference).with_dt(dt)).unwrap().u;
        plant.derivative(t, q, &u)
    };
    for k in 0..steps {
        let t = k as f64 * dt;
        each(t, &q);
        let k1 = f(t, &q);
        let k2 = f(t + dt / 2.0, &(q + k1 * (dt / 2.0)));
        let k3 = f(t + dt / 2.0, &(q + k2 * (dt / 2.0)));
        let k4 = f(t + dt, &(q + k3 * dt));
        q += (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0);
    }
    each(steps as f64 * dt, &q);
    q
}

fn pos(q: &Q) -> Vector2<f64> {
    Vector2::new(q[0], q[1])
}

/// Deterministic pseudo-random numbers in [−1, 1) (the crate's one generator).
struct Uniforms(SplitMix64);
impl Uniforms {
    fn next(&mut self) -> f64 {
        self.0.range(-1.0, 1.0)
    }
}

fn random_q(rng: &mut Uniforms, model: SphericalModel) -> Q {
    let phi = match model {
        SphericalModel::Lean => 1.3 * rng.next(),
        SphericalModel::Level => 3.0 * rng.next(),
    };
    Q::new(5.0 * rng.next(), 5.0 * rng.next(), 3.0 * rng.next(), 10.0 * rng.next(), phi)
}

// ---- T6–T9: kinematic laws -------------------------------------------------------------------

#[test]
fn t6_flc_exponential_decay_and_lyapunov() {
    // Constant reference velocity; per-axis gains differ so the check is per component.
    let line = Line { p0: Vector2::new(0.5, -0.4), v: Vector2::new(0.3, 0.2) };
    let gains = [2.0, 3.0];
    // Model L: heading near the initial demand direction ṙ + k∘e(0) (angle −0.66 rad), so the
    // lean stays inside the valid domain while it moves.
    for (model, psi0) in [(SphericalModel::Level, 0.0), (SphericalModel::Lean, -0.3)] {
        let robot = robot(model);
        let plant = SphericalKinematic::new(robot);
        let settings = SphericalFlSettings { gains, ..SphericalFlSettings::default() };
        let mut ctrl = SphericalFl::new(robot, settings).unwrap();
        let q0 = Q::new(0.0, 0.0, psi0, 0.0, 0.0);
        let e0 = line.sample(0.0).pos - pos(&q0);
        let dt = 1e-3;
        let mut samples = Vec::new();
        run_kinematic(&plant, &mut ctrl, &line, q0, dt, 3000, |t, q| {
            samples.push((t, line.sample(t).pos - pos(q), q[4]));
        });
        let mut worst: f64 = 0.0;
        for &(t, e, _) in &samples {
            for i in 0..2 {
                let expect = e0[i] * (-gains[i] * t).exp();
                worst = worst.max((e[i] - expect).abs() / expect.abs());
            }
        }
        println!("{model:?}: max relative deviation from e(0)∘exp(−kt): {worst:.2e}");
        assert!(worst < 1e-6, "{model:?}: {worst}");
        // V₁ = ½|e|² strictly decreasing, and V̇₁ = −k₁e_x² − k₂e_y² (central differences).
        let v1 = |e: &Vector2<f64>| 0.5 * e.norm_squared();
        for w in samples.windows(3) {
            assert!(v1(&w[2].1) < v1(&w[1].1));
            let vdot = (v1(&w[2].1) - v1(&w[0].1)) / (2.0 * dt);
            let e = w[1].1;
            let expect = -gains[0] * e[0] * e[0] - gains[1] * e[1] * e[1];
            assert!((vdot - expect).abs() < 1e-5 * expect.abs(), "{vdot} vs {expect}");
        }
        if model == SphericalModel::Lean {
            // The lean moved: G(q) varied, the decay did not.
            let max_phi = samples.iter().map(|s| s.2.abs()).fold(0.0, f64::max);
            assert!(max_phi > 0.05, "lean {max_phi}");
        }
    }
}

#[test]
fn t7_taylor_equals_fl_with_inverse_horizon() {
    let mut rng = Uniforms(SplitMix64::new(7));
    let h = 0.3;
    let refs: [Box<dyn Reference<f64>>; 3] = [
        Box::new(diamond()),
        Box::new(spiral()),
        Box::new(Line { p0: Vector2::new(1.0, 2.0), v: Vector2::new(-0.3, 0.4) }),
    ];
    let mut worst: f64 = 0.0;
    for model in [SphericalModel::Level, SphericalModel::Lean] {
        let robot = robot(model);
        let points: Vec<TrackingPoint<f64>> = match model {
            SphericalModel::Level => vec![TrackingPoint::Centre],
            SphericalModel::Lean => vec![TrackingPoint::Centre, TrackingPoint::lean_aware()],
        };
        for point in points {
            let mpc = TaylorPredictive::new(robot, TaylorSettings { horizon: h, control_weight: 0.0 })
                .unwrap()
                .with_tracking_point(point)
                .unwrap();
            let fl =
                SphericalFl::new(robot, SphericalFlSettings { gains: [1.0 / h; 2], ..Default::default() })
                    .unwrap()
                    .with_tracking_point(point)
                    .unwrap();
            for _ in 0..300 {
                let q = random_q(&mut rng, model);
                let t = 40.0 * (rng.next() + 1.0);
                for r in &refs {
                    let a = mpc.desired_velocity(t, &q, r.as_ref()).unwrap();
                    let b = fl.desired_velocity(t, &q, r.as_ref()).unwrap();
                    assert!(a.iter().all(|x| x.is_finite()), "{a}");
                    worst = worst.max((a - b).norm() / (1.0 + a.norm()));
                }
            }
        }
    }
    println!("max |u_MPC − u_FL| / (1 + |u|) = {worst:.2e}");
    assert!(worst < 1e-12);
    // Closed loop: e(t) = e(0) e^{−t/h}.
    let h = 0.5;
    let line = Line { p0: Vector2::new(0.5, -0.4), v: Vector2::new(0.3, 0.2) };
    let robot = robot(SphericalModel::Lean);
    let mut ctrl = TaylorPredictive::new(robot, TaylorSettings::default()).unwrap();
    let q0 = Q::new(0.0, 0.0, 0.5, 0.0, 0.0);
    let e0 = line.sample(0.0).pos;
    let mut dev: f64 = 0.0;
    run_kinematic(&SphericalKinematic::new(robot), &mut ctrl, &line, q0, 1e-3, 3000, |t, q| {
        let e = line.sample(t).pos - pos(q);
        dev = dev.max((e - e0 * (-t / h).exp()).norm() / (e0.norm() * (-t / h).exp()));
    });
    assert!(dev < 1e-6, "Taylor decay deviation {dev}");
}

#[test]
fn t8_control_weight_leaves_the_predicted_lag() {
    // Model O, straight line, constant ṙ: e_ss = (w_u/(hR²)) ṙ (spec §3.1 warning).
    let rdot = Vector2::new(0.3, 0.1);
    let line = Line { p0: Vector2::new(0.2, 0.1), v: rdot };
    let robot = robot(SphericalModel::Level);
    let r2 = 0.15f64 * 0.15;
    for (w_u, h) in [(1e-3, 0.5), (2e-3, 0.3)] {
        let mut ctrl =
            TaylorPredictive::new(robot, TaylorSettings { horizon: h, control_weight: w_u }).unwrap();
        let t_end = 25.0;
        let dt = 1e-3;
        let q = run_kinematic(
            &SphericalKinematic::new(robot),
            &mut ctrl,
            &line,
            Q::zeros(),
            dt,
            (t_end / dt) as usize,
            |_, _| {},
        );
        let e = line.sample(t_end).pos - pos(&q);
        let expect = rdot * (w_u / (h * r2));
        println!("w_u = {w_u}, h = {h}: e_ss = {e:?}, predicted {expect:?}");
        assert!((e - expect).norm() < 1e-8 * expect.norm(), "{e} vs {expect}");
        assert!(expect.norm() > 1e-2, "the lag is not negligible");
    }
}

/// The cost of Eq. 22 evaluated from the plant's own position rate `ṗ = f(q, u)_{0:2}` (no
/// use of the law's `G`): `J = ½|ē + h(ṙ − ṗ)|² + ½ w_u |u|²`.
fn cost(
    plant: &SphericalKinematic<f64>,
    q: &Q,
    e_bar: &Vector2<f64>,
    rdot: &Vector2<f64>,
    h: f64,
    w_u: f64,
    u: &Vector2<f64>,
) -> f64 {
    let qd = plant.derivative(0.0, q, u);
    let pred = e_bar + (rdot - Vector2::new(qd[0], qd[1])) * h;
    0.5 * pred.norm_squared() + 0.5 * w_u * u.norm_squared()
}

/// Newton's method on `J` with central-difference gradient and Hessian.
fn numerical_minimiser(j: impl Fn(&Vector2<f64>) -> f64) -> Vector2<f64> {
    let step = 1e-2;
    let e = [Vector2::new(step, 0.0), Vector2::new(0.0, step)];
    let grad = |u: &Vector2<f64>| {
        Vector2::new(
            (j(&(u + e[0])) - j(&(u - e[0]))) / (2.0 * step),
            (j(&(u + e[1])) - j(&(u - e[1]))) / (2.0 * step),
        )
    };
    let mut u = Vector2::zeros();
    for _ in 0..6 {
        let g = grad(&u);
        let hess = Matrix2::from_fn(|i, k| (grad(&(u + e[k]))[i] - grad(&(u - e[k]))[i]) / (2.0 * step));
        u -= hess.try_inverse().unwrap() * g;
    }
    u
}

#[test]
fn t9_closed_form_minimises_the_cost() {
    let mut rng = Uniforms(SplitMix64::new(9));
    let field = spiral_obstacles();
    let mut worst: f64 = 0.0;
    let mut worst_grad: f64 = 0.0;
    for model in [SphericalModel::Level, SphericalModel::Lean] {
        let robot = robot(model);
        let plant = SphericalKinematic::new(robot);
        for (w_u, h) in [(0.0, 0.5), (1e-3, 0.5), (1.0, 0.3)] {
            for with_obstacles in [false, true] {
                let mut law =
                    TaylorPredictive::new(robot, TaylorSettings { horizon: h, control_weight: w_u }).unwrap();
                let avoidance = Avoidance::new(field.clone(), 0.0).unwrap();
                if with_obstacles {
                    law = law.with_avoidance(avoidance.clone());
                }
                for _ in 0..40 {
                    // Near the spiral obstacles so the field matters.
                    let mut q = random_q(&mut rng, model);
                    q[0] *= 0.6;
                    q[1] *= 0.6;
                    let t = 20.0 * (rng.next() + 1.0);
                    let r = spiral().sample(t);
                    let force = if with_obstacles { avoidance.force(&pos(&q), t) } else { Vector2::zeros() };
                    let e_bar = r.pos - pos(&q) + force;
                    let j = |u: &Vector2<f64>| cost(&plant, &q, &e_bar, &r.vel, h, w_u, u);
                    let closed = law.desired_velocity(t, &q, &spiral()).unwrap();
                    let numeric = numerical_minimiser(j);
                    worst = worst.max((closed - numeric).norm() / (1.0 + closed.norm()));
                    // ∂J/∂u = 0 at the closed form (central differences, relative to the scale of J).
                    let d = 1e-4;
                    let g = Vector2::new(
                        (j(&(closed + Vector2::new(d, 0.0))) - j(&(closed - Vector2::new(d, 0.0))))
                            / (2.0 * d),
                        (j(&(closed + Vector2::new(0.0, d))) - j(&(closed - Vector2::new(0.0, d))))
                            / (2.0 * d),
                    );
                    worst_grad = worst_grad.max(g.norm() / (1.0 + j(&Vector2::zeros())));
                }
            }
        }
    }
    println!("closed form vs Newton: {worst:.2e}; |∂J/∂u| at the closed form: {worst_grad:.2e}");
    assert!(worst < 1e-9, "{worst}");
    assert!(worst_grad < 1e-9, "{worst_grad}");
}

// ---- T10: torque layer -----------------------------------------------------------------------

#[test]
fn t10_velocity_error_decays_exponentially_and_v2_decreases() {
    let gains = [10.0, 14.0];
    for model in [SphericalModel::Level, SphericalModel::Lean] {
        let robot = robot(model);
        let plant = SphericalDynamic::new(robot);
        let law = TaylorPredictive::new(robot, TaylorSettings::default()).unwrap();
        let settings = TorqueSettings { gains, ..TorqueSettings::default() };
        let mut ctrl = TorqueCascade::new(law.clone(), settings).unwrap();
        let reference = spiral();
        let z0 = z_start(&robot, [1.3, -0.2], reference.sample(0.0).heading());
        let dt = 1e-3;
        let mut samples: Vec<(f64, Vector2<f64>, f64)> = Vec::new();
        let mut z = z0;
        let f = |t: f64, z: &Z, ctrl: &mut TorqueCascade<TaylorPredictive<f64>>| {
            let u = ctrl.control(&Context::new(t, z, &reference)).unwrap().u;
            plant.derivative(t, z, &u)
        };
        for k in 0..=1000 {
            let t = k as f64 * dt;
            let (q, v) = SphericalDynamic::split(&z);
            let e_v = law.desired_velocity(t, &q, &reference).unwrap() - v;
            samples.push((t, e_v, velocity_lyapunov(&(e_v + v), &v)));
            let k1 = f(t, &z, &mut ctrl);
            // The cascade exposes V₂ of its last call (here: the stage-1 call at (t, z)).
            assert!((ctrl.last_lyapunov() - samples[k].2).abs() <= 1e-12 * (1.0 + samples[k].2));
            let k2 = f(t + dt / 2.0, &(z + k1 * (dt / 2.0)), &mut ctrl);
            let k3 = f(t + dt / 2.0, &(z + k2 * (dt / 2.0)), &mut ctrl);
            let k4 = f(t + dt, &(z + k3 * dt), &mut ctrl);
            z += (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0);
        }
        let ev0 = samples[0].1.norm();
        assert!(ev0 > 5.0, "start-up velocity error {ev0}");
        let mut worst_ratio: f64 = 0.0;
        for &(t, e_v, _) in &samples {
            worst_ratio = worst_ratio.max(e_v.norm() / (ev0 * (-gains[0] * t).exp()));
            // Per channel: e_v,j(t) = e_v,j(0) e^{−k_j t}.
            for j in 0..2 {
                let expect = samples[0].1[j] * (-gains[j] * t).exp();
                assert!((e_v[j] - expect).abs() < 1e-4 * samples[0].1.norm() * (-gains[0] * t).exp() + 1e-12);
            }
        }
        println!("{model:?}: max ‖e_v(t)‖ / (‖e_v(0)‖ e^(−10t)) = {worst_ratio:.8}");
        assert!(worst_ratio <= 1.0 + 1e-4, "{model:?}: {worst_ratio}");
        for w in samples.windows(3) {
            assert!(w[2].2 <= w[1].2, "V₂ increased at t = {}", w[2].0);
            // V̇₂ = −e_vᵀ K e_v by central differences.
            let vdot = (w[2].2 - w[0].2) / (2.0 * dt);
            let e = w[1].1;
            let expect = -(gains[0] * e[0] * e[0] + gains[1] * e[1] * e[1]);
            assert!((vdot - expect).abs() < 2e-3 * expect.abs() + 1e-12, "t={}: {vdot} vs {expect}", w[1].0);
        }
    }
}

#[test]
fn desired_acceleration_matches_the_analytic_form() {
    // spec §4: Model O without obstacles, FLC v̇_d = G⁻¹(r̈ + K(ṙ − Gv)), MPC (w_u = 0)
    // v̇_d = G⁻¹(r̈ + (ṙ − Gv)/h).
    let robot = robot(SphericalModel::Level);
    let g = robot.position_map(&Q::zeros());
    let ginv = robot.position_map_inverse(&Q::zeros()).unwrap();
    let mut rng = Uniforms(SplitMix64::new(11));
    let fl = TorqueCascade::new(
        SphericalFl::new(robot, SphericalFlSettings::default()).unwrap(),
        TorqueSettings::default(),
    )
    .unwrap();
    let mpc = TorqueCascade::new(
        TaylorPredictive::new(robot, TaylorSettings::default()).unwrap(),
        TorqueSettings::default(),
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let q = random_q(&mut rng, SphericalModel::Level);
        let v = Vector2::new(5.0 * rng.next(), 5.0 * rng.next());
        let t = 30.0 * (rng.next() + 1.0);
        for (reference, name) in [(&spiral() as &dyn Reference<f64>, "spiral"), (&diamond(), "diamond")] {
            let r = reference.sample(t);
            let (_, a_fl) = fl.desired_motion(t, &q, &v, reference).unwrap();
            let (_, a_mpc) = mpc.desired_motion(t, &q, &v, reference).unwrap();
            let expect_fl = ginv * (r.acc + (r.vel - g * v) * 2.0);
            let expect_mpc = ginv * (r.acc + (r.vel - g * v) / 0.5);
            let d = (a_fl - expect_fl).norm().max((a_mpc - expect_mpc).norm()) / (1.0 + expect_fl.norm());
            assert!(d < 1e-6, "{name}: {d}");
            worst = worst.max(d);
        }
    }
    println!("max relative error of the central-difference v̇_d: {worst:.2e}");
}

// ---- T12–T16: closed loops, Model O ----------------------------------------------------------

#[test]
fn t11_t12_obstacle_free_cascades_converge() {
    for diamond in [true, false] {
        let starts = if diamond { DIAMOND_STARTS } else { SPIRAL_STARTS };
        for start in starts {
            let mut runs = Vec::new();
            for law in [Law::Flc, Law::Mpc] {
                let sc = Scenario {
                    model: SphericalModel::Level,
                    law,
                    point: TrackingPoint::Centre,
                    diamond,
                    obstacles: Obstacles::None,
                    start,
                    dt: 5e-3,
                };
                let r = sc.run();
                print_run(&sc.name(), &r);
                assert!(r.failure.is_none() && !r.any_nan);
                assert!(r.final_error < 1e-3, "{}: final {}", sc.name(), r.final_error);
                assert!(r.max_error_after_5s < 0.05, "{}: after 5 s {}", sc.name(), r.max_error_after_5s);
                // T11: bounded torques (peak at t = 0 from v(0) = 0 ≠ v_d(0)).
                assert!(r.max_abs_tau < 30.0 && r.rms_tau[0] < 1.0 && r.rms_tau[1] < 1.0, "{}", sc.name());
                assert_eq!(r.mode_steps, 0);
                runs.push(r);
            }
            // FLC (k = 2) and MPC (h = 0.5) are the same law without obstacles.
            assert!((runs[0].rms_error[0] - runs[1].rms_error[0]).abs() < 1e-9);
            assert!((runs[0].rms_tau[1] - runs[1].rms_tau[1]).abs() < 1e-6);
        }
    }
}

#[test]
fn zero_order_hold_simulation_also_converges() {
    // What the simulator does: control once per step, held over an RK4 step (Integrator::step).
    let robot = robot(SphericalModel::Level);
    let plant = SphericalDynamic::new(robot);
    let law = SphericalFl::new(robot, SphericalFlSettings::default()).unwrap();
    let mut ctrl = TorqueCascade::new(law, TorqueSettings::default()).unwrap();
    let reference = spiral();
    let mut z = z_start(&robot, SPIRAL_STARTS[0], 0.0);
    let dt = 5e-3;
    for k in 0..8000 {
        let t = k as f64 * dt;
        let cmd = ctrl.control(&Context::new(t, &z, &reference).with_dt(dt)).unwrap();
        z = Integrator::Rk4.step(&plant, t, &z, &cmd.u, dt).unwrap();
        plant.check_state(&z).unwrap();
    }
    let e = (reference.sample(40.0).pos - Vector2::new(z[0], z[1])).norm();
    assert!(e < 1e-3, "ZOH final error {e}");
}

#[test]
fn t13_t16_model_o_obstacles_keep_clearance() {
    let mut cases = Vec::new();
    for diamond in [true, false] {
        for start in if diamond { DIAMOND_STARTS } else { SPIRAL_STARTS } {
            cases.push((diamond, Obstacles::Static, start));
        }
    }
    for start in &DIAMOND_STARTS[..2] {
        cases.push((true, Obstacles::Moving, *start));
    }
    for start in &SPIRAL_STARTS[..2] {
        cases.push((false, Obstacles::Moving, *start));
    }
    for (diamond, obstacles, start) in cases {
        for law in [Law::Flc, Law::Mpc] {
            let sc = Scenario {
                model: SphericalModel::Level,
                law,
                point: TrackingPoint::Centre,
                diamond,
                obstacles,
                start,
                dt: 5e-3,
            };
            let r = sc.run();
            print_run(&sc.name(), &r);
            assert!(r.failure.is_none() && !r.any_nan, "{}", sc.name());
            assert!(r.min_clearance > 0.05, "{}: clearance {}", sc.name(), r.min_clearance);
            assert!(r.final_error < 1e-2, "{}: final {}", sc.name(), r.final_error);
            assert!(r.mode_steps > 0, "{}: the field never acted", sc.name());
            assert!(r.max_abs_tau < 30.0 && r.rms_tau[0] < 1.0 && r.rms_tau[1] < 1.0, "{}", sc.name());
        }
    }
}

// ---- Model L: the paper's laws vs the lean-aware point ---------------------------------------

fn model_l_obstacle_runs(point: TrackingPoint<f64>, obstacles: Obstacles) -> Vec<(String, Run)> {
    let mut out = Vec::new();
    for diamond in [true, false] {
        let starts = if diamond { &DIAMOND_STARTS[..2] } else { &SPIRAL_STARTS[..2] };
        for &start in starts {
            for law in [Law::Flc, Law::Mpc] {
                let sc =
                    Scenario { model: SphericalModel::Lean, law, point, diamond, obstacles, start, dt: 2e-3 };
                let r = sc.run();
                print_run(&sc.name(), &r);
                out.push((sc.name(), r));
            }
        }
    }
    out
}

#[test]
fn t18_model_l_paper_laws_go_singular_among_obstacles() {
    // spec §10.3: Model L, diamond + spiral with static obstacles, two starts each, FLC and MPC.
    let runs = model_l_obstacle_runs(TrackingPoint::Centre, Obstacles::Static);
    let failed: Vec<_> = runs.iter().filter(|(_, r)| r.failure.is_some()).collect();
    println!("Model L, paper laws, static obstacles: {} of {} runs went singular", failed.len(), runs.len());
    assert!(!failed.is_empty());
    for (name, r) in &runs {
        // Failure is reported as an error (law or plant domain check), never a NaN.
        assert!(!r.any_nan, "{name}");
        if let Some((_, err)) = r.failure {
            assert!(matches!(err, Error::Singular { .. }), "{name}: {err:?}");
            assert!(r.min_lean_margin > 0.04, "{name}: stopped at the boundary ({})", r.min_lean_margin);
        }
    }
}

#[test]
fn t15_model_l_obstacle_free_spiral_from_the_exact_start() {
    let robot = robot(SphericalModel::Lean);
    let reference = spiral();
    for law in [Law::Flc, Law::Mpc] {
        let k = kinematic_law(law, robot, TrackingPoint::Centre, None);
        let mut ctrl = TorqueCascade::new(k, TorqueSettings::default()).unwrap();
        let z0 = z_start(&robot, [1.0, 0.0], reference.sample(0.0).heading());
        let r = run_cascade(&SphericalDynamic::new(robot), &mut ctrl, &reference, None, z0, 2e-3, 40.0);
        print_run(&format!("Model L spiral exact start {law:?}"), &r);
        assert!(r.failure.is_none());
        assert!(r.final_error < 1e-3);
        assert!(r.max_abs_phi < 0.5, "{}", r.max_abs_phi);
    }
}

/// The lean bound of the forward cone, `atan((R/ℓ) tan α_max)`.
fn lean_bound(point: TrackingPoint<f64>) -> f64 {
    match point {
        TrackingPoint::LeanAware { lookahead, max_angle, .. } => {
            ((0.15 / lookahead) * max_angle.tan()).atan()
        }
        TrackingPoint::Centre => core::f64::consts::FRAC_PI_2,
    }
}

#[test]
fn model_l_lean_aware_point_completes_every_run() {
    let point = TrackingPoint::lean_aware();
    let bound = lean_bound(point);
    let with = model_l_obstacle_runs(point, Obstacles::Static);
    let without = model_l_obstacle_runs(point, Obstacles::None);
    for (name, r) in with.iter().chain(&without) {
        assert!(r.failure.is_none() && !r.any_nan, "{name}: {:?}", r.failure);
        assert!(r.min_lean_margin > 0.3, "{name}: lean margin {}", r.min_lean_margin);
        assert!(r.max_abs_phi < bound + 0.02, "{name}: |phi| {} > bound {bound}", r.max_abs_phi);
    }
    for (name, r) in &with {
        assert!(r.min_clearance > 0.0, "{name}: collision, clearance {}", r.min_clearance);
        assert!(r.mode_steps > 0);
    }
    for (name, r) in &without {
        if name.contains("spiral") {
            assert!(r.final_error < 1e-3, "{name}: {}", r.final_error);
            assert!(r.max_error_after_5s < 0.01, "{name}: {}", r.max_error_after_5s);
        } else {
            // Stop-and-turn vertices: the centre leaves the path briefly while turning with bounded lean.
            assert!(r.max_error_after_5s < 0.3, "{name}: {}", r.max_error_after_5s);
        }
    }
}

// ---- The lean-aware point's kinematics (the derivation in TrackingPoint::LeanAware) ----------

/// The tracked point `p + ℓ e_ψ`.
fn lookahead_point(q: &Q, l: f64) -> Vector2<f64> {
    Vector2::new(q[0] + l * q[2].cos(), q[1] + l * q[2].sin())
}

#[test]
fn lean_aware_internal_dynamics_match_the_reduced_oscillator() {
    // Straight reference at speed V, heading θ; start with p_ℓ = r_ℓ and heading error δ₀ (inside
    // the cone): exact tracking keeps e_ℓ = 0 and (δ, φ) follow
    // dδ/dϑ = −cos δ tan φ, dφ/dϑ = sin δ − (ℓ/R) cos δ tan φ in ϑ = V t / R. The centre law
    // instead conserves H = cos δ cos φ (spec §2.1.7).
    let (v, theta): (f64, f64) = (0.4, 0.3);
    let dir = Vector2::new(theta.cos(), theta.sin());
    let line = Line { p0: Vector2::new(1.0, 1.0), v: dir * v };
    let robot = robot(SphericalModel::Lean);
    let plant = SphericalKinematic::new(robot);
    let r = 0.15;
    for point in [TrackingPoint::Centre, TrackingPoint::lean_aware()] {
        let l = match point {
            TrackingPoint::LeanAware { lookahead, .. } => lookahead,
            TrackingPoint::Centre => 0.0,
        };
        let delta0 = 0.8;
        let psi0 = theta + delta0;
        // p_ℓ(0) = r_ℓ(0) = r(0) + ℓ dir.
        let p0 = line.p0 + dir * l - Vector2::new(psi0.cos(), psi0.sin()) * l;
        let q0 = Q::new(p0[0], p0[1], psi0, 0.0, 0.0);
        let mut ctrl = SphericalFl::new(robot, SphericalFlSettings::default())
            .unwrap()
            .with_tracking_point(point)
            .unwrap();
        let dt = 1e-3;
        let mut traj = Vec::new();
        run_kinematic(&plant, &mut ctrl, &line, q0, dt, 4000, |t, q| traj.push((t, *q)));
        // The reduced ODE with RK4 in ϑ, the same number of steps.
        let lr = l / r;
        let rhs = |x: Vector2<f64>| {
            Vector2::new(-x[0].cos() * x[1].tan(), x[0].sin() - lr * x[0].cos() * x[1].tan())
        };
        let mut x = Vector2::new(delta0, 0.0);
        let dth = v * dt / r;
        let mut worst_state: f64 = 0.0;
        let mut worst_track: f64 = 0.0;
        let mut h_values = Vec::new();
        for (k, (t, q)) in traj.iter().enumerate() {
            let delta = q[2] - theta;
            worst_state = worst_state.max((delta - x[0]).abs()).max((q[4] - x[1]).abs());
            let target = line.sample(*t).pos + dir * l;
            worst_track = worst_track.max((lookahead_point(q, l) - target).norm());
            h_values.push(delta.cos() * q[4].cos());
            if k + 1 < traj.len() {
                let k1 = rhs(x);
                let k2 = rhs(x + k1 * (dth / 2.0));
                let k3 = rhs(x + k2 * (dth / 2.0));
                let k4 = rhs(x + k3 * dth);
                x += (k1 + (k2 + k3) * 2.0 + k4) * (dth / 6.0);
            }
        }
        let (hmin, hmax) =
            h_values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &h| (a.0.min(h), a.1.max(h)));
        println!("{point:?}: |(δ,φ) − ODE| ≤ {worst_state:.1e}, |p_ℓ − r_ℓ| ≤ {worst_track:.1e}, H ∈ [{hmin:.6}, {hmax:.6}]");
        assert!(worst_track < 1e-9, "tracking {worst_track}");
        assert!(worst_state < 1e-6, "internal dynamics {worst_state}");
        match point {
            TrackingPoint::Centre => assert!(hmax - hmin < 1e-9, "H not conserved: {}", hmax - hmin),
            TrackingPoint::LeanAware { .. } => {
                assert!(h_values.windows(2).all(|w| w[1] >= w[0] - 1e-12), "H decreased");
                assert!(hmax - hmin > 0.1, "H grew by {}", hmax - hmin);
            }
        }
    }
}

#[test]
fn lean_aware_map_is_the_derivative_of_the_point() {
    // The law inverts G_ℓ: its output u must move p_ℓ at exactly the demanded χ, with ṗ_ℓ
    // taken by central differences of p + ℓ e_ψ along q̇ = S(q) u (the derivation's check).
    let robot = robot(SphericalModel::Lean);
    let l = 0.15;
    let point = TrackingPoint::LeanAware { lookahead: l, window: 1.0, max_angle: 1.5, speed_floor: 0.01 };
    let mut rng = Uniforms(SplitMix64::new(5));
    // A reference at rest at the origin: r_ℓ = r, ṙ_ℓ = 0, so the FL law is u = G_ℓ⁻¹ K (r − p_ℓ).
    let rest = Line { p0: Vector2::zeros(), v: Vector2::zeros() };
    let fl = SphericalFl::new(robot, SphericalFlSettings { gains: [1.0, 1.0], ..Default::default() })
        .unwrap()
        .with_tracking_point(point)
        .unwrap();
    let mut checked = 0;
    while checked < 100 {
        let q = random_q(&mut rng, SphericalModel::Lean);
        // Only demands inside the cone (there the law does not limit them).
        let chi = -lookahead_point(&q, l);
        let heading = Vector2::new(q[2].cos(), q[2].sin());
        if heading.dot(&chi) < chi.norm() * 1.5f64.cos() {
            continue;
        }
        checked += 1;
        let u = fl.desired_velocity(0.0, &q, &rest).unwrap();
        let qd = robot.s_matrix(&q) * u;
        let h = 1e-6;
        let pdot = (lookahead_point(&(q + qd * h), l) - lookahead_point(&(q - qd * h), l)) / (2.0 * h);
        let chi = -lookahead_point(&q, l);
        assert!((pdot - chi).norm() < 1e-6 * (1.0 + chi.norm()), "{pdot} vs {chi}");
    }
}

#[test]
fn lean_aware_cone_turns_the_robot_round_with_bounded_lean() {
    // Start pointing away from the direction of travel (δ₀ = 2.6 rad, the anti-damped branch):
    // the cone makes the robot turn round on a forward arc, the lean stays within the bound.
    let line = Line { p0: Vector2::new(0.0, 0.0), v: Vector2::new(0.3, 0.0) };
    let robot = robot(SphericalModel::Lean);
    let point = TrackingPoint::lean_aware();
    let bound = lean_bound(point);
    for law in [Law::Flc, Law::Mpc] {
        let k = kinematic_law(law, robot, point, None);
        let mut ctrl = TorqueCascade::new(k, TorqueSettings::default()).unwrap();
        let z0 = z_start(&robot, [0.0, 0.5], 2.6);
        let r = run_cascade(&SphericalDynamic::new(robot), &mut ctrl, &line, None, z0, 2e-3, 30.0);
        print_run(&format!("turn round {law:?}"), &r);
        assert!(r.failure.is_none());
        assert!(r.max_abs_phi < bound + 0.02, "{} vs {bound}", r.max_abs_phi);
        assert!(r.final_error < 1e-4, "{}", r.final_error);
        assert!(r.late_abs_phi < 1e-3, "lean not damped: {}", r.late_abs_phi);
        // The paper's law from the same start: the position converges as well, but the lean keeps
        // oscillating (H = cos δ cos φ is conserved, spec §2.1.7).
        let k = kinematic_law(law, robot, TrackingPoint::Centre, None);
        let mut ctrl = TorqueCascade::new(k, TorqueSettings::default()).unwrap();
        let c = run_cascade(&SphericalDynamic::new(robot), &mut ctrl, &line, None, z0, 2e-3, 30.0);
        print_run(&format!("turn round, paper law {law:?}"), &c);
        println!("late |phi|: lean-aware {:.2e}, paper law {:.3}", r.late_abs_phi, c.late_abs_phi);
        assert!(c.late_abs_phi > 0.3, "{}", c.late_abs_phi);
    }
}

// ---- Plumbing: settings, errors, status, modes, dispatch, f32 ---------------------------------

#[test]
fn settings_validation_names_the_field() {
    let robot = robot(SphericalModel::Lean);
    let bad = TaylorSettings { horizon: 0.0, control_weight: 0.0 };
    assert!(matches!(
        TaylorPredictive::new(robot, bad),
        Err(Error::InvalidParameter { field: "horizon", .. })
    ));
    let bad = TaylorSettings { horizon: 0.5, control_weight: -1.0 };
    assert!(matches!(
        TaylorPredictive::new(robot, bad),
        Err(Error::InvalidParameter { field: "control_weight", .. })
    ));
    let bad = SphericalFlSettings { gains: [2.0, f64::NAN], obstacle_feedback: ObstacleFeedback::Linear };
    assert_eq!(SphericalFl::new(robot, bad).unwrap_err(), Error::NonFinite { field: "gains" });
    let law = SphericalFl::new(robot, SphericalFlSettings::default()).unwrap();
    for (s, field) in [
        (TorqueSettings { gains: [0.0, 1.0], ..TorqueSettings::default() }, "gains"),
        (TorqueSettings { fd_step: -1.0, ..TorqueSettings::default() }, "fd_step"),
        (TorqueSettings { tau_max: 0.0, ..TorqueSettings::default() }, "tau_max"),
    ] {
        match TorqueCascade::new(law.clone(), s) {
            Err(Error::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    let p = TrackingPoint::LeanAware { lookahead: 0.15, window: 1.0, max_angle: 1.6, speed_floor: 0.01 };
    assert!(matches!(
        law.clone().with_tracking_point(p),
        Err(Error::InvalidParameter { field: "max_angle", .. })
    ));
    let p = TrackingPoint::LeanAware { lookahead: -0.1, window: 1.0, max_angle: 1.0, speed_floor: 0.01 };
    assert!(matches!(
        law.clone().with_tracking_point(p),
        Err(Error::InvalidParameter { field: "lookahead", .. })
    ));
    // The lean-aware point needs Model L.
    let level = SphericalFl::new(self::robot(SphericalModel::Level), SphericalFlSettings::default()).unwrap();
    assert!(matches!(level.with_tracking_point(TrackingPoint::lean_aware()), Err(Error::Unsupported { .. })));
    assert!(matches!(
        Avoidance::new(spiral_obstacles(), -1.0),
        Err(Error::InvalidParameter { field: "robot_radius", .. })
    ));
}

#[test]
fn laws_refuse_singular_and_non_finite_states() {
    let robot = robot(SphericalModel::Lean);
    let law = TaylorPredictive::new(robot, TaylorSettings::default()).unwrap();
    let q = Q::new(0.0, 0.0, 0.0, 0.0, 1.53);
    assert!(matches!(law.desired_velocity(0.0, &q, &spiral()), Err(Error::Singular { .. })));
    let q = Q::new(f64::NAN, 0.0, 0.0, 0.0, 0.0);
    assert_eq!(law.desired_velocity(0.0, &q, &spiral()), Err(Error::NonFinite { field: "state" }));
    let mut cascade = TorqueCascade::new(law, TorqueSettings::default()).unwrap();
    let z = SphericalDynamic::join(&Q::new(0.0, 0.0, 0.0, 0.0, -1.56), &Vector2::zeros());
    assert!(matches!(cascade.control(&Context::new(0.0, &z, &spiral())), Err(Error::Singular { .. })));
    // A NaN reference is an error, not a NaN command.
    struct Broken;
    impl Reference<f64> for Broken {
        fn sample(&self, _t: f64) -> RefSample<f64> {
            RefSample { pos: Vector2::new(f64::NAN, 0.0), vel: Vector2::zeros(), acc: Vector2::zeros() }
        }
    }
    let z = Z::zeros();
    assert_eq!(
        cascade.control(&Context::new(0.0, &z, &Broken)),
        Err(Error::NonFinite { field: "reference" })
    );
    // The lean-aware chord samples the reference one window ahead: NaN there is an error too.
    struct NanAfter5;
    impl Reference<f64> for NanAfter5 {
        fn sample(&self, t: f64) -> RefSample<f64> {
            let v = if t > 5.0 { f64::NAN } else { 0.1 };
            RefSample { pos: Vector2::new(v * t, 0.0), vel: Vector2::new(v, 0.0), acc: Vector2::zeros() }
        }
    }
    let law = SphericalFl::new(robot, SphericalFlSettings::default())
        .unwrap()
        .with_tracking_point(TrackingPoint::lean_aware())
        .unwrap();
    assert!(law.evaluate(3.0, &Q::zeros(), &NanAfter5).is_ok());
    assert_eq!(law.evaluate(4.5, &Q::zeros(), &NanAfter5), Err(Error::NonFinite { field: "reference" }));
}

#[test]
fn torque_clamp_reports_saturation_and_mode_follows_the_field() {
    let robot = robot(SphericalModel::Level);
    let field = diamond_obstacles();
    let law = TaylorPredictive::new(robot, TaylorSettings::default())
        .unwrap()
        .with_avoidance(Avoidance::new(field, 0.0).unwrap());
    let settings = TorqueSettings { tau_max: 2.0, ..TorqueSettings::default() };
    let mut cascade = TorqueCascade::new(law, settings).unwrap();
    // Far from the reference and at rest: large start-up torque, clipped; far from obstacles.
    let z = z_start(&robot, [13.0, -3.0], 0.0);
    let cmd = cascade.control(&Context::new(0.0, &z, &diamond())).unwrap();
    assert_eq!(cmd.status, ControlStatus::Saturated);
    assert!(cmd.u.iter().all(|t| t.abs() <= 2.0) && cmd.u.amax() == 2.0);
    assert!(cascade.last_record().torque.amax() > 2.0);
    assert_eq!(cascade.mode(), 0);
    // Next to obstacle 1 (5.212, 5.212), D = 1: the field is active.
    let z = z_start(&robot, [5.212 + 1.1, 5.212], 0.0);
    cascade.control(&Context::new(10.0, &z, &diamond())).unwrap();
    assert_eq!(cascade.mode(), 1);
    assert!(cascade.last_record().force.norm() > 1.0);
    cascade.reset();
    assert_eq!(cascade.mode(), 0);
    assert_eq!(cascade.last_lyapunov(), 0.0);
    // The plant clamps too.
    let plant = SphericalDynamic::new(robot).with_tau_max(2.0).unwrap();
    assert_eq!(plant.saturate(&Vector2::new(5.0, -1.0)), (Vector2::new(2.0, -1.0), true));
}

#[test]
fn flc_obstacle_feedback_options() {
    // With avoidance, Tanh feeds back k tanh(ē); Linear and the obstacle-free law feed back k ē.
    let robot = robot(SphericalModel::Level);
    let far = Arc::new(
        ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 0.5 }, [100.0, 100.0])]).unwrap(),
    );
    let line = Line { p0: Vector2::new(2.0, -1.0), v: Vector2::new(0.1, 0.2) };
    let q = Q::zeros();
    let ginv = robot.position_map_inverse(&q).unwrap();
    let e = line.sample(0.0).pos;
    let plain = SphericalFl::new(robot, SphericalFlSettings::default()).unwrap();
    let tanh = plain.clone().with_avoidance(Avoidance::new(far.clone(), 0.0).unwrap());
    let linear = SphericalFl::new(
        robot,
        SphericalFlSettings { obstacle_feedback: ObstacleFeedback::Linear, ..Default::default() },
    )
    .unwrap()
    .with_avoidance(Avoidance::new(far, 0.0).unwrap());
    let u_lin = ginv * (line.v + e * 2.0);
    let u_tanh = ginv * (line.v + Vector2::new(e[0].tanh(), e[1].tanh()) * 2.0);
    assert!((plain.desired_velocity(0.0, &q, &line).unwrap() - u_lin).norm() < 1e-12);
    assert!((linear.desired_velocity(0.0, &q, &line).unwrap() - u_lin).norm() < 1e-12);
    assert!((tanh.desired_velocity(0.0, &q, &line).unwrap() - u_tanh).norm() < 1e-12);
    // The modified error ē = e + F, F from potential::TanhRepulsion (Eq. 35–37).
    let near = Arc::new(
        ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 1.0 }, [0.0, 1.5])]).unwrap(),
    );
    let avoid = Avoidance::new(near, 0.0).unwrap();
    let f = avoid.force(&pos(&q), 0.0);
    assert!((f - Vector2::new(0.0, -4.0 * 0.5 * (1.0 - (2.0f64 * 0.5).tanh()))).norm() < 1e-12);
    let mpc = TaylorPredictive::new(robot, TaylorSettings::default()).unwrap().with_avoidance(avoid);
    let u = mpc.desired_velocity(0.0, &q, &line).unwrap();
    assert!((u - ginv * (line.v + (e + f) / 0.5)).norm() < 1e-12);
    assert_eq!(mpc.evaluate(0.0, &q, &line).unwrap().mode(), 1);
}

#[test]
fn spherical_law_dispatches_and_mismatched_model_runs() {
    let robot_l = robot(SphericalModel::Lean);
    let q = Q::new(0.3, -0.2, 0.4, 0.0, 0.2);
    let fl = SphericalFl::new(robot_l, SphericalFlSettings::default()).unwrap();
    let any: SphericalLaw<f64> = fl.clone().into();
    assert_eq!(any.desired_velocity(3.0, &q, &spiral()), fl.desired_velocity(3.0, &q, &spiral()));
    let mut k = any.clone();
    let cmd = k.control(&Context::new(3.0, &q, &spiral())).unwrap();
    assert_eq!(cmd.u, fl.desired_velocity(3.0, &q, &spiral()).unwrap());
    assert_eq!(cmd.status, ControlStatus::Ok);
    assert_eq!(any.robot(), &robot_l);
    // Model mismatch: the torque layer believes in heavier parameters; the loop still converges
    // (to a small lag), showing the two models are separate values.
    let heavy = SphericalRobot::new(
        SphericalModel::Level,
        SphericalParams { shell_mass: 1.5, shell_inertia: 0.02, ..SphericalParams::default() },
    )
    .unwrap();
    let robot_o = robot(SphericalModel::Level);
    let law = SphericalFl::new(robot_o, SphericalFlSettings::default()).unwrap();
    let mut ctrl = TorqueCascade::new(law, TorqueSettings::default()).unwrap().with_robot(heavy);
    assert_eq!(ctrl.robot(), &heavy);
    let z0 = z_start(&robot_o, SPIRAL_STARTS[0], 0.0);
    let r = run_cascade(&SphericalDynamic::new(robot_o), &mut ctrl, &spiral(), None, z0, 5e-3, 40.0);
    assert!(r.failure.is_none() && r.final_error < 1e-2, "mismatch final {}", r.final_error);
}

#[test]
fn f32_laws_agree_with_f64() {
    let r64 = robot(SphericalModel::Lean);
    let r32 = SphericalRobot::<f32>::new(SphericalModel::Lean, SphericalParams::default()).unwrap();
    let q64 = Q::new(1.0, -0.5, 0.7, 0.0, 0.3);
    let q32 = q64.map(|x| x as f32);
    let s64 = Spiral::new(1.0, 0.15, TAU / 30.0, [0.0, 0.0]).unwrap();
    let s32 = Spiral::<f32>::new(1.0, 0.15, (TAU / 30.0) as f32, [0.0, 0.0]).unwrap();
    let a = TaylorPredictive::new(r64, TaylorSettings::default())
        .unwrap()
        .desired_velocity(2.0, &q64, &s64)
        .unwrap();
    let b = TaylorPredictive::new(r32, TaylorSettings::default())
        .unwrap()
        .desired_velocity(2.0, &q32, &s32)
        .unwrap();
    assert!((b.map(f64::from) - a).norm() < 1e-4 * a.norm());
    // The cascade's default difference step suits f32.
    let s = TorqueSettings::<f32>::default();
    assert!(s.fd_step > 1e-3 && s.fd_step < 1e-2);
    assert_eq!(TorqueSettings::<f64>::default().fd_step, 1e-6);
    let law = TaylorPredictive::new(r32, TaylorSettings::default()).unwrap();
    let c32 = TorqueCascade::new(law, s).unwrap();
    let z32 = SVector::<f32, 7>::from([1.0, -0.5, 0.7, 0.0, 0.3, 0.5, -0.2]);
    let law64 = TaylorPredictive::new(r64, TaylorSettings::default()).unwrap();
    let c64 = TorqueCascade::new(law64, TorqueSettings::default()).unwrap();
    let t32 = c32.torque(2.0, &z32, &s32).unwrap().torque;
    let t64 = c64.torque(2.0, &z32.map(f64::from), &s64).unwrap().torque;
    assert!((t32.map(f64::from) - t64).norm() < 1e-2 * (1.0 + t64.norm()), "{t32} vs {t64}");
}
