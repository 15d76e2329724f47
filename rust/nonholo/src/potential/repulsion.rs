//! [`Potential`]: the repulsion profiles of the planar potential-field laws as one closed set,
//! written once over [`Lane`] so a batch kernel evaluates them for several robots at a time and
//! gets the scalar law's numbers bit for bit.

use super::{Firas, TanhRepulsion, MIN_CENTRE_DISTANCE};
use crate::error::Result;
use crate::math::{Lane, Real};
#[cfg(feature = "alloc")]
use crate::{math::Vector2, obstacles::ObstacleField, obstacles::Shape};

/// A repulsion profile in the signed distance `s` between the robot disc and an obstacle, with
/// force `F = m(s) n` along the obstacle's outward normal `n`:
///
/// - [`Potential::Tanh`]: spec `spherical.md` §5 Eq. 35, `m(s) = η/(1 + e^{2σs})` (bounded by
///   `η`, `η/2` on the boundary);
/// - [`Potential::Firas`]: Khatib's FIRAS, `m(s) = η(1/ρ* − 1/ρ₀)/ρ*²` for
///   `ρ* = max(s, ρ_min) ≤ ρ₀`, else 0.
///
/// The field of several obstacles is the sum in obstacle order (no cut-off: every obstacle
/// contributes, so the sum is the same whatever the broad phase would visit).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        tag = "kind",
        rename_all = "snake_case",
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub enum Potential<T> {
    /// The bounded tanh profile (default: `η = 4 m`, `σ = 2 1/m`).
    Tanh(TanhRepulsion<T>),
    /// FIRAS (default: `η = 0.5`, `ρ₀ = 1 m`, `ρ_min = 10⁻³ m`).
    Firas(Firas<T>),
}

impl<T: Real> Default for Potential<T> {
    /// The tanh profile with its defaults.
    fn default() -> Self {
        Self::Tanh(TanhRepulsion::default())
    }
}

impl<T: Real> Potential<T> {
    /// Checks the profile's parameters.
    ///
    /// # Errors
    /// As [`TanhRepulsion::validate`] / [`Firas::validate`].
    pub fn validate(&self) -> Result<()> {
        match self {
            Self::Tanh(p) => p.validate(),
            Self::Firas(p) => p.validate(),
        }
    }

    /// The force magnitude `m(s)` per lane.
    #[inline(always)]
    pub fn magnitude_lanes<L: Lane<T>>(&self, s: L) -> L {
        match self {
            Self::Tanh(p) => L::splat(p.eta) * p.gain_lanes(s),
            Self::Firas(p) => p.magnitude_lanes(s),
        }
    }

    /// The force of a circle obstacle of inflated size `size` (obstacle radius plus robot
    /// radius) centred at `(cx, cy)` on robots at `(px, py)`, per lane: with
    /// `d = max(‖p − c‖, 10⁻⁹)` (spec `spherical.md` §5, Eq. 34), `n = (p − c)/d`,
    /// `F = m(d − size) n`.
    ///
    /// Evaluated as `F = (p − c)·k` with `k = m/d` from one division (the batch kernels' hot
    /// spot): tanh with `e = e^{−|2σs|} = a/b` ([`Lane::exp_fraction`], the exponential's own
    /// division folded into this one) `k = η·b/((a + b)·d)` inside the fold (`2σs < 0`) and
    /// `η·a/((a + b)·d)` outside — the overflow-free forms of `η/(1 + e^{2σs})/d`, where
    /// `|2σs| > 707` counts as 707 (a term below `10⁻³⁰⁷ η`); FIRAS `k = m(s)/d`. Equal to
    /// `m·(p − c)/d` to a few ulp, and the same bits for scalars and lanes.
    #[inline(always)]
    pub fn circle_force_lanes<L: Lane<T>>(&self, px: L, py: L, cx: T, cy: T, size: T) -> (L, L) {
        let (dx, dy) = (px - L::splat(cx), py - L::splat(cy));
        self.offset_force_lanes(dx, dy, (dx * dx + dy * dy).sqrt(), size)
    }

