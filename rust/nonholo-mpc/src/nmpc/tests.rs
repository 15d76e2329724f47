use super::course::{self, benchmark_course as diamond_course};
use super::riccati::RiccatiIpm;
use super::*;
use nonholo::models::{DiffDrive, Dynamics, Unicycle};
use nonholo::obstacles::{Motion, Obstacle, Shape};
use nonholo::reference::Circle;

type Nmpc3 = Nmpc<Unicycle<f64>, 3, 2>;

fn unicycle() -> Unicycle<f64> {
    Unicycle::default()
}

/// A closed loop of `steps` NMPC steps on the RK4 unicycle plant; returns the poses, the
/// smallest clearance of the robot disc, the position RMS and the statuses.
fn closed_loop(
    mpc: &mut Nmpc3,
    reference: &dyn Reference<f64>,
    field: Option<&ObstacleField>,
    x0: SVector<f64, 3>,
    steps: usize,
) -> (Vec<SVector<f64, 3>>, f64, f64, Vec<NmpcStatus>) {
    let dt = mpc.settings().dt;
    let radius = mpc.settings().robot_radius;
    let plant = unicycle();
    let mut x = x0;
    let (mut poses, mut statuses) = (vec![x], Vec::new());
    let (mut clearance, mut sq) = (f64::INFINITY, 0.0);
    for k in 0..steps {
        let t = k as f64 * dt;
        let u = mpc.step(t, &x, reference, field);
        assert!(all_finite(&u), "step {k}: {u:?}");
        for i in 0..2 {
            assert!(u[i] >= mpc.settings().u_min[i] - 1e-12 && u[i] <= mpc.settings().u_max[i] + 1e-12);
        }
        statuses.push(mpc.info().status);
        x = plant.rk4_step(t, &x, &u, dt);
        x[2] = wrap_angle(x[2]);
        let tn = t + dt;
        let r = reference.sample(tn);
        sq += (x[0] - r.pos[0]).powi(2) + (x[1] - r.pos[1]).powi(2);
        if let Some(f) = field {
            clearance = clearance.min(f.signed_distance(&Vector2::new(x[0], x[1]), radius, tn));
        }
        poses.push(x);
    }
    (poses, clearance, (sq / steps as f64).sqrt(), statuses)
}

#[test]
fn the_rk4_sensitivities_are_the_finite_differences_of_the_step() {
    fn check<M: Linearize3>(m: &M) {
        let mut g = nonholo::math::SplitMix64::new(3);
        for _ in 0..50 {
            let x = SVector::<f64, 3>::new(g.range(-2.0, 2.0), g.range(-2.0, 2.0), g.range(-3.0, 3.0));
            let u = SVector::<f64, 2>::new(g.range(-1.0, 1.0), g.range(-2.0, 2.0));
            let dt = 0.05;
            let (xn, a, b) = rk4_linearized(m, 0.3, &x, &u, dt);
            assert_eq!(xn, m.rk4_step(0.3, &x, &u, dt));
            let h = 1e-6;
            for j in 0..3 {
                let mut e = SVector::<f64, 3>::zeros();
                e[j] = h;
                let fd = (m.rk4_step(0.3, &(x + e), &u, dt) - m.rk4_step(0.3, &(x - e), &u, dt)) / (2.0 * h);
                for i in 0..3 {
                    assert!((fd[i] - a[(i, j)]).abs() < 1e-8, "A[{i},{j}] {} vs {}", a[(i, j)], fd[i]);
                }
            }
            for j in 0..2 {
                let mut e = SVector::<f64, 2>::zeros();
                e[j] = h;
                let fd = (m.rk4_step(0.3, &x, &(u + e), dt) - m.rk4_step(0.3, &x, &(u - e), dt)) / (2.0 * h);
                for i in 0..3 {
                    assert!((fd[i] - b[(i, j)]).abs() < 1e-8, "B[{i},{j}] {} vs {}", b[(i, j)], fd[i]);
                }
            }
        }
    }
    trait Linearize3: NmpcModel<3, 2> {}
    impl Linearize3 for Unicycle<f64> {}
    impl Linearize3 for DiffDrive<f64> {}
    check(&unicycle());
    check(&DiffDrive::default());
}

