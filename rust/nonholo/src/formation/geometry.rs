//! The formation method's geometry (formation §6, §10, §11, §12): the avoidance inputs, the
//! combined controller's weights, the priority rule's collision point and the output filter.

use crate::math::{atan2_lanes, F64Lanes, Lane, LaneMask, Mask, Real};
use nalgebra::ComplexField;

use super::params::{Blend, PriorityParams};

/// `atan2(y, x)`: nonholo's kernel ([`crate::math::atan2_f64`], within 2 ulp; one definition
/// for the std and `no_std` builds).
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    crate::math::atan2_f64(y, x)
}

/// `‖v‖`.
#[inline]
pub(crate) fn norm(v: [f64; 2]) -> f64 {
    ComplexField::sqrt(v[0] * v[0] + v[1] * v[1])
}

/// `eˣ`.
#[inline]
pub(crate) fn exp(x: f64) -> f64 {
    ComplexField::exp(x)
}

/// The bearing of `target` seen from `pose`, relative to the heading (§6 Eq. 12–13):
/// `wrap(atan2(y_T − y, x_T − x) − θ)`, computed as [`relative_bearing`].
#[inline]
pub fn bearing(pose: [f64; 3], target: [f64; 2]) -> f64 {
    let (s, c) = pose[2].sincos();
    relative_bearing([c, s], [target[0] - pose[0], target[1] - pose[1]])
}

/// The angle of the direction `d` relative to the heading `h = [cos θ, sin θ]`, in (−π, π]:
/// `atan2(h × d, h · d)`. It is `wrap(atan2(d_y, d_x) − θ)` (the bearing of §6 and the
/// line-of-sight angle of §7) without the subtraction and the wrap, so no rounding of `θ`
/// enters it, and it needs no trigonometry of `θ` beyond the heading the step computes once.
/// 0 for `d = 0` (no direction to turn to).
#[inline]
pub fn relative_bearing(h: [f64; 2], d: [f64; 2]) -> f64 {
    relative_bearing_lanes(one_lane(h), one_lane(d)).0[0]
}

/// A 2-vector as one lane per component: the scalar forms below call their lane forms with it.
#[inline(always)]
fn one_lane(v: [f64; 2]) -> [F64Lanes<1>; 2] {
    v.map(|x| F64Lanes([x]))
}

/// [`relative_bearing`] of `W` headings and directions, one per lane.
#[inline(always)]
pub(crate) fn relative_bearing_lanes<const W: usize>(
    h: [F64Lanes<W>; 2],
    d: [F64Lanes<W>; 2],
) -> F64Lanes<W> {
    let sp = F64Lanes::<W>::splat;
    let (cross, dot) = (h[0] * d[1] - h[1] * d[0], h[0] * d[0] + h[1] * d[1]);
    let a = atan2_lanes(cross, dot);
    let none = LaneMask::from_fn(|l| cross.0[l] == 0.0 && dot.0[l] == 0.0);
    // atan2 gives −π for a negative-zero cross product behind: (−π, π] as `wrap_angle`.
    let a = F64Lanes::select(a.le(sp(-core::f64::consts::PI)), sp(core::f64::consts::PI), a);
    F64Lanes::select(none, sp(0.0), a)
}

