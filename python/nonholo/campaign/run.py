"""Running the campaign: every obstacle-aware controller on every scene, one row per pair.

Each scene becomes up to two scenarios (``scene_scenario``): the planar controllers on a unicycle
(``|v| ≤ 1 m/s``, ``|ω| ≤ 2 rad/s``) in one scenario, the spherical robot's laws on Model O with
velocity inputs in another; ``Scenario.run()`` runs every controller of a scenario in one call.
Scenes are farmed out to a spawn process pool as whole tasks (the scene is drawn in the worker
from ``(seed, index)``), the records come back as plain data and are sorted by scene, so any
``jobs`` gives the same table.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from .scenes import GOAL_TOLERANCE, generate_scene

__all__ = ["CONTROLLERS", "Controller", "controller_names", "iter_scene_rows", "run_scene", "scene_scenario"]

DT = 0.05  # s: the step of every scene (the NMPC's prediction step)
_CV = {"kind": "constant_velocity", "window": 0.5, "growth": 0.1}


@dataclass(frozen=True)
class Controller:
    """One controller of the campaign: its label, plant family, whether the method claims to keep
    clear of obstacles, and how its ``[[controllers]]`` table is built for a scene."""

    name: str
    plant: str  # "planar" | "spherical"
    claims_safety: bool
    summary: str

    def entry(self, scene: dict[str, Any]) -> dict[str, Any]:
        r = float(scene["robot_radius"])
        unknown = scene["motion"] == "unknown"
        if self.name == "FL":
            return {"kind": "feedback_linearization"}
        if self.name == "FL+APF":
            return {"kind": "fl_apf"}
        if self.name == "MPC+APF":
            return {"kind": "mpc_apf", "track_law": "online"}
        if self.name == "NMPC":
            return {"kind": "nmpc", "robot_radius": r, "prediction": _CV if unknown else {"kind": "known"}}
        if self.name == "NMPC-noesc":
            return {
                "kind": "nmpc",
                "robot_radius": r,
                "prediction": _CV if unknown else {"kind": "known"},
                "escape": False,
            }
        if self.name == "FL+SF":
            return {"kind": "safety_filter", "inner": {"kind": "feedback_linearization"}, "robot_radius": r}
        if self.name == "Sph-Taylor":
            return {"kind": "taylor_predictive"}
        if self.name == "Sph-FLC":
            return {"kind": "spherical_fl"}
        if self.name == "Sph-NMPC":
            return {
                "kind": "spherical_nmpc",
                "robot_radius": r,
                "prediction": _CV if unknown else {"kind": "known"},
            }
        raise ParameterError(f"controllers: unknown campaign controller {self.name!r}")  # pragma: no cover


CONTROLLERS: tuple[Controller, ...] = (
    Controller("FL", "planar", False, "feedback linearisation, senses no obstacle (baseline)"),
    Controller("FL+APF", "planar", False, "FL on the error shifted by the tanh field (fl_apf)"),
    Controller(
        "MPC+APF", "planar", False, "MPC tracking, APF/virtual-goal avoidance of obstacle centres (mpc_apf)"
    ),
    Controller(
        "NMPC", "planar", True, "NMPC, soft obstacle constraints along the horizon, margin 0.1 m (nmpc)"
    ),
    Controller("NMPC-noesc", "planar", True, "the same NMPC without its escape detour (escape = false)"),
    Controller("FL+SF", "planar", True, "FL through the CBF safety filter, margin 0.05 m (safety_filter)"),
    Controller(
        "Sph-Taylor", "spherical", False, "spherical robot: the paper's Taylor law with the tanh field"
    ),
    Controller("Sph-FLC", "spherical", False, "spherical robot: the paper's FLC with the tanh field"),
    Controller("Sph-NMPC", "spherical", True, "spherical robot: NMPC on its kinematics, margin 0.1 m"),
)
_BY_NAME = {c.name: c for c in CONTROLLERS}


def controller_names() -> list[str]:
    """The campaign's controller labels, in table order."""
    return [c.name for c in CONTROLLERS]


def resolve_controllers(names: Sequence[str] | None) -> list[Controller]:
    """The controllers named (all without names), in table order; an unknown or repeated name is
    a ``ParameterError`` listing the known ones."""
    if names is None:
        return list(CONTROLLERS)
    names = list(names)
    if not names:
        raise ParameterError("controllers: give at least one controller")
    for name in names:
        if name not in _BY_NAME:
            raise ParameterError(
                f"controllers: unknown campaign controller {name!r}; known: {', '.join(controller_names())}"
            )
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise ParameterError(f"controllers: {dup!r} is given twice")
    return [c for c in CONTROLLERS if c.name in names]


