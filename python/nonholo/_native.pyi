"""Type stubs of the native extension ``nonholo._native`` (checked by ``mypy.stubtest``).

Array arguments are float64 NumPy arrays (any strides) or Python sequences of numbers; NumPy
arrays of another dtype raise ``ShapeError``. One row ``(n,)`` gives 1-D results, a batch
``(N, n)`` 2-D ones.
"""

import os
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any, Literal, final

import numpy as np
from numpy.typing import NDArray
from typing_extensions import Self, TypeAlias

from nonholo._trajectory import ScenarioResult, Trajectory

_F64: TypeAlias = NDArray[np.float64]
_Rows: TypeAlias = _F64 | Sequence[float] | Sequence[Sequence[float]]
_Pair: TypeAlias = tuple[float, float] | Sequence[float] | _F64
_Times: TypeAlias = float | _F64 | Sequence[float]
_Integrator: TypeAlias = Literal["euler", "rk4", "exact"]
_Model: TypeAlias = Unicycle | DiffDrive | SphericalRobot
_Reference: TypeAlias = Circle | Diamond | Spiral | Lemniscate | Waypoints
_Controller: TypeAlias = (
    FeedbackLinearization | PidHeading | LinearMpc | TaylorPredictive | SphericalFl | TorqueCascade
)
_SphericalLaw: TypeAlias = TaylorPredictive | SphericalFl
_TrackingPoint: TypeAlias = Literal["centre", "lean_aware"] | str | dict[str, float | str]
_Obstacles: TypeAlias = ObstacleField | Iterable[Obstacle]
_Points: TypeAlias = _F64 | Sequence[Sequence[float]]
_Vec: TypeAlias = Sequence[float] | _F64
_PathLike: TypeAlias = str | os.PathLike[str]
_Csc: TypeAlias = tuple[_F64, NDArray[np.int64], NDArray[np.int64], tuple[int, int]]

__all__ = [
    "STATUS_NAMES",
    "BatchSim",
    "Circle",
    "Diamond",
    "DiffDrive",
    "ExplicitMpc",
    "FeedbackLinearization",
    "Lemniscate",
    "LinearMpc",
    "Motion",
    "MpcSolution",
    "Obstacle",
    "ObstacleField",
    "PidHeading",
    "Scenario",
    "SolveInfo",
    "SphericalFl",
    "SphericalRobot",
    "Spiral",
    "TaylorPredictive",
    "TorqueCascade",
    "Unicycle",
    "Waypoints",
    "__version__",
    "builtin_source",
    "list_scenarios",
    "load_scenario",
    "run_scenario",
    "simulate",
    "trajectory_metrics",
]

__version__: str
STATUS_NAMES: tuple[str, ...]

# ---- models ----

@final
class Unicycle:
    """Unicycle kinematics with box input bounds."""

    def __new__(cls, v_min: float = ..., v_max: float = ..., omega_max: float = ...) -> Self: ...
    def step(self, x: _Rows, u: _Rows, dt: float, integrator: _Integrator | str = "rk4") -> _F64: ...
    def derivative(self, x: _Rows, u: _Rows) -> _F64: ...
    def jacobians(self, x: _Rows, u: _Rows) -> tuple[_F64, _F64]: ...
    def saturate(self, u: _Rows) -> tuple[_F64, bool | NDArray[np.bool_]]: ...
    @property
    def v_min(self) -> float: ...
    @property
    def v_max(self) -> float: ...
    @property
    def omega_max(self) -> float: ...
    @property
    def name(self) -> str: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def input_names(self) -> list[str]: ...
    @property
    def state_units(self) -> list[str]: ...
    @property
    def input_units(self) -> list[str]: ...
    def __getnewargs__(self) -> tuple[float, float, float]: ...

