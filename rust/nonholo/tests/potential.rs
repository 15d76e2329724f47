//! Potential fields against finite differences, brute-force sums and the properties the specs
//! list (spherical.md §5 and §11 T16; mpc-apf.md §4–§5, §15 item 4).

use nonholo::error::Error;
use nonholo::math::SplitMix64;
use nonholo::math::{Matrix2, Vector2};
use nonholo::obstacles::{Motion, Obstacle, ObstacleField, Shape};
use nonholo::potential::{
    ellipse_distance, ellipse_matrix, modified_error, steering_direction, total_force, total_potential,
    AttractiveWell, EllipseRepulsion, Firas, TanhRepulsion, TANH_CUTOFF_FRACTION,
};

/// Uniforms from the crate's one generator (`SplitMix64`), seeded.
struct Rng(SplitMix64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0.range(lo, hi)
    }
    fn point(&mut self, lo: f64, hi: f64) -> Vector2<f64> {
        Vector2::new(self.uniform(lo, hi), self.uniform(lo, hi))
    }
    fn unit(&mut self) -> Vector2<f64> {
        let a = self.uniform(-std::f64::consts::PI, std::f64::consts::PI);
        Vector2::new(a.cos(), a.sin())
    }
}

const POINTS: usize = 2000;
const FD_REL: f64 = 1e-6;

/// Central-difference gradient of `u` at `p` with step `h`.
fn fd_gradient(u: impl Fn(&Vector2<f64>) -> f64, p: &Vector2<f64>, h: f64) -> Vector2<f64> {
    let e = |i: usize| if i == 0 { Vector2::new(h, 0.0) } else { Vector2::new(0.0, h) };
    Vector2::new((u(&(p + e(0))) - u(&(p - e(0)))) / (2.0 * h), (u(&(p + e(1))) - u(&(p - e(1)))) / (2.0 * h))
}

/// Asserts `force == −∇u` (central differences) to `FD_REL` relative.
fn assert_minus_gradient(
    what: &str,
    force: Vector2<f64>,
    u: impl Fn(&Vector2<f64>) -> f64,
    p: &Vector2<f64>,
    h: f64,
) {
    let g = -fd_gradient(u, p, h);
    let err = (g - force).norm();
    assert!(force.norm() > 0.0, "{what}: zero force at {p:?}");
    assert!(
        err <= FD_REL * force.norm(),
        "{what} at {p:?}: analytic {force:?}, fd {g:?}, rel {}",
        err / force.norm()
    );
}

// ---------------------------------------------------------------- gradients

#[test]
fn tanh_circle_force_is_minus_gradient_of_its_potential() {
    // F = η g n is the gradient field of Φ = η/(2σ) ln(1 + e^{−2σs}), s = d − D.
    let mut rng = Rng(SplitMix64::new(0x9e37_79b9_7f4a_7c15));
    for sigma in [2.0, 0.7, 5.0] {
        let rep = TanhRepulsion { eta: 4.0, sigma };
        for _ in 0..POINTS {
            let c = rng.point(-2.0, 2.0);
            let size = rng.uniform(0.2, 1.5);
            let p = c + rng.unit() * rng.uniform(0.05, 8.0);
            let f = rep.circle_force(&p, &c, size);
            assert_minus_gradient("tanh", f, |q| rep.circle_potential(q, &c, size), &p, 1e-6);
        }
    }
}

#[test]
fn tanh_circle_jacobian_matches_finite_differences_and_is_symmetric() {
    let mut rng = Rng(SplitMix64::new(0x1234_5678_9abc_def1));
    let rep = TanhRepulsion::<f64>::default();
    let h = 1e-6;
    for _ in 0..POINTS {
        let c = rng.point(-2.0, 2.0);
        let size = rng.uniform(0.2, 1.5);
        let p = c + rng.unit() * rng.uniform(0.05, 8.0);
        let j = rep.circle_jacobian(&p, &c, size);
        let mut fd = Matrix2::zeros();
        for k in 0..2 {
            let mut e = Vector2::zeros();
            e[k] = h;
            let col =
                (rep.circle_force(&(p + e), &c, size) - rep.circle_force(&(p - e), &c, size)) / (2.0 * h);
            fd.set_column(k, &col);
        }
        let err = (fd - j).norm();
        assert!(err <= FD_REL * j.norm(), "jacobian at {p:?}: {j:?} vs {fd:?}");
        // Curl-free: the Jacobian of a gradient field is symmetric.
        assert!((j[(0, 1)] - j[(1, 0)]).abs() <= 1e-15 * j.norm());
    }
}