#[test]
fn without_obstacles_it_converges_onto_a_circle_within_the_box() {
    let circle = Circle::new(1.5, 0.4, [0.0, 0.0], 0.0).unwrap();
    let mut mpc = Nmpc3::new(unicycle(), NmpcSettings::default()).unwrap();
    let (poses, _, _, statuses) =
        closed_loop(&mut mpc, &circle, None, SVector::<f64, 3>::new(1.0, -0.5, 0.5), 300);
    let end = poses.last().unwrap();
    let r = circle.sample(300.0 * 0.05);
    let err = ((end[0] - r.pos[0]).powi(2) + (end[1] - r.pos[1]).powi(2)).sqrt();
    assert!(err < 0.02, "final position error {err}");
    assert!(wrap_angle(end[2] - r.heading()).abs() < 0.05);
    assert!(statuses.iter().all(|s| matches!(s, NmpcStatus::Solved | NmpcStatus::Budget)), "{statuses:?}");
    // On the settled circle the SQP converges.
    assert!(statuses[250..].iter().all(|&s| s == NmpcStatus::Solved));
}

#[test]
fn on_the_benchmark_course_it_never_collides_and_keeps_the_margin() {
    let (diamond, field) = diamond_course();
    let mut runs = Vec::new();
    for qp_solver in [QpSolver::Riccati, QpSolver::Clarabel] {
        let mut mpc = Nmpc3::new(unicycle(), NmpcSettings { qp_solver, ..NmpcSettings::default() }).unwrap();
        let x0 = SVector::<f64, 3>::from(course::START);
        let (poses, clearance, rms, statuses) = closed_loop(&mut mpc, &diamond, Some(&field), x0, 800);
        let margin = mpc.settings().margin;
        assert!(clearance >= margin - 1e-3, "{qp_solver:?}: min clearance {clearance} (margin {margin})");
        assert!(rms < 0.25, "{qp_solver:?}: position RMS {rms}");
        let fallbacks =
            statuses.iter().filter(|s| matches!(s, NmpcStatus::FallbackPlan | NmpcStatus::Braking));
        assert_eq!(fallbacks.count(), 0, "{qp_solver:?}: {statuses:?}");
        runs.push(poses);
    }
    // Two independent QP solvers drive the same closed loop (to their tolerances).
    let gap = runs[0].iter().zip(&runs[1]).map(|(a, b)| (a - b).amax()).fold(0.0, f64::max);
    assert!(gap < 1e-3, "the closed loops differ by {gap} m");
}

#[test]
fn a_known_crossing_obstacle_is_avoided() {
    // Straight line along x at 0.4 m/s; a disc crosses it at 0.3 m/s from below.
    let line = nonholo::reference::Waypoints::new(&[[0.0, 0.0], [8.0, 0.0]], &[0.0, 20.0], false).unwrap();
    let crossing = Obstacle {
        shape: Shape::Circle { radius: 0.3 },
        motion: Motion::ConstantVelocity { origin: [2.0, -1.5], velocity: [0.0, 0.3], t0: 0.0, angle: 0.0 },
    };
    let field = ObstacleField::new(vec![crossing]).unwrap();
    let mut mpc = Nmpc3::new(unicycle(), NmpcSettings::default()).unwrap();
    let (poses, clearance, _, _) =
        closed_loop(&mut mpc, &line, Some(&field), SVector::<f64, 3>::zeros(), 300);
    assert!(clearance >= mpc.settings().margin - 1e-3, "min clearance {clearance}");
    assert!(poses.last().unwrap()[0] > 5.0, "the robot got past: {:?}", poses.last());
}

