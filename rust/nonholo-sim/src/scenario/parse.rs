//! TOML text → [`Scenario`], with field paths in every error.
//!
//! The document is read in two passes: the top-level fields are deserialised with the tables
//! kept as raw `toml::Value`s, then each table is deserialised on its own, so an error inside it
//! is reported under the table's path (`reference`, `controllers[1]`, …). serde's messages for
//! unknown/missing fields and unknown tags name the key; they are moved into the path.

use nonholo::integrate::Integrator;
use serde::Deserialize;

use crate::metrics::MetricSettings;
use crate::scenario::error::{join, ScenarioError};
use crate::scenario::obstacles::ObstacleSpec;
use crate::scenario::schema::{ControllerLaw, ControllerSpec, InitialSpec, PlantSpec, ReferenceSpec};
use crate::scenario::Scenario;

/// The document with its tables still raw.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: String,
    description: String,
    dt: f64,
    duration: f64,
    #[serde(default = "default_integrator")]
    integrator: String,
    #[serde(default)]
    seed: u64,
    plant: toml::Value,
    reference: toml::Value,
    controllers: Vec<toml::Value>,
    initial: toml::Value,
    #[serde(default)]
    metrics: Option<toml::Value>,
    #[serde(default)]
    robot_radius: f64,
    #[serde(default)]
    obstacles: Vec<toml::Value>,
}

fn default_integrator() -> String {
    Integrator::default().name().to_owned()
}

/// Parses (but does not validate) a scenario document.
pub(crate) fn parse(src: &str) -> Result<Scenario, ScenarioError> {
    let raw: RawScenario = toml::from_str(src).map_err(|e| document_error(src, &e))?;
    let integrator = Integrator::from_name(&raw.integrator).map_err(|_| ScenarioError::Parse {
        path: "integrator".into(),
        message: format!("unknown integrator `{}`, expected `euler`, `rk4` or `exact`", raw.integrator),
    })?;
    let plant: PlantSpec = table(raw.plant, "plant", "model")?;
    let reference: ReferenceSpec = table(raw.reference, "reference", "kind")?;
    let controllers = raw
        .controllers
        .into_iter()
        .enumerate()
        .map(|(i, v)| controller(v, &format!("controllers[{i}]")))
        .collect::<Result<Vec<_>, _>>()?;
    let initial: InitialSpec = table(raw.initial, "initial", "")?;
    let metrics: MetricSettings = match raw.metrics {
        Some(v) => table(v, "metrics", "")?,
        None => MetricSettings::default(),
    };
    let obstacles = raw
        .obstacles
        .into_iter()
        .enumerate()
        .map(|(i, v)| obstacle(v, &format!("obstacles[{i}]")))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Scenario {
        robot_radius: raw.robot_radius,
        obstacles,
        name: raw.name,
        description: raw.description,
        dt: raw.dt,
        duration: raw.duration,
        integrator,
        seed: raw.seed,
        plant,
        reference,
        controllers,
        initial,
        metrics,
    })
}

/// One `[[controllers]]` entry: `name` is taken out, the rest is the tagged law.
fn controller(value: toml::Value, path: &str) -> Result<ControllerSpec, ScenarioError> {
    let toml::Value::Table(mut t) = value else {
        return Err(ScenarioError::Parse { path: path.into(), message: "expected a table".into() });
    };
    let name = match t.remove("name") {
        None => None,
        Some(toml::Value::String(s)) => Some(s),
        Some(_) => {
            return Err(ScenarioError::Parse {
                path: join(path, "name"),
                message: "expected a string".into(),
            })
        }
    };
    let law: ControllerLaw = table(toml::Value::Table(t), path, "kind")?;
    Ok(ControllerSpec { name: name.unwrap_or_else(|| law.kind().to_owned()), law })
}

/// One `[[obstacles]]` entry: its `shape` and `motion` tables, each parsed under its path.
fn obstacle(value: toml::Value, path: &str) -> Result<ObstacleSpec, ScenarioError> {
    let toml::Value::Table(mut t) = value else {
        return Err(ScenarioError::Parse { path: path.into(), message: "expected a table".into() });
    };
    let mut take = |key: &str| {
        t.remove(key).ok_or_else(|| ScenarioError::Parse {
            path: join(path, key),
            message: "required field is missing".into(),
        })
    };
    let (shape, motion) = (take("shape")?, take("motion")?);
    if let Some(key) = t.keys().next() {
        return Err(ScenarioError::Parse {
            path: join(path, key),
            message: "unknown field, expected `shape` or `motion`".into(),
        });
    }
    Ok(ObstacleSpec {
        shape: table(shape, &join(path, "shape"), "kind")?,
        motion: table(motion, &join(path, "motion"), "kind")?,
    })
}

/// Deserialises one table; `tag` is its tagging key (`kind`, `model`), empty for untagged ones.
fn table<T: serde::de::DeserializeOwned>(
    value: toml::Value,
    path: &str,
    tag: &str,
) -> Result<T, ScenarioError> {
    let tag_value = value.get(tag).and_then(|v| v.as_str()).map(str::to_owned);
    T::deserialize(value.clone()).map_err(|e| match refine(path, tag, tag_value.as_deref(), e.message()) {
        // serde's message names no key (a wrong type, an unknown variant of an enum-valued
        // field such as a diamond's `timing`): find the key it is about.
        ScenarioError::Parse { path: p, message } if p == path => {
            let path = culprit::<T>(&value, tag, e.message()).map_or(p, |key| join(path, &key));
            ScenarioError::Parse { path, message }
        }
        refined => refined,
    })
}