def scene_scenario(scene: dict[str, Any], controllers: Sequence[Controller], plant: str) -> Any:
    """The ``nonholo.Scenario`` of ``scene`` with the ``controllers`` of plant family ``plant``
    (``"planar"``: a unicycle; ``"spherical"``: Model O with velocity inputs)."""
    import nonholo

    chosen = [c for c in controllers if c.plant == plant]
    if not chosen:
        raise ParameterError(f"controllers: none of the {plant} family")
    start = list(scene["start"])
    if plant == "planar":
        plant_table: dict[str, Any] = {"model": "unicycle", "v_min": -1.0, "v_max": 1.0, "omega_max": 2.0}
        states = [start]
    else:
        plant_table = {"model": "spherical", "variant": "level", "inputs": "velocity"}
        states = [[start[0], start[1], 0.0, 0.0, 0.0]]
    doc = {
        "name": f"campaign-{scene['seed']}-{scene['index']}",
        "description": f"safety campaign scene {scene['index']} of seed {scene['seed']} ({scene['family']})",
        "dt": DT,
        "duration": float(scene["duration"]),
        "integrator": "rk4",
        "seed": int(scene["seed"]),
        "robot_radius": float(scene["robot_radius"]),
        "plant": plant_table,
        "reference": dict(scene["reference"]),
        "controllers": [{"name": c.name, **c.entry(scene)} for c in chosen],
        "initial": {"states": states},
        "obstacles": list(scene["obstacles"]),
    }
    return nonholo.Scenario.from_dict(doc)


_FAILED = ("solver_max_iter", "fallback", "halted")


def _row(scene: dict[str, Any], c: Controller) -> dict[str, Any]:
    return {
        "scene": scene["index"],
        "seed": scene["seed"],
        "family": scene["family"],
        "motion": scene["motion"],
        "safe_path": bool(scene["safe_path"]),
        "n_obstacles": len(scene["obstacles"]),
        "gap": float("nan") if scene["gap"] is None else float(scene["gap"]),
        "controller": c.name,
        "claims_safety": c.claims_safety,
    }


def _metrics(run: Any, traj: Any, goal: np.ndarray) -> dict[str, Any]:
    import nonholo

    m = run.metrics
    names = list(nonholo.STATUS_NAMES)
    status = np.asarray(traj.status)[:, run.robot]
    pos = np.asarray(traj.x)[:, run.robot, :2]
    near = np.flatnonzero(np.hypot(*(pos - goal).T) <= GOAL_TOLERANCE)
    failed = int(np.isin(status, [names.index(n) for n in _FAILED]).sum())
    return {
        "collisions": int(m["collisions"]),
        "collided": bool(m["collisions"] > 0),
        "min_clearance": float(m["min_clearance"]),
        "time_in_collision": float(m["time_in_collision"]),
        "rms_error": float(math.hypot(m["rms_ex"], m["rms_ey"])),
        "final_error": float(m["final_error"]),
        "reached_goal": bool(near.size),
        "time_to_goal": float(traj.t[near[0]]) if near.size else math.inf,
        "solver_failure_steps": failed,
        "infeasible_steps": int((status == names.index("infeasible")).sum()),
        "halted": bool(m["halted"] > 0),
        "error": "",
    }


def _blank(error: str) -> dict[str, Any]:
    nan = float("nan")
    return {
        "collisions": 0,
        "collided": False,
        "min_clearance": nan,
        "time_in_collision": nan,
        "rms_error": nan,
        "final_error": nan,
        "reached_goal": False,
        "time_to_goal": math.inf,
        "solver_failure_steps": 0,
        "infeasible_steps": 0,
        "halted": False,
        "error": error,
    }


def run_scene(seed: int, index: int, controllers: Sequence[Controller]) -> list[dict[str, Any]]:
    """The rows of scene ``index`` of ``seed``: one per controller, in table order. A scenario
    that fails to build or run gives its controllers' rows with ``error`` set (never raises)."""
    scene = generate_scene(seed, index)
    goal = np.asarray(scene["goal"], dtype=np.float64)
    rows: dict[str, dict[str, Any]] = {}
    for plant in ("planar", "spherical"):
        chosen = [c for c in controllers if c.plant == plant]
        if not chosen:
            continue
        try:
            result = scene_scenario(scene, chosen, plant).run()
            for run in result.runs:
                c = _BY_NAME[run.controller]
                rows[c.name] = {**_row(scene, c), **_metrics(run, result.trajectories[run.controller], goal)}
        except Exception as exc:  # a failing scene is rows of the table, never the end of the campaign
            text = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
            for c in chosen:
                rows[c.name] = {**_row(scene, c), **_blank(text)}
    return [rows[c.name] for c in controllers]


# --- backends ---------------------------------------------------------------------------------

_CONTROLLERS: list[Controller] | None = None  # a pool worker's controllers


def _init_worker(names: list[str]) -> None:
    global _CONTROLLERS
    os.environ.setdefault("RAYON_NUM_THREADS", "1")
    _CONTROLLERS = resolve_controllers(names)


def _task(task: tuple[int, int]) -> list[dict[str, Any]]:
    assert _CONTROLLERS is not None, "the worker was not initialised"
    return run_scene(task[0], task[1], _CONTROLLERS)


def iter_scene_rows(
    seed: int, indices: Iterable[int], controllers: Sequence[Controller], jobs: int = 1
) -> Iterator[list[dict[str, Any]]]:
    """Each scene's rows as it finishes (any order with ``jobs > 1``: a spawn process pool of
    ``jobs`` workers, one native thread each, a few scenes per worker in flight; ``jobs = 1``: in
    this process, in order)."""
    if jobs == 1:
        for index in indices:
            yield run_scene(seed, index, controllers)
        return
    from .._pool import spawn_pool_map

    yield from spawn_pool_map(
        _task,
        ((seed, index) for index in indices),
        jobs,
        initializer=_init_worker,
        initargs=([c.name for c in controllers],),
        died="a worker process of the campaign died (killed, out of memory, or it could not start: a "
        'script calling run_campaign with jobs > 1 needs an `if __name__ == "__main__":` guard)',
    )