#[test]
fn tanh_field_force_is_minus_gradient_of_the_field_potential_away_from_the_cutoff() {
    let field = circle_field();
    let rep = TanhRepulsion::<f64>::default();
    let (r, t) = (0.2, 0.0);
    let cutoff = rep.cutoff();
    let mut rng = Rng(SplitMix64::new(0xdead_beef_cafe_f00d));
    let mut checked = 0;
    while checked < POINTS {
        let p = rng.point(-9.0, 9.0);
        // Inside no obstacle's centre neighbourhood, and no obstacle straddles the cut-off.
        let near_cutoff =
            (0..field.len()).any(|i| (field.contact(i, &p, r, t).distance - cutoff).abs() < 1e-3);
        let near_centre = (0..field.len()).any(|i| (p - field.pose_at(i, t).position).norm() < 0.05);
        if near_cutoff || near_centre {
            continue;
        }
        let f = rep.field_force(&field, &p, r, t);
        if f == Vector2::zeros() {
            continue; // beyond every obstacle's cut-off: checked in the vanishing test
        }
        assert_minus_gradient("tanh field", f, |q| rep.field_potential(&field, q, r, t), &p, 1e-6);
        checked += 1;
    }
}

#[test]
fn firas_force_is_minus_gradient_of_its_potential() {
    let mut rng = Rng(SplitMix64::new(0x0bad_f00d_1234_5678));
    for (eta, rho0) in [(0.5, 1.0), (2.0, 0.4), (1.0, 3.0)] {
        let firas = Firas { eta, rho0, rho_min: 1e-3 };
        for _ in 0..POINTS {
            let c = rng.point(-2.0, 2.0);
            let size = rng.uniform(0.2, 1.5);
            // Clearance in (0.05 ρ₀, 0.999 ρ₀): inside the influence region, off the guard.
            let rho = rng.uniform(0.05, 0.999) * rho0;
            let p = c + rng.unit() * (size + rho);
            let f = firas.circle_force(&p, &c, size);
            assert_minus_gradient("firas", f, |q| firas.circle_potential(q, &c, size), &p, 1e-7 * rho0);
        }
    }
}

#[test]
fn firas_field_force_is_minus_gradient_of_the_field_potential() {
    let field = circle_field();
    let firas = Firas::<f64>::default();
    let (r, t) = (0.2, 0.0);
    let mut rng = Rng(SplitMix64::new(0x5555_aaaa_3333_cccc));
    let mut checked = 0;
    while checked < POINTS {
        let p = rng.point(-6.0, 6.0);
        let clear: Vec<f64> = (0..field.len()).map(|i| field.contact(i, &p, r, t).distance).collect();
        // Every clearance either beyond ρ₀ or in (0.05, 0.999)·ρ₀.
        if clear.iter().any(|&c| c < 0.05 || (c > 0.999 && c < 1.001)) || clear.iter().all(|&c| c > 1.0) {
            continue;
        }
        let f = firas.field_force(&field, &p, r, t);
        assert_minus_gradient("firas field", f, |q| firas.field_potential(&field, q, r, t), &p, 1e-7);
        checked += 1;
    }
}

#[test]
fn ellipse_force_is_minus_gradient_of_its_potential() {
    let mut rng = Rng(SplitMix64::new(0x7777_1111_2222_9999));
    for rep in [
        EllipseRepulsion::<f64>::default(),
        EllipseRepulsion { a: 9.0, b: 0.5, eta: 2.0, rho0: 1.0, rho_min: 1e-3 },
        EllipseRepulsion { a: 1.0, b: 1.0, eta: 0.1, rho0: 0.7, rho_min: 1e-3 },
    ] {
        for _ in 0..POINTS {
            let m = rep.matrix(rng.uniform(-4.0, 4.0));
            let p_o = rng.point(-3.0, 3.0);
            // ρ* in (0.05, 0.999)·ρ₀ along a random ray.
            let u = rng.unit();
            let target = rng.uniform(0.05, 0.999) * rep.rho0;
            let p = p_o + u * (target / ellipse_distance(&m, &u, &Vector2::zeros()));
            assert!((rep.guarded_distance(&m, &p, &p_o) - target).abs() < 1e-12);
            let f = rep.force(&m, &p, &p_o);
            let h = 1e-7 * target / rep.a.max(rep.b).sqrt();
            assert_minus_gradient("ellipse", f, |q| rep.potential(&m, q, &p_o), &p, h);
        }
    }
}

