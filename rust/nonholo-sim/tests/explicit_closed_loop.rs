//! The spec's circle scenario with the explicit MPC in the loop (spec `mpc-apf.md` §15 items
//! 9 and 15–20): the explicit law equals the online clarabel QP (polished) on random points and
//! along the closed loop, the explicit and online closed loops give the same states to 1e-9,
//! zero fallbacks, the episode of §14, and a fallback outside the explored box.

use nonholo::math::SplitMix64;
use std::sync::Arc;

use nonholo::control::{Context, Controller};
use nonholo::math::Vector3;
use nonholo::obstacles::{Obstacle, ObstacleField, Shape};
use nonholo::reference::{Circle, Reference};
use nonholo_mpc::explicit::{self, BuildSettings, ExplicitProblem};
use nonholo_mpc::online::{LinearMpc, Linearization, MpcSettings};
use nonholo_mpc::supervisor::{AnyTrackLaw, EpisodeEnd, ExplicitTrack, TrackLaw, TrackSource, MODE_AVOID};
use nonholo_sim::scenario::Scenario;
use nonholo_sim::system::{BuiltController, BuiltPlant, PlanarController, PlanarPlant};
use nonholo_sim::Simulator;

fn default_law() -> explicit::ExplicitMpcLaw {
    explicit::build(&ExplicitProblem::default(), &BuildSettings::default(), |_| {}).unwrap().law
}

fn online_fixed() -> LinearMpc {
    LinearMpc::new(MpcSettings { linearization: Linearization::Fixed, ..MpcSettings::default() }).unwrap()
}

/// §15 item 9 against the *online* solver of this crate (clarabel + exact polish), not the
/// builder's own oracle: 20,000 seeded points in the box, its corners and face centres.
#[test]
fn explicit_law_equals_the_online_qp_in_the_box() {
    let law = default_law();
    let track = ExplicitTrack::new(&law).unwrap();
    let view = track.law();
    let mut mpc = online_fixed();
    let (lo, hi) = (law.meta.box_lo, law.meta.box_hi);
    let mut points: Vec<[f64; 3]> = Vec::new();
    let mut rng = SplitMix64::new(7);
    for _ in 0..20_000 {
        points.push(std::array::from_fn(|c| lo[c] + (hi[c] - lo[c]) * rng.uniform()));
    }
    for corner in 0..8 {
        points.push(std::array::from_fn(|c| if corner >> c & 1 == 1 { hi[c] } else { lo[c] }));
    }
    for c in 0..3 {
        for side in [lo[c], hi[c]] {
            let mut p = [0.0; 3];
            p[c] = side;
            points.push(p);
        }
    }
    let mut worst: f64 = 0.0;
    for p in &points {
        let ev = view.evaluate(p).unwrap_or_else(|f| panic!("{p:?}: {f}"));
        let sol = mpc.solve(&Vector3::from(*p));
        assert!(sol.polished, "{p:?}: online answer not polished");
        worst = worst.max((ev.u[0] - sol.u[0]).abs()).max((ev.u[1] - sol.u[1]).abs());
    }
    eprintln!("explicit vs online QP over {} points: max |du| = {worst:e}", points.len());
    assert!(worst <= 1e-9, "max |u_explicit - u_online| = {worst:e}");
}

fn circle() -> Circle<f64> {
    Circle::new(1.5, -0.3, [0.0, 0.0], std::f64::consts::FRAC_PI_2).unwrap()
}

/// The supervisor of the built-in scenario with `track_law`, stepped by hand.
fn run_with(
    track_law: &str,
    x0: Vector3<f64>,
) -> (Vec<Vector3<f64>>, Simulator<PlanarPlant, PlanarController, nonholo::reference::AnyReference<f64>, 3, 2>)
{
    let src = Scenario::builtin_source("mpc-apf-circle")
        .unwrap()
        .replace("track_law = \"explicit\"", &format!("track_law = \"{track_law}\""));
    let sc = Scenario::from_toml_str(&src).unwrap();
    let BuiltPlant::Planar(plant) = sc.plant.build().unwrap() else { panic!("planar") };
    let reference = sc.reference.clone().validated().unwrap();
    let system = sc.system(0);
    let BuiltController::Planar(ctrl) = system.build_controller(0).unwrap() else { panic!("planar") };
    let field = Arc::new(
        ObstacleField::new(vec![Obstacle::fixed(Shape::Circle { radius: 0.15 }, [0.0, -1.5])]).unwrap(),
    );
    assert_eq!(*field, ObstacleField::new(sc.obstacles.clone()).unwrap());
    let mut sim =
        Simulator::new(plant, ctrl, reference, x0, system.sim_settings(false)).unwrap().with_obstacles(field);
    let mut states = vec![*sim.state()];
    for _ in 0..sc.steps() {
        let out = sim.step();
        assert!(out.u.iter().all(|v| v.is_finite()));
        states.push(*sim.state());
    }
    (states, sim)
}

