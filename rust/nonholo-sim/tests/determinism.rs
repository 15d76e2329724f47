//! Batch == loop of single simulations, and parallel == serial, bit for bit.

use nonholo::prelude::*;
use nonholo_sim::{BatchSim, SimSettings, Simulator};

fn starts(n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|i| {
            let a = i as f64 * 0.731;
            Vector3::new(2.0 * a.cos() + 0.3, 1.5 * a.sin(), (3.0 * a).sin() * 3.0)
        })
        .collect()
}

fn setup() -> (Unicycle<f64>, FeedbackLinearization<f64>, Circle<f64>) {
    let model = Unicycle::new(UnicycleBounds { v_min: -1.0, v_max: 1.0, omega_max: 3.0 }).unwrap();
    let ctrl = FeedbackLinearization::new(model, FlSettings::default()).unwrap();
    (model, ctrl, Circle::new(2.0, 0.4, [0.0, 0.0], 0.0).unwrap())
}

#[test]
fn batch_equals_loop_of_single_and_parallel_equals_serial() {
    let (model, ctrl, circle) = setup();
    let x0 = starts(700);
    let steps = 300;
    let par = SimSettings { dt: 0.01, parallel: true, ..SimSettings::default() };
    let ser = SimSettings { parallel: false, ..par };
    let tp = BatchSim::new(model, ctrl.clone(), circle, &x0, par).unwrap().rollout(steps, 1).unwrap();
    let ts = BatchSim::new(model, ctrl.clone(), circle, &x0, ser).unwrap().rollout(steps, 1).unwrap();
    assert_eq!(tp, ts, "parallel != serial");
    // Saturation must actually occur for the status comparison to mean something.
    assert!(tp.status.iter().any(|&s| s == ControlStatus::Saturated.code()));
    for (i, x) in x0.iter().enumerate() {
        let mut sim = Simulator::new(model, ctrl.clone(), circle, *x, ser).unwrap();
        for k in 0..steps {
            let out = sim.step();
            for j in 0..2 {
                assert_eq!(out.u[j].to_bits(), tp.u[(k * x0.len() + i) * 2 + j].to_bits());
            }
            assert_eq!(out.status.code(), tp.status[k * x0.len() + i]);
        }
        for j in 0..3 {
            assert_eq!(sim.state()[j].to_bits(), tp.x[(steps * x0.len() + i) * 3 + j].to_bits());
        }
    }
}

#[test]
fn stride_keeps_every_kth_sample() {
    let (model, ctrl, circle) = setup();
    let x0 = starts(5);
    let s = SimSettings::default();
    let full = BatchSim::new(model, ctrl.clone(), circle, &x0, s).unwrap().rollout(100, 1).unwrap();
    let thin = BatchSim::new(model, ctrl, circle, &x0, s).unwrap().rollout(100, 10).unwrap();
    assert_eq!(thin.t.len(), 11);
    for k in 0..=10 {
        assert_eq!(thin.x[k * 15..(k + 1) * 15], full.x[k * 150..k * 150 + 15]);
        assert_eq!(thin.t[k], full.t[10 * k]);
    }
    for k in 0..10 {
        // the recorded input of a thinned row is the last one applied before the sample
        assert_eq!(thin.u[k * 10..(k + 1) * 10], full.u[(10 * k + 9) * 10..(10 * k + 10) * 10]);
    }
}

#[test]
fn bad_settings_are_refused() {
    let (model, ctrl, circle) = setup();
    let x0 = starts(2);
    let bad = SimSettings { dt: 0.0, ..SimSettings::default() };
    assert!(BatchSim::new(model, ctrl.clone(), circle, &x0, bad).is_err());
    let nan = vec![Vector3::new(f64::NAN, 0.0, 0.0)];
    assert!(matches!(
        BatchSim::new(model, ctrl.clone(), circle, &nan, SimSettings::default()),
        Err(Error::NonFinite { field: "x0" })
    ));
    let mut b = BatchSim::new(model, ctrl, circle, &x0, SimSettings::default()).unwrap();
    assert!(b.rollout(10, 0).is_err());
}

