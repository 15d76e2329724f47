"""Seeded random scenes of the safety campaign, and the certificate that a safe path exists.

A scene is a plain dict (JSON data): a robot disc of radius ``robot_radius`` starts at ``start``
(``[x, y, theta]``) on a timed reference through three waypoints to ``goal`` and meets the
``obstacles`` (the scenario format's ``[[obstacles]]`` tables). Scene ``index`` of ``seed`` draws
from its own NumPy stream, ``SeedSequence(seed, spawn_key=(index,))`` (the ``index``-th child of
``SeedSequence(seed).spawn``), so it never depends on how many scenes are drawn. The family is
``FAMILIES[index % 4]``:

- ``static``: two to five circles, oriented boxes and convex polygons near the path;
- ``moving_known``: one to three moving obstacles (constant velocity, sinusoid, circle, a turning
  waypoint path) timed to cross the path about when the reference passes, plus zero to two static
  ones; the controllers that predict motion are given it (``motion = "known"``);
- ``moving_unknown``: the same draw, but the motion is not given (``motion = "unknown"``): the
  NMPC predicts from observed positions only (``prediction = constant_velocity``);
- ``narrow``: a passage between two boxes or two discs across the path, the gap wider than the
  robot's diameter by 0.15-0.6 m, plus at most one static obstacle elsewhere.

``safe_path(scene)`` is a conservative certificate: a holonomic disc of radius ``robot_radius +
SAFE_MARGIN`` moving at most ``PLAN_SPEED`` (half the unicycle's speed limit) on a 5 cm grid can go
from the start to the goal without touching an obstacle and stay clear until the scene's end
(a space-time reachability search for moving obstacles). ``True`` means a safe path exists;
``False`` means none was found (the scene may still be passable).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError

__all__ = [
    "FAMILIES",
    "GOAL_TOLERANCE",
    "GRID",
    "PLAN_SPEED",
    "ROBOT_RADIUS",
    "SAFE_MARGIN",
    "generate_scene",
    "generate_scenes",
    "safe_path",
    "scene_rng",
]

FAMILIES = ("static", "moving_known", "moving_unknown", "narrow")
ROBOT_RADIUS = 0.2  # m: the robot disc of every scene (the NMPC's and the safety filter's default)
GOAL_TOLERANCE = 0.2  # m: the goal is reached when the robot's centre is this close
SAFE_MARGIN = 0.05  # m: the clearance the certificate keeps beyond the robot disc
PLAN_SPEED = 0.5  # m/s: the certificate's speed (grid step per time step, 8-connected)
GRID = 0.05  # m: the certificate's grid
_REGION = 2.0  # m: the certificate's region is the path's bounding box grown by this
_MAX_SEED = 2**63 - 1


def _check(seed: int, index: int) -> None:
    for name, value in (("seed", seed), ("index", index)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ParameterError(f"{name}: expected an integer, got {type(value).__name__}")
        if not 0 <= int(value) <= _MAX_SEED:
            raise ParameterError(f"{name}: must be between 0 and 2^63 - 1, got {value}")


def scene_rng(seed: int, index: int) -> np.random.Generator:
    """The stream of scene ``index``: ``SeedSequence(seed, spawn_key=(index,))``."""
    _check(seed, index)
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(index),)))


# --- the reference path -----------------------------------------------------------------------


def _spline(
    points: NDArray[np.float64], times: NDArray[np.float64], t: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Positions of the natural cubic spline through ``points`` at ``times`` (the scenario's
    ``waypoints`` reference with ``smooth = true``), at rest at the ends outside them."""
    import nonholo

    pos, _, _ = nonholo.Waypoints(points, times, smooth=True).sample(np.clip(t, times[0], times[-1]))
    return np.asarray(pos, dtype=np.float64)


def _frame(points: NDArray[np.float64], times: NDArray[np.float64], t: float) -> tuple[Any, Any]:
    """Position and unit tangent of the path at time ``t``."""
    import nonholo

    pos, vel, _ = nonholo.Waypoints(points, times, smooth=True).sample(np.array([t]))
    v = np.asarray(vel[0], dtype=np.float64)
    return np.asarray(pos[0], dtype=np.float64), v / max(float(np.hypot(*v)), 1e-12)


# --- shapes -----------------------------------------------------------------------------------


def _hull(points: NDArray[np.float64]) -> list[list[float]]:
    """Counter-clockwise convex hull (monotone chain), collinear points dropped."""
    pts = sorted({(float(x), float(y)) for x, y in points})

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-9:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-9:
            upper.pop()
        upper.append(p)
    return [[x, y] for x, y in lower[:-1] + upper[:-1]]


