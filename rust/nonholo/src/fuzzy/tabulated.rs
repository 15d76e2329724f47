//! The grid centroid from tabulated sums (`alloc`): the same sums as [`Mamdani`]'s
//! [`Defuzz::Grid`], answered in `O(log points)` per fired set instead of walking the
//! aggregate's knots (`docs/fuzzy.md`, "Tabulated grid sums").
//!
//! For one set `s` clipped at `h`, `Σ_j min(h, μ_s(y_j))` over the grid points is
//! `Σ_{μ_j < h} μ_j + h · #{μ_j ≥ h}`: with the set's nonzero memberships sorted once and their
//! prefix sums kept, a binary search for `h` gives it, and the moment `Σ y_j min(h, μ_j)` the
//! same way. Where the sets of an output overlap only their neighbours (a partition, as every
//! formation table), `Σ max(A, B) = Σ A + Σ B − Σ min(A, B)` and `min(A, B) = min(h_s, h_t,
//! min(μ_s, μ_t))` is one more tabulated clip of the pair's pointwise minimum. An output whose
//! sets overlap more than that, or an engine with [`Defuzz::Exact`] or a grid of more than
//! [`MAX_TABULATED_POINTS`], keeps the closed form.

use alloc::vec::Vec;

use super::engine::{Defuzz, Levels, Mamdani, ANY, MAX_INPUTS, MAX_OUTPUTS, MAX_SETS};
use super::FuzzySet;
use crate::error::Result;
use crate::math::Real;

/// The largest grid tabulated (the tables hold about four values per point and set).
pub const MAX_TABULATED_POINTS: usize = 4097;

/// The fixed window [`ClipSums::rank`] compares at once (`mu` is padded by as many `+∞`).
const WINDOW: usize = 8;

/// One clipped function's grid sums: its nonzero grid values sorted ascending, with the sums
/// below and above each.
#[derive(Debug, Clone, PartialEq)]
struct ClipSums<T> {
    /// `μ_j`, ascending, then [`WINDOW`] values `+∞` (never below any `h`).
    mu: Vec<T>,
    /// The number of values `μ_j` (without the padding).
    len: usize,
    /// `Σ_{i<k} μ_i` (`len + 1` entries).
    below_mu: Vec<T>,
    /// `Σ_{i<k} y_i μ_i`.
    below_moment: Vec<T>,
    /// `Σ_{i≥k} y_i`.
    above_y: Vec<T>,
    /// `first[b]`: the first `k` with `μ_k ≥ b / B` over `B = first.len() − 1` buckets of
    /// `[0, 1]` (about one value per bucket), so a search for `h` only scans the few values
    /// of the buckets around `h·B`.
    first: Vec<u32>,
}

impl<T: Real> ClipSums<T> {
    fn new(mut values: Vec<(T, T)>) -> Self {
        values.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(core::cmp::Ordering::Equal));
        let n = values.len();
        let (mut below_mu, mut below_moment) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
        let (mut m, mut my) = (T::zero(), T::zero());
        below_mu.push(m);
        below_moment.push(my);
        for &(mu, y) in &values {
            m += mu;
            my += y * mu;
            below_mu.push(m);
            below_moment.push(my);
        }
        let mut above_y = alloc::vec![T::zero(); n + 1];
        for k in (0..n).rev() {
            above_y[k] = above_y[k + 1] + values[k].1;
        }
        let mut mu: Vec<T> = values.iter().map(|v| v.0).collect();
        let buckets = n.max(1);
        let first = (0..=buckets)
            .map(|b| mu.partition_point(|&m| m < T::c(b as f64 / buckets as f64)) as u32)
            .collect();
        mu.extend([T::c(f64::INFINITY); WINDOW]);
        Self { mu, len: n, below_mu, below_moment, above_y, first }
    }

    /// The number of values below `h`, `#{μ_j < h}`: the index `partition_point` gives,
    /// searched between the bucket edges a bucket either side of `h·B` (a margin wider than
    /// any rounding of `h·B` or of the edges). Everything before the lower edge is below `h`
    /// and everything from the upper edge on is not, so when the edges are at most [`WINDOW`]
    /// apart a fixed window of comparisons from the lower edge counts the rest, without a
    /// data-dependent loop (the values past the end are `+∞` padding).
    #[inline]
    fn rank(&self, h: T) -> usize {
        let buckets = self.first.len() - 1;
        let scaled = (h.to_f64() * buckets as f64).max(0.0);
        // `as` saturates (NaN to 0): `b` is a bucket index or `buckets`.
        let b = (scaled as usize).min(buckets);
        let lo = self.first[b.saturating_sub(1)] as usize;
        let hi = if b + 2 >= buckets { self.len } else { self.first[b + 2] as usize };
        if hi - lo <= WINDOW {
            return lo + self.mu[lo..lo + WINDOW].iter().map(|&m| usize::from(m < h)).sum::<usize>();
        }
        lo + self.mu[lo..hi].iter().take_while(|&&m| m < h).count()
    }

    /// `(Σ_j min(h, μ_j), Σ_j y_j min(h, μ_j))`.
    #[inline]
    fn at(&self, h: T) -> (T, T) {
        let k = self.rank(h);
        let count = T::c((self.len - k) as f64);
        (self.below_mu[k] + h * count, self.below_moment[k] + h * self.above_y[k])
    }
}

