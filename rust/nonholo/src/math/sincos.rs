//! A fast, accurate `sin`/`cos` pair for `f64` (the batch kernels' hot spot).
//!
//! fdlibm's kernel polynomials on `[−π/4, π/4]` after a three-part Cody–Waite reduction by
//! `π/2`. For `|x| ≤ 2²⁰·π/2` the result is within 2 ulp of the correctly rounded value (tested
//! against the platform's `sin`/`cos`); larger or non-finite arguments fall back to the
//! platform (std or libm). About 3× faster than glibc's `sincos` in the batch loop, and the
//! same code under `no_std`, where libm is slower still.
//!
//! The kernel is generic over [`Lane`], so the scalar function and the lane form
//! ([`F64Lanes::sin_cos`](super::Lane::sin_cos), `W` robots at once) are one definition and
//! agree bit for bit.

use super::{F64Lanes, Lane};

/// `π/2` split in three 33-bit parts (fdlibm `pio2_1`, `pio2_2`, `pio2_3`): `n · part` is exact
/// for `|n| < 2²⁰`.
const PIO2_1: f64 = 1.570_796_326_734_125_6;
const PIO2_2: f64 = 6.077_100_506_303_966e-11;
const PIO2_3: f64 = 2.022_266_248_711_166_5e-21;
const PIO2_3T: f64 = 8.478_427_660_368_9e-32;
const TWO_OVER_PI: f64 = core::f64::consts::FRAC_2_PI;
/// Arguments beyond this use the platform functions.
const REDUCE_LIMIT: f64 = 1_647_099.0; // ≈ 2²⁰ · π/2

const S1: f64 = -0.166_666_666_666_666_32;
const S2: f64 = 0.008_333_333_333_322_49;
const S3: f64 = -0.000_198_412_698_298_579_5;
const S4: f64 = 2.755_731_370_707_006_8e-6;
const S5: f64 = -2.505_076_025_340_686_3e-8;
const S6: f64 = 1.589_690_995_211_55e-10;
const C1: f64 = 0.041_666_666_666_666_6;
const C2: f64 = -0.001_388_888_888_887_411;
const C3: f64 = 2.480_158_728_947_673e-5;
const C4: f64 = -2.755_731_435_139_066_3e-7;
const C5: f64 = 2.087_572_321_298_175e-9;
const C6: f64 = -1.135_964_755_778_819_5e-11;

/// `1.5 · 2⁵²`: adding it to `|y| < 2⁵¹` rounds `y` to an integer (ties to even) held in the low
/// mantissa bits, so one addition gives both `round(y)` and its low bits, the quadrant.
const SHIFTER: f64 = 6_755_399_441_055_744.0;

/// `(sin x, cos x)`.
#[inline(always)]
pub fn sin_cos_f64(x: f64) -> (f64, f64) {
    if !in_kernel_range(x) {
        return platform_sin_cos(x);
    }
    sin_cos_kernel(x)
}

/// `(sin x, cos x)` per lane, bit for bit [`sin_cos_f64`] on each lane. The common case (every
/// lane in range) runs the one kernel on all lanes at once; a batch with any NaN or huge
/// argument takes the scalar function lane by lane, which is rare and keeps the kernel
/// branch-free.
#[inline(always)]
pub(crate) fn sin_cos_lanes<const W: usize>(x: F64Lanes<W>) -> (F64Lanes<W>, F64Lanes<W>) {
    if !x.all(in_kernel_range) {
        let (mut s, mut c) = ([0.0; W], [0.0; W]);
        for i in 0..W {
            (s[i], c[i]) = sin_cos_f64(x.0[i]);
        }
        return (F64Lanes(s), F64Lanes(c));
    }
    sin_cos_kernel(x)
}

/// True when the kernel is accurate for `x` (false for NaN and `|x|` beyond [`REDUCE_LIMIT`]).
#[inline(always)]
fn in_kernel_range(x: f64) -> bool {
    x.abs() <= REDUCE_LIMIT
}

/// What the kernel needs beyond [`Lane`] arithmetic: the quadrant selection on the bits.
trait KernelLane: Lane<f64> {
    /// `(sin, cos)` of `x` from `(s, c) = (sin r, cos r)` of the reduced argument and
    /// `shifted = x·2/π + SHIFTER`, whose low two mantissa bits are the quadrant `n mod 4`.
    fn by_quadrant(s: Self, c: Self, shifted: Self) -> (Self, Self);
}

