//! Batch == loop of single simulations, and parallel == serial, bit for bit.

use nonholo::obstacles::ObstacleField;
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

// ---- Through the system layer: lane kernels, FL + APF, several agents -------------------

use nonholo::control::FlApfSettings;
use nonholo::obstacles::{Obstacle, Shape};
use nonholo::potential::{Firas, Potential};
use nonholo_sim::engine::Shift;
use nonholo_sim::system::{AgentSpec, Batch, BuiltController, ControllerSpec, Planar, PlantSpec, SystemSpec};
use nonholo_sim::Trajectory;

/// Equal bit for bit (`==` on `f64` would let `0.0 == -0.0` and refuse `NaN == NaN`).
fn assert_same_bits(a: &Trajectory, b: &Trajectory, what: &str) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.t), bits(&b.t), "{what}: t");
    assert_eq!(bits(&a.x), bits(&b.x), "{what}: x");
    assert_eq!(bits(&a.u), bits(&b.u), "{what}: u");
    assert_eq!(a.status, b.status, "{what}: status");
    assert_eq!(a.mode, b.mode, "{what}: mode");
    assert_eq!(bits(&a.err), bits(&b.err), "{what}: err");
    assert_eq!(a.halts, b.halts, "{what}: halts");
    assert_eq!(a.contacts, b.contacts, "{what}: contacts");
    assert_eq!(a.robot_contacts, b.robot_contacts, "{what}: robot contacts");
}

/// Starts that exercise the kernel's edges: headings far outside (−π, π] (one beyond the
/// sin/cos kernel's range), starts far from the reference (saturating inputs), and one start
/// so far out that the law overflows.
fn edgy_starts(n: usize) -> Vec<f64> {
    let mut x0 = starts(n);
    x0[3][2] = 1e7;
    x0[5][2] = -40.0;
    x0[8] = Vector3::new(30.0, -25.0, 3.0);
    x0[13] = Vector3::new(1e308, -1e308, 0.5);
    x0.iter().flat_map(|x| x.iter().copied().collect::<Vec<_>>()).collect()
}

fn planar(plant: PlantSpec, controller: ControllerSpec, integrator: Integrator, dt: f64) -> SystemSpec {
    let reference = Circle::new(2.0, 0.4, [0.0, 0.0], 0.0).unwrap().into();
    SystemSpec { integrator, dt, ..SystemSpec::single(plant, controller, reference, vec![0.0; 3]) }
}

