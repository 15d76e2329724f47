//! The real leader's driven path in curvilinear coordinates (formation §4): arc length,
//! position and unwrapped heading per step, looked up by arc length, with the start-up
//! extrapolation along the initial pose.

use alloc::vec::Vec;

use crate::math::{wrap_angle, Real};

/// One recorded leader pose: arc length `s`, position and unwrapped heading.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Knot {
    s: f64,
    x: f64,
    y: f64,
    theta: f64,
}

/// The leader's driven path (formation §4 "history lookup"): `s₀ = 0`,
/// `s_k = s_{k−1} + ‖p_k − p_{k−1}‖`, the heading unwrapped
/// (`θᵘ_k = θᵘ_{k−1} + wrap(θ_k − θᵘ_{k−1})`).
///
/// Knots more than `keep` metres of arc behind the newest are dropped (amortised), so a long
/// run holds only the part of the path a follower can still query; the initial pose is kept
/// for the start-up extrapolation.
#[derive(Debug, Clone, PartialEq)]
pub struct PathHistory {
    knots: Vec<Knot>,
    /// Index of the oldest knot still needed.
    first: usize,
    origin: [f64; 3],
    /// `(sin θ₀, cos θ₀)` of the origin (every start-up query uses it).
    origin_sin_cos: (f64, f64),
    keep: f64,
}

impl PathHistory {
    /// A history starting at the leader's pose `origin`, keeping `keep` metres of arc (at
    /// least the largest `p` that will be queried), with room for `capacity` knots.
    pub fn new(origin: [f64; 3], keep: f64, capacity: usize) -> Self {
        let mut knots = Vec::with_capacity(capacity.max(1));
        knots.push(Knot { s: 0.0, x: origin[0], y: origin[1], theta: origin[2] });
        Self { knots, first: 0, origin, origin_sin_cos: origin[2].sincos(), keep }
    }

    /// The arc length driven so far `s_L` \[m\].
    pub fn arc_length(&self) -> f64 {
        self.knots[self.knots.len() - 1].s
    }

    /// Appends the leader's new pose.
    pub fn push(&mut self, pose: [f64; 3]) {
        let last = self.knots[self.knots.len() - 1];
        let ds = super::geometry::norm([pose[0] - last.x, pose[1] - last.y]);
        let theta = last.theta + wrap_angle(pose[2] - last.theta);
        self.knots.push(Knot { s: last.s + ds, x: pose[0], y: pose[1], theta });
        self.forget();
    }

    /// Drops the knots no query can reach (all but one behind `s_L − keep`) once they are more
    /// than half of the buffer.
    fn forget(&mut self) {
        let horizon = self.arc_length() - self.keep;
        while self.first + 1 < self.knots.len() && self.knots[self.first + 1].s < horizon {
            self.first += 1;
        }
        if self.first > 64 && 2 * self.first > self.knots.len() {
            self.knots.drain(..self.first);
            self.first = 0;
        }
    }

    /// The pose on the driven path at arc length `s` (heading wrapped): before the start
    /// (`s ≤ 0`) extrapolated backwards along the initial pose; otherwise interpolated
    /// linearly in `s` between the knots `s_{k−1} < s ≤ s_k`; beyond the newest knot, the
    /// newest pose.
    pub fn pose_at(&self, s: f64) -> [f64; 3] {
        self.pose_and_sin_cos_at(s).0
    }

