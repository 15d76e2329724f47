//! Runs a built-in scenario (or a TOML file) and prints its JSON metrics:
//! `cargo run --release -p nonholo-sim --example run_scenario -- spherical-diamond-static`.

use nonholo_sim::scenario::Scenario;

fn main() {
    let Some(arg) = std::env::args().nth(1) else {
        eprintln!("usage: run_scenario NAME|FILE.toml");
        std::process::exit(2);
    };
    let scenario = match Scenario::builtin(&arg) {
        Some(s) => Ok(s),
        None => Scenario::from_path(&arg),
    };
    match scenario.and_then(|s| s.run()) {
        Ok(result) => println!("{}", result.to_json()),
        Err(e) => {
            eprintln!("{arg}: {e}");
            std::process::exit(1);
        }
    }
}