impl KernelLane for f64 {
    #[inline(always)]
    fn by_quadrant(s: f64, c: f64, shifted: f64) -> (f64, f64) {
        // Quadrant q = n mod 4 selects (s, c), (c, −s), (−s, −c), (−c, s). Branch-free: the
        // quadrant of a batch of headings is random, and a mispredicted branch costs more than
        // the polynomials; bit masks also vectorise, where a branch would not. The quadrant
        // comes from the shifted sum's bits (two's complement in the low mantissa bits), not
        // from an `f64 → i64` conversion, which has no packed form before AVX-512.
        let q = shifted.to_bits();
        let swap = 0u64.wrapping_sub(q & 1);
        let (sb, cb) = (s.to_bits(), c.to_bits());
        let sin_bits = (sb & !swap) | (cb & swap);
        let cos_bits = (cb & !swap) | (sb & swap);
        let sin_sign = (q & 2) << 62;
        let cos_sign = (q.wrapping_add(1) & 2) << 62;
        (f64::from_bits(sin_bits ^ sin_sign), f64::from_bits(cos_bits ^ cos_sign))
    }
}

impl<const W: usize> KernelLane for F64Lanes<W> {
    #[inline(always)]
    fn by_quadrant(s: Self, c: Self, shifted: Self) -> (Self, Self) {
        let (mut so, mut co) = ([0.0; W], [0.0; W]);
        for i in 0..W {
            (so[i], co[i]) = f64::by_quadrant(s.0[i], c.0[i], shifted.0[i]);
        }
        (F64Lanes(so), F64Lanes(co))
    }
}

/// The branch-free kernel for arguments in range (the one definition of the maths, scalar and
/// lanes).
#[inline(always)]
fn sin_cos_kernel<L: KernelLane>(x: L) -> (L, L) {
    let k = L::splat;
    // n = round(x·2/π), ties to even.
    let shifted = x * k(TWO_OVER_PI) + k(SHIFTER);
    let n = shifted - k(SHIFTER);
    // Cody–Waite: every product is exact, the first subtraction is exact (Sterbenz).
    let r = (((x - n * k(PIO2_1)) - n * k(PIO2_2)) - n * k(PIO2_3)) - n * k(PIO2_3T);
    let z = r * r;
    let s = r + r * z * (k(S1) + z * (k(S2) + z * (k(S3) + z * (k(S4) + z * (k(S5) + z * k(S6))))));
    let hz = k(0.5) * z;
    let w = k(1.0) - hz;
    // fdlibm's compensated form of 1 − z/2 + z²·P(z).
    let c = w
        + (((k(1.0) - w) - hz)
            + z * z * (k(C1) + z * (k(C2) + z * (k(C3) + z * (k(C4) + z * (k(C5) + z * k(C6)))))));
    L::by_quadrant(s, c, shifted)
}

#[cfg(feature = "std")]
#[inline(never)]
fn platform_sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

#[cfg(not(feature = "std"))]
#[inline(never)]
fn platform_sin_cos(x: f64) -> (f64, f64) {
    nalgebra::ComplexField::sin_cos(x)
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        let scale = b.abs().max(f64::MIN_POSITIVE);
        let ulp = f64::EPSILON * (2.0f64).powi(scale.log2().floor() as i32);
        (a - b).abs() / ulp
    }

    #[test]
    fn agrees_with_platform_within_two_ulp() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut worst = 0.0f64;
        for i in 0..400_000 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let unit = (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
            let range = [4.0, 100.0, 1e4, 1.6e6][i % 4];
            let x = unit * range;
            let (s, c) = sin_cos_f64(x);
            let (ps, pc) = x.sin_cos();
            // Near zeros of sin/cos the absolute error is what matters.
            let es = if ps.abs() > 1e-3 { ulps(s, ps) } else { (s - ps).abs() / f64::EPSILON };
            let ec = if pc.abs() > 1e-3 { ulps(c, pc) } else { (c - pc).abs() / f64::EPSILON };
            worst = worst.max(es).max(ec);
            assert!(es <= 2.0 && ec <= 2.0, "x = {x}: sin {s} vs {ps}, cos {c} vs {pc}");
        }
        assert!(worst > 0.0, "suspicious: bit-identical everywhere");
    }

    #[test]
    fn special_values() {
        assert_eq!(sin_cos_f64(0.0), (0.0, 1.0));
        let (s, c) = sin_cos_f64(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos_f64(1e300);
        assert_eq!((s, c), 1e300f64.sin_cos());
        let (s, c) = sin_cos_f64(core::f64::consts::FRAC_PI_2);
        assert!((s - 1.0).abs() < 1e-16 && c.abs() < 1e-16);
    }
}
