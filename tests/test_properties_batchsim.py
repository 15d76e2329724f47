"""Property tests (issue 13) of ``BatchSim``: rollouts, ``reset`` / ``step`` / ``states``, any
size, seed, noise and action give a typed error or finite states; huge sizes are refused before
anything is allocated."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from _properties import (
    REFUSED,
    check_call,
    check_dtype_rule,
    converted_arrays,
    edge_floats,
    edge_sizes,
    float_arrays,
    refused,
)
from nonholo import BatchSim, Circle, FeedbackLinearization, FlApf, Obstacle, ObstacleField, Unicycle

MODEL = Unicycle(v_min=-1.0, v_max=1.0, omega_max=2.0)
REF = Circle(1.0, 0.5)
X0 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0], [-1.0, 0.2, 3.0]])
FIELD = ObstacleField([Obstacle.circle(0.2, (0.0, -1.0))])


def _sim(obstacles: bool = False) -> BatchSim:
    if obstacles:
        return BatchSim(MODEL, FlApf(MODEL), REF, X0, obstacles=FIELD, robot_radius=0.1)
    return BatchSim(MODEL, FeedbackLinearization(MODEL), REF, X0)


@settings(deadline=None)
@given(steps=edge_sizes(-2, 8), stride=edge_sizes(-1, 4), obstacles=st.booleans())
def test_rollout_sizes_are_refused_before_allocating_or_run(steps: int, stride: int, obstacles: bool) -> None:
    assume(steps < 2**63 and stride < 2**63)  # beyond int64: the test below
    assume(stride <= 1 or steps <= 20)  # a large stride records little: long legal work
    sim = _sim(obstacles)
    out = check_call(sim.rollout, steps, stride, check_finite=False)
    if out is REFUSED:
        assert sim.time == 0.0, "a refused rollout advanced the batch"
        return
    assert 0 <= steps <= 20 and stride >= 1
    assert np.all(np.isfinite(out.x)) and sim.time == pytest.approx(steps * sim.dt)


@settings(deadline=None)
@given(
    seed=st.one_of(st.none(), st.integers(0, 2**64 - 1)),
    noise=st.one_of(st.none(), float_arrays((3,), edge_floats(0.0, 1.0))),
    states=st.one_of(st.none(), float_arrays((3, 3))),
    actions=float_arrays((3, 2)),
    max_steps=st.one_of(st.none(), edge_sizes(-1, 3)),
)
def test_reset_and_step_are_typed_or_finite(
    seed: int | None,
    noise: np.ndarray | None,
    states: np.ndarray | None,
    actions: np.ndarray,
    max_steps: int | None,
) -> None:
    sim = _sim(obstacles=True)
    if max_steps is None or -(2**63) <= max_steps < 2**63:
        try:
            sim.max_steps = max_steps
        except Exception as e:
            from nonholo import NonholoError

            assert isinstance(e, NonholoError), repr(e)
    out = check_call(sim.reset, seed, states=states, noise=noise, allow=("clearance",))
    if out is not REFUSED:
        assert out[0].shape == (3, 3)
    start = sim.states
    stepped = check_call(sim.step, actions, allow=("clearance",))
    if stepped is REFUSED:
        assert np.array_equal(sim.states, start), "a refused step changed the states"
    else:
        obs, info = stepped
        assert obs.shape == (3, 3) and set(info) >= {"terminated", "truncated"}
    check_call(setattr, sim, "states", actions if actions.shape[-1:] == (3,) else start)


@settings(deadline=None)
@given(arr=converted_arrays((3, 2)))
def test_actions_follow_the_dtype_rule(arr: np.ndarray) -> None:
    def step(a: np.ndarray) -> np.ndarray:
        sim = _sim()
        sim.reset()
        return sim.step(a)[0]

    check_dtype_rule(step, arr)


@settings(deadline=None)
@given(x0=float_arrays((3,)), shifts=st.one_of(st.none(), float_arrays((3,))))
def test_construction_is_typed_or_rolls_out_finitely(x0: np.ndarray, shifts: np.ndarray | None) -> None:
    sim = check_call(
        BatchSim, MODEL, FeedbackLinearization(MODEL), REF, x0, shifts=shifts, check_finite=False
    )
    if sim is not REFUSED:
        tr = check_call(sim.rollout, 3, check_finite=False)
        if tr is not REFUSED:
            assert np.all(np.isfinite(tr.x))


_INT64_SIZES = {
    "rollout_steps": lambda: _sim().rollout(2**63),
    "reset_seed_negative": lambda: _sim().reset(seed=-1),
    "reset_seed_2_64": lambda: _sim().reset(seed=2**64),
    "max_steps_2_64": lambda: setattr(_sim(), "max_steps", 2**64),
}


@pytest.mark.parametrize("case", sorted(_INT64_SIZES))
def test_sizes_beyond_the_integer_types_are_parameter_errors(case: str) -> None:
    assert refused(_INT64_SIZES[case])
