//! A Mamdani inference engine with fixed capacity (no allocator): min for AND and for the
//! implication, max for the aggregation, the centroid on a grid or exactly (spec `formation.md`
//! §7.2, "Inference").

use super::{FuzzySet, Side};
use crate::error::{Error, Result};
use crate::math::Real;

/// Most sets of one variable.
pub const MAX_SETS: usize = 8;
/// Most inputs of an engine.
pub const MAX_INPUTS: usize = 3;
/// Most outputs of an engine.
pub const MAX_OUTPUTS: usize = 2;
/// Most rules of an engine.
pub const MAX_RULES: usize = 48;
/// Most points of a centroid grid.
pub const MAX_GRID_POINTS: usize = 100_001;
/// Largest magnitude of a universe's ends, a set's corners and the centroid's extension (so the
/// closed-form grid sums stay far from overflow and every output is finite).
pub const MAX_MAGNITUDE: f64 = 1e6;
/// In a [`Rule`]: this input does not take part / this output is not set.
pub const ANY: u8 = u8::MAX;

/// A linguistic variable: its universe `[lo, hi]`, whether inputs are clamped into it, and its
/// sets (at most [`MAX_SETS`]), indexed by a [`Rule`] in the order given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable<T> {
    lo: T,
    hi: T,
    clamp: bool,
    sets: [FuzzySet<T>; MAX_SETS],
    len: usize,
}

impl<T: Real> Variable<T> {
    /// The variable on `[lo, hi]` with `sets`; `clamp`: inputs outside the universe are moved
    /// to its edge (else they keep their value, and sets that do not cover it give 0).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `field` for no sets, more than [`MAX_SETS`], or
    /// `lo ≥ hi`; a bad set's error.
    pub fn new(field: &'static str, lo: T, hi: T, clamp: bool, sets: &[FuzzySet<T>]) -> Result<Self> {
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(Error::NonFinite { field });
        }
        if lo >= hi {
            return Err(Error::InvalidParameter { field, reason: "the universe needs lo < hi" });
        }
        let big = T::c(MAX_MAGNITUDE);
        if lo < -big || hi > big || sets.iter().any(|s| s.corners().iter().any(|c| c.abs() > big)) {
            return Err(Error::InvalidParameter {
                field,
                reason: "universe and corners must lie in [-1e6, 1e6]",
            });
        }
        if sets.is_empty() || sets.len() > MAX_SETS {
            return Err(Error::InvalidParameter { field, reason: "needs 1 to 8 sets" });
        }
        let mut all = [sets[0]; MAX_SETS];
        for (slot, set) in all.iter_mut().zip(sets) {
            set.validate(field)?;
            *slot = *set;
        }
        Ok(Self { lo, hi, clamp, sets: all, len: sets.len() })
    }

    /// A variable from checked parts (the tables' constants).
    pub(super) fn from_parts(lo: T, hi: T, clamp: bool, sets: [FuzzySet<T>; MAX_SETS], len: usize) -> Self {
        Self { lo, hi, clamp, sets, len }
    }

    /// The universe `(lo, hi)`.
    pub fn universe(&self) -> (T, T) {
        (self.lo, self.hi)
    }

    /// Whether inputs are clamped into the universe.
    pub fn clamps(&self) -> bool {
        self.clamp
    }

    /// The sets, in rule-index order.
    pub fn sets(&self) -> &[FuzzySet<T>] {
        &self.sets[..self.len]
    }
}

/// One rule: `IF input_0 IS when[0] AND input_1 IS when[1] … THEN output_0 IS then[0] …`, set
/// indices into each variable ([`ANY`]: the input is not part of the rule / the output is not
/// set by it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rule {
    /// The antecedent's set per input.
    pub when: [u8; MAX_INPUTS],
    /// The consequent's set per output.
    pub then: [u8; MAX_OUTPUTS],
}

