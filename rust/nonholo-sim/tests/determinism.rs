//! Batch == loop of single simulations, and parallel == serial, bit for bit.

use nonholo::prelude::*;
use nonholo_sim::{BatchSim, SimSettings, Simulator};

fn starts(n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|i| {
            let a = i as f64 * 0.731;
            Vector3::new(2.0 * a.cos() + 0.3, 1.5 * a.sin(), (3.0 * a).sin() * 3.0)
        })
        .collect()
}

fn setup() -> (Unicycle<f64>, FeedbackLinearization<f64>, Circle<f64>) {
    let model = Unicycle::new(UnicycleBounds { v_min: -1.0, v_max: 1.0, omega_max: 3.0 }).unwrap();
    let ctrl = FeedbackLinearization::new(model, FlSettings::default()).unwrap();
    (model, ctrl, Circle::new(2.0, 0.4, [0.0, 0.0], 0.0).unwrap())
}

#[test]
fn batch_equals_loop_of_single_and_parallel_equals_serial() {
    let (model, ctrl, circle) = setup();
    let x0 = starts(700);
    let steps = 300;
    let par = SimSettings { dt: 0.01, parallel: true, ..SimSettings::default() };
    let ser = SimSettings { parallel: false, ..par };
    let tp = BatchSim::new(model, ctrl.clone(), circle, &x0, par).unwrap().rollout(steps, 1).unwrap();
    let ts = BatchSim::new(model, ctrl.clone(), circle, &x0, ser).unwrap().rollout(steps, 1).unwrap();
    assert_eq!(tp, ts, "parallel != serial");
    // Saturation must actually occur for the status comparison to mean something.
    assert!(tp.status.iter().any(|&s| s == ControlStatus::Saturated.code()));
    for (i, x) in x0.iter().enumerate() {
        let mut sim = Simulator::new(model, ctrl.clone(), circle, *x, ser).unwrap();
        for k in 0..steps {
            let out = sim.step();
            for j in 0..2 {
                assert_eq!(out.u[j].to_bits(), tp.u[(k * x0.len() + i) * 2 + j].to_bits());
            }
            assert_eq!(out.status.code(), tp.status[k * x0.len() + i]);
        }
        for j in 0..3 {
            assert_eq!(sim.state()[j].to_bits(), tp.x[(steps * x0.len() + i) * 3 + j].to_bits());
        }
    }
}

#[test]
fn stride_keeps_every_kth_sample() {
    let (model, ctrl, circle) = setup();
    let x0 = starts(5);
    let s = SimSettings::default();
    let full = BatchSim::new(model, ctrl.clone(), circle, &x0, s).unwrap().rollout(100, 1).unwrap();
    let thin = BatchSim::new(model, ctrl, circle, &x0, s).unwrap().rollout(100, 10).unwrap();
    assert_eq!(thin.t.len(), 11);
    for k in 0..=10 {
        assert_eq!(thin.x[k * 15..(k + 1) * 15], full.x[k * 150..k * 150 + 15]);
        assert_eq!(thin.t[k], full.t[10 * k]);
    }
    for k in 0..10 {
        // the recorded input of a thinned row is the last one applied before the sample
        assert_eq!(thin.u[k * 10..(k + 1) * 10], full.u[(10 * k + 9) * 10..(10 * k + 10) * 10]);
    }
}

#[test]
fn bad_settings_are_refused() {
    let (model, ctrl, circle) = setup();
    let x0 = starts(2);
    let bad = SimSettings { dt: 0.0, ..SimSettings::default() };
    assert!(BatchSim::new(model, ctrl.clone(), circle, &x0, bad).is_err());
    let nan = vec![Vector3::new(f64::NAN, 0.0, 0.0)];
    assert!(matches!(
        BatchSim::new(model, ctrl.clone(), circle, &nan, SimSettings::default()),
        Err(Error::NonFinite { field: "x0" })
    ));
    let mut b = BatchSim::new(model, ctrl, circle, &x0, SimSettings::default()).unwrap();
    assert!(b.rollout(10, 0).is_err());
}
