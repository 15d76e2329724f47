//! Model identities: Jacobians equal finite differences; diff-drive mappings round-trip.

use nonholo::models::Linearize;
use nonholo::prelude::*;
use proptest::prelude::*;

fn fd_jacobians<M: Dynamics<f64, 3, 2>>(
    m: &M,
    x: &Vector3<f64>,
    u: &Vector2<f64>,
) -> ([[f64; 3]; 3], [[f64; 2]; 3]) {
    let h = 1e-6;
    let (mut a, mut b) = ([[0.0; 3]; 3], [[0.0; 2]; 3]);
    for j in 0..3 {
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += h;
        xm[j] -= h;
        let d = (m.derivative(0.0, &xp, u) - m.derivative(0.0, &xm, u)) / (2.0 * h);
        for i in 0..3 {
            a[i][j] = d[i];
        }
    }
    for j in 0..2 {
        let mut up = *u;
        let mut um = *u;
        up[j] += h;
        um[j] -= h;
        let d = (m.derivative(0.0, x, &up) - m.derivative(0.0, x, &um)) / (2.0 * h);
        for i in 0..3 {
            b[i][j] = d[i];
        }
    }
    (a, b)
}

fn check_jacobians<M: Linearize<f64, 3, 2>>(m: &M, x: Vector3<f64>, u: Vector2<f64>) {
    let (a, b) = m.jacobians(0.0, &x, &u);
    let (fa, fb) = fd_jacobians(m, &x, &u);
    for i in 0..3 {
        for j in 0..3 {
            assert!((a[(i, j)] - fa[i][j]).abs() < 1e-8, "A[{i},{j}]");
        }
        for j in 0..2 {
            assert!((b[(i, j)] - fb[i][j]).abs() < 1e-8, "B[{i},{j}]");
        }
    }
}

proptest! {
    #[test]
    fn unicycle_and_diffdrive_jacobians_equal_finite_differences(
        x in -5.0..5.0f64, y in -5.0..5.0f64, th in -3.1..3.1f64, v in -2.0..2.0f64, w in -3.0..3.0f64,
    ) {
        let (xs, us) = (Vector3::new(x, y, th), Vector2::new(v, w));
        check_jacobians(&Unicycle::default(), xs, us);
        check_jacobians(&DiffDrive::default(), xs, us);
    }

    #[test]
    fn diffdrive_wheel_mapping_round_trips(
        r in 0.01..0.2f64, b in 0.02..0.5f64, v in -3.0..3.0f64, w in -10.0..10.0f64,
    ) {
        let dd = DiffDrive::new(r, b, f64::INFINITY).unwrap();
        let u = Vector2::new(v, w);
        let back = dd.body_velocity(&dd.wheel_speeds(&u));
        prop_assert!((back - u).norm() < 1e-12 * (1.0 + u.norm()));
        let wheels = Vector2::new(v / r, w / r);
        let again = dd.wheel_speeds(&dd.body_velocity(&wheels));
        prop_assert!((again - wheels).norm() < 1e-12 * (1.0 + wheels.norm()));
    }

    #[test]
    fn diffdrive_saturation_keeps_curvature_and_limit(v in -2.0..2.0f64, w in -40.0..40.0f64) {
        let dd = DiffDrive::new(0.025, 0.06, 27.0).unwrap();
        let u = Vector2::new(v, w);
        let (s, clipped) = dd.saturate(&u);
        let ws = dd.wheel_speeds(&s);
        prop_assert!(ws[0].abs() <= 27.0 + 1e-9 && ws[1].abs() <= 27.0 + 1e-9);
        // Same direction in (v, ω) space: the curvature ω/v is kept.
        prop_assert!((s[0] * u[1] - s[1] * u[0]).abs() < 1e-9 * (1.0 + u.norm_squared()));
        let w0 = dd.wheel_speeds(&u);
        prop_assert_eq!(clipped, w0[0].abs().max(w0[1].abs()) > 27.0);
    }
}

#[test]
fn diffdrive_matches_spec_formulas() {
    // formation.md §2: ω_D = (v + bω)/r_w, ω_L = (v − bω)/r_w.
    let dd = DiffDrive::<f64>::new(0.025, 0.06, 27.0).unwrap();
    let w = dd.wheel_speeds(&Vector2::new(0.3, 2.0));
    assert!((w[0] - (0.3 + 0.12) / 0.025).abs() < 1e-12);
    assert!((w[1] - (0.3 - 0.12) / 0.025).abs() < 1e-12);
}

#[test]
fn bad_model_parameters_are_refused() {
    assert_eq!(
        DiffDrive::new(0.0, 0.06, 27.0),
        Err(Error::InvalidParameter { field: "wheel_radius", reason: "must be in [1e-9, 1e9]" })
    );
    assert!(matches!(
        DiffDrive::new(0.02, 1e12, 27.0),
        Err(Error::InvalidParameter { field: "half_width", .. })
    ));
    assert_eq!(DiffDrive::new(0.02, f64::NAN, 27.0), Err(Error::NonFinite { field: "half_width" }));
    assert!(matches!(
        DiffDrive::new(0.02, 0.06, -1.0),
        Err(Error::InvalidParameter { field: "wheel_speed_max", .. })
    ));
    let bad = UnicycleBounds { v_min: 1.0, v_max: 0.0, omega_max: 1.0 };
    assert!(matches!(Unicycle::new(bad), Err(Error::InvalidParameter { field: "v_min", .. })));
    let nan = UnicycleBounds { v_min: 0.0, v_max: f64::NAN, omega_max: 1.0 };
    assert_eq!(Unicycle::new(nan), Err(Error::NonFinite { field: "v_max" }));
    let zero = UnicycleBounds { v_min: 0.0, v_max: 1.0, omega_max: 0.0 };
    assert!(matches!(Unicycle::new(zero), Err(Error::InvalidParameter { field: "omega_max", .. })));
}

#[test]
fn unicycle_saturation_clips_each_input() {
    let m = Unicycle::new(UnicycleBounds { v_min: 0.0, v_max: 0.6, omega_max: 1.2 }).unwrap();
    assert_eq!(m.saturate(&Vector2::new(1.0, -3.0)), (Vector2::new(0.6, -1.2), true));
    assert_eq!(m.saturate(&Vector2::new(-0.1, 0.5)), (Vector2::new(0.0, 0.5), true));
    assert_eq!(m.saturate(&Vector2::new(0.3, 0.5)), (Vector2::new(0.3, 0.5), false));
}
