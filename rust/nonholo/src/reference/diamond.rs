//! Diamond reference (spec `spherical.md` §6, Eq. 52).

use crate::error::{check_magnitude, check_positive, Error, Result};
use crate::math::{Real, Vector2};
use crate::reference::{RefSample, Reference};

/// How a [`Diamond`] is timed along its four edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum DiamondTiming {
    /// Spec Eq. 52: with $\phi = \omega t$,
    ///
    /// $$x = a\cos\phi\,|\cos\phi|,\qquad y = a\sin\phi\,|\sin\phi|$$
    ///
    /// $$\dot x = -2a\omega\,|\cos\phi|\sin\phi,\qquad \dot y = 2a\omega\,|\sin\phi|\cos\phi$$
    ///
    /// $$\ddot x = 2a\omega^2\big(\operatorname{sgn}(\cos\phi)\sin^2\phi - |\cos\phi|\cos\phi\big),\qquad
    ///   \ddot y = 2a\omega^2\big(\operatorname{sgn}(\sin\phi)\cos^2\phi - |\sin\phi|\sin\phi\big)$$
    ///
    /// Speed $\sqrt2\,a|\omega|\,|\sin 2\phi|$: zero at the four vertices (peak $\sqrt2\,a|\omega|$
    /// at mid-edge), so the corners are passed without a velocity jump. The *acceleration* does
    /// jump at a vertex (one component flips between $\pm 2a\omega^2$); exactly at a vertex the
    /// sample uses $\operatorname{sgn}(0) = 0$, the mean of the two one-sided limits.
    #[default]
    Smooth,
    /// Constant speed $v = 4\sqrt2\,a|\omega|/(2\pi)$ (perimeter over period) along straight
    /// edges: on edge $k$ (from vertex $V_k$ to $V_{k+1}$, with $V_0 = (a,0)$, $V_1 = (0,a)$,
    /// $V_2 = (-a,0)$, $V_3 = (0,-a)$), with $u = 2|\omega| t/\pi$, $k = \lfloor u \rfloor \bmod 4$
    /// and $f = u - \lfloor u\rfloor$,
    ///
    /// $$r = (1-f)\,V_k + f\,V_{k+1},\qquad \dot r = \tfrac{2|\omega|}{\pi}(V_{k+1} - V_k),\qquad \ddot r = 0$$
    ///
    /// (mirrored in the x-axis for $\omega < 0$). The velocity **jumps** by a right angle at each
    /// vertex (the acceleration there is an impulse, reported as 0); exactly at a vertex the
    /// sample returns the velocity of the edge being entered (right-continuous in time).
    ConstantSpeed,
}

/// A square rotated by 45°, with vertices $(\pm a, 0)$ and $(0, \pm a)$ about centre `c`, one
/// lap per period $2\pi/|\omega|$, starting at $c + (a, 0)$ and running counter-clockwise for
/// $\omega > 0$ (clockwise for $\omega < 0$). Both timings pass the vertices at the same times
/// $t_k = k\pi/(2|\omega|)$ and satisfy exactly $|x - c_x| + |y - c_y| = a$.
///
/// ```
/// use nonholo::prelude::*;
/// let w = 2.0 * core::f64::consts::PI / 80.0;
/// let d = Diamond::new(10.0, w, [0.0, 0.0], DiamondTiming::Smooth).unwrap();
/// let s = d.sample(20.0); // a quarter lap: the top vertex, at rest
/// assert!((s.pos - Vector2::new(0.0, 10.0)).norm() < 1e-12);
/// assert!(s.speed() < 1e-12);
/// let s = d.sample(10.0); // mid-edge: peak speed √2·a·ω
/// assert!((s.speed() - 2f64.sqrt() * 10.0 * w).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "T: Real + serde::Serialize",
        deserialize = "T: Real + serde::Deserialize<'de>"
    ))
)]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Diamond<T> {
    /// Half-diagonal `a` \[m\] (centre-to-vertex distance), > 0.
    pub a: T,
    /// Lap rate `ω` \[rad/s\], ≠ 0 (sign = direction).
    pub omega: T,
    /// Centre `c` \[m\].
    #[cfg_attr(feature = "serde", serde(with = "crate::math::serde_vec2", default = "crate::math::zero2"))]
    pub center: Vector2<T>,
    /// Timing along the edges.
    #[cfg_attr(feature = "serde", serde(default))]
    pub timing: DiamondTiming,
}

