"""Independent vectorised NumPy (and optional Numba) leader–follower formation controller.

The method: docs/formation.md (reconstructed spec §2–§4, §6, §7.1, §7.5, §8–§14). Written
independently of the Rust implementation, as a benchmark peer and a cross-check. ``simulate``
is vectorised over N formations (one Python loop over time steps); ``simulate_numba`` (if Numba
is importable) runs the same contract with one scalar loop per formation under ``prange``.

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

Resolved details (not fixed by the contract): ties in "nearest" (obstacle or robot) go to the lower
index; v_ap uses ‖p_V − p‖ = 1 if two robots coincide; the obstacle-free θ_TO is 0 (unused); the
start headings are used as given (not wrapped); row ``steps`` of "virtual" is computed from the
final history. The NumPy Mamdani evaluates the grid sums in closed form (exact up to summation
order, checked against ``mamdani_dense``); the Numba kernel sums the grid directly.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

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
# Table 2 as a full grid [d, θ] -> output set.
OAC_CONS = np.array(
    [(MALO_LEVO, LEVO, DESNO, MALO_DESNO), (NULA, MALO_LEVO, MALO_DESNO, NULA)], dtype=np.int64
)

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
VAC_CONS = np.array([[VAC_TABLE[(d, v)] for v in range(3)] for d in range(2)], dtype=np.int64)  # [d, v, θ]


def membership(x: np.ndarray, abcd: tuple[float, float, float, float]) -> np.ndarray:
    """Trapezoid / triangle membership (0 outside [a, d]; shoulders a == b or c == d allowed):
    (x−a)/(b−a) on [a, b), 1 on [b, c], (d−x)/(d−c) on (c, d] — written as a clipped minimum,
    which gives exactly these values."""
    a, b, c, d = abcd
    x = np.asarray(x, dtype=float)
    m = np.minimum(1.0, (x - a) / (b - a)) if b > a else np.where(x >= a, 1.0, 0.0)
    m = np.minimum(m, (d - x) / (d - c)) if d > c else np.where(x <= d, m, 0.0)
    return np.maximum(m, 0.0)


OUT_Y = np.linspace(OUT_LO - EXTEND, OUT_HI + EXTEND, POINTS)
OUT_MU = np.stack([membership(OUT_Y, s) for s in AVOID_OUT])  # (5, 361)


def _clip_sum_table(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For Σ_i min(h, u_i) and Σ_i y_i·min(h, u_i) over the grid: the positive u sorted ascending and
    prefix sums of u, u·y and y in that order."""
    keep = u > 0.0
    order = np.argsort(u[keep], kind="stable")
    us, ys = u[keep][order], OUT_Y[keep][order]
    zero = np.zeros(1)
    return (
        us,
        np.concatenate([zero, np.cumsum(us)]),
        np.concatenate([zero, np.cumsum(us * ys)]),
        (np.concatenate([zero, np.cumsum(ys)])),
    )


def _clip_tables() -> tuple[list[tuple[np.ndarray, ...]], list[tuple[int, int, tuple[np.ndarray, ...]]]]:
    """Tables per output set and per overlapping pair (min of the two sets' degrees)."""
    nonzero = OUT_MU > 0.0
    assert nonzero.sum(axis=0).max() <= 2, "closed form assumes at most two sets overlap"
    singles = [_clip_sum_table(OUT_MU[s]) for s in range(len(AVOID_OUT))]
    pairs = [
        (a, b, _clip_sum_table(np.minimum(OUT_MU[a], OUT_MU[b])))
        for a in range(len(AVOID_OUT))
        for b in range(a + 1, len(AVOID_OUT))
        if (nonzero[a] & nonzero[b]).any()
    ]
    return singles, pairs


CLIP_SINGLES, CLIP_PAIRS = _clip_tables()


