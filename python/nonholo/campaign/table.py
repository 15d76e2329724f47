"""The campaign's files: ``campaign.csv`` (one row per scene × controller) and ``campaign.md``
(the summary per controller, per family, and every collision of a method that claims safety on a
scene with a safe path)."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["COLUMNS", "command", "markdown", "read_csv", "summarize", "wilson", "write_csv"]

COLUMNS = (
    "scene",
    "seed",
    "family",
    "motion",
    "safe_path",
    "n_obstacles",
    "gap",
    "controller",
    "claims_safety",
    "collisions",
    "collided",
    "min_clearance",
    "time_in_collision",
    "rms_error",
    "final_error",
    "reached_goal",
    "time_to_goal",
    "solver_failure_steps",
    "infeasible_steps",
    "halted",
    "error",
)
_BOOLS = {"safe_path", "claims_safety", "collided", "reached_goal", "halted"}
_INTS = {"scene", "seed", "n_obstacles", "collisions", "solver_failure_steps", "infeasible_steps"}
_FLOATS = {"gap", "min_clearance", "time_in_collision", "rms_error", "final_error", "time_to_goal"}


def _cell(key: str, value: Any) -> str:
    if key in _BOOLS:
        return str(int(bool(value)))
    if key in _FLOATS:
        return repr(float(value))  # full precision; inf, nan spelt so
    return str(value)


def write_csv(rows: Sequence[dict[str, Any]], path: Path) -> None:
    """``rows`` as CSV with the ``COLUMNS`` header."""
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        for row in rows:
            writer.writerow([_cell(k, row[k]) for k in COLUMNS])


def read_csv(path: Path) -> list[dict[str, Any]]:
    """The rows of a ``campaign.csv``, typed back (bools, ints, floats)."""
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        for raw in csv.DictReader(f):
            row: dict[str, Any] = {}
            for key, text in raw.items():
                if key in _BOOLS:
                    row[key] = text == "1"
                elif key in _INTS:
                    row[key] = int(text)
                elif key in _FLOATS:
                    row[key] = float(text)
                else:
                    row[key] = text
            rows.append(row)
    return rows


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval of ``k`` successes in ``n`` trials (95 % by default)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return (lo, hi)


def summarize(rows: Sequence[dict[str, Any]], controllers: Sequence[str]) -> list[dict[str, Any]]:
    """Per controller: runs, failed runs, collisions (with the Wilson interval), collisions among
    the scenes with a safe path, min clearance (min, 5th percentile), median tracking RMS, goal
    reached and median time to goal, runs with solver failures / infeasible steps."""
    out = []
    for name in controllers:
        mine = [r for r in rows if r["controller"] == name]
        ok = [r for r in mine if not r["error"]]
        k = sum(r["collided"] for r in ok)
        safe = [r for r in ok if r["safe_path"]]
        clear = np.array([r["min_clearance"] for r in ok if math.isfinite(r["min_clearance"])])
        rms = np.array([r["rms_error"] for r in ok])
        reached = [r["time_to_goal"] for r in ok if r["reached_goal"]]
        lo, hi = wilson(k, len(ok))
        out.append(
            {
                "controller": name,
                "claims_safety": bool(mine and mine[0]["claims_safety"]),
                "runs": len(ok),
                "errors": len(mine) - len(ok),
                "collided": k,
                "rate": k / len(ok) if ok else math.nan,
                "rate_lo": lo,
                "rate_hi": hi,
                "safe_runs": len(safe),
                "safe_collided": sum(r["collided"] for r in safe),
                "clearance_min": float(clear.min()) if clear.size else math.inf,
                "clearance_p5": float(np.percentile(clear, 5)) if clear.size else math.inf,
                "rms_median": float(np.median(rms)) if rms.size else math.nan,
                "reached": len(reached),
                "time_to_goal_median": float(np.median(reached)) if reached else math.inf,
                "solver_failure_runs": sum(r["solver_failure_steps"] > 0 for r in ok),
                "solver_failure_steps": sum(r["solver_failure_steps"] for r in ok),
                "infeasible_runs": sum(r["infeasible_steps"] > 0 for r in ok),
            }
        )
    return out


def command(scenes: int, seed: int, controllers: Sequence[str] | None) -> str:
    """The command line that regenerates a campaign's table."""
    text = f"nonholo campaign --scenes {scenes} --seed {seed}"
    if controllers is not None:
        text += " --controllers " + " ".join(controllers)
    return text


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def _m(x: float) -> str:
    return f"{x:.3f}" if math.isfinite(x) else "–"