/// How a crisp output is taken from the aggregated output set `μ(y)`, on the universe extended
/// by `extend` on both sides, `[lo − extend, hi + extend]` (so the edge sets are not cut and a
/// single fired rule gives its set's peak); the centroid is then clipped to `[lo, hi]`, and 0
/// when no rule fires.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Defuzz<T> {
    /// `Σ y_j μ(y_j) / Σ μ(y_j)` over `points` uniform points `y_j` (both ends included): the
    /// spec's choice, 361 points, `extend = 0.4`.
    Grid {
        /// Number of grid points (2 to [`MAX_GRID_POINTS`]).
        points: usize,
        /// The extension of the universe on each side.
        extend: T,
    },
    /// `∫ y μ(y) dy / ∫ μ(y) dy` over the extended universe, exactly (the aggregate is piecewise
    /// linear: integrated between its knots and the crossings of its sets).
    Exact {
        /// The extension of the universe on each side.
        extend: T,
    },
}

impl<T: Real> Default for Defuzz<T> {
    /// The spec's grid: 361 points on `[lo − 0.4, hi + 0.4]`.
    fn default() -> Self {
        Self::Grid { points: 361, extend: T::c(0.4) }
    }
}

impl<T: Real> Defuzz<T> {
    fn validate(&self) -> Result<()> {
        let extend = match *self {
            Self::Grid { points, extend } => {
                if !(2..=MAX_GRID_POINTS).contains(&points) {
                    return Err(Error::InvalidParameter { field: "points", reason: "must be in 2..=100001" });
                }
                extend
            }
            Self::Exact { extend } => extend,
        };
        crate::error::check_finite("extend", extend)?;
        if extend < T::zero() || extend > T::c(MAX_MAGNITUDE) {
            return Err(Error::InvalidParameter { field: "extend", reason: "must be in [0, 1e6]" });
        }
        Ok(())
    }

    fn extend(&self) -> T {
        match *self {
            Self::Grid { extend, .. } | Self::Exact { extend } => extend,
        }
    }
}

/// A Mamdani engine: its inputs, outputs, rules and defuzzification, all checked when built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mamdani<T> {
    inputs: [Variable<T>; MAX_INPUTS],
    n_inputs: usize,
    outputs: [Variable<T>; MAX_OUTPUTS],
    n_outputs: usize,
    rules: [Rule; MAX_RULES],
    n_rules: usize,
    defuzz: Defuzz<T>,
}

/// Each output's sets clipped at the strongest firing of a rule that concludes them.
pub(super) type Levels<T> = [[T; MAX_SETS]; MAX_OUTPUTS];

impl<T: Real> Mamdani<T> {
    /// The engine of `rules` over `inputs` and `outputs`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for no or too many inputs, outputs or rules (`inputs`,
    /// `outputs`, `rules`), a rule naming a set its variable lacks or an input/output beyond
    /// the engine's, a rule with no antecedent or no consequent (`rules`), a bad `defuzz`.
    pub fn new(
        inputs: &[Variable<T>],
        outputs: &[Variable<T>],
        rules: &[Rule],
        defuzz: Defuzz<T>,
    ) -> Result<Self> {
        let count = |field, n: usize, max: usize| {
            if n == 0 || n > max {
                Err(Error::InvalidParameter {
                    field,
                    reason: "count out of range (see MAX_INPUTS, MAX_OUTPUTS, MAX_RULES)",
                })
            } else {
                Ok(())
            }
        };
        count("inputs", inputs.len(), MAX_INPUTS)?;
        count("outputs", outputs.len(), MAX_OUTPUTS)?;
        count("rules", rules.len(), MAX_RULES)?;
        defuzz.validate()?;
        let bad = |reason| Err(Error::InvalidParameter { field: "rules", reason });
        for rule in rules {
            let refers = |sets: &[u8], vars: &[Variable<T>]| {
                sets.iter()
                    .enumerate()
                    .all(|(i, &s)| s == ANY || vars.get(i).is_some_and(|v| usize::from(s) < v.len))
            };
            if !refers(&rule.when, inputs) || !refers(&rule.then, outputs) {
                return bad("a rule names a set or a variable the engine lacks");
            }
            if rule.when.iter().all(|&s| s == ANY) || rule.then.iter().all(|&s| s == ANY) {
                return bad("a rule needs an antecedent and a consequent");
            }
        }
        let mut engine = Self {
            inputs: [inputs[0]; MAX_INPUTS],
            n_inputs: inputs.len(),
            outputs: [outputs[0]; MAX_OUTPUTS],
            n_outputs: outputs.len(),
            rules: [rules[0]; MAX_RULES],
            n_rules: rules.len(),
            defuzz,
        };
        engine.inputs[..inputs.len()].copy_from_slice(inputs);
        engine.outputs[..outputs.len()].copy_from_slice(outputs);
        engine.rules[..rules.len()].copy_from_slice(rules);
        Ok(engine)
    }

