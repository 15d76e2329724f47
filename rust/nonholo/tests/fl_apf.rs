//! The FL + APF law (`docs/potential.md`; spec `spherical.md` §3.2 with the modified error of
//! §5, Eq. 37) against an independent computation of its formula, and in closed loop.

use nonholo::control::{
    Context, Controller, FeedbackLinearization, FlApf, FlApfSettings, FlSettings, FIELD_ACTIVE_THRESHOLD,
};
use nonholo::integrate::Integrator;
use nonholo::math::{SplitMix64, Vector2, Vector3};
use nonholo::models::{Unicycle, UnicycleBounds};
use nonholo::obstacles::{Motion, Obstacle, ObstacleField, Shape};
use nonholo::potential::{Firas, Potential, TanhRepulsion};
use nonholo::reference::{Circle, Reference};

const RADIUS: f64 = 0.15;

/// A unicycle whose bounds never bind in these tests (the law's own numbers are compared).
fn wide() -> Unicycle<f64> {
    Unicycle::new(UnicycleBounds { v_min: -1e12, v_max: 1e12, omega_max: 1e12 }).unwrap()
}

fn field() -> ObstacleField {
    ObstacleField::new(vec![
        Obstacle::fixed(Shape::Circle { radius: 0.3 }, [0.0, 3.0]),
        Obstacle::fixed(Shape::Circle { radius: 0.5 }, [-2.0, -1.0]),
        Obstacle {
            shape: Shape::Circle { radius: 0.25 },
            motion: Motion::ConstantVelocity {
                origin: [2.0, 2.0],
                velocity: [-0.1, 0.05],
                t0: 0.0,
                angle: 0.0,
            },
        },
    ])
    .unwrap()
}

/// `F = Σ m(sᵢ) nᵢ` written out for circles: `dᵢ = ‖p − cᵢ‖`, `sᵢ = dᵢ − (ρᵢ + r)`,
/// `nᵢ = (p − cᵢ)/dᵢ`; tanh `m = η/(1 + e^{2σs})`, FIRAS `m = η(1/ρ* − 1/ρ₀)/ρ*²`.
fn force_by_hand(potential: &Potential<f64>, p: Vector2<f64>, t: f64) -> Vector2<f64> {
    let circles = [([0.0, 3.0], 0.3), ([-2.0, -1.0], 0.5), ([2.0 - 0.1 * t, 2.0 + 0.05 * t], 0.25)];
    let mut f = Vector2::zeros();
    for (c, rho) in circles {
        let delta = p - Vector2::new(c[0], c[1]);
        let d = delta.norm();
        let s = d - (rho + RADIUS);
        let m = match potential {
            Potential::Tanh(k) => k.eta / (1.0 + (2.0 * k.sigma * s).exp()),
            Potential::Firas(k) => {
                let r = s.max(k.rho_min);
                if r <= k.rho0 {
                    k.eta * (1.0 / r - 1.0 / k.rho0) / (r * r)
                } else {
                    0.0
                }
            }
        };
        f += delta / d * m;
    }
    f
}

/// `[v, ω] = D(θ)⁻¹ (ṙ + K ē)`, `ē = r − p_ℓ + F`, with `D⁻¹ = [[c, s], [−s/ℓ, c/ℓ]]`.
fn law_by_hand(
    x: &Vector3<f64>,
    r: Vector2<f64>,
    rdot: Vector2<f64>,
    f: Vector2<f64>,
    fl: &FlSettings<f64>,
) -> [f64; 2] {
    let (s, c) = x[2].sin_cos();
    let l = fl.lookahead;
    let p = Vector2::new(x[0] + l * c, x[1] + l * s);
    let e = r - p + f;
    let a = rdot + Vector2::new(fl.gains[0] * e[0], fl.gains[1] * e[1]);
    [c * a[0] + s * a[1], (-s * a[0] + c * a[1]) / l]
}

fn potentials() -> [Potential<f64>; 2] {
    [
        Potential::Tanh(TanhRepulsion { eta: 4.0, sigma: 2.0 }),
        Potential::Firas(Firas { eta: 0.5, rho0: 1.0, rho_min: 1e-3 }),
    ]
}

#[test]
fn the_command_is_the_modified_error_law_computed_by_hand() {
    let reference = Circle::new(3.0, 0.25, [0.0, 0.0], 0.0).unwrap();
    let obstacles = field();
    let mut g = SplitMix64::new(7);
    for potential in potentials() {
        let settings = FlApfSettings { fl: FlSettings::default(), potential };
        let mut law = FlApf::new(wide(), settings, RADIUS).unwrap();
        let mut checked_active = 0;
        for _ in 0..2000 {
            let t = g.range(0.0, 20.0);
            let x = Vector3::new(g.range(-4.0, 4.0), g.range(-4.0, 4.0), g.range(-3.2, 3.2));
            // outside every inflated obstacle (the formula by hand has no guard inside)
            if obstacles.signed_distance(&Vector2::new(x[0], x[1]), RADIUS, t) <= 1e-3 {
                continue;
            }
            let cmd = law.control(&Context::new(t, &x, &reference).with_obstacles(Some(&obstacles))).unwrap();
            let sample = reference.sample(t);
            let f = force_by_hand(&potential, Vector2::new(x[0], x[1]), t);
            let expected = law_by_hand(&x, sample.pos, sample.vel, f, &settings.fl);
            // relative to the size of the terms (a strong FIRAS force near the surface cancels)
            let terms = 1.0 + (sample.vel.norm() + 2.0 * ((sample.pos.norm() + 4.0) + f.norm())) / 0.1;
            for i in 0..2 {
                let scale = terms + expected[i].abs();
                assert!(
                    (cmd.u[i] - expected[i]).abs() <= 1e-12 * scale,
                    "{potential:?} x={x:?} t={t}: {} vs {expected:?}",
                    cmd.u
                );
            }
            assert_eq!(law.mode(), u8::from(f.norm() > FIELD_ACTIVE_THRESHOLD));
            checked_active += usize::from(law.mode() == 1);
        }
        assert!(checked_active > 100, "the field was active in {checked_active} samples");
    }
}

