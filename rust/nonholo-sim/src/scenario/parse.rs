//! TOML text → [`Scenario`], with field paths in every error: syntax errors name the key of
//! the line they point at, everything else goes through the system layer's checked loader
//! ([`crate::system::checked`]).

use crate::scenario::Scenario;
use crate::system::checked::{from_value, refine};
use crate::system::{join, SpecError};

/// Parses (but does not validate) a scenario document.
pub(crate) fn parse(src: &str) -> Result<Scenario, SpecError> {
    let value: toml::Value = toml::from_str(src).map_err(|e| document_error(src, &e))?;
    from_value(value, "", "")
}

/// An error of the top-level pass (syntax or top-level field): the path is taken from serde's
/// message or, failing that, from the line the error points at.
fn document_error(src: &str, e: &toml::de::Error) -> SpecError {
    let msg = e.message();
    if msg.starts_with("missing field `") || msg.starts_with("unknown field `") {
        return refine("", "", None, msg);
    }
    let path = e.span().and_then(|s| path_at(src, s.start)).unwrap_or_default();
    SpecError::Parse { path, message: e.to_string().trim_end().to_owned() }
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
}