    /// An engine from checked parts (the tables' constants).
    pub(super) fn from_parts(
        inputs: [Variable<T>; MAX_INPUTS],
        n_inputs: usize,
        outputs: [Variable<T>; MAX_OUTPUTS],
        n_outputs: usize,
        rules: [Rule; MAX_RULES],
        n_rules: usize,
        defuzz: Defuzz<T>,
    ) -> Self {
        Self { inputs, n_inputs, outputs, n_outputs, rules, n_rules, defuzz }
    }

    /// The same engine with another defuzzification.
    ///
    /// # Errors
    /// As [`Mamdani::new`] for `defuzz`.
    pub fn with_defuzz(mut self, defuzz: Defuzz<T>) -> Result<Self> {
        defuzz.validate()?;
        self.defuzz = defuzz;
        Ok(self)
    }

    /// The inputs.
    pub fn inputs(&self) -> &[Variable<T>] {
        &self.inputs[..self.n_inputs]
    }

    /// The outputs.
    pub fn outputs(&self) -> &[Variable<T>] {
        &self.outputs[..self.n_outputs]
    }

    /// The rules.
    pub fn rules(&self) -> &[Rule] {
        &self.rules[..self.n_rules]
    }

    /// The defuzzification.
    pub fn defuzz(&self) -> Defuzz<T> {
        self.defuzz
    }

    /// The crisp outputs for the crisp inputs `x` (one per input; the first
    /// [`Mamdani::outputs`]`.len()` entries of the result are set, the rest 0).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`x`) for the wrong number of inputs, [`Error::NonFinite`]
    /// for a NaN or infinite one.
    pub fn infer(&self, x: &[T]) -> Result<[T; MAX_OUTPUTS]> {
        self.check_inputs(x)?;
        Ok(self.outputs_from(&self.fire(x), |_, _| None))
    }