/// [`norm`] lane by lane.
#[inline(always)]
pub(crate) fn norm_lanes<const W: usize>(v: [F64Lanes<W>; 2]) -> F64Lanes<W> {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

/// The approach speed of two robots (§6): `v_ap = −ḋ = −(p_V − p)·(v_V − v)/‖p_V − p‖`,
/// positive while they approach (0 when they coincide).
#[inline]
pub fn approach_speed(p: [f64; 2], v: [f64; 2], p_other: [f64; 2], v_other: [f64; 2]) -> f64 {
    approach_speed_lanes(one_lane(p), one_lane(v), one_lane(p_other), one_lane(v_other)).0[0]
}

/// [`approach_speed`] of `W` pairs of robots, one per lane.
#[inline(always)]
pub(crate) fn approach_speed_lanes<const W: usize>(
    p: [F64Lanes<W>; 2],
    v: [F64Lanes<W>; 2],
    p_other: [F64Lanes<W>; 2],
    v_other: [F64Lanes<W>; 2],
) -> F64Lanes<W> {
    let d = [p_other[0] - p[0], p_other[1] - p[1]];
    let n = norm_lanes(d);
    let closing = (d[0] * (v_other[0] - v[0]) + d[1] * (v_other[1] - v[1])).map(core::ops::Neg::neg) / n;
    F64Lanes::select(n.le(F64Lanes::splat(0.0)), F64Lanes::splat(0.0), closing)
}

/// The combined controller's weights `(K_1, K_2, K_3)` of formation §10 Eq. (14) for the
/// clearances to the nearest obstacle `d_to` and robot `d_tv` (clamped to ≥ 0; `∞` when
/// none). `leader`: `K_1` ignores `d_tv` and `K_3 = 0`.
pub fn blend_weights(blend: &Blend, d_to: f64, d_tv: f64, leader: bool) -> [f64; 3] {
    let (d_to, d_tv) = (d_to.max(0.0), d_tv.max(0.0));
    let ramp = |d: f64, dk: f64| (1.0f64).min((1.0 - blend.k1_min) / dk * d + blend.k1_min);
    let fade = |d: f64, dk: f64, kmax: f64| (0.0f64).max(kmax - kmax / dk * d);
    let k1_o = if d_to.is_finite() { ramp(d_to, blend.d_ko) } else { 1.0 };
    let k2 = if d_to.is_finite() { fade(d_to, blend.d_ko, blend.k2_max) } else { 0.0 };
    if leader {
        return [k1_o, k2, 0.0];
    }
    let k1_v = if d_tv.is_finite() { ramp(d_tv, blend.d_kv) } else { 1.0 };
    let k3 = if d_tv.is_finite() { fade(d_tv, blend.d_kv, blend.k3_max) } else { 0.0 };
    [k1_o.min(k1_v), k2, k3]
}

/// The collision point of two robots' heading lines (formation §11): `(s_i, s_j)` with
/// `p_i + s_i h_i = p_j + s_j h_j`, `h = [cos θ, sin θ]`; `None` when the headings are
/// parallel (`|det[h_i, −h_j]| < 10⁻³`).
pub fn heading_crossing(hi: [f64; 2], pi: [f64; 2], hj: [f64; 2], pj: [f64; 2]) -> Option<(f64, f64)> {
    let (si, sj, crossing) = heading_crossing_lanes(one_lane(hi), one_lane(pi), one_lane(hj), one_lane(pj));
    crossing.lane(0).then_some((si.0[0], sj.0[0]))
}

/// [`heading_crossing`] of `W` pairs of robots, one per lane: `(s_i, s_j)` and the lanes whose
/// headings are not parallel (the others' `s` are meaningless).
#[inline(always)]
pub(crate) fn heading_crossing_lanes<const W: usize>(
    hi: [F64Lanes<W>; 2],
    pi: [F64Lanes<W>; 2],
    hj: [F64Lanes<W>; 2],
    pj: [F64Lanes<W>; 2],
) -> (F64Lanes<W>, F64Lanes<W>, LaneMask<W>) {
    let neg = |v: F64Lanes<W>| v.map(core::ops::Neg::neg);
    // [h_i, −h_j] [s_i, s_j]ᵀ = p_j − p_i.
    let det = hi[0] * neg(hj[1]) - neg(hj[0]) * hi[1];
    let r = [pj[0] - pi[0], pj[1] - pi[1]];
    let si = (r[0] * neg(hj[1]) - neg(hj[0]) * r[1]) / det;
    let sj = (hi[0] * r[1] - hi[1] * r[0]) / det;
    (si, sj, !det.abs().lt(F64Lanes::splat(1e-3)))
}

/// True when robot `i` must yield to robot `j` (formation §11): their clearance is at most
/// `d_prio` (plus the hysteresis while `i` is already stopped), their heading lines cross
/// ahead of both with `s_i < s_max`, and `i` is the farther from the crossing (ties: the
/// higher index yields).
#[allow(clippy::too_many_arguments)]
pub fn yields_to(
    rule: &PriorityParams,
    radius: f64,
    i: usize,
    pose_i: [f64; 3],
    j: usize,
    pose_j: [f64; 3],
    stopped: bool,
) -> bool {
    let h = |th: f64| {
        let (s, c) = crate::math::Real::sincos(th);
        [c, s]
    };
    yields_to_headed(rule, radius, (i, pose_i, h(pose_i[2])), (j, pose_j, h(pose_j[2])), stopped)
}

/// [`yields_to`] with each robot given as `(index, pose, [cos θ, sin θ])` (the headings
/// computed once per step by the caller).
pub(crate) fn yields_to_headed(
    rule: &PriorityParams,
    radius: f64,
    (i, pose_i, h_i): (usize, [f64; 3], [f64; 2]),
    (j, pose_j, h_j): (usize, [f64; 3], [f64; 2]),
    stopped: bool,
) -> bool {
    let xy = |p: [f64; 3]| one_lane([p[0], p[1]]);
    let me = (i, xy(pose_i), one_lane(h_i));
    yields_to_lanes(rule, radius, me, (j, xy(pose_j), one_lane(h_j)), LaneMask::from_fn(|_| stopped)).lane(0)
}

/// [`yields_to`] of `W` pairs of robots `i`, `j`, one per lane, each given as `(index,
/// position, [cos θ, sin θ])`; `stopped`: the lanes where `i` is already stopped.
#[inline(always)]
pub(crate) fn yields_to_lanes<const W: usize>(
    rule: &PriorityParams,
    radius: f64,
    (i, p_i, h_i): (usize, [F64Lanes<W>; 2], [F64Lanes<W>; 2]),
    (j, p_j, h_j): (usize, [F64Lanes<W>; 2], [F64Lanes<W>; 2]),
    stopped: LaneMask<W>,
) -> LaneMask<W> {
    let sp = F64Lanes::<W>::splat;
    let clearance = norm_lanes([p_j[0] - p_i[0], p_j[1] - p_i[1]]) - sp(2.0 * radius);
    let reach = sp(rule.distance) + F64Lanes::select(stopped, sp(rule.hysteresis), sp(0.0));
    // Not beyond reach (a NaN clearance is not beyond it, as the scalar rule).
    let near =
        LaneMask::from_fn(|l| clearance.0[l].partial_cmp(&reach.0[l]) != Some(core::cmp::Ordering::Greater));
    if !near.any() {
        return near;
    }
    let (si, sj, crossing) = heading_crossing_lanes(h_i, p_i, h_j, p_j);
    LaneMask::from_fn(|l| {
        let (si, sj) = (si.0[l], sj.0[l]);
        near.lane(l)
            && crossing.lane(l)
            && si > 0.0
            && sj > 0.0
            && si < rule.reach
            && (si > sj || (si == sj && i > j))
    })
}

/// The exact discretisation of the output filter `G(s) = 1/(τs + 1)` over `dt`:
/// `ω_f += (1 − e^{−dt/τ})(ω_c − ω_f)` (formation §12); returns `1 − e^{−dt/τ}` (1 for
/// `τ = 0`: no filter).
pub fn filter_gain(dt: f64, tau: f64) -> f64 {
    if tau <= 0.0 {
        1.0
    } else {
        1.0 - exp(-dt / tau)
    }
}