#[test]
fn an_obstacle_of_unknown_motion_is_estimated_and_avoided() {
    // The crossing disc of the known-motion test, but the controller only sees where it is.
    let line = nonholo::reference::Waypoints::new(&[[0.0, 0.0], [8.0, 0.0]], &[0.0, 20.0], false).unwrap();
    let crossing = Obstacle {
        shape: Shape::Circle { radius: 0.3 },
        motion: Motion::ConstantVelocity { origin: [2.0, -1.5], velocity: [0.0, 0.3], t0: 0.0, angle: 0.0 },
    };
    let field = ObstacleField::new(vec![crossing]).unwrap();
    let prediction = ObstaclePrediction::ConstantVelocity { window: 0.5, growth: 0.1 };
    let mut mpc = Nmpc3::new(unicycle(), NmpcSettings { prediction, ..NmpcSettings::default() }).unwrap();
    let (poses, clearance, _, _) =
        closed_loop(&mut mpc, &line, Some(&field), SVector::<f64, 3>::zeros(), 300);
    assert!(clearance >= mpc.settings().margin - 1e-3, "min clearance {clearance}");
    assert!(poses.last().unwrap()[0] > 5.0, "the robot got past: {:?}", poses.last());
    // The fit recovers the true velocity.
    let v = mpc.estimator.velocity_of(0);
    assert!((v[0] - 0.0).abs() < 1e-9 && (v[1] - 0.3).abs() < 1e-9, "{v:?}");
    // Predicting it at rest instead (no estimate: a window shorter than one step) cuts closer.
    let at_rest = ObstaclePrediction::ConstantVelocity { window: 1e-6, growth: 0.0 };
    let mut blind =
        Nmpc3::new(unicycle(), NmpcSettings { prediction: at_rest, ..NmpcSettings::default() }).unwrap();
    let (_, blind_clearance, _, _) =
        closed_loop(&mut blind, &line, Some(&field), SVector::<f64, 3>::zeros(), 300);
    assert!(blind_clearance < clearance, "{blind_clearance} vs {clearance}");
}

#[test]
fn the_velocity_fit_is_exact_on_constant_velocity_and_restarts_on_a_time_jump() {
    let moving = Obstacle {
        shape: Shape::Circle { radius: 0.3 },
        motion: Motion::ConstantVelocity { origin: [1.0, 2.0], velocity: [-0.4, 0.25], t0: 0.0, angle: 0.0 },
    };
    let field =
        ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 0.2 }, [0.0, 0.0]), moving]).unwrap();
    let mut e = estimate::Estimator::default();
    e.observe(&field, 0.0, 1.0);
    assert_eq!(e.velocity_of(1), [0.0; 2], "one observation: at rest");
    for k in 1..40 {
        e.observe(&field, 0.05 * k as f64, 1.0);
    }
    let v = e.velocity_of(1);
    assert!((v[0] + 0.4).abs() < 1e-12 && (v[1] - 0.25).abs() < 1e-12, "{v:?}");
    assert_eq!(e.velocity_of(0), [0.0; 2], "the static obstacle is not tracked");
    e.observe(&field, 0.5, 1.0);
    assert_eq!(e.velocity_of(1), [0.0; 2], "time went back: the estimates restart");
}

#[test]
fn one_clarabel_iteration_gives_the_fallback_and_its_status() {
    let circle = Circle::new(1.5, 0.4, [0.0, 0.0], 0.0).unwrap();
    let x0 = SVector::<f64, 3>::new(1.4, 0.1, 1.6);
    // Cold: no plan, so braking (the zero input, inside the box), with either QP solver.
    for qp_solver in [QpSolver::Riccati, QpSolver::Clarabel] {
        let s = NmpcSettings { qp_max_iter: 1, qp_solver, ..NmpcSettings::default() };
        let mut mpc = Nmpc3::new(unicycle(), s).unwrap();
        let u = mpc.control(&Context::new(0.0, &x0, &circle).with_dt(0.05)).unwrap();
        assert_eq!(mpc.info().status, NmpcStatus::Braking, "{qp_solver:?}");
        assert_eq!(u.status, ControlStatus::SolverMaxIter);
        assert_eq!(u.u, SVector::<f64, 2>::zeros());
        assert_eq!(mpc.mode(), MODE_FALLBACK);
    }
    // With a plan from a good step, a failing step shifts the plan.
    let mut mpc = Nmpc3::new(unicycle(), NmpcSettings::default()).unwrap();
    let first = mpc.step(0.0, &x0, &circle, None);
    let (_, plan) = mpc.plan();
    let second_input = plan[1];
    // The structured solver reads its limit every step.
    mpc.settings.qp_max_iter = 1;
    let x1 = unicycle().rk4_step(0.0, &x0, &first, 0.05);
    let u = mpc.step(0.05, &x1, &circle, None);
    assert_eq!(mpc.info().status, NmpcStatus::FallbackPlan);
    assert_eq!(u, second_input);
}

