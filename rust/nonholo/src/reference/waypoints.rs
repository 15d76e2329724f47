//! Timed-waypoint reference: piecewise linear or natural cubic spline, stored inline.

use crate::error::{check_magnitude, Error, Result, MAX_MAGNITUDE};

/// The least spacing of two waypoint times \[s\].
pub const MIN_SPACING: f64 = 1e-9;
use crate::math::{Real, Vector2};
use crate::reference::{RefSample, Reference};

/// The most waypoints a [`Waypoints`] reference holds (they are stored inline, without
/// allocation).
pub const MAX_WAYPOINTS: usize = 64;

/// A reference through timed waypoints $p_0, \dots, p_{n-1}$ at strictly increasing times
/// $t_0 < \dots < t_{n-1}$ ($2 \le n \le$ [`MAX_WAYPOINTS`]), stored inline in fixed arrays (so
/// the value is `Clone` and needs no allocator).
///
/// On segment $i$ ($t_i \le t < t_{i+1}$, $h_i = t_{i+1} - t_i$):
///
/// * **linear** (`smooth = false`): constant velocity per segment,
///   $$r = p_i + \frac{t - t_i}{h_i}(p_{i+1} - p_i),\qquad \dot r = \frac{p_{i+1} - p_i}{h_i},\qquad \ddot r = 0;$$
///   the velocity jumps at every interior waypoint (the sample there is right-continuous:
///   it returns the velocity of the segment starting at the knot).
/// * **smooth** (`smooth = true`): the natural C² cubic spline through the waypoints, per
///   coordinate. With second derivatives $M_i$ ($M_0 = M_{n-1} = 0$, and for $0 < i < n-1$
///   $h_{i-1}M_{i-1} + 2(h_{i-1} + h_i)M_i + h_iM_{i+1} = 6\big(\frac{p_{i+1}-p_i}{h_i} -
///   \frac{p_i - p_{i-1}}{h_{i-1}}\big)$, solved once in [`Waypoints::new`]), and
///   $A = (t_{i+1} - t)/h_i$, $B = 1 - A$:
///   $$r = A p_i + B p_{i+1} + \tfrac{h_i^2}{6}\big((A^3 - A)M_i + (B^3 - B)M_{i+1}\big)$$
///   $$\dot r = \frac{p_{i+1} - p_i}{h_i} - \tfrac{h_i}{6}\big((3A^2 - 1)M_i - (3B^2 - 1)M_{i+1}\big)$$
///   $$\ddot r = A M_i + B M_{i+1}.$$
///
/// Outside the time span the reference **rests**: for $t < t_0$ it is at $p_0$ and for
/// $t > t_{n-1}$ at $p_{n-1}$, with zero velocity and acceleration. The velocity therefore jumps
/// at $t_0$ and $t_{n-1}$ unless the first/last segment is already at rest; $t = t_{n-1}$ itself
/// belongs to the last segment.
///
/// ```
/// use nonholo::prelude::*;
/// let pts = [[0.0f64, 0.0], [1.0, 1.0], [2.0, 0.0]];
/// let w = Waypoints::new(&pts, &[0.0, 1.0, 2.0], true).unwrap();
/// assert!((w.sample(1.0).pos - Vector2::new(1.0, 1.0)).norm() < 1e-12);
/// assert!((w.sample(0.5).pos[1] - 0.6875).abs() < 1e-12); // natural spline, M₁ = −3
/// assert_eq!(w.sample(5.0).vel, Vector2::zeros()); // at rest after the last time
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoints<T> {
    points: [Vector2<T>; MAX_WAYPOINTS],
    times: [T; MAX_WAYPOINTS],
    /// Spline second derivatives `M_i` (all zero for the linear mode).
    second: [Vector2<T>; MAX_WAYPOINTS],
    len: usize,
    smooth: bool,
}