// ---- The lane kernel (planar plant × feedback linearisation × RK4/Euler) -------------------

use nonholo::reference::RefSample;
use nonholo_sim::systems::{PlanarController, PlanarPlant};
use nonholo_sim::Trajectory;

/// A controller the batch does not recognise, so it steps one environment at a time: the
/// scalar reference the lane kernel must reproduce bit for bit.
#[derive(Clone)]
struct OneAtATime<C>(C);

impl<C: Controller<f64, 3, 2>> Controller<f64, 3, 2> for OneAtATime<C> {
    fn control(&mut self, ctx: &Context<'_, f64, 3>) -> Result<Command<f64, 2>> {
        self.0.control(ctx)
    }
    fn tracked_point(&self, x: &Vector3<f64>) -> Vector2<f64> {
        self.0.tracked_point(x)
    }
}

/// A circle whose samples turn non-finite after `t_bad` (every environment's law fails there).
#[derive(Clone)]
struct BreaksAt(Circle<f64>, f64);

impl Reference<f64> for BreaksAt {
    fn sample(&self, t: f64) -> RefSample<f64> {
        let mut s = self.0.sample(t);
        if t >= self.1 {
            s.vel[0] = f64::INFINITY;
        }
        s
    }
}

/// Equal bit for bit (`==` on `f64` would let `0.0 == -0.0` and refuse `NaN == NaN`).
fn assert_same_bits(a: &Trajectory, b: &Trajectory, what: &str) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.t), bits(&b.t), "{what}: t");
    assert_eq!(bits(&a.x), bits(&b.x), "{what}: x");
    assert_eq!(bits(&a.u), bits(&b.u), "{what}: u");
    assert_eq!(a.status, b.status, "{what}: status");
    assert_eq!(bits(&a.err), bits(&b.err), "{what}: err");
    assert_eq!(a.halts, b.halts, "{what}: halts");
}

/// Starts that exercise the kernel's edges: headings far outside (−π, π] (one beyond the
/// sin/cos kernel's range, so its lane group takes the platform fallback), starts far from
/// the reference (saturating inputs), and one start so far out that the law overflows.
fn edgy_starts(n: usize) -> Vec<Vector3<f64>> {
    let mut x0 = starts(n);
    x0[3][2] = 1e7;
    x0[5][2] = -40.0;
    x0[8] = Vector3::new(30.0, -25.0, 3.0);
    x0[13] = Vector3::new(1e308, -1e308, 0.5);
    x0
}