    /// [`PathHistory::pose_at`], with `(sin θ, cos θ)` where it is known already (the
    /// start-up extrapolation's, computed once).
    #[inline]
    fn pose_and_sin_cos_at(&self, s: f64) -> ([f64; 3], Option<(f64, f64)>) {
        if s <= 0.0 {
            let [x0, y0, th0] = self.origin;
            let (sn, cs) = self.origin_sin_cos;
            return ([x0 + s * cs, y0 + s * sn, th0], Some((sn, cs)));
        }
        let live = &self.knots[self.first..];
        let k = first_at_or_after(live, s);
        if k >= live.len() {
            let last = live[live.len() - 1];
            return ([last.x, last.y, wrap_angle(last.theta)], None);
        }
        if k == 0 {
            let a = live[0];
            return ([a.x, a.y, wrap_angle(a.theta)], None);
        }
        let (a, b) = (live[k - 1], live[k]);
        let span = b.s - a.s;
        if span <= 0.0 {
            return ([b.x, b.y, wrap_angle(b.theta)], None);
        }
        let f = (s - a.s) / span;
        ([a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), wrap_angle(a.theta + f * (b.theta - a.theta))], None)
    }

    /// The virtual follower at curvilinear offsets `(p, q)` (formation §4 Eq. 1):
    /// `x = x_L − q sin θ_L`, `y = y_L + q cos θ_L`, `θ = θ_L` at arc length `s_L − p + σ`
    /// (`σ = 0`: now; `σ > 0`: a point of its already-known future).
    pub fn virtual_pose(&self, p: f64, q: f64, sigma: f64) -> [f64; 3] {
        let ([x, y, th], known) = self.pose_and_sin_cos_at(self.arc_length() - p + sigma);
        let (s, c) = known.unwrap_or_else(|| th.sincos());
        [x - q * s, y + q * c, th]
    }
}

/// The first knot with `s_k ≥ s` (`live.len()` when none), as `partition_point` finds it, but
/// from a guess: the knots are nearly uniform in arc length (one per step), so the guess by
/// interpolation is within a few knots, and a gallop from it brackets the answer in
/// `O(log distance)` probes (a stop, where knots repeat, only widens the gallop).
fn first_at_or_after(live: &[Knot], s: f64) -> usize {
    let n = live.len();
    let (s0, s1) = (live[0].s, live[n - 1].s);
    let guess = if n > 1 && s1 > s0 {
        (((s - s0) / (s1 - s0)) * (n - 1) as f64).clamp(0.0, (n - 1) as f64) as usize
    } else {
        0
    };
    // Every knot before `lo` is below `s`, every knot from `hi` on is at or above it.
    let (mut lo, mut hi);
    let mut step = 1;
    if live[guess].s < s {
        lo = guess + 1;
        loop {
            let probe = lo + step - 1;
            if probe >= n {
                hi = n;
                break;
            }
            if live[probe].s >= s {
                hi = probe;
                break;
            }
            lo = probe + 1;
            step *= 2;
        }
    } else {
        hi = guess;
        loop {
            if hi == 0 {
                lo = 0;
                break;
            }
            let probe = hi.saturating_sub(step);
            if live[probe].s < s {
                lo = probe + 1;
                break;
            }
            hi = probe;
            step *= 2;
        }
    }
    lo + live[lo..hi].partition_point(|knot| knot.s < s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_guided_search_finds_what_partition_point_finds() {
        let mut g = crate::math::SplitMix64::new(5);
        for case in 0..200 {
            // Uneven steps, stops (repeated arc lengths) and a single knot.
            let n = if case == 0 { 1 } else { 1 + (g.range(0.0, 400.0) as usize) };
            let mut s = g.range(0.0, 1.0);
            let live: Vec<Knot> = (0..n)
                .map(|_| {
                    if g.range(0.0, 1.0) < 0.7 {
                        s += g.range(0.0, 0.01);
                    }
                    Knot { s, x: 0.0, y: 0.0, theta: 0.0 }
                })
                .collect();
            let (lo, hi) = (live[0].s, live[n - 1].s);
            for _ in 0..200 {
                let q = g.range(lo - 0.1, hi + 0.1);
                assert_eq!(first_at_or_after(&live, q), live.partition_point(|k| k.s < q));
            }
            for k in &live {
                assert_eq!(first_at_or_after(&live, k.s), live.partition_point(|j| j.s < k.s));
            }
            assert_eq!(first_at_or_after(&live, f64::NAN), 0, "no knot is below NaN");
        }
    }
}