/// One output's tables: per set (in the order of their left feet) and per neighbouring pair.
#[derive(Debug, Clone, PartialEq)]
struct OutputSums<T> {
    /// Set indices by left foot.
    order: Vec<usize>,
    /// The sums of each set, by position in `order`.
    sets: Vec<ClipSums<T>>,
    /// The sums of `min(μ_s, μ_t)` for the neighbours at positions `k, k + 1`.
    pairs: Vec<ClipSums<T>>,
}

impl<T: Real> OutputSums<T> {
    /// The tables on `points` grid points of `[lo, hi]`, or `None` when a set overlaps one
    /// that is not its neighbour (then three sets can meet at a point).
    fn new(sets: &[FuzzySet<T>], lo: T, hi: T, points: usize) -> Option<Self> {
        let mut order: Vec<usize> = (0..sets.len()).collect();
        order.sort_by(|&a, &b| {
            sets[a].corners()[0].partial_cmp(&sets[b].corners()[0]).unwrap_or(core::cmp::Ordering::Equal)
        });
        for (k, &s) in order.iter().enumerate() {
            let d = sets[s].corners()[3];
            if order[(k + 2).min(order.len())..].iter().any(|&t| sets[t].corners()[0] < d) {
                return None;
            }
        }
        let step = (hi - lo) / T::c((points - 1) as f64);
        // The grid points as `Grid` places them (the last one exactly `hi`).
        let y = |j: usize| if j + 1 == points { hi } else { lo + T::c(j as f64) * step };
        let tabulate = |mu: &dyn Fn(T) -> T| {
            ClipSums::new((0..points).map(|j| (mu(y(j)), y(j))).filter(|&(m, _)| m > T::zero()).collect())
        };
        let set_sums = order.iter().map(|&s| tabulate(&|v| sets[s].membership(v))).collect();
        let pairs = order
            .windows(2)
            .map(|w| tabulate(&|v| sets[w[0]].membership(v).min(sets[w[1]].membership(v))))
            .collect();
        Some(Self { order, sets: set_sums, pairs })
    }

    /// `Σ y_j μ(y_j) / Σ μ(y_j)` of the aggregate at `levels` (`None` below the grid's mass
    /// floor, as the closed form).
    fn centroid(&self, levels: &[T; MAX_SETS]) -> Option<T> {
        let (mut mass, mut moment) = (T::zero(), T::zero());
        let mut prev = T::zero();
        for (k, (&s, sums)) in self.order.iter().zip(&self.sets).enumerate() {
            let h = levels[s];
            if h > T::zero() {
                let (m, y) = sums.at(h);
                mass += m;
                moment += y;
                if k > 0 && prev > T::zero() {
                    let (m, y) = self.pairs[k - 1].at(h.min(prev));
                    mass -= m;
                    moment -= y;
                }
            }
            prev = h;
        }
        (mass > T::c(super::engine::GRID_MASS_FLOOR)).then(|| moment / mass)
    }
}

/// The rules by antecedent: a dense grid over each input's sets (plus an "any" coordinate
/// where some rule leaves the input out), each cell listing the rules of that antecedent. The
/// firing then visits only the cells whose sets all hold (at most two per input on a
/// partition) instead of every rule; `min` and `max` are exact, so the levels are the bits
/// [`Mamdani`]'s rule loop gives.
#[derive(Debug, Clone, PartialEq)]
struct RuleGrid {
    /// Coordinates per input: its sets, plus one for "any" where some rule uses it.
    dims: [usize; MAX_INPUTS],
    /// Whether the input has the "any" coordinate (the last one).
    any: [bool; MAX_INPUTS],
    /// Cell `c`'s rules are `rules[start[c]..start[c + 1]]`.
    start: Vec<u16>,
    /// Rule indices, cell by cell.
    rules: Vec<u8>,
}

