"""Independent vectorised NumPy (and optional Numba) leader–follower formation controller.

Spec: shared/spec/formation.md (§2–§4, §6, §7.1, §7.5, §8–§14). Written independently of the Rust
implementation, as a benchmark peer and a cross-check. ``simulate`` is vectorised over N
formations (one Python loop over time steps); ``simulate_numba`` (if Numba is importable) runs the
same contract with one scalar loop per formation under ``prange``.

The contract (followed literally):

1. Robot b = 0.06 (half-width = collision radius), r_w = 0.025. Kinematics from the FILTERED
   wheels: v = r_w(ω_R+ω_L)/2, ω = r_w(ω_R−ω_L)/(2b); explicit Euler, θ wrapped to (−π, π].
2. Leader plan (§14): unicycle from (0, 0, 0), v* = 0.25, piecewise-constant ω*, closed-form arcs,
   straight beyond 40 s. Virtual leader = plan at t = k·dt, velocity v*(cos θ*, sin θ*).
3. Formation p = 0.8, q1 = −0.4 (right), q2 = +0.4 (left). The supervisor keeps p and q nominal,
   also when obstacles are given (no convoy switching here).
4. Real-leader history (s, x, y, unwrapped θ), poses 0..k at step k. Query s_q = s_L − p:
   s_q ≤ 0 extrapolates back along pose 0; else the smallest j with s_{j−1} < s_q ≤ s_j, linear
   interpolation in s (point j if s_j == s_{j−1}); virtual follower = base + q·(−sin θ, cos θ).
   Follower virtual velocity = backward difference (0 at step 0).
5. Synchronous step: nearest obstacle by clearance ‖p−c‖−r−b; for followers the nearest other
   robot (leader included) by distance, d_TV = ‖·‖−2b, v_ap = −(p_V−p)·(v_V−v)/‖p_V−p‖ with world
   velocities from the filtered wheels. Negative clearances clamp to 0 before use.
6. nPI (§7.1): a_v = 40, a_ω = 5.6; K_p = 5 (leader), (d_c2−d_c1)/clip(d_min, d_c1, d_c2) for
   followers; T_i = 0.5, k = 10, d_0 = 0.05; projection scalarisation; integral frozen if the
   previous step saturated or was priority-stopped.
7. PN with the §7.5 fix: ω_z = Nλ̇ + 2ε, v_z = k‖r‖max(cos ε, 0); V_c uses the actual speed.
8. OAC / VAC (§8, §9): Mamdani min/min/max, centroid on 361 points of [lo−0.4, hi+0.4], clipped,
   0 when nothing fires; OAC off for d_TO ≥ d_kO or |θ_TO| > 2; VAC off for d_TV ≥ 1.
9. CC (§10, Eq. 14), §13 values per TTC; leader K1 from d_TO only and K3 = 0.
10. Priority (§11): heading-line crossing for clearance ≤ 0.4, |det| ≥ 1e−3, 0 < s_i < 1.5,
    s_j > 0; follower i yields (both wheels 0) if s_i > s_j or (tie and i > j). Leader never yields.
11. Saturate to ±ω_max (15 / 27), flag = |ω^cc| ≥ ω_max on either wheel (after priority, before
    clipping); filter ω_f += (1−exp(−dt/0.2))(ω_sat − ω_f); kinematics; append leader history.

Wheel pairs are ordered [ω_R, ω_L] (right first) everywhere.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

PI = math.pi
TWO_PI = 2.0 * math.pi
B = 0.06  # half-width = collision radius [m]
RW = 0.025  # wheel radius [m]
TAU_F = 0.2  # wheel filter time constant [s]
V_PLAN = 0.25
P_NOM = 0.8
Q_NOM = (-0.4, 0.4)  # follower 1 (right), follower 2 (left)
OMEGA_MAX = np.array([15.0, 27.0, 27.0])
D_PRIO, S_MAX, DET_MIN = 0.4, 1.5, 1e-3
D_C1, D_C2 = 0.1, 0.6
K_EPS = 2.0

# (t_start, ω*) of the planned leader trajectory (§14); the last segment never ends.
PLAN_SEGMENTS = (
    (0.0, 0.0),
    (6.0, -0.2),
    (10.0, 0.0),
    (14.0, 0.2),
    (18.0, 0.0),
    (26.0, 0.2),
    (30.0, 0.0),
    (33.0, -0.2),
    (37.0, 0.0),
)

# Per-TTC gains: leader (L) and followers (F). §13 values, nPI a_v / a_ω = 1/r_w, 0.14/r_w.
GAINS: dict[str, dict[str, float]] = {
    "npi": {
        "av": 40.0,
        "aw": 5.6,
        "kp_L": 5.0,
        "ti": 0.5,
        "kdz": 10.0,
        "d0": 0.05,
        "k1min_L": 0.5,
        "k2max_L": 0.7,
        "dko_L": 0.6,
        "koac_L": 7.5,
        "k1min_F": 0.5,
        "k2max_F": 0.7,
        "k3max_F": 0.7,
        "dko_F": 0.6,
        "dkv_F": 0.6,
        "koac_F": 7.5,
        "kvac_F": 15.0,
    },
    "pn": {
        "k_L": 3.0,
        "n_L": 4.0,
        "av_L": 20.0,
        "aw_L": 2.4,
        "k_F": 2.0,
        "n_F": 4.0,
        "av_F": 20.0,
        "aw_F": 2.4,
        "k1min_L": 0.5,
        "k2max_L": 0.6,
        "dko_L": 0.6,
        "koac_L": 6.0,
        "k1min_F": 0.5,
        "k2max_F": 0.6,
        "k3max_F": 0.6,
        "dko_F": 0.4,
        "dkv_F": 0.6,
        "koac_F": 9.0,
        "kvac_F": 7.5,
    },
}


def wrap(a: np.ndarray | float) -> np.ndarray | float:
    """Wrap to (−π, π]."""
    return a - TWO_PI * np.ceil((a - PI) / TWO_PI)


# ----------------------------------------------------------------------------------------------
# Fuzzy controllers (§8 OAC, §9 VAC): Mamdani, vectorised over rows.
# ----------------------------------------------------------------------------------------------


def _tri(a: float, b: float, c: float) -> tuple[float, float, float, float]:
    return (a, b, b, c)


AVOID_OUT = (
    _tri(-1.4, -1.0, -0.6),  # Desno
    _tri(-0.8, -0.4, 0.0),  # Malo Desno
    _tri(-0.3, 0.0, 0.3),  # Nula
    _tri(0.0, 0.4, 0.8),  # Malo Levo
    _tri(0.6, 1.0, 1.4),  # Levo
)
DESNO, MALO_DESNO, NULA, MALO_LEVO, LEVO = range(5)
OUT_LO, OUT_HI, EXTEND, POINTS = -1.0, 1.0, 0.4, 361

OAC_SETS = (
    ((0.0, 0.0, 0.1, 0.4), (0.1, 0.4, 1.0, 1.0)),  # d_TO: Blizu, Daleko
    (  # θ_TO: NzD, De, Le, NzL
        _tri(-2.0, -1.6, -1.2),
        (-1.6, -1.2, -0.05, 0.05),
        (-0.05, 0.05, 1.2, 1.6),
        _tri(1.2, 1.6, 2.0),
    ),
)
OAC_TABLE = ((MALO_LEVO, LEVO, DESNO, MALO_DESNO), (NULA, MALO_LEVO, MALO_DESNO, NULA))
OAC_RULES = np.array([(d, t) for d in range(2) for t in range(4)], dtype=np.int64)
OAC_CONS = np.array([OAC_TABLE[d][t] for d, t in OAC_RULES], dtype=np.int64)

VAC_SETS = (
    ((0.0, 0.0, 0.1, 0.4), (0.1, 0.4, 1.0, 1.0)),  # d_TV: Blizu, Daleko
    ((-1.5, -1.5, -0.1, 0.0), _tri(-0.1, 0.2, 0.5), (0.2, 0.5, 1.5, 1.5)),  # v_ap: Neg, Sred, Vel
    (  # θ_TV: NzD, De, Le, NzL
        (-PI, -PI, -2.0, -1.4),
        (-2.0, -1.4, -0.05, 0.05),
        (-0.05, 0.05, 1.4, 2.0),
        (1.4, 2.0, PI, PI),
    ),
)
# Table 3 rows (d, v_ap) with v_ap index 0 = Negativna, 1 = Srednja, 2 = Velika.
VAC_TABLE = {
    (0, 2): (NULA, LEVO, DESNO, NULA),
    (0, 1): (NULA, LEVO, DESNO, NULA),
    (0, 0): (NULA, MALO_LEVO, MALO_DESNO, NULA),
    (1, 2): (NULA, MALO_LEVO, MALO_DESNO, NULA),
    (1, 1): (NULA, MALO_LEVO, MALO_DESNO, NULA),
    (1, 0): (NULA, NULA, NULA, NULA),
}
VAC_RULES = np.array([(d, v, t) for (d, v) in VAC_TABLE for t in range(4)], dtype=np.int64)
VAC_CONS = np.array([VAC_TABLE[(d, v)][t] for d, v, t in VAC_RULES], dtype=np.int64)


def membership(x: np.ndarray, abcd: tuple[float, float, float, float]) -> np.ndarray:
    """Trapezoid / triangle membership (0 outside [a, d]; shoulders a == b or c == d allowed)."""
    a, b, c, d = abcd
    rise = (x - a) / (b - a if b > a else 1.0)
    fall = (d - x) / (d - c if d > c else 1.0)
    m = np.where((x >= a) & (x < b), rise, 0.0)
    m = np.where((x >= b) & (x <= c), 1.0, m)
    return np.where((x > c) & (x <= d), fall, m)


OUT_Y = np.linspace(OUT_LO - EXTEND, OUT_HI + EXTEND, POINTS)
OUT_MU = np.stack([membership(OUT_Y, s) for s in AVOID_OUT])  # (5, 361)


def _two_sets_per_point() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """At every output grid point at most two output sets are nonzero: their indices and degrees."""
    nonzero = OUT_MU > 0.0
    assert nonzero.sum(axis=0).max() <= 2
    order = np.argsort(-OUT_MU, axis=0, kind="stable")
    first, second = order[0], order[1]
    cols = np.arange(POINTS)
    return first, OUT_MU[first, cols], second, OUT_MU[second, cols]


OUT_A, OUT_MU_A, OUT_B, OUT_MU_B = _two_sets_per_point()
OUT_MOMENTS = np.stack([OUT_Y, np.ones(POINTS)], axis=1)  # (361, 2): Σ y·agg and Σ agg


def mamdani(
    inputs: Sequence[np.ndarray], sets: Sequence[Sequence[tuple[float, ...]]], rules: np.ndarray, cons: np.ndarray
) -> np.ndarray:
    """Normalised output for rows of (already clamped) inputs: min AND / min implication / max
    aggregation, centroid on the 361-point extended grid, clipped, 0 when nothing fires."""
    mus = [np.stack([membership(x, s) for s in vs], axis=-1) for x, vs in zip(inputs, sets)]
    strength = mus[0][:, rules[:, 0]]
    for i in range(1, len(mus)):
        strength = np.minimum(strength, mus[i][:, rules[:, i]])
    levels = np.zeros((strength.shape[0], len(AVOID_OUT)))
    for s in range(len(AVOID_OUT)):
        sel = cons == s
        if sel.any():
            levels[:, s] = strength[:, sel].max(axis=1)
    agg = np.maximum(np.minimum(levels[:, OUT_A], OUT_MU_A), np.minimum(levels[:, OUT_B], OUT_MU_B))
    moments = agg @ OUT_MOMENTS
    total = moments[:, 1]
    ok = total >= 1e-12
    centroid = moments[:, 0] / np.where(ok, total, 1.0)
    return np.where(ok, np.clip(centroid, OUT_LO, OUT_HI), 0.0)


def oac(d_to: np.ndarray, th_to: np.ndarray) -> np.ndarray:
    """ω'_OAC for clearances (clamped to [0, 1]) and bearings (NOT clamped)."""
    return mamdani((np.clip(d_to, 0.0, 1.0), th_to), OAC_SETS, OAC_RULES, OAC_CONS)