    /// [`Error::InvalidParameter`] (`x`) for the wrong number of inputs, [`Error::NonFinite`]
    /// for a NaN or infinite one.
    pub(super) fn check_inputs(&self, x: &[T]) -> Result<()> {
        if x.len() != self.n_inputs {
            return Err(Error::InvalidParameter { field: "x", reason: "needs one value per input" });
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite { field: "x" });
        }
        Ok(())
    }

    /// The crisp outputs from the sets' clip `levels`: 0 for an output no rule fired, else
    /// the centroid (`centroid(o, levels)` where it answers, [`Defuzz`] otherwise) clipped to
    /// the universe.
    pub(super) fn outputs_from(
        &self,
        levels: &Levels<T>,
        centroid: impl Fn(usize, &[T; MAX_SETS]) -> Option<Option<T>>,
    ) -> [T; MAX_OUTPUTS] {
        let mut y = [T::zero(); MAX_OUTPUTS];
        for (o, out) in self.outputs().iter().enumerate() {
            let sets = out.sets();
            y[o] = if levels[o][..sets.len()].iter().all(|&h| h <= T::zero()) {
                T::zero()
            } else {
                let c = centroid(o, &levels[o]).unwrap_or_else(|| self.centroid(out, &levels[o]));
                c.map_or(T::zero(), |c| c.max(out.lo).min(out.hi))
            };
        }
        y
    }

    /// Each input set's membership of `x` (clamped into the universe where the variable
    /// clamps; sets past a variable's count are 0).
    #[inline]
    pub(super) fn memberships(&self, x: &[T]) -> [[T; MAX_SETS]; MAX_INPUTS] {
        let mut mu = [[T::zero(); MAX_SETS]; MAX_INPUTS];
        for (i, var) in self.inputs().iter().enumerate() {
            let v = if var.clamp { x[i].max(var.lo).min(var.hi) } else { x[i] };
            for (s, set) in var.sets().iter().enumerate() {
                mu[i][s] = set.membership(v);
            }
        }
        mu
    }

    /// Each output set's clip level: the max over the rules concluding it of the min of the
    /// rule's antecedent memberships.
    pub(super) fn fire(&self, x: &[T]) -> Levels<T> {
        let mu = self.memberships(x);
        let mut levels = [[T::zero(); MAX_SETS]; MAX_OUTPUTS];
        for rule in self.rules() {
            let mut w = T::one();
            for (i, &s) in rule.when.iter().enumerate() {
                if s != ANY {
                    w = w.min(mu[i][usize::from(s)]);
                }
            }
            if w <= T::zero() {
                continue;
            }
            for (o, &s) in rule.then.iter().enumerate() {
                if s != ANY {
                    let level = &mut levels[o][usize::from(s)];
                    *level = level.max(w);
                }
            }
        }
        levels
    }

    /// One output's crisp value from its clip levels.
    fn centroid(&self, out: &Variable<T>, levels: &[T; MAX_SETS]) -> Option<T> {
        let (lo, hi) = self.centroid_interval(out);
        match self.defuzz {
            Defuzz::Grid { points, .. } => grid_centroid(out.sets(), levels, lo, hi, points),
            Defuzz::Exact { .. } => exact_centroid(out.sets(), levels, lo, hi),
        }
    }

    /// The interval the centroid of `out` is taken over: its universe extended by
    /// [`Defuzz`]'s `extend` on both sides.
    pub(super) fn centroid_interval(&self, out: &Variable<T>) -> (T, T) {
        let e = self.defuzz.extend();
        (out.lo - e, out.hi + e)
    }
}

/// The aggregate at `y`, or a one-sided limit of it (see [`FuzzySet::clipped_at`]).
#[inline]
fn aggregate_at<T: Real>(sets: &[FuzzySet<T>], levels: &[T; MAX_SETS], y: T, side: Side) -> T {
    let mut m = T::zero();
    for (set, &h) in sets.iter().zip(levels) {
        if h > T::zero() {
            m = m.max(set.clipped_at(h, y, side));
        }
    }
    m
}

/// The aggregate `μ(y) = max_s min(h_s, μ_s(y))`.
#[inline]
fn aggregate<T: Real>(sets: &[FuzzySet<T>], levels: &[T; MAX_SETS], y: T) -> T {
    let mut m = T::zero();
    for (set, &h) in sets.iter().zip(levels) {
        if h > T::zero() {
            m = m.max(h.min(set.membership(y)));
        }
    }
    m
}

/// The uniform grid `y_j = lo + j h`, `j = 0..points` (the last point is `hi` itself), of a
/// grid centroid.
#[derive(Clone, Copy)]
struct Grid<T> {
    lo: T,
    hi: T,
    h: T,
    /// `1/h` (the first guess of [`Grid::first_at`] only: the answer is checked on the points).
    inv_h: T,
    points: usize,
}

impl<T: Real> Grid<T> {
    /// Grid point `j`, computed as the definition computes it ([`grid_centroid_by_points`]).
    #[inline]
    fn y(&self, j: usize) -> T {
        if j + 1 == self.points {
            self.hi
        } else {
            self.lo + T::c(j as f64) * self.h
        }
    }

    /// The first grid index whose point is at or after `x` (`points` when none): the guess
    /// `⌈(x − lo)/h⌉` corrected against the points themselves, so each point falls in the
    /// segment the definition puts it in.
    #[inline]
    fn first_at(&self, x: T) -> usize {
        let t = ((x - self.lo) * self.inv_h).to_f64();
        // The floor as a guess, then the points decide.
        let mut j = if t <= 0.0 {
            0
        } else if t >= self.points as f64 {
            self.points
        } else {
            t as usize
        };
        while j < self.points && self.y(j) < x {
            j += 1;
        }
        while j > 0 && self.y(j - 1) >= x {
            j -= 1;
        }
        j
    }