/// Unit vertex directions `V_k / a`, counter-clockwise from `(1, 0)`.
const VERTS: [[f64; 2]; 4] = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];

/// `sgn(x)` with `sgn(0) = 0`.
#[inline]
fn sgn<T: Real>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}

impl<T: Real> Diamond<T> {
    /// A diamond reference.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for NaN/inf in `a`, `omega` or `center`; [`Error::InvalidParameter`]
    /// for a value beyond [`crate::error::MAX_MAGNITUDE`], `a ≤ 0` (field `"a"`) or `omega = 0` (field `"omega"`: the period would be infinite).
    pub fn new(a: T, omega: T, center: [T; 2], timing: DiamondTiming) -> Result<Self> {
        check_positive("a", a)?;
        // Within the world bound every sample (a·ω² at most) stays finite.
        check_magnitude("a", a.to_f64())?;
        check_magnitude("omega", omega.to_f64())?;
        check_magnitude("center", center[0].to_f64())?;
        check_magnitude("center", center[1].to_f64())?;
        if omega == T::zero() {
            return Err(Error::InvalidParameter { field: "omega", reason: "must be nonzero" });
        }
        Ok(Self { a, omega, center: Vector2::new(center[0], center[1]), timing })
    }

    /// The lap period $2\pi/|\omega|$ \[s\].
    #[inline]
    pub fn period(&self) -> T {
        T::two_pi() / self.omega.abs()
    }

    /// Mean speed along the path, perimeter over period, $4\sqrt2\,a|\omega|/(2\pi)$ \[m/s\]
    /// (the speed everywhere off-vertex for [`DiamondTiming::ConstantSpeed`]).
    #[inline]
    pub fn mean_speed(&self) -> T {
        T::c(4.0 * core::f64::consts::SQRT_2) * self.a * self.omega.abs() / T::two_pi()
    }

    /// The times in the first lap, $t_k = k\pi/(2|\omega|)$ for `k = 0..4`, at which the
    /// reference is at a vertex: in order $V_0 = c + (a, 0)$, then the next vertex in the
    /// direction of travel. Add multiples of [`Self::period`] for later laps. These are the
    /// instants where the acceleration (Smooth) or the velocity (ConstantSpeed) jumps.
    pub fn vertex_times(&self) -> [T; 4] {
        let q = self.period() / T::c(4.0);
        [T::zero(), q, q * T::c(2.0), q * T::c(3.0)]
    }

    /// Sample about the origin for `ω > 0` at rate `w = |ω|`.
    fn sample_ccw(&self, w: T, t: T) -> RefSample<T> {
        let a = self.a;
        match self.timing {
            DiamondTiming::Smooth => {
                let (s, c) = (w * t).sincos();
                let (sa, ca) = (s.abs(), c.abs());
                let k1 = T::c(2.0) * a * w;
                let k2 = k1 * w;
                RefSample {
                    pos: Vector2::new(a * c * ca, a * s * sa),
                    vel: Vector2::new(-k1 * ca * s, k1 * sa * c),
                    acc: Vector2::new(k2 * (sgn(c) * s * s - ca * c), k2 * (sgn(s) * c * c - sa * s)),
                }
            }
            DiamondTiming::ConstantSpeed => {
                let u = w * t / T::frac_pi_2();
                let fl = u.floor();
                let f = u - fl;
                let k = (fl.to_f64() as i64).rem_euclid(4) as usize;
                let (p, q) = (VERTS[k], VERTS[(k + 1) % 4]);
                let (p, q) = (Vector2::new(T::c(p[0]), T::c(p[1])), Vector2::new(T::c(q[0]), T::c(q[1])));
                RefSample {
                    pos: (p * (T::one() - f) + q * f) * a,
                    vel: (q - p) * (a * w / T::frac_pi_2()),
                    acc: Vector2::zeros(),
                }
            }
        }
    }
}