#[test]
fn without_obstacles_it_is_feedback_linearisation_bit_for_bit() {
    let reference = Circle::new(2.0, 0.5, [0.0, 0.0], 0.3).unwrap();
    let model = Unicycle::<f64>::default(); // bounds that bind: the clip is the same too
    let mut fl = FeedbackLinearization::new(model, FlSettings::default()).unwrap();
    let empty = ObstacleField::new(vec![]).unwrap();
    let mut g = SplitMix64::new(3);
    for potential in potentials() {
        let mut apf =
            FlApf::new(model, FlApfSettings { fl: FlSettings::default(), potential }, RADIUS).unwrap();
        for _ in 0..500 {
            let t = g.range(0.0, 10.0);
            let x = Vector3::new(g.range(-3.0, 3.0), g.range(-3.0, 3.0), g.range(-3.2, 3.2));
            let want = fl.control(&Context::new(t, &x, &reference)).unwrap();
            for sensed in [None, Some(&empty)] {
                let got = apf.control(&Context::new(t, &x, &reference).with_obstacles(sensed)).unwrap();
                assert_eq!(got.u.map(f64::to_bits), want.u.map(f64::to_bits));
                assert_eq!(got.status, want.status);
                assert_eq!(apf.mode(), 0);
            }
        }
    }
}

#[test]
fn the_field_pushes_the_robot_around_an_obstacle_on_its_path() {
    // A circle r = 3 at 0.25 rad/s (0.75 m/s) through an obstacle on the path at 90°: plain FL
    // drives through it, FL + APF goes around it and catches up with the reference.
    let reference = Circle::new(3.0, 0.25, [0.0, 0.0], 0.0).unwrap();
    let model = Unicycle::new(UnicycleBounds { v_min: -1.0, v_max: 1.5, omega_max: 3.0 }).unwrap();
    let obstacles =
        ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 0.3 }, [0.0, 3.0])]).unwrap();
    let dt = 0.01;
    let run = |ctrl: &mut dyn Controller<f64, 3, 2>| {
        let mut x = Vector3::new(3.0, 0.0, core::f64::consts::FRAC_PI_2);
        let mut min_clearance = f64::INFINITY;
        for k in 0..2500 {
            let t = k as f64 * dt;
            let cmd =
                ctrl.control(&Context::new(t, &x, &reference).with_obstacles(Some(&obstacles))).unwrap();
            x = Integrator::Rk4.step(&model, t, &x, &cmd.u, dt).unwrap();
            min_clearance =
                min_clearance.min(obstacles.signed_distance(&Vector2::new(x[0], x[1]), RADIUS, t));
        }
        let end = (reference.sample(25.0).pos - ctrl.tracked_point(&x)).norm();
        (min_clearance, end)
    };
    let mut fl = FeedbackLinearization::new(model, FlSettings::default()).unwrap();
    let (fl_clearance, _) = run(&mut fl);
    assert!(fl_clearance < 0.0, "plain FL collides ({fl_clearance})");
    let settings = FlApfSettings { fl: FlSettings::default(), potential: Potential::default() };
    let mut apf = FlApf::new(model, settings, RADIUS).unwrap();
    let (clearance, end) = run(&mut apf);
    assert!(clearance > 0.0, "FL + APF keeps clear ({clearance})");
    assert!(end < 0.05, "and tracks again once past it ({end} m from the reference)");
}

#[test]
fn bad_settings_are_typed_errors_naming_the_field() {
    let model = Unicycle::<f64>::default();
    let bad =
        |settings: FlApfSettings, radius: f64| FlApf::new(model, settings, radius).unwrap_err().to_string();
    let ok = FlApfSettings::default();
    assert!(bad(ok, -0.1).contains("robot_radius"));
    assert!(bad(ok, f64::NAN).contains("robot_radius"));
    let tanh = FlApfSettings { potential: Potential::Tanh(TanhRepulsion { eta: 4.0, sigma: 0.0 }), ..ok };
    assert!(bad(tanh, 0.1).contains("sigma"));
    let firas =
        FlApfSettings { potential: Potential::Firas(Firas { eta: 0.5, rho0: 1.0, rho_min: 2.0 }), ..ok };
    assert!(bad(firas, 0.1).contains("rho_min"));
    let fl = FlApfSettings { fl: FlSettings { lookahead: 0.0, ..FlSettings::default() }, ..ok };
    assert!(bad(fl, 0.1).contains("lookahead"));
    // a non-finite state is an error, not a NaN command
    let mut law = FlApf::new(model, ok, 0.1).unwrap();
    let reference = Circle::new(2.0, 0.5, [0.0, 0.0], 0.0).unwrap();
    let x = Vector3::new(f64::NAN, 0.0, 0.0);
    assert!(law.control(&Context::new(0.0, &x, &reference)).is_err());
}
