"""Batch signed distance: nonholo vs shapely 2, measured in the same run.

100,000 seeded points in a 40 m square against 50 seeded static obstacles (circles, oriented
boxes, convex polygons and capsules, a quarter each, some overlapping). nonholo answers with one
``ObstacleField.signed_distance(points)`` call (GIL released, spread over the cores; also timed
in chunks of 2,000 points, below the threading threshold, for the one-thread rate). shapely (GEOS)
is single-threaded; it is timed in two vectorised formulations:

- ``exact``: boxes and polygons as one ``shapely.union_all`` geometry, ``shapely.distance(points,
  union)``; circles and capsules as their skeletons (a ``MultiPoint`` of centres, a
  ``MultiLineString`` of axes) grouped by radius, ``shapely.distance(points, skeleton) - radius``;
  the minimum over the groups. Exact for every shape, so compared to 1e-9 at every point.
- ``buffered``: every shape in one union geometry, round ends buffered with ``quad_segs`` (default
  64) — the one-call formulation. Its polygonal circles are inscribed, so it is compared to 1e-9
  where nonholo's nearest obstacle is a box or polygon and to the chord error
  ``r (1 - cos(pi / (4 quad_segs)))`` elsewhere.

``shapely.distance`` is 0 inside a geometry, so the comparison is of nonholo's
``max(signed_distance, 0)`` with shapely's distance clipped at 0 (the exact formulation's round
groups go negative inside); nonholo's negative values inside are checked separately by the test
suite against analytic and brute-force answers. Geometry and field construction are not timed.
Rates are points/s, medians over ``--repeats`` interleaved runs.

    pip install shapely   # bench-only dependency (the `bench` extra)
    python benches/bench_obstacles.py [--points 100000] [--obstacles 50] [--repeats 7]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from typing import Any

import numpy as np

import nonholo

try:
    import shapely
except ImportError as e:  # pragma: no cover - bench-only dependency
    raise SystemExit("this benchmark needs shapely 2: pip install shapely") from e

HALF_WORLD = 20.0
CIRCLE_RADII = (0.5, 1.0, 1.5)
CAPSULE_RADII = (0.3, 0.6)
CHUNK = 2000  # below nonholo's threading threshold: one thread


def rot(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def make_obstacles(n: int, seed: int = 7) -> list[dict[str, Any]]:
    """Seeded specs: kind, centre, angle and sizes; a quarter of each kind."""
    rng = np.random.default_rng(seed)
    specs: list[dict[str, Any]] = []
    for i in range(n):
        center = rng.uniform(-HALF_WORLD + 2.0, HALF_WORLD - 2.0, size=2)
        angle = float(rng.uniform(-math.pi, math.pi))
        kind = ("circle", "box", "polygon", "capsule")[i % 4]
        spec: dict[str, Any] = {"kind": kind, "center": center, "angle": angle}
        if kind == "circle":
            spec["radius"] = float(rng.choice(CIRCLE_RADII))
        elif kind == "box":
            spec["half_extents"] = rng.uniform(0.3, 2.0, size=2)
        elif kind == "polygon":
            # Points on an ellipse in angular order are convex, with no three collinear.
            k = int(rng.integers(4, 9))
            a = np.sort(rng.uniform(0.0, 2.0 * math.pi, size=k))
            while np.diff(np.r_[a, a[0] + 2.0 * math.pi]).min() < 0.2:
                a = np.sort(rng.uniform(0.0, 2.0 * math.pi, size=k))
            sx, sy = rng.uniform(0.6, 2.0, size=2)
            spec["vertices"] = np.column_stack([sx * np.cos(a), sy * np.sin(a)])
        else:
            spec["half_length"] = float(rng.uniform(0.5, 2.0))
            spec["radius"] = float(rng.choice(CAPSULE_RADII))
        specs.append(spec)
    return specs


def nonholo_field(specs: list[dict[str, Any]]) -> nonholo.ObstacleField:
    obstacles = []
    for s in specs:
        c, a = s["center"], s["angle"]
        if s["kind"] == "circle":
            obstacles.append(nonholo.Obstacle.circle(s["radius"], c))
        elif s["kind"] == "box":
            obstacles.append(nonholo.Obstacle.box(s["half_extents"], c, a))
        elif s["kind"] == "polygon":
            obstacles.append(nonholo.Obstacle.polygon(s["vertices"], c, a))
        else:
            obstacles.append(nonholo.Obstacle.capsule(s["half_length"], s["radius"], c, a))
    return nonholo.ObstacleField(obstacles)


def world(local: np.ndarray, s: dict[str, Any]) -> np.ndarray:
    return local @ rot(s["angle"]).T + s["center"]


def polygon_outline(s: dict[str, Any]) -> np.ndarray:
    if s["kind"] == "box":
        hx, hy = s["half_extents"]
        return world(np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]]), s)
    return world(s["vertices"], s)


def capsule_axis(s: dict[str, Any]) -> np.ndarray:
    h = s["half_length"]
    return world(np.array([[-h, 0.0], [h, 0.0]]), s)


def shapely_exact(specs: list[dict[str, Any]]) -> list[tuple[Any, float]]:
    """(geometry, radius) groups whose ``distance - radius``, minimised, is the exact distance."""
    polys = [shapely.Polygon(polygon_outline(s)) for s in specs if s["kind"] in ("box", "polygon")]
    groups: list[tuple[Any, float]] = [(shapely.union_all(polys), 0.0)]
    for r in CIRCLE_RADII:
        centers = [s["center"] for s in specs if s["kind"] == "circle" and s["radius"] == r]
        if centers:
            groups.append((shapely.MultiPoint(centers), r))
    for r in CAPSULE_RADII:
        axes = [capsule_axis(s) for s in specs if s["kind"] == "capsule" and s["radius"] == r]
        if axes:
            groups.append((shapely.MultiLineString(axes), r))
    for g, _ in groups:
        shapely.prepare(g)
    return groups


def shapely_buffered(specs: list[dict[str, Any]], quad_segs: int) -> Any:
    parts = []
    for s in specs:
        if s["kind"] == "circle":
            parts.append(shapely.Point(s["center"]).buffer(s["radius"], quad_segs=quad_segs))
        elif s["kind"] == "capsule":
            parts.append(shapely.LineString(capsule_axis(s)).buffer(s["radius"], quad_segs=quad_segs))
        else:
            parts.append(shapely.Polygon(polygon_outline(s)))
    union = shapely.union_all(parts)
    shapely.prepare(union)
    return union


def exact_distance(groups: list[tuple[Any, float]], pts: Any) -> np.ndarray:
    d = shapely.distance(pts, groups[0][0]) - groups[0][1]
    for g, r in groups[1:]:
        d = np.minimum(d, shapely.distance(pts, g) - r)
    return d


def timed(fn: Any, *args: Any) -> tuple[float, Any]:
    t0 = time.perf_counter()
    out = fn(*args)
    return time.perf_counter() - t0, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--obstacles", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--quad-segs", type=int, default=64, help="segments per quarter circle (buffered)")
    args = ap.parse_args()
    n = args.points
    specs = make_obstacles(args.obstacles)
    pts = np.random.default_rng(2024).uniform(-HALF_WORLD, HALF_WORLD, size=(n, 2))

    field = nonholo_field(specs)
    groups = shapely_exact(specs)
    buffered = shapely_buffered(specs, args.quad_segs)
    spts = shapely.points(pts)

    def nonholo_chunked(p: np.ndarray) -> np.ndarray:
        return np.concatenate([field.signed_distance(p[i : i + CHUNK]) for i in range(0, len(p), CHUNK)])

    times: dict[str, list[float]] = {"nonholo": [], "nonholo_1t": [], "exact": [], "buffered": []}
    for _ in range(args.repeats):  # interleaved, so load drift affects all alike
        t, sd = timed(field.signed_distance, pts)
        times["nonholo"].append(t)
        t, sd_1t = timed(nonholo_chunked, pts)
        times["nonholo_1t"].append(t)
        t, d_exact = timed(exact_distance, groups, spts)
        times["exact"].append(t)
        t, d_buf = timed(shapely.distance, spts, buffered)
        times["buffered"].append(t)

    # ---- agreement ----
    if not np.array_equal(sd, sd_1t):
        raise SystemExit("nonholo: chunked and whole-batch results differ")
    _, nearest, _, _ = field.nearest(pts)
    kinds = np.array([s["kind"] for s in specs])[nearest]
    round_nearest = np.isin(kinds, ("circle", "capsule"))
    clipped = np.maximum(sd, 0.0)
    gap_exact = float(np.abs(clipped - np.maximum(d_exact, 0.0)).max())
    gap_buf_flat = float(np.abs(clipped - d_buf)[~round_nearest].max())
    gap_buf_round = float(np.abs(clipped - d_buf)[round_nearest].max())
    chord = max(CIRCLE_RADII + CAPSULE_RADII) * (1.0 - math.cos(math.pi / (4 * args.quad_segs)))

    rate = {k: n / statistics.median(v) for k, v in times.items()}
    inside = int((sd <= 0.0).sum())
    print(
        f"signed distance: {n} points x {len(specs)} static obstacles "
        f"(circle/box/polygon/capsule, {inside} points inside), median of {args.repeats}, "
        f"shapely {shapely.__version__} / GEOS {shapely.geos_version_string}"
    )
    print(f"  nonholo ({_cores()} threads)   {rate['nonholo'] / 1e6:8.2f} M points/s")
    print(f"  nonholo (1 thread)    {rate['nonholo_1t'] / 1e6:8.2f} M points/s")
    print(
        f"  shapely exact         {rate['exact'] / 1e6:8.2f} M points/s   "
        f"max |diff| {gap_exact:.1e} (all points; round shapes as skeleton distance - radius)"
    )
    print(
        f"  shapely buffered      {rate['buffered'] / 1e6:8.2f} M points/s   "
        f"max |diff| {gap_buf_flat:.1e} (box/polygon nearest), {gap_buf_round:.1e} "
        f"(circle/capsule nearest; chord bound {chord:.1e}, quad_segs {args.quad_segs})"
    )
    best = max(rate["exact"], rate["buffered"])
    print(
        f"  ratio nonholo/shapely (faster of the two)       {rate['nonholo'] / best:7.1f}x   (target >= 10x)"
    )
    print(f"  ratio nonholo 1 thread/shapely (faster)       {rate['nonholo_1t'] / best:7.1f}x")
    ratio_exact, ratio_buf = rate["nonholo"] / rate["exact"], rate["nonholo"] / rate["buffered"]
    print(f"  ratio nonholo/shapely exact {ratio_exact:7.1f}x, buffered {ratio_buf:7.1f}x")
    if gap_exact > 1e-9 or gap_buf_flat > 1e-9 or gap_buf_round > chord * (1 + 1e-6) + 1e-12:
        raise SystemExit(
            f"results differ: exact {gap_exact:.3e}, buffered {gap_buf_flat:.3e} / {gap_buf_round:.3e} "
            f"(tolerances 1e-9, 1e-9, {chord:.3e})"
        )


def _cores() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


if __name__ == "__main__":
    main()