#[test]
fn starting_inside_the_margin_softens_the_plan_and_backs_out() {
    let line = nonholo::reference::Waypoints::new(&[[0.0, 0.0], [8.0, 0.0]], &[0.0, 20.0], false).unwrap();
    // A disc whose boundary is 0.05 m from the robot's centre: inside the robot's disc.
    let field =
        ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 0.3 }, [0.0, 0.35])]).unwrap();
    let mut mpc = Nmpc3::new(unicycle(), NmpcSettings::default()).unwrap();
    let x0 = SVector::<f64, 3>::zeros();
    let cmd = mpc.control(&Context::new(0.0, &x0, &line).with_dt(0.05).with_obstacles(Some(&field))).unwrap();
    assert_eq!(mpc.info().status, NmpcStatus::Softened);
    assert_eq!(cmd.status, ControlStatus::Infeasible);
    assert!(mpc.info().max_slack > SLACK_TOL);
    let clearance_start = field.signed_distance(&Vector2::new(0.0, 0.0), 0.2, 0.0);
    let (poses, _, _, _) = closed_loop(&mut mpc, &line, Some(&field), x0, 60);
    let end = poses.last().unwrap();
    let clearance_end = field.signed_distance(&Vector2::new(end[0], end[1]), 0.2, 3.0);
    assert!(
        clearance_end > clearance_start && clearance_end >= 0.1 - 1e-3,
        "{clearance_start} -> {clearance_end}"
    );
}

#[test]
fn a_non_finite_state_brakes_without_nan() {
    let circle = Circle::new(1.5, 0.4, [0.0, 0.0], 0.0).unwrap();
    let mut mpc = Nmpc3::new(unicycle(), NmpcSettings::default()).unwrap();
    let x = SVector::<f64, 3>::new(f64::NAN, 0.0, 0.0);
    let cmd = mpc.control(&Context::new(0.0, &x, &circle)).unwrap();
    assert_eq!(cmd.status, ControlStatus::Fallback);
    assert_eq!(cmd.u, SVector::<f64, 2>::zeros());
}

#[test]
fn bad_settings_are_typed_errors_before_anything_is_allocated() {
    use nonholo::error::Error;
    let bad = |s: NmpcSettings| Nmpc3::new(unicycle(), s).err().unwrap();
    let d = NmpcSettings::default;
    assert!(matches!(
        bad(NmpcSettings { horizon: 0, ..d() }),
        Error::InvalidParameter { field: "horizon", .. }
    ));
    assert!(matches!(
        bad(NmpcSettings { horizon: usize::MAX, ..d() }),
        Error::InvalidParameter { field: "horizon", .. }
    ));
    assert!(matches!(
        bad(NmpcSettings { q: vec![1.0; 2], ..d() }),
        Error::InvalidParameter { field: "q", .. }
    ));
    assert!(matches!(
        bad(NmpcSettings { r: vec![0.0, 1.0], ..d() }),
        Error::InvalidParameter { field: "r", .. }
    ));
    assert!(matches!(
        bad(NmpcSettings { u_min: vec![2.0, -1.0], ..d() }),
        Error::InvalidParameter { field: "u_min", .. }
    ));
    assert!(matches!(
        bad(NmpcSettings { u_max: vec![f64::INFINITY, 1.0], ..d() }),
        Error::NonFinite { field: "u_max" }
    ));
    assert!(matches!(bad(NmpcSettings { dt: f64::NAN, ..d() }), Error::NonFinite { field: "dt" }));
    assert!(matches!(
        bad(NmpcSettings { max_obstacles: 100, ..d() }),
        Error::InvalidParameter { field: "max_obstacles", .. }
    ));
    assert!(matches!(
        bad(NmpcSettings { du_max: Some(vec![1.0]), ..d() }),
        Error::InvalidParameter { field: "du_max", .. }
    ));
}

