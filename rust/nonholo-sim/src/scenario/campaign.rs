//! Seeded generators of scenario parts: random start states drawn from the scenario's `seed`,
//! environment by environment from independent streams, so a start does not depend on how many
//! others were drawn or on the schedule.

use nonholo::error::{check_finite, Error, Result};
use nonholo::math::SplitMix64;
use serde::{Deserialize, Serialize};

/// `[initial] random = { count, low, high }`: `count` environments whose agents start at
/// uniform random states in the box `low … high` (one bound per state component, the same box
/// for every agent). Environment `e` draws from [`SplitMix64::stream`]`(seed, e)`.
///
/// ```
/// use nonholo_sim::scenario::RandomStarts;
/// let r = RandomStarts { count: 3, low: vec![-1.0, -1.0, 0.0], high: vec![1.0, 1.0, 0.5] };
/// let rows = r.draw(7, 1).unwrap();
/// assert_eq!(rows.len(), 3);
/// assert!(rows.iter().all(|x| x.len() == 3 && x[2] >= 0.0 && x[2] < 0.5));
/// assert_eq!(rows, r.draw(7, 1).unwrap()); // seeded
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomStarts {
    /// Number of environments (1 … 1 000 000).
    pub count: usize,
    /// Lower corner of the box, one value per state component.
    pub low: Vec<f64>,
    /// Upper corner (`>= low`).
    pub high: Vec<f64>,
}

/// The most random environments a scenario may ask for.
pub const MAX_RANDOM_STARTS: usize = 1_000_000;

impl RandomStarts {
    /// The start rows (`count` rows of `agents · low.len()` values).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `count`, `low` or `high`.
    pub fn draw(&self, seed: u64, agents: usize) -> Result<Vec<Vec<f64>>> {
        if self.count == 0 || self.count > MAX_RANDOM_STARTS {
            return Err(Error::InvalidParameter { field: "count", reason: "must be in 1 ..= 1000000" });
        }
        if self.low.len() != self.high.len() {
            return Err(Error::InvalidParameter { field: "high", reason: "must have as many values as low" });
        }
        for (&lo, &hi) in self.low.iter().zip(&self.high) {
            check_finite("low", lo)?;
            check_finite("high", hi)?;
            if hi < lo {
                return Err(Error::InvalidParameter { field: "high", reason: "must be >= low" });
            }
        }
        Ok((0..self.count)
            .map(|e| {
                let mut g = SplitMix64::stream(seed, e as u64);
                (0..agents)
                    .flat_map(|_| {
                        self.low.iter().zip(&self.high).map(|(&lo, &hi)| g.range(lo, hi)).collect::<Vec<_>>()
                    })
                    .collect()
            })
            .collect())
    }
}
