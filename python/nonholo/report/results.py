"""What the report's tables read from a result: metric values, robots and how they are labelled.

Everything works on any object with the ``ScenarioResult`` attributes (``name``, ``runs``,
``trajectories``, and optionally ``n_agents``). Results with several agents per environment are
folded first (:meth:`nonholo.ScenarioResult.fold_agents`): robot ``r`` is agent ``r % K`` of
environment ``r // K``; :func:`agent_headers` / :func:`agent_cells` give the ``env`` and ``agent``
columns the tables add for them and :func:`robot_note` the caption suffix of one robot.
"""

from __future__ import annotations

import math
from typing import Any

from .._trajectory import folded
from .table import Cell

__all__ = ["agent_cells", "agent_headers", "input_names", "n_agents", "robot_note", "robots", "run_labels"]

_ERROR_KEYS = {"ex", "ey"}


def _metric(run: Any, key: str) -> float | None:
    """Metric ``key`` of ``run`` as a float, ``None`` if the run does not have it."""
    value = run.metrics.get(key)
    return None if value is None else float(value)


def _multi_robot(result: Any) -> bool:
    """Whether the runs of ``result`` are of more than one robot."""
    return len({run.robot for run in result.runs}) > 1


def _settling(value: float | None) -> Cell:
    """A settling time as a cell: ``"not settled"`` for a non-finite one."""
    if value is None:
        return None
    return value if math.isfinite(value) else "not settled"


def run_labels(result: Any) -> list[str]:
    """Column label per run: the controller label, plus ``r<i>`` when robots differ."""
    result = folded(result)
    multi = _multi_robot(result)
    return [f"{run.controller} r{run.robot}" if multi else str(run.controller) for run in result.runs]


def input_names(result: Any, run: Any) -> list[str]:
    """Input names of a run: its trajectory's ``input_names`` that have metrics, else from the keys."""
    traj = getattr(result, "trajectories", {}).get(run.controller)
    names = [n for n in (getattr(traj, "input_names", None) or []) if f"rms_{n}" in run.metrics]
    if names:
        return names
    return [k[4:] for k in run.metrics if k.startswith("rms_") and k[4:] not in _ERROR_KEYS]


def robots(result: Any) -> list[int]:
    """The robot indices of a result's runs, in first-seen order (``env·K + agent`` with ``K > 1``
    agents per environment)."""
    return list(dict.fromkeys(int(run.robot) for run in folded(result).runs))


def n_agents(result: Any) -> int:
    """Agents per environment ``K`` of ``result`` (1 when it does not say)."""
    return int(getattr(result, "n_agents", 1) or 1)


def agent_headers(result: Any) -> list[str]:
    """``["env", "agent"]`` for a result with several agents per environment, else ``[]``: the
    columns that follow ``robot`` in the run, summary and mode tables."""
    return ["env", "agent"] if n_agents(result) > 1 else []


def agent_cells(result: Any, robot: int) -> list[Cell]:
    """The :func:`agent_headers` cells of (folded) robot ``robot``: ``[robot // K, robot % K]``."""
    k = n_agents(result)
    return list(divmod(int(robot), k)) if k > 1 else []


def robot_note(result: Any, robot: int | None) -> str:
    """The caption suffix of one robot's table: ``", robot 7"``, with several agents per
    environment ``", robot 7 (env 1, agent 2)"``; empty for ``robot = None`` (every robot)."""
    if robot is None:
        return ""
    cells = agent_cells(result, robot)
    return f", robot {robot}" + (f" (env {cells[0]}, agent {cells[1]})" if cells else "")
