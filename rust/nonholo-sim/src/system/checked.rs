//! Specs from dynamic data (a TOML table, a Python dict) with the path of every error.
//!
//! [`from_value`] deserialises a spec from a [`toml::Value`] (the interchange of scenario files
//! and of the Python bindings) in two checks:
//!
//! 1. **Structure**: serde, tracked by `serde_path_to_error`, so a wrong type or a missing
//!    field names its path (`controllers[1].gains`); serde's messages naming a key (unknown or
//!    missing field, unknown `kind`) have the key moved into the path, and a message that
//!    names none is traced to the key whose removal changes the outcome.
//! 2. **Unknown keys**: the spec is serialised back and every key of the input that is not in
//!    the canonical form is an error naming its path. This catches misspellings in flattened
//!    settings (where serde's `deny_unknown_fields` cannot be used) the same way as anywhere.
//!
//! Values out of range are not checked here: building the spec (the core constructors) does,
//! and the registry names the field.

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::error::{join, SpecError};

/// Deserialises `T` from `value` (the table at `path`, `""` for the document), rejecting
/// unknown keys. `tag` names the table's tagging key (`kind`, `model`; `""` for none), used to
/// word an unknown tag.
///
/// # Errors
/// [`SpecError::Parse`] naming the field.
pub fn from_value<T: DeserializeOwned + Serialize>(
    value: toml::Value,
    path: &str,
    tag: &str,
) -> Result<T, SpecError> {
    let spec: T = structure(&value, path, tag)?;
    let canonical = toml::Value::try_from(&spec).map_err(|e| SpecError::Parse {
        path: path.to_owned(),
        message: format!("internal error: cannot serialise the spec back: {e}"),
    })?;
    unknown_keys(&value, &canonical, path)?;
    Ok(spec)
}

/// Check 1: serde with paths.
fn structure<T: DeserializeOwned>(value: &toml::Value, path: &str, tag: &str) -> Result<T, SpecError> {
    let tracked = serde_path_to_error::deserialize::<_, T>(value.clone());
    let e = match tracked {
        Ok(spec) => return Ok(spec),
        Err(e) => e,
    };
    let inner = e.path().to_string();
    let mut inner = if inner == "." { String::new() } else { inner };
    let message = e.inner().to_string();
    // serde_path_to_error's path of an unknown field ends with that field: refine adds it.
    if let Some(key) = quoted(&message, "unknown field `") {
        if let Some(parent) = inner.strip_suffix(key) {
            inner = parent.trim_end_matches('.').to_owned();
        }
    }
    let at = join_path(path, &inner);
    let message = message.lines().next().unwrap_or_default().to_owned();
    // An unknown tag (`kind`, `model`): the path already ends at it.
    if let (Some(variant), Some(seg)) = (quoted(&message, "unknown variant `"), inner.rsplit('.').next()) {
        let here = lookup(value, &inner).and_then(|v| v.as_str());
        if matches!(seg, "kind" | "model") && here == Some(variant) {
            let rest = message.split_once("`, ").map_or("", |(_, r)| r);
            return Err(SpecError::Parse { path: at, message: format!("unknown {seg} `{variant}`, {rest}") });
        }
    }
    // The table the error is in, and its tagging key (the document's own tag for the top).
    let table = lookup(value, &inner);
    let table_tag = if inner.is_empty() { tag } else { "kind" };
    // A missing key that this table has: it is missing from a nested table that serde lost
    // track of (inside flattened settings), found by removing keys.
    if let (Some(key), Some(t)) = (quoted(&message, "missing field `"), table) {
        if t.get(key).is_some() {
            if let Some(k) = culprit::<T>(value, &inner, t, table_tag, &message) {
                return Err(SpecError::Parse {
                    path: join(&join(&at, &k), key),
                    message: "required field is missing".into(),
                });
            }
        }
    }
    Err(
        match refine(&at, table_tag, table.and_then(|t| t.get(table_tag)).and_then(|v| v.as_str()), &message)
        {
            SpecError::Parse { path: p, message } if p == at => {
                let key = table.and_then(|t| culprit::<T>(value, &inner, t, table_tag, &message));
                SpecError::Parse { path: key.map_or(p, |k| join(&at, &k)), message }
            }
            refined => refined,
        },
    )
}

/// `prefix` followed by a serde path (`a.b[2].c`, possibly empty).
fn join_path(prefix: &str, inner: &str) -> String {
    match (prefix.is_empty(), inner.is_empty()) {
        (_, true) => prefix.to_owned(),
        (true, false) => inner.to_owned(),
        (false, false) if inner.starts_with('[') => format!("{prefix}{inner}"),
        (false, false) => format!("{prefix}.{inner}"),
    }
}

/// The value at a serde path (`a.b[2].c`) inside `value`.
fn lookup<'v>(value: &'v toml::Value, path: &str) -> Option<&'v toml::Value> {
    let mut v = value;
    for part in path.split('.').filter(|p| !p.is_empty()) {
        let (key, rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if !key.is_empty() {
            v = v.get(key)?;
        }
        for idx in rest.split('[').filter(|s| !s.is_empty()) {
            v = v.get(idx.trim_end_matches(']').parse::<usize>().ok()?)?;
        }
    }
    Some(v)
}