#[test]
fn rate_bounds_hold_in_closed_loop() {
    let circle = Circle::new(1.5, 0.4, [0.0, 0.0], 0.0).unwrap();
    let du = [0.05, 0.1];
    let mut mpc =
        Nmpc3::new(unicycle(), NmpcSettings { du_max: Some(du.to_vec()), ..NmpcSettings::default() })
            .unwrap();
    let plant = unicycle();
    let mut x = SVector::<f64, 3>::new(1.0, -0.5, 0.5);
    let mut prev: Option<SVector<f64, 2>> = None;
    for k in 0..200 {
        let t = k as f64 * 0.05;
        let u = mpc.step(t, &x, &circle, None);
        if let Some(p) = prev {
            for i in 0..2 {
                assert!((u[i] - p[i]).abs() <= du[i] + 1e-6, "step {k}: {u:?} after {p:?}");
            }
        }
        prev = Some(u);
        x = plant.rk4_step(t, &x, &u, 0.05);
    }
}

/// A QP of the benchmark course at step `k` of a clarabel closed loop (one SQP linearisation
/// after the warm start), with clarabel's answer solved.
fn course_qp(steps: usize) -> Vec<(Nmpc3, SVector<f64, 3>)> {
    let (diamond, field) = diamond_course();
    let clarabel = || NmpcSettings {
        qp_solver: QpSolver::Clarabel,
        max_sqp_iter: 1,
        qp_tol: 1e-11,
        ..NmpcSettings::default()
    };
    let mut mpc = Nmpc3::new(unicycle(), clarabel()).unwrap();
    let plant = unicycle();
    let mut x = SVector::<f64, 3>::from(course::START);
    let mut out = Vec::new();
    for k in 0..steps {
        let t = k as f64 * 0.05;
        if k % 20 == 0 {
            let mut twin = Nmpc3::new(unicycle(), clarabel()).unwrap();
            // The twin inherits the plan, so its warm start is the loop's.
            twin.us.copy_from_slice(&mpc.us);
            twin.has_plan = mpc.has_plan;
            twin.plan_time = mpc.plan_time;
            assert!(twin.references(t, &diamond));
            twin.warm_start(t, &x);
            twin.linearize(t, Some(&field));
            let (status, _) = twin.solve_qp(&x);
            assert_eq!(status, QpStatus::Solved, "step {k}");
            out.push((twin, x));
        }
        let u = mpc.step(t, &x, &diamond, Some(&field));
        x = plant.rk4_step(t, &x, &u, 0.05);
    }
    out
}

/// The objective of a QP answer given stage by stage, and its largest constraint violation.
fn objective(
    twin: &Nmpc3,
    x0: &SVector<f64, 3>,
    stage: &dyn Fn(usize) -> (SVector<f64, 2>, SVector<f64, 3>, Vec<f64>),
) -> (f64, f64) {
    let (f, n) = (&twin.fixed, twin.settings.horizon);
    let (mut cost, mut violation, mut prev) = (0.0, 0.0f64, *x0);
    for k in 0..n {
        let (st, (u, x, s)) = (&twin.stages[k], stage(k));
        let q = if k + 1 == n { f.px } else { f.qx };
        cost += 0.5 * u.dot(&f.ru.component_mul(&u)) + st.gu.dot(&u);
        cost += 0.5 * x.dot(&q.component_mul(&x)) + st.gx.dot(&x);
        violation = violation.max((x - st.a * prev - st.b * u - st.c).amax());
        violation = violation.max((f.lb - u).max()).max((u - f.ub).max());
        for (j, row) in st.rows[..st.count].iter().enumerate() {
            cost += f.rho * s[j];
            violation = violation.max(row.h - row.n[0] * x[0] - row.n[1] * x[1] - s[j]).max(-s[j]);
        }
        prev = x;
    }
    (cost, violation)
}