    /// `(Σ μ, Σ y μ)` over the grid points `j0..j1` of a segment on which `μ` is linear from
    /// `(x0, y0)` to `(x1, y1)`: with `u_j = y_j − x0 = (lo − x0) + j h`,
    /// `Σ μ = n y0 + b Σ u` and `Σ y μ = Σ (x0 + u) μ`.
    #[inline]
    fn segment(&self, (x0, y0): (T, T), (x1, y1): (T, T), j0: usize, j1: usize) -> (T, T) {
        if j1 <= j0 || x1 <= x0 || (y0 <= T::zero() && y1 <= T::zero()) {
            return (T::zero(), T::zero());
        }
        let b = (y1 - y0) / (x1 - x0);
        let count = T::c((j1 - j0) as f64);
        let (s1, s2) = (index_sum(j0, j1), index_square_sum(j0, j1));
        let (c, h) = (self.lo - x0, self.h);
        let sum_u = count * c + h * s1;
        let sum_u2 = count * c * c + T::c(2.0) * c * h * s1 + h * h * s2;
        let sum_mu = count * y0 + b * sum_u;
        (sum_mu, x0 * sum_mu + y0 * sum_u + b * sum_u2)
    }

    /// `(Σ μ, Σ y μ)` of a function linear between consecutive `knots` (sorted, inside
    /// `[lo, hi]`, zero outside them), read by `f(x, side)`: each segment runs from the right
    /// limit at its start to the left limit at its end, and a grid point exactly on a knot
    /// takes the value there (vertical edges are exact).
    #[inline]
    fn polyline(&self, knots: &[T], f: impl Fn(T, Side) -> T) -> (T, T) {
        let (mut mass, mut moment) = (T::zero(), T::zero());
        let Some(&first) = knots.first() else { return (mass, moment) };
        let last = knots.len() - 1;
        let (mut x0, mut j0) = (first, self.first_at(first));
        for (k, &x1) in knots.iter().enumerate().skip(1) {
            let j1 = self.first_at(x1);
            let (m, n) = self.segment((x0, f(x0, Side::Right)), (x1, f(x1, Side::Left)), j0, j1);
            mass += m;
            moment += n;
            // A point exactly on a knot: the segment after it counted its right limit (the last
            // knot has no segment after it).
            if j1 < self.points && self.y(j1) == x1 && (k == last || knots[k + 1] > x1) {
                let counted = if k == last { T::zero() } else { f(x1, Side::Right) };
                let extra = f(x1, Side::At) - counted;
                mass += extra;
                moment += extra * x1;
            }
            (x0, j0) = (x1, j1.max(j0));
        }
        // The first knot, once (a repeated first knot is handled in the loop).
        let j_first = self.first_at(first);
        if j_first < self.points && self.y(j_first) == first && (last == 0 || knots[1] > first) {
            let counted = if last == 0 { T::zero() } else { f(first, Side::Right) };
            let extra = f(first, Side::At) - counted;
            mass += extra;
            moment += extra * first;
        }
        (mass, moment)
    }
}

