//! The one math vocabulary of the crate: the scalar bound, vector aliases and angle helpers.
//!
//! Nothing else in the crate imports nalgebra directly; moving to another linear-algebra
//! version touches this file only.

mod atan2;
mod exp;
mod lanes;
mod rng;
mod sincos;

pub use atan2::{atan2_f64, atan2_lanes};
pub use exp::exp_f64;
pub use lanes::{F64Lanes, Lane, LaneMask, Mask};
pub use nalgebra::{RealField, SMatrix, SVector};
pub use rng::SplitMix64;
pub use sincos::sin_cos_f64;

/// The scalar type every model and controller is generic over (`f32` or `f64`).
pub trait Real: RealField + Copy + Default {
    /// True for NaN.
    fn is_nan(self) -> bool;
    /// Converts an `f64` constant into this scalar (exact for `f64`, rounded for `f32`).
    fn c(v: f64) -> Self;
    /// Converts this scalar to `f64` (for logging and the bindings).
    fn to_f64(self) -> f64;
    /// `(sin x, cos x)`; for `f64` the fast kernel [`sin_cos_f64`] (≤ 2 ulp), otherwise the
    /// platform function. Every law in the crate uses this.
    fn sincos(self) -> (Self, Self);
    /// `eˣ`; for `f64` the kernel [`exp_f64`] (≤ 1 ulp, the same bits in lanes), otherwise the
    /// platform function. The lane-generic laws ([`Lane::exp`]) use this; the older scalar laws
    /// call the platform `exp` through [`RealField`].
    fn exp_fast(self) -> Self;
    /// `eˣ` for `x ≤ 0` as a fraction `(num, den)`, `eˣ ≈ num/den`, for callers that divide
    /// anyway. For `f64` the kernel's undivided rational step (`num/den` within 3 ulp of `eˣ`;
    /// `x` below `−707` is taken as `−707`, where `eˣ < 10⁻³⁰⁷`, and NaN as `−707`), otherwise
    /// `(eˣ, 1)`.
    fn exp_fraction(self) -> (Self, Self);
}

impl Real for f64 {
    #[inline(always)]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline(always)]
    fn c(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sincos(self) -> (Self, Self) {
        sin_cos_f64(self)
    }
    #[inline(always)]
    fn exp_fast(self) -> Self {
        exp_f64(self)
    }
    #[inline(always)]
    fn exp_fraction(self) -> (Self, Self) {
        exp::exp_fraction(RealField::max(self, -exp::KERNEL_LIMIT))
    }
}

impl Real for f32 {
    #[inline(always)]
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
    #[inline(always)]
    fn c(v: f64) -> Self {
        v as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn sincos(self) -> (Self, Self) {
        nalgebra::ComplexField::sin_cos(self)
    }
    #[inline(always)]
    fn exp_fast(self) -> Self {
        nalgebra::ComplexField::exp(self)
    }
    #[inline(always)]
    fn exp_fraction(self) -> (Self, Self) {
        (nalgebra::ComplexField::exp(self), 1.0)
    }
}

/// `0` (a serde default).
#[cfg(feature = "serde")]
pub(crate) fn zero<T: Real>() -> T {
    T::zero()
}

/// `[0, 0]` (a serde default).
#[cfg(feature = "serde")]
pub(crate) fn zero2<T: Real>() -> Vector2<T> {
    Vector2::zeros()
}

/// `1.0` (a serde default).
#[cfg(feature = "serde")]
pub(crate) fn one_f64() -> f64 {
    1.0
}

/// A [`Vector2`] as the array `[x, y]` in serialized data.
#[cfg(feature = "serde")]
pub(crate) mod serde_vec2 {
    use super::{Real, Vector2};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub(crate) fn serialize<T: Real + Serialize, S: Serializer>(
        v: &Vector2<T>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        [v[0], v[1]].serialize(s)
    }