def vac(d_tv: np.ndarray, v_ap: np.ndarray, th_tv: np.ndarray) -> np.ndarray:
    """ω'_VAC for clamped clearance, approach speed and bearing."""
    x = (np.clip(d_tv, 0.0, 1.0), np.clip(v_ap, -1.5, 1.5), np.clip(th_tv, -PI, PI))
    return mamdani(x, VAC_SETS, VAC_RULES, VAC_CONS)


# ----------------------------------------------------------------------------------------------
# Plan, history lookup
# ----------------------------------------------------------------------------------------------


def _plan_segment_starts() -> np.ndarray:
    """(t0, x0, y0, θ0, ω) of each plan segment, integrated in closed form."""
    rows = []
    x = y = th = 0.0
    for i, (t0, w) in enumerate(PLAN_SEGMENTS):
        rows.append((t0, x, y, th, w))
        if i + 1 < len(PLAN_SEGMENTS):
            tau = PLAN_SEGMENTS[i + 1][0] - t0
            x, y, th = _arc(x, y, th, w, tau)
    return np.array(rows)


def _arc(x0, y0, th0, w, tau):  # type: ignore[no-untyped-def]
    """Closed-form unicycle at V_PLAN and constant ω for a time τ (scalars or arrays)."""
    th = th0 + w * tau
    safe = np.where(w == 0.0, 1.0, w)
    x = np.where(w == 0.0, x0 + V_PLAN * tau * np.cos(th0), x0 + V_PLAN / safe * (np.sin(th) - np.sin(th0)))
    y = np.where(w == 0.0, y0 + V_PLAN * tau * np.sin(th0), y0 - V_PLAN / safe * (np.cos(th) - np.cos(th0)))
    return x, y, th