/// The key of `value` an error `message` is about: the first key (other than the tag) whose
/// removal changes the outcome of deserialising the table. Only runs on the error path.
fn culprit<T: serde::de::DeserializeOwned>(value: &toml::Value, tag: &str, message: &str) -> Option<String> {
    let t = value.as_table()?;
    t.keys()
        .filter(|k| k.as_str() != tag)
        .find(|k| {
            let mut rest = t.clone();
            rest.remove(k.as_str());
            T::deserialize(toml::Value::Table(rest)).map_or_else(|e| e.message() != message, |_| true)
        })
        .cloned()
}

/// Moves the key named by serde's standard messages into the path.
fn refine(path: &str, tag: &str, tag_value: Option<&str>, message: &str) -> ScenarioError {
    let parse = |path: String, message: String| ScenarioError::Parse { path, message };
    if let Some(key) = quoted(message, "missing field `") {
        return parse(join(path, key), "required field is missing".into());
    }
    if let Some(key) = quoted(message, "unknown field `") {
        let rest = message.split_once("`, ").map_or("", |(_, r)| r);
        return parse(
            join(path, key),
            format!("unknown field{}", if rest.is_empty() { "" } else { ", " }) + rest,
        );
    }
    if let Some(variant) = quoted(message, "unknown variant `") {
        // A tag of this table, or an enum-valued field inside it (e.g. a diamond's `timing`)?
        if !tag.is_empty() && tag_value == Some(variant) {
            let rest = message.split_once("`, ").map_or("", |(_, r)| r);
            return parse(join(path, tag), format!("unknown {tag} `{variant}`, {rest}"));
        }
    }
    parse(path.to_owned(), message.to_owned())
}

/// The text between `prefix` (which ends with a backtick) and the next backtick, if `message`
/// starts with `prefix`.
fn quoted<'a>(message: &'a str, prefix: &str) -> Option<&'a str> {
    message.strip_prefix(prefix)?.split('`').next()
}

/// An error of the top-level pass (syntax or top-level field): the path is taken from serde's
/// message or, failing that, from the line the error points at.
fn document_error(src: &str, e: &toml::de::Error) -> ScenarioError {
    let msg = e.message();
    if msg.starts_with("missing field `") || msg.starts_with("unknown field `") {
        return refine("", "", None, msg);
    }
    let path = e.span().and_then(|s| path_at(src, s.start)).unwrap_or_default();
    ScenarioError::Parse { path, message: e.to_string().trim_end().to_owned() }
}

/// The dotted key path of the line containing byte `pos`: the last table header before it
/// (`[t]`, or `[[t]]` counted as `t[i]`) and the bare key before `=` on that line.
fn path_at(src: &str, pos: usize) -> Option<String> {
    let mut section = String::new();
    let mut counts: Vec<(String, usize)> = Vec::new();
    let mut start = 0;
    for line in src.split_inclusive('\n') {
        let end = start + line.len();
        let text = line.trim();
        let is_header = text.starts_with('[');
        if is_header {
            section = if let Some(name) = text.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
                let name = name.trim().to_owned();
                let i = match counts.iter_mut().find(|(n, _)| *n == name) {
                    Some((_, c)) => {
                        *c += 1;
                        *c - 1
                    }
                    None => {
                        counts.push((name.clone(), 1));
                        0
                    }
                };
                format!("{name}[{i}]")
            } else {
                text.trim_start_matches('[').split(']').next().unwrap_or("").trim().to_owned()
            };
        }
        if pos < end || end == src.len() {
            if is_header {
                return (!section.is_empty()).then_some(section);
            }
            let key = text.split_once('=').map(|(k, _)| k.trim()).filter(|k| {
                !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
            });
            return match key {
                Some(k) => Some(join(&section, k)),
                None => (!section.is_empty()).then_some(section),
            };
        }
        start = end;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_of_a_line() {
        let src = "name = \"x\"\ndt = oops\n[reference]\nradius = 1\n[[controllers]]\nkind = 1\n[[controllers]]\nk = 2\n";
        let at = |needle: &str| path_at(src, src.find(needle).unwrap());
        assert_eq!(at("oops").as_deref(), Some("dt"));
        assert_eq!(at("radius").as_deref(), Some("reference.radius"));
        assert_eq!(at("kind").as_deref(), Some("controllers[0].kind"));
        assert_eq!(at("k = 2").as_deref(), Some("controllers[1].k"));
        assert_eq!(at("[reference]").as_deref(), Some("reference"));
    }

    #[test]
    fn refined_messages() {
        let e = refine(
            "reference",
            "kind",
            Some("circle"),
            "unknown field `radus`, expected `radius` or `omega`",
        );
        assert_eq!(e.to_string(), "reference.radus: unknown field, expected `radius` or `omega`");
        let e = refine("plant", "model", None, "missing field `model`");
        assert_eq!(e.to_string(), "plant.model: required field is missing");
        let e =
            refine("reference", "kind", Some("sq"), "unknown variant `sq`, expected `circle` or `spiral`");
        assert_eq!(e.to_string(), "reference.kind: unknown kind `sq`, expected `circle` or `spiral`");
        let e = refine("reference", "kind", Some("diamond"), "unknown variant `fast`, expected `smooth`");
        assert_eq!(e.to_string(), "reference: unknown variant `fast`, expected `smooth`");
    }
}
