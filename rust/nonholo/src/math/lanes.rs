//! Lane arithmetic: the control laws and integrators are written once over [`Lane`], and run
//! either on one scalar or on `W` robots at a time ([`F64Lanes`]).
//!
//! Why lanes: a batch of robots runs the same branch-free arithmetic on independent data, so
//! laying `W` robots side by side (structure of arrays) lets LLVM emit packed SIMD for every
//! operation (`W = 4` fills an AVX2 register) without intrinsics or `unsafe`. Every lane
//! operation is the scalar IEEE operation applied element by element, in the same order, so a
//! lane result is bit for bit the scalar result: the batch simulator relies on this for
//! "batch == loop of single steps". No operation fuses a multiply and an add (Rust never
//! contracts on its own), so SSE2 and AVX2 builds give the same bits too.

use core::ops::{Add, BitOr, Div, Mul, Not, Sub};

use nalgebra::{ComplexField, RealField};

use super::Real;

/// Arithmetic over a scalar `T` or over lanes of it.
///
/// Implemented for every [`Real`] (one lane: the scalar code paths) and for [`F64Lanes`]. Laws
/// written against it (e.g. [`crate::control::FeedbackLinearization::law_lanes`],
/// [`crate::models::Unicycle::rk4_fused_lanes`]) are the single definition of their maths.
pub trait Lane<T>:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// Every lane set to `v`.
    fn splat(v: T) -> Self;
    /// `(sin x, cos x)` per lane, the same numbers as [`Real::sincos`] on each lane.
    fn sin_cos(self) -> (Self, Self);
    /// `eˣ` per lane, the same numbers as [`Real::exp_fast`] on each lane.
    fn exp(self) -> Self;
    /// `eˣ` for `x ≤ 0` as a fraction `(num, den)` per lane, the same numbers as
    /// [`Real::exp_fraction`] on each lane.
    fn exp_fraction(self) -> (Self, Self);
    /// `f` applied to each lane (for rare, branchy corrections such as angle wrapping).
    fn map(self, f: impl Fn(T) -> T) -> Self;
    /// True when `p` holds for every lane. Evaluates `p` on all lanes, without early exit, so
    /// the test itself vectorises.
    fn all(self, p: impl Fn(T) -> bool) -> bool;

    /// Lane-wise truth values of comparisons (`bool` for one lane).
    type Mask: Mask;
    /// `self < other` per lane.
    fn lt(self, other: Self) -> Self::Mask;
    /// `self > other` per lane.
    fn gt(self, other: Self) -> Self::Mask;
    /// `self <= other` per lane.
    fn le(self, other: Self) -> Self::Mask;
    /// Per lane, `a` where `mask` is set, else `b`: a branch without branching, so clipping
    /// and saturation stay packed.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// `|x|` per lane (the scalar `abs`).
    fn abs(self) -> Self;
    /// `max(x, y)` per lane (the scalar `max`: a NaN operand yields the other one).
    fn max(self, other: Self) -> Self;
    /// `√x` per lane (correctly rounded, as the scalar `sqrt`).
    fn sqrt(self) -> Self;
}

/// The truth values of a [`Lane`] comparison.
pub trait Mask: Copy + BitOr<Output = Self> + Not<Output = Self> {
    /// True when any lane is set.
    fn any(self) -> bool;
}

impl Mask for bool {
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
}

