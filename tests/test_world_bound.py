"""The world bound (``MAX_MAGNITUDE = 1e9`` in SI units): positions, lengths, speeds, rates and
times beyond it are a ``ParameterError`` naming the argument, so no distance, contact time or
sample time overflows to ``inf`` / NaN and passes for an answer; values inside it stay finite."""

from __future__ import annotations

import numpy as np
import pytest

import nonholo
from nonholo import Circle, FeedbackLinearization, Motion, Obstacle, ObstacleField, ParameterError, Unicycle

BIG = [1e154, 1e200, 1e308]


def _field() -> ObstacleField:
    return ObstacleField([Obstacle.circle(1.0, (3.0, 0.0))])


@pytest.mark.parametrize("big", BIG)
def test_obstacle_parameters_beyond_the_bound_are_refused(big: float) -> None:
    for make, field in [
        (lambda: Obstacle.circle(big), "radius"),
        (lambda: Obstacle.circle(1.0, (big, 0.0)), "position"),
        (lambda: Obstacle.box((big, 1.0)), "half_extents"),
        (lambda: Obstacle.polygon([[0.0, 0.0], [big, 0.0], [0.0, 1.0]]), "vertices"),
        (lambda: Obstacle.circle(1.0, motion=Motion.constant_velocity((0.0, 0.0), (big, big))), "velocity"),
    ]:
        with pytest.raises(ParameterError, match=field):
            make()


@pytest.mark.parametrize("big", BIG)
def test_queries_beyond_the_bound_are_refused(big: float) -> None:
    f = _field()
    for call, name in [
        (lambda: f.signed_distance(np.array([[big, big]])), "points"),
        (lambda: f.nearest(np.array([[0.0, big]])), "points"),
        (lambda: f.signed_distance(np.zeros((1, 2)), 0.0, t=big), "`t`"),
        (lambda: f.signed_distance(np.zeros((1, 2)), big), "radius"),
        (lambda: f.time_to_contact(np.zeros((1, 2)), np.array([[big, 0.0]]), horizon=1.0), "velocit"),
        (lambda: f.time_to_contact(np.zeros((1, 2)), np.zeros((1, 2)), horizon=big), "horizon"),
    ]:
        with pytest.raises(ParameterError, match=name):
            call()


def test_inside_the_bound_every_answer_is_finite() -> None:
    f = ObstacleField([Obstacle.circle(1.0, (9e8, -9e8)), Obstacle.box((2.0, 1.0), (-9e8, 9e8))])
    p = np.array([[1e9, 1e9], [-1e9, -1e9], [9e8, -9e8 + 3.0]])
    d, idx, point, normal = f.nearest(p)
    assert (
        np.all(np.isfinite(d))
        and np.all(idx >= 0)
        and np.all(np.isfinite(point))
        and np.all(np.isfinite(normal))
    )
    assert d[2] == pytest.approx(2.0)
    toi, hit = f.time_to_contact(np.array([[9e8 - 1e3, -9e8]]), np.array([[1e9, 0.0]]), horizon=1.0)
    assert np.isfinite(toi) and hit == 0


def test_time_and_reference_beyond_the_bound_are_refused() -> None:
    m = Unicycle()
    law = FeedbackLinearization(m)
    ref = Circle(radius=1.0, omega=0.5)
    with pytest.raises(ParameterError, match="dt"):
        nonholo.simulate(m, law, ref, np.zeros(3), dt=1e308, steps=5)
    with pytest.raises(ParameterError, match="dt"):
        nonholo.simulate(m, law, ref, np.zeros(3), dt=1e8, steps=11)
    sim = nonholo.BatchSim(m, law, ref, np.zeros(3), dt=5e8)
    sim.step(np.zeros((1, 2)))
    sim.step(np.zeros((1, 2)))  # t = 1e9: on the bound
    before = sim.states
    with pytest.raises(ParameterError, match="dt"):
        sim.step(np.zeros((1, 2)))  # t would be 1.5e9
    assert np.array_equal(sim.states, before) and sim.time == 1e9
    for kwargs, field in [
        ({"radius": 1e308, "omega": 1.0}, "radius"),
        ({"radius": 1.0, "omega": 1e308}, "omega"),
    ]:
        with pytest.raises(ParameterError, match=field):
            Circle(**kwargs)
    pos, vel, acc = Circle(radius=1e9, omega=1e9).sample(np.array([0.0, 1.0]))
    assert np.all(np.isfinite(pos)) and np.all(np.isfinite(vel)) and np.all(np.isfinite(acc))