def _shape(rng: np.random.Generator, kinds: tuple[str, ...] = ("circle", "box", "polygon")) -> dict[str, Any]:
    kind = kinds[int(rng.integers(len(kinds)))]
    if kind == "circle":
        return {"kind": "circle", "radius": float(rng.uniform(0.2, 0.5))}
    if kind == "box":
        return {"kind": "box", "half_extents": [float(v) for v in rng.uniform(0.15, 0.45, 2)]}
    size = rng.uniform(0.25, 0.5)
    while True:
        angles = np.sort(rng.uniform(-math.pi, math.pi, int(rng.integers(3, 7))))
        radii = size * rng.uniform(0.6, 1.0, angles.size)
        hull = _hull(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))
        area = 0.5 * abs(sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(hull, hull[1:] + hull[:1])))
        if len(hull) >= 3 and area > 0.05:
            return {"kind": "polygon", "vertices": hull}


def _bound(shape: dict[str, Any]) -> float:
    """Radius of a disc about the obstacle's origin that holds the shape."""
    if shape["kind"] == "circle":
        return float(shape["radius"])
    if shape["kind"] == "box":
        return float(np.hypot(*shape["half_extents"]))
    return float(max(np.hypot(x, y) for x, y in shape["vertices"]))


# --- obstacles --------------------------------------------------------------------------------


def _static_near_path(
    rng: np.random.Generator, points: Any, times: Any, start: Any, goal: Any, spread: float = 0.7
) -> dict[str, Any] | None:
    """A static obstacle within ``spread`` of the path, away from the start and the goal."""
    for _ in range(20):
        shape = _shape(rng)
        t = rng.uniform(0.15, 0.9) * times[-1]
        p, tangent = _frame(points, times, t)
        normal = np.array([-tangent[1], tangent[0]])
        pos = p + normal * rng.uniform(-spread, spread)
        clear = _bound(shape) + ROBOT_RADIUS + 0.3
        if np.hypot(*(pos - start[:2])) > clear and np.hypot(*(pos - goal)) > clear:
            motion = {
                "kind": "static",
                "position": [float(v) for v in pos],
                "angle": float(rng.uniform(-math.pi, math.pi)),
            }
            return {"shape": shape, "motion": motion}
    return None


def _moving(
    rng: np.random.Generator, points: Any, times: Any, start: Any
) -> tuple[dict[str, Any], float] | None:
    """A moving obstacle crossing the path about when the reference passes; ``(obstacle, speed)``."""
    for _ in range(20):
        shape = _shape(rng, ("circle", "box"))
        t_star = rng.uniform(0.25, 0.85) * times[-1]
        p_star, tangent = _frame(points, times, t_star)
        t_c = max(0.5, t_star + rng.uniform(-1.5, 1.5))  # when it crosses the path
        speed = rng.uniform(0.15, 0.5)
        normal = np.array([-tangent[1], tangent[0]]) * rng.choice([-1.0, 1.0])
        turn = rng.uniform(-0.6, 0.6)
        d = np.array(
            [
                normal[0] * math.cos(turn) - normal[1] * math.sin(turn),
                normal[0] * math.sin(turn) + normal[1] * math.cos(turn),
            ]
        )
        kind = ("constant_velocity", "sinusoid", "circular", "waypoints")[int(rng.integers(4))]
        if kind == "constant_velocity":
            motion: dict[str, Any] = {
                "kind": kind,
                "origin": list(map(float, p_star - d * speed * t_c)),
                "velocity": list(map(float, d * speed)),
            }
        elif kind == "sinusoid":
            amp = rng.uniform(0.8, 2.0)
            omega = speed / amp
            motion = {
                "kind": kind,
                "center": list(map(float, p_star)),
                "amplitude": list(map(float, d * amp)),
                "omega": float(omega),
                "phase": float(-omega * t_c),
            }
        elif kind == "circular":
            radius = rng.uniform(1.5, 3.0)
            omega = speed / radius * rng.choice([-1.0, 1.0])
            alpha = math.atan2(d[1], d[0]) - math.copysign(math.pi / 2, omega)
            center = p_star - radius * np.array([math.cos(alpha), math.sin(alpha)])
            motion = {
                "kind": kind,
                "center": list(map(float, center)),
                "radius": float(radius),
                "omega": float(omega),
                "phase": float(alpha - omega * t_c),
            }
        else:  # straight to the crossing, then a turn
            bend = rng.uniform(0.5, 1.5) * rng.choice([-1.0, 1.0])
            d2 = np.array(
                [d[0] * math.cos(bend) - d[1] * math.sin(bend), d[0] * math.sin(bend) + d[1] * math.cos(bend)]
            )
            positions = [p_star - d * speed * t_c, p_star, p_star + d2 * speed * 10.0]
            motion = {
                "kind": kind,
                "times": [0.0, float(t_c), float(t_c + 10.0)],
                "positions": [list(map(float, p)) for p in positions],
            }
        motion["angle"] = float(rng.uniform(-math.pi, math.pi))
        obstacle = {"shape": shape, "motion": motion}
        import nonholo

        field = nonholo.ObstacleField.from_list([obstacle])
        if float(field.signed_distance(np.asarray(start[:2]), ROBOT_RADIUS, 0.0)) > 0.5:
            return obstacle, float(speed)
    return None