def _clip_sums(table: tuple[np.ndarray, ...], h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Σ_i min(h, u_i), Σ_i y_i·min(h, u_i)) for a vector of clip levels h."""
    us, p_u, p_uy, p_y = table
    m = np.searchsorted(us, h, side="left")  # points with u_i < h contribute u_i, the rest h
    rest = len(us) - m
    return p_u[m] + h * rest, p_uy[m] + h * (p_y[-1] - p_y[m])


def _levels(
    inputs: Sequence[np.ndarray], sets: Sequence[Sequence[tuple[float, ...]]], cons: np.ndarray
) -> np.ndarray:
    """Clip level of each output set, (5, rows): min AND over a full rule grid (``cons`` maps each
    cell of the grid of input sets to an output set), max over the rules of each output set."""
    rows = inputs[0].shape[0]
    strength = np.ones((1,) * len(inputs) + (rows,))
    for axis, (x, vs) in enumerate(zip(inputs, sets)):
        shape = [1] * len(inputs) + [rows]
        shape[axis] = len(vs)
        strength = np.minimum(strength, np.stack([membership(x, s) for s in vs]).reshape(shape))
    flat = strength.reshape(-1, rows)
    levels = np.zeros((len(AVOID_OUT), rows))
    for s in range(len(AVOID_OUT)):
        idx = np.flatnonzero(cons.ravel() == s)
        if idx.size:
            levels[s] = flat[idx].max(axis=0)
    return levels


def _centroid(mass: np.ndarray, moment: np.ndarray) -> np.ndarray:
    ok = mass >= 1e-12
    return np.where(ok, np.clip(moment / np.where(ok, mass, 1.0), OUT_LO, OUT_HI), 0.0)


def mamdani(
    inputs: Sequence[np.ndarray], sets: Sequence[Sequence[tuple[float, ...]]], cons: np.ndarray
) -> np.ndarray:
    """Normalised output for rows of (already clamped) inputs: min AND / min implication / max
    aggregation, centroid on the 361-point extended grid, clipped, 0 when nothing fires.

    Exact closed form of the grid sums: at most two output sets overlap at any grid point, so
    max(f_a, f_b) = f_a + f_b − min(f_a, f_b) with f_s = min(h_s, μ_s) and
    min(f_a, f_b) = min(min(h_a, h_b), min(μ_a, μ_b)); each Σ_i min(h, u_i) is a sorted lookup.
    Equal to ``mamdani_dense`` up to summation order (≈1e-15)."""
    levels = _levels(inputs, sets, cons)
    mass = np.zeros(levels.shape[1])
    moment = np.zeros(levels.shape[1])
    for s, table in enumerate(CLIP_SINGLES):
        m0, m1 = _clip_sums(table, levels[s])
        mass += m0
        moment += m1
    for a, b, table in CLIP_PAIRS:
        m0, m1 = _clip_sums(table, np.minimum(levels[a], levels[b]))
        mass -= m0
        moment -= m1
    return _centroid(mass, moment)


def mamdani_dense(
    inputs: Sequence[np.ndarray], sets: Sequence[Sequence[tuple[float, ...]]], cons: np.ndarray
) -> np.ndarray:
    """Reference: the aggregate evaluated on every grid point (rows × 361)."""
    levels = _levels(inputs, sets, cons)
    agg = np.max(np.minimum(levels.T[:, :, None], OUT_MU[None]), axis=1)
    return _centroid(agg.sum(axis=1), agg @ OUT_Y)


def oac(d_to: np.ndarray, th_to: np.ndarray, engine: Callable[..., np.ndarray] = mamdani) -> np.ndarray:
    """ω'_OAC for clearances (clamped to [0, 1]) and bearings (NOT clamped)."""
    return engine((np.clip(d_to, 0.0, 1.0), th_to), OAC_SETS, OAC_CONS)


def vac(
    d_tv: np.ndarray, v_ap: np.ndarray, th_tv: np.ndarray, engine: Callable[..., np.ndarray] = mamdani
) -> np.ndarray:
    """ω'_VAC for clamped clearance, approach speed and bearing."""
    x = (np.clip(d_tv, 0.0, 1.0), np.clip(v_ap, -1.5, 1.5), np.clip(th_tv, -PI, PI))
    return engine(x, VAC_SETS, VAC_CONS)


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
    p_unique, inv = np.unique(p, return_inverse=True)  # followers sharing p share the lookup
    bx, by, bth = (a[:, inv] for a in _lookup(k, hs, hx, hy, hth, p_unique))
    th = wrap(bth)
    pos = np.stack([bx - q * np.sin(th), by + q * np.cos(th)], axis=-1)
    return pos, th