/// §15 items 15–20 with the explicit law, and item 19: the explicit and the online closed loops
/// are the same trajectory to 1e-9.
#[test]
fn explicit_closed_loop_reproduces_the_spec_and_equals_the_online_loop() {
    let x0 = Vector3::new(-0.3, 1.2, 0.0);
    let (explicit_states, sim) = run_with("explicit", x0);
    let (online_states, _) = run_with("online", x0);
    let worst =
        explicit_states.iter().zip(&online_states).map(|(a, b)| (a - b).abs().max()).fold(0.0, f64::max);
    assert!(worst <= 1e-9, "explicit vs online closed loop: max state difference {worst:e}");

    let PlanarController::MpcApf(sup) = sim.controller() else { panic!("mpc_apf") };
    let AnyTrackLaw::Explicit(law) = sup.law() else { panic!("explicit law") };
    assert_eq!(law.fallbacks(), 0, "item 18: every TRACK sample from the explicit law");
    let visited = law.regions_visited();
    assert!((10..=25).contains(&visited), "regions visited: {visited} (spec §14: 17)");
    let eps = sup.episodes();
    eprintln!(
        "closed loop: explicit vs online max state diff {worst:e}; {visited} regions visited; {} fallbacks; \
         t_det {:.2} s, t_arr {:?} s",
        law.fallbacks(),
        eps[0].t_detect,
        eps[0].t_end
    );
    assert_eq!(eps.len(), 1, "item 15: exactly one AVOID episode");
    assert_eq!(eps[0].ended_by, Some(EpisodeEnd::Arrival));
    assert!((eps[0].t_detect - 8.84).abs() <= 0.1, "t_det = {}", eps[0].t_detect);
    assert!((eps[0].t_end.unwrap() - 12.06).abs() <= 0.3, "t_arr = {:?}", eps[0].t_end);
    // item 16: d_min >= 0.35 (spec 0.417); item 17: final error
    let p_o = [0.0, -1.5];
    let d_min =
        explicit_states.iter().map(|x| (x[0] - p_o[0]).hypot(x[1] - p_o[1])).fold(f64::INFINITY, f64::min);
    assert!(d_min >= 0.35, "d_min = {d_min}");
    assert!((d_min - 0.4169).abs() < 2e-3, "d_min = {d_min} (spec 0.4169)");
    let r = circle();
    let t_end = 25.0;
    let s = r.sample(t_end);
    let x = explicit_states.last().unwrap();
    let e = nonholo_mpc::error_model::tracking_error(x, &Vector3::new(s.pos[0], s.pos[1], s.heading()));
    assert!(
        e[0].hypot(e[1]) <= 0.05 && e[2].abs() <= 0.05,
        "e(25) = {e:?} (spec (-0.0268, 0.0001, -0.0230))"
    );
    assert!((e[0] + 0.0268).abs() < 2e-3 && (e[2] + 0.0230).abs() < 2e-3, "e(25) = {e:?}");
    assert!(sim.controller().mode() != MODE_AVOID);
}

/// §15 item 13: outside the explored box the explicit law hands over to the online QP (flagged,
/// and equal to the exact solve), never clipping `e` into the box.
#[test]
fn outside_the_box_the_fallback_qp_is_used_and_flagged() {
    let law = default_law();
    let mut track = ExplicitTrack::new(&law).unwrap();
    let reference = circle();
    let mut mpc = online_fixed();
    let x = Vector3::new(0.0, 1.5, 0.0);
    let ctx = Context::new(0.0, &x, &reference).with_dt(0.02);
    let sample = reference.sample(0.0);
    for e in [Vector3::new(1.8, 0.2, 0.0), Vector3::new(0.1, -2.0, 0.3), Vector3::new(0.0, 0.0, 1.7)] {
        let out = track.track(&e, &sample, &ctx);
        assert_eq!(out.source, TrackSource::FallbackQp);
        let exact = mpc.solve(&e).first();
        assert!((out.u[0] - exact[0]).abs() < 1e-9 && (out.u[1] - exact[1]).abs() < 1e-9, "{e:?}");
    }
    assert_eq!(track.fallbacks(), 3);
    // Inside the box: the explicit law again.
    let inside = track.track(&Vector3::new(0.3, 0.3, 0.0), &sample, &ctx);
    assert_eq!(inside.source, TrackSource::Explicit);
    assert!((inside.u[0] + 0.15).abs() < 1e-12 && (inside.u[1] + 0.05125).abs() < 1e-5, "{:?}", inside.u);
}

/// §11.3: a law built for (0.45, −0.3) queried on a reference with other velocities falls back
/// to the QP linearised at that reference; it never silently reuses the law.
#[test]
fn another_reference_model_never_reuses_the_law() {
    let law = default_law();
    let mut track = ExplicitTrack::new(&law).unwrap();
    let other = Circle::new(1.0, 0.5, [0.0, 0.0], 0.0).unwrap(); // v_r = 0.5, ω_r = 0.5
    let x = Vector3::new(1.0, 0.0, 0.0);
    let ctx = Context::new(0.0, &x, &other).with_dt(0.02);
    let out = track.track(&Vector3::new(0.1, 0.1, 0.0), &other.sample(0.0), &ctx);
    assert_eq!(out.source, TrackSource::FallbackQp);
    assert!(out.u.iter().all(|v| v.is_finite()));
}
