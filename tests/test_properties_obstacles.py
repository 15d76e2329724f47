"""Property tests (issue 13) of obstacles, motions and obstacle fields: any shape, motion and query
gives a typed error or a finite answer (``inf`` distance / contact time and ``-1`` index only
where documented: an empty field, no contact), never a mutated input."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from _properties import REFUSED, check_call, check_dtype_rule, converted_arrays, edge_floats, float_arrays
from nonholo import Circle, Motion, NonholoError, Obstacle, ObstacleField


@st.composite
def motions(draw: st.DrawFn) -> Motion | None:
    f = edge_floats()
    kind = draw(st.sampled_from(["none", "cv", "wp", "circular", "sinusoid", "along"]))
    try:
        if kind == "cv":
            return Motion.constant_velocity((draw(f), draw(f)), (draw(f), draw(f)), draw(f))
        if kind == "wp":
            times = draw(float_arrays((3,), f))
            return Motion.waypoints(times, draw(float_arrays((3, 2), f)), looping=draw(st.booleans()))
        if kind == "circular":
            return Motion.circular((draw(f), draw(f)), draw(f), draw(f), draw(f))
        if kind == "sinusoid":
            return Motion.sinusoid((draw(f), draw(f)), (draw(f), draw(f)), draw(f), draw(f))
        if kind == "along":
            return Motion.along_reference(Circle(1.0, 0.5), draw(f), draw(f), (draw(f), draw(f)))
    except NonholoError:
        return None
    return None


@st.composite
def obstacles(draw: st.DrawFn) -> Obstacle | None:
    f = edge_floats()
    kind = draw(st.sampled_from(["circle", "box", "polygon", "capsule"]))
    motion = draw(motions())
    pos = (draw(f), draw(f))
    try:
        if kind == "circle":
            return Obstacle.circle(draw(f), pos, motion=motion)
        if kind == "box":
            return Obstacle.box((draw(f), draw(f)), pos, draw(f), motion=motion)
        if kind == "polygon":
            return Obstacle.polygon(
                draw(float_arrays((draw(st.integers(0, 6)), 2), f)), pos, draw(f), motion=motion
            )
        return Obstacle.capsule(draw(f), draw(f), pos, draw(f), motion=motion)
    except NonholoError:
        return None


@settings(deadline=None)
@given(ob=obstacles(), t=edge_floats())
def test_obstacles_are_typed_or_answer_finitely(ob: Obstacle | None, t: float) -> None:
    if ob is None:
        return
    assert Obstacle.from_dict(ob.to_dict()) == ob
    check_call(ob.pose, t)
    check_call(ob.velocity, t)
    assert np.isfinite(ob.bounding_radius)


FIELD_ALLOW_EMPTY = ("<array>",)


@settings(deadline=None)
@given(
    obs=st.lists(obstacles(), max_size=4),
    points=float_arrays((2,)),
    velocities=float_arrays((2,)),
    radius=edge_floats(0.0, 1.0),
    t=edge_floats(),
    horizon=edge_floats(0.0, 10.0),
)
def test_field_queries_are_typed_or_finite(
    obs: list[Obstacle | None],
    points: np.ndarray,
    velocities: np.ndarray,
    radius: float,
    t: float,
    horizon: float,
) -> None:
    field = ObstacleField([o for o in obs if o is not None])
    assert ObstacleField.from_list(field.to_list()).to_list() == field.to_list()
    empty = len(field) == 0
    # Documented sentinels: an empty field is at distance inf (index -1, NaN point and normal);
    # no contact within the horizon is toi = inf, index -1.
    d = check_call(field.signed_distance, points, radius, t, check_finite=not empty)
    if d is not REFUSED and empty:
        assert np.all(np.asarray(d) == np.inf)
    near = check_call(field.nearest, points, radius, t, check_finite=not empty)
    if near is not REFUSED and empty:
        assert np.all(np.asarray(near[1]) == -1)
    toi = check_call(
        field.time_to_contact, points, velocities, radius, t, horizon=horizon, check_finite=False
    )
    if toi is not REFUSED:
        tt, idx = np.asarray(toi[0]), np.asarray(toi[1])
        assert np.all((idx == -1) == (tt == np.inf)) and not np.any(np.isnan(tt))
        assert np.all(tt[idx >= 0] >= 0.0) and np.all(tt[idx >= 0] <= horizon + 1e-9 * max(1.0, abs(horizon)))
    check_call(field.poses, t)
    check_call(field.velocities, t)
    if points.shape == (2,):
        w = check_call(field.within, points, radius, t, max_distance=horizon, check_finite=False)
        if w is not REFUSED:
            assert all(0 <= i < len(field) for i in w)


@settings(deadline=None)
@given(arr=converted_arrays((3, 2)))
def test_query_points_follow_the_dtype_rule(arr: np.ndarray) -> None:
    field = ObstacleField([Obstacle.circle(0.5, (1.0, 0.0)), Obstacle.box((0.3, 0.2), (-1.0, 1.0), 0.3)])
    check_dtype_rule(field.signed_distance, arr)
    check_dtype_rule(field.nearest, arr)
    check_dtype_rule(Obstacle.polygon, arr)


@settings(deadline=None)
@given(
    items=st.lists(
        st.dictionaries(
            st.sampled_from(["shape", "motion", "kind", "radius"]),
            st.one_of(
                st.none(),
                st.integers(-3, 3),
                st.floats(allow_nan=True),
                st.text(max_size=5),
                st.fixed_dictionaries({"kind": st.sampled_from(["circle", "box", "static", "hexagon"])}),
            ),
        ),
        max_size=3,
    )
)
def test_field_from_list_of_junk_is_typed(items: list[dict]) -> None:
    check_call(ObstacleField.from_list, items)