// `RuleGrid::fire` walks the inputs in three nested loops.
const _: () = assert!(MAX_INPUTS == 3, "RuleGrid::fire has one loop per input");

impl RuleGrid {
    fn new<T: Real>(engine: &Mamdani<T>) -> Self {
        let inputs = engine.inputs();
        let mut dims = [1; MAX_INPUTS];
        let mut any = [false; MAX_INPUTS];
        for (i, var) in inputs.iter().enumerate() {
            any[i] = engine.rules().iter().any(|r| r.when[i] == ANY);
            dims[i] = var.sets().len() + usize::from(any[i]);
        }
        let cell_of = |when: &[u8; MAX_INPUTS]| {
            (0..MAX_INPUTS).fold(0, |c, i| {
                let coord = if i >= inputs.len() {
                    0
                } else if when[i] == ANY {
                    dims[i] - 1
                } else {
                    usize::from(when[i])
                };
                c * dims[i] + coord
            })
        };
        let cells: usize = dims.iter().product();
        let mut by_cell: Vec<Vec<u8>> = alloc::vec![Vec::new(); cells];
        for (r, rule) in engine.rules().iter().enumerate() {
            by_cell[cell_of(&rule.when)].push(r as u8);
        }
        let mut start = Vec::with_capacity(cells + 1);
        let mut rules = Vec::with_capacity(engine.rules().len());
        start.push(0);
        for cell in &by_cell {
            rules.extend_from_slice(cell);
            start.push(rules.len() as u16);
        }
        Self { dims, any, start, rules }
    }

    /// Each output set's clip level for the input memberships `mu` (as [`Mamdani`]'s firing).
    #[inline]
    fn fire<T: Real>(&self, engine: &Mamdani<T>, mu: &[[T; MAX_SETS]; MAX_INPUTS]) -> Levels<T> {
        // Per input, the coordinates that hold and their degree ("any" holds at 1).
        let mut held = [[(0usize, T::one()); MAX_SETS + 1]; MAX_INPUTS];
        let mut count = [1usize; MAX_INPUTS];
        for (i, var) in engine.inputs().iter().enumerate() {
            let mut n = 0;
            for (s, &m) in mu[i][..var.sets().len()].iter().enumerate() {
                if m > T::zero() {
                    held[i][n] = (s, m);
                    n += 1;
                }
            }
            if self.any[i] {
                held[i][n] = (self.dims[i] - 1, T::one());
                n += 1;
            }
            count[i] = n;
        }
        let mut levels = [[T::zero(); MAX_SETS]; MAX_OUTPUTS];
        let rules = engine.rules();
        for &(c0, w0) in &held[0][..count[0]] {
            for &(c1, w1) in &held[1][..count[1]] {
                for &(c2, w2) in &held[2][..count[2]] {
                    let cell = (c0 * self.dims[1] + c1) * self.dims[2] + c2;
                    let (a, b) = (usize::from(self.start[cell]), usize::from(self.start[cell + 1]));
                    if a == b {
                        continue;
                    }
                    let w = w0.min(w1).min(w2);
                    for &r in &self.rules[a..b] {
                        for (o, &s) in rules[usize::from(r)].then.iter().enumerate() {
                            if s != ANY {
                                let level = &mut levels[o][usize::from(s)];
                                *level = level.max(w);
                            }
                        }
                    }
                }
            }
        }
        levels
    }
}

/// A [`Mamdani`] engine whose grid centroid is read from tables built once (see the module
/// docs); it answers what the engine answers, to rounding.
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedMamdani<T> {
    engine: Mamdani<T>,
    outputs: [Option<OutputSums<T>>; MAX_OUTPUTS],
    grid: RuleGrid,
}

impl<T: Real> TabulatedMamdani<T> {
    /// The tables of `engine` (outputs that cannot be tabulated keep the closed form).
    pub fn new(engine: Mamdani<T>) -> Self {
        let mut outputs: [Option<OutputSums<T>>; MAX_OUTPUTS] = core::array::from_fn(|_| None);
        if let Defuzz::Grid { points, .. } = engine.defuzz() {
            if points <= MAX_TABULATED_POINTS {
                for (o, out) in engine.outputs().iter().enumerate() {
                    let (lo, hi) = engine.centroid_interval(out);
                    outputs[o] = OutputSums::new(out.sets(), lo, hi, points);
                }
            }
        }
        let grid = RuleGrid::new(&engine);
        Self { engine, outputs, grid }
    }

