//! Spherical-robot models (spec `spherical.md` §2, §11 T1–T5): constraint identities, the
//! closed-form reduced dynamics against numerical products of the full Lagrange quantities,
//! those against an independent body-level Lagrangian, power balance and rolling constraints.

use nonholo::error::Error;
use nonholo::math::{Matrix2, SMatrix, SVector, Vector2};
use nonholo::models::{
    Dynamics, SphericalDynamic, SphericalKinematic, SphericalModel, SphericalParams, SphericalRobot,
};
use proptest::prelude::*;

type Q = SVector<f64, 5>;
type M3 = SMatrix<f64, 3, 3>;

const MODELS: [SphericalModel; 2] = [SphericalModel::Level, SphericalModel::Lean];

fn robot(model: SphericalModel) -> SphericalRobot<f64> {
    SphericalRobot::new(model, SphericalParams::default()).unwrap()
}

/// Parameters that differ from the defaults in every field (so no term hides behind a 1 or 0).
fn odd_params() -> SphericalParams<f64> {
    SphericalParams {
        radius: 0.2,
        shell_mass: 1.3,
        shell_inertia: 0.021,
        pendulum_mass: 0.8,
        pendulum_offset: 0.07,
        frame_inertia: 0.004,
        gravity: 9.5,
        platform_heading: 0.4,
    }
}

fn q_strategy() -> impl Strategy<Value = Q> {
    (-5.0..5.0f64, -5.0..5.0f64, -4.0..4.0f64, -10.0..10.0f64, -1.45..1.45f64)
        .prop_map(|(x, y, psi, beta, phi)| Q::new(x, y, psi, beta, phi))
}

fn v_strategy() -> impl Strategy<Value = Vector2<f64>> {
    (-6.0..6.0f64, -6.0..6.0f64).prop_map(|(a, b)| Vector2::new(a, b))
}

// ---------------------------------------------------------------------------------------------
// An independent body-level Lagrangian (spec §2.1.5): rotation matrices, ω from the Euler rates
// about their current axes, the pendulum point from the frame rotation. Nothing here uses the
// library's M, n or S.

