//! The PID heading loop (spec mpc-apf.md §7).

use nonholo::control::PidState;
use nonholo::prelude::*;

#[test]
fn pid_matches_the_spec_recursion_by_hand() {
    let mut pid = PidHeading::<f64>::new(Unicycle::default(), PidSettings::default()).unwrap();
    let dt = 0.1;
    // First sample: no derivative term.
    let w1: f64 = pid.heading_command(1.0, 0.0, dt);
    assert!((w1 - (4.0 * 1.0 + 0.2 * 0.1)).abs() < 1e-12);
    // Second: I = 0.1 + 0.08, derivative (0.8 - 1.0)/0.1.
    let w2: f64 = pid.heading_command(1.0, 0.2, dt);
    assert!((w2 - (4.0 * 0.8 + 0.2 * 0.18 + 0.05 * (-0.2 / 0.1))).abs() < 1e-12);
}

#[test]
fn integral_is_clamped_anti_windup() {
    let mut pid = PidHeading::<f64>::new(Unicycle::default(), PidSettings::default()).unwrap();
    for _ in 0..1000 {
        pid.heading_command(2.0, 0.0, 0.1);
    }
    assert!((pid.state().integral - 0.5f64).abs() < 1e-12);
    // One sample of opposite error unwinds from the clamp immediately (not from 200 rad·s).
    pid.heading_command(-2.0, 0.0, 0.1);
    assert!((pid.state().integral - 0.3f64).abs() < 1e-12);
}

#[test]
fn heading_error_is_wrapped() {
    let mut pid =
        PidHeading::new(Unicycle::default(), PidSettings { ki: 0.0, kd: 0.0, ..PidSettings::default() })
            .unwrap();
    // From 3.0 to −3.0 the short way is +0.283 rad, not −6 rad.
    let w: f64 = pid.heading_command(-3.0, 3.0, 0.1);
    assert!((w - 4.0 * (2.0 * core::f64::consts::PI - 6.0)).abs() < 1e-12);
}

#[test]
fn pursuit_closes_on_a_slow_circle_and_reset_clears_memory() {
    let model = Unicycle::new(UnicycleBounds { v_min: 0.0, v_max: 0.6, omega_max: 1.2 }).unwrap();
    let mut pid = PidHeading::new(model, PidSettings { speed: 0.5, ..PidSettings::default() }).unwrap();
    let reference = Circle::new(1.5, 0.2, [0.0, 0.0], 0.0).unwrap(); // 0.3 m/s, slower than the robot
    let mut x = Vector3::new(-1.0, -1.0, 0.0);
    let dt = 0.01;
    let mut min_dist = f64::INFINITY;
    for k in 0..3000 {
        let t = k as f64 * dt;
        let cmd = pid.control(&Context::new(t, &x, &reference).with_dt(dt)).unwrap();
        assert!(cmd.u[1].abs() <= 1.2 && cmd.u[0] == 0.5);
        x = Integrator::Rk4.step(&model, t, &x, &cmd.u, dt).unwrap();
        if k > 1500 {
            min_dist = min_dist.min((reference.sample(t + dt).pos - Vector2::new(x[0], x[1])).norm());
        }
    }
    // A faster pursuer reaches the target and then circles about it.
    assert!(min_dist < 0.15, "min distance {min_dist}");
    assert!(pid.state().has_prev);
    pid.reset();
    assert_eq!(*pid.state(), PidState::default());
}

#[test]
fn bad_pid_settings_are_refused() {
    for s in [
        PidSettings { kp: -1.0, ..PidSettings::default() },
        PidSettings { ki: f64::NAN, ..PidSettings::default() },
        PidSettings { i_max: 0.0, ..PidSettings::default() },
        PidSettings { speed: f64::INFINITY, ..PidSettings::default() },
    ] {
        assert!(PidHeading::new(Unicycle::default(), s).is_err());
    }
}