/// Rolls out `x0` three ways (lane kernel; one at a time; a loop of single `Simulator` steps)
/// and checks they agree bit for bit, serial and parallel.
fn check_lanes_equal_scalar<P, R>(
    plant: P,
    ctrl: FeedbackLinearization<f64, P>,
    reference: R,
    x0: &[Vector3<f64>],
    integrator: Integrator,
    steps: usize,
) -> Trajectory
where
    P: Dynamics<f64, 3, 2> + Clone + Sync + Send + 'static,
    R: Reference<f64> + Clone + Sync,
{
    let par = SimSettings { dt: 0.01, integrator, t0: 0.25, parallel: true };
    let ser = SimSettings { parallel: false, ..par };
    let lanes = BatchSim::new(plant.clone(), ctrl.clone(), reference.clone(), x0, par).unwrap();
    assert_eq!(lanes.uses_lanes(), integrator != Integrator::Exact, "{integrator:?}");
    let one = BatchSim::new(plant.clone(), OneAtATime(ctrl.clone()), reference.clone(), x0, ser).unwrap();
    assert!(!one.uses_lanes());
    let tl = { lanes }.rollout(steps, 1).unwrap();
    let ts =
        BatchSim::new(plant.clone(), ctrl.clone(), reference.clone(), x0, ser).unwrap().rollout(steps, 1);
    let t1 = { one }.rollout(steps, 1).unwrap();
    assert_same_bits(&tl, &ts.unwrap(), "parallel lanes vs serial lanes");
    assert_same_bits(&tl, &t1, "lanes vs one at a time");
    // Thinned recording runs the kernel over blocks of several steps.
    let thin = BatchSim::new(plant.clone(), ctrl.clone(), reference.clone(), x0, par).unwrap();
    let thin = { thin }.rollout(steps, 7).unwrap();
    let n = x0.len();
    for row in 0..steps / 7 {
        let (k, k_thin) = ((row + 1) * 7, row + 1);
        assert_eq!(thin.x[k_thin * n * 3..(k_thin + 1) * n * 3], tl.x[k * n * 3..(k + 1) * n * 3]);
        assert_eq!(thin.status[row * n..(row + 1) * n], tl.status[(k - 1) * n..k * n]);
    }
    // And a loop of single simulations (the definition of a step).
    for (i, x) in x0.iter().enumerate().step_by(3) {
        let mut sim = Simulator::new(plant.clone(), ctrl.clone(), reference.clone(), *x, ser).unwrap();
        for k in 0..steps {
            let out = sim.step();
            for j in 0..2 {
                assert_eq!(out.u[j].to_bits(), tl.u[(k * n + i) * 2 + j].to_bits(), "env {i} step {k}");
            }
            assert_eq!(out.status.code(), tl.status[k * n + i], "env {i} step {k}");
        }
        for j in 0..3 {
            assert_eq!(sim.state()[j].to_bits(), tl.x[(steps * n + i) * 3 + j].to_bits(), "env {i}");
        }
    }
    tl
}

fn count(t: &Trajectory, s: ControlStatus) -> usize {
    t.status.iter().filter(|&&c| c == s.code()).count()
}

#[test]
fn lane_kernel_equals_scalar_for_unicycle_rk4_euler_and_exact() {
    let (model, ctrl, circle) = setup(); // bounded: |v| ≤ 1, |ω| ≤ 3
                                         // The same law over an unbounded model: only the plant clips (status Saturated all the same).
    let free = FeedbackLinearization::new(Unicycle::default(), FlSettings::default()).unwrap();
    let x0 = edgy_starts(203); // not a multiple of any lane width: tail environments
    let cases = [Integrator::Rk4, Integrator::Euler, Integrator::Exact].map(|i| (ctrl.clone(), i));
    for (ctrl, integrator) in cases.into_iter().chain([(free, Integrator::Rk4)]) {
        let t = check_lanes_equal_scalar(model, ctrl, circle, &x0, integrator, 160);
        assert!(count(&t, ControlStatus::Saturated) > 0 && count(&t, ControlStatus::Ok) > 0);
        // The overflowing start halts at once; its lane group goes on one at a time.
        assert_eq!(t.halts.len(), 1, "{:?}", t.halts);
        assert_eq!((t.halts[0].env, t.halts[0].step), (13, 0));
        assert!(count(&t, ControlStatus::Halted) >= 160);
    }
}

#[test]
fn lane_kernel_equals_scalar_for_unbounded_unicycle_and_diffdrive() {
    let circle = Circle::new(2.0, 0.4, [0.0, 0.0], 0.0).unwrap();
    let x0 = edgy_starts(64);
    let free = Unicycle::default();
    let ctrl = FeedbackLinearization::new(free, FlSettings::default()).unwrap();
    let t = check_lanes_equal_scalar(free, ctrl, circle, &x0, Integrator::Rk4, 120);
    assert_eq!(count(&t, ControlStatus::Saturated), 0);
    // The diff-drive clips by scaling both wheels; its limit is reached in the transient.
    let dd = DiffDrive::new(0.025, 0.06, 27.0).unwrap();
    let ctrl = FeedbackLinearization::new(dd, FlSettings { lookahead: 0.2, gains: [1.5, 2.5] }).unwrap();
    for integrator in [Integrator::Rk4, Integrator::Euler] {
        let t = check_lanes_equal_scalar(dd, ctrl.clone(), circle, &x0, integrator, 150);
        assert!(count(&t, ControlStatus::Saturated) > 0 && count(&t, ControlStatus::Ok) > 0);
    }
}

