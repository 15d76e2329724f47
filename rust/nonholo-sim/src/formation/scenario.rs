//! [`FormationScenario`]: a base formation (`[formation]`) and the variants compared on it
//! (`[[variants]]`: a `name` and any fields of `[formation]` to change, e.g. `ttc`, `mode`),
//! each run from every start row; the built-ins `formation-*` (formation §14, §18 item 13).

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use super::record::{FormationMetricSettings, FormationTrajectory, Record};
use super::sim::{FormationSim, MAX_STEPS};
use super::spec::FormationSpec;
use crate::system::checked::from_value;
use crate::system::SpecError;

/// A formation experiment (schema: `docs/scenarios.md`, "Formation scenarios").
///
/// ```
/// use nonholo_sim::formation::FormationScenario;
/// let sc = FormationScenario::from_toml_str(r#"
///     name = "two"
///     description = "PN with and without the fix"
///     duration = 5.0
///     [formation]
///     ttc = "pn"
///     [[variants]]
///     name = "PN + fix"
///     [[variants]]
///     name = "plain PN"
///     pn_fix = false
/// "#).unwrap();
/// let result = sc.run().unwrap();
/// assert_eq!(result.runs.len(), 2);
/// let err = FormationScenario::from_toml_str(&sc.to_toml_string().unwrap().replace("pn_fix = false", "pn_fix = 3")).unwrap_err();
/// assert!(err.to_string().starts_with("variants[1].pn_fix"), "{err}");
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FormationScenario {
    /// Short identifier (`formation-corridor`).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Simulated time \[s\]; the run has `round(duration / dt)` steps.
    pub duration: f64,
    /// The base formation ([`FormationSpec`] fields).
    pub formation: toml::Table,
    /// The compared variants: `name` plus the `[formation]` fields they change. Default: one
    /// variant, the base (named after its `ttc`).
    #[serde(default)]
    pub variants: Vec<toml::Table>,
    /// Start rows, one formation each (`K` poses); default the base's `starts`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub starts: Vec<Vec<[f64; 3]>>,
    /// Metric settings.
    #[serde(default)]
    pub metrics: FormationMetricSettings,
}

/// One variant's run: its label, spec and trajectory.
#[derive(Debug, Clone)]
pub struct FormationRun {
    /// The variant's name.
    pub label: String,
    /// Its formation.
    pub spec: FormationSpec,
    /// What it did (every start row).
    pub trajectory: FormationTrajectory,
}

/// Every variant's run.
#[derive(Debug, Clone)]
pub struct FormationScenarioResult {
    /// The scenario's name.
    pub name: String,
    /// The runs, in variant order.
    pub runs: Vec<FormationRun>,
}

impl FormationScenario {
    /// Parses and validates a formation scenario.
    ///
    /// # Errors
    /// [`SpecError`] naming the field.
    pub fn from_toml_str(src: &str) -> Result<Self, SpecError> {
        let value: toml::Value = toml::from_str(src)
            .map_err(|e| SpecError::Parse { path: String::new(), message: e.to_string() })?;
        Self::from_value(value)
    }

    /// Parses and validates a formation scenario from a TOML value (a Python dict).
    ///
    /// # Errors
    /// [`SpecError`] naming the field.
    pub fn from_value(value: toml::Value) -> Result<Self, SpecError> {
        let sc: Self = from_value(value, "", "")?;
        sc.validate()?;
        Ok(sc)
    }

    /// The scenario as TOML text.
    ///
    /// # Errors
    /// [`SpecError::Parse`] when a value has no TOML form (not expected).
    pub fn to_toml_string(&self) -> Result<String, SpecError> {
        toml::to_string(self).map_err(|e| SpecError::Parse { path: String::new(), message: e.to_string() })
    }

    /// The base formation.
    ///
    /// # Errors
    /// [`SpecError`] at `formation.…`.
    pub fn base(&self) -> Result<FormationSpec, SpecError> {
        from_value(toml::Value::Table(self.formation.clone()), "formation", "")
    }

