use nonholo::math::Vector3;
use nonholo_mpc::condensed::MpcWeights;
use nonholo_mpc::online::{LinearMpc, Linearization, MpcSettings};
use nonholo_mpc::qp::Formulation;
use std::time::Instant;
fn main() {
    let xs: Vec<Vector3<f64>> = (0..100)
        .map(|i| {
            let s = i as f64;
            Vector3::new((s * 0.37).sin() * 0.8, (s * 0.71).cos() * 0.8, (s * 0.13).sin() * 0.5)
        })
        .collect();
    for n in [10, 15, 20, 25, 30] {
        let mut best = [f64::INFINITY; 4];
        for _round in 0..5 {
            for (fi, (f, polish)) in [
                (Formulation::Condensed, true),
                (Formulation::Sparse, true),
                (Formulation::Condensed, false),
                (Formulation::Sparse, false),
            ]
            .into_iter()
            .enumerate()
            {
                let mut m = LinearMpc::new(MpcSettings {
                    weights: MpcWeights { horizon: n, ..Default::default() },
                    formulation: f,
                    polish,
                    linearization: Linearization::Fixed,
                    ..Default::default()
                })
                .unwrap();
                let t0 = Instant::now();
                for x in &xs {
                    m.solve(x);
                }
                best[fi] = best[fi].min(t0.elapsed().as_secs_f64() / xs.len() as f64 * 1e6);
            }
        }
        println!(
            "N={n}: condensed {:.1} us, sparse {:.1} us; no polish: {:.1}, {:.1}",
            best[0], best[1], best[2], best[3]
        );
    }
}
