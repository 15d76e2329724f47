//! The bounded tanh repulsion of the spherical-robot paper (spec `spherical.md` §5, Eq. 34–37).

use super::{centre_distance, check_non_negative};
use crate::error::{check_positive, Result};
use crate::math::{Lane, Matrix2, Real, Vector2};
#[cfg(feature = "alloc")]
use crate::obstacles::ObstacleField;

/// Relative force level below which [`TanhRepulsion`] drops an obstacle from a field sum:
/// obstacles with `|F_i| < 10⁻¹² η` are skipped (see [`TanhRepulsion::cutoff`]).
pub const TANH_CUTOFF_FRACTION: f64 = 1e-12;

/// Bounded repulsion with a tanh profile in the signed distance `s` between the robot disc and
/// an obstacle (spec `spherical.md` §5, Eq. 35, RECONSTRUCTED form; generalised here from circles
/// to any shape):
///
/// $$g(s) = \tfrac12\big[1 - \tanh(\sigma s)\big] = \frac{1}{1 + e^{2\sigma s}},\qquad
///   F = \eta\, g(s)\, n,$$
///
/// with `n` the unit outward normal of the obstacle (`∇s`). For a circle obstacle of inflated
/// size `D_i` (obstacle radius plus robot radius) centred at `p_o`, `s = d_i − D_i` with
/// `d_i = ‖p − p_o‖` (Eq. 34) and `n = (p − p_o)/d_i`, exactly the spec's
/// `F_i = η g_i (p − p_oi)/d_i`. The field of several obstacles is the sum (Eq. 36).
///
/// Properties (spec §11, T16): `0 < |F| ≤ η`; `F` points away from the obstacle;
/// `|F| = η/2` on the boundary `s = 0`; `|F| ≈ η e^{−2σs}` far away (`< 10⁻³ η` beyond
/// `s = 4/σ`).
///
/// **A gradient field.** The paper defines the force directly, but it is the negative gradient
/// of
///
/// $$\Phi(s) = \frac{\eta}{2\sigma}\ln\!\big(1 + e^{-2\sigma s}\big),\qquad
///   -\Phi'(s) = \eta\, g(s),$$
///
/// so `F = −∇Φ(s(p))` wherever the signed distance is differentiable (`∇s = n`, off the medial
/// axis). For a circle that is everywhere except the centre `p = p_o` (inside the obstacle),
/// where the direction of `F` is undefined; the guard `d ← max(d, 10⁻⁹)` makes `F → 0` there.
///
/// ```
/// use nonholo::math::Vector2;
/// use nonholo::potential::TanhRepulsion;
/// let rep = TanhRepulsion::<f64>::default(); // η = 4, σ = 2
/// // On the boundary of a circle of size D = 1: |F| = η/2, pointing away.
/// let f = rep.circle_force(&Vector2::new(1.0, 0.0), &Vector2::zeros(), 1.0);
/// assert!((f - Vector2::new(2.0, 0.0)).norm() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct TanhRepulsion<T> {
    /// Gain `η` \[m\] (`>= 0`): the largest force, reached deep inside. Default 4.0 m
    /// (spec `spherical.md` §9, RECONSTRUCTED).
    pub eta: T,
    /// Steepness `σ` [1/m] (`> 0`): the field decays as `e^{−2σs}`. Default 2.0 1/m
    /// (spec `spherical.md` §9, RECONSTRUCTED).
    pub sigma: T,
}

impl<T: Real> Default for TanhRepulsion<T> {
    fn default() -> Self {
        Self { eta: T::c(4.0), sigma: T::c(2.0) }
    }
}

/// `1/(1 + e^x)` without overflow.
#[inline]
fn logistic_neg<T: Real>(x: T) -> T {
    if x >= T::zero() {
        let e = (-x).exp();
        e / (T::one() + e)
    } else {
        T::one() / (T::one() + x.exp())
    }
}

/// `ln(1 + e^x)` without overflow or cancellation.
#[inline]
fn softplus<T: Real>(x: T) -> T {
    x.max(T::zero()) + (-x.abs()).exp().ln_1p()
}

impl<T: Real> TanhRepulsion<T> {
    /// Checks `η` finite and `>= 0`, `σ` finite and `> 0`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::error::Error::InvalidParameter) /
    /// [`Error::NonFinite`](crate::error::Error::NonFinite) naming `eta` or `sigma`.
    pub fn validate(&self) -> Result<()> {
        check_non_negative("eta", self.eta)?;
        check_positive("sigma", self.sigma)?;
        // Within the world bound every potential and gradient stays finite.
        crate::error::check_magnitude("eta", self.eta.to_f64())?;
        crate::error::check_scale("sigma", self.sigma)?;
        Ok(())
    }

