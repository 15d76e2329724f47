//! Integrator orders and the exact unicycle arcs.

use nonholo::integrate::Integrator;
use nonholo::math::wrap_angle;
use nonholo::models::Dynamics;
use nonholo::prelude::*;

/// Integrates the unicycle over [0, T] with `n` steps under a constant input.
fn integrate(method: Integrator, x0: Vector3<f64>, u: Vector2<f64>, t_end: f64, n: usize) -> Vector3<f64> {
    let m = Unicycle::default();
    let dt = t_end / n as f64;
    (0..n).fold(x0, |x, k| method.step(&m, k as f64 * dt, &x, &u, dt).unwrap())
}

/// A time-varying input makes the exact-arc step inexact, so RK4's order shows against a fine
/// reference solution.
struct Forced;
impl Dynamics<f64, 3, 2> for Forced {
    fn derivative(&self, t: f64, x: &Vector3<f64>, u: &Vector2<f64>) -> Vector3<f64> {
        let v = u[0] * (1.0 + 0.5 * t.sin());
        Vector3::new(v * x[2].cos(), v * x[2].sin(), u[1] * (2.0 * t).cos() - 0.3 * x[0])
    }
    fn info(&self) -> nonholo::models::ModelInfo<3, 2> {
        Unicycle::<f64>::default().info()
    }
    fn saturate(&self, u: &Vector2<f64>) -> (Vector2<f64>, bool) {
        (*u, false)
    }
}

fn integrate_forced(method: Integrator, n: usize) -> Vector3<f64> {
    let (t_end, u, mut x) = (2.0, Vector2::new(1.0, 1.5), Vector3::new(0.1, -0.2, 0.3));
    let dt = t_end / n as f64;
    for k in 0..n {
        x = method.step(&Forced, k as f64 * dt, &x, &u, dt).unwrap();
    }
    x
}

#[test]
fn rk4_converges_at_fourth_order_and_euler_at_first() {
    let reference = integrate_forced(Integrator::Rk4, 20_000);
    for (method, order) in [(Integrator::Rk4, 4.0), (Integrator::Euler, 1.0)] {
        let errs: Vec<f64> =
            [25, 50, 100, 200].iter().map(|&n| (integrate_forced(method, n) - reference).norm()).collect();
        for w in errs.windows(2) {
            let observed = (w[0] / w[1]).log2();
            assert!((observed - order).abs() < 0.25, "{method:?}: observed order {observed}, errs {errs:?}");
        }
    }
}

#[test]
fn exact_arcs_match_fine_rk4_and_are_step_size_independent() {
    let x0 = Vector3::new(0.3, -1.0, 2.9);
    for u in
        [Vector2::new(0.8, 1.3), Vector2::new(-0.5, -0.7), Vector2::new(1.0, 1e-12), Vector2::new(1.0, 0.0)]
    {
        let exact_one = integrate(Integrator::Exact, x0, u, 3.0, 1);
        let exact_many = integrate(Integrator::Exact, x0, u, 3.0, 300);
        let rk4 = integrate(Integrator::Rk4, x0, u, 3.0, 3000);
        assert!((exact_one - exact_many).norm() < 1e-12, "{u}: {exact_one} vs {exact_many}");
        let d = exact_one - rk4;
        let dth = wrap_angle(d[2]);
        assert!(d[0].abs() < 1e-11 && d[1].abs() < 1e-11 && dth.abs() < 1e-11, "{u}: {d}");
    }
}

#[test]
fn exact_arc_is_accurate_for_tiny_turn_rates() {
    // Straight-line limit: sin(h)/h must not lose precision as ω → 0.
    let x0 = Vector3::new(1.0, 2.0, 0.7);
    for w in [1e-3f64, 1e-5, 1e-7, 1e-9, 1e-11] {
        let x = Unicycle::arc_step(&x0, &Vector2::new(2.0, w), 0.5);
        // Exact chord for this arc computed in the textbook form with the series expanded.
        let th1: f64 = 0.7 + w * 0.5;
        let mid: f64 = 0.7 + w * 0.25;
        let chord = 2.0 * 0.5 * (1.0 - (w * 0.25) * (w * 0.25) / 6.0);
        assert!((x[0] - (1.0 + chord * mid.cos())).abs() < 1e-14);
        assert!((x[1] - (2.0 + chord * mid.sin())).abs() < 1e-14);
        assert!((x[2] - th1).abs() < 1e-15);
    }
}

#[test]
fn angles_are_wrapped_after_every_step() {
    let m = Unicycle::default();
    let mut x = Vector3::new(0.0, 0.0, 3.0);
    for method in [Integrator::Euler, Integrator::Rk4, Integrator::Exact] {
        for _ in 0..100 {
            x = method.step(&m, 0.0, &x, &Vector2::new(0.1, 5.0), 0.05).unwrap();
            assert!(x[2] > -core::f64::consts::PI && x[2] <= core::f64::consts::PI);
        }
    }
}

#[test]
fn checked_step_refuses_bad_input() {
    let m = Unicycle::default();
    let x = Vector3::new(0.0, 0.0, 0.0);
    let u = Vector2::new(1.0, 0.0);
    assert_eq!(
        Integrator::Rk4.step(&m, 0.0, &x, &u, 0.0),
        Err(Error::InvalidParameter { field: "dt", reason: "must be > 0" })
    );
    assert_eq!(Integrator::Rk4.step(&m, 0.0, &x, &u, f64::NAN), Err(Error::NonFinite { field: "dt" }));
    assert_eq!(
        Integrator::Rk4.step(&m, 0.0, &Vector3::new(f64::INFINITY, 0.0, 0.0), &u, 0.1),
        Err(Error::NonFinite { field: "state" })
    );
    assert_eq!(
        Integrator::Rk4.step(&m, 0.0, &x, &Vector2::new(f64::NAN, 0.0), 0.1),
        Err(Error::NonFinite { field: "input" })
    );
    assert!(Integrator::Exact.check_model(&Forced).is_err());
    assert!(Integrator::Exact.check_model(&m).is_ok());
    assert_eq!(Integrator::from_name("rk4"), Ok(Integrator::Rk4));
    assert!(Integrator::from_name("rk5").is_err());
}

#[test]
fn f32_integrates_like_f64() {
    let m = Unicycle::<f32>::default();
    let mut x = Vector3::new(0.0f32, 0.0, 0.0);
    let mut xd = Vector3::new(0.0f64, 0.0, 0.0);
    let md = Unicycle::<f64>::default();
    for _ in 0..100 {
        x = Integrator::Rk4.step(&m, 0.0, &x, &Vector2::new(1.0, 0.5), 0.01).unwrap();
        xd = Integrator::Rk4.step(&md, 0.0, &xd, &Vector2::new(1.0, 0.5), 0.01).unwrap();
    }
    for i in 0..3 {
        assert!((x[i] as f64 - xd[i]).abs() < 1e-5);
    }
}

#[test]
fn fused_unicycle_rk4_is_bitwise_the_generic_rk4() {
    let m = Unicycle::default();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..10_000 {
        let x = Vector3::new(5.0 * rnd(), 5.0 * rnd(), 3.1 * rnd());
        let u = Vector2::new(2.0 * rnd(), 4.0 * rnd());
        let dt = 0.05 * (rnd() + 1.0) + 1e-4;
        let fused = Unicycle::rk4_fused(&x, &u, dt);
        let generic = nonholo::integrate::rk4(&m, 0.0, &x, &u, dt);
        for i in 0..3 {
            assert_eq!(fused[i].to_bits(), generic[i].to_bits(), "x={x} u={u} dt={dt}");
        }
    }
}
