//! [`SpecError`]: what is wrong with a system, scenario or controller spec, and where (the
//! field path).

use std::fmt;
use std::path::PathBuf;

/// Why a spec (a scenario file, a system, a controller) could not be read, validated or run. Every variant but [`SpecError::Io`]
/// carries the dotted path of the offending field (`"reference.radius"`,
/// `"controllers[1].gains"`, `"initial.states[2]"`; empty for the document as a whole), and
/// `Display` starts with it: `reference.radius: must be > 0`.
#[derive(Debug)]
#[non_exhaustive]
pub enum SpecError {
    /// The file could not be read.
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// TOML syntax error, or a value of the wrong shape: unknown or missing field, unknown
    /// `kind`/`model`, wrong type. `message` is the TOML/serde message (for syntax errors it
    /// includes the line, column and a snippet).
    Parse {
        /// Field path (as precise as the error allows).
        path: String,
        /// What the parser said.
        message: String,
    },
    /// A value of the right type that is not acceptable (checked by this module).
    Invalid {
        /// Field path.
        path: String,
        /// Why, e.g. `"at least one controller is required"`.
        reason: String,
    },
    /// A core constructor refused a value (`nonholo::error::Error`); the full path is `path`
    /// followed by the core error's field, see [`SpecError::path`].
    Core {
        /// The table the value came from (e.g. `"reference"`, `"controllers[0]"`; empty for
        /// top-level fields such as `dt`).
        path: String,
        /// The core error.
        source: nonholo::error::Error,
    },
}

impl SpecError {
    /// The dotted path of the offending field (empty when the error concerns the whole
    /// document, and for [`SpecError::Io`]).
    ///
    /// ```
    /// use nonholo_sim::system::SpecError;
    /// let e = SpecError::Core {
    ///     path: "reference".into(),
    ///     source: nonholo::error::Error::InvalidParameter { field: "radius", reason: "must be > 0" },
    /// };
    /// assert_eq!(e.path(), "reference.radius");
    /// assert_eq!(e.to_string(), "reference.radius: must be > 0");
    /// ```
    pub fn path(&self) -> String {
        use nonholo::error::Error as E;
        match self {
            Self::Io { .. } => String::new(),
            Self::Parse { path, .. } | Self::Invalid { path, .. } => path.clone(),
            Self::Core { path, source } => match source {
                E::InvalidParameter { field, .. } | E::NonFinite { field } => join(path, field),
                _ => path.clone(),
            },
        }
    }

    /// A [`SpecError::Invalid`] at `path`.
    pub fn invalid(path: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid { path: path.into(), reason: reason.into() }
    }

    /// The same error, with its path moved under `prefix` (for tables nested in others).
    pub fn under(self, prefix: &str) -> Self {
        match self {
            Self::Core { path, source } => Self::Core { path: join(prefix, &path), source },
            Self::Parse { path, message } => Self::Parse { path: join(prefix, &path), message },
            Self::Invalid { path, reason } => Self::Invalid { path: join(prefix, &path), reason },
            io @ Self::Io { .. } => io,
        }
    }

    /// A closure wrapping core errors of the table at `path`.
    pub fn core(path: &str) -> impl Fn(nonholo::error::Error) -> Self + '_ {
        move |source| Self::Core { path: path.to_owned(), source }
    }
}

/// `prefix.field`, or `field` at the top level.
pub(crate) fn join(prefix: &str, field: &str) -> String {
    if field.is_empty() {
        prefix.to_owned()
    } else if prefix.is_empty() {
        field.to_owned()
    } else {
        format!("{prefix}.{field}")
    }
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use nonholo::error::Error as E;
        let path = self.path();
        let lead = |f: &mut fmt::Formatter<'_>| if path.is_empty() { Ok(()) } else { write!(f, "{path}: ") };
        match self {
            Self::Io { file, source } => write!(f, "cannot read scenario file {}: {source}", file.display()),
            Self::Parse { message, .. } => {
                lead(f)?;
                f.write_str(message)
            }
            Self::Invalid { reason, .. } => {
                lead(f)?;
                f.write_str(reason)
            }
            Self::Core { source, .. } => {
                lead(f)?;
                match source {
                    E::InvalidParameter { reason, .. } => f.write_str(reason),
                    E::NonFinite { .. } => f.write_str("must be finite (got NaN or infinity)"),
                    E::Singular { what } => write!(f, "singular {what}"),
                    E::Unsupported { what } => write!(f, "unsupported: {what}"),
                }
            }
        }
    }
}

impl std::error::Error for SpecError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            Self::Core { source, .. } => Some(source),
            _ => None,
        }
    }
}
