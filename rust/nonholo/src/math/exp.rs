//! `eˣ` for `f64` as one definition for scalars and lanes (the potential-field kernels' hot
//! spot: one exponential per robot and obstacle).
//!
//! fdlibm's `e_exp.c`: `x = k ln 2 + r` with `|r| ≤ ln 2 / 2` (Cody–Waite, `ln 2` in two parts),
//! the rational form `eʳ = 1 + r + r·c/(2 − c)` with `c = r − r²·P(r²)` (degree-5 Remez
//! polynomial), then `2ᵏ` set in the exponent bits. Within 1 ulp of the correctly rounded value
//! for `|x| ≤ 707` (tested against the platform's `exp`); larger, non-finite or NaN arguments
//! take the platform function. Branch-free in range, so `W` lanes run as packed SIMD, and the
//! lane form ([`F64Lanes::exp`](super::Lane::exp)) equals [`exp_f64`] on each lane bit for bit.

use super::{F64Lanes, Lane};

const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
const INV_LN2: f64 = core::f64::consts::LOG2_E;
const P1: f64 = 1.666_666_666_666_660_2e-1;
const P2: f64 = -2.777_777_777_701_559_3e-3;
const P3: f64 = 6.613_756_321_437_934e-5;
const P4: f64 = -1.653_390_220_546_525_2e-6;
const P5: f64 = 4.138_136_797_057_238_5e-8;
/// Arguments beyond this use the platform `exp` (`2ᵏ` stays a normal number inside).
const KERNEL_LIMIT: f64 = 707.0;
/// `1.5 · 2⁵²`: `y + SHIFTER` rounds `y` to an integer held in the low mantissa bits.
const SHIFTER: f64 = 6_755_399_441_055_744.0;

/// `eˣ` (≤ 1 ulp), the same number on every platform and in every lane.
///
/// ```
/// use nonholo::math::exp_f64;
/// assert_eq!(exp_f64(0.0), 1.0);
/// assert!((exp_f64(1.0) - core::f64::consts::E).abs() <= f64::EPSILON * 3.0);
/// assert_eq!(exp_f64(-1e4), 0.0);
/// ```
#[inline(always)]
pub fn exp_f64(x: f64) -> f64 {
    if !in_kernel_range(x) {
        return platform_exp(x);
    }
    exp_kernel(x)
}

/// [`exp_f64`] per lane; a batch with any lane out of range takes the scalar function lane by
/// lane (rare: the potential fields evaluate `e^{−2σs}` with moderate `s`).
#[inline(always)]
pub(crate) fn exp_lanes<const W: usize>(x: F64Lanes<W>) -> F64Lanes<W> {
    if !x.all(in_kernel_range) {
        return x.map(exp_f64);
    }
    exp_kernel(x)
}

/// True when the kernel applies (false for NaN and `|x| > 707`).
#[inline(always)]
fn in_kernel_range(x: f64) -> bool {
    x.abs() <= KERNEL_LIMIT
}

/// What the kernel needs beyond [`Lane`] arithmetic: `2ᵏ` from the shifted sum's bits.
trait KernelLane: Lane<f64> {
    /// `2ᵏ` where `k` is the integer held in the low mantissa bits of `shifted = y + SHIFTER`
    /// (two's complement); `|k| ≤ 1021` in range.
    fn pow2(shifted: Self) -> Self;
}

impl KernelLane for f64 {
    #[inline(always)]
    fn pow2(shifted: f64) -> f64 {
        // The integer k sits in the low bits as k + 2⁵¹ above the shifter's own bits; integer
        // arithmetic on the bits (no f64 → i64 conversion, which has no packed form before
        // AVX-512) moves it into the exponent field.
        let k = shifted.to_bits().wrapping_sub(SHIFTER.to_bits());
        f64::from_bits(k.wrapping_add(1023) << 52)
    }
}

impl<const W: usize> KernelLane for F64Lanes<W> {
    #[inline(always)]
    fn pow2(shifted: Self) -> Self {
        shifted.map(f64::pow2)
    }
}

/// The branch-free kernel (the one definition, scalar and lanes).
#[inline(always)]
fn exp_kernel<L: KernelLane>(x: L) -> L {
    let k = L::splat;
    let shifted = x * k(INV_LN2) + k(SHIFTER);
    let n = shifted - k(SHIFTER);
    // Cody–Waite: n·LN2_HI is exact (LN2_HI has 32 trailing zero bits), so is x − n·LN2_HI.
    let hi = x - n * k(LN2_HI);
    let lo = n * k(LN2_LO);
    let r = hi - lo;
    let z = r * r;
    let c = r - z * (k(P1) + z * (k(P2) + z * (k(P3) + z * (k(P4) + z * k(P5)))));
    let y = k(1.0) - ((lo - (r * c) / (k(2.0) - c)) - hi);
    y * L::pow2(shifted)
}

#[cfg(feature = "std")]
#[inline(never)]
fn platform_exp(x: f64) -> f64 {
    x.exp()
}

#[cfg(not(feature = "std"))]
#[inline(never)]
fn platform_exp(x: f64) -> f64 {
    nalgebra::ComplexField::exp(x)
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use crate::math::SplitMix64;

    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let ulp = f64::EPSILON * (2.0f64).powi(b.abs().log2().floor() as i32);
        (a - b).abs() / ulp
    }

    #[test]
    fn within_one_ulp_of_the_platform() {
        let mut g = SplitMix64::new(5);
        let mut worst = 0.0f64;
        for i in 0..400_000 {
            let range = [1.0, 20.0, 300.0, 707.0][i % 4];
            let x = g.range(-range, range);
            let (ours, platform) = (exp_f64(x), x.exp());
            let e = ulps(ours, platform);
            worst = worst.max(e);
            // Both are within 1 ulp of the true value, so at most 1 apart when they differ.
            assert!(e <= 1.0, "x = {x}: {ours} vs {platform}");
        }
        assert!(worst <= 1.0);
        for x in [0.0, -0.0, 1e-300, -1e-300, 707.0, -707.0, 708.0, 709.7, -745.0, -746.0] {
            assert!(ulps(exp_f64(x), x.exp()) <= 1.0, "{x}");
        }
        assert_eq!(exp_f64(f64::INFINITY), f64::INFINITY);
        assert_eq!(exp_f64(f64::NEG_INFINITY), 0.0);
        assert!(exp_f64(f64::NAN).is_nan());
        assert_eq!(exp_f64(1000.0), f64::INFINITY);
    }

    #[test]
    fn lanes_equal_the_scalar_function() {
        let mut g = SplitMix64::new(9);
        for _ in 0..20_000 {
            let x = F64Lanes::<8>(core::array::from_fn(|_| g.range(-40.0, 40.0)));
            let e = exp_lanes(x);
            for i in 0..8 {
                assert_eq!(e.0[i].to_bits(), exp_f64(x.0[i]).to_bits());
            }
        }
        // One lane out of range: the whole batch lane by lane, same numbers.
        let x = F64Lanes([1.0, 800.0, f64::NAN, -3.0]);
        let e = exp_lanes(x);
        for i in 0..4 {
            assert_eq!(e.0[i].to_bits(), exp_f64(x.0[i]).to_bits());
        }
    }
}