    /// The engine.
    pub fn engine(&self) -> &Mamdani<T> {
        &self.engine
    }

    /// How many outputs read their centroid from tables.
    pub fn tabulated_outputs(&self) -> usize {
        self.outputs.iter().filter(|o| o.is_some()).count()
    }

    /// [`Mamdani::infer`], the rules fired cell by cell and the grid centroid read from the
    /// tables.
    ///
    /// # Errors
    /// As [`Mamdani::infer`].
    #[inline]
    pub fn infer(&self, x: &[T]) -> Result<[T; MAX_OUTPUTS]> {
        self.engine.check_inputs(x)?;
        let levels = self.grid.fire(&self.engine, &self.engine.memberships(x));
        Ok(self
            .engine
            .outputs_from(&levels, |o, levels| self.outputs[o].as_ref().map(|t| t.centroid(levels))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fuzzy::{FormationTable, Rule, Variable};
    use crate::math::SplitMix64;

    /// The engines the grid must fire exactly: the three tables, and one whose rules leave
    /// inputs out ("any") and share an antecedent.
    fn engines() -> Vec<Mamdani<f64>> {
        let mut all: Vec<_> = FormationTable::ALL.iter().map(|t| t.engine::<f64>()).collect();
        let a = Variable::new(
            "a",
            0.0,
            1.0,
            true,
            &[FuzzySet::tri(-0.5, 0.0, 0.5), FuzzySet::tri(0.0, 0.5, 1.0), FuzzySet::tri(0.5, 1.0, 1.5)],
        )
        .unwrap();
        let b = Variable::new(
            "b",
            -1.0,
            1.0,
            false,
            &[FuzzySet::trap(-1.0, -0.5, 0.0, 0.2), FuzzySet::tri(0.0, 0.5, 0.9)],
        )
        .unwrap();
        let out = Variable::new(
            "y",
            -1.0,
            1.0,
            true,
            &[FuzzySet::tri(-1.4, -1.0, -0.6), FuzzySet::tri(-0.8, 0.0, 0.8), FuzzySet::tri(0.6, 1.0, 1.4)],
        )
        .unwrap();
        let rules = [
            Rule { when: [0, ANY, 1], then: [0, 2] },
            Rule { when: [ANY, 1, ANY], then: [1, ANY] },
            Rule { when: [2, 0, 0], then: [ANY, 0] },
            Rule { when: [2, 0, 0], then: [2, 1] },
            Rule { when: [1, ANY, ANY], then: [2, 2] },
        ];
        all.push(Mamdani::new(&[a, b, a], &[out, out], &rules, Defuzz::default()).unwrap());
        all
    }

    #[test]
    fn the_rule_grid_fires_the_bits_of_the_rule_loop() {
        let mut g = SplitMix64::new(5);
        for engine in engines() {
            let grid = RuleGrid::new(&engine);
            for k in 0..20_000 {
                let x: Vec<f64> = engine
                    .inputs()
                    .iter()
                    .map(|v| {
                        let (lo, hi) = v.universe();
                        if k % 7 == 0 {
                            v.sets()[k % v.sets().len()].corners()[k / 7 % 4]
                        } else {
                            g.range(lo - 0.5 * (hi - lo), hi + 0.5 * (hi - lo))
                        }
                    })
                    .collect();
                let (a, b) = (engine.fire(&x), grid.fire(&engine, &engine.memberships(&x)));
                let bits = |l: &Levels<f64>| l.map(|o| o.map(f64::to_bits));
                assert_eq!(bits(&a), bits(&b), "{x:?}");
            }
        }
    }

    #[test]
    fn the_bucketed_rank_is_the_partition_point() {
        let mut g = SplitMix64::new(9);
        for n in [1usize, 2, 3, 10, 103, 500] {
            let sums =
                ClipSums::new((0..n).map(|j| ((g.range(0.0, 1.0) * 8.0).round() / 8.0, j as f64)).collect());
            let values = &sums.mu[..sums.len];
            let mut probes: Vec<f64> = values.to_vec();
            probes.extend([0.0, 1.0, 0.5, 1e-300, 1.0 - 1e-16, 2.0, -1.0, f64::NAN]);
            probes.extend((0..2000).map(|_| g.range(0.0, 1.0)));
            for h in probes {
                assert_eq!(sums.rank(h), values.partition_point(|&m| m < h), "n {n}, h {h}");
            }
        }
        let empty = ClipSums::<f64>::new(Vec::new());
        assert_eq!((empty.rank(0.5), empty.at(0.5)), (0, (0.0, 0.0)));
    }
}