    pub(crate) fn deserialize<'de, T: Real + Deserialize<'de>, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Vector2<T>, D::Error> {
        let [x, y] = <[T; 2]>::deserialize(d)?;
        Ok(Vector2::new(x, y))
    }
}

/// A 2-vector (positions, velocities, inputs of two-input robots).
pub type Vector2<T> = SVector<T, 2>;
/// A 3-vector (unicycle pose `[x, y, θ]`).
pub type Vector3<T> = SVector<T, 3>;
/// A 2×2 matrix.
pub type Matrix2<T> = SMatrix<T, 2, 2>;

/// Wraps an angle to the half-open interval (−π, π].
///
/// $$\operatorname{wrap}(a) = a - 2\pi \left\lceil \frac{a - \pi}{2\pi} \right\rceil$$
///
/// ```
/// use nonholo::math::wrap_angle;
/// let pi = core::f64::consts::PI;
/// assert!((wrap_angle(3.0 * pi) - pi).abs() < 1e-12);
/// assert!((wrap_angle(-pi) - pi).abs() < 1e-12);
/// assert_eq!(wrap_angle(0.5), 0.5);
/// ```
#[inline]
pub fn wrap_angle<T: Real>(a: T) -> T {
    if in_wrap_range(a) {
        return a;
    }
    let pi = T::pi();
    let two_pi = T::two_pi();
    let mut w = a - two_pi * ((a - pi) / two_pi).ceil();
    if !(w > -pi - two_pi && w <= pi + two_pi) {
        // `|a| ≳ 10¹⁵`: the product lost the turn count (once 1e18 came back as 121.7). The
        // exact floating remainder (`fmod`) is in (−2π, 2π) for every finite `a`.
        w = T::c(a.to_f64() % core::f64::consts::TAU);
    }
    // Guard the rounding at the ends of the interval.
    if w <= -pi {
        w += two_pi;
    }
    if w > pi {
        w -= two_pi;
    }
    w
}

/// [`wrap_angle`] on each lane. Headings leave (−π, π] rarely (once a turn), so the lanes are
/// tested together and only a batch with a lane outside takes the scalar wrap, lane by lane.
///
/// ```
/// use nonholo::math::{wrap_angle_lanes, F64Lanes};
/// let w = wrap_angle_lanes(F64Lanes([0.5, 7.0]));
/// assert_eq!(w.0[0], 0.5);
/// assert!((w.0[1] - (7.0 - core::f64::consts::TAU)).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn wrap_angle_lanes<T: Real, L: Lane<T>>(a: L) -> L {
    if a.all(in_wrap_range) {
        a
    } else {
        a.map(wrap_angle)
    }
}

/// True when `a` is already in (−π, π] (so [`wrap_angle`] returns it unchanged).
#[inline(always)]
fn in_wrap_range<T: Real>(a: T) -> bool {
    a > -T::pi() && a <= T::pi()
}

/// `1/x` when it is exact, i.e. when `x` is a power of two whose reciprocal is a normal number
/// too; `None` otherwise. Then `a / x` and `a * (1/x)` are the same real number, so the
/// correctly rounded IEEE results are the same bits for every `a`: a division by such an `x`
/// may be written as the (much cheaper) multiplication without changing any result.
///
/// ```
/// use nonholo::math::exact_reciprocal;
/// assert_eq!(exact_reciprocal(0.5), Some(2.0));
/// assert_eq!(exact_reciprocal(0.4), None);
/// assert_eq!(exact_reciprocal(f64::MIN_POSITIVE / 2.0), None); // subnormal
/// ```
pub fn exact_reciprocal<T: Real>(x: T) -> Option<T> {
    let f = x.to_f64();
    // A normal power of two: zero mantissa bits, exponent neither 0 nor all ones; the f64
    // value must also be this scalar exactly (always for f64 and f32).
    let bits = f.to_bits();
    let (exp, mantissa) = ((bits >> 52) & 0x7ff, bits & ((1u64 << 52) - 1));
    if mantissa != 0 || exp == 0 || exp == 0x7ff || T::c(f) != x {
        return None;
    }
    let inv = T::one() / x;
    // The reciprocal must be normal in `T` too (it is exact then); `1/inv == x` and
    // `inv * x == 1` hold exactly for powers of two.
    let back = T::one() / inv;
    let normal = inv.to_f64().abs() >= f64::from(f32::MIN_POSITIVE) && inv.is_finite();
    (normal && back == x && inv * x == T::one() && (T::c(inv.to_f64()) == inv)).then_some(inv)
}

/// True when every component of `v` is finite.
#[inline]
pub fn all_finite<T: Real, const N: usize>(v: &SVector<T, N>) -> bool {
    v.iter().all(|c| c.is_finite())
}

/// Clamps `v` into `[lo, hi]`, returning the value and whether it was clipped.
#[inline]
pub fn clamp<T: Real>(v: T, lo: T, hi: T) -> (T, bool) {
    clamp_lanes::<T, T>(v, lo, hi)
}

/// [`clamp`] per lane: `lo` below, `hi` above, else `v` (a NaN is kept), and the lanes that
/// were clipped. The one definition; [`clamp`] is its one-lane case.
#[inline(always)]
pub fn clamp_lanes<T, L: Lane<T>>(v: L, lo: L, hi: L) -> (L, L::Mask) {
    let (below, above) = (v.lt(lo), v.gt(hi));
    (L::select(below, lo, L::select(above, hi, v)), below | above)
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn exact_reciprocals_are_exact_and_divisions_by_them_are_multiplications() {
        for k in -60..60 {
            let x = 2f64.powi(k);
            let inv = exact_reciprocal(x).unwrap();
            assert_eq!(inv, 2f64.powi(-k));
            assert_eq!(exact_reciprocal(-x), Some(-inv));
            for a in [1.0, -3.7, 1e-300, 5e-324, 1e300, f64::MAX, 0.1, -0.0, f64::INFINITY] {
                assert_eq!((a / x).to_bits(), (a * inv).to_bits(), "{a} / {x}");
            }
        }
        // 2⁻¹²⁸ is subnormal in f32 and 2¹²⁸ overflows: refused; 2⁻¹²⁷ ↔ 2¹²⁷ is exact.
        assert!(exact_reciprocal(f32::MIN_POSITIVE / 4.0).is_none());
        assert_eq!(exact_reciprocal(f32::MIN_POSITIVE / 2.0), Some(2f32.powi(127)));
        assert_eq!(exact_reciprocal(0.25f32), Some(4.0));
        for x in [0.0, -0.0, 0.4, 3.0, 1e-6, f64::INFINITY, f64::NAN, 2f64.powi(-1030)] {
            assert!(exact_reciprocal(x).is_none(), "{x}");
        }
    }

    #[test]
    fn wrap_is_in_range_and_preserves_angle() {
        let mut a = -50.0;
        while a < 50.0 {
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            let k = ((a - w) / (2.0 * PI)).round();
            assert!((a - w - 2.0 * PI * k).abs() < 1e-9);
            a += 0.0137;
        }
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(0.1f32) - 0.1).abs() < 1e-7);
    }
}