def markdown(
    rows: Sequence[dict[str, Any]],
    controllers: Sequence[str],
    *,
    scenes: int,
    seed: int,
    cmd: str,
    heading: str = "#",
    listed: int = 20,
) -> str:
    """The campaign's Markdown: the summary table (its caption holds ``cmd``), the collision rate
    per scene family, and the collisions of the methods that claim safety on scenes with a safe
    path (the first ``listed`` per controller; ``campaign.csv`` has them all)."""
    summary = summarize(rows, controllers)
    n_safe = len({r["scene"] for r in rows if r["safe_path"]})
    lines = [
        f"{heading} Safety campaign",
        "",
        f"{scenes} seeded random scenes (seed {seed}) per controller: static circles, boxes and convex "
        "polygons, moving obstacles of known and unknown motion, narrow passages "
        f"(docs/campaign.md). A safe path is certified in {n_safe} of the {scenes} scenes.",
        "",
        f"**Campaign of {scenes} scenes per controller, seed {seed}; regenerate with `{cmd}`**",
        "",
        "| controller | claims safety | runs | collision rate [95 % CI] | collisions, safe path exists "
        "| min clearance [m] min / p5 | tracking RMS [m] median | goal reached | time to goal [s] median "
        "| solver failures runs (steps) | infeasible runs |",
        "| --- | --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for s in summary:
        runs = f"{s['runs']}" + (f" (+{s['errors']} failed)" if s["errors"] else "")
        lines.append(
            f"| {s['controller']} | {'yes' if s['claims_safety'] else 'no'} | {runs} "
            f"| {_pct(s['rate'])} [{_pct(s['rate_lo'])}, {_pct(s['rate_hi'])}] "
            f"| {s['safe_collided']} / {s['safe_runs']} "
            f"| {_m(s['clearance_min'])} / {_m(s['clearance_p5'])} | {_m(s['rms_median'])} "
            f"| {s['reached']} / {s['runs']} | {_m(s['time_to_goal_median'])} "
            f"| {s['solver_failure_runs']} ({s['solver_failure_steps']}) | {s['infeasible_runs']} |"
        )
    families = sorted(
        {r["family"] for r in rows}, key=["static", "moving_known", "moving_unknown", "narrow"].index
    )
    lines += [
        "",
        "**Runs with a collision, by scene family (collided / runs)**",
        "",
        "| controller | " + " | ".join(families) + " |",
        "| --- | " + " | ".join("---:" for _ in families) + " |",
    ]
    for name in controllers:
        cells = []
        for fam in families:
            mine = [r for r in rows if r["controller"] == name and r["family"] == fam and not r["error"]]
            cells.append(f"{sum(r['collided'] for r in mine)} / {len(mine)}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    bad = [r for r in rows if r["claims_safety"] and r["safe_path"] and r["collided"] and not r["error"]]
    lines.append("")
    if bad:
        lines.append(
            f"Collisions of a method that claims safety on a scene with a safe path ({len(bad)} runs; "
            "scene `k` of seed `s` is `nonholo.campaign.generate_scene(s, k)`; scene, family, min clearance):"
        )
        lines.append("")
        for name in controllers:
            mine = [r for r in bad if r["controller"] == name]
            if not mine:
                continue
            listing = ", ".join(
                f"{r['scene']} ({r['family']}, {r['min_clearance']:.3f} m)" for r in mine[:listed]
            )
            more = f", … and {len(mine) - listed} more (campaign.csv)" if len(mine) > listed else ""
            lines.append(f"- {name}, {len(mine)} run(s): scenes {listing}{more}")
    else:
        lines.append("No method that claims safety collided on a scene with a safe path.")
    failed = [r for r in rows if r["error"]]
    if failed:
        lines += [
            "",
            f"{len(failed)} run(s) failed to build or run, e.g. {failed[0]['controller']} on "
            f"scene {failed[0]['scene']}: {failed[0]['error']}",
        ]
    lines += [
        "",
        "Collision rate: runs with at least one contact (robot disc touching an obstacle at a step). "
        "Min clearance: the smallest signed distance of the robot disc over the run (negative: "
        "penetration). Tracking RMS: √(rms_ex² + rms_ey²) of the tracked point. Time to goal: first "
        "time the robot's centre is within 0.2 m of the goal (median over the runs that reach it). "
        "Solver failures: steps with status solver_max_iter, fallback or halted; infeasible: steps "
        "where the NMPC needed its slack or the safety filter found no input keeping every barrier.",
        "",
    ]
    return "\n".join(lines)