#[test]
fn attractive_and_total_forces_are_minus_gradients() {
    let mut rng = Rng(SplitMix64::new(0x4242_4242_4242_4242));
    let well = AttractiveWell { xi: 1.3 };
    let rep = EllipseRepulsion::<f64>::default();
    for _ in 0..POINTS {
        let goal = rng.point(-3.0, 3.0);
        let p = rng.point(-3.0, 3.0);
        assert_minus_gradient("attractive", well.force(&p, &goal), |q| well.potential(q, &goal), &p, 1e-5);
        // Total: an obstacle with the point inside its ellipse (off the guard and the boundary).
        let m = rep.matrix(rng.uniform(-3.0, 3.0));
        let u = rng.unit();
        let p_o = p - u * (rng.uniform(0.05, 0.999) / ellipse_distance(&m, &u, &Vector2::zeros()));
        let f = total_force(&well, &rep, &m, &p, &goal, &p_o);
        assert_eq!(f, well.force(&p, &goal) + rep.force(&m, &p, &p_o));
        assert_minus_gradient("total", f, |q| total_potential(&well, &rep, &m, q, &goal, &p_o), &p, 1e-7);
    }
}

// ---------------------------------------------------------------- influence region

#[test]
fn firas_vanishes_beyond_rho0_and_is_continuous_there() {
    let firas = Firas::<f64>::default();
    let c = Vector2::new(0.5, -0.5);
    let size = 0.6;
    let mut rng = Rng(SplitMix64::new(0x1111_2222_3333_4444));
    for _ in 0..POINTS {
        let u = rng.unit();
        let beyond = c + u * (size + firas.rho0 * (1.0 + rng.uniform(1e-12, 3.0)));
        assert_eq!(firas.circle_potential(&beyond, &c, size), 0.0);
        assert_eq!(firas.circle_force(&beyond, &c, size), Vector2::zeros());
        // Approaching ρ₀ from inside: U = O(δ²), |F| = O(δ), with the exact leading terms
        // U ≈ ½η δ²/ρ₀⁴ and |F| ≈ η δ/ρ₀⁴ for ρ = ρ₀ − δ.
        for delta in [1e-3, 1e-5, 1e-7] {
            let p = c + u * (size + firas.rho0 - delta);
            let (uu, f) = (firas.circle_potential(&p, &c, size), firas.circle_force(&p, &c, size).norm());
            assert!(uu > 0.0 && f > 0.0);
            assert!((uu / (0.5 * firas.eta * delta * delta) - 1.0).abs() < 5.0 * delta, "U at δ = {delta}");
            assert!((f / (firas.eta * delta) - 1.0).abs() < 5.0 * delta, "|F| at δ = {delta}");
        }
    }
    // The field sum, too.
    let field = circle_field();
    let p = Vector2::new(30.0, 30.0);
    assert_eq!(firas.field_force(&field, &p, 0.2, 0.0), Vector2::zeros());
    assert_eq!(firas.field_potential(&field, &p, 0.2, 0.0), 0.0);
}

