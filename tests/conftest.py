"""Shared fixtures and helpers of the nonholo test suite."""

from __future__ import annotations

import os
import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import nonholo

settings.register_profile(
    "default", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
# The README's test command (scripts/test-all.sh, .ci/run) loads "ci": derandomized, so a fresh
# clone tries the same examples every run and a pass there is a pass anywhere.
settings.register_profile(
    "ci", max_examples=30, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
# The long run of the property suites (docs/testing.md): HYPOTHESIS_PROFILE=long.
settings.register_profile(
    "long",
    max_examples=5000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    print_blob=True,
)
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


def assert_releases_the_gil(call: Any, sizes: Sequence[Any]) -> None:
    """Runs ``call(size)`` in a thread for each of ``sizes`` in turn until one call lasts over
    50 ms (fast machines finish small work sooner), while this thread keeps stamping the clock;
    then checks this thread ran Python in the middle 60 % of that call: impossible if the call
    held the GIL, and robust to a loaded machine (only a 60 % starvation would fail it)."""
    import threading
    import time

    took: list[float] = []
    for size in sizes:
        done = threading.Event()
        took, started = [], []

        def work(
            size: Any = size,
            done: threading.Event = done,
            took: list[float] = took,
            started: list[float] = started,
        ) -> None:
            t0 = time.perf_counter()
            started.append(t0)
            call(size)
            took.append(time.perf_counter() - t0)
            done.set()

        worker = threading.Thread(target=work)
        stamps = [time.perf_counter()]
        worker.start()
        while not done.is_set():
            stamps.append(time.perf_counter())
        worker.join()
        assert took, "the call did not finish"
        if took[0] > 0.05:
            break
    # Holding the GIL would freeze this loop for the whole call.
    assert took[0] > 0.05, f"even the largest work took only {took[0]:.3f} s"
    lo, hi = started[0] + 0.2 * took[0], started[0] + 0.8 * took[0]
    assert any(lo <= s <= hi for s in stamps), "this thread did not run during the call"
