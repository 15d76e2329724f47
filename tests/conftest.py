"""Shared fixtures and helpers of the nonholo test suite."""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import nonholo

settings.register_profile(
    "default", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("ci", max_examples=30, deadline=None, derandomize=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "default"))


MODELS = {
    "unicycle": lambda: nonholo.Unicycle(),
    "unicycle_bounded": lambda: nonholo.Unicycle(v_min=-0.5, v_max=1.0, omega_max=2.0),
    "diffdrive": lambda: nonholo.DiffDrive(),
}


@pytest.fixture(params=sorted(MODELS))
def model(request: pytest.FixtureRequest) -> Any:
    """Each model kind."""
    return MODELS[request.param]()


REFERENCES = {
    "circle": lambda: nonholo.Circle(2.0, 0.5, center=(1.0, -1.0), phase=0.3),
    "diamond": lambda: nonholo.Diamond(3.0, 0.4, center=(1.0, 0.0)),
    "diamond_cs": lambda: nonholo.Diamond(3.0, 0.4, timing="constant_speed"),
    "spiral": lambda: nonholo.Spiral(1.0, 0.15, 0.2, center=(0.0, 1.0)),
    "lemniscate": lambda: nonholo.Lemniscate(2.0, 0.3),
    "waypoints": lambda: nonholo.Waypoints([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0]], [0.0, 1.0, 2.0]),
    "waypoints_smooth": lambda: nonholo.Waypoints(
        np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0], [4.0, 4.0]]),
        np.array([0.0, 1.0, 2.5, 4.0]),
        smooth=True,
    ),
}


@pytest.fixture(params=sorted(REFERENCES))
def reference(request: pytest.FixtureRequest) -> Any:
    """Each reference kind."""
    return REFERENCES[request.param]()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def random_states(rng: np.random.Generator, n: int) -> np.ndarray:
    """``(n, 3)`` poses in a 10 m box with any heading."""
    xy = rng.uniform(-5.0, 5.0, size=(n, 2))
    th = rng.uniform(-np.pi, np.pi, size=(n, 1))
    return np.ascontiguousarray(np.hstack([xy, th]))


def random_inputs(rng: np.random.Generator, n: int) -> np.ndarray:
    """``(n, 2)`` inputs ``[v, omega]``."""
    return np.ascontiguousarray(np.column_stack([rng.uniform(-2, 2, n), rng.uniform(-3, 3, n)]))


@contextmanager
def raises_exactly(cls: type[BaseException], *words: str) -> Iterator[pytest.ExceptionInfo[Any]]:
    """Like ``pytest.raises`` but the type must be exactly ``cls`` and the message must contain
    every word in ``words`` (case-sensitive, as plain text)."""
    with pytest.raises(BaseException) as info:
        yield info
    assert type(info.value) is cls, f"expected {cls.__name__}, got {type(info.value).__name__}: {info.value}"
    msg = str(info.value)
    for w in words:
        assert re.search(re.escape(w), msg), f"{w!r} not in message {msg!r}"
