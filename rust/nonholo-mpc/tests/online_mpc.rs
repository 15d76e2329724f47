//! Online linear MPC (spec `mpc-apf.md` §8–§9, §11.2–§11.3) against independent computations:
//! the condensed closed form of §9.2, an independent exact box-QP solver (projected
//! Gauss–Seidel, itself checked by enumerating active sets), the spec's reference numbers
//! (§10.3, §14, §15 item 12), and closed loops on the exact-arc unicycle plant.

use nonholo::control::{Context, ControlStatus, Controller};
use nonholo::math::SplitMix64;
use nonholo::math::{Vector2, Vector3};
use nonholo::models::Unicycle;
use nonholo::reference::{Circle, Lemniscate, RefSample, Reference};
use nonholo_mpc::condensed::{CondensedQp, MpcWeights};
use nonholo_mpc::error_model::{discretize, tracking_error, Discretization};
use nonholo_mpc::linalg::{DMatrix, DVector};
use nonholo_mpc::online::{
    InputBounds, LinearMpc, Linearization, MpcSettings, SolveMethod, MODE_FALLBACK, MODE_POLISHED, MODE_QP,
};
use nonholo_mpc::qp::{Formulation, QpStatus};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

// ---------------------------------------------------------------------------------------------
// Allocation counter (per thread, so parallel tests do not disturb each other).

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        bump();
        System.alloc(l)
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        bump();
        System.alloc_zeroed(l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        bump();
        System.realloc(p, l, n)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

// ---------------------------------------------------------------------------------------------
// Helpers.

const T: f64 = 0.02;

/// The spec's reference circle (§3): `q_r(t) = (1.5 sin 0.3t, 1.5 cos 0.3t, −0.3t)`.
fn spec_circle() -> Circle<f64> {
    Circle::new(1.5, -0.3, [0.0, 0.0], core::f64::consts::FRAC_PI_2).unwrap()
}

fn mpc(formulation: Formulation) -> LinearMpc {
    LinearMpc::new(MpcSettings { formulation, ..MpcSettings::default() }).unwrap()
}

/// Uniforms from the crate's one generator (`SplitMix64`), seeded.
struct Rng(SplitMix64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0.uniform()
    }
    /// A point of the spec's parameter box 𝒳 = [±1.5, ±1.5, ±π/2] (§10.1).
    fn in_box(&mut self) -> Vector3<f64> {
        let h = [1.5, 1.5, core::f64::consts::FRAC_PI_2];
        Vector3::from_fn(|i, _| (2.0 * self.uniform() - 1.0) * h[i])
    }
}

/// The condensed QP of `condensed.rs` for the spec's model (independent of the online code).
fn spec_condensed(horizon: usize) -> CondensedQp {
    let (a, b) = discretize(0.45, -0.3, T, Discretization::Euler);
    CondensedQp::new(&a, &b, &MpcWeights { horizon, ..MpcWeights::default() }).unwrap()
}

/// Exact box QP `min ½UᵀHU + xᵀFU, lo ≤ U ≤ hi`, independent of the crate's solver: projected
/// Gauss–Seidel (which clamps variables exactly onto their bounds) until the set of clamped
/// variables settles, then an exact solve of the free variables (nalgebra Cholesky), accepted
/// once it passes the KKT check (free variables inside the box, gradient signs on the clamped).
fn box_qp_gauss_seidel(qp: &CondensedQp, x: &Vector3<f64>, lo: &[f64], hi: &[f64]) -> Vec<f64> {
    let n = qp.h.nrows();
    let c = qp.f.transpose() * DVector::from_column_slice(x.as_slice());
    let mut u = vec![0.0; n];
    for round in 0..1000 {
        for _ in 0..20 {
            for i in 0..n {
                let g: f64 = (0..n).map(|j| qp.h[(i, j)] * u[j]).sum::<f64>() + c[i];
                u[i] = (u[i] - g / qp.h[(i, i)]).clamp(lo[i], hi[i]);
            }
        }
        let free: Vec<usize> = (0..n).filter(|&i| u[i] != lo[i] && u[i] != hi[i]).collect();
        let mut v = DVector::from_column_slice(&u);
        if !free.is_empty() {
            let hff = DMatrix::from_fn(free.len(), free.len(), |a, b| qp.h[(free[a], free[b])]);
            let rhs = DVector::from_fn(free.len(), |a, _| {
                let i = free[a];
                -c[i] - (0..n).filter(|j| !free.contains(j)).map(|j| qp.h[(i, j)] * u[j]).sum::<f64>()
            });
            let vf = hff.cholesky().unwrap().solve(&rhs);
            for (a, &i) in free.iter().enumerate() {
                v[i] = vf[a];
            }
        }
        let g = &qp.h * &v + &c;
        let ok = (0..n).all(|i| {
            if free.contains(&i) {
                v[i] >= lo[i] - 1e-13 && v[i] <= hi[i] + 1e-13
            } else if u[i] == lo[i] {
                g[i] >= -1e-13
            } else {
                g[i] <= 1e-13
            }
        });
        if ok {
            return v.iter().copied().collect();
        }
        assert!(round < 999, "Gauss–Seidel oracle did not settle");
    }
    unreachable!()
}