impl<T: Real> Waypoints<T> {
    /// A waypoint reference through `points[i]` at `times[i]`; `smooth` picks the natural cubic
    /// spline (C²) over piecewise-linear interpolation.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for fewer than 2 or more than [`MAX_WAYPOINTS`] points (field
    /// `"points"`), for `times.len() != points.len()` or times not strictly increasing (field
    /// `"times"`), for a coordinate or time beyond [`MAX_MAGNITUDE`], a spacing below
    /// [`MIN_SPACING`] or a segment faster than [`MAX_MAGNITUDE`] m/s; [`Error::NonFinite`] for
    /// NaN/inf in `points` or `times`.
    pub fn new(points: &[[T; 2]], times: &[T], smooth: bool) -> Result<Self> {
        let n = points.len();
        if n < 2 {
            return Err(Error::InvalidParameter { field: "points", reason: "needs at least 2 waypoints" });
        }
        if n > MAX_WAYPOINTS {
            return Err(Error::InvalidParameter {
                field: "points",
                reason: "at most MAX_WAYPOINTS (64) waypoints",
            });
        }
        if times.len() != n {
            return Err(Error::InvalidParameter {
                field: "times",
                reason: "must have one time per waypoint",
            });
        }
        for p in points {
            check_magnitude("points", p[0].to_f64())?;
            check_magnitude("points", p[1].to_f64())?;
        }
        for &t in times {
            check_magnitude("times", t.to_f64())?;
        }
        for w in times.windows(2) {
            if w[1] <= w[0] {
                return Err(Error::InvalidParameter {
                    field: "times",
                    reason: "must be strictly increasing",
                });
            }
            // Speeds, and the smooth path's accelerations (~ speed / spacing), stay finite.
            if (w[1] - w[0]).to_f64() < MIN_SPACING {
                return Err(Error::InvalidParameter {
                    field: "times",
                    reason: "spacing must be at least 1e-9 s",
                });
            }
        }
        for (p, t) in points.windows(2).zip(times.windows(2)) {
            let d = (p[1][0] - p[0][0]).hypot(p[1][1] - p[0][1]).to_f64();
            if d / (t[1] - t[0]).to_f64() > MAX_MAGNITUDE {
                return Err(Error::InvalidParameter {
                    field: "times",
                    reason: "a segment's speed is above 1e9 (the world bound)",
                });
            }
        }
        let mut out = Self {
            points: [Vector2::zeros(); MAX_WAYPOINTS],
            times: [T::zero(); MAX_WAYPOINTS],
            second: [Vector2::zeros(); MAX_WAYPOINTS],
            len: n,
            smooth,
        };
        for i in 0..n {
            out.points[i] = Vector2::new(points[i][0], points[i][1]);
            out.times[i] = times[i];
        }
        if smooth {
            out.solve_spline();
        }
        Ok(out)
    }

    /// Solves the natural-spline tridiagonal system for `second[1..n-1]` (Thomas algorithm; the
    /// matrix is strictly diagonally dominant, so no pivoting is needed). Both coordinates share
    /// the matrix and are solved together.
    fn solve_spline(&mut self) {
        let n = self.len;
        if n < 3 {
            return; // M₀ = M₁ = 0: the spline is the straight segment.
        }
        let (p, t) = (&self.points, &self.times);
        let six = T::c(6.0);
        let two = T::c(2.0);
        // Forward sweep over the unknowns M_1..M_{n-2}: c'[i] (super-diagonal), d'[i] (rhs).
        let mut cp = [T::zero(); MAX_WAYPOINTS];
        let mut dp = [Vector2::<T>::zeros(); MAX_WAYPOINTS];
        for i in 1..n - 1 {
            let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
            let rhs = ((p[i + 1] - p[i]) / h1 - (p[i] - p[i - 1]) / h0) * six;
            let diag = two * (h0 + h1);
            let (sub, prev_c, prev_d) =
                if i == 1 { (T::zero(), T::zero(), Vector2::zeros()) } else { (h0, cp[i - 1], dp[i - 1]) };
            let m = diag - sub * prev_c;
            cp[i] = h1 / m;
            dp[i] = (rhs - prev_d * sub) / m;
        }
        // Back substitution (M_{n-1} = 0).
        let mut next = Vector2::<T>::zeros();
        for i in (1..n - 1).rev() {
            let mi = dp[i] - next * cp[i];
            self.second[i] = mi;
            next = mi;
        }
    }

    /// Number of waypoints `n` (2 ≤ n ≤ [`MAX_WAYPOINTS`]).
    #[inline]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always `false` (a reference has at least 2 waypoints); present for API symmetry.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The waypoints `p_i` \[m\].
    #[inline]
    pub fn points(&self) -> &[Vector2<T>] {
        &self.points[..self.len]
    }

    /// The waypoint times `t_i` \[s\], strictly increasing.
    #[inline]
    pub fn times(&self) -> &[T] {
        &self.times[..self.len]
    }

    /// True for the cubic-spline mode, false for piecewise linear.
    #[inline]
    pub fn is_smooth(&self) -> bool {
        self.smooth
    }