    /// [`Potential::circle_force_lanes`] from the offset `(dx, dy) = p − c` and its norm
    /// `‖p − c‖ = √(dx² + dy²)` (before the guard), for a caller that has the norm already
    /// (the batch kernel's monitor computed it at the same position): the same bits.
    #[inline(always)]
    pub fn offset_force_lanes<L: Lane<T>>(&self, dx: L, dy: L, norm: L, size: T) -> (L, L) {
        let d = norm.max(L::splat(T::c(MIN_CENTRE_DISTANCE)));
        let s = d - L::splat(size);
        let k = match self {
            Self::Tanh(p) => {
                let zero = L::splat(T::zero());
                let x = L::splat(T::c(2.0) * p.sigma) * s;
                let (a, b) = (zero - x.abs()).exp_fraction();
                L::splat(p.eta) * L::select(x.lt(zero), b, a) / ((a + b) * d)
            }
            Self::Firas(p) => p.magnitude_lanes(s) / d,
        };
        (dx * k, dy * k)
    }
}

#[cfg(feature = "alloc")]
impl Potential<f64> {
    /// The field force `F = Σ_i m(s_i) n_i` on a robot disc of radius `r` at `p`, time `t`,
    /// summed in obstacle order over every obstacle of `field`: circles through
    /// [`Potential::circle_force_lanes`] (the form the batch kernels evaluate), other shapes
    /// through the exact contact ([`ObstacleField::contact`]).
    pub fn field_force(&self, field: &ObstacleField, p: &Vector2<f64>, r: f64, t: f64) -> Vector2<f64> {
        let (mut fx, mut fy) = (0.0, 0.0);
        for (i, o) in field.obstacles().iter().enumerate() {
            let (ix, iy) = match o.shape {
                Shape::Circle { radius } => {
                    let c = field.pose_at(i, t).position;
                    self.circle_force_lanes(p[0], p[1], c[0], c[1], radius + r)
                }
                _ => {
                    let c = field.contact(i, p, r, t);
                    let m = self.magnitude_lanes(c.distance);
                    (c.normal[0] * m, c.normal[1] * m)
                }
            };
            fx += ix;
            fy += iy;
        }
        Vector2::new(fx, fy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{F64Lanes, SplitMix64, Vector2};

    #[test]
    fn lanes_equal_the_per_obstacle_formulas() {
        let tanh = Potential::Tanh(TanhRepulsion { eta: 3.0, sigma: 1.5 });
        let firas = Potential::Firas(Firas { eta: 0.7, rho0: 1.2, rho_min: 1e-3 });
        let mut g = SplitMix64::new(1);
        for _ in 0..5000 {
            let px = F64Lanes::<8>(core::array::from_fn(|_| g.range(-4.0, 4.0)));
            let py = F64Lanes::<8>(core::array::from_fn(|_| g.range(-4.0, 4.0)));
            let (cx, cy, size) = (g.range(-1.0, 1.0), g.range(-1.0, 1.0), g.range(0.1, 1.0));
            for pot in [tanh, firas] {
                let (fx, fy) = pot.circle_force_lanes(px, py, cx, cy, size);
                for i in 0..8 {
                    let (sx, sy) = pot.circle_force_lanes(px.0[i], py.0[i], cx, cy, size);
                    assert_eq!((fx.0[i].to_bits(), fy.0[i].to_bits()), (sx.to_bits(), sy.to_bits()));
                }
            }
            // Against the existing per-obstacle forms (tanh: the platform exp, so to 1e-15).
            let p = Vector2::new(px.0[0], py.0[0]);
            let c = Vector2::new(cx, cy);
            let (fx, fy) = firas.circle_force_lanes(p[0], p[1], cx, cy, size);
            let Potential::Firas(f) = firas else { unreachable!() };
            let want = f.circle_force(&p, &c, size);
            assert!((Vector2::new(fx, fy) - want).norm() <= 1e-15 * (1.0 + want.norm()));
            let (fx, fy) = tanh.circle_force_lanes(p[0], p[1], cx, cy, size);
            let Potential::Tanh(t) = tanh else { unreachable!() };
            assert!((Vector2::new(fx, fy) - t.circle_force(&p, &c, size)).norm() < 1e-14);
        }
    }
}