/// `Σ y_j μ(y_j) / Σ μ(y_j)` on `points` uniform points `y_j = lo + j h` of `[lo, hi]` (`None`
/// if `Σ μ = 0`), in closed form: `μ` is linear between the knots of [`knots_into`], so each
/// segment's grid points contribute arithmetic sums of `y_j` and `y_j²` (the sum over the points
/// themselves, [`grid_centroid_by_points`], is the definition the tests compare with). When no
/// point lies inside three fired sets (a partition, as every formation table), the sums are
/// taken set by set, `Σ max(A, B) = Σ A + Σ B − Σ min(A, B)`, without the general knot list.
pub(super) fn grid_centroid<T: Real>(
    sets: &[FuzzySet<T>],
    levels: &[T; MAX_SETS],
    lo: T,
    hi: T,
    points: usize,
) -> Option<T> {
    let h = (hi - lo) / T::c((points - 1) as f64);
    let grid = Grid { lo, hi, h, inv_h: T::one() / h, points };
    let (num, den) = match partition_sums(&grid, sets, levels, lo, hi) {
        Some(sums) => sums,
        None => {
            let mut knots = [T::zero(); MAX_KNOTS];
            let n = knots_into(&mut knots, sets, levels, lo, hi);
            // The aggregate's knots with the interval's ends.
            let mut all = [T::zero(); MAX_KNOTS + 2];
            all[0] = lo;
            all[1..=n].copy_from_slice(&knots[..n]);
            all[n + 1] = hi;
            let (mass, moment) = grid.polyline(&all[..n + 2], |x, side| aggregate_at(sets, levels, x, side));
            (moment, mass)
        }
    };
    // A grid point on a set's foot adds rounding-level mass (~1e-17); no real aggregate on a
    // grid carries as little as 1e-12 (a rule fired that weakly is taken as not fired).
    (den > T::c(GRID_MASS_FLOOR)).then(|| num / den)
}

/// A set clipped at `h` as the polyline `(a, 0), (r, h), (f, h), (d, 0)`, with its edges'
/// slopes (the partition path reads it many times per call: products, not divisions).
#[derive(Clone, Copy)]
struct Clipped<'s, T> {
    set: &'s FuzzySet<T>,
    h: T,
    a: T,
    r: T,
    f: T,
    d: T,
    up: T,
    down: T,
}

impl<'s, T: Real> Clipped<'s, T> {
    fn new(set: &'s FuzzySet<T>, h: T) -> Self {
        let [a, b, c, d] = set.corners();
        let [_, r, f, _] = set.clipped_knots(h);
        let up = if b > a { T::one() / (b - a) } else { T::zero() };
        let down = if d > c { T::one() / (d - c) } else { T::zero() };
        Self { set, h, a, r, f, d, up, down }
    }

    /// The value (the set's own definition) or a one-sided limit at `x`.
    #[inline]
    fn at(&self, x: T, side: Side) -> T {
        let inside = match side {
            Side::At => return self.h.min(self.set.membership(x)),
            Side::Right => x >= self.a && x < self.d,
            Side::Left => x > self.a && x <= self.d,
        };
        if !inside {
            return T::zero();
        }
        let rising = if side == Side::Right { x < self.r } else { x <= self.r };
        let plateau = if side == Side::Right { x < self.f } else { x <= self.f };
        if rising {
            ((x - self.a) * self.up).min(self.h)
        } else if plateau {
            self.h
        } else {
            ((self.d - x) * self.down).min(self.h)
        }
    }
}