    /// First time `t_0` \[s\] (at rest at `p_0` before it).
    #[inline]
    pub fn start_time(&self) -> T {
        self.times[0]
    }

    /// Last time `t_{n-1}` \[s\] (at rest at `p_{n-1}` after it).
    #[inline]
    pub fn end_time(&self) -> T {
        self.times[self.len - 1]
    }

    /// The polynomial of segment `i` (`0 ≤ i < n-1`) evaluated at `t` (also outside the segment).
    fn eval_segment(&self, i: usize, t: T) -> RefSample<T> {
        let (p0, p1) = (self.points[i], self.points[i + 1]);
        let h = self.times[i + 1] - self.times[i];
        let slope = (p1 - p0) / h;
        if !self.smooth {
            return RefSample { pos: p0 + slope * (t - self.times[i]), vel: slope, acc: Vector2::zeros() };
        }
        let (m0, m1) = (self.second[i], self.second[i + 1]);
        let a = (self.times[i + 1] - t) / h;
        let b = T::one() - a;
        let (one, three, six) = (T::one(), T::c(3.0), T::c(6.0));
        RefSample {
            pos: p0 * a + p1 * b + (m0 * (a * a * a - a) + m1 * (b * b * b - b)) * (h * h / six),
            vel: slope - (m0 * (three * a * a - one) - m1 * (three * b * b - one)) * (h / six),
            acc: m0 * a + m1 * b,
        }
    }
}

/// Serialized as its parameters `{ points, times, smooth }` (`smooth` defaults to `true`); the
/// spline is rebuilt, and the parameters validated, when deserializing.
#[cfg(feature = "serde")]
mod serde_impl {
    use alloc::vec::Vec;

    use serde::{de::Error as _, Deserialize, Deserializer, Serialize, Serializer};

    use super::Waypoints;
    use crate::math::Real;

    #[derive(Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Params<T> {
        points: Vec<[T; 2]>,
        times: Vec<T>,
        #[serde(default = "smooth")]
        smooth: bool,
    }

    fn smooth() -> bool {
        true
    }

    impl<T: Real + Serialize> Serialize for Waypoints<T> {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let n = self.len;
            Params {
                points: self.points[..n].iter().map(|p| [p[0], p[1]]).collect(),
                times: self.times[..n].to_vec(),
                smooth: self.smooth,
            }
            .serialize(s)
        }
    }

    impl<'de, T: Real + Deserialize<'de>> Deserialize<'de> for Waypoints<T> {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            let p = Params::<T>::deserialize(d)?;
            Waypoints::new(&p.points, &p.times, p.smooth).map_err(D::Error::custom)
        }
    }
}

