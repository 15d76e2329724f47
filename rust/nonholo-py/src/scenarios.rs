//! Scenarios: built-in and TOML-file experiments (`nonholo_sim::scenario`).

use pyo3::prelude::*;

pub(crate) fn register_scenarios(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
