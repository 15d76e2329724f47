//! The crate's one random-number generator: SplitMix64 (Steele, Lea & Flood 2014), seeded,
//! allocation-free and the same stream on every platform.
//!
//! Used wherever nonholo draws numbers: the explicit-MPC builder's probes, randomised starts
//! and obstacle fields of campaigns, and the tests. Independent streams come from
//! [`SplitMix64::stream`]: `(seed, index)` → a generator, so environment `i` of a batch draws
//! the same numbers whether the batch runs serially, in parallel or alone.

use nalgebra::ComplexField;

/// SplitMix64: a 64-bit state advanced by the golden-ratio increment and mixed by two
/// xor-shift-multiply rounds. Passes BigCrush; not cryptographic.
///
/// ```
/// use nonholo::math::SplitMix64;
/// let mut a = SplitMix64::new(7);
/// let mut b = SplitMix64::new(7);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let u = a.uniform();
/// assert!((0.0..1.0).contains(&u));
/// // Streams of one seed differ, and do not depend on how many other streams were drawn.
/// assert_ne!(SplitMix64::stream(7, 0).next_u64(), SplitMix64::stream(7, 1).next_u64());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SplitMix64(u64);

/// The golden-ratio increment `⌊2⁶⁴/φ⌋` of SplitMix64.
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

impl SplitMix64 {
    /// A generator whose state is `seed`.
    pub const fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// Stream `index` of `seed`: the generator seeded with the `index`-th output of
    /// `SplitMix64::new(seed)` mixed once more, so neighbouring streams are unrelated.
    pub fn stream(seed: u64, index: u64) -> Self {
        let mut base = Self(seed ^ mix(index.wrapping_add(1).wrapping_mul(GAMMA)));
        Self(base.next_u64())
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GAMMA);
        mix(self.0)
    }

    /// A uniform number in `[0, 1)` with 53 random bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A uniform number in `[lo, hi)` (`lo + (hi − lo)·u`).
    #[inline]
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A standard normal number (Box–Muller, one of the pair):
    /// `√(−2 ln u₁) cos(2π u₂)`, `u₁` floored at 10⁻³⁰⁰.
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        ComplexField::sqrt(-2.0 * ComplexField::ln(u1)) * ComplexField::cos(2.0 * core::f64::consts::PI * u2)
    }
}

/// The SplitMix64 output mix of a state.
#[inline]
const fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_reference_splitmix64() {
        // First outputs of SplitMix64 seeded with 1234567 (Vigna's reference implementation).
        let mut g = SplitMix64::new(1_234_567);
        assert_eq!(g.next_u64(), 6_457_827_717_110_365_317);
        assert_eq!(g.next_u64(), 3_203_168_211_198_807_973);
        assert_eq!(g.next_u64(), 9_817_491_932_198_370_423);
    }

    #[test]
    fn uniforms_and_normals_have_the_right_moments() {
        let mut g = SplitMix64::new(3);
        let n = 200_000;
        let (mut s, mut s2, mut z, mut z2) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..n {
            let u = g.uniform();
            assert!((0.0..1.0).contains(&u));
            s += u;
            s2 += u * u;
            let x = g.normal();
            z += x;
            z2 += x * x;
        }
        let nf = n as f64;
        assert!((s / nf - 0.5).abs() < 5e-3 && (s2 / nf - 1.0 / 3.0).abs() < 5e-3);
        assert!((z / nf).abs() < 1e-2 && (z2 / nf - 1.0).abs() < 2e-2);
        let r = g.range(-2.0, 3.0);
        assert!((-2.0..3.0).contains(&r));
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: [u64; 4] = core::array::from_fn(|i| SplitMix64::stream(11, i as u64).next_u64());
        let b: [u64; 4] = core::array::from_fn(|i| SplitMix64::stream(11, i as u64).next_u64());
        assert_eq!(a, b);
        for i in 0..4 {
            for j in i + 1..4 {
                assert_ne!(a[i], a[j]);
            }
        }
        assert_ne!(SplitMix64::stream(11, 0), SplitMix64::stream(12, 0));
    }
}