#[test]
fn lane_kernel_equals_scalar_for_the_planar_enums_and_model_mismatch() {
    // The enums the bindings and scenario files use; the controller's model (and its bounds)
    // differs from the plant's, so both saturations act.
    let plant = PlanarPlant::DiffDrive(DiffDrive::new(0.03, 0.08, 35.0).unwrap());
    let model = PlanarPlant::Unicycle(
        Unicycle::new(UnicycleBounds { v_min: -0.3, v_max: 1.2, omega_max: 2.5 }).unwrap(),
    );
    let ctrl = PlanarController::feedback_linearization(model, FlSettings::default()).unwrap();
    let circle = AnyReference::Circle(Circle::new(1.5, -0.6, [0.5, 0.0], 1.0).unwrap());
    let x0 = edgy_starts(300); // more than one rayon chunk
    let settings = SimSettings { dt: 0.02, ..SimSettings::default() };
    let run = |c: PlanarController, parallel: bool| {
        let s = SimSettings { parallel, ..settings };
        let b = BatchSim::new(plant, c, circle.clone(), &x0, s).unwrap();
        (b.uses_lanes(), { b }.rollout(90, 1).unwrap())
    };
    let (lanes, tl) = run(ctrl.clone(), true);
    assert!(lanes);
    let (_, ts) = run(ctrl.clone(), false);
    assert_same_bits(&tl, &ts, "parallel vs serial");
    let one = BatchSim::new(plant, OneAtATime(ctrl.clone()), circle.clone(), &x0, settings).unwrap();
    assert_same_bits(&tl, &{ one }.rollout(90, 1).unwrap(), "lanes vs one at a time");
    assert!(count(&tl, ControlStatus::Saturated) > 0);
    // PID heading control has no lane form: the batch runs it one environment at a time.
    let pid = PlanarController::pid_heading(model, PidSettings::default()).unwrap();
    assert!(!BatchSim::new(plant, pid, circle, &x0, settings).unwrap().uses_lanes());
}

#[test]
fn lane_kernel_halts_like_the_scalar_step() {
    // The reference turns non-finite mid-run: every law fails at the same step, in lanes and
    // in the tail alike, and the halts and statuses are the scalar ones.
    let (model, ctrl, circle) = setup();
    let x0 = starts(37);
    let broken = BreaksAt(circle, 0.25 + 0.01 * 40.0);
    let t = check_lanes_equal_scalar(model, ctrl.clone(), broken, &x0, Integrator::Rk4, 60);
    assert_eq!(t.halts.len(), 37);
    assert!(t.halts.iter().all(|h| h.reason.contains("reference")));
    // Unbounded inputs and a step so large that states overflow while the law is still
    // finite: halts on a non-finite next state, headings far outside the sin/cos kernel's
    // range on the way.
    let free = Unicycle::default();
    let ctrl = FeedbackLinearization::new(free, FlSettings::default()).unwrap();
    let huge = SimSettings { dt: 1e150, ..SimSettings::default() };
    let (a, b) = (
        BatchSim::new(free, ctrl.clone(), circle, &x0, huge).unwrap().rollout(8, 1).unwrap(),
        BatchSim::new(free, OneAtATime(ctrl), circle, &x0, huge).unwrap().rollout(8, 1).unwrap(),
    );
    assert_same_bits(&a, &b, "huge dt");
    assert!(a.halts.iter().any(|h| h.reason.contains("next state")), "{:?}", a.halts);
    assert_eq!(a.halts.len(), 37);
}