    /// The profile `g(s) = ½[1 − tanh(σ s)] = 1/(1 + e^{2σs})` (Eq. 35), in `(0, 1)`, computed
    /// in the logistic form so it keeps its relative accuracy far from the obstacle.
    #[inline]
    pub fn gain(&self, s: T) -> T {
        logistic_neg(T::c(2.0) * self.sigma * s)
    }

    /// [`TanhRepulsion::gain`] per lane with the crate's exponential kernel
    /// ([`Lane::exp`], [`crate::math::exp_f64`]): the same function to within 1 ulp of the
    /// exponential, branch-free (`e = e^{−|x|}`, `g = e/(1 + e)` for `x ≥ 0`, `1/(1 + e)`
    /// otherwise, `x = 2σs`). The lane-generic laws use it; [`TanhRepulsion::gain`] (platform
    /// `exp`) keeps the spherical laws' published numbers.
    #[inline(always)]
    pub fn gain_lanes<L: Lane<T>>(&self, s: L) -> L {
        let x = L::splat(T::c(2.0) * self.sigma) * s;
        let e = (L::splat(T::zero()) - x.abs()).exp();
        let one = L::splat(T::one());
        L::select(x.lt(L::splat(T::zero())), one / (one + e), e / (one + e))
    }

    /// The potential `Φ(s) = η/(2σ) ln(1 + e^{−2σs})` whose negative derivative is `η g(s)`.
    #[inline]
    pub fn potential(&self, s: T) -> T {
        let two_sigma = T::c(2.0) * self.sigma;
        self.eta / two_sigma * softplus(-two_sigma * s)
    }

    /// The force `F = η g(s) n` for signed distance `s` and unit outward normal `n` (Eq. 35);
    /// `n` is, e.g., [`Contact::normal`](crate::obstacles::Contact::normal).
    #[inline]
    pub fn force(&self, s: T, normal: &Vector2<T>) -> Vector2<T> {
        normal * (self.eta * self.gain(s))
    }

    /// The cut-off distance of the field sums: `|F| = η g(s) < 10⁻¹² η` for every
    /// `s > s_c`, with
    ///
    /// $$s_c = \frac{\ln 10^{12}}{2\sigma}\approx\frac{13.8}{\sigma}$$
    ///
    /// (6.9 m at σ = 2). Dropping the obstacles beyond `s_c` changes the force by less than
    /// `10⁻¹² η` per obstacle and the potential by less than `10⁻¹² η/(2σ)`.
    #[inline]
    pub fn cutoff(&self) -> T {
        T::c(1.0 / TANH_CUTOFF_FRACTION).ln() / (T::c(2.0) * self.sigma)
    }

    /// `Φ(d − D)` of a circle obstacle of inflated size `size = D` centred at `centre`.
    #[inline]
    pub fn circle_potential(&self, p: &Vector2<T>, centre: &Vector2<T>, size: T) -> T {
        let (d, _) = centre_distance(p, centre);
        self.potential(d - size)
    }

    /// Force of a circle obstacle of inflated size `size = D_i` centred at `centre = p_oi`
    /// (Eq. 34–35): `F_i = η g(d_i − D_i) (p − p_oi)/d_i`, `d_i = max(‖p − p_oi‖, 10⁻⁹)`.
    #[inline]
    pub fn circle_force(&self, p: &Vector2<T>, centre: &Vector2<T>, size: T) -> Vector2<T> {
        let (d, n) = centre_distance(p, centre);
        self.force(d - size, &n)
    }

    /// Jacobian `∂F_i/∂p` of [`circle_force`](Self::circle_force) (symmetric, as for any gradient
    /// field):
    ///
    /// $$\frac{\partial F_i}{\partial p} = \eta\, g'(s)\, n n^\top
    ///   + \frac{\eta\, g(s)}{d_i}\,(I - n n^\top),\qquad g'(s) = -2\sigma\, g(s)\,[1 - g(s)],$$
    ///
    /// with `s = d_i − D_i`, `n = (p − p_oi)/d_i`. Its eigenvalues are `η g'(s) ∈ [−ησ/2, 0)`
    /// along `n` and `η g(s)/d_i` across.
    pub fn circle_jacobian(&self, p: &Vector2<T>, centre: &Vector2<T>, size: T) -> Matrix2<T> {
        let (d, n) = centre_distance(p, centre);
        let x = T::c(2.0) * self.sigma * (d - size);
        // g(1 − g) = e^{−|x|}/(1 + e^{−|x|})², symmetric in x and free of cancellation.
        let e = (-x.abs()).exp();
        let g_one_minus_g = e / ((T::one() + e) * (T::one() + e));
        let dg = -T::c(2.0) * self.sigma * g_one_minus_g;
        let g = logistic_neg(x);
        let nnt = n * n.transpose();
        nnt * (self.eta * dg) + (Matrix2::identity() - nnt) * (self.eta * g / d)
    }