/// Rolls the system out over `x0` four ways — the registry's batch (lane kernel where there
/// is one) in parallel and serially, the scalar step only, and a loop of `Simulator`s with the
/// registry's controllers — and checks they agree bit for bit. Returns the trajectory.
fn check_lanes_equal_scalar(spec: &SystemSpec, x0: &[f64], steps: usize, lanes: bool) -> Trajectory {
    let par = Batch::from_starts(x0.to_vec());
    let ser = Batch { parallel: false, ..par.clone() };
    let scalar = Batch { scalar_only: true, ..ser.clone() };
    let mut sp = spec.build(&par).unwrap();
    assert_eq!(sp.uses_lanes(), lanes, "{:?}", spec.agents[0].controller.kind());
    let tl = sp.rollout(steps, 1).unwrap();
    assert_same_bits(&tl, &spec.build(&ser).unwrap().rollout(steps, 1).unwrap(), "parallel vs serial");
    let mut one = spec.build(&scalar).unwrap();
    assert!(!one.uses_lanes());
    assert_same_bits(&tl, &one.rollout(steps, 1).unwrap(), "lanes vs one at a time");
    // Thinned recording runs the kernel over blocks of several steps.
    let thin = spec.build(&par).unwrap().rollout(steps, 7).unwrap();
    let n = x0.len() / 3;
    for row in 0..steps / 7 {
        let (k, k_thin) = ((row + 1) * 7, row + 1);
        assert_eq!(thin.x[k_thin * n * 3..(k_thin + 1) * n * 3], tl.x[k * n * 3..(k + 1) * n * 3]);
        assert_eq!(thin.status[row * n..(row + 1) * n], tl.status[(k - 1) * n..k * n]);
    }
    // And a loop of single simulations (the definition of a step).
    let nonholo_sim::system::BuiltPlant::Planar(plant) = spec.plant.build().unwrap() else { panic!() };
    let field = std::sync::Arc::new(ObstacleField::new(spec.obstacles.clone()).unwrap());
    for i in (0..n).step_by(3) {
        let BuiltController::Planar(ctrl) = spec.build_controller(0).unwrap() else { panic!() };
        let x = Vector3::new(x0[3 * i], x0[3 * i + 1], x0[3 * i + 2]);
        let mut sim = Simulator::new(plant, ctrl, spec.reference.clone(), x, spec.sim_settings(false))
            .unwrap()
            .with_obstacles(field.clone());
        for k in 0..steps {
            let out = sim.step();
            for j in 0..2 {
                assert_eq!(out.u[j].to_bits(), tl.u[(k * n + i) * 2 + j].to_bits(), "env {i} step {k}");
            }
            assert_eq!(out.status.code(), tl.status[k * n + i], "env {i} step {k}");
            assert_eq!(out.mode, tl.mode[k * n + i], "env {i} step {k}");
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

fn fl(lookahead: f64, gains: [f64; 2]) -> ControllerSpec {
    ControllerSpec::FeedbackLinearization(Planar { settings: FlSettings { lookahead, gains }, model: None })
}

#[test]
fn lane_kernel_equals_scalar_for_unicycle_rk4_euler_and_exact() {
    let bounded = PlantSpec::Unicycle(UnicycleBounds { v_min: -1.0, v_max: 1.0, omega_max: 3.0 });
    let x0 = edgy_starts(203); // not a multiple of any lane width: tail environments
    for integrator in [Integrator::Rk4, Integrator::Euler, Integrator::Exact] {
        let spec = planar(bounded, fl(0.1, [2.0, 2.0]), integrator, 0.01);
        let t = check_lanes_equal_scalar(&spec, &x0, 160, integrator != Integrator::Exact);
        assert!(count(&t, ControlStatus::Saturated) > 0 && count(&t, ControlStatus::Ok) > 0);
        // The overflowing start halts at once; its lane group goes on one at a time.
        assert_eq!(t.halts.len(), 1, "{:?}", t.halts);
        assert_eq!((t.halts[0].env, t.halts[0].step), (13, 0));
        assert!(count(&t, ControlStatus::Halted) >= 160);
    }
}

#[test]
fn lane_kernel_equals_scalar_for_unbounded_unicycle_diffdrive_and_model_mismatch() {
    let x0 = edgy_starts(300); // more than one rayon chunk
    let free =
        planar(PlantSpec::Unicycle(UnicycleBounds::default()), fl(0.1, [2.0, 2.0]), Integrator::Rk4, 0.01);
    let t = check_lanes_equal_scalar(&free, &x0, 120, true);
    assert_eq!(count(&t, ControlStatus::Saturated), 0);
    // The diff-drive clips by scaling both wheels; its limit is reached in the transient.
    let dd = PlantSpec::DiffDrive(DiffDrive::new(0.025, 0.06, 27.0).unwrap());
    for integrator in [Integrator::Rk4, Integrator::Euler] {
        let t = check_lanes_equal_scalar(&planar(dd, fl(0.2, [1.5, 2.5]), integrator, 0.01), &x0, 150, true);
        assert!(count(&t, ControlStatus::Saturated) > 0 && count(&t, ControlStatus::Ok) > 0);
    }
    // The controller's model (and its bounds) differs from the plant's: both saturations act.
    let model = PlantSpec::Unicycle(UnicycleBounds { v_min: -0.3, v_max: 1.2, omega_max: 2.5 });
    let mismatch =
        ControllerSpec::FeedbackLinearization(Planar { settings: FlSettings::default(), model: Some(model) });
    let plant = PlantSpec::DiffDrive(DiffDrive::new(0.03, 0.08, 35.0).unwrap());
    let t = check_lanes_equal_scalar(&planar(plant, mismatch, Integrator::Rk4, 0.02), &x0, 90, true);
    assert!(count(&t, ControlStatus::Saturated) > 0);
    // PID heading control has no lane form: the registry runs it one environment at a time.
    let pid = ControllerSpec::default_of("pid_heading").unwrap();
    check_lanes_equal_scalar(&planar(plant, pid, Integrator::Rk4, 0.02), &x0, 30, false);
}

#[test]
fn lane_kernel_halts_like_the_scalar_step() {
    // Unbounded inputs and a step so large (60 steps of 1.6e7 s, inside the world bound of
    // 1e9 s) that the error grows ~1e7-fold a step and the states overflow while the law is
    // still finite: halts on a non-finite next state, headings far outside the sin/cos
    // kernel's range on the way.
    let free =
        planar(PlantSpec::Unicycle(UnicycleBounds::default()), fl(0.1, [2.0, 2.0]), Integrator::Rk4, 1.6e7);
    let x0 = edgy_starts(37);
    let t = check_lanes_equal_scalar(&free, &x0, 60, true);
    assert!(t.halts.iter().any(|h| h.reason.contains("next state")), "{:?}", t.halts);
    assert_eq!(t.halts.len(), 37);
}

/// Six circles around the circle reference, as in the FL + APF benchmark.
fn six_circles() -> Vec<Obstacle> {
    (0..6)
        .map(|i| {
            let a = i as f64 * std::f64::consts::PI / 3.0 + 0.2;
            let r = 2.0 + if i % 2 == 0 { 0.45 } else { -0.45 };
            Obstacle::fixed(Shape::Circle { radius: 0.2 + 0.05 * i as f64 }, [r * a.cos(), r * a.sin()])
        })
        .collect()
}

#[test]
fn fl_apf_kernel_equals_scalar_and_plain_fl_equals_fl_apf_without_obstacles() {
    let plant = PlantSpec::Unicycle(UnicycleBounds { v_min: -1.5, v_max: 1.5, omega_max: 4.0 });
    let x0 = edgy_starts(150);
    for potential in [Potential::default(), Potential::Firas(Firas::default())] {
        let law = ControllerSpec::FlApf(Planar {
            settings: FlApfSettings { potential, ..Default::default() },
            model: None,
        });
        let mut spec = planar(plant, law.clone(), Integrator::Rk4, 0.01);
        spec.obstacles = six_circles();
        spec.robot_radius = 0.15;
        let t = check_lanes_equal_scalar(&spec, &x0, 200, true);
        assert!(t.mode.contains(&1), "the field must act");
        let c = t.contacts.as_ref().unwrap();
        assert!(c.min_clearance.iter().any(|&m| m < 0.5));
        // Without obstacles FL + APF is feedback linearisation, bit for bit.
        let bare = planar(plant, law, Integrator::Rk4, 0.01)
            .build(&Batch::from_starts(x0.clone()))
            .unwrap()
            .rollout(50, 1);
        let fl = planar(plant, fl(0.1, [2.0, 2.0]), Integrator::Rk4, 0.01)
            .build(&Batch::from_starts(x0.clone()))
            .unwrap()
            .rollout(50, 1);
        assert_same_bits(&bare.unwrap(), &fl.unwrap(), "FL + APF without obstacles vs FL");
    }
    // A box among the circles: no kernel, the same answers on the scalar step.
    let law = ControllerSpec::default_of("fl_apf").unwrap();
    let mut spec = planar(plant, law, Integrator::Rk4, 0.01);
    spec.obstacles = six_circles();
    spec.obstacles.push(Obstacle::fixed(Shape::Box { half_extents: [0.2, 0.1] }, [0.0, 2.0]));
    check_lanes_equal_scalar(&spec, &x0, 100, false);
}

/// Five unicycles on one circle at phase offsets, among obstacles, sensing each other: a batch
/// equals a loop of single-environment runs and parallel equals serial, bit for bit.
#[test]
fn several_agents_batch_equals_single_runs_and_parallel_equals_serial() {
    let plant = PlantSpec::Unicycle(UnicycleBounds { v_min: -1.0, v_max: 1.0, omega_max: 3.0 });
    let mut spec = planar(plant, ControllerSpec::default_of("fl_apf").unwrap(), Integrator::Rk4, 0.01);
    let k = 5;
    spec.agents = (0..k)
        .map(|a| AgentSpec {
            name: Some(format!("r{a}")),
            controller: ControllerSpec::default_of("fl_apf").unwrap(),
            x0: Vec::new(),
            reference: None,
            shift: Shift {
                time_offset: a as f64 * 2.0 * std::f64::consts::PI / (k as f64 * 0.4),
                offset: [0.0, 0.0],
            },
        })
        .collect();
    spec.obstacles = six_circles();
    spec.robot_radius = 0.15;
    let n = 7;
    let x0: Vec<f64> = (0..n * k)
        .flat_map(|i| {
            let a = i as f64 * 1.3;
            [2.5 * a.cos(), 2.5 * a.sin(), a]
        })
        .collect();
    let shifts: Vec<Shift> =
        (0..n).map(|e| Shift { time_offset: 0.1 * e as f64, offset: [0.05 * e as f64, 0.0] }).collect();
    let batch = Batch { shifts: Some(shifts.clone()), ..Batch::from_starts(x0.clone()) };
    let mut par = spec.build(&batch).unwrap();
    assert!(!par.uses_lanes() && par.n_agents() == k && par.n_envs() == n);
    let tp = par.rollout(300, 1).unwrap();
    let ts = spec.build(&Batch { parallel: false, ..batch.clone() }).unwrap().rollout(300, 1).unwrap();
    assert_same_bits(&tp, &ts, "parallel vs serial, K = 5");
    let rc = tp.robot_contacts.as_ref().unwrap();
    assert_eq!(rc.min_clearance.len(), n * k);
    assert!(rc.min_clearance.iter().all(|c| c.is_finite()));
    assert_eq!(tp.reference.len(), tp.t.len() * n * k * 2, "one reference per robot");
    // Environment by environment.
    for e in 0..n {
        let one = Batch {
            starts: Some(x0[e * k * 3..(e + 1) * k * 3].to_vec()),
            shifts: Some(vec![shifts[e]]),
            parallel: false,
            scalar_only: false,
        };
        let t1 = spec.build(&one).unwrap().rollout(300, 1).unwrap();
        for step in 0..=300 {
            for a in 0..k {
                let (r1, rb) = (a, e * k + a);
                for j in 0..3 {
                    assert_eq!(
                        t1.x[(step * k + r1) * 3 + j].to_bits(),
                        tp.x[(step * n * k + rb) * 3 + j].to_bits(),
                        "env {e} agent {a} step {step}"
                    );
                }
            }
        }
        let one_rc = t1.robot_contacts.as_ref().unwrap();
        assert_eq!(one_rc.min_clearance[..], rc.min_clearance[e * k..(e + 1) * k]);
    }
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