#[test]
fn the_structured_solver_agrees_with_clarabel_on_the_course_qps() {
    // clarabel and the Riccati interior point on the same QPs (one per second of a run, with
    // obstacle rows): the same optimal value, both feasible, the same plan to within what the
    // optimal value's tolerance allows (R = 0.1 leaves the last inputs weakly determined).
    let (mut worst_cost, mut worst_plan, mut rows) = (0.0f64, 0.0f64, 0);
    for (twin, x) in course_qp(800) {
        let mut ipm = RiccatiIpm::<3, 2>::new(twin.settings.horizon);
        let r = ipm.solve(&twin.fixed, &twin.stages, &x, (&twin.us, &twin.xs), 100, 1e-11);
        assert!(matches!(r.status, QpStatus::Solved | QpStatus::AlmostSolved), "{r:?}");
        let c = objective(&twin, &x, &|k| {
            let (u, xk, s) = twin.qp_stage(k);
            (u, xk, s.to_vec())
        });
        let m = objective(&twin, &x, &|k| {
            let (u, xk, s) = ipm.stage(k);
            (*u, *xk, s.to_vec())
        });
        assert!(c.1 < 1e-9 && m.1 < 1e-9, "violations {} {}", c.1, m.1);
        worst_cost = worst_cost.max((c.0 - m.0).abs() / c.0.abs().max(1.0));
        for j in 0..twin.settings.horizon {
            let ((uc, xc, _), (ur, xr, _)) = (twin.qp_stage(j), ipm.stage(j));
            worst_plan = worst_plan.max((uc - ur).amax()).max((xc - xr).amax());
        }
        rows += twin.stages.iter().map(|s| s.count).sum::<usize>();
    }
    assert!(rows > 0, "no QP had an obstacle row");
    assert!(worst_cost < 1e-10, "optimal values differ by {worst_cost:e} (relative)");
    assert!(worst_plan < 1e-4, "plans differ by {worst_plan:e}");
}

#[test]
fn an_obstacle_centred_on_the_path_is_passed_and_the_path_rejoined() {
    // Without the escape the robot stops in front of the disc (x = 2 − 0.4 − 0.2 − 0.1): the
    // stationary point of a 1 s position-tracking horizon. With it, it passes on the left.
    let line = nonholo::reference::Waypoints::new(&[[0.0, 0.0], [8.0, 0.0]], &[0.0, 20.0], false).unwrap();
    let field = ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 0.4 }, [2.0, 0.0])]).unwrap();
    let stuck = NmpcSettings { escape: false, ..NmpcSettings::default() };
    let mut mpc = Nmpc3::new(unicycle(), stuck).unwrap();
    let (poses, _, _, _) = closed_loop(&mut mpc, &line, Some(&field), SVector::<f64, 3>::zeros(), 400);
    let end = poses.last().unwrap();
    assert!((end[0] - 1.3).abs() < 1e-3 && end[1].abs() < 1e-6, "the deadlock: {end:?}");
    for max_sqp_iter in [5, 1] {
        let mut mpc =
            Nmpc3::new(unicycle(), NmpcSettings { max_sqp_iter, ..NmpcSettings::default() }).unwrap();
        let (poses, clearance, _, _) =
            closed_loop(&mut mpc, &line, Some(&field), SVector::<f64, 3>::zeros(), 400);
        let end = poses.last().unwrap();
        assert!(clearance >= mpc.settings().margin - 1e-3, "min clearance {clearance}");
        assert!(end[0] > 7.9 && end[1].abs() < 0.01, "passed and back on the path: {end:?}");
        let widest = poses.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
        assert!(widest > 0.6, "passed on the left: {widest}");
    }
}

#[test]
fn a_differential_drive_converges_onto_a_circle_too() {
    let circle = Circle::new(1.5, 0.4, [0.0, 0.0], 0.0).unwrap();
    let model = DiffDrive::new(0.025, 0.06, 40.0).unwrap();
    let mut mpc = Nmpc::new(model, NmpcSettings::default()).unwrap();
    let mut x = SVector::<f64, 3>::new(1.0, -0.5, 0.5);
    for k in 0..300 {
        let t = k as f64 * 0.05;
        let u = mpc.step(t, &x, &circle, None);
        x = model.rk4_step(t, &x, &model.saturate(&u).0, 0.05);
    }
    let r = circle.sample(15.0);
    let err = ((x[0] - r.pos[0]).powi(2) + (x[1] - r.pos[1]).powi(2)).sqrt();
    assert!(err < 0.02, "final position error {err}");
}