def _narrow(rng: np.random.Generator, points: Any, times: Any) -> tuple[list[dict[str, Any]], float]:
    """Two obstacles across the path with a gap ``2 r + U(0.15, 0.6)``; ``(obstacles, gap)``."""
    t_star = rng.uniform(0.35, 0.65) * times[-1]
    p_star, tangent = _frame(points, times, t_star)
    normal = np.array([-tangent[1], tangent[0]])
    centre = p_star + normal * rng.uniform(-0.15, 0.15)
    gap = 2 * ROBOT_RADIUS + rng.uniform(0.15, 0.6)
    angle = math.atan2(tangent[1], tangent[0])
    if rng.uniform() < 2 / 3:
        hx, hy = rng.uniform(0.15, 0.4), rng.uniform(0.6, 1.5)
        shape: dict[str, Any] = {"kind": "box", "half_extents": [float(hx), float(hy)]}
        reach = hy
    else:
        reach = rng.uniform(0.3, 0.8)
        shape = {"kind": "circle", "radius": float(reach)}
    obstacles = []
    for side in (1.0, -1.0):
        pos = centre + side * normal * (gap / 2 + reach)
        obstacles.append(
            {
                "shape": dict(shape),
                "motion": {"kind": "static", "position": list(map(float, pos)), "angle": float(angle)},
            }
        )
    return obstacles, float(gap)


# --- scenes -----------------------------------------------------------------------------------


def generate_scene(seed: int, index: int) -> dict[str, Any]:
    """Scene ``index`` of the campaign seeded ``seed`` (a dict; see the module docstring), with its
    ``safe_path`` flag."""
    rng = scene_rng(seed, index)
    family = FAMILIES[int(index) % len(FAMILIES)]
    length = rng.uniform(6.0, 8.0)
    points = np.array([[0.0, 0.0], [length / 2, rng.uniform(-0.8, 0.8)], [length, rng.uniform(-1.0, 1.0)]])
    speed = rng.uniform(0.35, 0.5)
    chords = np.hypot(*np.diff(points, axis=0).T)
    times = np.concatenate([[0.0], np.cumsum(chords) / speed])
    _, tangent = _frame(points, times, 0.0)
    start = np.array([0.0, 0.0, math.atan2(tangent[1], tangent[0]) + rng.uniform(-0.3, 0.3)])
    goal = points[-1]
    obstacles: list[dict[str, Any]] = []
    max_speed, gap = 0.0, None
    if family == "static":
        for _ in range(int(rng.integers(2, 6))):
            ob = _static_near_path(rng, points, times, start, goal)
            if ob is not None:
                obstacles.append(ob)
    elif family in ("moving_known", "moving_unknown"):
        for _ in range(int(rng.integers(1, 4))):
            drawn = _moving(rng, points, times, start)
            if drawn is not None:
                obstacles.append(drawn[0])
                max_speed = max(max_speed, drawn[1])
        for _ in range(int(rng.integers(0, 3))):
            ob = _static_near_path(rng, points, times, start, goal)
            if ob is not None:
                obstacles.append(ob)
    else:
        obstacles, gap = _narrow(rng, points, times)
        if rng.uniform() < 0.5:
            ob = _static_near_path(rng, points, times, start, goal, spread=1.5)
            if ob is not None and all(
                np.hypot(*np.subtract(ob["motion"]["position"], o["motion"]["position"])) > 2.5
                for o in obstacles
            ):
                obstacles.append(ob)
    motion = {"static": "static", "narrow": "static", "moving_known": "known", "moving_unknown": "unknown"}[
        family
    ]
    scene: dict[str, Any] = {
        "seed": int(seed),
        "index": int(index),
        "family": family,
        "motion": motion,
        "robot_radius": ROBOT_RADIUS,
        "start": [float(v) for v in start],
        "goal": [float(v) for v in goal],
        "reference": {
            "kind": "waypoints",
            "points": [[float(x), float(y)] for x, y in points],
            "times": [float(t) for t in times],
            "smooth": True,
        },
        "duration": float(round(times[-1] + 10.0, 2)),
        "obstacles": obstacles,
        "gap": gap,
        "max_obstacle_speed": float(max_speed),
    }
    scene["safe_path"] = safe_path(scene)
    return scene


