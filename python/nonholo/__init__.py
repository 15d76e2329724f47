"""nonholo: control of nonholonomic mobile robots, with a Rust core.

Models (:class:`Unicycle`, :class:`DiffDrive`, :class:`SphericalRobot`), references
(:class:`Circle`, :class:`Diamond`, :class:`Spiral`, :class:`Lemniscate`, :class:`Waypoints`),
controllers (:class:`FeedbackLinearization`, :class:`PidHeading`, online MPC :class:`LinearMpc`;
for the spherical robot :class:`TaylorPredictive`, :class:`SphericalFl` and :class:`TorqueCascade`),
explicit MPC (:class:`ExplicitMpc`), batch simulation (:func:`simulate`, :class:`BatchSim`,
:class:`Trajectory`), scenarios (:func:`list_scenarios`, :func:`run_scenario`), leader–follower formations
(:class:`Formation`, :func:`simulate_formation`, :func:`run_formation_scenario`) and obstacles
(:class:`Obstacle`, :class:`Motion`, :class:`ObstacleField`).

Array conventions: float64, C order, batch first. One state is ``(3,)`` (1-D in, 1-D out), a
batch ``(N, 3)``; a trajectory has ``t (T+1,)``, ``x (T+1, N, 3)``, ``u (T, N, 2)``,
``status (T, N)`` uint8. NumPy arrays of another dtype are refused (:class:`ShapeError`); Python
lists of numbers are converted. Errors are the classes of :mod:`nonholo.errors`.

>>> import numpy as np, nonholo
>>> model = nonholo.Unicycle()
>>> ctrl = nonholo.FeedbackLinearization(model)
>>> ref = nonholo.Circle(2.0, 0.5)
>>> traj = nonholo.simulate(model, ctrl, ref, np.array([2.5, 0.0, 1.0]), duration=20.0)
>>> bool(abs(traj.err[-1]).max() < 1e-3)
True
"""

from __future__ import annotations

from . import errors
from ._formation import FormationResult, run_formation_scenario, simulate_formation
from ._native import (
    STATUS_NAMES,
    BatchSim,
    Circle,
    Diamond,
    DiffDrive,
    ExplicitMpc,
    FeedbackLinearization,
    FlApf,
    Formation,
    FormationScenario,
    FuzzyEngine,
    Lemniscate,
    LinearMpc,
    Motion,
    MpcApf,
    MpcSolution,
    Nmpc,
    Obstacle,
    ObstacleField,
    PidHeading,
    SafetyFilter,
    Scenario,
    SolveInfo,
    SphericalFl,
    SphericalNmpc,
    SphericalRobot,
    Spiral,
    System,
    TaylorPredictive,
    TorqueCascade,
    Unicycle,
    Waypoints,
    __version__,
    builtin_source,
    list_formation_scenarios,
    list_scenarios,
    load_formation_scenario,
    load_scenario,
    registry,
    run_scenario,
    simulate,
    trajectory_metrics,
)
from ._trajectory import RunResult, ScenarioResult, Trajectory
from .errors import NonholoError, ParameterError, ShapeError, SolverError, UnsupportedError

__all__ = [
    "STATUS_NAMES",
    "BatchSim",
    "Circle",
    "Diamond",
    "DiffDrive",
    "ExplicitMpc",
    "FeedbackLinearization",
    "FlApf",
    "Formation",
    "FormationResult",
    "FormationScenario",
    "FuzzyEngine",
    "Lemniscate",
    "LinearMpc",
    "Motion",
    "MpcApf",
    "MpcSolution",
    "Nmpc",
    "NonholoError",
    "Obstacle",
    "ObstacleField",
    "ParameterError",
    "PidHeading",
    "RunResult",
    "SafetyFilter",
    "Scenario",
    "ScenarioResult",
    "ShapeError",
    "SolveInfo",
    "SolverError",
    "SphericalFl",
    "SphericalNmpc",
    "SphericalRobot",
    "Spiral",
    "System",
    "TaylorPredictive",
    "TorqueCascade",
    "Trajectory",
    "Unicycle",
    "UnsupportedError",
    "Waypoints",
    "__version__",
    "builtin_source",
    "errors",
    "list_formation_scenarios",
    "list_scenarios",
    "load_formation_scenario",
    "load_scenario",
    "registry",
    "run_formation_scenario",
    "run_scenario",
    "simulate",
    "simulate_formation",
    "trajectory_metrics",
]
