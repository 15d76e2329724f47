"""Recorded rollouts and scenario results: plain Python containers around NumPy arrays.

The native module builds these from Rust-owned buffers (handed to NumPy without a copy); they
can also be built by hand, e.g. from arrays loaded from disk, and their metrics are computed by
the Rust metrics function either way.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import ShapeError

__all__ = ["RunResult", "ScenarioResult", "Trajectory"]


def _array(name: str, value: Any, dtype: type[np.generic], ndim: int) -> NDArray[Any]:
    arr = np.asarray(value)
    if arr.dtype != np.dtype(dtype):
        raise ShapeError(f"`{name}`: expected dtype {np.dtype(dtype).name}, got {arr.dtype.name}")
    if arr.ndim != ndim:
        raise ShapeError(f"`{name}`: expected a {ndim}-D array, got shape {arr.shape}")
    return arr


class Trajectory:
    """A recorded rollout of ``N`` environments over ``T`` recorded steps.

    Attributes (array conventions of the design):

    - ``t`` ``(T+1,)`` float64: sample times [s];
    - ``x`` ``(T+1, N, nx)`` float64: states;
    - ``u`` ``(T, N, nu)`` float64: inputs, ``u[k]`` applied over ``[t[k], t[k+1])``;
    - ``status`` ``(T, N)`` uint8: control status codes (names in ``nonholo.STATUS_NAMES``);
    - ``mode`` ``(T, N)`` uint8: the controller's branch code per step (e.g. a supervisor's
      TRACK / AVOID mode; each controller documents its codes); zeros for single-law controllers;
    - ``err`` ``(T+1, N, 2)`` float64: tracking error ``r - p`` of the point each controller
      tracks (the look-ahead point for feedback linearisation, the position otherwise);
    - ``reference`` ``(T+1, 2)`` float64: reference positions;
    - ``dt`` float: period between recorded samples (``dt * stride``);
    - ``state_names``, ``input_names``: component names (``["x", "y", "theta"]``, ``["v", "omega"]``);
    - ``halts``: environments the simulator halted, as ``(env, step, reason)``;
    - ``contacts``: ``None`` without obstacles, else the collision monitor's record (every
      simulated step is checked): ``{"robot_radius": float, "clearance": (T+1, N) float64 (signed
      distance of the robot disc to the nearest obstacle per recorded sample), "min_clearance":
      (N,), "collisions": (N,) contact onsets, "time_in_collision": (N,) [s], "events": [(env,
      step, time, obstacle), ...]}``.
    """

    __slots__ = (
        "contacts",
        "dt",
        "err",
        "halts",
        "input_names",
        "mode",
        "reference",
        "state_names",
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
    halts: list[tuple[int, int, str]]
    contacts: dict[str, Any] | None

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
        halts: Iterable[tuple[int, int, str]] = (),
        contacts: dict[str, Any] | None = None,
        mode: NDArray[np.uint8] | None = None,
    ) -> None:
        self.t = _array("t", t, np.float64, 1)
        self.x = _array("x", x, np.float64, 3)
        self.u = _array("u", u, np.float64, 3)
        self.status = _array("status", status, np.uint8, 2)
        self.mode = np.zeros_like(self.status) if mode is None else _array("mode", mode, np.uint8, 2)
        self.err = _array("err", err, np.float64, 3)
        self.reference = _array("reference", reference, np.float64, 2)
        t1, n, nx = self.t.shape[0], self.x.shape[1], self.x.shape[2]
        nu = self.u.shape[2]
        expected = {
            "x": (self.x.shape, (t1, n, nx)),
            "u": (self.u.shape, (t1 - 1, n, nu)),
            "status": (self.status.shape, (t1 - 1, n)),
            "mode": (self.mode.shape, (t1 - 1, n)),
            "err": (self.err.shape, (t1, n, 2)),
            "reference": (self.reference.shape, (t1, 2)),
        }
        if t1 < 1:
            raise ShapeError("`t`: expected at least one sample, got shape (0,)")
        for name, (got, want) in expected.items():
            if got != want:
                raise ShapeError(f"`{name}`: expected shape {want}, got {got}")
        self.dt = float(dt)
        self.state_names = [str(s) for s in state_names]
        self.input_names = [str(s) for s in input_names]
        if len(self.state_names) != nx:
            raise ShapeError(f"`state_names`: expected {nx} names, got {len(self.state_names)}")
        if len(self.input_names) != nu:
            raise ShapeError(f"`input_names`: expected {nu} names, got {len(self.input_names)}")
        self.halts = [(int(e), int(k), str(r)) for e, k, r in halts]
        self.contacts = None if contacts is None else dict(contacts)

    @property
    def n_envs(self) -> int:
        """Number of environments ``N``."""
        return int(self.x.shape[1])

    @property
    def n_steps(self) -> int:
        """Number of recorded steps ``T`` (``len(t) - 1``)."""
        return int(self.t.shape[0] - 1)

    def metrics(self, settle_threshold: float = 0.05) -> dict[str, NDArray[np.float64]]:
        """Every metric of every environment: metric name -> float64 array ``(N,)``.

        Keys: ``rms_ex``, ``rms_ey``, ``mae_*``, ``mse_*``, ``max_*`` of the error components and of
        each input (``rms_v``, ``rms_omega``, ...), ``final_error``, ``max_error``,
        ``settling_time`` (time after which ``|err|`` stays below ``settle_threshold`` [m]; ``inf``
        if never), ``control_effort``, ``delta_u_rms``, ``halted`` (1.0 or 0.0), and from the
        collision monitor ``min_clearance`` [m] (``inf`` without obstacles), ``collisions``
        (contact onsets) and ``time_in_collision`` [s].
        """
        from ._native import trajectory_metrics

        return trajectory_metrics(self, settle_threshold)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def __repr__(self) -> str:
        return (
            f"Trajectory(n_envs={self.n_envs}, n_steps={self.n_steps}, dt={self.dt!r}, "
            f"t=[{float(self.t[0])!r}, {float(self.t[-1])!r}], halts={len(self.halts)})"
        )


@dataclass(frozen=True)
class RunResult:
    """One run of a scenario: a controller label, its kind, the robot index and its metrics."""

    controller: str
    kind: str
    robot: int
    metrics: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class ScenarioResult:
    """The outcome of a scenario: per-run metrics and one trajectory per controller label.

    ``runs`` has one entry per (controller, robot), controllers in file order, robots in row
    order; ``trajectories`` maps each controller label to its batch trajectory (robots along the
    batch axis).
    """

    name: str
    description: str
    runs: list[RunResult]
    trajectories: dict[str, Trajectory]
    seed: int = 0
    json: str = field(repr=False, default="")
    obstacles: list[dict[str, Any]] = field(default_factory=list, repr=False)
    robot_radius: float = 0.0

    def to_json(self) -> str:
        """The result as JSON, as written by the Rust scenario layer: ``{"scenario", "description",
        "seed", "runs": [{"controller", "kind", "robot", "metrics"}]}`` (non-finite metrics are
        ``null``; trajectories are not included)."""
        return self.json
