//! Explicit MPC evaluation (spec `mpc-apf.md` §10.5, §11): the piecewise-affine law
//! `u*(x) = F_i x + g_i` on critical regions `CR_i = {x : H_i x ≤ k_i}`, built off line by
//! `nonholo-mpc::explicit` and looked up here without an allocator, a solver or serde.
//!
//! - [`ExplicitLaw`]: a borrowed, validated view over the compact binary format of
//!   [`format`] (little-endian; read with `from_le_bytes`, so the buffer needs no alignment).
//! - [`locate`]: point location by an **ordered table** (§11.1): the optional hint region (the
//!   last one used), then its neighbours, then every region in storage order; the first region
//!   with `max(H_i x − k_i) ≤ 1e-9` wins (the tie rule on shared facets: first match). Each
//!   region carries a bounding box (of the region relaxed by the tolerance), so most regions
//!   are rejected by six comparisons. A binary search tree over the hyperplanes pays off only
//!   above ~10³ regions (§11.1); the default law has 66, and a table scan of them measures
//!   ≈ 0.2 µs at random points of the box (≈ 0.35 µs without the bounding boxes) and ≈ 50 ns
//!   along a smooth error trajectory with the hint (`benches/benches/explicit.rs`), so no tree
//!   is built.
//! - `x` outside the parameter box (tolerance `1e-12`) or in no region gives
//!   [`Fallback`]: the caller must solve the online QP. `x` is never clipped into the box.
//! - [`SchedulingGrid`] / [`ScheduledLaw`]: one law per node of a `(v_r, ω_r)` grid (§11.3);
//!   off-grid velocities fall back instead of reusing a law.

pub mod format;
mod grid;

pub use format::{DecodeError, ExplicitLaw};
pub use grid::{GridNode, ScheduledEvaluation, ScheduledLaw, SchedulingGrid};

/// Tolerance of the box check `lo − 1e-12 ≤ x ≤ hi + 1e-12` (§11.1).
pub const BOX_TOL: f64 = 1e-12;
/// Tolerance of region membership `max(H_i x − k_i) ≤ 1e-9` (§11.1).
pub const REGION_TOL: f64 = 1e-9;

/// The law's answer at one point: the auxiliary input `u = F_i x + g_i` and the region `i`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation<const NU: usize> {
    /// `u*(x)`, the first input of the optimal sequence.
    pub u: [f64; NU],
    /// Index of the region that produced it.
    pub region: usize,
}

/// Why the explicit law gives no answer: the caller must use its fallback (the online QP).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fallback {
    /// `x` (or a scheduling velocity) has a NaN/∞ entry.
    NonFinite,
    /// `x` lies outside the parameter box the law was built for.
    OutsideBox,
    /// `x` is in the box but in no stored region (must not happen after coverage repair).
    NotCovered,
    /// `(v_r, ω_r)` is farther than one normalised radius from every grid node.
    OffGrid,
}

impl core::fmt::Display for Fallback {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NonFinite => "non-finite query",
            Self::OutsideBox => "x outside the parameter box",
            Self::NotCovered => "x in no region",
            Self::OffGrid => "(v_r, w_r) off the scheduling grid",
        })
    }
}

/// `Σ a_c x_c`, summed in index order. Both the builder's law and the binary view evaluate
/// through this one function, so their outputs agree bit for bit.
#[inline(always)]
pub fn dot<const N: usize>(a: &[f64; N], x: &[f64; N]) -> f64 {
    let mut s = 0.0;
    for c in 0..N {
        s += a[c] * x[c];
    }
    s
}

/// A piecewise-affine law over polyhedral regions in a parameter box (§10.1), the data that
/// [`locate`] needs.
pub trait PiecewiseAffineLaw<const NX: usize, const NU: usize> {
    /// Number of regions.
    fn n_regions(&self) -> usize;
    /// The parameter box `(lo, hi)`.
    fn parameter_box(&self) -> ([f64; NX], [f64; NX]);
    /// `max_j (H_i x − k_i)_j ≤ REGION_TOL` for region `i < n_regions()`.
    fn contains(&self, region: usize, x: &[f64; NX]) -> bool;
    /// `F_i x + g_i` (row `r` computed as `dot(F_i[r], x) + g_i[r]`).
    fn affine(&self, region: usize, x: &[f64; NX]) -> [f64; NU];
    /// Number of stored neighbours of region `i` (0 if none are stored).
    fn n_neighbours(&self, region: usize) -> usize;
    /// The `k`-th neighbour of region `i`.
    fn neighbour(&self, region: usize, k: usize) -> usize;
}

/// The `(v_r, ω_r)` a law was built for (its node on a [`SchedulingGrid`]).
pub trait OperatingPoint {
    /// `(v_r, ω_r)`.
    fn operating_point(&self) -> (f64, f64);
}

/// Point location by ordered table (§11.1): the box check, then `hint` (the last region), its
/// neighbours, then all regions `0..n`; the first region containing `x` gives `u = F_i x + g_i`.
///
/// # Errors
/// [`Fallback::NonFinite`], [`Fallback::OutsideBox`] or [`Fallback::NotCovered`].
pub fn locate<L, const NX: usize, const NU: usize>(
    law: &L,
    x: &[f64; NX],
    hint: Option<usize>,
) -> Result<Evaluation<NU>, Fallback>
where
    L: PiecewiseAffineLaw<NX, NU> + ?Sized,
{
    if x.iter().any(|v| !v.is_finite()) {
        return Err(Fallback::NonFinite);
    }
    let (lo, hi) = law.parameter_box();
    if (0..NX).any(|c| x[c] < lo[c] - BOX_TOL || x[c] > hi[c] + BOX_TOL) {
        return Err(Fallback::OutsideBox);
    }
    let n = law.n_regions();
    let found = |i: usize| law.contains(i, x).then(|| Evaluation { u: law.affine(i, x), region: i });
    if let Some(h) = hint.filter(|&h| h < n) {
        if let Some(e) = found(h) {
            return Ok(e);
        }
        for k in 0..law.n_neighbours(h) {
            let j = law.neighbour(h, k);
            if j < n {
                if let Some(e) = found(j) {
                    return Ok(e);
                }
            }
        }
    }
    (0..n).find_map(found).ok_or(Fallback::NotCovered)
}