fn spec_box(horizon: usize) -> (Vec<f64>, Vec<f64>) {
    let w = MpcWeights::default();
    let lo = (0..horizon).flat_map(|_| w.u_min).collect();
    let hi = (0..horizon).flat_map(|_| w.u_max).collect();
    (lo, hi)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

struct Step {
    t: f64,
    q: Vector3<f64>,
    u: Vector2<f64>,
    status: ControlStatus,
    mode: u8,
    plan: Vec<f64>,
}

/// Closed loop with the exact-arc plant (§2): the controller is called every `T`.
fn closed_loop(c: &mut LinearMpc, r: &dyn Reference<f64>, q0: Vector3<f64>, steps: usize) -> Vec<Step> {
    let mut q = q0;
    let mut out = Vec::with_capacity(steps + 1);
    for k in 0..steps {
        let t = k as f64 * T;
        let cmd = c.control(&Context::new(t, &q, r).with_dt(T)).unwrap();
        out.push(Step {
            t,
            q,
            u: cmd.u,
            status: cmd.status,
            mode: c.mode(),
            plan: c.last_solution().u.clone(),
        });
        q = Unicycle::arc_step(&q, &cmd.u, T);
    }
    out.push(Step {
        t: steps as f64 * T,
        q,
        u: Vector2::zeros(),
        status: ControlStatus::Ok,
        mode: 0,
        plan: Vec::new(),
    });
    out
}

fn pose(r: &dyn Reference<f64>, t: f64) -> Vector3<f64> {
    let s = r.sample(t);
    Vector3::new(s.pos[0], s.pos[1], s.heading())
}

fn exy(r: &dyn Reference<f64>, s: &Step) -> f64 {
    let e = tracking_error(&s.q, &pose(r, s.t));
    (e[0] * e[0] + e[1] * e[1]).sqrt()
}

// ---------------------------------------------------------------------------------------------
// The independent oracle is itself exact: enumeration of all 3^4 active sets for N = 2.

#[test]
fn gauss_seidel_oracle_equals_active_set_enumeration_for_n2() {
    let qp = spec_condensed(2);
    let (lo, hi) = spec_box(2);
    let mut rng = Rng(SplitMix64::new(7));
    let mut constrained = 0;
    for _ in 0..200 {
        let x = rng.in_box() * 2.0;
        let gs = box_qp_gauss_seidel(&qp, &x, &lo, &hi);
        let c = qp.f.transpose() * DVector::from_column_slice(x.as_slice());
        let mut found = Vec::new();
        for code in 0..81usize {
            // Per variable: 0 free, 1 at lower, 2 at upper.
            let state: Vec<usize> = (0..4).map(|i| (code / 3usize.pow(i as u32)) % 3).collect();
            let free: Vec<usize> = (0..4).filter(|&i| state[i] == 0).collect();
            let mut u = DVector::from_fn(4, |i, _| match state[i] {
                1 => lo[i],
                2 => hi[i],
                _ => 0.0,
            });
            if !free.is_empty() {
                let hff = DMatrix::from_fn(free.len(), free.len(), |a, b| qp.h[(free[a], free[b])]);
                let rhs = DVector::from_fn(free.len(), |a, _| {
                    -c[free[a]]
                        - (0..4).filter(|j| state[*j] != 0).map(|j| qp.h[(free[a], j)] * u[j]).sum::<f64>()
                });
                let uf = hff.cholesky().unwrap().solve(&rhs);
                for (a, &i) in free.iter().enumerate() {
                    u[i] = uf[a];
                }
            }
            let g = &qp.h * &u + &c;
            let kkt = (0..4).all(|i| match state[i] {
                0 => u[i] >= lo[i] - 1e-12 && u[i] <= hi[i] + 1e-12,
                1 => g[i] >= -1e-12,
                _ => g[i] <= 1e-12,
            });
            if kkt {
                found.push(u);
            }
        }
        assert!(!found.is_empty());
        for u in &found {
            assert!(max_abs_diff(u.as_slice(), &gs) < 1e-13, "{u} vs {gs:?}");
        }
        constrained += usize::from(gs.iter().zip(&lo).zip(&hi).any(|((u, l), h)| u == l || u == h));
    }
    assert!(constrained > 50, "the sample must exercise active bounds ({constrained})");
}

// ---------------------------------------------------------------------------------------------
// §9.2 / §10.3: the unconstrained law.

#[test]
fn unconstrained_solution_equals_the_condensed_closed_form_and_the_spec_gain() {
    let qp = spec_condensed(10);
    let k_full = -qp.h.clone().cholesky().unwrap().solve(&qp.f.transpose()); // 20 × 3
    let f_empty = [[-0.54029, -0.07976, -0.00821], [-0.00843, -0.16236, -0.38150]];
    for i in 0..2 {
        for j in 0..3 {
            assert!((k_full[(i, j)] - f_empty[i][j]).abs() < 1e-4, "K[{i},{j}] = {}", k_full[(i, j)]);
        }
    }
    for formulation in [Formulation::Condensed, Formulation::Sparse] {
        let mut m = mpc(formulation);
        let mut rng = Rng(SplitMix64::new(11));
        for _ in 0..50 {
            // Small errors: every bound inactive (CR_∅ contains the origin).
            let x = rng.in_box() * 0.1;
            let s = m.solve(&x).clone();
            assert_eq!(s.status, QpStatus::Solved);
            assert!(s.polished && s.active.is_empty());
            let want = &k_full * DVector::from_column_slice(x.as_slice());
            assert!(max_abs_diff(&s.u, want.as_slice()) < 1e-9, "{formulation:?}");
            // The cost equals the condensed module's cost of the same U.
            let j = qp.cost(&DVector::from_column_slice(x.as_slice()), &DVector::from_column_slice(&s.u));
            assert!((s.cost - j).abs() < 1e-12 * (1.0 + j));
        }
        // The gain read off the online MPC (columns = answers to small unit errors).
        for j in 0..3 {
            let mut x = Vector3::zeros();
            x[j] = 1e-3;
            let u = m.solve(&x).first();
            for i in 0..2 {
                assert!((u[i] / 1e-3 - f_empty[i][j]).abs() < 1e-4);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// §15 item 12 and §10.3: the law at e(0) = (0.3, 0.3, 0).

#[test]
fn initial_error_of_the_spec_gives_the_spec_input_and_active_set() {
    for formulation in [Formulation::Condensed, Formulation::Sparse] {
        let mut m = mpc(formulation);
        let s = m.solve(&Vector3::new(0.3, 0.3, 0.0)).clone();
        assert!(s.polished);
        assert!((s.u[0] + 0.15).abs() < 1e-5 && (s.u[1] + 0.05125).abs() < 1e-5, "u0 = {:?}", s.first());
        // 𝒜 = {20, 22, 24, 26}: u₁ at its lower bound for steps 0–3.
        assert_eq!(s.active, vec![20, 22, 24, 26]);
        // Through the controller at t = 0 from q(0) = (−0.3, 1.2, 0): v = 0.6, ω = −0.24875.
        let mut m = mpc(formulation);
        let r = spec_circle();
        let q0 = Vector3::new(-0.3, 1.2, 0.0);
        let cmd = m.control(&Context::new(0.0, &q0, &r).with_dt(T)).unwrap();
        assert!((cmd.u[0] - 0.6).abs() < 1e-5 && (cmd.u[1] + 0.24875).abs() < 1e-5, "{:?}", cmd.u);
        assert_eq!(cmd.status, ControlStatus::Saturated);
        assert_eq!(m.mode(), MODE_POLISHED);
    }
}

// ---------------------------------------------------------------------------------------------
// Polish: exact against the independent solver over 𝒳; condensed == sparse.

#[test]
fn polished_answers_equal_the_independent_box_qp_solution_over_the_parameter_box() {
    let qp = spec_condensed(10);
    let (lo, hi) = spec_box(10);
    let mut cond = mpc(Formulation::Condensed);
    let mut sparse = mpc(Formulation::Sparse);
    // clarabel alone (no exact step), unpolished.
    let mut raw =
        LinearMpc::new(MpcSettings { polish: false, active_set: false, ..MpcSettings::default() }).unwrap();
    let mut rng = Rng(SplitMix64::new(2024));
    let (mut worst, mut worst_cs, mut worst_raw, mut worst_cost) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut n_active = 0;
    for _ in 0..1000 {
        let x = rng.in_box();
        let exact = box_qp_gauss_seidel(&qp, &x, &lo, &hi);
        let c = cond.solve(&x).clone();
        let s = sparse.solve(&x).clone();
        let r = raw.solve(&x).clone();
        assert!(c.polished && s.polished, "polish failed at {x}");
        assert!(!r.polished);
        worst = worst.max(max_abs_diff(&c.u, &exact)).max(max_abs_diff(&s.u, &exact));
        worst_cs = worst_cs.max(max_abs_diff(&c.u, &s.u));
        worst_raw = worst_raw.max(max_abs_diff(&r.u, &exact));
        let j = qp.cost(&DVector::from_column_slice(x.as_slice()), &DVector::from_column_slice(&exact));
        worst_cost = worst_cost.max((c.cost - j).abs() / (1.0 + j));
        n_active += usize::from(!c.active.is_empty());
    }
    println!("max |U_polished − U_exact| = {worst:.2e}, condensed vs sparse {worst_cs:.2e}");
    println!("max |U_clarabel − U_exact| (no polish) = {worst_raw:.2e}; cost rel err {worst_cost:.2e}");
    assert!(worst <= 1e-9, "polished error {worst}");
    assert!(worst_cs <= 1e-8, "condensed vs sparse {worst_cs}");
    assert!(worst_cost <= 1e-12);
    // The polish matters: clarabel alone is visibly less accurate near active-set changes.
    assert!(worst_raw > 1e-8, "clarabel alone: {worst_raw}");
    assert!(n_active > 300, "the sample must exercise the constraints ({n_active})");
}

#[test]
fn horizon_30_polished_answers_are_exact_too() {
    let qp = spec_condensed(30);
    let (lo, hi) = spec_box(30);
    let w = MpcWeights { horizon: 30, ..MpcWeights::default() };
    for formulation in [Formulation::Condensed, Formulation::Sparse] {
        let mut m = LinearMpc::new(MpcSettings { weights: w.clone(), formulation, ..MpcSettings::default() })
            .unwrap();
        let mut rng = Rng(SplitMix64::new(5));
        for _ in 0..100 {
            let x = rng.in_box();
            let s = m.solve(&x);
            assert!(s.polished);
            assert!(max_abs_diff(&s.u, &box_qp_gauss_seidel(&qp, &x, &lo, &hi)) <= 1e-9);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Closed loop on the spec's circle (§3, §14).

#[test]
fn closed_loop_on_the_circle_reproduces_the_spec_errors() {
    let r = spec_circle();
    let q0 = Vector3::new(-0.3, 1.2, 0.0);
    let steps = 500; // 10 s
    let mut runs = Vec::new();
    for formulation in [Formulation::Condensed, Formulation::Sparse] {
        let mut m = mpc(formulation);
        runs.push(closed_loop(&mut m, &r, q0, steps));
    }
    // The exact-QP loop (independent solver, same law otherwise).
    let qp = spec_condensed(10);
    let (lo, hi) = spec_box(10);
    let mut q = q0;
    let mut exact_states = vec![q];
    for k in 0..steps {
        let t = k as f64 * T;
        let e = tracking_error(&q, &pose(&r, t));
        let u = box_qp_gauss_seidel(&qp, &e, &lo, &hi);
        let cmd = Vector2::new(0.45 * e[2].cos() - u[0], -0.3 - u[1]);
        let cmd = Vector2::new(cmd[0].clamp(0.0, 0.6), cmd[1].clamp(-1.2, 1.2));
        q = Unicycle::arc_step(&q, &cmd, T);
        exact_states.push(q);
    }
    for run in &runs {
        let e5 = exy(&r, &run[250]);
        let e8 = exy(&r, &run[400]);
        println!("|e_xy|(5 s) = {e5:.5}, |e_xy|(8 s) = {e8:.5}");
        assert!((e5 - 0.155).abs() < 1.5e-3, "5 s: {e5}");
        assert!((e8 - 0.042).abs() < 1.5e-3, "8 s: {e8}");
        // The error norm shrinks overall and inputs respect the physical limits.
        assert!(exy(&r, &run[steps]) < 0.5 * exy(&r, &run[0]));
        for s in &run[..steps] {
            assert!(s.u[0] >= 0.0 && s.u[0] <= 0.6 && s.u[1].abs() <= 1.2);
            assert!(matches!(s.status, ControlStatus::Ok | ControlStatus::Saturated));
            assert_eq!(s.mode, MODE_POLISHED);
        }
        let dev = run.iter().zip(&exact_states).map(|(s, q)| (s.q - q).norm()).fold(0.0, f64::max);
        assert!(dev < 1e-9, "online vs exact-QP loop: {dev}");
    }
    let dev = runs[0].iter().zip(&runs[1]).map(|(a, b)| (a.q - b.q).norm()).fold(0.0, f64::max);
    assert!(dev < 1e-9, "condensed vs sparse loop: {dev}");
}

#[test]
fn fixed_and_at_time_linearisations_agree_on_the_circle() {
    // The circle has constant (v_r, ω_r): the LTI-at-t model is the spec's fixed model.
    let r = spec_circle();
    let q0 = Vector3::new(-0.3, 1.2, 0.0);
    let mut fixed =
        LinearMpc::new(MpcSettings { linearization: Linearization::Fixed, ..MpcSettings::default() })
            .unwrap();
    let mut at_t = mpc(Formulation::Condensed);
    let a = closed_loop(&mut fixed, &r, q0, 300);
    let b = closed_loop(&mut at_t, &r, q0, 300);
    let dev = a.iter().zip(&b).map(|(x, y)| (x.q - y.q).norm()).fold(0.0, f64::max);
    assert!(dev < 1e-10, "{dev}");
}

#[test]
fn hot_start_gives_the_same_exact_answers_and_mostly_skips_clarabel() {
    let circle = spec_circle();
    let lem = Lemniscate::new(1.5, 0.2, [0.0, 0.0]).unwrap();
    type Case<'a> = (&'a dyn Reference<f64>, Vector3<f64>, Linearization, Option<[f64; 2]>);
    let cases: [Case; 2] = [
        (&circle, Vector3::new(-0.3, 1.2, 0.0), Linearization::AtTime, None),
        (&lem, Vector3::new(-0.2, 0.25, 0.9), Linearization::AlongHorizon, Some([0.01, 0.02])),
    ];
    for (r, q0, linearization, du_max) in cases {
        for formulation in [Formulation::Condensed, Formulation::Sparse] {
            let base = MpcSettings {
                formulation,
                linearization,
                du_max,
                hot_start: false,
                active_set: false,
                ..MpcSettings::default()
            };
            let mut cold = LinearMpc::new(base.clone()).unwrap();
            let mut hot = LinearMpc::new(MpcSettings { hot_start: true, active_set: true, ..base }).unwrap();
            let a = closed_loop(&mut cold, r, q0, 400);
            let mut q = q0;
            let mut skipped = 0;
            for (k, s) in a[..400].iter().enumerate() {
                let cmd = hot.control(&Context::new(k as f64 * T, &q, r).with_dt(T)).unwrap();
                assert!((q - s.q).norm() < 1e-11, "step {k}");
                assert!(max_abs_diff(&hot.last_solution().u, &s.plan) < 1e-11);
                assert_eq!(cmd.status, s.status);
                skipped += usize::from(hot.last_solve().iterations == 0);
                q = Unicycle::arc_step(&q, &cmd.u, T);
            }
            println!("{linearization:?} {formulation:?}: hot start skipped clarabel on {skipped}/400 steps");
            assert!(skipped > 350, "{skipped}");
        }
    }
}

/// Points in random order (the hot start's worst case: the previous active set is unrelated),
/// N = 10 and 30, with and without rate rows: the default path (hot start, then the exact dual
/// active-set step) gives clarabel + polish's exact answers and never needs clarabel.
#[test]
fn the_active_set_step_answers_shuffled_points_without_clarabel() {
    let mut rng = Rng(SplitMix64::new(77));
    for (horizon, du_max) in [(10, None), (30, None), (10, Some([0.05, 0.1])), (30, Some([0.05, 0.1]))] {
        let base = MpcSettings {
            weights: MpcWeights { horizon, ..MpcWeights::default() },
            du_max,
            ..MpcSettings::default()
        };
        let mut default = LinearMpc::new(base.clone()).unwrap();
        let mut clarabel =
            LinearMpc::new(MpcSettings { hot_start: false, active_set: false, ..base }).unwrap();
        let (mut worst, mut by_clarabel, mut by_active_set) = (0.0f64, 0, 0);
        for k in 0..400 {
            let x = rng.in_box() * 2.0;
            if du_max.is_some() {
                // u_{−1} inside the box (else the rate rows and the box contradict).
                let r = rng.in_box() / 1.5;
                let prev = Some([0.15 + 0.25 * r[0], -0.3 + 1.0 * r[1]]);
                default.set_previous_input(prev).unwrap();
                clarabel.set_previous_input(prev).unwrap();
            }
            let want = clarabel.solve(&x).clone();
            let got = default.solve(&x).clone();
            assert!(want.polished && got.polished, "{horizon} {du_max:?} point {k}");
            worst = worst.max(max_abs_diff(&got.u, &want.u));
            by_clarabel += usize::from(got.method == SolveMethod::Clarabel);
            by_active_set += usize::from(got.method == SolveMethod::ActiveSet);
        }
        println!("N = {horizon} du {du_max:?}: max diff {worst:.1e}, active-set step {by_active_set}/400, clarabel {by_clarabel}");
        assert!(worst < 1e-9, "{horizon} {du_max:?}: {worst}");
        assert_eq!(by_clarabel, 0, "{horizon} {du_max:?}");
        assert!(by_active_set > 100);
    }
}

// ---------------------------------------------------------------------------------------------
// LTV (§11.3).

#[test]
fn ltv_with_constant_reference_equals_lti() {
    let r = spec_circle();
    let q0 = Vector3::new(-0.3, 1.2, 0.0);
    for formulation in [Formulation::Condensed, Formulation::Sparse] {
        let mut lti = mpc(formulation);
        let mut ltv = LinearMpc::new(MpcSettings {
            formulation,
            linearization: Linearization::AlongHorizon,
            ..MpcSettings::default()
        })
        .unwrap();
        let a = closed_loop(&mut lti, &r, q0, 300);
        let b = closed_loop(&mut ltv, &r, q0, 300);
        for (x, y) in a.iter().zip(&b) {
            assert!((x.q - y.q).norm() < 1e-10);
            assert!(max_abs_diff(&x.plan, &y.plan) < 1e-10);
        }
    }
}

#[test]
fn ltv_models_follow_the_reference_along_the_horizon() {
    let r = Lemniscate::new(1.5, 0.2, [0.0, 0.0]).unwrap();
    let mut m = LinearMpc::new(MpcSettings {
        linearization: Linearization::AlongHorizon,
        weights: MpcWeights { horizon: 30, ..MpcWeights::default() },
        ..MpcSettings::default()
    })
    .unwrap();
    let t = 3.0;
    let q = pose(&r, t);
    m.control(&Context::new(t, &q, &r).with_dt(T)).unwrap();
    for (k, sm) in m.models().iter().enumerate() {
        let s = r.sample(t + k as f64 * T);
        let (a, b) = discretize(s.speed(), s.turn_rate(), T, Discretization::Euler);
        assert!((sm.a - a).abs().max() < 1e-15 && (sm.b - b).abs().max() < 1e-15);
    }
    let (first, last) = (m.models()[0].a, m.models()[29].a);
    assert!((first - last).abs().max() > 1e-4, "the lemniscate's model varies over 0.6 s");
    // The time-varying condensed data equal an explicit roll-out of the LTV model:
    // J(U; x) from H, F, Y vs simulating e_{k+1} = A_k e_k + B_k u_k.
    let models = m.models().to_vec();
    let w = m.settings().weights.clone();
    let pred = m.prediction().clone();
    let mut rng = Rng(SplitMix64::new(3));
    for _ in 0..5 {
        let x = rng.in_box();
        let u: Vec<f64> = (0..60).map(|_| rng.uniform() - 0.5).collect();
        let mut e = x;
        let mut j = 0.0;
        for (k, sm) in models.iter().enumerate() {
            let uk = Vector2::new(u[2 * k], u[2 * k + 1]);
            j += (0..3).map(|i| w.q[i] * e[i] * e[i]).sum::<f64>() + uk.norm_squared();
            e = sm.a * e + sm.b * uk;
        }
        j += (0..3).map(|i| w.p[i] * e[i] * e[i]).sum::<f64>();
        assert!((pred.cost(&x, &u) - j).abs() < 1e-11 * (1.0 + j));
    }
}

#[test]
fn ltv_prediction_follows_the_nonlinear_error_better_than_lti() {
    // Roll the true robot (exact arcs) and reference forward under an input sequence, and compare
    // the true Kanayama error with the LTV and the LTI (frozen at t) linear predictions.
    let r = Lemniscate::new(1.5, 0.2, [0.0, 0.0]).unwrap();
    let horizon = 30;
    let mut ltv = LinearMpc::new(MpcSettings {
        linearization: Linearization::AlongHorizon,
        weights: MpcWeights { horizon, ..MpcWeights::default() },
        ..MpcSettings::default()
    })
    .unwrap();
    let mut worst_ratio: f64 = 0.0;
    for t0 in [2.0, 5.0, 9.0, 13.0] {
        let p = pose(&r, t0);
        let mut q = Vector3::new(p[0] - 0.03, p[1] + 0.04, p[2] + 0.05);
        ltv.control(&Context::new(t0, &q, &r).with_dt(T)).unwrap();
        let models = ltv.models().to_vec();
        let s0 = r.sample(t0);
        let (a0, b0) = discretize(s0.speed(), s0.turn_rate(), T, Discretization::Euler);
        let mut e_true = tracking_error(&q, &pose(&r, t0));
        let (mut e_ltv, mut e_lti) = (e_true, e_true);
        let (mut err_ltv, mut err_lti): (f64, f64) = (0.0, 0.0);
        for (k, m) in models.iter().enumerate() {
            let t = t0 + k as f64 * T;
            let u = Vector2::new(0.02 * (k as f64 * 0.3).sin(), 0.05 * (k as f64 * 0.2).cos());
            let s = r.sample(t);
            let cmd = Vector2::new(s.speed() * e_true[2].cos() - u[0], s.turn_rate() - u[1]);
            q = Unicycle::arc_step(&q, &cmd, T);
            e_true = tracking_error(&q, &pose(&r, t + T));
            e_ltv = m.a * e_ltv + m.b * u;
            e_lti = a0 * e_lti + b0 * u;
            err_ltv = err_ltv.max((e_ltv - e_true).norm());
            err_lti = err_lti.max((e_lti - e_true).norm());
        }
        println!("t0 = {t0}: max prediction error LTV {err_ltv:.2e}, LTI {err_lti:.2e}");
        worst_ratio = worst_ratio.max(err_ltv / err_lti);
    }
    assert!(worst_ratio < 0.8, "LTV must predict better than the frozen model: ratio {worst_ratio}");
}

#[test]
fn ltv_tracks_a_lemniscate_in_closed_loop() {
    let r = Lemniscate::new(1.5, 0.2, [0.0, 0.0]).unwrap();
    let p0 = pose(&r, 0.0);
    let q0 = Vector3::new(p0[0] - 0.2, p0[1] + 0.25, p0[2] + 0.3);
    let steps = (r.period() / T) as usize; // one lap, 31.4 s
    for formulation in [Formulation::Condensed, Formulation::Sparse] {
        let mut m = LinearMpc::new(MpcSettings {
            formulation,
            linearization: Linearization::AlongHorizon,
            input_bounds: InputBounds::FromLimits,
            ..MpcSettings::default()
        })
        .unwrap();
        let run = closed_loop(&mut m, &r, q0, steps);
        let e0 = exy(&r, &run[0]);
        let e_end = exy(&r, &run[steps]);
        let e_max = run.iter().map(|s| exy(&r, s)).fold(0.0, f64::max);
        let heading_end = tracking_error(&run[steps].q, &pose(&r, run[steps].t))[2];
        println!("lemniscate LTV {formulation:?}: |e_xy| {e0:.3} -> {e_end:.4} (max {e_max:.3}), e3 {heading_end:.4}");
        assert!(e_end < 0.05 && e_end < 0.2 * e0, "{e_end}");
        assert!(heading_end.abs() < 0.05);
        // The initial heading offset makes the error grow briefly; it stays bounded.
        assert!(e_max < 1.5 * e0, "bounded: {e_max}");
        for s in &run[..steps] {
            assert!(s.u[0] >= 0.0 && s.u[0] <= 0.6 && s.u[1].abs() <= 1.2);
            assert_ne!(s.mode, MODE_FALLBACK);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Δu bounds.

#[test]
fn rate_bounds_hold_along_the_plan_and_the_applied_inputs() {
    let du = [0.003, 0.004];
    let r = spec_circle();
    let q0 = Vector3::new(-0.3, 1.2, 0.0);
    for formulation in [Formulation::Condensed, Formulation::Sparse] {
        let mut m =
            LinearMpc::new(MpcSettings { formulation, du_max: Some(du), ..MpcSettings::default() }).unwrap();
        let mut tight = LinearMpc::new(MpcSettings {
            formulation,
            du_max: Some(du),
            polish: false,
            active_set: false,
            tol: 1e-11,
            ..MpcSettings::default()
        })
        .unwrap();
        let mut free = mpc(formulation);
        let run = closed_loop(&mut m, &r, q0, 300);
        let qp = spec_condensed(10);
        let (mut binding, mut polished, mut worst_kkt, mut worst_tight) = (0, 0, 0.0f64, 0.0f64);
        let mut prev: Option<[f64; 2]> = None;
        for s in &run[..300] {
            let e = tracking_error(&s.q, &pose(&r, s.t));
            // Rate bounds along the whole plan, starting from the previous applied input.
            for k in 0..10 {
                for i in 0..2 {
                    let before = if k == 0 { prev.map(|p| p[i]) } else { Some(s.plan[2 * (k - 1) + i]) };
                    if let Some(b) = before {
                        assert!((s.plan[2 * k + i] - b).abs() <= du[i] + 1e-9, "k = {k}, i = {i}");
                    }
                }
            }
            // An independent KKT certificate (condensed.rs data, rows rebuilt here): with the
            // rows active at the plan, H U + Fᵀx + G_𝒜ᵀ λ = 0 has a least-squares solution λ ≥ 0
            // with zero residual, and every row holds.
            let cert = kkt_certificate(&qp, &e, &s.plan, prev, du);
            worst_kkt = worst_kkt.max(cert);
            // clarabel alone at tight tolerances lands near it.
            tight.set_previous_input(prev).unwrap();
            let t_u = tight.solve(&e).u.clone();
            worst_tight = worst_tight.max(max_abs_diff(&t_u, &s.plan));
            // The bound changes the answer (it binds) somewhere.
            free.set_previous_input(None).unwrap();
            binding += usize::from(max_abs_diff(&free.solve(&e).u, &s.plan) > 1e-6);
            polished += usize::from(s.mode == MODE_POLISHED);
            prev = Some([0.45 * e[2].cos() - s.u[0], -0.3 - s.u[1]]);
        }
        println!(
            "{formulation:?}: KKT residual {worst_kkt:.2e}, |polished − clarabel(1e-11)| {worst_tight:.2e}"
        );
        assert!(worst_kkt < 1e-10, "{worst_kkt}");
        assert!(worst_tight < 1e-5, "{worst_tight}");
        assert!(binding > 50, "{binding}");
        assert!(polished > 290, "polish with rate rows: {polished}/300");
        // The applied inputs change slowly: |Δω| ≤ Δu₂ + |Δω_r| (= Δu₂ here), |Δv| ≤ Δu₁ + |Δ(v_r cos e₃)|.
        for w in run[..300].windows(2) {
            assert!((w[1].u[1] - w[0].u[1]).abs() <= du[1] + 1e-9);
        }
    }
}

/// Max violation of the KKT conditions of the rate-bounded QP at `u`: feasibility of the box and
/// rate rows, and stationarity with λ ≥ 0 on the rows active at `u` (least squares).
fn kkt_certificate(
    qp: &CondensedQp,
    x: &Vector3<f64>,
    u: &[f64],
    prev: Option<[f64; 2]>,
    du: [f64; 2],
) -> f64 {
    let (lo, hi) = spec_box(10);
    let n = u.len();
    // Rows g·U ≤ b, built independently of the crate.
    let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
    for i in 0..n {
        let mut g = vec![0.0; n];
        g[i] = 1.0;
        rows.push((g.clone(), hi[i]));
        g[i] = -1.0;
        rows.push((g, -lo[i]));
        if i >= 2 || prev.is_some() {
            for sign in [1.0, -1.0] {
                let mut g = vec![0.0; n];
                g[i] = sign;
                let b = if i >= 2 {
                    g[i - 2] = -sign;
                    du[i % 2]
                } else {
                    du[i] + sign * prev.unwrap()[i]
                };
                rows.push((g, b));
            }
        }
    }
    let uv = DVector::from_column_slice(u);
    let grad = &qp.h * &uv + qp.f.transpose() * DVector::from_column_slice(x.as_slice());
    let mut worst: f64 = 0.0;
    let mut active = Vec::new();
    for (g, b) in &rows {
        let gu: f64 = g.iter().zip(u).map(|(a, b)| a * b).sum();
        worst = worst.max(gu - b);
        if (gu - b).abs() < 1e-9 {
            active.push(g.clone());
        }
    }
    if active.is_empty() {
        return worst.max(grad.amax());
    }
    let ga = DMatrix::from_fn(n, active.len(), |i, a| active[a][i]);
    let lambda = ga.clone().svd(true, true).solve(&(-&grad), 1e-12).unwrap();
    let resid = (&ga * &lambda + &grad).amax();
    worst.max(resid).max(-lambda.min())
}

// ---------------------------------------------------------------------------------------------
// Failures: infeasible, iteration limit, non-finite data.

#[test]
fn infeasible_rate_bound_gives_the_shifted_plan_with_status_infeasible() {
    let r = spec_circle();
    for formulation in [Formulation::Condensed, Formulation::Sparse] {
        let mut m =
            LinearMpc::new(MpcSettings { formulation, du_max: Some([0.05, 0.05]), ..MpcSettings::default() })
                .unwrap();
        let q0 = Vector3::new(-0.3, 1.2, 0.0);
        let first = m.control(&Context::new(0.0, &q0, &r).with_dt(T)).unwrap();
        assert_eq!(m.mode(), MODE_POLISHED);
        let plan = m.last_solution().u.clone();
        // u_{−1} far below the box: |u₀ − u_{−1}| ≤ 0.05 contradicts u₀ ≥ u̲ = −0.15.
        m.set_previous_input(Some([-1.0, 0.0])).unwrap();
        assert_eq!(m.solve(&Vector3::new(0.3, 0.3, 0.0)).status, QpStatus::Infeasible);
        m.set_previous_input(Some([-1.0, 0.0])).unwrap();
        let q1 = Unicycle::arc_step(&q0, &first.u, T);
        let cmd = m.control(&Context::new(T, &q1, &r).with_dt(T)).unwrap();
        assert_eq!(cmd.status, ControlStatus::Infeasible);
        assert_eq!(m.mode(), MODE_FALLBACK);
        assert!(m.last_solve().fallback);
        // The fallback is the previous plan's second input, mapped with the current error.
        let e = tracking_error(&q1, &pose(&r, T));
        let want = Vector2::new(0.45 * e[2].cos() - plan[2], -0.3 - plan[3]);
        assert!((cmd.u - Vector2::new(want[0].clamp(0.0, 0.6), want[1])).norm() < 1e-9);
    }
}

#[test]
fn iteration_limit_is_reported_and_the_polish_can_rescue_it() {
    let x = Vector3::new(0.8, -0.6, 0.4);
    let mut raw = LinearMpc::new(MpcSettings {
        max_iter: 1,
        polish: false,
        active_set: false,
        ..MpcSettings::default()
    })
    .unwrap();
    let s = raw.solve(&x).clone();
    assert_eq!(s.status, QpStatus::MaxIterations);
    assert!(s.u.iter().all(|v| v.is_finite()));
    let r = spec_circle();
    let q = Vector3::new(-0.8, 1.0, 0.3);
    let cmd = raw.control(&Context::new(0.0, &q, &r).with_dt(T)).unwrap();
    assert_eq!(cmd.status, ControlStatus::SolverMaxIter);
    assert_eq!(raw.mode(), MODE_QP);
    assert!(cmd.u.iter().all(|v| v.is_finite()));
    // With the polish, the KKT check verifies the exact optimum despite the early stop.
    let qp = spec_condensed(10);
    let (lo, hi) = spec_box(10);
    let exact = box_qp_gauss_seidel(&qp, &x, &lo, &hi);
    let mut rescued = 0;
    for max_iter in 1..8 {
        let mut pol =
            LinearMpc::new(MpcSettings { max_iter, active_set: false, ..MpcSettings::default() }).unwrap();
        let s = pol.solve(&x).clone();
        if s.status != QpStatus::MaxIterations {
            continue;
        }
        if s.polished {
            assert!(max_abs_diff(&s.u, &exact) < 1e-9);
            rescued += 1;
        }
    }
    assert!(rescued > 0, "some truncated solve is verified exact by the polish");
}

/// A reference whose samples are NaN.
struct Broken;
impl Reference<f64> for Broken {
    fn sample(&self, _t: f64) -> RefSample<f64> {
        RefSample {
            pos: Vector2::new(f64::NAN, 0.0),
            vel: Vector2::new(f64::NAN, 0.0),
            acc: Vector2::zeros(),
        }
    }
}

#[test]
fn non_finite_state_or_reference_gives_a_finite_fallback() {
    let r = spec_circle();
    let mut m = mpc(Formulation::Condensed);
    // No plan yet: u = 0, pure feed-forward (v_r, ω_r) clipped... but the state is NaN, so e₃ is
    // unknown and cos e₃ = 1 is used.
    let nan = Vector3::new(f64::NAN, 1.0, 0.0);
    let cmd = m.control(&Context::new(0.0, &nan, &r).with_dt(T)).unwrap();
    assert_eq!(cmd.status, ControlStatus::Fallback);
    assert!((cmd.u - Vector2::new(0.45, -0.3)).norm() < 1e-12, "{:?}", cmd.u);
    assert_eq!(m.last_solve().status, QpStatus::NonFiniteData);
    // After a good step the plan is shifted.
    let q0 = Vector3::new(-0.3, 1.2, 0.0);
    m.control(&Context::new(0.0, &q0, &r).with_dt(T)).unwrap();
    let plan = m.last_solution().u.clone();
    let cmd = m.control(&Context::new(T, &nan, &r).with_dt(T)).unwrap();
    assert_eq!(cmd.status, ControlStatus::Fallback);
    // e₃ is still known (θ is finite): v = v_r cos e₃ − u₁ with the plan's u₁ at step 1.
    let c3 = (pose(&r, T)[2] - nan[2]).cos();
    assert!((cmd.u - Vector2::new((0.45 * c3 - plan[2]).clamp(0.0, 0.6), -0.3 - plan[3])).norm() < 1e-9);
    // A broken reference: no feed-forward either, u = 0 after the plan runs out; always finite.
    let mut m = mpc(Formulation::Sparse);
    for k in 0..15 {
        let cmd = m.control(&Context::new(k as f64 * T, &q0, &Broken).with_dt(T)).unwrap();
        assert_eq!(cmd.status, ControlStatus::Fallback);
        assert!(cmd.u.iter().all(|v| v.is_finite()));
        assert_eq!(cmd.u, Vector2::zeros());
    }
    // solve() with a NaN error reports it without solving.
    assert_eq!(m.solve(&nan).status, QpStatus::NonFiniteData);
    assert!(m.solve(&nan).u.iter().all(|v| *v == 0.0));
    // And the controller recovers on good data.
    let cmd = m.control(&Context::new(0.0, &q0, &r).with_dt(T)).unwrap();
    assert_eq!(cmd.status, ControlStatus::Saturated);
}

// ---------------------------------------------------------------------------------------------
// Settings, API hygiene, allocation.

#[test]
fn bad_settings_are_refused_naming_the_field() {
    let field = |s: MpcSettings| match LinearMpc::new(s) {
        Err(nonholo::error::Error::InvalidParameter { field, .. })
        | Err(nonholo::error::Error::NonFinite { field }) => field,
        other => panic!("accepted: {:?}", other.map(|_| ())),
    };
    let d = MpcSettings::default;
    assert_eq!(
        field(MpcSettings { weights: MpcWeights { horizon: 0, ..MpcWeights::default() }, ..d() }),
        "horizon"
    );
    assert_eq!(
        field(MpcSettings { weights: MpcWeights { r: [0.0, 1.0], ..MpcWeights::default() }, ..d() }),
        "r"
    );
    assert_eq!(
        field(MpcSettings { weights: MpcWeights { q: [-1.0, 1.0, 1.0], ..MpcWeights::default() }, ..d() }),
        "q"
    );
    assert_eq!(
        field(MpcSettings { weights: MpcWeights { u_min: [1.0, -1.0], ..MpcWeights::default() }, ..d() }),
        "u_min"
    );
    assert_eq!(field(MpcSettings { period: 0.0, ..d() }), "period");
    assert_eq!(field(MpcSettings { period: f64::NAN, ..d() }), "period");
    assert_eq!(field(MpcSettings { du_max: Some([0.1, -0.1]), ..d() }), "du_max");
    assert_eq!(field(MpcSettings { nominal: [f64::INFINITY, 0.0], ..d() }), "nominal");
    assert_eq!(field(MpcSettings { max_iter: 0, ..d() }), "max_iter");
    assert_eq!(field(MpcSettings { tol: 0.0, ..d() }), "tol");
    let mut unbounded = d();
    unbounded.limits.v_max = f64::INFINITY;
    unbounded.input_bounds = InputBounds::FromLimits;
    assert_eq!(field(unbounded), "limits");
    assert!(MpcSettings::default().validate().is_ok());

    let mut m = mpc(Formulation::Condensed);
    let before = m.models().to_vec();
    assert!(m.set_models(&[[0.4, 0.1]; 3]).is_err());
    assert!(m.set_model(f64::NAN, 0.0).is_err());
    assert!(m.set_previous_input(Some([f64::NAN, 0.0])).is_err());
    assert_eq!(m.models(), &before[..]);
    assert_eq!(m.previous_input(), None);
}

#[test]
fn standard_form_matrices_describe_the_same_qp() {
    // The exported arrays (for other solvers) give the MPC cost and its constraints.
    let mut m = mpc(Formulation::Condensed);
    let x = Vector3::new(0.3, 0.3, 0.0);
    let u = m.solve(&x).u.clone();
    let cost = m.last_solution().cost;
    for formulation in [Formulation::Condensed, Formulation::Sparse] {
        let qp = m.standard_qp(formulation, &x);
        let p = qp.p.to_dense().unwrap();
        let a = qp.a.to_dense().unwrap();
        assert!((0..p.nrows()).all(|i| (0..i).all(|j| p[(i, j)] == 0.0)), "P is upper triangular");
        let p_full = &p + p.transpose() - DMatrix::from_diagonal(&p.diagonal());
        // The decision vector of the optimum: U, then (sparse) the predicted errors.
        let mut z = u.clone();
        if formulation == Formulation::Sparse {
            let mut e = x;
            for (k, sm) in m.models().iter().enumerate() {
                e = sm.a * e + sm.b * Vector2::new(u[2 * k], u[2 * k + 1]);
                z.extend_from_slice(e.as_slice());
            }
        }
        let z = DVector::from_vec(z);
        let obj = 0.5 * z.dot(&(&p_full * &z)) + DVector::from_vec(qp.q.clone()).dot(&z) + qp.cost_offset;
        assert!((obj - cost).abs() < 1e-12 * (1.0 + cost), "{formulation:?}: {obj} vs {cost}");
        let az = &a * &z;
        for i in 0..qp.n_eq {
            assert!((az[i] - qp.b[i]).abs() < 1e-12);
        }
        for i in qp.n_eq..qp.n_eq + qp.n_ineq {
            assert!(az[i] <= qp.b[i] + 1e-12);
        }
        assert_eq!(qp.n(), if formulation == Formulation::Sparse { 50 } else { 20 });
    }
}

#[test]
fn control_does_not_allocate_after_construction() {
    let per_solve = bare_clarabel_allocations_per_solve();
    assert!(per_solve <= 1, "clarabel allocates {per_solve} times per solve");
    for (formulation, linearization, du, hot_start) in [
        (Formulation::Condensed, Linearization::AtTime, None, false),
        (Formulation::Sparse, Linearization::AtTime, None, false),
        (Formulation::Condensed, Linearization::AlongHorizon, Some([0.05, 0.05]), false),
        (Formulation::Sparse, Linearization::AlongHorizon, Some([0.05, 0.05]), false),
        (Formulation::Condensed, Linearization::AlongHorizon, Some([0.05, 0.05]), true),
    ] {
        let r = Lemniscate::new(1.5, 0.2, [0.0, 0.0]).unwrap();
        let mut m = LinearMpc::new(MpcSettings {
            formulation,
            linearization,
            du_max: du,
            hot_start,
            input_bounds: InputBounds::FromLimits,
            ..MpcSettings::default()
        })
        .unwrap();
        let mut q = Vector3::new(-0.2, 0.2, 0.5);
        // One warm-up step (clarabel's timers register their names on the first solve).
        let cmd = m.control(&Context::new(0.0, &q, &r).with_dt(T)).unwrap();
        q = Unicycle::arc_step(&q, &cmd.u, T);
        let mut clarabel_calls = 0;
        let mut ours = 0;
        for k in 1..200 {
            let before = allocations();
            let cmd = m.control(&Context::new(k as f64 * T, &q, &r).with_dt(T)).unwrap();
            let n = allocations() - before;
            let called = m.last_solve().iterations > 0;
            clarabel_calls += usize::from(called);
            // clarabel 0.11 itself allocates once per `solve` (its timer tree:
            // `reset_timer("solve")` drops the nested sub-timer maps, which the iteration loop
            // re-creates). Everything above it must add nothing.
            ours += n - if called { per_solve } else { 0 };
            q = Unicycle::arc_step(&q, &cmd.u, T);
        }
        assert_eq!(ours, 0, "{formulation:?} {linearization:?} hot {hot_start}: {ours} allocations of ours");
        if hot_start {
            assert!(clarabel_calls < 20, "{clarabel_calls}");
        }
    }
}

/// Allocations of one repeated `solve` of a tiny clarabel QP (after its first solve).
fn bare_clarabel_allocations_per_solve() -> usize {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
    let p = CscMatrix::new(2, 2, vec![0, 1, 2], vec![0, 1], vec![2.0, 2.0]);
    let a = CscMatrix::new(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]);
    let settings = DefaultSettings { verbose: false, presolve_enable: false, ..DefaultSettings::default() };
    let cones = [SupportedConeT::NonnegativeConeT(2)];
    let mut s = DefaultSolver::new(&p, &[1.0, -1.0], &a, &[0.1, 0.1], &cones, settings).unwrap();
    s.solve();
    let before = allocations();
    for _ in 0..10 {
        s.solve();
    }
    (allocations() - before) / 10
}

#[test]
fn solve_info_reports_time_iterations_and_polish() {
    // The default path: the exact active-set step answers a cold point, the hot start the
    // same point again; clarabel alone reports its iterations.
    let mut m = mpc(Formulation::Condensed);
    let x = Vector3::new(0.5, -0.2, 0.1);
    m.solve(&x);
    let info = m.last_solve();
    assert_eq!(info.status, QpStatus::Solved);
    assert_eq!((info.method, info.iterations), (SolveMethod::ActiveSet, 0));
    assert!(info.solve_time_ns > 0 && info.polished);
    m.solve(&x);
    assert_eq!(m.last_solve().method, SolveMethod::HotStart);
    let mut c = LinearMpc::new(MpcSettings { active_set: false, ..MpcSettings::default() }).unwrap();
    c.solve(&x);
    let info = c.last_solve();
    assert_eq!(info.method, SolveMethod::Clarabel);
    assert!(info.iterations > 0 && info.iterations < 50);
    assert!(info.polished);
    let _ = MODE_QP;
}

/// The hot start accepts only a finite, feasible answer (issue: with `R = 1e-308` a hot start
/// at `e = (1e308, 0, 0)` returned `u0 = NaN` as "solved"; with `N = 1` and `e = 1e200` an input
/// far outside the box). Whatever the status, the input is finite and inside the box.
#[test]
fn the_hot_start_never_returns_non_finite_or_infeasible_inputs() {
    let cases: [(MpcWeights, [f64; 3]); 3] = [
        (MpcWeights { r: [1e-308, 1e-308], ..MpcWeights::default() }, [1e308, 0.0, 0.0]),
        (MpcWeights { horizon: 1, ..MpcWeights::default() }, [1e200, 0.0, 0.0]),
        (MpcWeights { horizon: 1, ..MpcWeights::default() }, [-1e200, 1e200, 1.0]),
    ];
    for (weights, far) in cases {
        let (lo, hi) = (weights.u_min, weights.u_max);
        let mut m = LinearMpc::new(MpcSettings { weights, ..MpcSettings::default() }).unwrap();
        // A normal solve first, so the hot start has an active set to try.
        m.solve(&Vector3::new(0.3, 0.3, 0.0));
        for e in [far, [0.3, 0.3, 0.0], far] {
            let sol = m.solve(&Vector3::new(e[0], e[1], e[2]));
            for (k, &u) in sol.u.iter().enumerate() {
                let j = k % 2;
                assert!(u.is_finite(), "{e:?}: u = {:?}, {:?}", sol.u, sol.status);
                assert!(u >= lo[j] - 1e-6 && u <= hi[j] + 1e-6, "{e:?}: u = {:?} outside the box", sol.u);
            }
            if sol.status == QpStatus::Solved {
                assert!(sol.cost.is_finite() || sol.cost == f64::INFINITY);
            }
        }
    }
}

/// Huge tracking errors (issue 13: `solve([1e10, 0, 0])` was "infeasible", a box-constrained
/// QP cannot be): from 10³ to 10⁹ in random directions, cold and hot-started, the answer is
/// solved and exact, inside the input box bit for bit, and equal to the independent box QP
/// (projected Gauss–Seidel) to rounding relative to the data's scale.
#[test]
fn huge_errors_are_solved_inside_the_box() {
    let qp = spec_condensed(10);
    let (lo, hi) = spec_box(10);
    let mut rng = Rng(SplitMix64::new(13));
    let mut hot = mpc(Formulation::Condensed);
    let mut worst = 0.0f64;
    for k in 3..=9 {
        for _ in 0..20 {
            let dir = rng.in_box();
            let x = dir * (10f64.powi(k) / dir.norm());
            let mut cold = mpc(Formulation::Condensed);
            for sol in [cold.solve(&x).clone(), hot.solve(&x).clone()] {
                assert_eq!(sol.status, QpStatus::Solved, "at {x}");
                assert!(sol.polished, "not exact at {x}");
                assert!(sol.u.iter().zip(lo.iter().zip(&hi)).all(|(u, (l, h))| l <= u && u <= h), "{x}");
                let exact = box_qp_gauss_seidel(&qp, &x, &lo, &hi);
                worst = worst.max(max_abs_diff(&sol.u, &exact));
            }
        }
    }
    println!("max |U − U_exact| over ‖e‖ ∈ [1e3, 1e9]: {worst:.2e}");
    assert!(worst <= 1e-6, "{worst}");
}