impl<T: Real> Lane<T> for T {
    #[inline(always)]
    fn splat(v: T) -> Self {
        v
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        self.sincos()
    }
    #[inline(always)]
    fn exp(self) -> Self {
        self.exp_fast()
    }
    #[inline(always)]
    fn exp_fraction(self) -> (Self, Self) {
        Real::exp_fraction(self)
    }
    #[inline(always)]
    fn map(self, f: impl Fn(T) -> T) -> Self {
        f(self)
    }
    #[inline(always)]
    fn all(self, p: impl Fn(T) -> bool) -> bool {
        p(self)
    }
    type Mask = bool;
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn select(mask: bool, a: Self, b: Self) -> Self {
        if mask {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        ComplexField::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        RealField::max(self, other)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        ComplexField::sqrt(self)
    }
}

/// `W` `f64` lanes, one robot each.
///
/// ```
/// use nonholo::math::{sin_cos_f64, F64Lanes, Lane};
/// let x = F64Lanes([0.1, -2.0, 3.0, 1e3]);
/// let (s, c) = x.sin_cos();
/// for i in 0..4 {
///     assert_eq!((s.0[i], c.0[i]), sin_cos_f64(x.0[i])); // bit for bit
/// }
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct F64Lanes<const W: usize>(pub [f64; W]);

impl<const W: usize> F64Lanes<W> {
    /// The lanes `xs[at..at + W]`.
    ///
    /// # Panics
    /// When `xs` has fewer than `at + W` elements.
    #[inline(always)]
    pub fn load(xs: &[f64], at: usize) -> Self {
        let mut out = [0.0; W];
        out.copy_from_slice(&xs[at..at + W]);
        Self(out)
    }

    /// Writes the lanes to `xs[at..at + W]`.
    ///
    /// # Panics
    /// When `xs` has fewer than `at + W` elements.
    #[inline(always)]
    pub fn store(self, xs: &mut [f64], at: usize) {
        xs[at..at + W].copy_from_slice(&self.0);
    }

    /// The lanes `[f(0), …, f(W − 1)]` (a plain loop, always inlined: `core::array::from_fn`
    /// is not, and a lane kernel compiled for a wider instruction set must not call out).
    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> f64) -> Self {
        let mut out = [0.0; W];
        for (l, v) in out.iter_mut().enumerate() {
            *v = f(l);
        }
        Self(out)
    }

    /// Lane-wise `f(self[i], other[i])`; the loop over a fixed `W` compiles to packed operations.
    #[inline(always)]
    pub(crate) fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut out = self.0;
        for (o, &b) in out.iter_mut().zip(other.0.iter()) {
            *o = f(*o, b);
        }
        Self(out)
    }
}

/// The comparison results of [`F64Lanes`]: all ones or all zeros per lane, the layout of SIMD
/// compare instructions, so a select is three bitwise operations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LaneMask<const W: usize>(pub [u64; W]);

impl<const W: usize> LaneMask<W> {
    /// The mask with lane `i` set where `f(i)`.
    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> bool) -> Self {
        let mut m = [0u64; W];
        for (i, lane) in m.iter_mut().enumerate() {
            *lane = 0u64.wrapping_sub(f(i) as u64);
        }
        Self(m)
    }

    /// True when lane `i` is set.
    #[inline(always)]
    pub fn lane(self, i: usize) -> bool {
        self.0[i] != 0
    }
}

impl<const W: usize> BitOr for LaneMask<W> {
    type Output = Self;
    #[inline(always)]
    fn bitor(mut self, rhs: Self) -> Self {
        for i in 0..W {
            self.0[i] |= rhs.0[i];
        }
        self
    }
}

impl<const W: usize> Not for LaneMask<W> {
    type Output = Self;
    #[inline(always)]
    fn not(mut self) -> Self {
        for lane in &mut self.0 {
            *lane = !*lane;
        }
        self
    }
}

impl<const W: usize> Mask for LaneMask<W> {
    #[inline(always)]
    fn any(self) -> bool {
        let mut or = 0;
        for lane in self.0 {
            or |= lane;
        }
        or != 0
    }
}