#[test]
fn ellipse_repulsion_vanishes_beyond_rho_star_one_and_is_continuous_there() {
    let rep = EllipseRepulsion::<f64>::default();
    let mut rng = Rng(SplitMix64::new(0x2468_ace0_1357_9bdf));
    for _ in 0..POINTS {
        let m = rep.matrix(rng.uniform(-4.0, 4.0));
        let p_o = rng.point(-2.0, 2.0);
        let u = rng.unit();
        let unit = 1.0 / ellipse_distance(&m, &u, &Vector2::zeros()); // ρ_E = 1 along u
        let beyond = p_o + u * unit * (1.0 + rng.uniform(1e-9, 3.0));
        assert_eq!(rep.potential(&m, &beyond, &p_o), 0.0);
        assert_eq!(rep.force(&m, &beyond, &p_o), Vector2::zeros());
        let mut last = f64::INFINITY;
        for delta in [1e-2, 1e-4, 1e-6] {
            let p = p_o + u * unit * (1.0 - delta);
            let pr = rep.potential(&m, &p, &p_o);
            let f = rep.force(&m, &p, &p_o).norm();
            // P_r ≈ ½η δ², |∇P_r| ≈ η δ |∇ρ| with |∇ρ| ≤ √max(a, b).
            assert!((pr / (0.5 * rep.eta * delta * delta) - 1.0).abs() < 5.0 * delta, "P_r at δ = {delta}");
            // |F| = η (δ/ρ) |M x|/ρ³ with |M x| ≤ √λ_max ρ, ρ = 1 − δ.
            let bound = rep.eta * delta * rep.a.max(rep.b).sqrt() / (1.0 - delta).powi(3);
            assert!(f > 0.0 && f <= bound * (1.0 + 1e-9), "|F| at δ = {delta}");
            assert!(f < last);
            last = f;
        }
    }
}

#[test]
fn tanh_field_falls_below_the_fraction_beyond_the_cutoff_and_is_continuous_across_it() {
    let rep = TanhRepulsion::<f64>::default();
    let sc = rep.cutoff();
    assert!((sc - (1e12f64).ln() / 4.0).abs() < 1e-12); // 6.9 m at σ = 2
    let c = Vector2::new(1.0, 2.0);
    let size = 0.8;
    let mut rng = Rng(SplitMix64::new(0x0f0f_0f0f_f0f0_f0f0));
    for _ in 0..POINTS {
        let u = rng.unit();
        let p = c + u * (size + sc * (1.0 + rng.uniform(0.0, 2.0)));
        let f = rep.circle_force(&p, &c, size).norm();
        assert!(f > 0.0 && f < TANH_CUTOFF_FRACTION * rep.eta);
        assert!(rep.circle_potential(&p, &c, size) < TANH_CUTOFF_FRACTION * rep.eta / (2.0 * rep.sigma));
    }
    // Field of one circle (radius 0.6, robot 0.2 → D = 0.8): exactly zero beyond the cut-off,
    // the per-obstacle value just inside it, and the jump across it below 10⁻¹² η.
    let field = ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 0.6 }, [1.0, 2.0])]).unwrap();
    let u = Vector2::new(0.6, 0.8);
    let outside = c + u * (size + sc + 1e-9);
    let inside = c + u * (size + sc - 1e-9);
    assert_eq!(rep.field_force(&field, &outside, 0.2, 0.0), Vector2::zeros());
    assert_eq!(rep.field_potential(&field, &outside, 0.2, 0.0), 0.0);
    let f_in = rep.field_force(&field, &inside, 0.2, 0.0);
    assert!((f_in - rep.circle_force(&inside, &c, size)).norm() < 1e-24);
    // Just inside, |F| is at the threshold: the jump to zero is at most 10⁻¹² η.
    assert!(f_in.norm() > 0.0 && f_in.norm() <= TANH_CUTOFF_FRACTION * rep.eta * (1.0 + 1e-6));
}

// ---------------------------------------------------------------- spec properties

#[test]
fn tanh_repulsion_has_the_properties_of_t16() {
    let mut rng = Rng(SplitMix64::new(0xabcd_ef01_2345_6789));
    for (eta, sigma) in [(4.0, 2.0), (1.0, 0.5), (10.0, 8.0)] {
        let rep = TanhRepulsion { eta, sigma };
        for _ in 0..POINTS {
            let c = rng.point(-3.0, 3.0);
            let size = rng.uniform(0.1, 2.0);
            let u = rng.unit();
            let d = rng.uniform(1e-3, size + 20.0 / sigma);
            let p = c + u * d;
            let f = rep.circle_force(&p, &c, size);
            assert!(f.norm() <= eta, "|F| ≤ η");
            assert!(f.dot(&(p - c)) > 0.0, "F points away at d = {d}, D = {size}");
            // |F| = η/2 on the boundary.
            let on = c + u * size;
            assert!((rep.circle_force(&on, &c, size).norm() - 0.5 * eta).abs() <= 1e-14 * eta);
            // Far: |F| < 10⁻³ η once d − D > 4/σ.
            let far = c + u * (size + 4.0 / sigma * (1.0 + 1e-9) + rng.uniform(0.0, 3.0));
            assert!(rep.circle_force(&far, &c, size).norm() < 1e-3 * eta);
            // |F| ≈ η e^{−2σs} far away.
            let s = 3.0 / sigma;
            let far = c + u * (size + s);
            let approx = eta * (-2.0 * sigma * s).exp();
            assert!((rep.circle_force(&far, &c, size).norm() / approx - 1.0).abs() < 3e-3);
        }
    }
}