    /// The field of several circle obstacles `(centre, size)` (Eq. 36), summed over all of them
    /// (no cut-off; for the `no_std` path and for small sets).
    pub fn circles_force(&self, p: &Vector2<T>, circles: &[(Vector2<T>, T)]) -> Vector2<T> {
        circles.iter().fold(Vector2::zeros(), |acc, (c, size)| acc + self.circle_force(p, c, *size))
    }
}

#[cfg(feature = "alloc")]
impl TanhRepulsion<f64> {
    /// The field force `F = Σ_i η g(s_i) n_i` (Eq. 36) on a robot disc of radius `r` at `p` at
    /// time `t`, with `s_i` and `n_i` the disc's signed distance to obstacle `i` and the outward
    /// normal ([`ObstacleField::contact`]). For circle obstacles this is Eq. 35 with
    /// `D_i = obstacle radius + r`. Only the obstacles within [`cutoff`](Self::cutoff) are
    /// visited (through the broad phase of [`ObstacleField::for_each_within`]); each one skipped
    /// contributes less than `10⁻¹² η`.
    pub fn field_force(&self, field: &ObstacleField, p: &Vector2<f64>, r: f64, t: f64) -> Vector2<f64> {
        let mut f = Vector2::zeros();
        field.for_each_within(p, r, t, self.cutoff(), |_, c| f += self.force(c.distance, &c.normal));
        f
    }

    /// The field potential `Σ_i Φ(s_i)` over the obstacles within [`cutoff`](Self::cutoff), the
    /// potential of [`field_force`](Self::field_force) (it jumps by less than `10⁻¹² η/(2σ)`
    /// where an obstacle crosses the cut-off).
    pub fn field_potential(&self, field: &ObstacleField, p: &Vector2<f64>, r: f64, t: f64) -> f64 {
        let mut u = 0.0;
        field.for_each_within(p, r, t, self.cutoff(), |_, c| u += self.potential(c.distance));
        u
    }
}

/// The modified error of Eq. 37, `ē = e + F` with `e = r − p`: the robot tracks the reference
/// shifted by the repulsive field, `r + F` (spec `spherical.md` §5).
///
/// $$\bar e = r - p + F$$
#[inline]
pub fn modified_error<T: Real>(e: &Vector2<T>, force: &Vector2<T>) -> Vector2<T> {
    e + force
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gain_matches_tanh_form_and_potential_is_stable() {
        let rep = TanhRepulsion::<f64>::default();
        for k in -400..=400 {
            let s = k as f64 * 0.01;
            let tanh_form = 0.5 * (1.0 - (rep.sigma * s).tanh());
            assert!((rep.gain(s) - tanh_form).abs() < 1e-15, "s = {s}");
            let direct = rep.eta / (2.0 * rep.sigma) * (-2.0 * rep.sigma * s).exp().ln_1p();
            assert!((rep.potential(s) - direct).abs() <= 1e-14 * direct.max(1e-3), "s = {s}");
        }
        // Far away and deep inside: no overflow, the asymptotes.
        assert!((rep.gain(100.0) / (-400.0f64).exp() - 1.0).abs() < 1e-12);
        assert!((rep.potential(-100.0) - 4.0 * 100.0).abs() < 1e-12);
        assert_eq!(rep.gain(0.0), 0.5);
    }

    #[test]
    fn cutoff_is_where_the_force_falls_below_the_fraction() {
        for sigma in [0.5, 2.0, 7.0] {
            let rep = TanhRepulsion { eta: 4.0, sigma };
            let sc = rep.cutoff();
            assert!(rep.gain(sc) < TANH_CUTOFF_FRACTION);
            assert!(rep.gain(sc * 0.999) > TANH_CUTOFF_FRACTION);
        }
    }

    #[test]
    fn validate_names_the_field() {
        use crate::error::Error;
        let bad = TanhRepulsion { eta: 4.0, sigma: 0.0 };
        assert!(matches!(bad.validate(), Err(Error::InvalidParameter { field: "sigma", .. })));
        let bad = TanhRepulsion { eta: f64::NAN, sigma: 2.0 };
        assert_eq!(bad.validate(), Err(Error::NonFinite { field: "eta" }));
        assert!(TanhRepulsion::<f32>::default().validate().is_ok());
    }
}
