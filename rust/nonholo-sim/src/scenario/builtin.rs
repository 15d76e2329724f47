//! The built-in scenarios: TOML files in `rust/nonholo-sim/scenarios/`, embedded at compile time.

use std::sync::OnceLock;

use crate::scenario::Scenario;

/// `(name, TOML source)` of every built-in scenario, in listing order. The name must equal the
/// file's `name` field (checked by the tests).
const SOURCES: &[(&str, &str)] = &[
    ("unicycle-circle", include_str!("../../scenarios/unicycle-circle.toml")),
    ("unicycle-lemniscate", include_str!("../../scenarios/unicycle-lemniscate.toml")),
    ("unicycle-spiral", include_str!("../../scenarios/unicycle-spiral.toml")),
    ("unicycle-diamond", include_str!("../../scenarios/unicycle-diamond.toml")),
    ("diffdrive-waypoints", include_str!("../../scenarios/diffdrive-waypoints.toml")),
    ("unicycle-obstacles", include_str!("../../scenarios/unicycle-obstacles.toml")),
    ("unicycle-fleet-circle", include_str!("../../scenarios/unicycle-fleet-circle.toml")),
    ("mpc-apf-circle", include_str!("../../scenarios/mpc-apf-circle.toml")),
    ("unicycle-nmpc-course", include_str!("../../scenarios/unicycle-nmpc-course.toml")),
    ("spherical-diamond-static", include_str!("../../scenarios/spherical-diamond-static.toml")),
    ("spherical-spiral-static", include_str!("../../scenarios/spherical-spiral-static.toml")),
    ("spherical-diamond-moving", include_str!("../../scenarios/spherical-diamond-moving.toml")),
    ("spherical-spiral-moving", include_str!("../../scenarios/spherical-spiral-moving.toml")),
    ("spherical-spiral-moving-nmpc", include_str!("../../scenarios/spherical-spiral-moving-nmpc.toml")),
    ("spherical-lean-diamond-static", include_str!("../../scenarios/spherical-lean-diamond-static.toml")),
    ("spherical-lean-spiral-static", include_str!("../../scenarios/spherical-lean-spiral-static.toml")),
    ("spherical-lean-diamond-moving", include_str!("../../scenarios/spherical-lean-diamond-moving.toml")),
    ("spherical-lean-spiral-moving", include_str!("../../scenarios/spherical-lean-spiral-moving.toml")),
];

/// Every `(name, TOML)` of `sources` parsed by `parse` (built-ins of one kind).
///
/// # Panics
/// When a built-in does not parse: unreachable in a tested build (the tests parse every
/// built-in).
pub(crate) fn parse_all<T>(
    sources: &[(&'static str, &'static str)],
    parse: fn(&str) -> Result<T, crate::system::SpecError>,
) -> Vec<(&'static str, T)> {
    sources
        .iter()
        .map(|&(name, src)| match parse(src) {
            Ok(s) => (name, s),
            Err(e) => panic!("built-in scenario `{name}` is invalid: {e}"),
        })
        .collect()
}

/// The parsed built-ins, parsed once on first use.
fn parsed() -> &'static [(&'static str, Scenario)] {
    static PARSED: OnceLock<Vec<(&'static str, Scenario)>> = OnceLock::new();
    PARSED.get_or_init(|| parse_all(SOURCES, Scenario::from_toml_str))
}

/// `(name, description)` of every built-in scenario, in listing order (what `nonholo list`
/// prints). Load one with [`Scenario::builtin`].
///
/// ```
/// let all = nonholo_sim::scenario::builtin_scenarios();
/// assert!(all.iter().any(|(name, _)| *name == "unicycle-circle"));
/// ```
pub fn builtin_scenarios() -> Vec<(&'static str, &'static str)> {
    parsed().iter().map(|(name, s)| (*name, s.description.as_str())).collect()
}

pub(crate) fn get(name: &str) -> Option<&'static Scenario> {
    parsed().iter().find(|(n, _)| *n == name).map(|(_, s)| s)
}

pub(crate) fn source(name: &str) -> Option<&'static str> {
    SOURCES.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}
