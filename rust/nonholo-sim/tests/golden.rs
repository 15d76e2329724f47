//! The system-layer change preserved every number: each scenario of `tests/golden/v0` (the
//! built-in scenarios as they were before the change, and the Model L reruns with the paper's
//! laws, in today's file format) gives the `results.json` recorded before the change, bit for
//! bit — every run, every metric (new keys allowed, none may change or go missing).

use std::path::PathBuf;

use nonholo_sim::scenario::Scenario;
use serde_json::Value;

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/golden/v0")
}

/// `a` and `b` are the same number bit for bit (`null` is a non-finite metric).
fn same(a: &Value, b: &Value) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x.to_bits() == y.to_bits(),
        _ => a == b,
    }
}

#[test]
fn every_golden_scenario_reproduces_its_recorded_results_bit_for_bit() {
    let dir = golden_dir();
    let recorded: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let scenarios = recorded["scenarios"].as_array().unwrap();
    assert_eq!(scenarios.len(), 17);
    let mut compared = 0;
    for want in scenarios {
        let name = want["scenario"].as_str().unwrap();
        let sc =
            Scenario::from_path(dir.join(format!("{name}.toml"))).unwrap_or_else(|e| panic!("{name}: {e}"));
        let got: Value = serde_json::from_str(&sc.run().unwrap().to_json()).unwrap();
        assert_eq!(got["scenario"], want["scenario"]);
        assert_eq!(got["seed"], want["seed"]);
        let (got_runs, want_runs) = (got["runs"].as_array().unwrap(), want["runs"].as_array().unwrap());
        assert_eq!(got_runs.len(), want_runs.len(), "{name}: number of runs");
        for (g, w) in got_runs.iter().zip(want_runs) {
            for key in ["controller", "kind", "robot"] {
                assert_eq!(g[key], w[key], "{name}: {key}");
            }
            for (metric, value) in w["metrics"].as_object().unwrap() {
                let run = format!("{name} / {} / robot {}", w["controller"], w["robot"]);
                assert!(
                    same(&g["metrics"][metric], value),
                    "{run}: {metric} = {} (recorded {value})",
                    g["metrics"][metric]
                );
                compared += 1;
            }
        }
    }
    assert!(compared > 1500, "compared {compared} metrics");
}