/// The key of the table `t` (at serde path `inner` of `document`) an error `message` is about:
/// the first key (other than the tag) whose removal changes the outcome of deserialising the
/// document. Only runs on the error path.
fn culprit<T: DeserializeOwned>(
    document: &toml::Value,
    inner: &str,
    t: &toml::Value,
    tag: &str,
    message: &str,
) -> Option<String> {
    let table = t.as_table()?;
    // An unknown variant of an enum-valued field: the key holding that string.
    if let Some(variant) = quoted(message, "unknown variant `") {
        if let Some((k, _)) = table.iter().find(|(_, v)| v.as_str() == Some(variant)) {
            return Some(k.clone());
        }
    }
    // Removing a tagging key always changes the outcome: never blame it.
    let keys: Vec<String> = table
        .keys()
        .filter(|k| k.as_str() != tag && !matches!(k.as_str(), "kind" | "model"))
        .cloned()
        .collect();
    keys.into_iter().find(|k| {
        let mut doc = document.clone();
        if let Some(toml::Value::Table(tab)) = lookup_mut(&mut doc, inner) {
            tab.remove(k.as_str());
        }
        let outcome = T::deserialize(doc);
        outcome.map_or_else(|e| e.to_string().lines().next().unwrap_or_default() != message, |_| true)
    })
}

/// [`lookup`], mutably.
fn lookup_mut<'v>(value: &'v mut toml::Value, path: &str) -> Option<&'v mut toml::Value> {
    let mut v = value;
    for part in path.split('.').filter(|p| !p.is_empty()) {
        let (key, rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if !key.is_empty() {
            v = v.get_mut(key)?;
        }
        for idx in rest.split('[').filter(|s| !s.is_empty()) {
            v = v.get_mut(idx.trim_end_matches(']').parse::<usize>().ok()?)?;
        }
    }
    Some(v)
}

/// Moves the key named by serde's standard messages into the path.
pub(crate) fn refine(path: &str, tag: &str, tag_value: Option<&str>, message: &str) -> SpecError {
    let parse = |path: String, message: String| SpecError::Parse { path, message };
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
    // A core validation run while deserialising (waypoints): `invalid parameter `f`: why`.
    if let Some(field) = quoted(message, "invalid parameter `") {
        let reason = message.split_once("`: ").map_or("", |(_, r)| r);
        return parse(join(path, field), reason.to_owned());
    }
    parse(path.to_owned(), message.to_owned())
}

/// The text between `prefix` (which ends with a backtick) and the next backtick, if `message`
/// starts with `prefix`.
fn quoted<'a>(message: &'a str, prefix: &str) -> Option<&'a str> {
    message.strip_prefix(prefix)?.split('`').next()
}

/// Check 2: every key of `input` must be in `canonical` (recursively through tables and
/// arrays of the same length).
fn unknown_keys(input: &toml::Value, canonical: &toml::Value, path: &str) -> Result<(), SpecError> {
    match (input, canonical) {
        (toml::Value::Table(i), toml::Value::Table(c)) => {
            for (k, v) in i {
                let at = join(path, k);
                match c.get(k) {
                    Some(cv) => unknown_keys(v, cv, &at)?,
                    None => {
                        let known: Vec<String> = c.keys().map(|k| format!("`{k}`")).collect();
                        return Err(SpecError::Parse {
                            path: at,
                            message: format!("unknown field, expected one of {}", known.join(", ")),
                        });
                    }
                }
            }
            Ok(())
        }
        (toml::Value::Array(i), toml::Value::Array(c)) if i.len() == c.len() => {
            for (n, (v, cv)) in i.iter().zip(c).enumerate() {
                unknown_keys(v, cv, &format!("{path}[{n}]"))?;
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let e = refine(
            "reference",
            "kind",
            Some("waypoints"),
            "invalid parameter `times`: must be strictly increasing",
        );
        assert_eq!(e.to_string(), "reference.times: must be strictly increasing");
    }

    #[test]
    fn a_tag_missing_from_a_nested_table_is_found() {
        use crate::system::ControllerSpec;
        let v: toml::Value =
            toml::from_str("kind = \"taylor_predictive\"\ntracking_point = { lookahead = 0.1 }").unwrap();
        let e = from_value::<ControllerSpec>(v, "controllers[0]", "kind").unwrap_err();
        assert_eq!(e.path(), "controllers[0].tracking_point.kind");
        assert_eq!(e.to_string(), "controllers[0].tracking_point.kind: required field is missing");
    }

    #[test]
    fn paths_join() {
        assert_eq!(join_path("controllers[1]", "gains"), "controllers[1].gains");
        assert_eq!(join_path("", "a[2].b"), "a[2].b");
        assert_eq!(join_path("x", "[3]"), "x[3]");
        let v: toml::Value = toml::from_str("a = [{ b = 1 }, { b = 2, c = { d = 3 } }]").unwrap();
        assert_eq!(lookup(&v, "a[1].c").and_then(|t| t.get("d")).and_then(|d| d.as_integer()), Some(3));
    }
}