# ----------------------------------------------------------------------------------------------
# Simulation (NumPy)
# ----------------------------------------------------------------------------------------------


def _cc_weights(
    d_to: np.ndarray,
    d_tv: np.ndarray | None,
    k1min: float,
    k2max: float,
    dko: float,
    k3max: float,
    dkv: float,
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
# Simulation (Numba): one scalar loop per formation, prange over formations
# ----------------------------------------------------------------------------------------------

try:
    import numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - optional peer
    HAVE_NUMBA = False


def _support() -> np.ndarray:
    """[first, last) grid indices where each output set is positive."""
    rows = []
    for mu in OUT_MU:
        idx = np.flatnonzero(mu > 0.0)
        rows.append((idx[0], idx[-1] + 1))
    return np.array(rows, dtype=np.int64)


OUT_SUPPORT = _support()


def _set_array(sets: Sequence[tuple[float, ...]]) -> np.ndarray:
    return np.array(sets, dtype=float)


def _gain_vector(ttc: str) -> np.ndarray:
    """Per-robot gains (rows) for the kernel: av, aw, k_pn, n_pn, k1min, k2max, dko, koac, then
    (followers only, leader row unused) k3max, dkv, kvac; plus kp_L, ti, kdz, d0 in row 0 cols 11+."""
    g = GAINS[ttc]
    out = np.zeros((3, 15))
    for r, who in enumerate(("L", "F", "F")):
        if ttc == "npi":
            out[r, 0:4] = (g["av"], g["aw"], 0.0, 0.0)
        else:
            out[r, 0:4] = (g["av_" + who], g["aw_" + who], g["k_" + who], g["n_" + who])
        out[r, 4:8] = (g["k1min_" + who], g["k2max_" + who], g["dko_" + who], g["koac_" + who])
        if who == "F":
            out[r, 8:11] = (g["k3max_F"], g["dkv_F"], g["kvac_F"])
    if ttc == "npi":
        out[0, 11:15] = (g["kp_L"], g["ti"], g["kdz"], g["d0"])
    return out


if HAVE_NUMBA:
    _njit = numba.njit(cache=False, fastmath=False, error_model="numpy")

    @_njit
    def _wrap_s(a: float) -> float:
        return a - TWO_PI * math.ceil((a - PI) / TWO_PI)

    @_njit
    def _mf_s(x: float, s: np.ndarray) -> float:
        a, b, c, d = s[0], s[1], s[2], s[3]
        if b > a:
            m = min(1.0, (x - a) / (b - a))
        else:
            m = 1.0 if x >= a else 0.0
        if d > c:
            m = min(m, (d - x) / (d - c))
        elif x > d:
            m = 0.0
        return max(m, 0.0)

    @_njit
    def _defuzz_dense(levels, out_y, out_mu, support, agg):  # type: ignore[no-untyped-def]
        """Centroid of max_s min(level_s, μ_s) on the 361-point grid, summed in grid order. Only
        the supports of the fired sets are visited: the other points add exact zeros."""
        first = out_y.shape[0]
        last = 0
        for s in range(levels.shape[0]):
            if levels[s] > 0.0:
                first = min(first, support[s, 0])
                last = max(last, support[s, 1])
        for i in range(first, last):
            agg[i] = 0.0
        for s in range(levels.shape[0]):
            h = levels[s]
            if h > 0.0:
                for i in range(support[s, 0], support[s, 1]):
                    v = min(h, out_mu[s, i])
                    if v > agg[i]:
                        agg[i] = v
        mass = 0.0
        moment = 0.0
        for i in range(first, last):
            mass += agg[i]
            moment += agg[i] * out_y[i]
        if mass < 1e-12:
            return 0.0
        return min(max(moment / mass, OUT_LO), OUT_HI)

    @_njit
    def _mf_all(x, sets, out):  # type: ignore[no-untyped-def]
        for i in range(sets.shape[0]):
            out[i] = _mf_s(x, sets[i])

    @_njit
    def _oac_s(d, th, fz, buf):  # type: ignore[no-untyped-def]
        s1, s2, cons, out_y, out_mu, support = fz[0], fz[1], fz[2], fz[7], fz[8], fz[9]
        m1, m2, levels, agg = buf[0], buf[1], buf[3], buf[4]
        _mf_all(min(max(d, 0.0), 1.0), s1, m1)
        _mf_all(th, s2, m2)
        levels[:] = 0.0
        for i in range(s1.shape[0]):
            for j in range(s2.shape[0]):
                w = min(m1[i], m2[j])
                c = cons[i, j]
                if w > levels[c]:
                    levels[c] = w
        return _defuzz_dense(levels, out_y, out_mu, support, agg)

    @_njit
    def _vac_s(d, v, th, fz, buf):  # type: ignore[no-untyped-def]
        s1, s2, s3, cons, out_y, out_mu, support = fz[3], fz[4], fz[5], fz[6], fz[7], fz[8], fz[9]
        m1, m2, m3, levels, agg = buf[0], buf[1], buf[2], buf[3], buf[4]
        _mf_all(min(max(d, 0.0), 1.0), s1, m1)
        _mf_all(min(max(v, -1.5), 1.5), s2, m2)
        _mf_all(min(max(th, -PI), PI), s3, m3)
        levels[:] = 0.0
        for i in range(s1.shape[0]):
            for j in range(s2.shape[0]):
                w12 = min(m1[i], m2[j])
                for k in range(s3.shape[0]):
                    w = min(w12, m3[k])
                    c = cons[i, j, k]
                    if w > levels[c]:
                        levels[c] = w
        return _defuzz_dense(levels, out_y, out_mu, support, agg)

    @numba.njit(parallel=True, cache=False, error_model="numpy")
    def _numba_kernel(  # type: ignore[no-untyped-def]
        starts, steps, is_pn, dt, obs, plan_pose, gv, q_f, p_nom, wmax, fz, xs, virt, wheels, filt
    ):
        n = starts.shape[0]
        alpha = 1.0 - math.exp(-dt / TAU_F)
        for f in numba.prange(n):
            hs = np.zeros(steps + 1)
            hx = np.zeros(steps + 1)
            hy = np.zeros(steps + 1)
            hth = np.zeros(steps + 1)
            pose = starts[f].copy()
            wf = np.zeros((3, 2))
            ezi = np.zeros((3, 2))
            frozen = np.zeros(3, dtype=np.bool_)
            prev_vf = np.zeros((2, 2))
            vpos = np.zeros((3, 2))
            vth = np.zeros(3)
            vvel = np.zeros((3, 2))
            vstar = np.zeros(3)
            cs = np.zeros(3)
            sn = np.zeros(3)
            vel = np.zeros((3, 2))
            d_to = np.zeros(3)
            th_to = np.zeros(3)
            d_tv = np.zeros(3)
            th_tv = np.zeros(3)
            v_ap = np.zeros(3)
            cmd = np.zeros((3, 2))
            stop = np.zeros(3, dtype=np.bool_)
            buf = (np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(5), np.zeros(fz[7].shape[0]))
            for r in range(3):
                for c in range(3):
                    xs[0, f, r, c] = pose[r, c]
                filt[0, f, r, 0] = 0.0
                filt[0, f, r, 1] = 0.0
            hx[0] = pose[0, 0]
            hy[0] = pose[0, 1]
            hth[0] = pose[0, 2]
            for k in range(steps + 1):
                # virtual poses
                vpos[0, 0] = plan_pose[k, 0]
                vpos[0, 1] = plan_pose[k, 1]
                vth[0] = plan_pose[k, 2]
                for fi in range(2):
                    sq = hs[k] - p_nom
                    if sq <= 0.0:
                        bx = hx[0] + sq * math.cos(hth[0])
                        by = hy[0] + sq * math.sin(hth[0])
                        bt = hth[0]
                    else:
                        lo = 1
                        hi = max(k, 1)
                        while lo < hi:
                            mid = (lo + hi) // 2
                            if hs[mid] >= sq:
                                hi = mid
                            else:
                                lo = mid + 1
                        j = hi
                        ds = hs[j] - hs[j - 1]
                        w = (sq - hs[j - 1]) / ds if ds > 0.0 else 1.0
                        bx = hx[j - 1] + w * (hx[j] - hx[j - 1])
                        by = hy[j - 1] + w * (hy[j] - hy[j - 1])
                        bt = hth[j - 1] + w * (hth[j] - hth[j - 1])
                    bt = _wrap_s(bt)
                    vpos[fi + 1, 0] = bx - q_f[fi] * math.sin(bt)
                    vpos[fi + 1, 1] = by + q_f[fi] * math.cos(bt)
                    vth[fi + 1] = bt
                for r in range(3):
                    virt[k, f, r, 0] = vpos[r, 0]
                    virt[k, f, r, 1] = vpos[r, 1]
                if k == steps:
                    break
                vvel[0, 0] = V_PLAN * math.cos(plan_pose[k, 2])
                vvel[0, 1] = V_PLAN * math.sin(plan_pose[k, 2])
                vstar[0] = V_PLAN
                for fi in range(2):
                    for c in range(2):
                        vvel[fi + 1, c] = (vpos[fi + 1, c] - prev_vf[fi, c]) / dt if k > 0 else 0.0
                        prev_vf[fi, c] = vpos[fi + 1, c]
                    vstar[fi + 1] = math.hypot(vvel[fi + 1, 0], vvel[fi + 1, 1])
                # geometry
                for r in range(3):
                    cs[r] = math.cos(pose[r, 2])
                    sn[r] = math.sin(pose[r, 2])
                    vb = RW * (wf[r, 0] + wf[r, 1]) / 2.0
                    vel[r, 0] = vb * cs[r]
                    vel[r, 1] = vb * sn[r]
                for r in range(3):
                    best = math.inf
                    bdx = 0.0
                    bdy = 0.0
                    for o in range(obs.shape[0]):
                        dx = obs[o, 0] - pose[r, 0]
                        dy = obs[o, 1] - pose[r, 1]
                        cl = math.hypot(dx, dy) - obs[o, 2] - B
                        if cl < best:
                            best = cl
                            bdx = dx
                            bdy = dy
                    d_to[r] = max(best, 0.0)
                    th_to[r] = _wrap_s(math.atan2(bdy, bdx) - pose[r, 2]) if obs.shape[0] > 0 else 0.0
                    if r > 0:
                        bestd = math.inf
                        jn = 0
                        for j in range(3):
                            if j != r:
                                dd = math.hypot(pose[j, 0] - pose[r, 0], pose[j, 1] - pose[r, 1])
                                if dd < bestd:
                                    bestd = dd
                                    jn = j
                        dx = pose[jn, 0] - pose[r, 0]
                        dy = pose[jn, 1] - pose[r, 1]
                        d_tv[r] = max(bestd - 2.0 * B, 0.0)
                        th_tv[r] = _wrap_s(math.atan2(dy, dx) - pose[r, 2])
                        den = bestd if bestd > 0.0 else 1.0
                        v_ap[r] = -(dx * (vel[jn, 0] - vel[r, 0]) + dy * (vel[jn, 1] - vel[r, 1])) / den
                # per robot: TTC, OAC, VAC, CC
                for r in range(3):
                    ex = vpos[r, 0] - pose[r, 0]
                    ey = vpos[r, 1] - pose[r, 1]
                    th = pose[r, 2]
                    if not is_pn:
                        if not frozen[r]:
                            ezi[r, 0] += ex * dt
                            ezi[r, 1] += ey * dt
                        kp_l, ti, kdz, d0 = gv[0, 11], gv[0, 12], gv[0, 13], gv[0, 14]
                        dz = d0 - min(d0, vstar[r] / kdz)
                        if r == 0:
                            kp = kp_l
                        else:
                            kp = (D_C2 - D_C1) / min(max(min(d_to[r], d_tv[r]), D_C1), D_C2)
                        if math.hypot(ex, ey) > dz:
                            ux = ex + ezi[r, 0] / ti
                            uy = ey + ezi[r, 1] / ti
                            vz = vstar[r] + kp * (ux * cs[r] + uy * sn[r])
                            wz = _wrap_s(math.atan2(ey, ex) - th) / dt
                        else:
                            vz = vstar[r]
                            wz = _wrap_s(vth[r] - th) / dt
                    else:
                        vcx = vvel[r, 0] - vel[r, 0]
                        vcy = vvel[r, 1] - vel[r, 1]
                        r2 = max(ex * ex + ey * ey, 1e-6)
                        lam_dot = (vcy * ex - vcx * ey) / r2
                        eps = _wrap_s(math.atan2(ey, ex) - th)
                        wz = gv[r, 3] * lam_dot + K_EPS * eps
                        vz = gv[r, 2] * math.hypot(ex, ey) * max(math.cos(eps), 0.0)
                    w_rt = gv[r, 0] * vz + gv[r, 1] * wz
                    w_lt = gv[r, 0] * vz - gv[r, 1] * wz
                    k1min, k2max, dko, koac = gv[r, 4], gv[r, 5], gv[r, 6], gv[r, 7]
                    w_oac = 0.0
                    if d_to[r] < dko and abs(th_to[r]) <= 2.0:
                        w_oac = koac * _oac_s(d_to[r], th_to[r], fz, buf)
                    k1 = min(1.0, (1.0 - k1min) / dko * d_to[r] + k1min)
                    k2 = max(0.0, -k2max / dko * d_to[r] + k2max)
                    turn = k2 * w_oac
                    if r > 0:
                        k3max, dkv, kvac = gv[r, 8], gv[r, 9], gv[r, 10]
                        w_vac = 0.0
                        if d_tv[r] < 1.0:
                            w_vac = kvac * _vac_s(d_tv[r], v_ap[r], th_tv[r], fz, buf)
                        k1 = min(k1, min(1.0, (1.0 - k1min) / dkv * d_tv[r] + k1min))
                        k3 = max(0.0, -k3max / dkv * d_tv[r] + k3max)
                        turn += k3 * w_vac
                    cmd[r, 0] = k1 * w_rt + turn
                    cmd[r, 1] = k1 * w_lt - turn
                # priority
                stop[:] = False
                for i in range(1, 3):
                    for j in range(3):
                        if j == i:
                            continue
                        dx = pose[j, 0] - pose[i, 0]
                        dy = pose[j, 1] - pose[i, 1]
                        if math.hypot(dx, dy) - 2.0 * B > D_PRIO:
                            continue
                        det = cs[j] * sn[i] - cs[i] * sn[j]
                        if abs(det) < DET_MIN:
                            continue
                        si = (cs[j] * dy - sn[j] * dx) / det
                        sj = (cs[i] * dy - sn[i] * dx) / det
                        if si > 0.0 and sj > 0.0 and si < S_MAX and (si > sj or (si == sj and i > j)):
                            stop[i] = True
                # saturation, filter, kinematics
                for r in range(3):
                    sat = False
                    for c in range(2):
                        u = 0.0 if stop[r] else cmd[r, c]
                        if abs(u) >= wmax[r]:
                            sat = True
                        u = min(max(u, -wmax[r]), wmax[r])
                        wheels[k, f, r, c] = u
                        wf[r, c] = wf[r, c] + alpha * (u - wf[r, c])
                        filt[k + 1, f, r, c] = wf[r, c]
                    frozen[r] = sat or stop[r]
                    v = RW * (wf[r, 0] + wf[r, 1]) / 2.0
                    om = RW * (wf[r, 0] - wf[r, 1]) / (2.0 * B)
                    pose[r, 0] = pose[r, 0] + dt * v * cs[r]
                    pose[r, 1] = pose[r, 1] + dt * v * sn[r]
                    pose[r, 2] = _wrap_s(pose[r, 2] + dt * om)
                    for c in range(3):
                        xs[k + 1, f, r, c] = pose[r, c]
                hs[k + 1] = hs[k] + math.hypot(pose[0, 0] - hx[k], pose[0, 1] - hy[k])
                hx[k + 1] = pose[0, 0]
                hy[k + 1] = pose[0, 1]
                hth[k + 1] = hth[k] + _wrap_s(pose[0, 2] - hth[k])


def simulate_numba(
    starts: np.ndarray,
    steps: int,
    ttc: str = "npi",
    dt: float = 0.01,
    obstacles: Sequence[tuple[float, float, float]] = (),
) -> dict[str, np.ndarray]:
    """``simulate`` with the same contract and outputs, as a Numba kernel (prange over
    formations; dense 361-point Mamdani, so it also checks the closed form used by ``simulate``)."""
    if not HAVE_NUMBA:
        raise RuntimeError("numba is not importable")
    if ttc not in GAINS:
        raise ValueError(f"ttc must be one of {sorted(GAINS)}, got {ttc!r}")
    starts = np.ascontiguousarray(starts, dtype=float)
    if starts.ndim != 3 or starts.shape[1:] != (3, 3):
        raise ValueError(f"starts must be (N, 3, 3), got {starts.shape}")
    n = starts.shape[0]
    obs = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    xs = np.empty((steps + 1, n, 3, 3))
    virt = np.full((steps + 1, n, 3, 2), np.nan)
    wheels = np.empty((steps, n, 3, 2))
    filt = np.empty((steps + 1, n, 3, 2))
    fz = (
        _set_array(OAC_SETS[0]),
        _set_array(OAC_SETS[1]),
        OAC_CONS,
        _set_array(VAC_SETS[0]),
        _set_array(VAC_SETS[1]),
        _set_array(VAC_SETS[2]),
        VAC_CONS,
        OUT_Y,
        OUT_MU,
        OUT_SUPPORT,
    )
    _numba_kernel(
        starts,
        steps,
        ttc == "pn",
        dt,
        obs,
        plan(np.arange(steps + 1) * dt),
        _gain_vector(ttc),
        np.array(Q_NOM),
        P_NOM,
        OMEGA_MAX,
        fz,
        xs,
        virt,
        wheels,
        filt,
    )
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


def _bench(fn: Callable[..., dict[str, np.ndarray]], label: str, starts: np.ndarray, steps: int) -> None:
    for ttc in ("npi", "pn"):
        t0 = time.perf_counter()
        fn(starts, steps, ttc=ttc)
        el = time.perf_counter() - t0
        rate = 3 * starts.shape[0] * steps / el
        n = starts.shape[0]
        print(f"{label} {ttc}: {n} formations x {steps} steps in {el:.2f} s = {rate:,.0f} robot-steps/s")


def main() -> None:
    runs = {}
    for obstacles, tag in (((), "no obstacles"), (SPEC_OBSTACLES, "obstacles, p/q nominal")):
        for ttc in ("npi", "pn"):
            out = simulate(SPEC_STARTS[None], 4000, ttc=ttc, obstacles=obstacles)
            runs[ttc, tag] = (out, obstacles)
            _print_metrics(f"{ttc} {tag}", metrics(out))

    if HAVE_NUMBA:
        for (ttc, tag), (out, obstacles) in runs.items():
            other = simulate_numba(SPEC_STARTS[None], 4000, ttc=ttc, obstacles=obstacles)
            gap = max(float(np.nanmax(np.abs(out[key] - other[key]))) for key in ("x", "virtual", "filtered"))
            print(f"numpy vs numba, {ttc} {tag}: max |difference| in x/virtual/filtered {gap:.1e}")

    n_form, steps = 10_000, 200
    rng = np.random.default_rng(0)
    starts = np.broadcast_to(SPEC_STARTS, (n_form, 3, 3)) + rng.uniform(-0.05, 0.05, (n_form, 3, 3))
    _bench(simulate, "numpy", starts, steps)
    if HAVE_NUMBA:
        simulate_numba(starts[:4], 3)  # compile
        _bench(simulate_numba, f"numba ({numba.get_num_threads()} threads)", starts, steps)


if __name__ == "__main__":
    main()