#[test]
fn tanh_force_is_continuous_with_the_lipschitz_bound_of_its_jacobian() {
    // ‖∂F/∂p‖₂ = η max(|g'(s)|, g(s)/d) ≤ η max(σ/2, 1/d): steps of 10⁻³ change F by at most that.
    let rep = TanhRepulsion::<f64>::default();
    let mut rng = Rng(SplitMix64::new(0x1357_2468_9bdf_ace0));
    for _ in 0..20 * POINTS {
        let c = rng.point(-2.0, 2.0);
        let size = rng.uniform(0.2, 1.5);
        let p = c + rng.unit() * rng.uniform(0.1, 6.0);
        let step = rng.unit() * rng.uniform(0.0, 1e-3);
        let q = p + step;
        let d_min = (p - c).norm().min((q - c).norm()) - 1e-3;
        let bound = rep.eta * (rep.sigma / 2.0).max(1.0 / d_min) * step.norm();
        let jump = (rep.circle_force(&q, &c, size) - rep.circle_force(&p, &c, size)).norm();
        assert!(jump <= bound * (1.0 + 1e-9) + 1e-15, "jump {jump} > {bound}");
    }
}

#[test]
fn ellipse_repulsion_points_away_in_the_m_metric() {
    let mut rng = Rng(SplitMix64::new(0xfeed_face_dead_beef));
    for rep in
        [EllipseRepulsion::<f64>::default(), EllipseRepulsion { a: 25.0, b: 0.3, ..Default::default() }]
    {
        for _ in 0..POINTS {
            let m = rep.matrix(rng.uniform(-4.0, 4.0));
            let p_o = rng.point(-2.0, 2.0);
            let p = p_o + rng.point(-1.5, 1.5);
            let f = rep.force(&m, &p, &p_o);
            let outward = f.dot(&(p - p_o));
            assert!(outward >= 0.0);
            let rho = rep.guarded_distance(&m, &p, &p_o);
            if rho < rep.rho0 {
                // Strictly outward inside, with the closed form η(1/ρ* − 1/ρ₀) ρ_E²/ρ*³.
                assert!(outward > 0.0);
                let rho_e = ellipse_distance(&m, &p, &p_o);
                let expected = rep.eta * (1.0 / rho - 1.0 / rep.rho0) * rho_e * rho_e / rho.powi(3);
                assert!((outward - expected).abs() <= 1e-12 * expected);
            }
        }
    }
}

