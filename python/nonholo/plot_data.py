"""What the figures draw, computed apart from drawing them: held (zero-order-hold) signals as
polylines decimated to what a figure can show, and y-limits that a start-up spike does not
flatten.

- :func:`staircase`: the vertices of a held signal ``u[k]`` over ``[t[k], t[k+1])``. Up to
  ``max_steps`` steps it is the exact staircase; beyond, the steps are grouped into buckets of
  equal count and each bucket keeps its first, smallest, largest and last value in time order,
  so every extreme (a saturation, a spike, a mode switch) stays visible while the polyline has at
  most ``4 · max_steps`` vertices. Matplotlib's ``Axes.stairs`` builds one patch and updates
  the data limits vertex by vertex, seconds per 40,000-step signal; a polyline of this size
  draws in milliseconds.
- :func:`robust_limits`: ``(lo, hi)`` covering the signal without its rare extreme samples
  (a quantile range, padded) when those would otherwise squash the rest, with how many samples
  fall outside, so a figure can say what it clipped.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["MAX_STEPS", "robust_limits", "staircase"]

#: Steps drawn exactly before a held signal is decimated (a 7-inch figure at 120 dpi is ~840
#: pixels wide: 2,000 buckets is under half a pixel each).
MAX_STEPS = 2000


def staircase(
    edges: ArrayLike, values: ArrayLike, max_steps: int = MAX_STEPS
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Polyline ``(x, y)`` of the held signal ``values[k]`` over ``[edges[k], edges[k+1])``.

    ``edges`` has one more entry than ``values``. With more than ``max_steps`` steps, buckets of
    ``ceil(n / max_steps)`` consecutive steps each contribute their first, minimum, maximum and
    last value (the minimum and maximum at their own step's start time, in time order), and the
    bucket ends at its last step's right edge. NaN values stay NaN (gaps).
    """
    t = np.asarray(edges, dtype=np.float64)
    u = np.asarray(values, dtype=np.float64)
    n = len(u)
    if t.shape != (n + 1,):
        raise ValueError(f"staircase: expected {n + 1} edges for {n} values, got {t.shape}")
    if max_steps < 1:
        raise ValueError("staircase: max_steps must be >= 1")
    if n == 0:
        return np.empty(0), np.empty(0)
    if n <= max_steps:
        return np.repeat(t, 2)[1:-1], np.repeat(u, 2)
    m = -(-n // max_steps)
    buckets = -(-n // m)
    pad = buckets * m - n
    # Pad with each signal's last value: it repeats inside the last bucket and changes nothing.
    grid = np.concatenate([u, np.full(pad, u[-1])]).reshape(buckets, m)
    filled = np.where(np.isnan(grid), np.inf, grid)
    lo = np.argmin(filled, axis=1)
    hi = np.argmax(np.where(np.isnan(grid), -np.inf, grid), axis=1)
    first_mid, second_mid = np.minimum(lo, hi), np.maximum(lo, hi)
    base = np.arange(buckets) * m
    last = np.minimum(base + m, n) - 1
    idx = np.column_stack([base, base + first_mid, base + second_mid, last])
    idx = np.minimum(idx, n - 1)
    y = u[idx]
    x = t[idx].copy()
    x[:, 3] = t[last + 1]  # the bucket holds its last value up to its right edge
    return x.ravel(), y.ravel()


def robust_limits(
    values: ArrayLike, *, quantile: float = 0.005, ratio: float = 4.0, pad: float = 0.08
) -> tuple[tuple[float, float] | None, int]:
    """Y-limits that keep the bulk of ``values`` readable, and how many finite samples they clip.

    The full range is kept (``None``: let the axes autoscale; 0 clipped) unless it is more than
    ``ratio`` times the range between the ``quantile`` and ``1 − quantile`` quantiles — a rare
    spike, such as a start-up torque. Then the quantile range, padded by ``pad`` of its width on
    each side, is returned with the number of samples outside it.
    """
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None, 0
    lo, hi = float(v.min()), float(v.max())
    qlo, qhi = (float(q) for q in np.quantile(v, [quantile, 1.0 - quantile]))
    core = qhi - qlo
    if core <= 0.0 or hi - lo <= ratio * core:
        return None, 0
    a, b = qlo - pad * core, qhi + pad * core
    return (a, b), int(np.count_nonzero((v < a) | (v > b)))