@final
class DiffDrive:
    """Differential-drive robot: unicycle kinematics realised by two wheel speeds."""

    def __new__(
        cls, wheel_radius: float = 0.025, half_width: float = 0.06, wheel_speed_max: float = 27.0
    ) -> Self: ...
    def step(self, x: _Rows, u: _Rows, dt: float, integrator: _Integrator | str = "rk4") -> _F64: ...
    def derivative(self, x: _Rows, u: _Rows) -> _F64: ...
    def jacobians(self, x: _Rows, u: _Rows) -> tuple[_F64, _F64]: ...
    def saturate(self, u: _Rows) -> tuple[_F64, bool | NDArray[np.bool_]]: ...
    def wheel_speeds(self, u: _Rows) -> _F64: ...
    def body_velocity(self, w: _Rows) -> _F64: ...
    @property
    def wheel_radius(self) -> float: ...
    @property
    def half_width(self) -> float: ...
    @property
    def wheel_speed_max(self) -> float: ...
    @property
    def name(self) -> str: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def input_names(self) -> list[str]: ...
    @property
    def state_units(self) -> list[str]: ...
    @property
    def input_units(self) -> list[str]: ...
    def __getnewargs__(self) -> tuple[float, float, float]: ...

# ---- references ----

@final
class Circle:
    """Circle of ``radius`` about ``center`` at angular rate ``omega`` from ``phase``."""

    def __new__(
        cls, radius: float, omega: float, center: _Pair | None = None, phase: float = 0.0
    ) -> Self: ...
    def sample(self, t: _Times) -> tuple[_F64, _F64, _F64]: ...
    @property
    def radius(self) -> float: ...
    @property
    def omega(self) -> float: ...
    @property
    def center(self) -> tuple[float, float]: ...
    @property
    def phase(self) -> float: ...
    def __getnewargs__(self) -> tuple[float, float, tuple[float, float], float]: ...

@final
class Diamond:
    """Square rotated by 45° (vertices ``(±a, 0)``, ``(0, ±a)``), one lap per ``2π/|omega|``."""

    def __new__(
        cls,
        a: float,
        omega: float,
        center: _Pair | None = None,
        timing: Literal["smooth", "constant_speed"] | str = "smooth",
    ) -> Self: ...
    def sample(self, t: _Times) -> tuple[_F64, _F64, _F64]: ...
    @property
    def a(self) -> float: ...
    @property
    def omega(self) -> float: ...
    @property
    def center(self) -> tuple[float, float]: ...
    @property
    def timing(self) -> str: ...
    @property
    def period(self) -> float: ...
    def __getnewargs__(self) -> tuple[float, float, tuple[float, float], str]: ...

@final
class Spiral:
    """Archimedean spiral ``center + (r0 + c t) [cos ωt, sin ωt]``."""

    def __new__(cls, r0: float, c: float, omega: float, center: _Pair | None = None) -> Self: ...
    def sample(self, t: _Times) -> tuple[_F64, _F64, _F64]: ...
    @property
    def r0(self) -> float: ...
    @property
    def c(self) -> float: ...
    @property
    def omega(self) -> float: ...
    @property
    def center(self) -> tuple[float, float]: ...
    def __getnewargs__(self) -> tuple[float, float, float, tuple[float, float]]: ...

@final
class Lemniscate:
    """Lemniscate of Gerono ``center + [a sin ωt, (a/2) sin 2ωt]``."""

    def __new__(cls, a: float, omega: float, center: _Pair | None = None) -> Self: ...
    def sample(self, t: _Times) -> tuple[_F64, _F64, _F64]: ...
    @property
    def a(self) -> float: ...
    @property
    def omega(self) -> float: ...
    @property
    def center(self) -> tuple[float, float]: ...
    @property
    def period(self) -> float: ...
    def __getnewargs__(self) -> tuple[float, float, tuple[float, float]]: ...

@final
class Waypoints:
    """Timed waypoints ``points (n, 2)`` at ``times (n,)``; linear or natural cubic spline."""

    def __new__(
        cls, points: _F64 | Sequence[Sequence[float]], times: _F64 | Sequence[float], smooth: bool = False
    ) -> Self: ...
    def sample(self, t: _Times) -> tuple[_F64, _F64, _F64]: ...
    @property
    def points(self) -> _F64: ...
    @property
    def times(self) -> _F64: ...
    @property
    def smooth(self) -> bool: ...
    def __len__(self) -> int: ...
    def __getnewargs__(self) -> tuple[_F64, _F64, bool]: ...

# ---- controllers ----

