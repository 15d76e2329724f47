"""What the figures draw: held signals as decimated staircases and spike-proof y-limits."""

from __future__ import annotations

import numpy as np
import pytest

from nonholo.plot_data import robust_limits, staircase


def _held_value(x: np.ndarray, y: np.ndarray, edges: np.ndarray, values: np.ndarray) -> None:
    """Every vertex lies on the held signal: at time x the signal is values[k] on [t_k, t_k+1)
    (a vertex at an edge may carry either neighbouring step's value)."""
    for xi, yi in zip(x, y):
        k = np.searchsorted(edges, xi, side="right") - 1
        candidates = {values[min(k, len(values) - 1)]}
        if k > 0 and xi == edges[k]:
            candidates.add(values[k - 1])
        assert yi in candidates


def test_a_short_signal_is_the_exact_staircase() -> None:
    t = np.array([0.0, 0.1, 0.2, 0.3])
    u = np.array([1.0, -2.0, 3.0])
    x, y = staircase(t, u)
    assert x.tolist() == [0.0, 0.1, 0.1, 0.2, 0.2, 0.3]
    assert y.tolist() == [1.0, 1.0, -2.0, -2.0, 3.0, 3.0]


@pytest.mark.parametrize("n", [2001, 40_000, 123_457])
def test_a_long_signal_keeps_every_extreme_within_its_bound(n: int) -> None:
    g = np.random.default_rng(n)
    t = np.cumsum(np.r_[0.0, g.uniform(0.5, 1.5, n)]) * 1e-3
    u = np.sin(np.linspace(0, 40, n)) + 0.01 * g.standard_normal(n)
    spikes = g.choice(n, 7, replace=False)
    u[spikes] = g.uniform(5, 10, 7) * g.choice([-1, 1], 7)
    x, y = staircase(t, u, max_steps=1000)
    assert len(x) == len(y) <= 4 * 1000
    assert np.all(np.diff(x) >= 0.0), "time order"
    assert x[0] == t[0] and x[-1] == t[-1]
    # every spike (and the global extremes) survives, at its own step's time
    for k in spikes:
        assert np.any((y == u[k]) & (x == t[k]))
    assert y.max() == u.max() and y.min() == u.min()
    _held_value(x, y, t, u)


def test_nan_gaps_stay_and_bad_shapes_are_refused() -> None:
    t = np.arange(5001) * 0.01
    u = np.ones(5000)
    u[100:200] = np.nan
    u[3000] = 4.0
    _, y = staircase(t, u, max_steps=500)
    assert np.isnan(y).any() and np.nanmax(y) == 4.0
    with pytest.raises(ValueError, match="edges"):
        staircase(np.arange(3.0), np.arange(3.0))
    with pytest.raises(ValueError, match="max_steps"):
        staircase(np.arange(4.0), np.arange(3.0), max_steps=0)
    assert [a.size for a in staircase(np.zeros(1), np.zeros(0))] == [0, 0]


def test_robust_limits_clip_a_start_up_spike_only() -> None:
    t = np.linspace(0, 80, 16_001)
    u = np.sin(t)
    assert robust_limits(u) == (None, 0)  # no spike: autoscale
    spiky = u.copy()
    spiky[:20] = -23.6  # the t = 0 torque of the spherical runs
    limits, clipped = robust_limits(spiky)
    assert limits is not None and limits[0] < -0.99 and limits[1] > 0.99
    assert limits[0] > -2.0 and clipped == 20
    assert robust_limits([np.nan, np.inf]) == (None, 0)
