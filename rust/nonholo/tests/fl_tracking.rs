//! The feedback-linearisation law drives the look-ahead point's tracking error below 1e-3 m on
//! every reference, from three start poses (issue: foundation, "Must show").

use nonholo::prelude::*;

const DT: f64 = 0.01;

/// Closed loop under a zero-order hold; returns the look-ahead point's error norm per step.
fn run<R: Reference<f64>>(reference: &R, x0: Vector3<f64>, t_end: f64) -> Vec<(f64, f64)> {
    let model = Unicycle::default();
    let mut ctrl = FeedbackLinearization::new(model, FlSettings::default()).unwrap();
    let mut x = x0;
    let steps = (t_end / DT).round() as usize;
    let mut out = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        let t = k as f64 * DT;
        out.push((t, (reference.sample(t).pos - ctrl.lookahead_point(&x)).norm()));
        if k < steps {
            let cmd = ctrl.control(&Context::new(t, &x, reference).with_dt(DT)).unwrap();
            assert_eq!(cmd.status, ControlStatus::Ok);
            x = Integrator::Rk4.step(&model, t, &x, &cmd.u, DT).unwrap();
        }
    }
    out
}

/// Three start poses per reference: near, offset behind, and pointing the wrong way.
fn starts(p0: Vector2<f64>) -> [Vector3<f64>; 3] {
    [
        Vector3::new(p0[0] + 0.5, p0[1] - 0.3, 0.0),
        Vector3::new(p0[0] - 1.0, p0[1] + 1.0, 1.5),
        Vector3::new(p0[0] + 2.0, p0[1] + 0.5, -3.0),
    ]
}

fn assert_converges<R: Reference<f64>>(
    name: &str,
    reference: &R,
    t_end: f64,
    settle: f64,
    skip: impl Fn(f64) -> bool,
) {
    for x0 in starts(reference.sample(0.0).pos) {
        let errs = run(reference, x0, t_end);
        let worst =
            errs.iter().filter(|(t, _)| *t >= settle && !skip(*t)).map(|(_, e)| *e).fold(0.0, f64::max);
        assert!(worst < 1e-3, "{name} from {x0}: max error after {settle} s = {worst}");
        // The initial error is large, so the check is not vacuous.
        assert!(errs[0].1 > 0.3, "{name}: start error {}", errs[0].1);
    }
}

#[test]
fn circle() {
    let r = Circle::new(2.0, 0.5, [1.0, -1.0], 0.3).unwrap();
    assert_converges("circle", &r, 30.0, 8.0, |_| false);
}

#[test]
fn lemniscate() {
    let r = Lemniscate::new(3.0, 0.3, [0.0, 0.0]).unwrap();
    assert_converges("lemniscate", &r, 40.0, 8.0, |_| false);
}

#[test]
fn spiral() {
    // spec spherical.md §6, Eq. 54.
    let r = Spiral::new(1.0, 0.15, core::f64::consts::TAU / 30.0, [0.0, 0.0]).unwrap();
    assert_converges("spiral", &r, 40.0, 8.0, |_| false);
}

#[test]
fn smooth_diamond() {
    // spec spherical.md §6, Eq. 52: speed → 0 at the vertices, so even the corners are tracked.
    let r = Diamond::new(10.0, core::f64::consts::TAU / 80.0, [0.0, 0.0], DiamondTiming::Smooth).unwrap();
    assert_converges("smooth diamond", &r, 80.0, 8.0, |_| false);
}

#[test]
fn constant_speed_diamond_away_from_corners() {
    // The velocity jumps at the vertices; the error is kicked there and decays again.
    let r =
        Diamond::new(5.0, core::f64::consts::TAU / 60.0, [0.0, 0.0], DiamondTiming::ConstantSpeed).unwrap();
    let vertices = r.vertex_times();
    let near_corner = |t: f64| {
        let tm = t % r.period();
        vertices.iter().chain([r.period()].iter()).any(|&tv| tm >= tv && tm < tv + 5.0)
    };
    assert_converges("constant-speed diamond", &r, 60.0, 8.0, near_corner);
}

#[test]
fn error_decays_exponentially_at_rate_k() {
    // ė = −K e holds exactly in continuous time; under the hold, to O(dt).
    let r = Circle::new(2.0, 0.5, [0.0, 0.0], 0.0).unwrap();
    let errs = run(&r, Vector3::new(3.0, 0.0, 0.5), 3.0);
    let (e0, e1) = (errs[0].1, errs[100].1);
    let rate = -(e1 / e0).ln(); // over 1 s
    assert!((rate - 2.0).abs() < 0.05, "decay rate {rate}");
}