impl<T: Real> Reference<T> for Waypoints<T> {
    fn sample(&self, t: T) -> RefSample<T> {
        let n = self.len;
        if t < self.times[0] {
            return RefSample { pos: self.points[0], vel: Vector2::zeros(), acc: Vector2::zeros() };
        }
        if t > self.times[n - 1] {
            return RefSample { pos: self.points[n - 1], vel: Vector2::zeros(), acc: Vector2::zeros() };
        }
        // Segment i with t_i ≤ t < t_{i+1} (the last segment also takes t = t_{n-1}).
        let i = self.times[1..n - 1].partition_point(|&tk| tk <= t);
        self.eval_segment(i, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::testing::assert_derivatives;

    const PTS: [[f64; 2]; 6] = [[0.0, 0.0], [2.0, 1.0], [3.0, 3.0], [1.0, 4.0], [-1.0, 2.5], [0.0, -1.0]];
    const TIMES: [f64; 6] = [1.0, 2.5, 3.0, 4.7, 6.0, 8.2];

    fn spline() -> Waypoints<f64> {
        Waypoints::new(&PTS, &TIMES, true).unwrap()
    }

    fn linear() -> Waypoints<f64> {
        Waypoints::new(&PTS, &TIMES, false).unwrap()
    }

    fn v(p: [f64; 2]) -> Vector2<f64> {
        Vector2::new(p[0], p[1])
    }

    #[test]
    fn spline_passes_through_every_waypoint_at_its_time() {
        let w = spline();
        for (p, &t) in PTS.iter().zip(&TIMES) {
            assert!((w.sample(t).pos - v(*p)).norm() < 1e-12, "t={t}");
        }
        assert_eq!(w.len(), 6);
        assert!(!w.is_empty() && w.is_smooth());
        assert_eq!(w.times(), &TIMES);
        assert_eq!((w.start_time(), w.end_time()), (1.0, 8.2));
    }

    #[test]
    fn spline_is_c1_and_c2_at_knots() {
        let w = spline();
        for (k, &tk) in TIMES.iter().enumerate().take(PTS.len() - 1).skip(1) {
            let (l, r) = (w.eval_segment(k - 1, tk), w.eval_segment(k, tk));
            assert!((l.pos - r.pos).norm() < 1e-9, "C0 at knot {k}");
            assert!((l.vel - r.vel).norm() < 1e-9, "C1 at knot {k}: {} vs {}", l.vel, r.vel);
            assert!((l.acc - r.acc).norm() < 1e-9, "C2 at knot {k}: {} vs {}", l.acc, r.acc);
            // And through the public sampler, just either side.
            let (a, b) = (w.sample(tk - 1e-10), w.sample(tk + 1e-10));
            assert!((a.vel - b.vel).norm() < 1e-7 && (a.acc - b.acc).norm() < 1e-7);
        }
        // Natural end conditions.
        assert!(w.sample(TIMES[0]).acc.norm() < 1e-12);
        assert!(w.sample(TIMES[5]).acc.norm() < 1e-12);
    }

    #[test]
    fn spline_derivatives_match_finite_differences() {
        // Inside the span, off the knots.
        let ts = (0..200)
            .map(|k| 1.001 + k as f64 * (7.198 / 199.0))
            .filter(|t| TIMES.iter().all(|k| (t - k).abs() > 1e-3));
        assert_derivatives(&spline(), ts, 1e-6);
        // At the interior knots the spline is C², but its third derivative jumps, which costs the
        // central difference of the velocity O(h·Δr⃛) ≈ 1e-5 relative: a looser bound there.
        assert_derivatives(&spline(), TIMES[1..5].iter().copied(), 1e-4);
    }

    #[test]
    fn spline_matches_hand_solution() {
        // (0,0), (1,1), (2,0) at t = 0, 1, 2 in y: 4 M₁ = 6(−1 − 1) ⇒ M₁ = −3.
        let w = Waypoints::new(&[[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], &[0.0, 1.0, 2.0], true).unwrap();
        let s = w.sample(0.5);
        assert!((s.pos - Vector2::new(0.5, 0.6875)).norm() < 1e-12);
        assert!((s.acc - Vector2::new(0.0, -1.5)).norm() < 1e-12);
        assert!((w.sample(1.0).acc - Vector2::new(0.0, -3.0)).norm() < 1e-12);
        // Linear data are reproduced exactly (all M_i = 0).
        let pts: [[f64; 2]; 5] = core::array::from_fn(|i| [i as f64 * 2.0, 1.0 - i as f64]);
        let w = Waypoints::new(&pts, &[0.0, 1.0, 2.0, 3.0, 4.0], true).unwrap();
        for k in 0..40 {
            let s = w.sample(k as f64 * 0.1);
            assert!((s.vel - Vector2::new(2.0, -1.0)).norm() < 1e-12 && s.acc.norm() < 1e-12);
        }
    }

    #[test]
    fn rests_before_and_after() {
        for w in [spline(), linear()] {
            for t in [-5.0, 0.0, 0.999_999] {
                let s = w.sample(t);
                assert_eq!(s.pos, v(PTS[0]));
                assert_eq!((s.vel, s.acc), (Vector2::zeros(), Vector2::zeros()));
            }
            for t in [8.200_001, 9.0, 1e6] {
                let s = w.sample(t);
                assert_eq!(s.pos, v(PTS[5]));
                assert_eq!((s.vel, s.acc), (Vector2::zeros(), Vector2::zeros()));
            }
        }
    }

    #[test]
    fn linear_hits_points_with_constant_velocity_per_segment() {
        let w = linear();
        assert!(!w.is_smooth());
        for (p, &t) in PTS.iter().zip(&TIMES) {
            assert!((w.sample(t).pos - v(*p)).norm() < 1e-12, "t={t}");
        }
        for i in 0..PTS.len() - 1 {
            let expect = (v(PTS[i + 1]) - v(PTS[i])) / (TIMES[i + 1] - TIMES[i]);
            for f in [0.0, 0.3, 0.5, 0.99] {
                let s = w.sample(TIMES[i] + f * (TIMES[i + 1] - TIMES[i]));
                assert!((s.vel - expect).norm() < 1e-12, "segment {i}");
                assert_eq!(s.acc, Vector2::zeros());
            }
        }
        // Off the knots, the derivatives match finite differences.
        let ts =
            (0..300).map(|k| 1.0 + k as f64 * 0.024).filter(|t| TIMES.iter().all(|k| (t - k).abs() > 1e-3));
        assert_derivatives(&w, ts, 1e-7);
    }

    #[test]
    fn two_points_give_a_straight_segment_in_both_modes() {
        for smooth in [false, true] {
            let w = Waypoints::new(&[[1.0, 1.0], [3.0, 0.0]], &[0.0, 2.0], smooth).unwrap();
            let s = w.sample(0.5);
            assert!((s.pos - Vector2::new(1.5, 0.75)).norm() < 1e-12);
            assert!((s.vel - Vector2::new(1.0, -0.5)).norm() < 1e-12 && s.acc.norm() < 1e-12);
        }
    }

    #[test]
    fn rejects_bad_inputs() {
        let p2 = [[0.0, 0.0], [1.0, 1.0]];
        let invalid = |r: Result<Waypoints<f64>>, f: &str| matches!(r, Err(Error::InvalidParameter { field, .. }) if field == f);
        for smooth in [false, true] {
            assert!(invalid(Waypoints::new(&[[0.0, 0.0]], &[0.0], smooth), "points"));
            assert!(invalid(Waypoints::new(&[], &[], smooth), "points"));
            let many = [[0.0; 2]; MAX_WAYPOINTS + 1];
            let many_t: [f64; MAX_WAYPOINTS + 1] = core::array::from_fn(|i| i as f64);
            assert!(invalid(Waypoints::new(&many, &many_t, smooth), "points"));
            assert!(Waypoints::new(&many[..MAX_WAYPOINTS], &many_t[..MAX_WAYPOINTS], smooth).is_ok());
            assert!(invalid(Waypoints::new(&p2, &[0.0], smooth), "times"));
            assert!(invalid(Waypoints::new(&p2, &[0.0, 1.0, 2.0], smooth), "times"));
            assert!(invalid(Waypoints::new(&p2, &[1.0, 1.0], smooth), "times"));
            assert!(invalid(Waypoints::new(&p2, &[1.0, 0.5], smooth), "times"));
            assert!(invalid(Waypoints::new(&p2, &[-1e308, 1e308], smooth), "times"));
            assert!(matches!(
                Waypoints::new(&[[0.0, f64::NAN], [1.0, 1.0]], &[0.0, 1.0], smooth),
                Err(Error::NonFinite { field: "points" })
            ));
            assert!(matches!(
                Waypoints::new(&[[0.0, 0.0], [f64::INFINITY, 1.0]], &[0.0, 1.0], smooth),
                Err(Error::NonFinite { field: "points" })
            ));
            assert!(matches!(
                Waypoints::new(&p2, &[0.0, f64::NAN], smooth),
                Err(Error::NonFinite { field: "times" })
            ));
        }
    }

    #[test]
    fn full_capacity_spline_is_accurate() {
        // 64 samples of a circle: the spline tracks it closely between the knots.
        let ts: [f64; MAX_WAYPOINTS] = core::array::from_fn(|i| i as f64 * 0.1);
        let pts: [[f64; 2]; MAX_WAYPOINTS] = core::array::from_fn(|i| [ts[i].cos(), ts[i].sin()]);
        let w = Waypoints::new(&pts, &ts, true).unwrap();
        for k in 0..500 {
            let t = 0.5 + k as f64 * 0.0105; // away from the natural ends
            let s = w.sample(t);
            assert!((s.pos - Vector2::new(t.cos(), t.sin())).norm() < 1e-5, "t={t}");
            assert!((s.vel - Vector2::new(-t.sin(), t.cos())).norm() < 1e-3, "t={t}");
        }
    }

    #[test]
    fn runs_in_f32() {
        let pts: [[f32; 2]; 3] = [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]];
        for smooth in [false, true] {
            let w = Waypoints::<f32>::new(&pts, &[0.0, 1.0, 2.0], smooth).unwrap();
            assert!((w.sample(1.0).pos - Vector2::new(1.0f32, 1.0)).norm() < 1e-6);
            assert_eq!(w.sample(3.0).pos, Vector2::new(2.0f32, 0.0));
            let w2 = w.clone();
            assert_eq!(w, w2);
        }
    }
}