@pytest.mark.parametrize("big", BIG)
def test_reference_parameters_beyond_the_bound_are_refused(big: float) -> None:
    pts = [[0.0, 0.0], [1.0, 1.0]]
    for make, field in [
        (lambda: nonholo.Diamond(big, 0.4), "`a`"),
        (lambda: nonholo.Diamond(1.0, big), "omega"),
        (lambda: nonholo.Diamond(1.0, 0.4, center=(big, 0.0)), "center"),
        (lambda: nonholo.Lemniscate(big, 0.3), "`a`"),
        (lambda: nonholo.Lemniscate(1.0, 0.3, center=(0.0, -big)), "center"),
        (lambda: nonholo.Spiral(big, 0.1, 0.2), "r0"),
        (lambda: nonholo.Spiral(1.0, big, 0.2), "`c`"),
        (lambda: nonholo.Spiral(1.0, 0.1, big), "omega"),
        (lambda: nonholo.Waypoints([[0.0, 0.0], [big, 1.0]], [0.0, 1.0]), "points"),
        (lambda: nonholo.Waypoints(pts, [0.0, big]), "times"),
    ]:
        with pytest.raises(ParameterError, match=field):
            make()


def test_waypoint_spacing_and_segment_speed_are_bounded() -> None:
    pts = [[0.0, 0.0], [1e3, 0.0], [1e3, 1e3]]
    for times in ([0.0, 1e-300, 1.0], [0.0, 1e-12, 1.0]):
        with pytest.raises(ParameterError, match="1e-9"):
            nonholo.Waypoints(pts, times)
    with pytest.raises(ParameterError, match="speed"):
        nonholo.Waypoints(pts, [0.0, 1e-8, 1.0])  # 1e11 m/s
    for smooth in (False, True):
        ref = nonholo.Waypoints([[0.0, 0.0], [1e9, 0.0], [1e9, 1e9]], [0.0, 1.0, 2.0], smooth=smooth)
        out = ref.sample(np.linspace(-1.0, 3.0, 41))
        assert all(np.all(np.isfinite(a)) for a in out)


def test_model_scales_beyond_the_bound_are_refused() -> None:
    for kwargs, field in [
        ({"wheel_radius": 1e-300}, "wheel_radius"),
        ({"wheel_radius": 1e300}, "wheel_radius"),
        ({"half_width": 1e-12}, "half_width"),
    ]:
        with pytest.raises(ParameterError, match=field):
            nonholo.DiffDrive(**kwargs)
    for kwargs, field in [
        ({"radius": 1e-300, "pendulum_offset": 0.0}, "radius"),
        ({"shell_mass": 1e-300}, "shell_mass"),
        ({"shell_inertia": 1e300}, "shell_inertia"),
        ({"pendulum_mass": 1e300}, "pendulum_mass"),
        ({"gravity": 1e300}, "gravity"),
    ]:
        with pytest.raises(ParameterError, match=field):
            nonholo.SphericalRobot(**kwargs)
    # At the edges of the bounds every step stays finite.
    m = nonholo.DiffDrive(wheel_radius=1e-9, half_width=1e9)
    assert np.all(np.isfinite(m.step(np.zeros(3), np.array([1e9, -1e9]), 1.0)))


def test_linear_mpc_errors_up_to_the_bound_are_solved_inside_the_box() -> None:
    """Issue 13: ``LinearMpc().solve([1e10, 0, 0])`` said "infeasible" (a box QP cannot be): the
    exact step now allows the rounding of the data's scale, so errors up to the world bound are
    solved exactly and inside the box; beyond it the error is refused."""
    m = nonholo.LinearMpc()
    lo, hi = np.array(m.to_dict()["u_min"]), np.array(m.to_dict()["u_max"])
    for e in (1e5, 1e7, 1e9, -1e9):
        for x in ([e, 0.0, 0.0], [0.0, e, 0.0], [e, -e, 1.0]):
            s = m.solve(x)
            u = np.array(s.u0)
            assert s.status == "solved" and s.polished, (x, s)
            assert np.all(lo <= u) and np.all(u <= hi), (x, u)
    for x in ([1e10, 0.0, 0.0], [0.0, 0.0, -1e300]):
        with pytest.raises(ParameterError, match="world bound"):
            m.solve(x)


def test_potential_parameters_beyond_the_bound_are_refused_naming_the_field() -> None:
    """A FIRAS ``rho0 = 1e300`` once passed and surfaced as "`reference` contains NaN"."""
    m = Unicycle()
    for potential, field in [
        ({"kind": "firas", "eta": 0.5, "rho0": 1e300, "rho_min": 0.05}, "rho0"),
        ({"kind": "firas", "eta": 1e300, "rho0": 0.5, "rho_min": 0.05}, "eta"),
        ({"kind": "firas", "eta": 0.5, "rho0": 0.5, "rho_min": 1e-300}, "rho_min"),
    ]:
        with pytest.raises(ParameterError, match=field):
            nonholo.FlApf(m, potential=potential)
