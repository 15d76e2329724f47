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

use super::engine::{Defuzz, Mamdani, MAX_OUTPUTS, MAX_SETS};
use super::FuzzySet;
use crate::error::Result;
use crate::math::Real;

/// The largest grid tabulated (the tables hold about four values per point and set).
pub const MAX_TABULATED_POINTS: usize = 4097;

/// One clipped function's grid sums: its nonzero grid values sorted ascending, with the sums
/// below and above each.
#[derive(Debug, Clone, PartialEq)]
struct ClipSums<T> {
    /// `μ_j`, ascending.
    mu: Vec<T>,
    /// `Σ_{i<k} μ_i` (`len + 1` entries).
    below_mu: Vec<T>,
    /// `Σ_{i<k} y_i μ_i`.
    below_moment: Vec<T>,
    /// `Σ_{i≥k} y_i`.
    above_y: Vec<T>,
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
        Self { mu: values.iter().map(|v| v.0).collect(), below_mu, below_moment, above_y }
    }

    /// `(Σ_j min(h, μ_j), Σ_j y_j min(h, μ_j))`.
    #[inline]
    fn at(&self, h: T) -> (T, T) {
        let k = self.mu.partition_point(|&m| m < h);
        let count = T::c((self.mu.len() - k) as f64);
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

/// A [`Mamdani`] engine whose grid centroid is read from tables built once (see the module
/// docs); it answers what the engine answers, to rounding.
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedMamdani<T> {
    engine: Mamdani<T>,
    outputs: [Option<OutputSums<T>>; MAX_OUTPUTS],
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
        Self { engine, outputs }
    }

    /// The engine.
    pub fn engine(&self) -> &Mamdani<T> {
        &self.engine
    }

    /// How many outputs read their centroid from tables.
    pub fn tabulated_outputs(&self) -> usize {
        self.outputs.iter().filter(|o| o.is_some()).count()
    }

    /// [`Mamdani::infer`], the grid centroid from the tables.
    ///
    /// # Errors
    /// As [`Mamdani::infer`].
    #[inline]
    pub fn infer(&self, x: &[T]) -> Result<[T; MAX_OUTPUTS]> {
        self.engine.infer_with(x, |o, levels| self.outputs[o].as_ref().map(|t| t.centroid(levels)))
    }
}