/// The partition fast path of [`grid_centroid`]: `Some((Σ y μ, Σ μ))` when, with the fired sets
/// ordered by their left foot, only neighbours overlap (then no point is in three supports);
/// `None` otherwise.
fn partition_sums<T: Real>(
    grid: &Grid<T>,
    sets: &[FuzzySet<T>],
    levels: &[T; MAX_SETS],
    lo: T,
    hi: T,
) -> Option<(T, T)> {
    let mut order = [0usize; MAX_SETS];
    let mut n = 0;
    for (s, &h) in levels[..sets.len()].iter().enumerate() {
        if h > T::zero() {
            // Insertion by left foot.
            let a = sets[s].corners()[0];
            let mut k = n;
            while k > 0 && sets[order[k - 1]].corners()[0] > a {
                order[k] = order[k - 1];
                k -= 1;
            }
            order[k] = s;
            n += 1;
        }
    }
    let order = &order[..n];
    for (i, &s) in order.iter().enumerate() {
        let d = sets[s].corners()[3];
        if order[(i + 2).min(n)..].iter().any(|&t| sets[t].corners()[0] < d) {
            return None;
        }
    }
    let mut clipped = [Clipped::new(&sets[0], T::zero()); MAX_SETS];
    for &s in order {
        clipped[s] = Clipped::new(&sets[s], levels[s]);
    }
    let clip = |s: usize, x: T, side: Side| clipped[s].at(x, side);
    let inside = |x: T| x.max(lo).min(hi);
    let (mut mass, mut moment) = (T::zero(), T::zero());
    for &s in order {
        let c = &clipped[s];
        let knots = [c.a, c.r, c.f, c.d].map(inside);
        let (m, y) = grid.polyline(&knots, |x, side| clip(s, x, side));
        mass += m;
        moment += y;
    }
    for w in order.windows(2) {
        let (s, t) = (w[0], w[1]);
        let (a, b) =
            (sets[s].corners()[0].max(sets[t].corners()[0]), sets[s].corners()[3].min(sets[t].corners()[3]));
        if a >= b {
            continue;
        }
        // The knots of both clipped sets inside the overlap, then the crossings of the two
        // between consecutive knots: min(A, B) is linear in between.
        let mut knots = [T::zero(); 12];
        let mut k = 0;
        knots[k] = a;
        k += 1;
        let (cs, ct) = (&clipped[s], &clipped[t]);
        for x in [cs.a, cs.r, cs.f, cs.d, ct.a, ct.r, ct.f, ct.d] {
            if x > a && x < b {
                knots[k] = x;
                k += 1;
            }
        }
        knots[k] = b;
        k += 1;
        knots[..k].sort_unstable_by(|p, q| p.partial_cmp(q).unwrap_or(core::cmp::Ordering::Equal));
        let mut with_crossings = [T::zero(); 12];
        let mut m = 0;
        for i in 0..k {
            if i > 0 {
                let (x0, x1) = (knots[i - 1], knots[i]);
                let (g0, g1) = (
                    clip(s, x0, Side::Right) - clip(t, x0, Side::Right),
                    clip(s, x1, Side::Left) - clip(t, x1, Side::Left),
                );
                if g0 * g1 < T::zero() {
                    with_crossings[m] = x0 + g0 * (x1 - x0) / (g0 - g1);
                    m += 1;
                }
            }
            with_crossings[m] = knots[i];
            m += 1;
        }
        let (pm, py) = grid.polyline(&with_crossings[..m], |x, side| clip(s, x, side).min(clip(t, x, side)));
        mass -= pm;
        moment -= py;
    }
    Some((moment, mass))
}

/// The grid mass `Σ μ(y_j)` below which [`grid_centroid`] counts no rule as fired.
pub(super) const GRID_MASS_FLOOR: f64 = 1e-12;

/// `Σ j` for `j` in `j0..j1`, in exact integer arithmetic (`n ≤` [`MAX_GRID_POINTS`]).
#[inline]
fn index_sum<T: Real>(j0: usize, j1: usize) -> T {
    let s = |n: u64| n * n.saturating_sub(1) / 2;
    T::c((s(j1 as u64) - s(j0 as u64)) as f64)
}

/// `Σ j²` for `j` in `j0..j1`, in exact integer arithmetic (`n³ < 2⁵³` for `n ≤`
/// [`MAX_GRID_POINTS`]).
#[inline]
fn index_square_sum<T: Real>(j0: usize, j1: usize) -> T {
    let s = |n: u64| n.saturating_sub(1) * n * (2 * n).saturating_sub(1) / 6;
    T::c((s(j1 as u64) - s(j0 as u64)) as f64)
}

/// The grid centroid as the sum over the grid points (the definition; `O(points × sets)`).
#[cfg(test)]
pub(super) fn grid_centroid_by_points<T: Real>(
    sets: &[FuzzySet<T>],
    levels: &[T; MAX_SETS],
    lo: T,
    hi: T,
    points: usize,
) -> Option<T> {
    let step = (hi - lo) / T::c((points - 1) as f64);
    let (mut num, mut den) = (T::zero(), T::zero());
    for j in 0..points {
        let y = if j + 1 == points { hi } else { lo + T::c(j as f64) * step };
        let m = aggregate(sets, levels, y);
        num += y * m;
        den += m;
    }
    (den > T::zero()).then(|| num / den)
}

