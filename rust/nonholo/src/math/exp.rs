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
pub(crate) const KERNEL_LIMIT: f64 = 707.0;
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
    // Left to the auto-vectorizer, the kernel came out scalar or 2 lanes wide (it was 40 % of
    // an FL + APF batch step), so x86-64 gets it written in packed instructions: the same
    // operations in the same order, hence the same bits on every lane.
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    if let Some(y) = x86::exp_kernel(&x.0) {
        return F64Lanes(y);
    }
    x.map(exp_kernel::<f64>)
}

/// [`exp_kernel`] in AVX-512F / AVX2 instructions, chosen at run time (std caches the
/// detection). Each intrinsic is one IEEE operation of the scalar kernel — no FMA, no
/// reassociation — so every lane equals [`exp_kernel`] bit for bit.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[allow(unsafe_code)]
mod x86 {
    use super::{INV_LN2, LN2_HI, LN2_LO, P1, P2, P3, P4, P5, SHIFTER};
    use core::arch::x86_64::*;

    /// The kernel on `W` lanes, 8 (AVX-512F) or 4 (AVX2) at a time; `None` when the CPU has
    /// neither or `W` is not a multiple of the width.
    #[inline]
    pub(super) fn exp_kernel<const W: usize>(x: &[f64; W]) -> Option<[f64; W]> {
        let mut out = [0.0; W];
        if W.is_multiple_of(8) && std::is_x86_feature_detected!("avx512f") {
            for (o, i) in out.chunks_exact_mut(8).zip(x.chunks_exact(8)) {
                // SAFETY: AVX-512F was detected; both chunks hold 8 values.
                unsafe { exp8(i.as_ptr(), o.as_mut_ptr()) };
            }
            return Some(out);
        }
        if W.is_multiple_of(4) && std::is_x86_feature_detected!("avx2") {
            for (o, i) in out.chunks_exact_mut(4).zip(x.chunks_exact(4)) {
                // SAFETY: AVX2 was detected; both chunks hold 4 values.
                unsafe { exp4(i.as_ptr(), o.as_mut_ptr()) };
            }
            return Some(out);
        }
        None
    }

    /// One packed form of the kernel per instruction set, from one text: `$w` lanes under
    /// `$feature`, with that set's intrinsics. SAFETY of the generated fn: the CPU has
    /// `$feature`; `x` and `out` point at `$w` values.
    macro_rules! packed_kernel {
        ($name:ident, $feature:literal, $w:literal, $set1:ident, $mul:ident, $add:ident, $sub:ident,
         $div:ident, $load:ident, $store:ident, $to_int:ident, $to_f64:ident, $set1_i:ident,
         $sub_i:ident, $add_i:ident, $shl_i:ident) => {
            #[doc = concat!(stringify!($w), " lanes under ", $feature, ".")]
            #[target_feature(enable = $feature)]
            unsafe fn $name(x: *const f64, out: *mut f64) {
                let (k, mul, add, sub, div) = ($set1, $mul, $add, $sub, $div);
                // SAFETY: the caller's pointers hold `$w` values (unaligned loads and stores).
                let x = unsafe { $load(x) };
                let shifted = add(mul(x, k(INV_LN2)), k(SHIFTER));
                let n = sub(shifted, k(SHIFTER));
                let hi = sub(x, mul(n, k(LN2_HI)));
                let lo = mul(n, k(LN2_LO));
                let r = sub(hi, lo);
                let z = mul(r, r);
                let poly =
                    add(k(P1), mul(z, add(k(P2), mul(z, add(k(P3), mul(z, add(k(P4), mul(z, k(P5)))))))));
                let c = sub(r, mul(z, poly));
                let y = sub(k(1.0), sub(sub(lo, div(mul(r, c), sub(k(2.0), c))), hi));
                let bits = $sub_i($to_int(shifted), $set1_i(SHIFTER.to_bits() as i64));
                let pow2 = $to_f64($shl_i::<52>($add_i(bits, $set1_i(1023))));
                // SAFETY: as above.
                unsafe { $store(out, mul(y, pow2)) };
            }
        };
    }

    packed_kernel!(
        exp8,
        "avx512f",
        8,
        _mm512_set1_pd,
        _mm512_mul_pd,
        _mm512_add_pd,
        _mm512_sub_pd,
        _mm512_div_pd,
        _mm512_loadu_pd,
        _mm512_storeu_pd,
        _mm512_castpd_si512,
        _mm512_castsi512_pd,
        _mm512_set1_epi64,
        _mm512_sub_epi64,
        _mm512_add_epi64,
        _mm512_slli_epi64
    );
    packed_kernel!(
        exp4,
        "avx2",
        4,
        _mm256_set1_pd,
        _mm256_mul_pd,
        _mm256_add_pd,
        _mm256_sub_pd,
        _mm256_div_pd,
        _mm256_loadu_pd,
        _mm256_storeu_pd,
        _mm256_castpd_si256,
        _mm256_castsi256_pd,
        _mm256_set1_epi64x,
        _mm256_sub_epi64,
        _mm256_add_epi64,
        _mm256_slli_epi64
    );
}

