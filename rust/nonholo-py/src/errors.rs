//! The Python exception classes and the mapping of the core's [`Error`] onto them.
//!
//! The classes are defined once, in Python (`nonholo.errors`), because each subclasses both
//! `NonholoError` and a builtin (`ShapeError(NonholoError, ValueError)`, …), which
//! `create_exception!` cannot express. The native module imports them, so
//! `nonholo.ShapeError is nonholo.errors.ShapeError` and what Rust raises is exactly that class.

use pyo3::prelude::*;

use nonholo::error::Error;

pyo3::import_exception!(nonholo.errors, NonholoError);
pyo3::import_exception!(nonholo.errors, ShapeError);
pyo3::import_exception!(nonholo.errors, ParameterError);
pyo3::import_exception!(nonholo.errors, UnsupportedError);
pyo3::import_exception!(nonholo.errors, SolverError);

/// Maps a core error: bad or non-finite parameter → `ParameterError` (naming the field),
/// unsupported combination → `UnsupportedError`, singular map → `SolverError`.
pub(crate) fn core_err(e: Error) -> PyErr {
    match e {
        Error::InvalidParameter { .. } | Error::NonFinite { .. } => ParameterError::new_err(e.to_string()),
        Error::Unsupported { .. } => UnsupportedError::new_err(e.to_string()),
        Error::Singular { .. } => SolverError::new_err(e.to_string()),
    }
}

/// Extension to turn a core `Result` into a `PyResult`.
pub(crate) trait CoreResultExt<T> {
    /// Maps the error with [`core_err`].
    fn py(self) -> PyResult<T>;
}

impl<T> CoreResultExt<T> for nonholo::error::Result<T> {
    fn py(self) -> PyResult<T> {
        self.map_err(core_err)
    }
}

/// Imports `nonholo.errors` at module load, so a broken install fails at `import nonholo`
/// rather than when the first error is raised.
pub(crate) fn register_errors(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let errors = m.py().import("nonholo.errors")?;
    for name in ["NonholoError", "ShapeError", "ParameterError", "UnsupportedError", "SolverError"] {
        errors.getattr(name)?;
    }
    Ok(())
}
