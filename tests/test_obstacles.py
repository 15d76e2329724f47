"""Obstacles: shapes × motions, ObstacleField queries against analytic and NumPy brute-force
answers, batch == loop bit for bit, validation, time to contact, moving poses."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import nonholo
from conftest import assert_releases_the_gil, raises_exactly
from nonholo import Motion, Obstacle, ObstacleField, ParameterError, ShapeError, UnsupportedError

TRIANGLE = [[0.0, 0.0], [2.0, 0.0], [0.5, 1.5]]
HEXAGON = [[math.cos(a), 0.8 * math.sin(a)] for a in np.linspace(0.0, 2.0 * np.pi, 7)[:-1]]


def mixed_obstacles() -> list[Obstacle]:
    """Every shape, static and moving, some overlapping."""
    return [
        Obstacle.circle(1.0, (3.0, 0.0)),
        Obstacle.circle(0.6, (3.8, 0.5)),  # overlaps the first
        Obstacle.box((1.0, 0.5), (0.0, 4.0), angle=0.3),
        Obstacle.polygon(TRIANGLE, (-4.0, 0.0), angle=-0.7),
        Obstacle.polygon(HEXAGON),
        Obstacle.capsule(1.2, 0.3, (0.5, -3.0), angle=0.5),
        Obstacle.box((0.3, 0.3), motion=Motion.constant_velocity((-2.0, -2.0), (0.5, 0.25))),
        Obstacle.circle(0.4, motion=Motion.circular((0.0, 0.0), 5.0, 0.3, phase=1.0)),
        Obstacle.capsule(0.5, 0.2, angle=1.0, motion=Motion.sinusoid((2.0, 2.0), (1.0, -0.5), 2.0)),
        Obstacle.polygon(
            TRIANGLE,
            motion=Motion.waypoints([0.0, 2.0, 5.0], [[-6.0, 3.0], [-5.0, 4.0], [-4.0, 2.0]], looping=True),
        ),
        Obstacle.circle(
            0.3,
            motion=Motion.along_reference(
                nonholo.Diamond(10.0, 2.0 * np.pi / 80.0),
                time_offset=40.0,
                time_scale=-1.0,
                offset=(0.2, 0.2),
            ),
        ),
    ]


@pytest.fixture
def field() -> ObstacleField:
    return ObstacleField(mixed_obstacles())


def points_in_box(rng: np.random.Generator, n: int, half: float = 7.0) -> np.ndarray:
    return rng.uniform(-half, half, size=(n, 2))


# ---- NumPy references ----


def rot(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def to_local(p: np.ndarray, center: Any, angle: float) -> np.ndarray:
    """World points ``(N, 2)`` into a frame at ``center`` rotated by ``angle``."""
    return (p - np.asarray(center)) @ rot(angle)  # row-vector form of R(angle)ᵀ (p - c)


def sd_circle(p: np.ndarray, center: Any, radius: float) -> np.ndarray:
    return np.hypot(*(p - np.asarray(center)).T) - radius


def sd_box(p: np.ndarray, center: Any, half: Any, angle: float) -> np.ndarray:
    q = np.abs(to_local(p, center, angle)) - np.asarray(half)
    outside = np.hypot(*np.maximum(q, 0.0).T)
    inside = np.minimum(q.max(axis=1), 0.0)
    return outside + inside


def sd_capsule(p: np.ndarray, center: Any, half_length: float, radius: float, angle: float) -> np.ndarray:
    q = to_local(p, center, angle)
    on_axis = np.column_stack([np.clip(q[:, 0], -half_length, half_length), np.zeros(len(q))])
    return np.hypot(*(q - on_axis).T) - radius


def sd_polygon(p: np.ndarray, vertices: Any) -> np.ndarray:
    """Brute force: distance to every edge, inside when left of every edge (any orientation)."""
    v = np.asarray(vertices, dtype=np.float64)
    a, b = v, np.roll(v, -1, axis=0)
    ab = b - a  # (K, 2)
    ap = p[:, None, :] - a[None, :, :]  # (N, K, 2)
    s = np.clip((ap * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
    d = np.hypot(*(ap - s[..., None] * ab).transpose(2, 0, 1)).min(axis=1)
    cross = ab[None, :, 0] * ap[..., 1] - ab[None, :, 1] * ap[..., 0]
    area2 = np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1])
    inside = np.all(np.sign(area2) * cross > 0.0, axis=1)
    return np.where(inside, -d, d)


def world_polygon(vertices: Any, position: Any, angle: float) -> np.ndarray:
    return np.asarray(vertices) @ rot(angle).T + np.asarray(position)


# ---- construction, properties, repr ----


def test_constructors_and_properties() -> None:
    c = Obstacle.circle(0.5, (1.0, 2.0))
    assert (c.kind, c.angle, c.motion, c.is_static) == ("circle", 0.0, None, True)
    assert c.bounding_radius == 0.5
    np.testing.assert_array_equal(c.pose(), [1.0, 2.0, 0.0])
    np.testing.assert_array_equal(c.velocity(3.0), [0.0, 0.0])
    b = Obstacle.box((1.0, 0.5), [0.0, 0.0], 0.3)
    assert (b.kind, b.angle) == ("box", 0.3)
    assert b.bounding_radius == pytest.approx(math.hypot(1.0, 0.5))
    p = Obstacle.polygon(np.array(TRIANGLE))
    assert p.kind == "polygon" and p.pose().tolist() == [0.0, 0.0, 0.0]
    k = Obstacle.capsule(1.0, 0.25, (0.0, 1.0), angle=4.0)
    assert k.kind == "capsule" and k.bounding_radius == 1.25
    assert k.angle == pytest.approx(4.0 - 2.0 * np.pi)  # wrapped to (-π, π]
    m = Motion.circular((0.0, 0.0), 2.0, 0.5)
    moving = Obstacle.circle(0.3, motion=m)
    assert moving.motion == m and not moving.is_static and moving.motion is not None
    assert moving.motion.kind == "circular"
    assert Obstacle.circle(1.0).pose().tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(AttributeError):
        c.kind = "box"  # type: ignore[misc]
    assert Obstacle.__doc__ and "convex" in Obstacle.__doc__
    assert Motion.__doc__ and "time_scale" in Motion.__doc__


def test_polygon_is_stored_counter_clockwise() -> None:
    cw = Obstacle.polygon([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]])
    ccw = Obstacle.polygon([[1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    assert cw == ccw
    assert (
        repr(cw) == "Obstacle.polygon([[1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]], "
        "position=(0.0, 0.0), angle=0.0)"
    )


def test_repr_evaluates_back(field: ObstacleField) -> None:
    ns = vars(nonholo)
    for o in field.obstacles:
        again = eval(repr(o), ns)
        assert again == o and repr(again) == repr(o)
        if o.motion is not None:
            assert eval(repr(o.motion), ns) == o.motion
    assert repr(Obstacle.circle(1.0, (3.0, 0.0))) == "Obstacle.circle(1.0, position=(3.0, 0.0))"
    assert (
        repr(Motion.constant_velocity((1, 2), (0.5, 0.0), t0=3.0))
        == "Motion.constant_velocity(origin=(1.0, 2.0), velocity=(0.5, 0.0), t0=3.0)"
    )
    small = ObstacleField(field.obstacles[:2])
    assert eval(repr(small), ns).obstacles == small.obstacles
    assert repr(field) == "<ObstacleField: 11 obstacles (4 circle, 2 box, 3 polygon, 2 capsule; 5 moving)>"
    assert len(field) == 11 and field.has_moving and not small.has_moving
    assert field.obstacles == mixed_obstacles()


def test_motion_equality() -> None:
    assert Motion.sinusoid((0, 0), (1, 0), 2.0) == Motion.sinusoid((0.0, 0.0), (1.0, 0.0), 2.0)
    assert Motion.sinusoid((0, 0), (1, 0), 2.0) != Motion.sinusoid((0, 0), (1, 0), 2.0, phase=0.1)
    assert Obstacle.circle(1.0, (0, 0)) != Obstacle.circle(1.0, (0, 1))
    d = nonholo.Diamond(3.0, 0.5)
    assert Motion.along_reference(d) == Motion.along_reference(nonholo.Diamond(3.0, 0.5))
    assert Motion.along_reference(d) != Motion.along_reference(d, time_scale=-1.0)


# ---- signed distance against analytic and brute-force answers ----


@pytest.mark.parametrize("radius", [0.0, 0.35])
def test_signed_distance_of_each_shape(rng: np.random.Generator, radius: float) -> None:
    p = points_in_box(rng, 4000, 4.0)
    cases = [
        (Obstacle.circle(1.3, (0.5, -0.2)), sd_circle(p, (0.5, -0.2), 1.3)),
        (Obstacle.box((1.5, 0.4), (-0.3, 0.6), angle=0.9), sd_box(p, (-0.3, 0.6), (1.5, 0.4), 0.9)),
        (Obstacle.box((0.7, 1.1), (0.2, 0.1)), sd_box(p, (0.2, 0.1), (0.7, 1.1), 0.0)),
        (
            Obstacle.capsule(1.0, 0.5, (0.3, 0.3), angle=-0.4),
            sd_capsule(p, (0.3, 0.3), 1.0, 0.5, -0.4),
        ),
        (Obstacle.capsule(0.0, 0.8, (1.0, 1.0)), sd_circle(p, (1.0, 1.0), 0.8)),
        (
            Obstacle.polygon(TRIANGLE, (-0.5, -0.5), angle=0.6),
            sd_polygon(p, world_polygon(TRIANGLE, (-0.5, -0.5), 0.6)),
        ),
        (Obstacle.polygon(HEXAGON[::-1], angle=2.0), sd_polygon(p, world_polygon(HEXAGON, (0, 0), 2.0))),
    ]
    for obstacle, expected in cases:
        got = ObstacleField([obstacle]).signed_distance(p, radius)
        assert got.shape == (len(p),) and got.dtype == np.float64
        np.testing.assert_allclose(got, expected - radius, rtol=0.0, atol=1e-12, err_msg=repr(obstacle))
        assert (got < -radius).any() and (got > 0).any()  # inside and outside points both covered


def test_field_signed_distance_is_the_min_over_obstacles(rng: np.random.Generator) -> None:
    obstacles = mixed_obstacles()
    field = ObstacleField(obstacles)
    p = points_in_box(rng, 3000)
    for t in [0.0, 1.7, 12.5]:
        each = np.array([ObstacleField([o]).signed_distance(p, 0.2, t) for o in obstacles])
        # The broad phase may break a near-tie differently from the brute force (last-bit
        # differences between its ranking distance and the contact distance).
        np.testing.assert_allclose(field.signed_distance(p, 0.2, t), each.min(axis=0), rtol=0, atol=1e-12)
        d, idx, _, _ = field.nearest(p, 0.2, t)
        np.testing.assert_allclose(d, each.min(axis=0), rtol=0, atol=1e-12)
        np.testing.assert_array_equal(each[idx, np.arange(len(p))], d)


def test_nearest_point_and_normal(field: ObstacleField, rng: np.random.Generator) -> None:
    p = points_in_box(rng, 2000)
    r, t = 0.25, 3.0
    d, idx, point, normal = field.nearest(p, r, t)
    assert d.shape == (2000,) and idx.dtype == np.int64 and point.shape == normal.shape == (2000, 2)
    np.testing.assert_allclose(np.hypot(*normal.T), 1.0, atol=1e-12)
    # p = boundary point + (signed distance + r) · outward normal, inside and outside.
    np.testing.assert_allclose(point + (d + r)[:, None] * normal, p, atol=1e-9)
    # The boundary point is on obstacle idx's boundary: just outside it along the normal, the
    # distance is the offset (probed 1e-9 off the boundary; exact points: see the regression tests below).
    eps = 1e-9
    off = np.array(
        [
            ObstacleField([field.obstacles[i]]).signed_distance(q + eps * n, 0.0, t)
            for i, q, n in zip(idx, point, normal)
        ]
    )
    np.testing.assert_allclose(off, eps, rtol=0, atol=1e-12)
    # The normal is the gradient of the signed distance (away from the medial axis).
    h = np.array([1e-6, 0.0])
    grad = np.column_stack(
        [
            (field.signed_distance(p + h, r, t) - field.signed_distance(p - h, r, t)) / 2e-6,
            (field.signed_distance(p + h[::-1], r, t) - field.signed_distance(p - h[::-1], r, t)) / 2e-6,
        ]
    )
    smooth = np.abs(np.hypot(*grad.T) - 1.0) < 1e-4
    assert smooth.mean() > 0.95
    np.testing.assert_allclose(grad[smooth], normal[smooth], atol=1e-4)


def test_single_point_gives_scalars(field: ObstacleField) -> None:
    d = field.signed_distance([0.0, -6.0], 0.1, 2.0)
    assert isinstance(d, float)
    dist, i, point, normal = field.nearest(np.array([0.0, -6.0]), 0.1, 2.0)
    assert isinstance(dist, float) and isinstance(i, int) and dist == d
    assert point.shape == normal.shape == (2,)
    toi, j = field.time_to_contact([0.0, -6.0], [0.0, 1.0], horizon=20.0)
    assert isinstance(toi, float) and isinstance(j, int)
    assert field.signed_distance(np.zeros((0, 2))).shape == (0,)
    assert [a.shape for a in field.nearest(np.zeros((0, 2)))] == [(0,), (0,), (0, 2), (0, 2)]


def test_empty_field() -> None:
    empty = ObstacleField([])
    assert len(empty) == 0 and not empty.has_moving and repr(empty) == "ObstacleField([])"
    assert empty.signed_distance([1.0, 2.0]) == math.inf
    d, i, point, normal = empty.nearest(np.zeros((3, 2)))
    assert np.all(d == np.inf) and np.all(i == -1) and np.isnan(point).all() and np.isnan(normal).all()
    toi, j = empty.time_to_contact(np.zeros((2, 2)), np.ones((2, 2)), horizon=1.0)
    assert np.all(toi == np.inf) and np.all(j == -1)
    assert empty.within([0.0, 0.0], max_distance=100.0) == []
    assert empty.poses(1.0).shape == (0, 3) and empty.velocities().shape == (0, 2)


@given(
    st.tuples(st.floats(-8, 8), st.floats(-8, 8)),
    st.tuples(st.floats(-8, 8), st.floats(-8, 8)),
    st.floats(0.0, 20.0),
)
def test_signed_distance_is_1_lipschitz(p: tuple[float, float], q: tuple[float, float], t: float) -> None:
    # Shifted off the exact centres and vertices that hypothesis favours (degenerate points are
    # covered by the regression tests below).
    shift = (1e-3 * math.pi, 1e-3 * math.e)
    p, q = (p[0] + shift[0], p[1] + shift[1]), (q[0] + shift[0], q[1] + shift[1])
    field = ObstacleField(mixed_obstacles())
    dp, dq = field.signed_distance(p, 0.1, t), field.signed_distance(q, 0.1, t)
    assert abs(dp - dq) <= math.dist(p, q) + 1e-12


# ---- regressions: degenerate points (fixed in the core's exact narrow phase) ----


def test_circle_centre_has_distance_minus_radius() -> None:
    field = ObstacleField([Obstacle.circle(1.0, (3.0, 0.0))])
    assert field.signed_distance([3.0, 0.0]) == -1.0
    assert field.within([3.0, 0.0], max_distance=0.0) == [0]


def test_polygon_projection_at_degenerate_points() -> None:
    field = ObstacleField([Obstacle.polygon(TRIANGLE, (-4.0, 0.0), angle=-0.7)])
    _, _, point, _ = field.nearest(np.array([[-3.81729569, -2.56538324], [0.0, 0.0], [-3.0, 2.0]]))
    np.testing.assert_allclose(field.signed_distance(point), 0.0, atol=1e-12)
    hexagon = ObstacleField([Obstacle.polygon(HEXAGON)])
    assert hexagon.signed_distance([0.0, 0.0]) == pytest.approx(-0.8 * math.sin(np.pi / 3))


def test_time_to_contact_at_rest_inside_a_box() -> None:
    field = ObstacleField([Obstacle.box((0.5, 1.0), (5.0, 0.0))])
    assert field.time_to_contact([5.2, 0.1], [0.0, 0.0], 0.25, horizon=1.0) == (0.0, 0)


# ---- batch == loop, bit for bit ----


def test_batch_equals_loop_bit_for_bit(field: ObstacleField, rng: np.random.Generator) -> None:
    n = 3000  # above the threshold at which batches are split across threads
    p = points_in_box(rng, n)
    v = rng.uniform(-2.0, 2.0, size=(n, 2))
    r, t = 0.3, 4.25
    sd = field.signed_distance(p, r, t)
    np.testing.assert_array_equal(sd, [field.signed_distance(q, r, t) for q in p])
    d, idx, point, normal = field.nearest(p, r, t)
    single = [field.nearest(q, r, t) for q in p]
    np.testing.assert_array_equal(d, [s[0] for s in single])
    np.testing.assert_array_equal(idx, [s[1] for s in single])
    np.testing.assert_array_equal(point, [s[2] for s in single])
    np.testing.assert_array_equal(normal, [s[3] for s in single])
    toi, hit = field.time_to_contact(p, v, r, t, horizon=3.0)
    single_ttc = [field.time_to_contact(q, w, r, t, horizon=3.0) for q, w in zip(p, v)]
    np.testing.assert_array_equal(toi, [s[0] for s in single_ttc])
    np.testing.assert_array_equal(hit, [s[1] for s in single_ttc])
    assert np.isfinite(toi).any() and np.isinf(toi).any()
    # Any split of the batch, any memory layout, lists: the same bits.
    np.testing.assert_array_equal(
        np.concatenate([field.signed_distance(p[:700], r, t), field.signed_distance(p[700:], r, t)]), sd
    )
    strided = np.asfortranarray(p)
    np.testing.assert_array_equal(field.signed_distance(strided, r, t), sd)
    np.testing.assert_array_equal(field.signed_distance(p[:50].tolist(), r, t), sd[:50])


def test_batch_releases_the_gil(field: ObstacleField) -> None:
    """While a large batch query runs in a thread, this thread keeps running Python code (the
    batch grows until the call lasts long enough to observe)."""
    rng = np.random.default_rng(0)
    batches = [rng.uniform(-8, 8, size=(n, 2)) for n in (1_500_000, 4_000_000)]
    assert_releases_the_gil(lambda p: field.signed_distance(p, 0.1, 1.0), batches)


# ---- within ----


def test_within_matches_brute_force(field: ObstacleField, rng: np.random.Generator) -> None:
    singles = [ObstacleField([o]) for o in field.obstacles]
    for q in points_in_box(rng, 200):
        for r, t, md in [(0.0, 0.0, 1.0), (0.3, 2.5, 2.5), (0.2, 7.0, -0.1)]:
            expected = [i for i, f in enumerate(singles) if f.signed_distance(q, r, t) <= md]
            assert field.within(q, r, t, max_distance=md) == expected
    assert field.within((3.5, 0.3), max_distance=0.0) == [0, 1]  # inside both overlapping circles


# ---- time to contact ----


def circle_circle_toi(
    p: np.ndarray, v: np.ndarray, c: np.ndarray, vc: np.ndarray, rsum: float, horizon: float
) -> float:
    """First s in [0, horizon] with |p + v s - (c + vc s)| = rsum (0 if already touching)."""
    w, u = p - c, v - vc
    cc = w @ w - rsum * rsum
    if cc <= 0.0:
        return 0.0
    a, b = u @ u, 2.0 * (w @ u)
    disc = b * b - 4.0 * a * cc
    if a == 0.0 or disc < 0.0:
        return math.inf
    s = (-b - math.sqrt(disc)) / (2.0 * a)
    return s if 0.0 <= s <= horizon else math.inf


def test_time_to_contact_circle_circle(rng: np.random.Generator) -> None:
    n, horizon, r = 400, 5.0, 0.3
    c, vc, big = np.array([1.0, -0.5]), np.array([-0.4, 0.2]), 1.2
    t0, t = 1.0, 3.0
    moving = ObstacleField([Obstacle.circle(big, motion=Motion.constant_velocity(c, vc, t0=t0))])
    static = ObstacleField([Obstacle.circle(big, c)])
    p = points_in_box(rng, n, 6.0)
    v = rng.uniform(-3.0, 3.0, size=(n, 2))
    toi, idx = static.time_to_contact(p, v, r, horizon=horizon)
    expected = np.array([circle_circle_toi(p[i], v[i], c, np.zeros(2), big + r, horizon) for i in range(n)])
    np.testing.assert_array_equal(np.isinf(toi), np.isinf(expected))
    np.testing.assert_allclose(toi[np.isfinite(toi)], expected[np.isfinite(expected)], rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(idx, np.where(np.isinf(expected), -1, 0))
    assert 0 < np.isfinite(expected).sum() < n and (expected == 0.0).any()
    # Moving obstacle, queried at t: it is at c + vc (t - t0) and keeps velocity vc.
    toi_m, _ = moving.time_to_contact(p, v, r, t, horizon=horizon)
    cm = c + vc * (t - t0)
    expected_m = np.array([circle_circle_toi(p[i], v[i], cm, vc, big + r, horizon) for i in range(n)])
    np.testing.assert_array_equal(np.isinf(toi_m), np.isinf(expected_m))
    np.testing.assert_allclose(
        toi_m[np.isfinite(toi_m)], expected_m[np.isfinite(expected_m)], rtol=1e-9, atol=1e-9
    )


def test_time_to_contact_box_and_nearest_hit() -> None:
    field = ObstacleField([Obstacle.box((0.5, 1.0), (5.0, 0.0)), Obstacle.circle(0.5, (9.0, 0.0))])
    toi, i = field.time_to_contact([0.0, 0.0], [2.0, 0.0], 0.25, horizon=10.0)
    assert i == 0 and toi == pytest.approx((4.5 - 0.25) / 2.0, abs=1e-9)
    toi, i = field.time_to_contact([0.0, 0.0], [2.0, 0.0], 0.25, horizon=1.0)
    assert (toi, i) == (math.inf, -1)
    toi, i = field.time_to_contact([0.0, 3.0], [2.0, -0.0], 0.25, horizon=10.0)  # passes above the box
    assert (toi, i) == (math.inf, -1)
    assert field.time_to_contact([5.2, 0.1], [1.0, 0.0], horizon=1.0) == (0.0, 0)  # inside
    with pytest.raises(TypeError):  # horizon is keyword-only, so an old positional call cannot misfire
        field.time_to_contact([0.0, 0.0], [1.0, 0.0], 0.25, 0.0, 10.0)  # type: ignore[call-arg]


# ---- moving obstacles ----


def test_poses_and_velocities_match_the_motion_definitions() -> None:
    diamond = nonholo.Diamond(10.0, 2.0 * np.pi / 80.0)
    field = ObstacleField(
        [
            Obstacle.circle(1.0, (1.0, 2.0)),
            Obstacle.box(
                (0.5, 0.5), angle=0.4, motion=Motion.constant_velocity((1.0, 2.0), (0.4, -0.3), t0=12.0)
            ),
            Obstacle.circle(
                0.3,
                motion=Motion.along_reference(diamond, time_offset=40.0, time_scale=-1.0, offset=(0.2, 0.2)),
            ),
            Obstacle.circle(0.3, motion=Motion.circular((1.0, 0.0), 2.0, 0.5, phase=0.3)),
            Obstacle.circle(0.3, motion=Motion.sinusoid((0.0, 1.0), (0.5, -0.2), 2.0, phase=0.1)),
            Obstacle.circle(
                0.3, motion=Motion.waypoints([1.0, 2.0, 4.0], [[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
            ),
            Obstacle.circle(
                0.3,
                motion=Motion.waypoints([0.0, 1.0, 2.0], [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], looping=True),
            ),
        ]
    )
    # spec spherical.md §6: the diamond's obstacle starts at r(40) + (0.2, 0.2) = (-9.8, 0.2).
    np.testing.assert_allclose(field.poses(0.0)[2, :2], [-9.8, 0.2], atol=1e-12)
    for t in [0.0, 0.75, 3.0, 14.0, 17.25, 33.0, 39.5]:
        poses, vel = field.poses(t), field.velocities(t)
        assert poses.shape == (7, 3) and vel.shape == (7, 2)
        np.testing.assert_array_equal(poses[0], [1.0, 2.0, 0.0])
        np.testing.assert_allclose(
            poses[1], [1.0 + 0.4 * (t - 12.0), 2.0 - 0.3 * (t - 12.0), 0.4], rtol=0, atol=1e-14
        )
        np.testing.assert_array_equal(vel[1], [0.4, -0.3])
        pos, v, _ = diamond.sample(40.0 - t)
        np.testing.assert_array_equal(poses[2, :2], pos + np.array([0.2, 0.2]))
        np.testing.assert_array_equal(vel[2], -v)
        ph = 0.5 * t + 0.3
        np.testing.assert_allclose(poses[3, :2], [1.0 + 2.0 * math.cos(ph), 2.0 * math.sin(ph)], atol=1e-14)
        np.testing.assert_allclose(vel[3], [-1.0 * math.sin(ph), 1.0 * math.cos(ph)], atol=1e-14)
        s = math.sin(2.0 * t + 0.1)
        np.testing.assert_allclose(poses[4, :2], [0.5 * s, 1.0 - 0.2 * s], atol=1e-14)
        np.testing.assert_allclose(vel[4], np.array([0.5, -0.2]) * 2.0 * math.cos(2.0 * t + 0.1), atol=1e-14)
        # Each obstacle's own pose/velocity agree with the field's.
        for i, o in enumerate(field.obstacles):
            np.testing.assert_array_equal(o.pose(t), poses[i])
            np.testing.assert_array_equal(o.velocity(t), vel[i])
    # Waypoints: hold before and after, linear between; looping repeats.
    wp = [field.poses(t)[5, :2].tolist() for t in [0.0, 1.5, 3.0, 9.0]]
    assert wp == [[0.0, 0.0], [0.5, 0.0], [1.0, 1.0], [1.0, 2.0]]
    np.testing.assert_array_equal(field.velocities(3.0)[5], [0.0, 1.0])
    np.testing.assert_allclose(field.poses(5.5)[6], field.poses(1.5)[6], atol=1e-15)


def test_queries_see_moving_obstacles_where_they_are(rng: np.random.Generator) -> None:
    motion = Motion.sinusoid((1.0, -1.0), (2.0, 1.0), 0.7, phase=0.2)
    moving = ObstacleField([Obstacle.capsule(0.8, 0.3, angle=0.6, motion=motion)])
    p = points_in_box(rng, 500, 4.0)
    for t in [0.0, 1.1, 6.3]:
        x, y, a = moving.poses(t)[0]
        frozen = ObstacleField([Obstacle.capsule(0.8, 0.3, (x, y), angle=a)])
        np.testing.assert_array_equal(moving.signed_distance(p, 0.1, t), frozen.signed_distance(p, 0.1))
        np.testing.assert_allclose(
            moving.signed_distance(p, 0.1, t), sd_capsule(p, (x, y), 0.8, 0.3, a) - 0.1, atol=1e-12
        )


# ---- errors ----


def _field() -> ObstacleField:
    return ObstacleField([Obstacle.circle(1.0, (3.0, 0.0))])


PARAMETER_ERRORS = [
    # shapes
    (lambda: Obstacle.polygon([[0.0, 0.0], [1.0, 0.0]]), "vertices", "at least 3"),
    (lambda: Obstacle.polygon(np.zeros((0, 2))), "vertices", "at least 3"),
    (lambda: Obstacle.polygon([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]), "vertices", "collinear"),
    (lambda: Obstacle.polygon([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]]), "vertices", "collinear"),
    (
        lambda: Obstacle.polygon([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]),
        "vertices",
        "self-intersecting",
    ),
    (lambda: Obstacle.polygon([[0, 0], [2, 0], [1, 0.5], [2, 2], [0, 2]]), "vertices", "not convex"),
    (lambda: Obstacle.polygon([[0.0, 0.0], [1.0, np.nan], [0.0, 1.0]]), "vertices", "NaN"),
    (lambda: Obstacle.polygon([[0.0, 0.0], [1.0, np.inf], [0.0, 1.0]]), "vertices", "NaN"),
    (lambda: Obstacle.circle(0.0), "radius", "> 0"),
    (lambda: Obstacle.circle(-1.0, (0.0, 0.0)), "radius", "> 0"),
    (lambda: Obstacle.circle(np.nan), "radius", "NaN"),
    (lambda: Obstacle.circle(np.inf), "radius", "NaN"),
    (lambda: Obstacle.box((1.0, 0.0)), "half_extents", "> 0"),
    (lambda: Obstacle.box((-1.0, 1.0)), "half_extents", "> 0"),
    (lambda: Obstacle.box((1.0, np.nan)), "half_extents", "NaN"),
    (lambda: Obstacle.capsule(-0.1, 1.0), "half_length", ">= 0"),
    (lambda: Obstacle.capsule(1.0, 0.0), "radius", "> 0"),
    (lambda: Obstacle.capsule(1.0, -0.5), "radius", "> 0"),
    (lambda: Obstacle.capsule(np.nan, 0.5), "half_length", "NaN"),
    (lambda: Obstacle.circle(1.0, (0.0, np.inf)), "position", "NaN"),
    (lambda: Obstacle.box((1.0, 1.0), angle=np.nan), "angle", "NaN"),
    (lambda: Obstacle.capsule(1.0, 1.0, angle=-np.inf), "angle", "NaN"),
    (lambda: Obstacle.circle(1.0, (0, 0), motion=Motion.circular((0, 0), 1.0, 1.0)), "position", "not both"),
    # motions
    (lambda: Motion.waypoints([0.0, 2.0, 1.0], [[0, 0], [1, 0], [2, 0]]), "times", "increasing"),
    (lambda: Motion.waypoints([0.0, 1.0, 1.0], [[0, 0], [1, 0], [2, 0]]), "times", "increasing"),
    (lambda: Motion.waypoints([0.0], [[0.0, 0.0]]), "times", "at least 2"),
    (lambda: Motion.waypoints([0.0, np.nan], [[0, 0], [1, 0]]), "times", "NaN"),
    (lambda: Motion.waypoints([0.0, 1.0], [[0, 0], [1, np.inf]]), "positions", "NaN"),
    (lambda: Motion.constant_velocity((0.0, 0.0), (np.nan, 0.0)), "velocity", "NaN"),
    (lambda: Motion.constant_velocity((np.inf, 0.0), (1.0, 0.0)), "origin", "NaN"),
    (lambda: Motion.constant_velocity((0.0, 0.0), (1.0, 0.0), t0=np.inf), "t0", "NaN"),
    (lambda: Motion.circular((0.0, 0.0), 0.0, 1.0), "radius", "> 0"),
    (lambda: Motion.circular((0.0, 0.0), -2.0, 1.0), "radius", "> 0"),
    (lambda: Motion.circular((0.0, 0.0), 1.0, np.nan), "omega", "NaN"),
    (lambda: Motion.circular((0.0, np.nan), 1.0, 1.0), "center", "NaN"),
    (lambda: Motion.sinusoid((0.0, 0.0), (np.nan, 1.0), 1.0), "amplitude", "NaN"),
    (lambda: Motion.sinusoid((0.0, 0.0), (1.0, 1.0), 1.0, phase=np.inf), "phase", "NaN"),
    (lambda: Motion.along_reference(nonholo.Circle(1.0, 1.0), time_scale=np.nan), "time_scale", "NaN"),
    (lambda: Motion.along_reference(nonholo.Circle(1.0, 1.0), time_offset=np.inf), "time_offset", "NaN"),
    (lambda: Motion.along_reference(nonholo.Circle(1.0, 1.0), offset=(0.0, np.nan)), "offset", "NaN"),
    # queries
    (lambda: _field().signed_distance([[0.0, 0.0], [np.nan, 0.0]]), "points[1]", "NaN"),
    (lambda: _field().signed_distance([np.inf, 0.0]), "points", "NaN"),
    (lambda: _field().signed_distance([0.0, 0.0], radius=-0.1), "radius", ">= 0"),
    (lambda: _field().signed_distance([0.0, 0.0], radius=np.nan), "radius", "finite"),
    (lambda: _field().signed_distance([0.0, 0.0], t=np.nan), "t", "finite"),
    (lambda: _field().nearest(np.full((3, 2), np.inf)), "points[0]", "NaN"),
    (lambda: _field().nearest([0.0, 0.0], radius=-1.0), "radius", ">= 0"),
    (lambda: _field().within([0.0, np.nan], max_distance=1.0), "point", "NaN"),
    (lambda: _field().within([0.0, 0.0], max_distance=np.nan), "max_distance", "finite"),
    (lambda: _field().within([0.0, 0.0], -1.0, max_distance=1.0), "radius", ">= 0"),
    (lambda: _field().time_to_contact([0.0, 0.0], [1.0, 0.0], horizon=-1.0), "horizon", ">= 0"),
    (lambda: _field().time_to_contact([0.0, 0.0], [1.0, 0.0], horizon=np.inf), "horizon", "finite"),
    (lambda: _field().time_to_contact([[0.0, 0.0]], [[np.nan, 0.0]], horizon=1.0), "velocities[0]", "NaN"),
    (lambda: _field().poses(np.nan), "t", "finite"),
    (lambda: _field().velocities(np.inf), "t", "finite"),
    (lambda: Obstacle.circle(1.0).pose(np.nan), "t", "finite"),
]


@pytest.mark.parametrize(("make", "field_name", "why"), PARAMETER_ERRORS)
def test_bad_parameters_name_the_field(make: Any, field_name: str, why: str) -> None:
    with raises_exactly(ParameterError, f"`{field_name}`", why):
        make()


SHAPE_ERRORS = [
    (lambda: Obstacle.polygon(np.zeros((3, 3))), "vertices", "(K, 2)"),
    (lambda: Obstacle.polygon(np.zeros(6)), "vertices", "(6,)"),
    (lambda: Obstacle.polygon(np.array([[0, 0], [1, 0], [0, 1]], dtype=bool)), "vertices", "bool"),
    (lambda: Obstacle.box((1.0, 1.0, 1.0)), "half_extents", "(3,)"),
    (lambda: Obstacle.circle(1.0, [[0.0, 0.0]]), "position", "(1, 2)"),
    (lambda: Motion.waypoints([0.0, 1.0, 2.0], [[0, 0], [1, 0]]), "times", "(2,)"),
    (lambda: Motion.waypoints([0.0, 1.0], [0.0, 1.0]), "positions", "(K, 2)"),
    (lambda: _field().signed_distance(np.zeros(3)), "points", "(3,)"),
    (lambda: _field().signed_distance(np.zeros((4, 3))), "points", "(4, 3)"),
    (lambda: _field().signed_distance(np.zeros((2, 2, 2))), "points", "(2, 2, 2)"),
    (lambda: _field().signed_distance(np.zeros((4, 2), dtype=np.complex64)), "points", "complex64"),
    (lambda: _field().nearest(np.zeros((4, 2), dtype=bool)), "points", "bool"),
    (lambda: _field().signed_distance("points"), "points", "str"),
    (lambda: _field().within(np.zeros((2, 2)), max_distance=1.0), "point", "(2, 2)"),
    (
        lambda: _field().time_to_contact(np.zeros((3, 2)), np.zeros((2, 2)), horizon=1.0),
        "velocities",
        "(3, 2)",
    ),
    (lambda: _field().time_to_contact(np.zeros((1, 2)), np.zeros(2), horizon=1.0), "velocities", "(1, 2)"),
]


@pytest.mark.parametrize(("make", "name", "detail"), SHAPE_ERRORS)
def test_bad_shapes_and_dtypes(make: Any, name: str, detail: str) -> None:
    with raises_exactly(ShapeError, f"`{name}`", detail):
        make()


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: ObstacleField([Obstacle.circle(1.0), 1]), "obstacles[1]"),
        (lambda: ObstacleField(5), "obstacles"),
        (lambda: Obstacle.circle(1.0, motion="fast"), "motion"),
        (lambda: Motion.along_reference(nonholo.Unicycle()), "reference"),
    ],
)
def test_wrong_object_kinds_are_unsupported(make: Any, name: str) -> None:
    with raises_exactly(UnsupportedError, f"`{name}`", "must be"):
        make()


def test_objects_are_unchanged_after_a_failed_call(field: ObstacleField, rng: np.random.Generator) -> None:
    p = points_in_box(rng, 100)
    before = (repr(field), field.signed_distance(p, 0.2, 1.0), field.poses(1.0), field.obstacles)
    bad_points = p.copy()
    bad_points[50] = np.nan
    for call in [
        lambda: field.signed_distance(bad_points, 0.2, 1.0),
        lambda: field.nearest(p, -0.2, 1.0),
        lambda: field.time_to_contact(p, np.zeros((99, 2)), horizon=1.0),
        lambda: field.within(p[0], t=np.inf, max_distance=1.0),
        lambda: field.poses(np.nan),
    ]:
        with pytest.raises((ParameterError, ShapeError)):
            call()
    assert repr(field) == before[0]
    np.testing.assert_array_equal(field.signed_distance(p, 0.2, 1.0), before[1])
    np.testing.assert_array_equal(field.poses(1.0), before[2])
    assert field.obstacles == before[3]
    # A failed construction leaves nothing behind and the inputs untouched.
    verts = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
    with pytest.raises(ParameterError):
        Obstacle.polygon(verts)
    np.testing.assert_array_equal(verts, [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