PLAN_STARTS = _plan_segment_starts()


def plan(t: np.ndarray) -> np.ndarray:
    """Planned leader pose (…, 3) at times t (θ wrapped)."""
    t = np.asarray(t, dtype=float)
    seg = np.clip(np.searchsorted(PLAN_STARTS[:, 0], t, side="right") - 1, 0, len(PLAN_STARTS) - 1)
    t0, x0, y0, th0, w = (PLAN_STARTS[seg, i] for i in range(5))
    x, y, th = _arc(x0, y0, th0, w, t - t0)
    return np.stack([x, y, wrap(th)], axis=-1)


def _lookup(
    k: int, hs: np.ndarray, hx: np.ndarray, hy: np.ndarray, hth: np.ndarray, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Base pose on the real leader's path for arc offsets p (F,): each (N, F)."""
    x0, y0, t0 = hx[0], hy[0], hth[0]
    sq = hs[k][:, None] - p[None, :]  # (N, F)
    n = hs.shape[1]
    col = np.broadcast_to(np.arange(n)[:, None], sq.shape)
    # Binary search for the smallest j in [1, k] with s_j >= s_q (valid where s_q > 0).
    lo = np.ones(sq.shape, dtype=np.int64)
    hi = np.full(sq.shape, max(k, 1), dtype=np.int64)
    flat_s = hs.reshape(-1)
    for _ in range(max(k, 1).bit_length()):
        mid = (lo + hi) // 2
        ge = flat_s[mid * n + col] >= sq
        hi = np.where(ge, mid, hi)
        lo = np.where(ge, lo, mid + 1)
    j = hi
    jm = j - 1
    sj, sm = flat_s[j * n + col], flat_s[jm * n + col]
    ds = sj - sm
    w = np.where(ds > 0.0, (sq - sm) / np.where(ds > 0.0, ds, 1.0), 1.0)

    def interp(h: np.ndarray) -> np.ndarray:
        flat = h.reshape(-1)
        a = flat[jm * n + col]
        return a + w * (flat[j * n + col] - a)

    back = sq <= 0.0
    bx = np.where(back, x0[:, None] + sq * np.cos(t0)[:, None], interp(hx))
    by = np.where(back, y0[:, None] + sq * np.sin(t0)[:, None], interp(hy))
    bth = np.where(back, t0[:, None], interp(hth))
    return bx, by, bth


def _virtual_followers(
    k: int, hs: np.ndarray, hx: np.ndarray, hy: np.ndarray, hth: np.ndarray, p: np.ndarray, q: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Virtual follower positions (N, F, 2) and headings (N, F)."""
    bx, by, bth = _lookup(k, hs, hx, hy, hth, p)
    th = wrap(bth)
    pos = np.stack([bx - q * np.sin(th), by + q * np.cos(th)], axis=-1)
    return pos, th


# ----------------------------------------------------------------------------------------------
# Simulation (NumPy)
# ----------------------------------------------------------------------------------------------


def _cc_weights(
    d_to: np.ndarray, d_tv: np.ndarray | None, k1min: float, k2max: float, dko: float, k3max: float, dkv: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (14). ``d_tv is None`` for the leader (K1 from d_TO only, K3 = 0)."""
    k1 = np.minimum(1.0, (1.0 - k1min) / dko * d_to + k1min)
    k2 = np.maximum(0.0, -k2max / dko * d_to + k2max)
    if d_tv is None:
        return k1, k2, np.zeros_like(d_to)
    k1 = np.minimum(k1, np.minimum(1.0, (1.0 - k1min) / dkv * d_tv + k1min))
    k3 = np.maximum(0.0, -k3max / dkv * d_tv + k3max)
    return k1, k2, k3


def simulate(
    starts: np.ndarray,
    steps: int,
    ttc: str = "npi",
    dt: float = 0.01,
    obstacles: Sequence[tuple[float, float, float]] = (),
) -> dict[str, np.ndarray]:
    """Simulate N formations (leader, follower 1, follower 2) for ``steps`` steps.

    ``starts``: (N, 3, 3) poses (x, y, θ). ``ttc``: "npi" or "pn" (PN with the §7.5 fix).
    ``obstacles``: static discs (x, y, r). The supervisor keeps p and q nominal (also with
    obstacles). Returns x (steps+1, N, 3, 3), virtual (steps+1, N, 3, 2), wheels (steps, N, 3, 2)
    commanded after priority and saturation, filtered (steps+1, N, 3, 2); wheels are [ω_R, ω_L].
    """
    if ttc not in GAINS:
        raise ValueError(f"ttc must be one of {sorted(GAINS)}, got {ttc!r}")
    g = GAINS[ttc]
    starts = np.asarray(starts, dtype=float)
    if starts.ndim != 3 or starts.shape[1:] != (3, 3):
        raise ValueError(f"starts must be (N, 3, 3), got {starts.shape}")
    n = starts.shape[0]
    obs = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    p_f = np.full(2, P_NOM)
    q_f = np.array(Q_NOM)
    alpha = 1.0 - math.exp(-dt / TAU_F)

    xs = np.empty((steps + 1, n, 3, 3))
    virt = np.full((steps + 1, n, 3, 2), np.nan)
    wheels = np.empty((steps, n, 3, 2))
    filt = np.empty((steps + 1, n, 3, 2))
    hs = np.zeros((steps + 1, n))
    hx, hy, hth = np.zeros_like(hs), np.zeros_like(hs), np.zeros_like(hs)

    pose = starts.copy()
    wf = np.zeros((n, 3, 2))
    ezi = np.zeros((n, 3, 2))
    frozen = np.zeros((n, 3), dtype=bool)  # saturated or stopped at the previous step
    prev_vf = np.zeros((n, 2, 2))
    xs[0], filt[0] = pose, wf
    hx[0], hy[0], hth[0] = pose[:, 0, 0], pose[:, 0, 1], pose[:, 0, 2]

    plan_pose = plan(np.arange(steps + 1) * dt)  # (steps+1, 3)
    wmax = OMEGA_MAX[None, :, None]
    eye = np.eye(3, dtype=bool)

    for k in range(steps + 1):
        # 1-3. virtual poses
        vf, vth_f = _virtual_followers(k, hs, hx, hy, hth, p_f, q_f)
        vpos = np.empty((n, 3, 2))
        vpos[:, 0] = plan_pose[k, :2]
        vpos[:, 1:] = vf
        virt[k] = vpos
        if k == steps:
            break
        vth = np.empty((n, 3))
        vth[:, 0] = plan_pose[k, 2]
        vth[:, 1:] = vth_f
        vvel = np.empty((n, 3, 2))
        vvel[:, 0, 0] = V_PLAN * math.cos(plan_pose[k, 2])
        vvel[:, 0, 1] = V_PLAN * math.sin(plan_pose[k, 2])
        vvel[:, 1:] = (vf - prev_vf) / dt if k > 0 else 0.0
        prev_vf = vf
        vstar = np.empty((n, 3))
        vstar[:, 0] = V_PLAN
        vstar[:, 1:] = np.hypot(vvel[:, 1:, 0], vvel[:, 1:, 1])

        # 4. geometry
        pos, th = pose[..., :2], pose[..., 2]
        c, s = np.cos(th), np.sin(th)
        vbody = RW * (wf[..., 0] + wf[..., 1]) / 2.0
        vel = np.stack([vbody * c, vbody * s], axis=-1)
        ez = vpos - pos

        if len(obs):
            dxo = obs[None, None, :, 0] - pos[..., 0, None]
            dyo = obs[None, None, :, 1] - pos[..., 1, None]
            clr = np.hypot(dxo, dyo) - obs[:, 2] - B
            io = np.argmin(clr, axis=-1)[..., None]
            d_to = np.maximum(np.take_along_axis(clr, io, -1)[..., 0], 0.0)
            th_to = wrap(
                np.arctan2(np.take_along_axis(dyo, io, -1)[..., 0], np.take_along_axis(dxo, io, -1)[..., 0])
                - th
            )
        else:
            d_to = np.full((n, 3), np.inf)
            th_to = np.zeros((n, 3))

        drel = pos[:, None, :, :] - pos[:, :, None, :]  # [n, i, j] = p_j − p_i
        dist = np.hypot(drel[..., 0], drel[..., 1])
        jn = np.argmin(np.where(eye, np.inf, dist)[:, 1:], axis=-1)  # nearest other, followers
        fi = np.arange(1, 3)[None, :]
        rows = np.arange(n)[:, None]
        dvec = drel[rows, fi, jn]  # (n, 2, 2)
        dnear = dist[rows, fi, jn]
        d_tv = np.maximum(dnear - 2.0 * B, 0.0)
        th_tv = wrap(np.arctan2(dvec[..., 1], dvec[..., 0]) - th[:, 1:])
        dv = vel[rows, jn] - vel[:, 1:]
        v_ap = -(dvec * dv).sum(-1) / np.where(dnear > 0.0, dnear, 1.0)

        # 5. TTC
        if ttc == "npi":
            ezi = np.where(frozen[..., None], ezi, ezi + ez * dt)
            dz = g["d0"] - np.minimum(g["d0"], vstar / g["kdz"])
            kp = np.empty((n, 3))
            kp[:, 0] = g["kp_L"]
            kp[:, 1:] = (D_C2 - D_C1) / np.clip(np.minimum(d_to[:, 1:], d_tv), D_C1, D_C2)
            outside = np.hypot(ez[..., 0], ez[..., 1]) > dz
            u = ez + ezi / g["ti"]
            proj = u[..., 0] * c + u[..., 1] * s
            vz = np.where(outside, vstar + kp * proj, vstar)
            wz = np.where(outside, wrap(np.arctan2(ez[..., 1], ez[..., 0]) - th), wrap(vth - th)) / dt
            av = np.array([g["av"]] * 3)
            aw = np.array([g["aw"]] * 3)
        else:
            kk = np.array([g["k_L"], g["k_F"], g["k_F"]])
            nn = np.array([g["n_L"], g["n_F"], g["n_F"]])
            av = np.array([g["av_L"], g["av_F"], g["av_F"]])
            aw = np.array([g["aw_L"], g["aw_F"], g["aw_F"]])
            vc = vvel - vel
            r2 = np.maximum(ez[..., 0] ** 2 + ez[..., 1] ** 2, 1e-6)
            lam_dot = (vc[..., 1] * ez[..., 0] - vc[..., 0] * ez[..., 1]) / r2
            eps = wrap(np.arctan2(ez[..., 1], ez[..., 0]) - th)
            wz = nn * lam_dot + K_EPS * eps
            vz = kk * np.hypot(ez[..., 0], ez[..., 1]) * np.maximum(np.cos(eps), 0.0)
        w_rt = av * vz + aw * wz
        w_lt = av * vz - aw * wz

        # 6. OAC / VAC
        dko = np.array([g["dko_L"], g["dko_F"], g["dko_F"]])
        koac = np.array([g["koac_L"], g["koac_F"], g["koac_F"]])
        w_oac = np.zeros((n, 3))
        on = (d_to < dko) & (np.abs(th_to) <= 2.0)
        if on.any():
            w_oac[on] = np.broadcast_to(koac, (n, 3))[on] * oac(d_to[on], th_to[on])
        w_vac = np.zeros((n, 2))
        on = d_tv < 1.0
        if on.any():
            w_vac[on] = g["kvac_F"] * vac(d_tv[on], v_ap[on], th_tv[on])

        # 7. CC
        k1 = np.empty((n, 3))
        k2 = np.empty((n, 3))
        k3 = np.zeros((n, 3))
        k1[:, 0], k2[:, 0], _ = _cc_weights(
            d_to[:, 0], None, g["k1min_L"], g["k2max_L"], g["dko_L"], 0.0, math.inf
        )
        k1[:, 1:], k2[:, 1:], k3[:, 1:] = _cc_weights(
            d_to[:, 1:], d_tv, g["k1min_F"], g["k2max_F"], g["dko_F"], g["k3max_F"], g["dkv_F"]
        )
        w_vac3 = np.zeros((n, 3))
        w_vac3[:, 1:] = w_vac
        turn = k2 * w_oac + k3 * w_vac3
        cmd = np.stack([k1 * w_rt + turn, k1 * w_lt - turn], axis=-1)

        # 8. priority
        stop = np.zeros((n, 3), dtype=bool)
        for i in (1, 2):
            for j in (0, 1, 2):
                if j == i:
                    continue
                dx, dy = drel[:, i, j, 0], drel[:, i, j, 1]
                near = dist[:, i, j] - 2.0 * B <= D_PRIO
                det = c[:, j] * s[:, i] - c[:, i] * s[:, j]
                valid = near & (np.abs(det) >= DET_MIN)
                sdet = np.where(valid, det, 1.0)
                si = (c[:, j] * dy - s[:, j] * dx) / sdet
                sj = (c[:, i] * dy - s[:, i] * dx) / sdet
                conflict = valid & (si > 0.0) & (sj > 0.0) & (si < S_MAX)
                stop[:, i] |= conflict & ((si > sj) | ((si == sj) & (i > j)))
        cmd = np.where(stop[..., None], 0.0, cmd)

        # 9-10. saturation, filter
        sat = (np.abs(cmd) >= wmax).any(axis=-1)
        wsat = np.clip(cmd, -wmax, wmax)
        wf = wf + alpha * (wsat - wf)
        frozen = sat | stop
        wheels[k], filt[k + 1] = wsat, wf

        # 11. kinematics
        v = RW * (wf[..., 0] + wf[..., 1]) / 2.0
        om = RW * (wf[..., 0] - wf[..., 1]) / (2.0 * B)
        pose = np.stack([pose[..., 0] + dt * v * c, pose[..., 1] + dt * v * s, wrap(th + dt * om)], axis=-1)
        xs[k + 1] = pose

        # 12. leader history
        lx, ly, lth = pose[:, 0, 0], pose[:, 0, 1], pose[:, 0, 2]
        hs[k + 1] = hs[k] + np.hypot(lx - hx[k], ly - hy[k])
        hx[k + 1], hy[k + 1] = lx, ly
        hth[k + 1] = hth[k] + wrap(lth - hth[k])

    return {"x": xs, "virtual": virt, "wheels": wheels, "filtered": filt}


# ----------------------------------------------------------------------------------------------
# Reporting
# ----------------------------------------------------------------------------------------------

SPEC_STARTS = np.array([[0.0, 0.0, 0.0], [-1.4, 0.5, -0.3], [-1.3, -0.7, 0.4]])
SPEC_OBSTACLES = ((1.75, -1.00, 0.25), (5.40, -2.10, 0.30), (5.40, -0.85, 0.30))


def metrics(out: dict[str, np.ndarray], dt: float = 0.01) -> dict[str, np.ndarray | float]:
    """MSE of ‖p*−p‖² per robot over the control steps 0..steps−1, max ‖e‖ for t ≥ 10 s, and the
    minimum robot–robot clearance over all rows and pairs (formation 0)."""
    steps = out["wheels"].shape[0]
    e = out["virtual"][:steps, 0] - out["x"][:steps, 0, :, :2]
    e2 = (e**2).sum(-1)
    settled = np.arange(steps) * dt >= 10.0 - 1e-9
    pos = out["x"][:, 0, :, :2]
    clear = [np.hypot(*(pos[:, i] - pos[:, j]).T).min() - 2 * B for i in range(3) for j in range(i + 1, 3)]
    return {
        "mse": e2.mean(axis=0),
        "max_e_settled": np.sqrt(e2[settled]).max(axis=0) if settled.any() else np.full(3, np.nan),
        "min_clearance": float(min(clear)),
        "max_wheel": np.abs(out["wheels"][:, 0]).max(axis=(0, 2)),
    }


def _print_metrics(label: str, m: dict[str, np.ndarray | float]) -> None:
    fmt = " / ".join
    print(
        f"{label:<22} MSE {fmt(f'{v:.4f}' for v in m['mse'])}   max|e| t>=10 "
        f"{fmt(f'{v:.3f}' for v in m['max_e_settled'])}   min clearance {m['min_clearance']:.3f}   "
        f"max|w| {fmt(f'{v:.1f}' for v in m['max_wheel'])}"
    )


def main() -> None:
    for obstacles, tag in (((), "no obstacles"), (SPEC_OBSTACLES, "obstacles, p/q nominal")):
        for ttc in ("npi", "pn"):
            out = simulate(SPEC_STARTS[None], 4000, ttc=ttc, obstacles=obstacles)
            _print_metrics(f"{ttc} {tag}", metrics(out))

    n_form, steps = 10_000, 200
    rng = np.random.default_rng(0)
    starts = np.broadcast_to(SPEC_STARTS, (n_form, 3, 3)) + rng.uniform(-0.05, 0.05, (n_form, 3, 3))
    simulate(starts[:10], 5)
    for ttc in ("npi", "pn"):
        t0 = time.perf_counter()
        simulate(starts, steps, ttc=ttc)
        el = time.perf_counter() - t0
        print(f"numpy {ttc}: {n_form} formations x {steps} steps in {el:.2f} s = {3 * n_form * steps / el:,.0f} robot-steps/s")


if __name__ == "__main__":
    main()