macro_rules! lane_op {
    ($tr:ident, $method:ident, $op:tt) => {
        impl<const W: usize> $tr for F64Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: Self) -> Self {
                self.zip(rhs, |a, b| a $op b)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<const W: usize> Lane<f64> for F64Lanes<W> {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self([v; W])
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        super::sincos::sin_cos_lanes(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        super::exp::exp_lanes(self)
    }
    #[inline(always)]
    fn exp_fraction(self) -> (Self, Self) {
        super::exp::exp_fraction(self.max(Self::splat(-super::exp::KERNEL_LIMIT)))
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut out = self.0;
        for v in &mut out {
            *v = f(*v);
        }
        Self(out)
    }
    #[inline(always)]
    fn all(self, p: impl Fn(f64) -> bool) -> bool {
        // As a full-width mask and an AND over it: compare instructions produce exactly that,
        // where a `bool` per lane would be packed to bytes first.
        let m = LaneMask::<W>::from_fn(|i| p(self.0[i]));
        let mut and = !0u64;
        for lane in m.0 {
            and &= lane;
        }
        and == !0
    }
    type Mask = LaneMask<W>;
    #[inline(always)]
    fn lt(self, other: Self) -> LaneMask<W> {
        LaneMask::from_fn(|i| self.0[i] < other.0[i])
    }
    #[inline(always)]
    fn gt(self, other: Self) -> LaneMask<W> {
        LaneMask::from_fn(|i| self.0[i] > other.0[i])
    }
    #[inline(always)]
    fn le(self, other: Self) -> LaneMask<W> {
        LaneMask::from_fn(|i| self.0[i] <= other.0[i])
    }
    #[inline(always)]
    fn select(mask: LaneMask<W>, a: Self, b: Self) -> Self {
        let mut out = b.0;
        for ((o, &a), &m) in out.iter_mut().zip(a.0.iter()).zip(mask.0.iter()) {
            *o = f64::from_bits((a.to_bits() & m) | (o.to_bits() & !m));
        }
        Self(out)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(<f64 as ComplexField>::abs)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.zip(other, <f64 as RealField>::max)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(<f64 as ComplexField>::sqrt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_ops_are_scalar_ops() {
        let a = F64Lanes([1.0, -2.5, 3.25, 1e-300]);
        let b = F64Lanes([3.0, 0.1, -7.0, 1e300]);
        for i in 0..4 {
            assert_eq!((a + b).0[i].to_bits(), (a.0[i] + b.0[i]).to_bits());
            assert_eq!((a - b).0[i].to_bits(), (a.0[i] - b.0[i]).to_bits());
            assert_eq!((a * b).0[i].to_bits(), (a.0[i] * b.0[i]).to_bits());
            assert_eq!((a / b).0[i].to_bits(), (a.0[i] / b.0[i]).to_bits());
        }
        assert!(a.all(f64::is_finite));
        let lt = a.lt(b);
        assert_eq!(lt, LaneMask([!0, !0, 0, !0]));
        assert!(lt.any() && !(lt | !lt).0.contains(&0));
        let sel = F64Lanes::select(lt, a, b);
        assert_eq!(sel, F64Lanes([1.0, -2.5, -7.0, 1e-300]));
        assert_eq!(F64Lanes([-0.0, 2.0]).abs().0.map(f64::to_bits), [0.0f64.to_bits(), 2.0f64.to_bits()]);
        assert_eq!(F64Lanes([f64::NAN, 1.0]).max(F64Lanes([3.0, f64::NAN])), F64Lanes([3.0, 1.0]));
        assert!(!F64Lanes([0.0, f64::NAN]).all(f64::is_finite));
        assert_eq!(F64Lanes::<3>::splat(2.0), F64Lanes([2.0; 3]));
        let mut xs = [0.0; 6];
        a.store(&mut xs, 1);
        assert_eq!(F64Lanes::<4>::load(&xs, 1), a);
    }

    /// An endless deterministic stream over `[-range, range]`, with specials mixed in.
    fn values(seed: u64, range: f64) -> impl Iterator<Item = f64> {
        let specials =
            [0.0, -0.0, f64::NAN, f64::INFINITY, 1e300, 1_647_099.0, 1_647_100.0, -core::f64::consts::PI];
        let mut s = seed | 1;
        (0usize..).map(move |i| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            if i % 53 == 7 {
                specials[(s % specials.len() as u64) as usize]
            } else {
                ((s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * range
            }
        })
    }

    /// `W = 8` lanes from the stream.
    fn lanes(it: &mut impl Iterator<Item = f64>) -> F64Lanes<8> {
        F64Lanes(core::array::from_fn(|_| it.next().unwrap()))
    }

    fn same(a: F64Lanes<8>, scalar: impl Fn(usize) -> f64, what: &str) {
        for i in 0..8 {
            assert_eq!(
                a.0[i].to_bits(),
                scalar(i).to_bits(),
                "{what}, lane {i}: {} vs {}",
                a.0[i],
                scalar(i)
            );
        }
    }

    /// Every lane form in the crate equals its scalar form on each lane, bit for bit (the batch
    /// kernels' determinism rests on this).
    #[test]
    fn lane_forms_equal_scalar_forms_bit_for_bit() {
        use crate::control::{FeedbackLinearization, FlSettings};
        use crate::math::{clamp, clamp_lanes, wrap_angle, wrap_angle_lanes, Vector2, Vector3};
        use crate::models::{DiffDrive, Dynamics, SaturateLanes, Unicycle, UnicycleBounds};

        let bounds = UnicycleBounds { v_min: -0.5, v_max: 1.0, omega_max: 2.0 };
        let uni = Unicycle::new(bounds).unwrap();
        let dd = DiffDrive::new(0.03, 0.08, 20.0).unwrap();
        let fl = FeedbackLinearization::new(uni, FlSettings { lookahead: 0.15, gains: [1.5, 2.5] }).unwrap();
        let (r, rdot) = (Vector2::new(0.3, -1.2), Vector2::new(-0.4, 0.9));
        let (mut big, mut small) = (values(7, 1e4), values(11, 4.0));
        for _ in 0..(1 << 16) / 8 {
            let (a, b) = (lanes(&mut big), lanes(&mut small));
            let (s, c) = a.sin_cos();
            same(s, |i| a.0[i].sincos().0, "sin");
            same(c, |i| a.0[i].sincos().1, "cos");
            same(wrap_angle_lanes(a), |i| wrap_angle(a.0[i]), "wrap");
            let (cl, m) = clamp_lanes(a, Lane::splat(-3.0), b);
            same(cl, |i| clamp(a.0[i], -3.0, b.0[i]).0, "clamp");
            assert!((0..8).all(|i| m.lane(i) == clamp(a.0[i], -3.0, b.0[i]).1));
            // Poses from the small stream, inputs from both.
            let (x, y, th) = (b, lanes(&mut small), lanes(&mut small));
            let sc = th.sin_cos();
            let (v, w) = fl.law_lanes(x, y, sc, &r, &rdot);
            let pose = |i: usize| Vector3::new(x.0[i], y.0[i], th.0[i]);
            let law = |i: usize| fl.law(&pose(i), th.0[i].sincos(), &r, &rdot);
            same(v, |i| law(i)[0], "law v");
            same(w, |i| law(i)[1], "law ω");
            let u = [v, lanes(&mut big)];
            let input = |i: usize| Vector2::new(u[0].0[i], u[1].0[i]);
            for (j, lane) in Unicycle::rk4_fused_lanes([x, y, th], sc, u, 0.01).into_iter().enumerate() {
                same(lane, |i| Unicycle::rk4_fused(&pose(i), &input(i), 0.01)[j], "rk4");
            }
            for (j, lane) in Unicycle::euler_lanes([x, y, th], sc, u, 0.01).into_iter().enumerate() {
                same(lane, |i| (pose(i) + uni.derivative(0.0, &pose(i), &input(i)) * 0.01)[j], "euler");
            }
            let (su, sm) = uni.saturate_lanes(u);
            let (du, dm) = dd.saturate_lanes(u);
            for j in 0..2 {
                same(su[j], |i| uni.saturate(&input(i)).0[j], "unicycle clip");
                same(du[j], |i| dd.saturate(&input(i)).0[j], "diff-drive scaling");
            }
            assert!((0..8).all(|i| sm.lane(i) == uni.saturate(&input(i)).1));
            assert!((0..8).all(|i| dm.lane(i) == dd.saturate(&input(i)).1));
        }
    }
}
