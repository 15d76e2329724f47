"""Recorded rollouts and scenario results: plain Python containers around NumPy arrays.

The native module builds these from Rust-owned buffers (handed to NumPy without a copy); they
can also be built by hand, e.g. from arrays loaded from disk, and their metrics are computed by
the Rust metrics function either way.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, TypeVar, cast

import numpy as np
from numpy.typing import NDArray

from .errors import ShapeError

__all__ = ["RunResult", "ScenarioResult", "Trajectory", "folded"]

_T = TypeVar("_T")


def _array(name: str, value: Any, dtype: type[np.generic], ndim: int) -> NDArray[Any]:
    arr = np.asarray(value)
    if arr.dtype != np.dtype(dtype):
        raise ShapeError(f"`{name}`: expected dtype {np.dtype(dtype).name}, got {arr.dtype.name}")
    if arr.ndim != ndim:
        raise ShapeError(f"`{name}`: expected a {ndim}-D array, got shape {arr.shape}")
    return arr


class Trajectory:
    """A recorded rollout of ``N`` environments (``K`` agents each) over ``T`` recorded steps.

    Attributes (array conventions of the design; with ``K > 1`` agents per environment an agent
    axis follows the environment axis, e.g. ``x (T+1, N, K, nx)``):

    - ``t`` ``(T+1,)`` float64: sample times [s];
    - ``x`` ``(T+1, N, nx)`` float64: states;
    - ``u`` ``(T, N, nu)`` float64: inputs, ``u[k]`` applied over ``[t[k], t[k+1])``;
    - ``status`` ``(T, N)`` uint8: control status codes (names in ``nonholo.STATUS_NAMES``);
    - ``mode`` ``(T, N)`` uint8: the controller's branch code per step (e.g. a supervisor's
      TRACK / AVOID mode; names in ``nonholo.registry()``); zeros for single-law controllers;
    - ``err`` ``(T+1, N, 2)`` float64: tracking error ``r - p`` of the point each controller
      tracks (the look-ahead point for feedback linearisation, the position otherwise);
    - ``reference`` ``(T+1, 2)`` float64: reference positions, or ``(T+1, N, 2)`` /
      ``(T+1, N, K, 2)`` when the robots track different (shifted or per-agent) references;
    - ``dt`` float: period between recorded samples (``dt * stride``);
    - ``state_names``, ``input_names``: component names (``["x", "y", "theta"]``, ``["v", "omega"]``);
      ``state_units``, ``input_units``: their units (``"m"``, ``"rad"``, ``"m/s"``, ...);
    - ``n_agents``: agents per environment ``K`` (:meth:`fold_agents` folds them into the robot
      axis: robot ``env·K + agent``);
    - ``halts``: robots the simulator halted, as ``(env, step, reason, agent)``;
    - ``contacts``: ``None`` without obstacles, else the collision monitor's record (every
      simulated step is checked): ``{"robot_radius": float, "clearance": (T+1, N) float64 (signed
      distance of the robot disc to the nearest obstacle per recorded sample), "min_clearance":
      (N,), "collisions": (N,) contact onsets, "time_in_collision": (N,) [s], "events": [(env,
      agent, step, time, obstacle), ...]}``;
    - ``robot_contacts``: ``None`` with one agent, else the same record between the robots of an
      environment (``clearance``: distance of the robot discs to the nearest other robot; the
      events name the other agent).
    """

    __slots__ = (
        "contacts",
        "dt",
        "err",
        "halts",
        "input_names",
        "input_units",
        "mode",
        "n_agents",
        "reference",
        "robot_contacts",
        "state_names",
        "state_units",
        "status",
        "t",
        "u",
        "x",
    )

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    u: NDArray[np.float64]
    status: NDArray[np.uint8]
    mode: NDArray[np.uint8]
    err: NDArray[np.float64]
    reference: NDArray[np.float64]
    dt: float
    state_names: list[str]
    input_names: list[str]
    state_units: list[str]
    input_units: list[str]
    n_agents: int
    halts: list[tuple[int, int, str, int]]
    contacts: dict[str, Any] | None
    robot_contacts: dict[str, Any] | None

    def __init__(
        self,
        t: NDArray[np.float64],
        x: NDArray[np.float64],
        u: NDArray[np.float64],
        status: NDArray[np.uint8],
        err: NDArray[np.float64],
        reference: NDArray[np.float64],
        dt: float,
        state_names: Sequence[str],
        input_names: Sequence[str],
        halts: Iterable[Sequence[Any]] = (),
        contacts: dict[str, Any] | None = None,
        mode: NDArray[np.uint8] | None = None,
        *,
        n_agents: int = 1,
        state_units: Sequence[str] | None = None,
        input_units: Sequence[str] | None = None,
        robot_contacts: dict[str, Any] | None = None,
    ) -> None:
        self.n_agents = int(n_agents)
        if self.n_agents < 1:
            raise ShapeError(f"`n_agents`: must be >= 1, got {n_agents}")
        extra = 0 if self.n_agents == 1 else 1
        self.t = _array("t", t, np.float64, 1)
        self.x = _array("x", x, np.float64, 3 + extra)
        self.u = _array("u", u, np.float64, 3 + extra)
        self.status = _array("status", status, np.uint8, 2 + extra)
        self.mode = np.zeros_like(self.status) if mode is None else _array("mode", mode, np.uint8, 2 + extra)
        self.err = _array("err", err, np.float64, 3 + extra)
        ref = np.asarray(reference)
        per_robot = ref.ndim > 2
        self.reference = _array("reference", ref, np.float64, 3 + extra if per_robot else 2)
        if self.t.shape[0] < 1:
            raise ShapeError("`t`: expected at least one sample, got shape (0,)")
        t1, n, nx = self.t.shape[0], self.x.shape[1], self.x.shape[-1]
        nu = self.u.shape[-1]
        robots = (n,) if self.n_agents == 1 else (n, self.n_agents)
        expected = {
            "x": (self.x.shape, (t1, *robots, nx)),
            "u": (self.u.shape, (t1 - 1, *robots, nu)),
            "status": (self.status.shape, (t1 - 1, *robots)),
            "mode": (self.mode.shape, (t1 - 1, *robots)),
            "err": (self.err.shape, (t1, *robots, 2)),
            "reference": (self.reference.shape, (t1, *robots, 2) if per_robot else (t1, 2)),
        }
        for name, (got, want) in expected.items():
            if got != want:
                raise ShapeError(f"`{name}`: expected shape {want}, got {got}")
        self.dt = float(dt)
        self.state_names = [str(s) for s in state_names]
        self.input_names = [str(s) for s in input_names]
        self.state_units = [str(s) for s in state_units] if state_units is not None else [""] * nx
        self.input_units = [str(s) for s in input_units] if input_units is not None else [""] * nu
        for name, names, size in (
            ("state_names", self.state_names, nx),
            ("input_names", self.input_names, nu),
            ("state_units", self.state_units, nx),
            ("input_units", self.input_units, nu),
        ):
            if len(names) != size:
                raise ShapeError(f"`{name}`: expected {size} entries, got {len(names)}")
        self.halts = [_halt(h) for h in halts]
        self.contacts = None if contacts is None else dict(contacts)
        self.robot_contacts = None if robot_contacts is None else dict(robot_contacts)

    @property
    def n_envs(self) -> int:
        """Number of environments ``N``."""
        return int(self.x.shape[1])

    @property
    def n_steps(self) -> int:
        """Number of recorded steps ``T`` (``len(t) - 1``)."""
        return int(self.t.shape[0] - 1)

    def metrics(self, settle_threshold: float = 0.05) -> dict[str, NDArray[np.float64]]:
        """Every metric of every robot: metric name -> float64 array ``(N,)`` (``(N, K)`` with
        several agents per environment).

        Keys: ``rms_ex``, ``rms_ey``, ``mae_*``, ``mse_*``, ``max_*`` of the error components and of
        each input (``rms_v``, ``rms_omega``, ...), ``final_error``, ``max_error``,
        ``settling_time`` (time after which ``|err|`` stays below ``settle_threshold`` [m]; ``inf``
        if never), ``control_effort``, ``delta_u_rms``, ``halted`` (1.0 or 0.0), from the
        collision monitor ``min_clearance`` [m] (``inf`` without obstacles), ``collisions``
        (contact onsets) and ``time_in_collision`` [s], and with several agents
        ``min_robot_clearance`` [m] and ``robot_collisions``.
        """
        from ._native import trajectory_metrics

        return trajectory_metrics(self, settle_threshold)

    def fold_agents(self) -> Trajectory:
        """The same rollout with the agent axis folded into the robot axis.

        With ``K = n_agents > 1``, the ``N`` environments of ``K`` agents become ``N·K`` robots
        of one agent each: robot ``env·K + agent`` is agent ``agent`` of environment ``env``, so
        ``folded.x[:, env * K + agent] == x[:, env, agent]`` (likewise ``u``, ``status``,
        ``mode``, ``err``). A per-robot reference ``(T+1, N, K, 2)`` becomes ``(T+1, N·K, 2)``
        (a shared ``(T+1, 2)`` one stays shared); ``halts`` become ``(env·K + agent, step,
        reason, 0)``; the ``contacts`` and ``robot_contacts`` arrays ``(T+1, N, K)`` / ``(N, K)``
        become ``(T+1, N·K)`` / ``(N·K,)``, their events ``(env·K + agent, 0, step, time,
        other)``, where the other robot of a ``robot_contacts`` event is folded the same way
        (``env·K + other``). The folded trajectory has ``n_agents == 1`` and keeps its
        ``robot_contacts``. The arrays are reshaped views where NumPy allows it (no copy).

        Returns ``self`` when there is one agent per environment: nothing to fold (a per-robot
        reference ``(T+1, N, 2)`` stays as it is).
        """
        k = self.n_agents
        if k == 1:
            return self
        n = self.n_envs

        def fold(a: NDArray[Any]) -> NDArray[Any]:
            return a.reshape(a.shape[0], n * k, *a.shape[3:])

        return Trajectory(
            self.t,
            fold(self.x),
            fold(self.u),
            fold(self.status),
            fold(self.err),
            self.reference if self.reference.ndim == 2 else fold(self.reference),
            self.dt,
            self.state_names,
            self.input_names,
            [(env * k + agent, step, reason, 0) for env, step, reason, agent in self.halts],
            _fold_contacts(self.contacts, n, k, robots=False),
            fold(self.mode),
            n_agents=1,
            state_units=self.state_units,
            input_units=self.input_units,
            robot_contacts=_fold_contacts(self.robot_contacts, n, k, robots=True),
        )

    def save(self, path: str | Path) -> Path:
        """Writes the trajectory, every attribute of it, to ``path`` (one compressed NumPy
        ``.npz`` archive, written under exactly that name) and returns the path.

        :meth:`load` reads it back bit for bit; the layout (format version, entries) is described
        in ``nonholo._results_io``. Raises :class:`UnsupportedError` for a collision record entry
        that cannot be stored without pickling (an object array, say)."""
        from ._results_io import save_trajectory

        return save_trajectory(self, path)

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """The trajectory of a file written by :meth:`save` (read with ``allow_pickle=False``,
        checked by ``__init__``).

        Raises ``FileNotFoundError`` for a missing file, :class:`ParameterError` for a file that is
        not a nonholo trajectory (another kind of file, a missing entry, another format version)
        and :class:`ShapeError` for arrays of the wrong shape or dtype."""
        from ._results_io import load_trajectory

        return load_trajectory(path, cls)

    def to_pandas(self) -> Any:
        """The trajectory as a tidy (long) ``pandas.DataFrame``: one row per (sample, environment
        [, agent]), rows in sample order, then environment, then agent.

        Columns: ``t``, ``env``, ``agent`` (only with ``n_agents > 1``), one per state name
        (``x``, ``y``, ``theta``, ...), one per input name (``v``, ``omega``, ...; ``NaN`` on the
        last sample, which has no input; a name already taken by a state gets a ``u_`` prefix),
        ``err_x``, ``err_y`` (``r - p``), ``ref_x``, ``ref_y`` (the robot's reference), ``status``
        and ``mode`` (nullable ``UInt8``, ``<NA>`` on the last sample), and ``clearance`` /
        ``robot_clearance`` when the trajectory has a ``contacts`` / ``robot_contacts`` record.

        Raises ``ImportError`` naming ``pandas`` when it is not installed."""
        from ._results_io import trajectory_frame

        return trajectory_frame(self)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def __repr__(self) -> str:
        agents = f", n_agents={self.n_agents}" if self.n_agents > 1 else ""
        return (
            f"Trajectory(n_envs={self.n_envs}{agents}, n_steps={self.n_steps}, dt={self.dt!r}, "
            f"t=[{float(self.t[0])!r}, {float(self.t[-1])!r}], halts={len(self.halts)})"
        )


def _halt(h: Sequence[Any]) -> tuple[int, int, str, int]:
    """A halt record ``(env, step, reason[, agent])`` as a 4-tuple."""
    if len(h) not in (3, 4):
        raise ShapeError(f"`halts`: expected (env, step, reason[, agent]) tuples, got {tuple(h)!r}")
    agent = int(h[3]) if len(h) == 4 else 0
    return (int(h[0]), int(h[1]), str(h[2]), agent)


def _fold_contacts(contacts: dict[str, Any] | None, n: int, k: int, *, robots: bool) -> dict[str, Any] | None:
    """A collision monitor's record with the agent axis folded (see :meth:`Trajectory.fold_agents`):
    arrays ending in ``(N, K)`` end in ``(N·K,)``; events ``(env, agent, step, time, other)``
    become ``(env·K + agent, 0, step, time, other)``, ``other`` folded too when it is a robot."""
    if contacts is None:
        return None
    out: dict[str, Any] = {}
    for key, value in contacts.items():
        if isinstance(value, np.ndarray) and value.ndim >= 2 and value.shape[-2:] == (n, k):
            value = value.reshape(*value.shape[:-2], n * k)
        elif key == "events":
            value = [
                (env * k + agent, 0, step, time, env * k + other if robots else other)
                for env, agent, step, time, other in value
            ]
        out[key] = value
    return out


def folded(result: _T) -> _T:
    """``result.fold_agents()`` (a :class:`ScenarioResult` or :class:`Trajectory` with the agent
    axis folded into the robot axis), or ``result`` itself when it has no such method (e.g. a
    hand-made result with one agent per environment). The entry points of the plots and the
    report call it, so the rest of their code sees one robot axis."""
    fold = getattr(result, "fold_agents", None)
    return cast(_T, fold()) if callable(fold) else result


@dataclass(frozen=True)
class RunResult:
    """One run of a scenario: a controller label, the kind of the robot's law (a wrapped law's
    own kind, with the wrappers in ``wrappers``, outermost first), the robot (environment) index,
    the agent index (``None`` with one agent per environment) and its metrics."""

    controller: str
    kind: str
    robot: int
    metrics: dict[str, float] = field(default_factory=dict)
    agent: int | None = None
    wrappers: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class ScenarioResult:
    """The outcome of a scenario: per-run metrics and one trajectory per controller label.

    ``runs`` has one entry per (controller, robot[, agent]), controllers in file order, robots in
    row order; ``trajectories`` maps each controller label to its batch trajectory (robots along
    the batch axis). ``control`` is how the control was applied (``"held"`` or
    ``"every_stage"``), ``n_agents`` the agents per environment and ``mode_names`` the names of
    each controller label's mode codes (from the registry). :meth:`fold_agents` gives the same
    result with one robot per (environment, agent), as the plots and the report show it.
    """

    name: str
    description: str
    runs: list[RunResult]
    trajectories: dict[str, Trajectory]
    seed: int = 0
    json: str = field(repr=False, default="")
    obstacles: list[dict[str, Any]] = field(default_factory=list, repr=False)
    robot_radius: float = 0.0
    control: str = "held"
    n_agents: int = 1
    mode_names: dict[str, list[str]] = field(default_factory=dict, repr=False)

    def fold_agents(self) -> ScenarioResult:
        """The same result with the agent axis folded into the robot axis.

        Every trajectory is :meth:`Trajectory.fold_agents`-ed, and every run of agent ``a`` of
        environment ``e`` becomes the run of robot ``e·K + a`` (``K = n_agents``) with ``agent =
        None``, so ``run.robot`` indexes the folded trajectories' robot axis. ``n_agents`` stays
        ``K`` (the scenario's agents per environment): robot ``r`` of the folded result is agent
        ``r % K`` of environment ``r // K``. ``to_json`` is unchanged (the scenario layer's record,
        ``robot`` = environment and ``agent``). Folding a folded result (or one with one agent
        per environment) returns it unchanged.
        """
        k = self.n_agents
        trajectories = {label: traj.fold_agents() for label, traj in self.trajectories.items()}
        runs = [
            run if run.agent is None else replace(run, robot=run.robot * k + run.agent, agent=None)
            for run in self.runs
        ]
        same_trajectories = all(a is b for a, b in zip(trajectories.values(), self.trajectories.values()))
        if same_trajectories and all(a is b for a, b in zip(runs, self.runs)):
            return self
        return replace(self, runs=runs, trajectories=trajectories)

    def to_json(self, series: bool = False) -> str:
        """The result as JSON, as written by the Rust scenario layer: ``{"scenario", "description",
        "seed", "runs": [{"controller", "kind", ["wrappers",] "robot", ["agent",] "metrics"}]}``
        (non-finite metrics are ``null``; trajectories are not included).

        With ``series=True`` the same keys plus ``"series"``: controller label -> ``{"state_names",
        "input_names", "t", "x", "u", "err"[, "clearance"][, "robot_clearance"]}``, each array as
        nested lists in the trajectory's layout (``x (T+1, N[, K], nx)``, ``clearance (T+1, N[,
        K])`` when there are obstacles, ``robot_clearance`` with several agents), non-finite
        values ``null``; written compact (no indentation)."""
        if not series:
            return self.json
        from ._results_io import series_json

        return series_json(self)

    def to_pandas(self) -> Any:
        """Every trajectory's :meth:`Trajectory.to_pandas` frame in one ``pandas.DataFrame``, with a
        ``controller`` column (the label) first; controllers in result order. ``env`` (and
        ``agent``) match ``RunResult.robot`` (and ``RunResult.agent``) of :attr:`runs`.

        Raises ``ImportError`` naming ``pandas`` when it is not installed."""
        from ._results_io import result_frame

        return result_frame(self)
