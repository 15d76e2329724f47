//! Gain scheduling of explicit laws over the reference velocities (spec `mpc-apf.md` §11.3,
//! option 1): one law per node of a regular `(v_r, ω_r)` grid; online, the nearest node in the
//! normalised metric
//!
//! $$\Big(\frac{v_r - v_i}{\delta_v}\Big)^2 + \Big(\frac{\omega_r - \omega_j}{\delta_\omega}\Big)^2 \le 1,
//!   \qquad \delta_v, \delta_\omega = \text{half the grid spacing},$$
//!
//! is used; farther away the query is **off grid** ([`Fallback::OffGrid`]) and the caller
//! solves the online QP: a law is never reused for velocities it was not built near. No
//! interpolation between nodes (interpolated inputs could violate a node's bounds).

use super::{locate, Evaluation, Fallback, OperatingPoint, PiecewiseAffineLaw};
use crate::error::{Error, Result};

/// A regular grid `v_i = v_min + i·Δv` (`i < n_v`), `ω_j = ω_min + j·Δω` (`j < n_w`); node index
/// `i·n_w + j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SchedulingGrid {
    v_min: f64,
    v_step: f64,
    n_v: usize,
    w_min: f64,
    w_step: f64,
    n_w: usize,
}

/// The node selected for a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridNode {
    /// Node index `i·n_w + j`.
    pub index: usize,
    /// The node's `v_r`.
    pub v_r: f64,
    /// The node's `ω_r`.
    pub omega_r: f64,
    /// Normalised squared distance of the query to the node (`≤ 1`).
    pub distance2: f64,
}

impl SchedulingGrid {
    /// A grid of `n_v × n_w` nodes.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for zero counts or non-positive steps, [`Error::NonFinite`]
    /// for non-finite values.
    pub fn new(v_min: f64, v_step: f64, n_v: usize, w_min: f64, w_step: f64, n_w: usize) -> Result<Self> {
        crate::error::check_finite("v_min", v_min)?;
        crate::error::check_finite("w_min", w_min)?;
        crate::error::check_positive("v_step", v_step)?;
        crate::error::check_positive("w_step", w_step)?;
        if n_v == 0 {
            return Err(Error::InvalidParameter { field: "n_v", reason: "must be >= 1" });
        }
        if n_w == 0 {
            return Err(Error::InvalidParameter { field: "n_w", reason: "must be >= 1" });
        }
        Ok(Self { v_min, v_step, n_v, w_min, w_step, n_w })
    }

    /// Number of nodes `n_v · n_w`.
    pub fn n_nodes(&self) -> usize {
        self.n_v * self.n_w
    }

    /// `(v_r, ω_r)` of node `index` (`None` if out of range).
    pub fn node(&self, index: usize) -> Option<(f64, f64)> {
        (index < self.n_nodes()).then(|| {
            let (i, j) = (index / self.n_w, index % self.n_w);
            (self.v_min + i as f64 * self.v_step, self.w_min + j as f64 * self.w_step)
        })
    }

    /// The nearest node within normalised radius 1 (§11.3).
    ///
    /// # Errors
    /// [`Fallback::NonFinite`] or [`Fallback::OffGrid`].
    pub fn locate(&self, v_r: f64, omega_r: f64) -> core::result::Result<GridNode, Fallback> {
        if !v_r.is_finite() || !omega_r.is_finite() {
            return Err(Fallback::NonFinite);
        }
        // The metric is separable, so the nearest node rounds each axis independently.
        let axis = |x: f64, lo: f64, step: f64, n: usize| {
            let k = libm_round((x - lo) / step).clamp(0.0, (n - 1) as f64) as usize;
            (k, (x - (lo + k as f64 * step)) / (0.5 * step))
        };
        let (i, dv) = axis(v_r, self.v_min, self.v_step, self.n_v);
        let (j, dw) = axis(omega_r, self.w_min, self.w_step, self.n_w);
        let distance2 = dv * dv + dw * dw;
        if distance2 > 1.0 {
            return Err(Fallback::OffGrid);
        }
        let index = i * self.n_w + j;
        let (v, w) = (self.v_min + i as f64 * self.v_step, self.w_min + j as f64 * self.w_step);
        Ok(GridNode { index, v_r: v, omega_r: w, distance2 })
    }
}

/// Round half away from zero without std.
fn libm_round(x: f64) -> f64 {
    let t = x as i64 as f64; // truncation; |x| is small (grid coordinates)
    if (x - t).abs() >= 0.5 {
        t + x.signum()
    } else {
        t
    }
}

/// A law per grid node, checked at construction: law `i` must have been built for node `i`.
#[derive(Debug, Clone, Copy)]
pub struct ScheduledLaw<'l, L> {
    grid: SchedulingGrid,
    laws: &'l [L],
}

/// The answer of a [`ScheduledLaw`]: the node and the law's evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScheduledEvaluation<const NU: usize> {
    /// The node whose law was used.
    pub node: GridNode,
    /// That law's answer.
    pub eval: Evaluation<NU>,
}

impl<'l, L: OperatingPoint> ScheduledLaw<'l, L> {
    /// Pairs `laws[i]` with node `i` of `grid`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`laws`) if the count differs from the node count or a law's
    /// operating point differs from its node by more than `1e-9`.
    pub fn new(grid: SchedulingGrid, laws: &'l [L]) -> Result<Self> {
        if laws.len() != grid.n_nodes() {
            return Err(Error::InvalidParameter { field: "laws", reason: "one law per grid node required" });
        }
        for (i, law) in laws.iter().enumerate() {
            let (v, w) = law.operating_point();
            let (nv, nw) = grid.node(i).unwrap_or((f64::NAN, f64::NAN));
            if !((v - nv).abs() <= 1e-9 && (w - nw).abs() <= 1e-9) {
                return Err(Error::InvalidParameter {
                    field: "laws",
                    reason: "a law was built for another node",
                });
            }
        }
        Ok(Self { grid, laws })
    }

    /// The grid.
    pub fn grid(&self) -> &SchedulingGrid {
        &self.grid
    }

    /// The law of node `index`.
    pub fn law(&self, index: usize) -> Option<&'l L> {
        self.laws.get(index)
    }

    /// Selects the node of `(v_r, ω_r)` and evaluates its law at `x`. `hint` is a region of
    /// that node's law (pass the previous region only while the node is unchanged).
    ///
    /// # Errors
    /// [`Fallback::OffGrid`] for off-grid velocities, or the law's own [`Fallback`].
    pub fn evaluate<const NX: usize, const NU: usize>(
        &self,
        v_r: f64,
        omega_r: f64,
        x: &[f64; NX],
        hint: Option<usize>,
    ) -> core::result::Result<ScheduledEvaluation<NU>, Fallback>
    where
        L: PiecewiseAffineLaw<NX, NU>,
    {
        let node = self.grid.locate(v_r, omega_r)?;
        let law = self.laws.get(node.index).ok_or(Fallback::OffGrid)?;
        Ok(ScheduledEvaluation { node, eval: locate(law, x, hint)? })
    }
}