@final
class FeedbackLinearization:
    """Feedback linearisation of the look-ahead point (stateless)."""

    def __new__(cls, model: _Model, lookahead: float = 0.1, gains: tuple[float, float] = ...) -> Self: ...
    def control(
        self, x: _Rows, t: float, reference: _Reference, dt: float = 0.01
    ) -> tuple[_F64, int | NDArray[np.uint8]]: ...
    def lookahead_point(self, x: _Rows) -> _F64: ...
    def reset(self) -> None: ...
    @property
    def lookahead(self) -> float: ...
    @property
    def gains(self) -> tuple[float, float]: ...
    @property
    def model(self) -> _Model: ...

@final
class PidHeading:
    """PID heading control at constant speed, one memory per row."""

    def __new__(
        cls,
        model: _Model,
        kp: float = 4.0,
        ki: float = 0.2,
        kd: float = 0.05,
        i_max: float = 0.5,
        speed: float = 0.45,
    ) -> Self: ...
    def control(
        self, x: _Rows, t: float, reference: _Reference, dt: float = 0.01
    ) -> tuple[_F64, int | NDArray[np.uint8]]: ...
    def reset(self) -> None: ...
    @property
    def n_rows(self) -> int: ...
    @property
    def integral(self) -> _F64: ...
    @property
    def prev_error(self) -> _F64: ...
    @property
    def kp(self) -> float: ...
    @property
    def ki(self) -> float: ...
    @property
    def kd(self) -> float: ...
    @property
    def i_max(self) -> float: ...
    @property
    def speed(self) -> float: ...
    @property
    def model(self) -> _Model: ...

# ---- spherical robot ----

