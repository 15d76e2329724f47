//! Which sets of a variable can hold at `x` ([`SupportIndex`]): the sets' feet sorted once cut
//! the line into intervals, and each interval lists the sets whose support meets it, so an
//! input's nonzero memberships are found by counting the feet at or below `x` and evaluating
//! only those sets (at most three on a partition) instead of every set.

use super::engine::{Variable, MAX_SETS};
use crate::math::Real;

/// The held coordinates of one input: `(set, μ)` pairs, plus room for the rule grid's "any".
pub(super) type Held<T> = [(usize, T); MAX_SETS + 1];

// The candidate sets of an interval are a bit mask.
const _: () = assert!(MAX_SETS <= 8, "SupportIndex keeps candidate sets in a u8 mask");

/// The most distinct feet of a variable (two per set).
const MAX_FEET: usize = 2 * MAX_SETS;

/// A variable's sorted distinct feet `B_0 < … < B_{m−1}` (every set's `a` and `d`) and, for
/// each interval `k = #{B_j ≤ x}`, the mask of the sets `s` with `a_s ≤ B_{k−1} ≤ d_s`: the
/// only ones whose membership can be nonzero for `x` in `[B_{k−1}, B_k)` (a set starting at
/// `B_k` or later has `x < a`; one ending before `B_{k−1}` has `x > d`; below `B_0` none holds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SupportIndex<T> {
    feet: [T; MAX_FEET],
    n_feet: usize,
    candidates: [u8; MAX_FEET + 1],
}

impl<T: Real> SupportIndex<T> {
    /// The index of `var`'s sets.
    pub(super) fn new(var: &Variable<T>) -> Self {
        let sets = var.sets();
        let mut feet = [T::zero(); MAX_FEET];
        let mut n_feet = 0;
        for set in sets {
            let [a, _, _, d] = set.corners();
            for f in [a, d] {
                if !feet[..n_feet].contains(&f) {
                    feet[n_feet] = f;
                    n_feet += 1;
                }
            }
        }
        feet[..n_feet].sort_by(|a, b| a.partial_cmp(b).unwrap_or(core::cmp::Ordering::Equal));
        let mut candidates = [0u8; MAX_FEET + 1];
        for (k, mask) in candidates.iter_mut().enumerate().take(n_feet + 1).skip(1) {
            let edge = feet[k - 1];
            for (s, set) in sets.iter().enumerate() {
                let [a, _, _, d] = set.corners();
                if a <= edge && edge <= d {
                    *mask |= 1 << s;
                }
            }
        }
        Self { feet, n_feet, candidates }
    }

    /// The sets holding at `v` (already clamped as the variable says), in set order, with
    /// their memberships (the bits [`FuzzySet::membership`](super::FuzzySet::membership)
    /// gives); returns how many. Every set not listed has membership 0 at `v`.
    #[inline]
    pub(super) fn held(&self, var: &Variable<T>, v: T, out: &mut Held<T>) -> usize {
        let k = self.feet[..self.n_feet].iter().filter(|&&f| f <= v).count();
        let mut mask = self.candidates[k];
        let sets = var.sets();
        let mut n = 0;
        while mask != 0 {
            let s = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let m = sets[s].membership(v);
            if m > T::zero() {
                out[n] = (s, m);
                n += 1;
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fuzzy::{FormationTable, FuzzySet};
    use crate::math::SplitMix64;
    use alloc::vec::Vec;

    /// Every set of `var` with a nonzero membership at `v`, by scanning them all.
    fn scanned(var: &Variable<f64>, v: f64) -> Vec<(usize, u64)> {
        var.sets()
            .iter()
            .enumerate()
            .map(|(s, set)| (s, set.membership(v)))
            .filter(|&(_, m)| m > 0.0)
            .map(|(s, m)| (s, m.to_bits()))
            .collect()
    }

    #[test]
    fn the_index_finds_exactly_the_sets_that_hold() {
        let mut vars: Vec<Variable<f64>> =
            FormationTable::ALL.iter().flat_map(|t| t.engine::<f64>().inputs().to_vec()).collect();
        // Overlaps beyond neighbours, vertical edges, a set inside another, shared feet.
        vars.push(
            Variable::new(
                "v",
                -1.0,
                1.0,
                false,
                &[
                    FuzzySet::trap(-1.0, -1.0, 0.0, 0.5),
                    FuzzySet::tri(-0.5, 0.0, 0.5),
                    FuzzySet::trap(-0.2, 0.3, 0.3, 0.3),
                    FuzzySet::tri(0.5, 0.5, 1.0),
                    FuzzySet::trap(-0.5, 0.0, 1.0, 1.0),
                ],
            )
            .unwrap(),
        );
        let mut g = SplitMix64::new(3);
        for var in &vars {
            let index = SupportIndex::new(var);
            let (lo, hi) = var.universe();
            let mut probes: Vec<f64> = var.sets().iter().flat_map(|s| s.corners()).collect();
            let around: Vec<f64> = probes.iter().flat_map(|&c| [c.next_down(), c.next_up()]).collect();
            probes.extend(around);
            probes.extend([lo - 1.0, hi + 1.0, -1e6, 1e6]);
            probes.extend((0..20_000).map(|_| g.range(lo - 0.5 * (hi - lo), hi + 0.5 * (hi - lo))));
            for v in probes {
                let mut held = [(0, 0.0f64); MAX_SETS + 1];
                let n = index.held(var, v, &mut held);
                let found: Vec<(usize, u64)> = held[..n].iter().map(|&(s, m)| (s, m.to_bits())).collect();
                assert_eq!(found, scanned(var, v), "v = {v}");
            }
        }
    }
}
