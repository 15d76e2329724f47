"""The exception hierarchy, and that the native module raises exactly its classes."""

from __future__ import annotations

import numpy as np
import pytest

import nonholo
import nonholo.errors as errors
from conftest import raises_exactly
from nonholo import NonholoError, ParameterError, ShapeError, SolverError, UnsupportedError


def test_hierarchy() -> None:
    assert issubclass(NonholoError, Exception)
    for cls, builtin in [
        (ShapeError, ValueError),
        (ParameterError, ValueError),
        (UnsupportedError, TypeError),
        (SolverError, RuntimeError),
    ]:
        assert issubclass(cls, NonholoError)
        assert issubclass(cls, builtin)
    assert not issubclass(ShapeError, ParameterError)
    assert not issubclass(UnsupportedError, ValueError)


def test_package_reexports_the_same_classes() -> None:
    for name in errors.__all__:
        assert getattr(nonholo, name) is getattr(errors, name)
        assert getattr(nonholo, name).__module__ == "nonholo.errors"


def test_native_raises_the_python_classes() -> None:
    m = nonholo.Unicycle()
    with pytest.raises(ShapeError) as info:
        m.step(np.zeros(4), np.zeros(2), 0.1)
    assert type(info.value) is errors.ShapeError
    assert isinstance(info.value, ValueError)
    with pytest.raises(ValueError):  # catchable as the builtin
        m.step(np.zeros(3), np.zeros(2), -0.1)
    with pytest.raises(TypeError):
        nonholo.FeedbackLinearization("not a model")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: nonholo.Unicycle(omega_max=0.0), "omega_max"),
        (lambda: nonholo.Unicycle(v_min=1.0, v_max=0.0), "v_min"),
        (lambda: nonholo.Unicycle(v_max=float("nan")), "v_max"),
        (lambda: nonholo.DiffDrive(wheel_radius=0.0), "wheel_radius"),
        (lambda: nonholo.DiffDrive(half_width=float("inf")), "half_width"),
        (lambda: nonholo.DiffDrive(wheel_speed_max=-1.0), "wheel_speed_max"),
        (lambda: nonholo.Circle(0.0, 1.0), "radius"),
        (lambda: nonholo.Circle(1.0, float("nan")), "omega"),
        (lambda: nonholo.Circle(1.0, 1.0, phase=float("inf")), "phase"),
        (lambda: nonholo.Circle(1.0, 1.0, center=(0.0, float("nan"))), "center"),
        (lambda: nonholo.Diamond(-1.0, 1.0), "a"),
        (lambda: nonholo.Diamond(1.0, 0.0), "omega"),
        (lambda: nonholo.Diamond(1.0, 1.0, timing="zigzag"), "timing"),
        (lambda: nonholo.Spiral(-1.0, 0.1, 0.2), "r0"),
        (lambda: nonholo.Spiral(0.0, 0.0, 0.2), "c"),
        (lambda: nonholo.Lemniscate(0.0, 1.0), "a"),
        (lambda: nonholo.Waypoints([[0.0, 0.0]], [0.0]), "points"),
        (lambda: nonholo.Waypoints([[0.0, 0.0], [1.0, 1.0]], [1.0, 1.0]), "times"),
        (lambda: nonholo.FeedbackLinearization(nonholo.Unicycle(), lookahead=0.0), "lookahead"),
        (lambda: nonholo.FeedbackLinearization(nonholo.Unicycle(), gains=(1.0, -1.0)), "gains"),
        (lambda: nonholo.PidHeading(nonholo.Unicycle(), kp=-1.0), "kp"),
        (lambda: nonholo.PidHeading(nonholo.Unicycle(), ki=float("nan")), "ki"),
        (lambda: nonholo.PidHeading(nonholo.Unicycle(), i_max=0.0), "i_max"),
        (lambda: nonholo.PidHeading(nonholo.Unicycle(), speed=float("inf")), "speed"),
        (lambda: nonholo.Unicycle().step(np.zeros(3), np.zeros(2), 0.1, integrator="midpoint"), "integrator"),
    ],
)
def test_bad_parameters_name_the_field(make: object, field: str) -> None:
    with raises_exactly(ParameterError, f"`{field}`"):
        make()  # type: ignore[operator]


@pytest.mark.parametrize(
    "make",
    [
        lambda: nonholo.FeedbackLinearization(nonholo.Circle(1.0, 1.0)),  # type: ignore[arg-type]
        lambda: nonholo.PidHeading(None),  # type: ignore[arg-type]
        lambda: nonholo.simulate(
            nonholo.Unicycle(),
            "ctrl",
            nonholo.Circle(1.0, 1.0),
            np.zeros(3),
            steps=1,  # type: ignore[arg-type]
        ),
        lambda: nonholo.FeedbackLinearization(nonholo.Unicycle()).control(
            np.zeros(3),
            0.0,
            nonholo.Unicycle(),  # type: ignore[arg-type]
        ),
    ],
)
def test_wrong_object_kinds_are_unsupported(make: object) -> None:
    with pytest.raises(UnsupportedError) as info:
        make()  # type: ignore[operator]
    assert isinstance(info.value, TypeError)
    assert "must be" in str(info.value)


def test_errors_are_not_panics() -> None:
    # Inputs that would overflow, allocate absurdly or be unreadable get typed errors.
    m = nonholo.Unicycle()
    with raises_exactly(ParameterError, "world bound"):  # beyond it a step could overflow
        m.step(np.array([1e308, 0.0, 0.0]), np.array([1e308, 0.0]), 10.0)
    ctrl = nonholo.FeedbackLinearization(m)
    with raises_exactly(ParameterError, "too large"):
        nonholo.simulate(m, ctrl, nonholo.Circle(1.0, 1.0), np.zeros((1000, 3)), steps=10**9)
    with raises_exactly(ShapeError, "x"):
        m.step(object(), np.zeros(2), 0.1)  # type: ignore[arg-type]
    with raises_exactly(ShapeError, "x"):
        m.step([[0.0, 1.0], [2.0]], np.zeros(2), 0.1)