/// True when the kernel applies (false for NaN and `|x| > 707`).
#[inline(always)]
fn in_kernel_range(x: f64) -> bool {
    x.abs() <= KERNEL_LIMIT
}

/// What the kernel needs beyond [`Lane`] arithmetic: `2ᵏ` from the shifted sum's bits.
pub(crate) trait KernelLane: Lane<f64> {
    /// `2ᵏ` where `k` is the integer held in the low mantissa bits of `shifted = y + SHIFTER`
    /// (two's complement); `|k| ≤ 1021` in range.
    fn pow2(shifted: Self) -> Self;
}

impl<const W: usize> KernelLane for F64Lanes<W> {
    #[inline(always)]
    fn pow2(shifted: Self) -> Self {
        Self(core::array::from_fn(|i| f64::pow2(shifted.0[i])))
    }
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

/// `eˣ` as a fraction `(num, den)`, `eˣ = num/den`, for `x` in `[−KERNEL_LIMIT, 0]` (the
/// caller clamps; outside, the numbers mean nothing): the kernel's reduction and polynomial with
/// its rational step left undivided, `eʳ = 1 + r + r·c/(2 − c) = (2 + 2r − c)/(2 − c)`, so
/// `num = (2 + 2r − c)·2ⁿ ≤ 2.7` and `den = 2 − c ∈ [1.6, 2.4]`. For a caller that divides
/// anyway (the tanh force folds this division into its own); `num/den` is within 3 ulp of `eˣ`.
/// Branch-free, the same bits for scalars and lanes.
#[inline(always)]
pub(crate) fn exp_fraction<L: KernelLane>(x: L) -> (L, L) {
    let k = L::splat;
    let shifted = x * k(INV_LN2) + k(SHIFTER);
    let n = shifted - k(SHIFTER);
    let r = (x - n * k(LN2_HI)) - n * k(LN2_LO);
    let z = r * r;
    let c = r - z * (k(P1) + z * (k(P2) + z * (k(P3) + z * (k(P4) + z * k(P5)))));
    ((k(2.0) + k(2.0) * r - c) * L::pow2(shifted), k(2.0) - c)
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
    fn the_fraction_is_within_three_ulp_and_lanes_equal_scalars() {
        let mut g = SplitMix64::new(11);
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let x = -g.range(0.0, [1.0, 20.0, 300.0, KERNEL_LIMIT][i % 4]);
            let (num, den) = exp_fraction(x);
            let e = ulps(num / den, x.exp());
            worst = worst.max(e);
            assert!(e <= 3.0, "x = {x}: {} vs {}", num / den, x.exp());
        }
        assert!(worst > 0.0, "suspicious: bit-identical everywhere");
        for x in [0.0, -0.0, -1e-300, -KERNEL_LIMIT] {
            let (num, den) = exp_fraction(x);
            assert!(ulps(num / den, x.exp()) <= 3.0, "{x}");
        }
        for _ in 0..10_000 {
            let x = F64Lanes::<8>(core::array::from_fn(|_| -g.range(0.0, 50.0)));
            let (num, den) = exp_fraction(x);
            for i in 0..8 {
                let (sn, sd) = exp_fraction(x.0[i]);
                assert_eq!((num.0[i].to_bits(), den.0[i].to_bits()), (sn.to_bits(), sd.to_bits()));
            }
        }
    }

    #[test]
    fn lanes_equal_the_scalar_function() {
        fn check<const W: usize>(g: &mut SplitMix64, span: f64) {
            let x = F64Lanes::<W>(core::array::from_fn(|_| g.range(-span, span)));
            let e = exp_lanes(x);
            for i in 0..W {
                assert_eq!(e.0[i].to_bits(), exp_f64(x.0[i]).to_bits(), "W = {W}, x = {}", x.0[i]);
            }
        }
        let mut g = SplitMix64::new(9);
        // 8 and 16: AVX-512 on such CPUs; 4: AVX2; 2 and 3: the portable loop. The whole range.
        for _ in 0..20_000 {
            check::<8>(&mut g, 40.0);
            check::<16>(&mut g, 707.0);
            check::<4>(&mut g, 707.0);
            check::<2>(&mut g, 40.0);
            check::<3>(&mut g, 1.0);
        }
        // One lane out of range: the whole batch lane by lane, same numbers.
        let x = F64Lanes([1.0, 800.0, f64::NAN, -3.0]);
        let e = exp_lanes(x);
        for i in 0..4 {
            assert_eq!(e.0[i].to_bits(), exp_f64(x.0[i]).to_bits());
        }
    }
}
