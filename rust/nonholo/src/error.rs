//! The core's error type: small, `Copy`, and free of allocation so it works under `no_std`.
//!
//! Solver outcomes are *not* errors: they travel as [`crate::control::ControlStatus`] data. An
//! [`Error`] means a broken invariant (bad parameter, non-finite state, singular map).

use core::fmt;

/// What went wrong; every variant names the offending field or quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error {
    /// A parameter is out of its valid range (`field`, and why).
    InvalidParameter {
        /// Name of the parameter, as the user spells it (e.g. `"wheel_radius"`).
        field: &'static str,
        /// Why it was refused (e.g. `"must be > 0"`).
        reason: &'static str,
    },
    /// A value that must be finite is NaN or infinite.
    NonFinite {
        /// Name of the value (e.g. `"state"`, `"input"`, `"dt"`).
        field: &'static str,
    },
    /// A map that must be inverted is singular at this point (e.g. the decoupling matrix).
    Singular {
        /// Which map.
        what: &'static str,
    },
    /// The requested combination is not supported (e.g. exact arcs for a model without them).
    Unsupported {
        /// What was asked for.
        what: &'static str,
    },
}

/// The core's result alias.
pub type Result<T> = core::result::Result<T, Error>;

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { field, reason } => write!(f, "invalid parameter `{field}`: {reason}"),
            Error::NonFinite { field } => write!(f, "`{field}` contains NaN or infinity"),
            Error::Singular { what } => write!(f, "singular {what}"),
            Error::Unsupported { what } => write!(f, "unsupported: {what}"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Error {}

/// Checks that a scalar parameter is finite.
///
/// # Errors
/// [`Error::NonFinite`] naming `field`.
pub fn check_finite<T: crate::math::Real>(field: &'static str, v: T) -> Result<T> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::NonFinite { field })
    }
}

/// The largest magnitude of a world quantity — a position, a length, a speed \[SI\], a time or
/// a time span \[s\] — the geometry accepts: `10⁹` (a million kilometres, thirty years). Every
/// quantity the geometry forms from such values (squared distances, speed × time, their sums)
/// stays far inside `f64`'s range, so a distance, a normal or a contact time is never `inf` or
/// NaN by overflow; beyond it a parameter is an [`Error::InvalidParameter`].
pub const MAX_MAGNITUDE: f64 = 1e9;

/// Checks that a world quantity is finite and at most [`MAX_MAGNITUDE`] in magnitude.
///
/// # Errors
/// [`Error::NonFinite`] or [`Error::InvalidParameter`] naming `field`.
pub fn check_magnitude(field: &'static str, v: f64) -> Result<f64> {
    if !v.is_finite() {
        return Err(Error::NonFinite { field });
    }
    if v.abs() > MAX_MAGNITUDE {
        return Err(Error::InvalidParameter { field, reason: "magnitude above 1e9 (the world bound)" });
    }
    Ok(v)
}

/// The smallest scale parameter (a wheel radius, a mass, an inertia) a model accepts: `10⁻⁹`
/// in SI units. Divided into world quantities within [`MAX_MAGNITUDE`], it keeps every rate
/// and acceleration finite.
pub const MIN_SCALE: f64 = 1e-9;

/// Checks a scale parameter: finite and in `[MIN_SCALE, MAX_MAGNITUDE]`.
///
/// # Errors
/// [`Error::NonFinite`] or [`Error::InvalidParameter`] naming `field`.
pub fn check_scale<T: crate::math::Real>(field: &'static str, v: T) -> Result<T> {
    check_finite(field, v)?;
    if (MIN_SCALE..=MAX_MAGNITUDE).contains(&v.to_f64()) {
        Ok(v)
    } else {
        Err(Error::InvalidParameter { field, reason: "must be in [1e-9, 1e9]" })
    }
}

/// Checks a non-negative world quantity: finite and in `[0, MAX_MAGNITUDE]`.
///
/// # Errors
/// [`Error::NonFinite`] or [`Error::InvalidParameter`] naming `field`.
pub fn check_bounded_non_negative<T: crate::math::Real>(field: &'static str, v: T) -> Result<T> {
    check_finite(field, v)?;
    if (0.0..=MAX_MAGNITUDE).contains(&v.to_f64()) {
        Ok(v)
    } else {
        Err(Error::InvalidParameter { field, reason: "must be in [0, 1e9]" })
    }
}

/// Checks that a scalar parameter is finite and strictly positive.
///
/// # Errors
/// [`Error::NonFinite`] or [`Error::InvalidParameter`] naming `field`.
pub fn check_positive<T: crate::math::Real>(field: &'static str, v: T) -> Result<T> {
    check_finite(field, v)?;
    if v > T::zero() {
        Ok(v)
    } else {
        Err(Error::InvalidParameter { field, reason: "must be > 0" })
    }
}