fn rz(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}
/// Entry-wise derivatives of `R_z`, `R_x`.
fn drz(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(-s, -c, 0.0, c, -s, 0.0, 0.0, 0.0, 0.0)
}
fn drx(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(0.0, 0.0, 0.0, 0.0, -s, -c, 0.0, c, -s)
}
fn rx(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn ry(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn e(i: usize) -> SVector<f64, 3> {
    let mut v = SVector::<f64, 3>::zeros();
    v[i] = 1.0;
    v
}

/// Shell angular velocity (world) for the Z–X–Y sequence `R_z(ψ) R_x(φ) R_y(β)`.
fn shell_omega(q: &Q, qd: &Q) -> SVector<f64, 3> {
    e(2) * qd[2] + rz(q[2]) * e(0) * qd[4] + rz(q[2]) * rx(q[4]) * e(1) * qd[3]
}

/// Pendulum point `p_c + R_z(ψ) R_x(φ) (0, 0, −l)`.
fn pendulum_point(p: &SphericalParams<f64>, q: &Q) -> SVector<f64, 3> {
    SVector::<f64, 3>::new(q[0], q[1], p.radius) + rz(q[2]) * rx(q[4]) * (-e(2) * p.pendulum_offset)
}

/// Model L kinetic energy from the bodies; the pendulum velocity by the chain rule on
/// `R_z(ψ) R_x(φ)`.
fn body_kinetic_energy(p: &SphericalParams<f64>, q: &Q, qd: &Q) -> f64 {
    let w = shell_omega(q, qd);
    let wf = e(2) * qd[2] + rz(q[2]) * e(0) * qd[4];
    let arm = -e(2) * p.pendulum_offset;
    let vp = SVector::<f64, 3>::new(qd[0], qd[1], 0.0)
        + (drz(q[2]) * rx(q[4]) * qd[2] + rz(q[2]) * drx(q[4]) * qd[4]) * arm;
    0.5 * p.shell_mass * (qd[0] * qd[0] + qd[1] * qd[1])
        + 0.5 * p.shell_inertia * w.norm_squared()
        + 0.5 * p.frame_inertia * wf.norm_squared()
        + 0.5 * p.pendulum_mass * vp.norm_squared()
}

fn body_potential(p: &SphericalParams<f64>, q: &Q) -> f64 {
    p.pendulum_mass * p.gravity * pendulum_point(p, q)[2]
}

fn unit(i: usize) -> Q {
    let mut v = Q::zeros();
    v[i] = 1.0;
    v
}

/// `M_ij` by polarisation of the quadratic form `T(q̇) = ½ q̇ᵀ M q̇`.
fn body_mass_matrix(p: &SphericalParams<f64>, q: &Q) -> SMatrix<f64, 5, 5> {
    let t = |a: &Q| body_kinetic_energy(p, q, a);
    // T(a + b) − T(a) − T(b) = aᵀ M b (also for a = b: T(2a) − 2T(a) = aᵀ M a).
    SMatrix::<f64, 5, 5>::from_fn(|i, j| t(&(unit(i) + unit(j))) - t(&unit(i)) - t(&unit(j)))
}

/// `n = Ṁ q̇ − ∂T/∂q + ∂U/∂q` (Euler–Lagrange with q̈ = 0), by central differences.
fn body_bias(p: &SphericalParams<f64>, q: &Q, qd: &Q) -> Q {
    let h = 1e-6;
    let mdot = (body_mass_matrix(p, &(q + qd * h)) - body_mass_matrix(p, &(q - qd * h))) / (2.0 * h);
    let mut n = mdot * qd;
    for i in 0..5 {
        let dq = unit(i) * h;
        let dt = (body_kinetic_energy(p, &(q + dq), qd) - body_kinetic_energy(p, &(q - dq), qd)) / (2.0 * h);
        let du = (body_potential(p, &(q + dq)) - body_potential(p, &(q - dq))) / (2.0 * h);
        n[i] += -dt + du;
    }
    n
}

// ---------------------------------------------------------------------------------------------
// T1, T2

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// T1: A S = 0, rank S = 2, G = rows 1–2 of S; T2: det G and GᵀG; G⁻¹ G = I.
    #[test]
    fn t1_t2_constraint_identities(q in q_strategy()) {
        for params in [SphericalParams::default(), odd_params()] {
            for model in MODELS {
                let robot = SphericalRobot::new(model, params).unwrap();
                let s = robot.s_matrix(&q);
                let a = robot.constraint_matrix(&q);
                prop_assert!((a * s).norm() < 1e-12, "A S = {}", a * s);
                let sv = s.singular_values();
                prop_assert!(sv.min() > 0.5, "rank S < 2: {sv}");
                // A has rank 3: A Aᵀ invertible.
                prop_assert!((a * a.transpose()).determinant().abs() > 0.5);
                let g = robot.position_map(&q);
                prop_assert_eq!(g, s.fixed_view::<2, 2>(0, 0).into_owned());
                let r2 = params.radius * params.radius;
                let c = match model { SphericalModel::Level => 1.0, SphericalModel::Lean => q[4].cos() };
                prop_assert!((g.determinant() + r2 * c).abs() < 1e-14);
                let gtg = g.transpose() * g;
                prop_assert!((gtg - Matrix2::new(r2 * c * c, 0.0, 0.0, r2)).norm() < 1e-14);
                let ginv = robot.position_map_inverse(&q).unwrap();
                prop_assert!((ginv * g - Matrix2::identity()).norm() < 1e-12);
                // B̄ = SᵀB = I₂.
                prop_assert!((s.transpose() * robot.input_matrix() - Matrix2::identity()).norm() == 0.0);
            }
        }
    }

    /// T3: closed-form M̄, n̄ equal SᵀMS and Sᵀ(M Ṡ v + n) with Ṡ by central differences; the
    /// closed-form Ṡ equals the difference quotient too.
    #[test]
    fn t3_reduced_dynamics_match_numerical_products(q in q_strategy(), v in v_strategy()) {
        for params in [SphericalParams::default(), odd_params()] {
            for model in MODELS {
                let robot = SphericalRobot::new(model, params).unwrap();
                let s = robot.s_matrix(&q);
                let m = robot.mass_matrix(&q);
                let mbar = s.transpose() * m * s;
                prop_assert!((mbar - robot.reduced_mass(&q)).norm() < 1e-12 * (1.0 + mbar.norm()));
                let qd = s * v;
                let h = 1e-6;
                let sdot = (robot.s_matrix(&(q + qd * h)) - robot.s_matrix(&(q - qd * h))) / (2.0 * h);
                prop_assert!((sdot - robot.s_matrix_rate(&q, &v)).norm() < 1e-7 * (1.0 + sdot.norm()));
                let nbar = s.transpose() * (m * sdot * v + robot.bias(&q, &qd));
                let closed = robot.reduced_bias(&q, &v);
                prop_assert!((nbar - closed).norm() < 1e-7 * (1.0 + nbar.norm()), "{nbar} vs {closed}");
                // Kinetic energy: ½ vᵀM̄v = ½ q̇ᵀ M q̇.
                let t_full = 0.5 * (qd.transpose() * m * qd)[0];
                prop_assert!((robot.kinetic_energy(&q, &v) - t_full).abs() < 1e-12 * (1.0 + t_full));
            }
        }
    }

    /// The library's Model L `M` (Eq. 8) and `n` (Eq. 9) equal an independent body-level
    /// Lagrangian (polarisation for `M`, Euler–Lagrange by central differences for `n`).
    #[test]
    fn model_l_mass_matrix_and_bias_match_the_body_lagrangian(q in q_strategy(), qd in (q_strategy())) {
        for params in [SphericalParams::default(), odd_params()] {
            let robot = SphericalRobot::new(SphericalModel::Lean, params).unwrap();
            let mb = body_mass_matrix(&params, &q);
            prop_assert!((robot.mass_matrix(&q) - mb).norm() < 1e-8, "M {} vs {}", robot.mass_matrix(&q), mb);
            let qd = qd * 0.3;
            let nb = body_bias(&params, &q, &qd);
            let n = robot.bias(&q, &qd);
            prop_assert!((n - nb).norm() < 1e-6 * (1.0 + n.norm()), "n {n} vs {nb}");
            prop_assert!((robot.potential_energy(&q) - body_potential(&params, &q)).abs() < 1e-12);
        }
    }
}

#[test]
fn t3_lumped_case() {
    // l = I_f = 0: M̄ = J₀ diag(c², 1), n̄ = J₀ s c [−2β̇φ̇, β̇²].
    let params: SphericalParams<f64> =
        SphericalParams { pendulum_offset: 0.0, frame_inertia: 0.0, ..SphericalParams::default() };
    let robot = SphericalRobot::new(SphericalModel::Lean, params).unwrap();
    let j0 = params.rolling_inertia();
    assert!((j0 - 0.059).abs() < 1e-15);
    for k in 0..50 {
        let phi = -1.4 + 2.8 * k as f64 / 49.0;
        let q = Q::new(0.3, -0.2, 0.7 * k as f64, 1.1, phi);
        let v = Vector2::new(1.7 - 0.1 * k as f64, -0.9 + 0.05 * k as f64);
        let (s, c) = phi.sin_cos();
        let mbar = Matrix2::new(j0 * c * c, 0.0, 0.0, j0);
        assert!((robot.reduced_mass(&q) - mbar).norm() < 1e-15);
        let nbar = Vector2::new(-2.0 * j0 * s * c * v[0] * v[1], j0 * s * c * v[0] * v[0]);
        assert!((robot.reduced_bias(&q, &v) - nbar).norm() < 1e-14);
    }
    // Model O: M̄ = J₀ I, n̄ = 0.
    let level = robot_level();
    let q = Q::new(1.0, 2.0, 0.0, 3.0, 0.4);
    assert_eq!(level.reduced_mass(&q), Matrix2::identity() * j0);
    assert_eq!(level.reduced_bias(&q, &Vector2::new(3.0, -2.0)), Vector2::zeros());
}

fn robot_level() -> SphericalRobot<f64> {
    robot(SphericalModel::Level)
}

// ---------------------------------------------------------------------------------------------
// T4, T5

/// RK4 of the torque plant augmented with the work `W = ∫ τᵀ v dt` (one extra state, same stages).
fn integrate_with_work(
    plant: &SphericalDynamic<f64>,
    z0: SVector<f64, 7>,
    tau: impl Fn(f64) -> Vector2<f64>,
    dt: f64,
    steps: usize,
    mut each: impl FnMut(usize, &SVector<f64, 7>),
) -> (SVector<f64, 7>, f64) {
    let f = |t: f64, z: &SVector<f64, 7>| -> (SVector<f64, 7>, f64) {
        let u = tau(t);
        let v = Vector2::new(z[5], z[6]);
        (plant.derivative(t, z, &u), u.dot(&v))
    };
    let (mut z, mut w) = (z0, 0.0);
    each(0, &z);
    for k in 0..steps {
        let t = k as f64 * dt;
        let (k1, w1) = f(t, &z);
        let (k2, w2) = f(t + dt / 2.0, &(z + k1 * (dt / 2.0)));
        let (k3, w3) = f(t + dt / 2.0, &(z + k2 * (dt / 2.0)));
        let (k4, w4) = f(t + dt, &(z + k3 * dt));
        z += (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0);
        w += (w1 + 2.0 * (w2 + w3) + w4) * (dt / 6.0);
        each(k + 1, &z);
    }
    (z, w)
}

#[test]
fn t4_power_balance() {
    // spec §11 T4: τ = [0.05 sin t, 0.2 cos 2t], z₀ = [0,0,0.3,0,0.2,1.0,0.3], 5 s, RK4 dt = 1e-4.
    let tau = |t: f64| Vector2::new(0.05 * t.sin(), 0.2 * (2.0 * t).cos());
    let z0 = SVector::<f64, 7>::from([0.0, 0.0, 0.3, 0.0, 0.2, 1.0, 0.3]);
    for (model, params) in
        [(SphericalModel::Lean, SphericalParams::default()), (SphericalModel::Lean, odd_params())]
            .into_iter()
            .chain([(SphericalModel::Level, SphericalParams::default())])
    {
        let plant = SphericalDynamic::new(SphericalRobot::new(model, params).unwrap());
        let mut min_margin = f64::INFINITY;
        let (z, work) = integrate_with_work(&plant, z0, tau, 1e-4, 50_000, |_, z| {
            min_margin = min_margin.min(plant.robot().lean_margin(&SphericalDynamic::split(z).0));
        });
        let de = plant.energy(&z) - plant.energy(&z0);
        let residual = (de - work).abs();
        println!("{model:?}: ΔE = {de:.6}, ∫τᵀv = {work:.6}, residual = {residual:.2e}, min |cos φ| = {min_margin:.3}");
        assert!(residual < 1e-6, "{model:?}: power balance residual {residual}");
        // Not vacuous: energy and work both change by much more than the tolerance.
        assert!(de.abs() > 1e-3 && work.abs() > 1e-3);
        assert!(min_margin > 0.05);
        plant.check_state(&z).unwrap();
    }
    // Without torque, energy is conserved and the lean swings (Model L is not trivial).
    let plant = SphericalDynamic::new(robot(SphericalModel::Lean));
    let mut phi_range = (f64::INFINITY, f64::NEG_INFINITY);
    let (z, work) = integrate_with_work(
        &plant,
        z0,
        |_| Vector2::zeros(),
        1e-4,
        50_000,
        |_, z| {
            phi_range = (phi_range.0.min(z[4]), phi_range.1.max(z[4]));
        },
    );
    assert_eq!(work, 0.0);
    assert!((plant.energy(&z) - plant.energy(&z0)).abs() < 1e-9);
    assert!(phi_range.1 - phi_range.0 > 0.2, "lean range {phi_range:?}");
}

#[test]
fn t5_rolling_constraints_along_a_trajectory() {
    // The integrated Model L trajectory satisfies ẋ = R ω_Y, ẏ = −R ω_X, ω_Z = 0, with ω from
    // the shell's rotation matrix R_z(ψ)R_x(φ)R_y(β) by central differences (ω× = Ṙ Rᵀ): the
    // Euler convention only, none of the library's maps.
    let tau = |t: f64| Vector2::new(0.05 * t.sin(), 0.2 * (2.0 * t).cos());
    let z0 = SVector::<f64, 7>::from([0.0, 0.0, 0.3, 0.0, 0.2, 1.0, 0.3]);
    let dt = 2.5e-4;
    for model in MODELS {
        let plant = SphericalDynamic::new(robot(model));
        let r = plant.robot().params().radius;
        let psi0 = plant.robot().params().platform_heading;
        let mut traj = Vec::new();
        integrate_with_work(&plant, z0, tau, dt, 12_000, |_, z| traj.push(*z));
        let attitude = |z: &SVector<f64, 7>| match model {
            SphericalModel::Lean => rz(z[2]) * rx(z[4]) * ry(z[3]),
            // Model O: ω = R_z(ψ₀)[φ̇, β̇, 0], i.e. rotations about the fixed axes R_z(ψ₀)e_x, R_z(ψ₀)e_y.
            SphericalModel::Level => M3::identity(),
        };
        let mut worst: f64 = 0.0;
        let mut speed: f64 = 0.0;
        for k in (1..traj.len() - 1).step_by(200) {
            let (a, b, z) = (&traj[k - 1], &traj[k + 1], &traj[k]);
            let w = match model {
                SphericalModel::Lean => {
                    let rdot = (attitude(b) - attitude(a)) / (2.0 * dt);
                    let wx = rdot * attitude(z).transpose();
                    // ω× is skew: check it, then read ω.
                    assert!((wx + wx.transpose()).norm() < 1e-6, "{}", (wx + wx.transpose()).norm());
                    SVector::<f64, 3>::new(wx[(2, 1)], wx[(0, 2)], wx[(1, 0)])
                }
                SphericalModel::Level => rz(psi0) * SVector::<f64, 3>::new(z[6], z[5], 0.0),
            };
            let xd = (b[0] - a[0]) / (2.0 * dt);
            let yd = (b[1] - a[1]) / (2.0 * dt);
            speed = speed.max(xd.hypot(yd));
            worst = worst.max((xd - r * w[1]).abs()).max((yd + r * w[0]).abs()).max(w[2].abs());
        }
        println!("{model:?}: rolling residual {worst:.1e}, peak speed {speed:.3} m/s");
        assert!(worst < 1e-6, "{model:?}: rolling constraint residual {worst}");
        assert!(speed > 0.05, "{model:?}: the robot moved ({speed} m/s)");
    }
}

// ---------------------------------------------------------------------------------------------
// Plumbing: validation, validity, info, f32.

#[test]
fn params_validation_names_the_field() {
    let d = SphericalParams::<f64>::default();
    assert!(d.validate().is_ok());
    let cases: [(SphericalParams<f64>, &str); 6] = [
        (SphericalParams { radius: 0.0, ..d }, "radius"),
        (SphericalParams { shell_inertia: -1.0, ..d }, "shell_inertia"),
        (SphericalParams { pendulum_mass: -0.1, ..d }, "pendulum_mass"),
        (SphericalParams { pendulum_offset: 0.2, ..d }, "pendulum_offset"),
        (SphericalParams { frame_inertia: -1e-3, ..d }, "frame_inertia"),
        (SphericalParams { gravity: -9.81, ..d }, "gravity"),
    ];
    for (p, field) in cases {
        match SphericalRobot::new(SphericalModel::Lean, p) {
            Err(Error::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    let nan = SphericalParams { platform_heading: f64::NAN, ..d };
    assert_eq!(nan.validate(), Err(Error::NonFinite { field: "platform_heading" }));
    assert_eq!(SphericalModel::from_name("lean"), Ok(SphericalModel::Lean));
    assert_eq!(SphericalModel::from_name(SphericalModel::Level.name()), Ok(SphericalModel::Level));
    assert!(matches!(SphericalModel::from_name("x"), Err(Error::InvalidParameter { field: "model", .. })));
    assert_eq!(SphericalModel::default(), SphericalModel::Level);
}

#[test]
fn validity_domain_and_check_state() {
    let lean = robot(SphericalModel::Lean);
    let level = robot(SphericalModel::Level);
    for (phi, valid) in [(0.0, true), (1.52, true), (1.5208, false), (-1.56, false), (3.0, true)] {
        let q = Q::new(0.0, 0.0, 0.0, 0.0, phi);
        assert_eq!(lean.is_valid(&q), valid, "phi = {phi}");
        assert!((lean.lean_margin(&q) - phi.cos().abs()).abs() < 1e-15);
        assert!(level.is_valid(&q));
        let kin = SphericalKinematic::new(lean);
        let dynp = SphericalDynamic::new(lean);
        let z = SphericalDynamic::join(&q, &Vector2::new(1.0, 0.0));
        if valid {
            assert!(kin.check_state(&q).is_ok() && dynp.check_state(&z).is_ok());
            assert!(lean.position_map_inverse(&q).is_ok());
        } else {
            assert!(matches!(kin.check_state(&q), Err(Error::Singular { .. })));
            assert!(matches!(dynp.check_state(&z), Err(Error::Singular { .. })));
            assert!(matches!(lean.position_map_inverse(&q), Err(Error::Singular { .. })));
        }
    }
    let bad = Q::new(f64::NAN, 0.0, 0.0, 0.0, 0.0);
    assert_eq!(SphericalKinematic::new(level).check_state(&bad), Err(Error::NonFinite { field: "state" }));
}

#[test]
fn plant_info_saturation_and_derivative() {
    let plant = SphericalDynamic::new(robot(SphericalModel::Lean));
    let info = plant.info();
    assert_eq!(info.state_names, ["x", "y", "psi", "beta", "phi", "beta_dot", "phi_dot"]);
    assert_eq!(info.input_names, ["tau_beta", "tau_phi"]);
    assert_eq!(info.angle_states, &[2, 3]);
    let kin = SphericalKinematic::new(robot(SphericalModel::Level));
    assert_eq!(kin.info().state_names, ["x", "y", "psi", "beta", "phi"]);
    assert_eq!(kin.info().input_names, ["beta_dot", "phi_dot"]);
    assert_eq!(kin.info().angle_states, &[2, 3, 4]);
    // No torque limit by default; with one, each channel clips.
    assert_eq!(plant.saturate(&Vector2::new(1e6, -1e6)), (Vector2::new(1e6, -1e6), false));
    let limited = plant.with_tau_max(2.0).unwrap();
    assert_eq!(limited.saturate(&Vector2::new(3.0, -0.5)), (Vector2::new(2.0, -0.5), true));
    assert!(matches!(plant.with_tau_max(0.0), Err(Error::InvalidParameter { field: "tau_max", .. })));
    assert!(matches!(plant.with_tau_max(f64::NAN), Err(Error::InvalidParameter { field: "tau_max", .. })));
    // ż = [S v; M̄⁻¹(τ − n̄)].
    let q = Q::new(0.1, 0.2, 0.3, 0.4, 0.5);
    let v = Vector2::new(1.0, -2.0);
    let tau = Vector2::new(0.3, -0.1);
    let zd = plant.derivative(0.0, &SphericalDynamic::join(&q, &v), &tau);
    let r = plant.robot();
    let expect_vd = r.reduced_mass(&q).try_inverse().unwrap() * (tau - r.reduced_bias(&q, &v));
    assert!((zd.fixed_rows::<5>(0) - r.s_matrix(&q) * v).norm() < 1e-15);
    assert!((zd.fixed_rows::<2>(5) - expect_vd).norm() < 1e-13);
    // Model O's initial configuration uses ψ₀, Model L's the given heading.
    let p0 = Vector2::new(1.0, 2.0);
    assert_eq!(r.initial_configuration(p0, 0.7)[2], 0.7);
    let o = SphericalRobot::new(SphericalModel::Level, odd_params()).unwrap();
    assert_eq!(o.initial_configuration(p0, 0.7)[2], 0.4);
}

#[test]
fn f32_matches_f64() {
    for model in MODELS {
        let r64 = robot(model);
        let r32 = SphericalRobot::<f32>::new(model, SphericalParams::default()).unwrap();
        let q64 = Q::new(0.5, -0.3, 0.9, 2.0, 0.6);
        let q32 = q64.map(|x| x as f32);
        let v64 = Vector2::new(1.5, -0.7);
        let v32 = v64.map(|x| x as f32);
        let d = |a: f32, b: f64| ((a as f64) - b).abs() <= 1e-5 * (1.0 + b.abs());
        assert!(r32.s_matrix(&q32).iter().zip(r64.s_matrix(&q64).iter()).all(|(a, b)| d(*a, *b)));
        assert!(r32.reduced_mass(&q32).iter().zip(r64.reduced_mass(&q64).iter()).all(|(a, b)| d(*a, *b)));
        let (n32, n64) = (r32.reduced_bias(&q32, &v32), r64.reduced_bias(&q64, &v64));
        assert!(n32.iter().zip(n64.iter()).all(|(a, b)| d(*a, *b)));
    }
}

proptest! {
    /// `Linearize` of the kinematic plant (`A = ∂(S v)/∂q`, `B = S`) equals central finite
    /// differences of `q̇ = S(q) v`, both models, the odd parameters.
    #[test]
    fn kinematic_jacobians_equal_finite_differences(q in q_strategy(), v in v_strategy()) {
        use nonholo::models::Linearize;
        for model in MODELS {
            let plant = SphericalKinematic::new(SphericalRobot::new(model, odd_params()).unwrap());
            let (a, b) = plant.jacobians(0.0, &q, &v);
            let h = 1e-6;
            for j in 0..5 {
                let (mut qp, mut qm) = (q, q);
                qp[j] += h;
                qm[j] -= h;
                let d = (plant.derivative(0.0, &qp, &v) - plant.derivative(0.0, &qm, &v)) / (2.0 * h);
                for i in 0..5 {
                    prop_assert!((a[(i, j)] - d[i]).abs() < 1e-7, "{model:?} A[{i},{j}] {} vs {}", a[(i, j)], d[i]);
                }
            }
            for j in 0..2 {
                let (mut vp, mut vm) = (v, v);
                vp[j] += h;
                vm[j] -= h;
                let d = (plant.derivative(0.0, &q, &vp) - plant.derivative(0.0, &q, &vm)) / (2.0 * h);
                for i in 0..5 {
                    prop_assert!((b[(i, j)] - d[i]).abs() < 1e-7, "{model:?} B[{i},{j}]");
                }
            }
        }
    }
}