/// Most knots of an aggregate: each set's four clipped knots and the crossings of every pair of
/// sets' pieces (3 × 3 per pair).
const MAX_KNOTS: usize = 4 * MAX_SETS + 9 * MAX_SETS * (MAX_SETS - 1) / 2;

/// Writes into `knots` the points strictly inside `(lo, hi)`, sorted, between which the
/// aggregate is linear (the clipped sets' knots and the crossings of two sets' linear pieces);
/// returns how many.
fn knots_into<T: Real>(
    knots: &mut [T; MAX_KNOTS],
    sets: &[FuzzySet<T>],
    levels: &[T; MAX_SETS],
    lo: T,
    hi: T,
) -> usize {
    let mut n = 0;
    let mut push = |v: T| {
        if v > lo && v < hi && n < MAX_KNOTS {
            knots[n] = v;
            n += 1;
        }
    };
    // The linear pieces of a clipped set: rising, plateau, falling, as (x0, y0, x1, y1).
    let pieces = |s: usize| {
        let h = levels[s];
        let [a, r, f, d] = sets[s].clipped_knots(h);
        [(a, T::zero(), r, h), (r, h, f, h), (f, h, d, T::zero())]
    };
    let active = |s: usize| levels[s] > T::zero();
    for s in (0..sets.len()).filter(|&s| active(s)) {
        for k in sets[s].clipped_knots(levels[s]) {
            push(k);
        }
        let [a_s, _, _, d_s] = sets[s].corners();
        for t in (s + 1..sets.len()).filter(|&t| active(t)) {
            // Sets whose supports do not overlap cannot cross (most pairs of a partition).
            let [a_t, _, _, d_t] = sets[t].corners();
            if d_s <= a_t || d_t <= a_s {
                continue;
            }
            for p in pieces(s) {
                for q in pieces(t) {
                    if let Some(x) = crossing(p, q) {
                        push(x);
                    }
                }
            }
        }
    }
    knots[..n].sort_unstable_by(|a, b| a.partial_cmp(b).unwrap_or(core::cmp::Ordering::Equal));
    n
}

/// `∫ y μ(y) dy / ∫ μ(y) dy` over `[lo, hi]`, exactly: `μ` is linear between consecutive
/// [`knots_into`], so each segment integrates in closed form from its end values.
fn exact_centroid<T: Real>(sets: &[FuzzySet<T>], levels: &[T; MAX_SETS], lo: T, hi: T) -> Option<T> {
    let mut knots = [T::zero(); MAX_KNOTS];
    let n = knots_into(&mut knots, sets, levels, lo, hi);
    let (mut num, mut den) = (T::zero(), T::zero());
    let mut x0 = lo;
    let mut y0 = aggregate(sets, levels, lo);
    for &x1 in knots[..n].iter().chain(core::iter::once(&hi)) {
        let y1 = aggregate(sets, levels, x1);
        let w = x1 - x0;
        den += w * (y0 + y1) / T::c(2.0);
        num += w * (x0 * (T::c(2.0) * y0 + y1) + x1 * (y0 + T::c(2.0) * y1)) / T::c(6.0);
        (x0, y0) = (x1, y1);
    }
    (den > T::zero()).then(|| num / den)
}

/// Where two linear pieces `(x0, y0, x1, y1)` cross strictly inside their common interval.
fn crossing<T: Real>(p: (T, T, T, T), q: (T, T, T, T)) -> Option<T> {
    let (a, b) = (p.0.max(q.0), p.2.min(q.2));
    if a >= b {
        return None;
    }
    let at = |(x0, y0, x1, y1): (T, T, T, T), x: T| {
        if x1 > x0 {
            y0 + (y1 - y0) * (x - x0) / (x1 - x0)
        } else {
            y0
        }
    };
    let (fa, fb) = (at(p, a) - at(q, a), at(p, b) - at(q, b));
    (fa * fb < T::zero()).then(|| a + fa * (b - a) / (fa - fb))
}