@final
class SphericalRobot:
    """The pendulum-driven spherical robot: Model O ("level") or L ("lean"), torque or velocity
    inputs (state ``[x, y, psi, beta, phi(, beta_dot, phi_dot)]``)."""

    def __new__(
        cls,
        model: Literal["level", "lean"] | str = "level",
        inputs: Literal["torque", "velocity"] | str = "torque",
        radius: float = 0.15,
        shell_mass: float = 1.0,
        shell_inertia: float = 0.014,
        pendulum_mass: float = 1.0,
        pendulum_offset: float = 0.05,
        frame_inertia: float = 0.002,
        gravity: float = 9.81,
        platform_heading: float = 0.0,
        tau_max: float = ...,
    ) -> Self: ...
    def step(self, x: _Rows, u: _Rows, dt: float, integrator: _Integrator | str = "rk4") -> _F64:
        """One integration step; ``x`` ``(nx,)`` or ``(N, nx)``, ``u`` batched like ``x``."""
    def derivative(self, x: _Rows, u: _Rows) -> _F64:
        """The state derivative ``f(x, u)``, shaped like ``x``."""
    def saturate(self, u: _Rows) -> tuple[_F64, bool | NDArray[np.bool_]]:
        """Clips torques to ``|tau_j| <= tau_max``: ``(u_clipped, clipped)``."""
    def s_matrix(self, q: _Rows) -> _F64:
        """``S(q)`` ``(5, 2)`` / ``(N, 5, 2)`` of ``dq/dt = S(q) v``."""
    def position_map(self, q: _Rows) -> _F64:
        """``G(q)`` ``(2, 2)`` / ``(N, 2, 2)``: rows 1-2 of ``S``."""
    def position_map_inverse(self, q: _Rows) -> _F64:
        """``G(q)^-1``; ``SolverError`` outside Model L's valid domain."""
    def constraint_matrix(self, q: _Rows) -> _F64:
        """``A(q)`` ``(3, 5)`` / ``(N, 3, 5)`` of ``A dq/dt = 0``."""
    def mass_matrix(self, q: _Rows) -> _F64:
        """``M(q)`` ``(5, 5)`` / ``(N, 5, 5)`` of the unconstrained Lagrangian."""
    def bias(self, q: _Rows, qdot: _Rows) -> _F64:
        """``n(q, dq/dt)`` ``(5,)`` / ``(N, 5)``: Coriolis/centripetal + gravity."""
    def input_matrix(self) -> _F64:
        """``B = [0; I2]`` ``(5, 2)``."""
    def reduced_mass(self, q: _Rows) -> _F64:
        """``Mbar(q) = S^T M S`` ``(2, 2)`` / ``(N, 2, 2)``."""
    def reduced_bias(self, q: _Rows, v: _Rows) -> _F64:
        """``nbar(q, v)`` ``(2,)`` / ``(N, 2)``."""
    def energy(self, q: _Rows, v: _Rows) -> float | _F64:
        """``1/2 v^T Mbar v + U(q)`` [J]."""
    def lean_margin(self, q: _Rows) -> float | _F64:
        """``|cos phi|`` (Model L, valid when > 0.05); 1 for Model O."""
    @property
    def model(self) -> str: ...
    @property
    def inputs(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def nx(self) -> int: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def input_names(self) -> list[str]: ...
    @property
    def state_units(self) -> list[str]: ...
    @property
    def input_units(self) -> list[str]: ...
    @property
    def radius(self) -> float: ...
    @property
    def shell_mass(self) -> float: ...
    @property
    def shell_inertia(self) -> float: ...
    @property
    def pendulum_mass(self) -> float: ...
    @property
    def pendulum_offset(self) -> float: ...
    @property
    def frame_inertia(self) -> float: ...
    @property
    def gravity(self) -> float: ...
    @property
    def platform_heading(self) -> float: ...
    @property
    def tau_max(self) -> float: ...
    @property
    def rolling_inertia(self) -> float: ...
    def __getnewargs__(
        self,
    ) -> tuple[str, str, float, float, float, float, float, float, float, float, float]: ...

@final
class TaylorPredictive:
    """Taylor-series predictive law (the paper's "MPC"): ``u = (h^2 G^T G + w_u I)^-1 h G^T Ebar``."""

    def __new__(
        cls,
        robot: SphericalRobot,
        horizon: float = 0.5,
        control_weight: float = 0.0,
        tracking_point: _TrackingPoint | None = None,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
        eta: float = 4.0,
        sigma: float = 2.0,
    ) -> Self: ...
    def control(
        self, x: _Rows, t: float, reference: _Reference, dt: float = 0.01
    ) -> tuple[_F64, int | NDArray[np.uint8]]:
        """``(v_d, status)`` for configurations ``x`` ``(5,)`` / ``(N, 5)``."""
    def repulsive_force(self, q: _Rows, t: float = 0.0) -> _F64:
        """The repulsive field ``F`` on each centre (zeros without obstacles)."""
    def reset(self) -> None: ...
    @property
    def horizon(self) -> float: ...
    @property
    def control_weight(self) -> float: ...
    @property
    def tracking_point(self) -> str | dict[str, float | str]: ...
    @property
    def obstacles(self) -> ObstacleField | None: ...
    @property
    def robot_radius(self) -> float: ...
    @property
    def eta(self) -> float: ...
    @property
    def sigma(self) -> float: ...
    @property
    def robot(self) -> SphericalRobot: ...

@final
class SphericalFl:
    """Feedback linearisation of the position (the paper's "FLC"): ``u = G^-1 (dr/dt + k e)``."""

    def __new__(
        cls,
        robot: SphericalRobot,
        gains: tuple[float, float] = ...,
        obstacle_feedback: Literal["tanh", "linear"] | str = "tanh",
        tracking_point: _TrackingPoint | None = None,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
        eta: float = 4.0,
        sigma: float = 2.0,
    ) -> Self: ...
    def control(
        self, x: _Rows, t: float, reference: _Reference, dt: float = 0.01
    ) -> tuple[_F64, int | NDArray[np.uint8]]:
        """``(v_d, status)`` for configurations ``x`` ``(5,)`` / ``(N, 5)``."""
    def repulsive_force(self, q: _Rows, t: float = 0.0) -> _F64:
        """The repulsive field ``F`` on each centre (zeros without obstacles)."""
    def reset(self) -> None: ...
    @property
    def gains(self) -> tuple[float, float]: ...
    @property
    def obstacle_feedback(self) -> str: ...
    @property
    def tracking_point(self) -> str | dict[str, float | str]: ...
    @property
    def obstacles(self) -> ObstacleField | None: ...
    @property
    def robot_radius(self) -> float: ...
    @property
    def eta(self) -> float: ...
    @property
    def sigma(self) -> float: ...
    @property
    def robot(self) -> SphericalRobot: ...

@final
class TorqueCascade:
    """Lyapunov torque layer ``tau = Mbar (dv_d/dt + K e_v) + nbar`` around a kinematic law."""

    def __new__(
        cls,
        law: _SphericalLaw,
        gains: tuple[float, float] = ...,
        fd_step: float = 1e-6,
        tau_max: float = ...,
        robot: SphericalRobot | None = None,
    ) -> Self: ...
    def control(
        self, x: _Rows, t: float, reference: _Reference, dt: float = 0.01
    ) -> tuple[_F64, int | NDArray[np.uint8]]:
        """``(tau, status)`` for states ``x`` ``(7,)`` / ``(N, 7)``."""
    def desired_motion(self, x: _Rows, t: float, reference: _Reference) -> tuple[_F64, _F64]:
        """``(v_d, dv_d/dt)`` (finite-difference total derivative) for states ``x``."""
    def reset(self) -> None: ...
    @property
    def law(self) -> _SphericalLaw: ...
    @property
    def gains(self) -> tuple[float, float]: ...
    @property
    def fd_step(self) -> float: ...
    @property
    def tau_max(self) -> float: ...
    @property
    def robot(self) -> SphericalRobot: ...

# ---- simulation ----

def simulate(
    model: _Model,
    controller: _Controller,
    reference: _Reference,
    x0: _Rows,
    *,
    dt: float = 0.01,
    duration: float | None = None,
    steps: int | None = None,
    integrator: _Integrator | str = "rk4",
    stride: int = 1,
    parallel: bool = True,
) -> Trajectory: ...

@final
class BatchSim:
    """``N`` environments stepped together; rollouts continue from the current state."""

    def __new__(
        cls,
        model: _Model,
        controller: _Controller,
        reference: _Reference,
        x0: _Rows,
        *,
        dt: float = 0.01,
        integrator: _Integrator | str = "rk4",
        parallel: bool = True,
    ) -> Self: ...
    def rollout(self, steps: int, stride: int = 1) -> Trajectory: ...
    @property
    def time(self) -> float: ...
    @property
    def n_envs(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def integrator(self) -> str: ...
    @property
    def parallel(self) -> bool: ...
    @property
    def states(self) -> _F64: ...
    @property
    def model(self) -> _Model: ...

def trajectory_metrics(trajectory: Trajectory, settle_threshold: float = 0.05) -> dict[str, _F64]: ...

# ---- scenarios ----

@final
class Scenario:
    """A scenario: one plant, one reference, several controllers on several robots."""

    @staticmethod
    def from_toml(source: str) -> Scenario: ...
    def run(self) -> ScenarioResult: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def dt(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def integrator(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def model(self) -> str: ...
    @property
    def controllers(self) -> list[str]: ...
    @property
    def n_robots(self) -> int: ...

def list_scenarios() -> list[tuple[str, str]]: ...
def builtin_source(name: str) -> str: ...
def load_scenario(name_or_path: str | os.PathLike[str] | Scenario) -> Scenario: ...
def run_scenario(name_or_path: str | os.PathLike[str] | Scenario) -> ScenarioResult: ...

# ---- obstacles ----

@final
class Motion:
    """How an obstacle moves: a pure function of time for its position."""

    @staticmethod
    def constant_velocity(origin: _Pair, velocity: _Pair, t0: float = 0.0) -> Motion: ...
    @staticmethod
    def waypoints(times: _F64 | Sequence[float], positions: _Points, looping: bool = False) -> Motion: ...
    @staticmethod
    def circular(center: _Pair, radius: float, omega: float, phase: float = 0.0) -> Motion: ...
    @staticmethod
    def sinusoid(center: _Pair, amplitude: _Pair, omega: float, phase: float = 0.0) -> Motion: ...
    @staticmethod
    def along_reference(
        reference: _Reference, time_offset: float = 0.0, time_scale: float = 1.0, offset: _Pair | None = None
    ) -> Motion: ...
    @property
    def kind(self) -> str: ...

@final
class Obstacle:
    """A convex shape (circle, box, polygon, capsule), static at ``position`` or moving."""

    @staticmethod
    def circle(radius: float, position: _Pair | None = None, *, motion: Motion | None = None) -> Obstacle: ...
    @staticmethod
    def box(
        half_extents: _Pair,
        position: _Pair | None = None,
        angle: float = 0.0,
        *,
        motion: Motion | None = None,
    ) -> Obstacle: ...
    @staticmethod
    def polygon(
        vertices: _Points, position: _Pair | None = None, angle: float = 0.0, *, motion: Motion | None = None
    ) -> Obstacle: ...
    @staticmethod
    def capsule(
        half_length: float,
        radius: float,
        position: _Pair | None = None,
        angle: float = 0.0,
        *,
        motion: Motion | None = None,
    ) -> Obstacle: ...
    @property
    def kind(self) -> str: ...
    @property
    def angle(self) -> float: ...
    @property
    def motion(self) -> Motion | None: ...
    @property
    def is_static(self) -> bool: ...
    @property
    def bounding_radius(self) -> float: ...
    def pose(self, t: float = 0.0) -> _F64: ...
    def velocity(self, t: float = 0.0) -> _F64: ...

@final
class ObstacleField:
    """Obstacles with time-dependent queries for a robot disc (batched over points)."""

    def __new__(cls, obstacles: Iterable[Obstacle]) -> Self: ...
    def signed_distance(self, points: _Rows, radius: float = 0.0, t: float = 0.0) -> float | _F64: ...
    def nearest(
        self, points: _Rows, radius: float = 0.0, t: float = 0.0
    ) -> tuple[float | _F64, int | NDArray[np.int64], _F64, _F64]: ...
    def within(
        self, point: _Pair, radius: float = 0.0, t: float = 0.0, *, max_distance: float
    ) -> list[int]: ...
    def time_to_contact(
        self, points: _Rows, velocities: _Rows, radius: float = 0.0, t: float = 0.0, *, horizon: float
    ) -> tuple[float | _F64, int | NDArray[np.int64]]: ...
    def poses(self, t: float = 0.0) -> _F64: ...
    def velocities(self, t: float = 0.0) -> _F64: ...
    @property
    def obstacles(self) -> list[Obstacle]: ...
    @property
    def has_moving(self) -> bool: ...
    def __len__(self) -> int: ...

# ---- MPC ----

@final
class MpcSolution:
    """The answer of one MPC QP (``LinearMpc.solve``)."""

    @property
    def u(self) -> _F64: ...
    @property
    def u0(self) -> _F64: ...
    @property
    def cost(self) -> float: ...
    @property
    def status(self) -> str: ...
    @property
    def iterations(self) -> int: ...
    @property
    def polished(self) -> bool: ...
    @property
    def active(self) -> list[int]: ...
    @property
    def usable(self) -> bool: ...

@final
class SolveInfo:
    """What the last ``LinearMpc.solve`` / ``control`` step did."""

    @property
    def status(self) -> str: ...
    @property
    def iterations(self) -> int: ...
    @property
    def solve_time(self) -> float: ...
    @property
    def polished(self) -> bool: ...
    @property
    def control_status(self) -> str: ...
    @property
    def fallback(self) -> bool: ...

@final
class LinearMpc:
    """Online linear MPC of the unicycle tracking error (clarabel + exact polish)."""

    def __new__(
        cls,
        *,
        N: int = 10,
        T: float = 0.02,
        Q: _Vec | None = None,
        R: _Vec | None = None,
        P: _Vec | None = None,
        u_min: _Vec | None = None,
        u_max: _Vec | None = None,
        du_max: _Vec | None = None,
        formulation: Literal["condensed", "sparse"] | str = "condensed",
        linearization: Literal["at_time", "fixed", "along_horizon"] | str = "at_time",
        polish: bool = True,
        discretization: Literal["euler", "zoh"] | str = "euler",
        nominal: _Vec | None = None,
        input_bounds: Literal["fixed", "from_limits"] | str = "fixed",
        limits: _Vec | None = None,
        hot_start: bool = True,
        max_iter: int = 100,
        tol: float = 1e-08,
        time_limit: float = ...,
    ) -> Self: ...
    def solve(self, e: _Vec) -> MpcSolution: ...
    def control(
        self, x: _Rows, t: float, reference: _Reference, dt: float | None = None
    ) -> tuple[_F64, int | NDArray[np.uint8]]: ...
    def qp_matrices(
        self, e: _Vec, formulation: Literal["condensed", "sparse"] | str | None = None
    ) -> dict[str, Any]: ...
    def set_model(self, v_r: float, w_r: float) -> None: ...
    def set_previous_input(self, u: _Vec | None) -> None: ...
    def reset(self) -> None: ...
    @property
    def last_solve(self) -> SolveInfo: ...
    @property
    def mode(self) -> int: ...
    @property
    def n_rows(self) -> int: ...
    @property
    def N(self) -> int: ...
    @property
    def T(self) -> float: ...
    @property
    def Q(self) -> tuple[float, float, float]: ...
    @property
    def R(self) -> tuple[float, float]: ...
    @property
    def P(self) -> tuple[float, float, float]: ...
    @property
    def u_min(self) -> tuple[float, float]: ...
    @property
    def u_max(self) -> tuple[float, float]: ...
    @property
    def du_max(self) -> tuple[float, float] | None: ...
    @property
    def formulation(self) -> str: ...
    @property
    def linearization(self) -> str: ...
    @property
    def discretization(self) -> str: ...
    @property
    def input_bounds(self) -> str: ...
    @property
    def nominal(self) -> tuple[float, float]: ...
    @property
    def limits(self) -> tuple[float, float, float]: ...
    @property
    def polish(self) -> bool: ...
    @property
    def hot_start(self) -> bool: ...

@final
class ExplicitMpc:
    """Explicit MPC law: piecewise-affine ``u*(e) = F_i e + g_i`` on critical regions."""

    @staticmethod
    def build(
        *,
        v_r: float = 0.45,
        w_r: float = ...,
        T: float = 0.02,
        N: int = 10,
        Q: _Vec | None = None,
        R: _Vec | None = None,
        P: _Vec | None = None,
        u_min: _Vec | None = None,
        u_max: _Vec | None = None,
        limits: _Vec | None = None,
        box_lo: _Vec | None = None,
        box_hi: _Vec | None = None,
        discretization: Literal["euler", "zoh"] | str = "euler",
        progress: Callable[[dict[str, int]], object] | bool | None = None,
        eps_step: float | None = None,
        r_min: float | None = None,
        tol_in: float | None = None,
        tol_red: float | None = None,
        facet_min_radius: float | None = None,
        perturbation: float | None = None,
        repair_step: float | None = None,
        coverage_samples: int | None = None,
        max_coverage_rounds: int | None = None,
        max_regions: int | None = None,
        seed: int | None = None,
    ) -> ExplicitMpc: ...
    @staticmethod
    def load(path: _PathLike) -> ExplicitMpc: ...
    @staticmethod
    def from_bytes(data: bytes) -> ExplicitMpc: ...
    @staticmethod
    def from_json(text: str) -> ExplicitMpc: ...
    def save(self, path: _PathLike) -> Path: ...
    def to_bytes(self) -> bytes: ...
    def to_json(self) -> str: ...
    def evaluate(
        self, e: _Rows, fallback: LinearMpc | None = None
    ) -> tuple[_F64, int | NDArray[np.int64]]: ...
    def plot_slice(
        self, path: _PathLike, fixed_axis: int = 2, fixed_value: float = 0.0, **kwargs: Any
    ) -> Path: ...
    @property
    def n_regions(self) -> int: ...
    @property
    def problem_hash(self) -> str: ...
    @property
    def operating_point(self) -> tuple[float, float]: ...
    @property
    def T(self) -> float: ...
    @property
    def N(self) -> int: ...
    @property
    def discretization(self) -> str: ...
    @property
    def box_lo(self) -> _F64: ...
    @property
    def box_hi(self) -> _F64: ...
    @property
    def has_full_law(self) -> bool: ...
    @property
    def regions(self) -> dict[str, Any]: ...
    @property
    def problem(self) -> dict[str, Any] | None: ...
    @property
    def build_stats(self) -> dict[str, float] | None: ...