#[test]
fn guidance_equilibrium_distances_of_spherical_section_5() {
    // A reference through the obstacle centre: the robot settles where d = η g(d − D).
    let rep = TanhRepulsion::<f64>::default(); // η = 4, σ = 2
    for (size, expected) in [(0.5, 0.83), (1.0, 1.21), (1.2, 1.37)] {
        let residual = |d: f64| d - rep.eta * rep.gain(d - size);
        let (mut lo, mut hi) = (0.0, rep.eta);
        assert!(residual(lo) < 0.0 && residual(hi) > 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if residual(mid) < 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        let d = 0.5 * (lo + hi);
        assert!((d - expected).abs() < 0.01, "D = {size}: d* = {d}, spec {expected}");
        // The same point through the vector law: the tracked point r + F sits at distance d*.
        let c = Vector2::new(0.3, -0.2);
        let p = c + Vector2::new(0.6, -0.8) * d;
        let target = modified_error(&(c - p), &rep.circle_force(&p, &c, size));
        assert!(target.norm() < 1e-9, "equilibrium of ē = r − p + F");
    }
}

#[test]
fn field_force_equals_the_brute_force_sum_over_circles() {
    let field = circle_field();
    let circles = circle_list();
    let rep = TanhRepulsion::<f64>::default();
    let firas = Firas::<f64>::default();
    let r = 0.2;
    let cutoff = rep.cutoff();
    let mut rng = Rng(SplitMix64::new(0xc0ff_ee00_c0ff_ee00));
    for k in 0..POINTS {
        let t = 0.01 * k as f64;
        let p = rng.point(-9.0, 9.0);
        let at_t: Vec<(Vector2<f64>, f64)> =
            circles.iter().map(|(c, v, radius)| (c + v * t, radius + r)).collect();
        // Against the per-obstacle formula over the obstacles within the cut-off.
        let mut tanh_within = Vector2::zeros();
        let mut firas_sum = Vector2::zeros();
        for (c, size) in &at_t {
            if (p - c).norm() - size <= cutoff {
                tanh_within += rep.circle_force(&p, c, *size);
            }
            firas_sum += firas.circle_force(&p, c, *size);
        }
        let f = rep.field_force(&field, &p, r, t);
        assert!((f - tanh_within).norm() <= 1e-12, "tanh at {p:?}, t = {t}: {f:?} vs {tanh_within:?}");
        assert!(
            (firas.field_force(&field, &p, r, t) - firas_sum).norm() <= 1e-12 * firas_sum.norm().max(1.0)
        );
        // And the cut-off costs less than 10⁻¹² η per obstacle against the full sum.
        let all = rep.circles_force(&p, &at_t);
        assert!((f - all).norm() <= circles.len() as f64 * TANH_CUTOFF_FRACTION * rep.eta);
    }
}

#[test]
fn f32_instances_of_the_generic_formulas_run() {
    let rep = TanhRepulsion::<f32>::default();
    rep.validate().unwrap();
    let (c, p) = (Vector2::new(0.0f32, 0.0), Vector2::new(1.2f32, 0.5));
    let f = rep.circle_force(&p, &c, 1.0);
    let f64_ = TanhRepulsion::<f64>::default().circle_force(&Vector2::new(1.2, 0.5), &Vector2::zeros(), 1.0);
    assert!((f[0] as f64 - f64_[0]).abs() < 1e-6 && (f[1] as f64 - f64_[1]).abs() < 1e-6);
    assert!(rep.circle_jacobian(&p, &c, 1.0).iter().all(|x| x.is_finite()));
    assert!(rep.circle_potential(&p, &c, 1.0) > 0.0 && rep.cutoff() > 6.0);
    assert!(rep.circles_force(&p, &[(c, 1.0f32)]) == f);

    let firas = Firas::<f32>::default();
    firas.validate().unwrap();
    assert!(firas.circle_force(&Vector2::new(1.5f32, 0.0), &c, 1.0)[0] > 0.0);
    assert!(firas.circle_potential(&Vector2::new(1.5f32, 0.0), &c, 1.0) > 0.0);

    let ell = EllipseRepulsion::<f32>::default();
    ell.validate().unwrap();
    let m = ell.matrix(0.4f32);
    assert!((m - ellipse_matrix(1.5625f32, 4.0, 0.4)).norm() == 0.0);
    let po = Vector2::new(0.3f32, 0.1);
    assert!(ell.force(&m, &c, &po).dot(&(c - po)) > 0.0);
    assert!(ell.potential(&m, &c, &po) > 0.0);
    assert!(ell.detect(&Vector2::new(0.5f32, 0.0), &c, 0.0));

    let well = AttractiveWell::<f32>::default();
    let f = total_force(&well, &ell, &m, &c, &Vector2::new(2.0f32, 0.0), &po);
    assert!(f.iter().all(|x| x.is_finite()));
    assert!(total_potential(&well, &ell, &m, &c, &Vector2::new(2.0f32, 0.0), &po) > 0.0);
    let th: f32 = steering_direction(&f, 0.0);
    assert!(th.is_finite());
    assert_eq!(modified_error(&Vector2::new(1.0f32, 2.0), &Vector2::new(0.5, -1.0)), Vector2::new(1.5, 1.0));
}

#[test]
fn bad_settings_are_typed_errors_naming_the_field() {
    let invalid = |r: nonholo::error::Result<()>| match r {
        Err(Error::InvalidParameter { field, .. }) => field,
        other => panic!("expected InvalidParameter, got {other:?}"),
    };
    let non_finite = |r: nonholo::error::Result<()>| match r {
        Err(Error::NonFinite { field }) => field,
        other => panic!("expected NonFinite, got {other:?}"),
    };
    let tanh = TanhRepulsion::<f64>::default();
    assert!(tanh.validate().is_ok());
    assert!(TanhRepulsion { eta: 0.0, ..tanh }.validate().is_ok()); // η = 0 switches it off
    assert_eq!(invalid(TanhRepulsion { sigma: 0.0, ..tanh }.validate()), "sigma");
    assert_eq!(invalid(TanhRepulsion { sigma: -1.0, ..tanh }.validate()), "sigma");
    assert_eq!(invalid(TanhRepulsion { eta: -0.1, ..tanh }.validate()), "eta");
    assert_eq!(non_finite(TanhRepulsion { eta: f64::NAN, ..tanh }.validate()), "eta");
    assert_eq!(non_finite(TanhRepulsion { sigma: f64::INFINITY, ..tanh }.validate()), "sigma");

    let firas = Firas::<f64>::default();
    assert!(firas.validate().is_ok());
    assert_eq!(invalid(Firas { eta: -1.0, ..firas }.validate()), "eta");
    assert_eq!(invalid(Firas { rho0: 0.0, ..firas }.validate()), "rho0");
    assert_eq!(invalid(Firas { rho0: -2.0, ..firas }.validate()), "rho0");
    assert_eq!(invalid(Firas { rho_min: 0.0, ..firas }.validate()), "rho_min");
    assert_eq!(invalid(Firas { rho_min: 2.0, ..firas }.validate()), "rho_min");
    assert_eq!(non_finite(Firas { rho0: f64::NAN, ..firas }.validate()), "rho0");
    assert_eq!(non_finite(Firas { eta: f64::NAN, ..firas }.validate()), "eta");

    let ell = EllipseRepulsion::<f64>::default();
    assert!(ell.validate().is_ok());
    assert_eq!(invalid(EllipseRepulsion { a: 0.0, ..ell }.validate()), "a");
    assert_eq!(invalid(EllipseRepulsion { b: -4.0, ..ell }.validate()), "b");
    assert_eq!(invalid(EllipseRepulsion { eta: -0.5, ..ell }.validate()), "eta");
    assert_eq!(invalid(EllipseRepulsion { rho0: 0.0, ..ell }.validate()), "rho0");
    assert_eq!(invalid(EllipseRepulsion { rho_min: 1.5, ..ell }.validate()), "rho_min");
    assert_eq!(non_finite(EllipseRepulsion { a: f64::NAN, ..ell }.validate()), "a");
    assert_eq!(non_finite(EllipseRepulsion { b: f64::NAN, ..ell }.validate()), "b");
    assert_eq!(non_finite(EllipseRepulsion { rho_min: f64::NAN, ..ell }.validate()), "rho_min");

    assert!(AttractiveWell::<f64>::default().validate().is_ok());
    assert_eq!(invalid(AttractiveWell { xi: -1.0 }.validate()), "xi");
    assert_eq!(non_finite(AttractiveWell { xi: f64::NAN }.validate()), "xi");
}

#[test]
fn ellipse_matrix_and_detection_follow_mpc_apf_section_4() {
    let mut rng = Rng(SplitMix64::new(0x2718_2818_2845_9045));
    for _ in 0..POINTS {
        let (a, b, phi) = (rng.uniform(0.1, 10.0), rng.uniform(0.1, 10.0), rng.uniform(-4.0, 4.0));
        let m = ellipse_matrix(a, b, phi);
        assert_eq!(m[(0, 1)], m[(1, 0)]);
        // Eigenvalue a along (cos φ, sin φ), b across.
        let (u, w) = (Vector2::new(phi.cos(), phi.sin()), Vector2::new(-phi.sin(), phi.cos()));
        assert!((m * u - u * a).norm() <= 1e-14 * a.max(b));
        assert!((m * w - w * b).norm() <= 1e-14 * a.max(b));
        // ρ_E = 1 at c ± R(φ)(1/√a, 0) and c ± R(φ)(0, 1/√b).
        let c = rng.point(-3.0, 3.0);
        for p in [c + u / a.sqrt(), c - u / a.sqrt(), c + w / b.sqrt(), c - w / b.sqrt()] {
            assert!((ellipse_distance(&m, &p, &c) - 1.0).abs() < 1e-13);
        }
    }
    // Detection: inside the heading-aligned ellipse and ahead; never behind.
    let rep = EllipseRepulsion::<f64>::default(); // 0.8 m ahead, 0.5 m sideways
    for _ in 0..POINTS {
        let p = rng.point(-3.0, 3.0);
        let theta = rng.uniform(-3.0, 3.0);
        let (u, w) = (Vector2::new(theta.cos(), theta.sin()), Vector2::new(-theta.sin(), theta.cos()));
        let (along, across) = (rng.uniform(-1.2, 1.2), rng.uniform(-0.8, 0.8));
        let p_o = p + u * along + w * across;
        let inside = (along / 0.8).powi(2) + (across / 0.5).powi(2) <= 1.0;
        assert_eq!(rep.detect(&p_o, &p, theta), inside && along > 0.0, "along {along}, across {across}");
    }
}

// ---------------------------------------------------------------- helpers of §5.3 and Eq. 37

#[test]
fn steering_direction_is_atan2_and_keeps_the_previous_heading_when_degenerate() {
    let mut rng = Rng(SplitMix64::new(0x3141_5926_5358_9793));
    for _ in 0..POINTS {
        let f = rng.point(-2.0, 2.0);
        assert_eq!(steering_direction(&f, 9.0), f[1].atan2(f[0]));
    }
    assert_eq!(steering_direction(&Vector2::new(-1.0, -0.0), 0.0), std::f64::consts::PI); // (−π, π]
    assert_eq!(steering_direction(&Vector2::new(3e-10, -3e-10), 0.25), 0.25);
    assert_eq!(steering_direction(&Vector2::zeros(), -1.0), -1.0);
    // At the goal with no obstacle nearby the total force vanishes: keep the heading.
    let (well, rep) = (AttractiveWell::<f64>::default(), EllipseRepulsion::<f64>::default());
    let g = Vector2::new(1.0, 1.0);
    let f = total_force(&well, &rep, &rep.matrix(0.0), &g, &g, &Vector2::new(5.0, 5.0));
    assert_eq!(steering_direction(&f, 0.7), 0.7);
}

#[test]
fn modified_error_shifts_the_error_by_the_field() {
    let rep = TanhRepulsion::<f64>::default();
    let (r, p, c) = (Vector2::new(1.0, 0.0), Vector2::new(0.0, 0.5), Vector2::new(0.0, 0.0));
    let f = rep.circle_force(&p, &c, 1.0);
    let e_bar = modified_error(&(r - p), &f);
    assert_eq!(e_bar, Vector2::new(r[0] - p[0] + f[0], r[1] - p[1] + f[1]));
}

// ---------------------------------------------------------------- fixtures

/// Circles `(centre at t = 0, velocity, radius)`: six static ones and two moving.
fn circle_list() -> Vec<(Vector2<f64>, Vector2<f64>, f64)> {
    let z = Vector2::zeros();
    vec![
        (Vector2::new(-3.0, -2.0), z, 0.8),
        (Vector2::new(2.5, -1.0), z, 1.0),
        (Vector2::new(0.0, 3.0), z, 0.5),
        (Vector2::new(4.0, 4.0), z, 1.2),
        (Vector2::new(-4.5, 3.5), z, 0.6),
        (Vector2::new(0.5, 0.2), z, 0.4),
        (Vector2::new(-1.0, 0.0), Vector2::new(0.3, 0.1), 0.5),
        (Vector2::new(3.0, 2.0), Vector2::new(-0.2, 0.25), 0.7),
    ]
}

fn circle_field() -> ObstacleField {
    let obstacles = circle_list()
        .into_iter()
        .map(|(c, v, radius)| {
            let shape = Shape::Circle { radius };
            if v == Vector2::zeros() {
                Obstacle::fixed(shape, [c[0], c[1]])
            } else {
                Obstacle {
                    shape,
                    motion: Motion::ConstantVelocity {
                        origin: [c[0], c[1]],
                        velocity: [v[0], v[1]],
                        t0: 0.0,
                        angle: 0.0,
                    },
                }
            }
        })
        .collect();
    ObstacleField::new(obstacles).unwrap()
}