impl<T: Real> Reference<T> for Diamond<T> {
    #[inline]
    fn sample(&self, t: T) -> RefSample<T> {
        let mut s = self.sample_ccw(self.omega.abs(), t);
        if self.omega < T::zero() {
            // ω < 0 is the mirror image in the x-axis (cos ωt even, sin ωt odd).
            s.pos[1] = -s.pos[1];
            s.vel[1] = -s.vel[1];
            s.acc[1] = -s.acc[1];
        }
        s.pos += self.center;
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::testing::assert_derivatives;
    use core::f64::consts::{PI, SQRT_2};

    const W: f64 = 2.0 * PI / 80.0;

    fn diamond(omega: f64, timing: DiamondTiming) -> Diamond<f64> {
        Diamond::new(10.0, omega, [1.0, -2.0], timing).unwrap()
    }

    /// Sample times over two laps (period 80 s), at least `margin` away from every vertex time.
    fn off_vertex(margin: f64) -> impl Iterator<Item = f64> {
        (0..450).map(|k| -3.0 + k as f64 * 0.37).filter(move |t| {
            let r = t.rem_euclid(20.0);
            r > margin && r < 20.0 - margin
        })
    }

    #[test]
    fn smooth_derivatives_match_finite_differences() {
        for w in [W, -W, 1.3] {
            let d = diamond(w, DiamondTiming::Smooth);
            let q = d.vertex_times()[1];
            let pts = (0..400).map(|k| k as f64 * 0.0537).filter(|t| {
                let r = t.rem_euclid(q);
                r > 1e-3 && r < q - 1e-3
            });
            assert_derivatives(&d, pts, 1e-6);
            assert_derivatives(&d, off_vertex(1e-3).map(|t| t * W / w.abs()), 1e-6);
        }
    }

    #[test]
    fn constant_speed_derivatives_match_finite_differences_off_vertex() {
        for w in [W, -W] {
            assert_derivatives(&diamond(w, DiamondTiming::ConstantSpeed), off_vertex(1e-3), 1e-7);
        }
    }

    #[test]
    fn stays_on_the_diamond_for_both_timings() {
        for timing in [DiamondTiming::Smooth, DiamondTiming::ConstantSpeed] {
            for w in [W, -W] {
                let d = diamond(w, timing);
                for k in 0..2000 {
                    let t = -7.0 + k as f64 * 0.0913;
                    let p = d.sample(t).pos - d.center;
                    assert!((p[0].abs() + p[1].abs() - 10.0).abs() < 1e-12, "{timing:?} t={t}: {p}");
                }
            }
        }
    }

    #[test]
    fn constant_speed_is_constant_off_vertex() {
        let d = diamond(W, DiamondTiming::ConstantSpeed);
        let v = 4.0 * SQRT_2 * 10.0 * W / (2.0 * PI);
        assert!((d.mean_speed() - v).abs() < 1e-15);
        for t in off_vertex(1e-9) {
            let s = d.sample(t);
            assert!((s.speed() - v).abs() < 1e-12, "t={t}: {}", s.speed());
            assert_eq!(s.acc, Vector2::zeros());
        }
    }

    #[test]
    fn smooth_speed_is_zero_at_vertices_and_peaks_at_mid_edge() {
        let d = diamond(W, DiamondTiming::Smooth);
        let peak = SQRT_2 * 10.0 * W;
        for lap in 0..2 {
            for tv in d.vertex_times() {
                let s = d.sample(tv + lap as f64 * d.period());
                assert!(s.speed() < 1e-12, "t={tv}: {}", s.speed());
                let s = d.sample(tv + 10.0 + lap as f64 * d.period());
                assert!((s.speed() - peak).abs() < 1e-12);
            }
        }
        for k in 0..1000 {
            let s = d.sample(k as f64 * 0.083);
            assert!(s.speed() <= peak * (1.0 + 1e-12));
            let phi = W * k as f64 * 0.083;
            assert!((s.speed() - peak * (2.0 * phi).sin().abs()).abs() < 1e-12);
        }
    }

    #[test]
    fn one_full_lap_returns_to_the_start() {
        for timing in [DiamondTiming::Smooth, DiamondTiming::ConstantSpeed] {
            for w in [W, -W, 0.9] {
                let d = diamond(w, timing);
                let s0 = d.sample(0.0);
                assert!((s0.pos - (d.center + Vector2::new(10.0, 0.0))).norm() < 1e-12);
                for t0 in [0.0, 3.3, 17.1] {
                    let (a, b) = (d.sample(t0), d.sample(t0 + d.period()));
                    assert!((a.pos - b.pos).norm() < 1e-9, "{timing:?} w={w} t0={t0}");
                    assert!((a.vel - b.vel).norm() < 1e-9, "{timing:?} w={w} t0={t0}");
                }
            }
        }
    }

    #[test]
    fn direction_is_ccw_for_positive_omega() {
        for timing in [DiamondTiming::Smooth, DiamondTiming::ConstantSpeed] {
            for (w, sign) in [(W, 1.0), (-W, -1.0)] {
                let d = diamond(w, timing);
                // Vertices in order of travel.
                let expect = [[10.0, 0.0], [0.0, 10.0 * sign], [-10.0, 0.0], [0.0, -10.0 * sign]];
                for (tv, e) in d.vertex_times().into_iter().zip(expect) {
                    let p = d.sample(tv).pos - d.center;
                    assert!((p - Vector2::new(e[0], e[1])).norm() < 1e-12, "{timing:?} w={w}: {p}");
                }
                // Angular momentum about the centre has the sign of ω.
                for t in off_vertex(1e-3) {
                    let s = d.sample(t);
                    let r = s.pos - d.center;
                    let l = r[0] * s.vel[1] - r[1] * s.vel[0];
                    assert!(l * sign > 0.0, "{timing:?} w={w} t={t}: {l}");
                }
            }
        }
    }

    #[test]
    fn constant_speed_velocity_jumps_at_vertices() {
        let d = diamond(W, DiamondTiming::ConstantSpeed);
        let tv = d.vertex_times()[1];
        let (before, at, after) = (d.sample(tv - 1e-9), d.sample(tv), d.sample(tv + 1e-9));
        assert!((before.vel - after.vel).norm() > d.mean_speed());
        assert!((at.vel - after.vel).norm() < 1e-12, "right-continuous at the vertex");
        assert!(before.vel[0] < 0.0 && before.vel[1] > 0.0);
        assert!(after.vel[0] < 0.0 && after.vel[1] < 0.0);
    }

    #[test]
    fn default_timing_is_smooth() {
        assert_eq!(DiamondTiming::default(), DiamondTiming::Smooth);
    }

    #[test]
    fn rejects_bad_parameters() {
        let s = DiamondTiming::Smooth;
        assert!(matches!(
            Diamond::new(0.0, 1.0, [0.0, 0.0], s),
            Err(Error::InvalidParameter { field: "a", .. })
        ));
        assert!(matches!(
            Diamond::new(-1.0, 1.0, [0.0, 0.0], s),
            Err(Error::InvalidParameter { field: "a", .. })
        ));
        assert!(matches!(
            Diamond::new(1.0, 0.0, [0.0, 0.0], s),
            Err(Error::InvalidParameter { field: "omega", .. })
        ));
        assert!(matches!(Diamond::new(f64::NAN, 1.0, [0.0, 0.0], s), Err(Error::NonFinite { field: "a" })));
        assert!(matches!(
            Diamond::new(1.0, f64::INFINITY, [0.0, 0.0], s),
            Err(Error::NonFinite { field: "omega" })
        ));
        assert!(matches!(
            Diamond::new(1.0, 1.0, [0.0, f64::NAN], s),
            Err(Error::NonFinite { field: "center" })
        ));
        assert!(matches!(
            Diamond::new(1.0, 1.0, [f64::NEG_INFINITY, 0.0], s),
            Err(Error::NonFinite { field: "center" })
        ));
    }

    #[test]
    fn runs_in_f32() {
        for timing in [DiamondTiming::Smooth, DiamondTiming::ConstantSpeed] {
            let d = Diamond::<f32>::new(10.0, 0.25, [1.0, 2.0], timing).unwrap();
            for k in 0..100 {
                let p = d.sample(k as f32 * 0.31).pos - d.center;
                assert!((p[0].abs() + p[1].abs() - 10.0).abs() < 1e-4);
            }
            let s = d.sample(d.vertex_times()[1]);
            assert!((s.pos - Vector2::new(1.0f32, 12.0)).norm() < 1e-4);
        }
    }
}