    /// Every variant's `(label, spec)`.
    ///
    /// # Errors
    /// [`SpecError`] at `variants[i].…`.
    pub fn variants(&self) -> Result<Vec<(String, FormationSpec)>, SpecError> {
        let base = self.base()?;
        if self.variants.is_empty() {
            return Ok(vec![(base.label(), base)]);
        }
        let mut out: Vec<(String, FormationSpec)> = Vec::with_capacity(self.variants.len());
        for (i, v) in self.variants.iter().enumerate() {
            let path = format!("variants[{i}]");
            let mut table = self.formation.clone();
            let mut label = None;
            for (key, value) in v {
                if key == "name" {
                    label = value.as_str().map(str::to_owned);
                    if label.is_none() {
                        return Err(SpecError::invalid(format!("{path}.name"), "must be a string"));
                    }
                } else {
                    table.insert(key.clone(), value.clone());
                }
            }
            let spec: FormationSpec = from_value(toml::Value::Table(table), &path, "")?;
            let label = label.unwrap_or_else(|| spec.label());
            if label.trim().is_empty() || label.contains(['\n', '\r']) {
                return Err(SpecError::invalid(format!("{path}.name"), "must be one non-empty line"));
            }
            if out.iter().any(|(l, _)| *l == label) {
                return Err(SpecError::invalid(format!("{path}.name"), format!("duplicate label `{label}`")));
            }
            out.push((label, spec));
        }
        Ok(out)
    }

    /// Steps of a variant, `round(duration / dt)`.
    pub fn steps_for(&self, spec: &FormationSpec) -> usize {
        let dt = spec.dt.unwrap_or(0.01);
        let s = (self.duration / dt).round();
        if s.is_finite() && s > 0.0 {
            (s as usize).min(MAX_STEPS + 1)
        } else {
            0
        }
    }

    /// Checks every field (builds every variant).
    ///
    /// # Errors
    /// The first problem, naming the field.
    pub fn validate(&self) -> Result<(), SpecError> {
        for (field, s) in [("name", &self.name), ("description", &self.description)] {
            if s.trim().is_empty() || s.contains(['\n', '\r']) {
                return Err(SpecError::invalid(field, "must be one non-empty line"));
            }
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(SpecError::invalid("duration", "must be a finite number > 0"));
        }
        for (i, (_, spec)) in self.variants()?.iter().enumerate() {
            let path =
                if self.variants.is_empty() { "formation".to_owned() } else { format!("variants[{i}]") };
            spec.validate().map_err(|e| e.under(&path))?;
            spec.field().map_err(|e| e.under(&path))?;
            let steps = self.steps_for(spec);
            if steps == 0 || steps > MAX_STEPS {
                return Err(SpecError::invalid(
                    "duration",
                    format!("duration / dt must give 1..={MAX_STEPS} steps"),
                ));
            }
            let rows = if self.starts.is_empty() { vec![spec.starts.clone()] } else { self.starts.clone() };
            for (e, row) in rows.iter().enumerate() {
                let at =
                    if self.starts.is_empty() { format!("{path}.starts") } else { format!("starts[{e}]") };
                spec.check_starts(row, &at)?;
            }
        }
        Ok(())
    }

    /// Runs every variant from every start row (full record, formations in parallel).
    ///
    /// # Errors
    /// As [`FormationScenario::validate`].
    pub fn run(&self) -> Result<FormationScenarioResult, SpecError> {
        let mut runs = Vec::new();
        for (label, spec) in self.variants()? {
            let starts = (!self.starts.is_empty()).then(|| self.starts.clone());
            let sim = FormationSim::new(&spec, starts)?.with_metrics(self.metrics);
            let trajectory = sim.rollout(self.steps_for(&spec), Record::Full, true)?;
            runs.push(FormationRun { label, spec, trajectory });
        }
        Ok(FormationScenarioResult { name: self.name.clone(), runs })
    }

    /// The built-in formation scenario `name`.
    pub fn builtin(name: &str) -> Option<Self> {
        parsed().iter().find(|(n, _)| *n == name).map(|(_, s)| s.clone())
    }

    /// The TOML source of the built-in `name`.
    pub fn builtin_source(name: &str) -> Option<&'static str> {
        SOURCES.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
    }
}

/// The built-in formation scenarios' `(name, TOML)`.
const SOURCES: &[(&str, &str)] = &[
    ("formation-open", include_str!("../../scenarios/formation-open.toml")),
    ("formation-corridor", include_str!("../../scenarios/formation-corridor.toml")),
    ("formation-moving", include_str!("../../scenarios/formation-moving.toml")),
    ("formation-sharp-turn", include_str!("../../scenarios/formation-sharp-turn.toml")),
    ("formation-spherical", include_str!("../../scenarios/formation-spherical.toml")),
];

fn parsed() -> &'static [(&'static str, FormationScenario)] {
    static PARSED: OnceLock<Vec<(&'static str, FormationScenario)>> = OnceLock::new();
    PARSED.get_or_init(|| crate::scenario::parse_all(SOURCES, FormationScenario::from_toml_str))
}

/// `(name, description)` of every built-in formation scenario.
pub fn builtin_formation_scenarios() -> Vec<(&'static str, &'static str)> {
    parsed().iter().map(|(n, s)| (*n, s.description.as_str())).collect()
}