#[test]
fn obstacles_take_the_scalar_step_with_the_same_dynamics() {
    use nonholo::obstacles::{Obstacle, ObstacleField, Shape};
    use std::sync::Arc;
    let (model, ctrl, circle) = setup();
    let x0 = starts(50);
    let field = ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 0.4 }, [2.0, 0.0])]).unwrap();
    let lanes = BatchSim::new(model, ctrl.clone(), circle, &x0, SimSettings::default()).unwrap();
    let checked = BatchSim::new(model, ctrl, circle, &x0, SimSettings::default())
        .unwrap()
        .with_obstacles(Arc::new(field), 0.1)
        .unwrap();
    assert!(lanes.uses_lanes() && !checked.uses_lanes());
    let (a, b) = ({ lanes }.rollout(120, 1).unwrap(), { checked }.rollout(120, 1).unwrap());
    assert!(a.contacts.is_none() && b.contacts.is_some());
    assert_same_bits(&a, &Trajectory { contacts: None, ..b }, "obstacle checks vs lanes");
}

/// A law whose mode says on which side of `x = 0` the robot was when it was evaluated, and a
/// plant domain that ends at `y = -1.5`: the recorded modes and the domain halt are checked
/// against an independent reading of the recorded states.
#[derive(Clone)]
struct SideFl {
    inner: FeedbackLinearization<f64>,
    side: u8,
}

impl Controller<f64, 3, 2> for SideFl {
    fn control(&mut self, ctx: &Context<'_, f64, 3>) -> nonholo::error::Result<Command<f64, 2>> {
        self.side = u8::from(ctx.x[0] > 0.0);
        self.inner.control(ctx)
    }

    fn mode(&self) -> u8 {
        self.side
    }
}

#[derive(Clone, Copy)]
struct Fenced(Unicycle<f64>);

impl Dynamics<f64, 3, 2> for Fenced {
    fn derivative(&self, t: f64, x: &Vector3<f64>, u: &Vector2<f64>) -> Vector3<f64> {
        self.0.derivative(t, x, u)
    }
    fn info(&self) -> nonholo::models::ModelInfo<3, 2> {
        self.0.info()
    }
    fn saturate(&self, u: &Vector2<f64>) -> (Vector2<f64>, bool) {
        self.0.saturate(u)
    }
    fn check_state(&self, x: &Vector3<f64>) -> nonholo::error::Result<()> {
        if x[1] < -1.5 {
            Err(nonholo::error::Error::Singular { what: "left the fenced domain y >= -1.5" })
        } else {
            Ok(())
        }
    }
}

#[test]
fn modes_are_recorded_and_leaving_the_domain_halts() {
    let (model, ctrl, circle) = setup();
    let x0 = starts(40);
    let law = SideFl { inner: ctrl, side: 0 };
    let s = SimSettings { parallel: false, ..SimSettings::default() };
    let tr = BatchSim::new(Fenced(model), law, circle, &x0, s).unwrap().rollout(600, 1).unwrap();
    let n = x0.len();
    let halted: Vec<usize> = tr.halts.iter().map(|h| h.env).collect();
    assert!(!halted.is_empty() && halted.len() < n, "some, not all, robots must leave the domain");
    for h in &tr.halts {
        assert!(h.reason.contains("fenced"), "{}", h.reason);
    }
    let mut ones = 0;
    for k in 0..tr.steps() {
        for i in 0..n {
            let x = tr.x[(k * n + i) * 3];
            let status = tr.status[k * n + i];
            if status == ControlStatus::Halted.code() {
                assert!(halted.contains(&i));
                continue;
            }
            assert!(tr.x[(k * n + i) * 3 + 1] >= -1.5, "a recorded state lies outside the domain");
            let want = u8::from(x > 0.0);
            assert_eq!(tr.mode[k * n + i], want, "env {i} step {k}");
            ones += usize::from(want);
        }
    }
    assert!(ones > 0, "both modes must occur");
}
