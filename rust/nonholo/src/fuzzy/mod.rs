//! Mamdani fuzzy inference with fixed capacity (no allocator, `no_std`), and the rule bases of
//! the leader–follower formation method's three fuzzy controllers (spec `formation.md` §7.2,
//! §8, §9; see `docs/fuzzy.md`).
//!
//! - [`FuzzySet`]: triangles and trapezoids.
//! - [`Variable`]: a universe, whether inputs are clamped into it, up to [`MAX_SETS`] sets.
//! - [`Rule`]: antecedent and consequent set indices (data, not code).
//! - [`Mamdani`]: AND = min, implication = min (clipping), aggregation = max, and the centroid
//!   ([`Defuzz`]) on the spec's grid (361 points over the universe extended by 0.4 on both
//!   sides, so a single fired rule gives its set's peak) or exactly; the result clipped to the
//!   universe, 0 when no rule fires.
//! - [`FormationTable`]: the three controllers' tables as engines.
//! - [`TabulatedMamdani`] (`alloc`): an engine whose grid centroid is read from sums
//!   tabulated once per set (`O(log points)` per fired set; the same answer to rounding).
//!
//! ```
//! use nonholo::fuzzy::FormationTable;
//! let ttc = FormationTable::Tracking.engine::<f64>();
//! // The virtual robot 0.5 m away, 0.3 rad to the left: drive on and turn left.
//! let [v_c, w_c] = ttc.infer(&[0.5, 0.3]).unwrap();
//! assert!((v_c - 0.77).abs() < 0.02 && (w_c - 0.465).abs() < 0.02);
//! ```

mod engine;
mod set;
mod tables;
#[cfg(feature = "alloc")]
mod tabulated;

pub use engine::{
    Defuzz, Mamdani, Rule, Variable, ANY, MAX_GRID_POINTS, MAX_INPUTS, MAX_MAGNITUDE, MAX_OUTPUTS, MAX_RULES,
    MAX_SETS,
};
pub use set::{FuzzySet, Side};
pub use tables::FormationTable;
#[cfg(feature = "alloc")]
pub use tabulated::{TabulatedMamdani, MAX_TABULATED_POINTS};

#[cfg(test)]
mod tests;