def generate_scenes(seed: int, n: int, first: int = 0) -> list[dict[str, Any]]:
    """Scenes ``first … first + n - 1`` of ``seed``."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ParameterError(f"n: must be an integer >= 0, got {n!r}")
    return [generate_scene(seed, first + k) for k in range(int(n))]


# --- the certificate --------------------------------------------------------------------------


def _dilate(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """One 8-connected grid step (or staying)."""
    out = mask.copy()
    out[1:, :] |= mask[:-1, :]
    out[:-1, :] |= mask[1:, :]
    grown = out.copy()
    grown[:, 1:] |= out[:, :-1]
    grown[:, :-1] |= out[:, 1:]
    return grown


def safe_path(scene: dict[str, Any]) -> bool:
    """Whether the certificate finds a safe path from the start to the goal (module docstring).

    A grid cell is free at a time when the signed distance of its centre to every obstacle is at
    least ``robot_radius + SAFE_MARGIN + GRID/√2`` (plus ``speed · τ`` for moving obstacles of the
    scene's largest speed, ``τ = GRID / PLAN_SPEED``): every point of a move between two free
    neighbouring centres then keeps the disc ``SAFE_MARGIN`` clear, at every time in between.
    Static scenes: the goal's cell reached from the start's by 8-connected moves between free cells.
    With moving obstacles: the cells reachable at each time step (one move or a wait per step,
    free at every step): the goal reached, then a safe continuation to the end of the scene."""
    import nonholo

    r = float(scene["robot_radius"])
    start = np.asarray(scene["start"][:2], dtype=np.float64)
    goal = np.asarray(scene["goal"], dtype=np.float64)
    points = np.asarray(scene["reference"]["points"], dtype=np.float64)
    lo = points.min(axis=0) - _REGION
    hi = points.max(axis=0) + _REGION
    xs = np.arange(lo[0], hi[0] + GRID / 2, GRID)
    ys = np.arange(lo[1], hi[1] + GRID / 2, GRID)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    cells = np.column_stack([gx.ravel(), gy.ravel()])
    static = [o for o in scene["obstacles"] if o["motion"]["kind"] == "static"]
    moving = [o for o in scene["obstacles"] if o["motion"]["kind"] != "static"]
    base = r + SAFE_MARGIN + GRID / math.sqrt(2)
    free = np.ones(gx.shape, dtype=bool)
    if static:
        field = nonholo.ObstacleField.from_list(static)
        free = (np.asarray(field.signed_distance(cells, 0.0, 0.0)) >= base).reshape(gx.shape)

    def cell(p: NDArray[np.float64]) -> tuple[int, int]:
        return round((p[0] - lo[0]) / GRID), round((p[1] - lo[1]) / GRID)

    s, g = cell(start), cell(goal)
    # the exact start and goal are within GRID/√2 of their cells' centres
    if not (free[s] and free[g]):
        return False
    if not moving:  # flood fill of the free cells from the start
        reach = np.zeros(gx.shape, dtype=bool)
        reach[s] = True
        while not reach[g]:
            grown = _dilate(reach) & free
            if (grown == reach).all():
                return False
            reach = grown
        return True
    tau = GRID / PLAN_SPEED
    need = base + float(scene.get("max_obstacle_speed", 0.5)) * tau
    fields = [(nonholo.ObstacleField.from_list([o]), _bound(o["shape"])) for o in moving]
    half = math.ceil((max(b for _, b in fields) + need) / GRID) + 1

    def free_at(t: float) -> NDArray[np.bool_]:
        mask = free.copy()
        for field, _ in fields:
            x, y = np.asarray(field.poses(t))[0, :2]
            i0, j0 = cell(np.array([x, y]))
            i_lo, i_hi = max(0, i0 - half), min(gx.shape[0], i0 + half + 1)
            j_lo, j_hi = max(0, j0 - half), min(gx.shape[1], j0 + half + 1)
            if i_lo >= i_hi or j_lo >= j_hi:
                continue
            window = np.column_stack([gx[i_lo:i_hi, j_lo:j_hi].ravel(), gy[i_lo:i_hi, j_lo:j_hi].ravel()])
            d = np.asarray(field.signed_distance(window, 0.0, t)).reshape(i_hi - i_lo, j_hi - j_lo)
            mask[i_lo:i_hi, j_lo:j_hi] &= d >= need
        return mask

    steps = math.ceil(float(scene["duration"]) / tau)
    mask = free_at(0.0)
    if not mask[s]:
        return False
    reach = np.zeros(gx.shape, dtype=bool)
    reach[s] = True
    held = np.zeros(gx.shape, dtype=bool)  # reachable after having been at the goal
    held[g] = bool(reach[g])
    for k in range(1, steps + 1):
        mask = free_at(k * tau)
        reach = _dilate(reach) & mask
        held = _dilate(held) & mask
        held[g] |= bool(reach[g])
        if not reach.any():
            return False
    return bool(held.any())
