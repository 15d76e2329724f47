//! The crate's linear-algebra vocabulary: the only module that names nalgebra's dynamic types.

pub use nalgebra::{DMatrix, DVector};
pub use nonholo::math::{SMatrix, SVector, Vector2, Vector3};
