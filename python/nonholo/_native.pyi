"""Type stubs of the native extension ``nonholo._native`` (checked by ``mypy.stubtest``).

Array arguments are float64 NumPy arrays (any strides) or Python sequences of numbers; NumPy
arrays of another dtype raise ``ShapeError``. One row ``(n,)`` gives 1-D results, a batch
``(N, n)`` 2-D ones.

Models, references and controllers are thin builders of a system-layer spec: the keyword
arguments of the constructor, ``to_dict()`` / ``from_dict``, pickling and attribute access all
read and write the same data a scenario file holds. A spec field is an attribute (arrays as
tuples, nested tables as dicts; ``None`` for an unset optional field). pyo3 implements the
classes' ``__getattr__`` in the type's attribute slot, so it is declared here as the
``__getattribute__`` it is at runtime (typed ``Any``; it only answers names that are not
methods or properties); the spec fields are also declared as ``Final`` attributes, the computed
values as properties. A setting given as ``None`` takes its default.
"""

import os
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any, ClassVar, Final, Literal, final

import numpy as np
from numpy.typing import NDArray
from typing_extensions import Self, TypeAlias

from nonholo._trajectory import ScenarioResult, Trajectory

_F64: TypeAlias = NDArray[np.float64]
_Rows: TypeAlias = _F64 | Sequence[float] | Sequence[Sequence[float]]
_States: TypeAlias = _Rows | Sequence[Sequence[Sequence[float]]]
_Pair: TypeAlias = tuple[float, float] | Sequence[float] | _F64
_Times: TypeAlias = float | _F64 | Sequence[float]
_Integrator: TypeAlias = Literal["euler", "rk4", "exact"]
_ControlApplication: TypeAlias = Literal["held", "every_stage"]
_PlanarModel: TypeAlias = Unicycle | DiffDrive
_Model: TypeAlias = Unicycle | DiffDrive | SphericalRobot
_Reference: TypeAlias = Circle | Diamond | Spiral | Lemniscate | Waypoints
_Controller: TypeAlias = (
    FeedbackLinearization
    | FlApf
    | PidHeading
    | LinearMpc
    | MpcApf
    | Nmpc
    | SafetyFilter
    | TaylorPredictive
    | SphericalFl
    | TorqueCascade
)
_SphericalLaw: TypeAlias = TaylorPredictive | SphericalFl | SphericalNmpc
_Agent: TypeAlias = _Controller | dict[str, Any]
_Agents: TypeAlias = _Agent | list[_Agent]
_References: TypeAlias = _Reference | list[_Reference]
_TrackingPoint: TypeAlias = Literal["centre", "center", "lean_aware"] | str | dict[str, float | str]
_Obstacles: TypeAlias = ObstacleField | Iterable[Obstacle]
_Points: TypeAlias = _F64 | Sequence[Sequence[float]]
_Vec: TypeAlias = Sequence[float] | _F64
_Limits: TypeAlias = dict[str, float] | _Vec
_PathLike: TypeAlias = str | os.PathLike[str]
_Spec: TypeAlias = dict[str, Any]
_Command: TypeAlias = tuple[_F64, int | NDArray[np.uint8]]
_T2: TypeAlias = tuple[float, float]
_T3: TypeAlias = tuple[float, float, float]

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
    "FormationScenario",
    "FuzzyEngine",
    "Lemniscate",
    "LinearMpc",
    "Motion",
    "MpcApf",
    "MpcSolution",
    "Nmpc",
    "Obstacle",
    "ObstacleField",
    "PidHeading",
    "SafetyFilter",
    "Scenario",
    "SolveInfo",
    "SphericalFl",
    "SphericalNmpc",
    "SphericalRobot",
    "Spiral",
    "System",
    "TaylorPredictive",
    "TorqueCascade",
    "Unicycle",
    "Waypoints",
    "__version__",
    "builtin_source",
    "list_formation_scenarios",
    "list_scenarios",
    "load_formation_scenario",
    "load_scenario",
    "registry",
    "run_scenario",
    "simulate",
    "simulate_formation",
    "trajectory_metrics",
]

__version__: str
"""Version of the native module (the Rust crate's)."""
STATUS_NAMES: tuple[str, ...]
"""Names of the control status codes, indexed by code (``Trajectory.status``)."""

# ---- models ----

@final
class Unicycle:
    """Unicycle kinematics with box input bounds: state ``[x, y, theta]``, input ``[v, omega]``."""

    def __new__(cls, v_min: float = ..., v_max: float = ..., omega_max: float = ...) -> Self:
        """Bounds [m/s, rad/s] (default ``-inf``, ``inf``, ``inf``: no limit), positional or keywords."""
    v_min: Final[float]
    """Lower speed bound [m/s]."""
    v_max: Final[float]
    """Upper speed bound [m/s]."""
    omega_max: Final[float]
    """Turn-rate bound ``|omega| <= omega_max`` [rad/s]."""
    def step(self, x: _Rows, u: _Rows, dt: float, integrator: _Integrator | str = "rk4") -> _F64:
        """One step ``x(t + dt)`` with ``u`` held; ``x`` ``(3,)`` / ``(N, 3)``, ``u`` batched alike."""
    def derivative(self, x: _Rows, u: _Rows) -> _F64:
        """The state derivative ``f(x, u)``, shaped like ``x``."""
    def jacobians(self, x: _Rows, u: _Rows) -> tuple[_F64, _F64]:
        """``(A, B) = (df/dx, df/du)``: ``(3, 3)``, ``(3, 2)`` (``(N, …)`` for a batch)."""
    def saturate(self, u: _Rows) -> tuple[_F64, bool | NDArray[np.bool_]]:
        """Clips ``u`` into the bounds: ``(u_clipped, clipped)``."""
    @property
    def name(self) -> str:
        """``"unicycle"``."""
    @property
    def state_names(self) -> list[str]:
        """``["x", "y", "theta"]``."""
    @property
    def input_names(self) -> list[str]:
        """``["v", "omega"]``."""
    @property
    def state_units(self) -> list[str]:
        """``["m", "m", "rad"]``."""
    @property
    def input_units(self) -> list[str]:
        """``["m/s", "rad/s"]``."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"model": "unicycle", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The model of a spec dict (``to_dict()`` output; a missing ``model`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(Unicycle.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class DiffDrive:
    """Differential-drive robot: unicycle kinematics realised by two wheel speeds ``[w_R, w_L]``."""

    def __new__(
        cls, wheel_radius: float = 0.025, half_width: float = 0.06, wheel_speed_max: float = 27.0
    ) -> Self:
        """Geometry [m] and wheel-speed bound [rad/s], positional or keywords."""
    wheel_radius: Final[float]
    """Wheel radius [m]."""
    half_width: Final[float]
    """Half the wheel track [m]."""
    wheel_speed_max: Final[float]
    """Wheel-speed bound [rad/s]."""
    def step(self, x: _Rows, u: _Rows, dt: float, integrator: _Integrator | str = "rk4") -> _F64:
        """One step ``x(t + dt)`` with ``u`` held; ``x`` ``(3,)`` / ``(N, 3)``, ``u`` batched alike."""
    def derivative(self, x: _Rows, u: _Rows) -> _F64:
        """The state derivative ``f(x, u)``, shaped like ``x``."""
    def jacobians(self, x: _Rows, u: _Rows) -> tuple[_F64, _F64]:
        """``(A, B) = (df/dx, df/du)``: ``(3, 3)``, ``(3, 2)`` (``(N, …)`` for a batch)."""
    def saturate(self, u: _Rows) -> tuple[_F64, bool | NDArray[np.bool_]]:
        """Scales both wheel speeds so the larger meets ``wheel_speed_max``: ``(u_clipped, clipped)``."""
    def wheel_speeds(self, u: _Rows) -> _F64:
        """Wheel speeds ``[w_R, w_L]`` [rad/s] for body velocities ``[v, omega]``."""
    def body_velocity(self, w: _Rows) -> _F64:
        """Body velocities ``[v, omega]`` for wheel speeds ``[w_R, w_L]``."""
    @property
    def name(self) -> str:
        """``"diffdrive"``."""
    @property
    def state_names(self) -> list[str]:
        """``["x", "y", "theta"]``."""
    @property
    def input_names(self) -> list[str]:
        """``["v", "omega"]``."""
    @property
    def state_units(self) -> list[str]:
        """``["m", "m", "rad"]``."""
    @property
    def input_units(self) -> list[str]:
        """``["m/s", "rad/s"]``."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"model": "diffdrive", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The model of a spec dict (``to_dict()`` output; a missing ``model`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(DiffDrive.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

# ---- spherical robot ----

@final
class SphericalRobot:
    """The pendulum-driven spherical robot: Model O (``variant="level"``) or L (``"lean"``), torque
    or velocity inputs (state ``[x, y, psi, beta, phi(, beta_dot, phi_dot)]``)."""

    def __new__(
        cls,
        variant: Literal["level", "lean"] | str = "level",
        inputs: Literal["torque", "velocity"] | str = "torque",
        *,
        radius: float = 0.15,
        shell_mass: float = 1.0,
        shell_inertia: float = 0.014,
        pendulum_mass: float = 1.0,
        pendulum_offset: float = 0.05,
        frame_inertia: float = 0.002,
        gravity: float = 9.81,
        platform_heading: float = 0.0,
        tau_max: float = ...,
    ) -> Self:
        """``variant`` and ``inputs`` positional or keywords, the parameters (SI) keywords."""
    variant: Final[str]
    """``"level"`` (Model O) or ``"lean"`` (Model L)."""
    inputs: Final[str]
    """``"torque"`` or ``"velocity"``."""
    radius: Final[float]
    """Shell radius ``R`` [m]."""
    shell_mass: Final[float]
    """Shell mass [kg]."""
    shell_inertia: Final[float]
    """Shell inertia [kg m^2]."""
    pendulum_mass: Final[float]
    """Pendulum mass [kg]."""
    pendulum_offset: Final[float]
    """Pendulum offset below the centre [m]."""
    frame_inertia: Final[float]
    """Frame inertia [kg m^2]."""
    gravity: Final[float]
    """Gravity [m/s^2]."""
    platform_heading: Final[float]
    """Model O's platform heading [rad]."""
    tau_max: Final[float]
    """Torque bound [N m] (torque inputs; ``inf``: none)."""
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
    def name(self) -> str:
        """``"spherical_dynamic"`` (torque inputs) or ``"spherical_kinematic"``."""
    @property
    def nx(self) -> int:
        """State size: 7 (torque inputs) or 5 (velocity inputs)."""
    @property
    def state_names(self) -> list[str]:
        """State component names."""
    @property
    def input_names(self) -> list[str]:
        """Input component names."""
    @property
    def state_units(self) -> list[str]:
        """State units (SI)."""
    @property
    def input_units(self) -> list[str]:
        """Input units (SI)."""
    @property
    def rolling_inertia(self) -> float:
        """``J0 = I_s + (m_s + m_p) R^2`` [kg m^2]."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"model": "spherical", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The robot of a spec dict (``to_dict()`` output; a missing ``model`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(SphericalRobot.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

# ---- references ----

@final
class Circle:
    """Circle of ``radius`` about ``center`` at angular rate ``omega`` from ``phase``."""

    def __new__(cls, radius: float, omega: float, center: _Pair | None = None, phase: float = 0.0) -> Self:
        """``radius`` [m], ``omega`` [rad/s], ``center`` (the origin), ``phase`` [rad]."""
    radius: Final[float]
    """Radius [m]."""
    omega: Final[float]
    """Angular rate [rad/s] (counter-clockwise when > 0)."""
    center: Final[_T2]
    """Centre [m]."""
    phase: Final[float]
    """Phase at ``t = 0`` [rad]."""
    def sample(self, t: _Times) -> tuple[_F64, _F64, _F64]:
        """``(pos, vel, acc)``: ``(2,)`` each for a scalar ``t``, ``(T, 2)`` for ``(T,)``."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "circle", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The reference of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(Circle.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class Diamond:
    """Square rotated by 45° (vertices ``(±a, 0)``, ``(0, ±a)``), one lap per ``2π/|omega|``."""

    def __new__(
        cls,
        a: float,
        omega: float,
        center: _Pair | None = None,
        timing: Literal["smooth", "constant_speed"] | str = "smooth",
    ) -> Self:
        """Half-diagonal ``a`` [m], ``omega`` [rad/s], ``center``, ``timing``."""
    a: Final[float]
    """Half-diagonal [m]."""
    omega: Final[float]
    """Lap rate [rad/s]."""
    center: Final[_T2]
    """Centre [m]."""
    timing: Final[str]
    """``"smooth"`` (at rest at the vertices) or ``"constant_speed"``."""
    def sample(self, t: _Times) -> tuple[_F64, _F64, _F64]:
        """``(pos, vel, acc)``: ``(2,)`` each for a scalar ``t``, ``(T, 2)`` for ``(T,)``."""
    @property
    def period(self) -> float:
        """Lap period ``2π/|omega|`` [s]."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "diamond", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The reference of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(Diamond.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class Spiral:
    """Archimedean spiral ``center + (r0 + c t) [cos ωt, sin ωt]``."""

    def __new__(cls, r0: float, c: float, omega: float, center: _Pair | None = None) -> Self:
        """Start radius ``r0`` [m], radial rate ``c`` [m/s], ``omega`` [rad/s], ``center``."""
    r0: Final[float]
    """Start radius [m]."""
    c: Final[float]
    """Radial rate [m/s]."""
    omega: Final[float]
    """Angular rate [rad/s]."""
    center: Final[_T2]
    """Centre [m]."""
    def sample(self, t: _Times) -> tuple[_F64, _F64, _F64]:
        """``(pos, vel, acc)``: ``(2,)`` each for a scalar ``t``, ``(T, 2)`` for ``(T,)``."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "spiral", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The reference of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(Spiral.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class Lemniscate:
    """Lemniscate of Gerono ``center + [a sin ωt, (a/2) sin 2ωt]``."""

    def __new__(cls, a: float, omega: float, center: _Pair | None = None) -> Self:
        """Half-width ``a`` [m], ``omega`` [rad/s] (non-zero), ``center`` (the crossing point)."""
    a: Final[float]
    """Half-width [m]."""
    omega: Final[float]
    """Lap rate [rad/s]."""
    center: Final[_T2]
    """Crossing point [m]."""
    def sample(self, t: _Times) -> tuple[_F64, _F64, _F64]:
        """``(pos, vel, acc)``: ``(2,)`` each for a scalar ``t``, ``(T, 2)`` for ``(T,)``."""
    @property
    def period(self) -> float:
        """Lap period ``2π/|omega|`` [s]."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "lemniscate", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The reference of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(Lemniscate.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class Waypoints:
    """Timed waypoints ``points (n, 2)`` at ``times (n,)``; natural cubic spline or linear."""

    def __new__(cls, points: _Points, times: _F64 | Sequence[float], smooth: bool = True) -> Self:
        """``2 <= n <= 64`` points at strictly increasing times; ``smooth=False``: piecewise linear."""
    smooth: Final[bool]
    """Natural cubic spline (else piecewise linear)."""
    def sample(self, t: _Times) -> tuple[_F64, _F64, _F64]:
        """``(pos, vel, acc)``: ``(2,)`` each for a scalar ``t``, ``(T, 2)`` for ``(T,)``."""
    @property
    def points(self) -> _F64:
        """Waypoints ``(n, 2)`` (a copy)."""
    @property
    def times(self) -> _F64:
        """Waypoint times ``(n,)`` (a copy)."""
    def __len__(self) -> int:
        """Number of waypoints."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "waypoints", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The reference of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(Waypoints.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

# ---- planar controllers ----

@final
class FeedbackLinearization:
    """Feedback linearisation of the look-ahead point (stateless)."""

    def __new__(cls, model: _PlanarModel, *, lookahead: float = 0.1, gains: _Vec = ...) -> Self:
        """The law for ``model``'s bounds; ``lookahead`` [m], ``gains`` ``(k1, k2)`` [1/s] ((2, 2))."""
    lookahead: Final[float]
    """Look-ahead distance ``l`` [m]."""
    gains: Final[_T2]
    """``(k1, k2)`` [1/s]."""
    def control(self, x: _Rows, t: float, reference: _Reference, dt: float = 0.01) -> _Command:
        """``(u, status)`` at time ``t`` for ``x`` ``(3,)`` / ``(N, 3)`` (``dt`` unused)."""
    def lookahead_point(self, x: _Rows) -> _F64:
        """The controlled point ``[x + l cos θ, y + l sin θ]``: ``(2,)`` or ``(N, 2)``."""
    def reset(self) -> None:
        """Clears the memory (this law has none)."""
    @property
    def model(self) -> _PlanarModel:
        """The model whose input bounds the law respects (a copy)."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "feedback_linearization", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The law of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(FeedbackLinearization.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class FlApf:
    """Feedback linearisation with an artificial potential field (FL + APF): the look-ahead-point
    law on the error shifted by the repulsive field of the sensed obstacles (stateless)."""

    def __new__(
        cls,
        model: _PlanarModel,
        *,
        lookahead: float = 0.1,
        gains: _Vec = ...,
        potential: dict[str, float | str] | None = None,
    ) -> Self:
        """``lookahead``, ``gains`` as FL; ``potential`` ``{"kind": "tanh", "eta", "sigma"}`` (the
        default) or ``{"kind": "firas", "eta", "rho0", "rho_min"}``."""
    lookahead: Final[float]
    """Look-ahead distance ``l`` [m]."""
    gains: Final[_T2]
    """``(k1, k2)`` [1/s]."""
    potential: Final[dict[str, Any]]
    """The repulsive potential (``kind`` and its parameters)."""
    def control(
        self,
        x: _Rows,
        t: float,
        reference: _Reference,
        dt: float = 0.01,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
    ) -> _Command:
        """``(u, status)`` at time ``t`` for ``x`` ``(3,)`` / ``(N, 3)`` among ``obstacles``."""
    def reset(self) -> None:
        """Clears the memory (this law has none)."""
    @property
    def model(self) -> _PlanarModel:
        """The model whose input bounds the law respects (a copy)."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "fl_apf", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The law of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(FlApf.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class PidHeading:
    """PID heading control at constant speed, one memory per row."""

    def __new__(
        cls,
        model: _PlanarModel,
        *,
        kp: float = 4.0,
        ki: float = 0.2,
        kd: float = 0.05,
        i_max: float = 0.5,
        speed: float = 0.45,
    ) -> Self:
        """Gains, integral clamp [rad s] and speed [m/s] for ``model``'s bounds."""
    kp: Final[float]
    """Proportional gain."""
    ki: Final[float]
    """Integral gain."""
    kd: Final[float]
    """Derivative gain."""
    i_max: Final[float]
    """Integral clamp [rad s]."""
    speed: Final[float]
    """Constant forward speed [m/s]."""
    def control(self, x: _Rows, t: float, reference: _Reference, dt: float = 0.01) -> _Command:
        """``(u, status)`` at time ``t`` with period ``dt``, advancing each row's memory."""
    def reset(self) -> None:
        """Clears the memory of every row (and forgets the number of rows)."""
    @property
    def n_rows(self) -> int:
        """Rows the memory is sized for (0 before the first call / after ``reset()``)."""
    @property
    def integral(self) -> _F64:
        """Integral of the heading error per row [rad s], ``(n_rows,)``."""
    @property
    def prev_error(self) -> _F64:
        """Heading error at the previous call per row [rad], ``(n_rows,)``."""
    @property
    def model(self) -> _PlanarModel:
        """The model whose input bounds the law respects (a copy)."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "pid_heading", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The law of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(PidHeading.from_dict, (spec,))`` (without the memory)."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class MpcApf:
    """The MPC + APF supervisor: MPC tracking (TRACK) switched to a potential-field heading loop
    toward a virtual goal (AVOID) near obstacles; runs in ``simulate``, ``BatchSim`` or ``System``."""

    def __new__(
        cls,
        model: _PlanarModel,
        *,
        track_law: Literal["explicit", "online", "unconstrained"] | str = "explicit",
        box_clip: bool = True,
        box_lo: _Vec | None = None,
        box_hi: _Vec | None = None,
        v_r: float | None = None,
        omega_r: float | None = None,
        discretization: Literal["euler", "zoh"] | str = "euler",
        horizon: int = 10,
        q: _Vec | None = None,
        r: _Vec | None = None,
        p: _Vec | None = None,
        u_min: _Vec | None = None,
        u_max: _Vec | None = None,
        repulsion: dict[str, float] | None = None,
        attraction: dict[str, float] | None = None,
        goal: dict[str, float] | None = None,
        pid: dict[str, float] | None = None,
        arrival_tolerance: float = 0.08,
        avoid_timeout: float = 15.0,
        safety_radius: float = 0.3,
    ) -> Self:
        """Settings of spec ``mpc-apf.md`` §12 (defaults §13); ``v_r`` / ``omega_r`` default to the
        reference's at ``t = 0``, ``u_min`` / ``u_max`` to the model's limits mapped there."""
    track_law: Final[str]
    """``"explicit"``, ``"online"`` or ``"unconstrained"``."""
    box_clip: Final[bool]
    """``track_law = "unconstrained"`` only: clip its ``u`` to ``[u_min, u_max]``."""
    box_lo: Final[_T3]
    """Lower corner of the explicit law's error box."""
    box_hi: Final[_T3]
    """Upper corner of the explicit law's error box."""
    v_r: Final[float | None]
    """Operating-point speed [m/s] (``None``: the reference's)."""
    omega_r: Final[float | None]
    """Operating-point turn rate [rad/s] (``None``: the reference's)."""
    discretization: Final[str]
    """``"euler"`` or ``"zoh"``."""
    horizon: Final[int]
    """MPC horizon ``N``."""
    q: Final[_T3]
    """State weights."""
    r: Final[_T2]
    """Input weights."""
    p: Final[_T3]
    """Terminal weights."""
    u_min: Final[_T2 | None]
    """Lower input bound (``None``: from the model's limits)."""
    u_max: Final[_T2 | None]
    """Upper input bound (``None``: from the model's limits)."""
    repulsion: Final[dict[str, float]]
    """Repulsive potential ``{a, b, eta, rho0, rho_min}``."""
    attraction: Final[dict[str, float]]
    """Attractive potential ``{xi}``."""
    goal: Final[dict[str, float]]
    """Virtual goal ``{d_f, d_l, rho_g}``."""
    pid: Final[dict[str, float]]
    """AVOID heading loop ``{kp, ki, kd, i_max, speed}``."""
    arrival_tolerance: Final[float]
    """Virtual-goal arrival tolerance [m]."""
    avoid_timeout: Final[float]
    """Longest AVOID phase [s]."""
    safety_radius: Final[float]
    """Safety radius [m]."""
    def control(
        self,
        x: _Rows,
        t: float,
        reference: _Reference,
        dt: float = 0.01,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
    ) -> _Command:
        """``(u, status)`` at time ``t`` for ``x`` ``(3,)`` / ``(N, 3)`` among ``obstacles``; each
        row keeps its own supervisor (built by the first call for its ``reference``)."""
    def reset(self) -> None:
        """Forgets every row's supervisor (and the number of rows)."""
    @property
    def n_rows(self) -> int:
        """Rows with a supervisor (0 before the first call / after ``reset()``)."""
    def episodes(self, row: int = 0) -> list[dict[str, Any]]:
        """Row ``row``'s AVOID episodes (t_detect, p_detect, heading, obstacle, goal, t_end, ...)."""
    @property
    def model(self) -> _PlanarModel:
        """The model whose input bounds the law respects (a copy)."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "mpc_apf", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The supervisor of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(MpcApf.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class Nmpc:
    """Nonlinear MPC with soft obstacle constraints along the horizon: Gauss-Newton SQP on the RK4
    prediction, QPs by a structured interior point (Riccati) or clarabel; runs in ``simulate``,
    ``BatchSim`` or ``System`` (it senses the simulation's obstacles)."""

    def __new__(
        cls,
        model: _PlanarModel,
        *,
        horizon: int = 20,
        dt: float = 0.05,
        q: _Vec | None = None,
        r: _Vec | None = None,
        p: _Vec | None = None,
        u_min: _Vec | None = None,
        u_max: _Vec | None = None,
        du_max: _Vec | None = None,
        robot_radius: float = 0.2,
        margin: float = 0.1,
        margin_growth: float = 0.0,
        prediction: dict[str, Any] | None = None,
        max_obstacles: int = 4,
        sensing_range: float = 2.0,
        escape: bool = True,
        escape_offset: float = 0.5,
        slack_weight: float = 1000.0,
        max_sqp_iter: int = 5,
        sqp_tol: float = 1e-4,
        qp_solver: Literal["auto", "riccati", "clarabel"] | str = "auto",
        qp_max_iter: int = 200,
        qp_tol: float = 1e-7,
        time_limit: float = ...,
    ) -> Self:
        """Settings of ``docs/nmpc.md`` (defaults: the NMPC benchmark's unicycle problem)."""
    horizon: Final[int]
    """Horizon ``N``."""
    dt: Final[float]
    """Prediction step [s]."""
    q: Final[_T3]
    """State weights (default ``(10, 10, 0.1)``)."""
    r: Final[_T2]
    """Input weights (on ``u - u_ref``; default ``(0.1, 0.1)``)."""
    p: Final[_T3]
    """Terminal weights (default ``(10, 10, 0.1)``)."""
    u_min: Final[_T2]
    """Lower input bounds."""
    u_max: Final[_T2]
    """Upper input bounds."""
    du_max: Final[_T2 | None]
    """Rate bounds (``None``: none)."""
    robot_radius: Final[float]
    """Robot disc radius [m]."""
    margin: Final[float]
    """Clearance asked of the disc [m]."""
    margin_growth: Final[float]
    """Margin growth along the horizon [m/s]."""
    prediction: Final[dict[str, Any]]
    """Moving obstacles: ``{"kind": "known"}`` or ``{"kind": "constant_velocity", "window", "growth"}``."""
    max_obstacles: Final[int]
    """Obstacles constrained per stage."""
    sensing_range: Final[float]
    """Obstacles farther than this [m] are not constrained."""
    escape: Final[bool]
    """Escape the stop in front of an obstacle centred on the path."""
    escape_offset: Final[float]
    """Sideways offset of the detour's linearisation point [m]."""
    slack_weight: Final[float]
    """Exact L1 penalty weight."""
    max_sqp_iter: Final[int]
    """SQP iterations per step (1: real-time iteration)."""
    sqp_tol: Final[float]
    """SQP stop: largest input change."""
    qp_solver: Final[str]
    """``"auto"``, ``"riccati"`` or ``"clarabel"``."""
    qp_max_iter: Final[int]
    """QP iteration limit."""
    qp_tol: Final[float]
    """QP tolerance."""
    time_limit: Final[float]
    """Wall-time budget per step [s]."""
    def control(
        self,
        x: _Rows,
        t: float,
        reference: _Reference,
        dt: float = 0.05,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
    ) -> _Command:
        """``(u, status)`` at time ``t`` for ``x`` ``(3,)`` / ``(N, 3)`` among ``obstacles``; each
        row keeps its controller (built by the first call for its ``reference``)."""
    def plan(self, row: int = 0) -> tuple[_F64, _F64]:
        """The last plan of ``row``: states ``(horizon + 1, 3)``, inputs ``(horizon, 2)``."""
    def info(self, row: int = 0) -> dict[str, Any]:
        """What the last step of ``row`` did (status, iterations, max slack, solve time)."""
    def reset(self) -> None:
        """Forgets every row's controller (and the number of rows)."""
    @property
    def n_rows(self) -> int:
        """Rows with a controller (0 before the first call / after ``reset()``)."""
    @property
    def model(self) -> _PlanarModel:
        """The prediction model (a copy)."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "nmpc", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The controller of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(Nmpc.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class SafetyFilter:
    """A control-barrier-function QP around a planar controller: the smallest change of its command
    that keeps every sensed obstacle's barrier non-negative; runs in ``simulate``, ``BatchSim`` or
    ``System``."""

    def __new__(
        cls,
        inner: _Controller,
        *,
        lookahead: float = 0.1,
        alpha: float = 2.0,
        robot_radius: float = 0.2,
        margin: float = 0.05,
        weights: _Vec | None = None,
        max_obstacles: int = 8,
        sensing_range: float = 2.0,
        u_min: _Vec | None = None,
        u_max: _Vec | None = None,
        slack_weight: float = 10000.0,
    ) -> Self:
        """Settings of ``docs/nmpc.md`` ("Safety filter")."""
    lookahead: Final[float]
    """Look-ahead distance of the barrier's point [m]."""
    alpha: Final[float]
    """Class-K gain [1/s]."""
    robot_radius: Final[float]
    """Robot disc radius [m]."""
    margin: Final[float]
    """Clearance the barrier keeps [m]."""
    weights: Final[_T2]
    """Weights of the command change ``(v, ω)``."""
    max_obstacles: Final[int]
    """Obstacles constrained per step."""
    sensing_range: Final[float]
    """Obstacles farther than this [m] are not constrained."""
    u_min: Final[_T2]
    """Lower input bounds."""
    u_max: Final[_T2]
    """Upper input bounds."""
    slack_weight: Final[float]
    """Weight of the barrier slack."""
    @property
    def inner(self) -> _Controller:
        """The wrapped controller (a copy)."""
    def control(
        self,
        x: _Rows,
        t: float,
        reference: _Reference,
        dt: float = 0.01,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
    ) -> _Command:
        """``(u, status)`` at time ``t`` for ``x`` ``(3,)`` / ``(N, 3)`` among ``obstacles``."""
    def intervened(self, row: int = 0) -> bool:
        """Whether the last step of ``row`` changed the command."""
    def reset(self) -> None:
        """Forgets every row's filter (and the number of rows)."""
    @property
    def n_rows(self) -> int:
        """Rows with a filter (0 before the first call / after ``reset()``)."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "safety_filter", "inner": {...}, ...}``)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The filter of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(SafetyFilter.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

# ---- spherical laws ----

@final
class SphericalNmpc:
    """Nonlinear MPC on the spherical robot's kinematics ``dq/dt = S(q) v`` (state
    ``[x, y, psi, beta, phi]``, inputs ``[beta_dot, phi_dot]``), obstacle constraints on the
    shell's disc along the horizon; wrap it in :class:`TorqueCascade` for the torque plant."""

    def __new__(
        cls,
        robot: SphericalRobot,
        *,
        horizon: int = 20,
        dt: float = 0.05,
        q: _Vec | None = None,
        r: _Vec | None = None,
        p: _Vec | None = None,
        u_min: _Vec | None = None,
        u_max: _Vec | None = None,
        du_max: _Vec | None = None,
        robot_radius: float = 0.2,
        margin: float = 0.1,
        margin_growth: float = 0.0,
        prediction: dict[str, Any] | None = None,
        max_obstacles: int = 4,
        sensing_range: float = 2.0,
        escape: bool = True,
        escape_offset: float = 0.5,
        slack_weight: float = 1000.0,
        max_sqp_iter: int = 5,
        sqp_tol: float = 1e-4,
        qp_solver: Literal["auto", "riccati", "clarabel"] | str = "auto",
        qp_max_iter: int = 200,
        qp_tol: float = 1e-7,
        time_limit: float = ...,
    ) -> Self:
        """Settings as :class:`Nmpc`; ``q`` / ``p`` default to ``(10, 10, 0, 0, 0)``, ``r`` to
        ``R^2`` per input, ``u_min`` / ``u_max`` to ``-/+ 3/R`` rad/s."""
    horizon: Final[int]
    """Horizon ``N``."""
    dt: Final[float]
    """Prediction step [s]."""
    q: Final[tuple[float, float, float, float, float]]
    """State weights."""
    r: Final[_T2]
    """Input weights (on ``u - u_ref``)."""
    p: Final[tuple[float, float, float, float, float]]
    """Terminal weights."""
    u_min: Final[_T2]
    """Lower input bounds [rad/s]."""
    u_max: Final[_T2]
    """Upper input bounds [rad/s]."""
    robot_radius: Final[float]
    """Robot disc radius [m]."""
    margin: Final[float]
    """Clearance asked of the disc [m]."""
    def control(
        self,
        x: _Rows,
        t: float,
        reference: _Reference,
        dt: float = 0.05,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
    ) -> _Command:
        """``(v, status)`` at time ``t`` for ``x`` ``(5,)`` / ``(N, 5)`` among ``obstacles``; each
        row keeps its controller (built by the first call for its ``reference``)."""
    def plan(self, row: int = 0) -> tuple[_F64, _F64]:
        """The last plan of ``row``: configurations ``(horizon + 1, 5)``, inputs ``(horizon, 2)``."""
    def info(self, row: int = 0) -> dict[str, Any]:
        """What the last step of ``row`` did (as :meth:`Nmpc.info`)."""
    def reset(self) -> None:
        """Forgets every row's controller (and the number of rows)."""
    @property
    def n_rows(self) -> int:
        """Rows with a controller (0 before the first call / after ``reset()``)."""
    @property
    def robot(self) -> SphericalRobot:
        """The prediction model (a copy, velocity inputs)."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "spherical_nmpc", ...}``)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The controller of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(SphericalNmpc.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class TaylorPredictive:
    """Taylor-series predictive law (the paper's "MPC"): ``u = (h^2 G^T G + w_u I)^-1 h G^T Ebar``."""

    def __new__(
        cls,
        robot: SphericalRobot,
        *,
        horizon: float = 0.5,
        control_weight: float = 0.0,
        avoid_obstacles: bool = True,
        repulsion: dict[str, float] | None = None,
        tracking_point: _TrackingPoint | None = None,
    ) -> Self:
        """``horizon`` ``h`` [s], ``control_weight`` ``w_u``, ``repulsion`` ``{"eta", "sigma"}``,
        ``tracking_point`` ``"centre"`` (default) or ``"lean_aware"`` / a dict."""
    horizon: Final[float]
    """Prediction horizon ``h`` [s]."""
    control_weight: Final[float]
    """Control weight ``w_u``."""
    avoid_obstacles: Final[bool]
    """Whether the error is shifted by the repulsive field."""
    repulsion: Final[dict[str, float]]
    """Repulsive field ``{eta, sigma}``."""
    tracking_point: Final[dict[str, Any]]
    """The tracked point (``{"kind": "centre"}`` or ``{"kind": "lean_aware", ...}``)."""
    def control(
        self,
        x: _Rows,
        t: float,
        reference: _Reference,
        dt: float = 0.01,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
    ) -> _Command:
        """``(v_d, status)`` for configurations ``x`` ``(5,)`` / ``(N, 5)`` among ``obstacles``."""
    def repulsive_force(
        self, q: _Rows, t: float = 0.0, obstacles: _Obstacles | None = None, robot_radius: float = 0.0
    ) -> _F64:
        """The repulsive field ``F`` of ``obstacles`` on each centre (zeros without obstacles)."""
    def reset(self) -> None:
        """Clears the memory (this law has none)."""
    @property
    def robot(self) -> SphericalRobot:
        """The robot model the law inverts (a copy)."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "taylor_predictive", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The law of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(TaylorPredictive.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class SphericalFl:
    """Feedback linearisation of the position (the paper's "FLC"): ``u = G^-1 (dr/dt + k e)``."""

    def __new__(
        cls,
        robot: SphericalRobot,
        *,
        gains: _Vec = ...,
        obstacle_feedback: Literal["tanh", "linear"] | str = "tanh",
        avoid_obstacles: bool = True,
        repulsion: dict[str, float] | None = None,
        tracking_point: _TrackingPoint | None = None,
    ) -> Self:
        """``gains`` [1/s] ((2, 2)), ``obstacle_feedback``, ``repulsion``, ``tracking_point``."""
    gains: Final[_T2]
    """``(k1, k2)`` [1/s]."""
    obstacle_feedback: Final[str]
    """``"tanh"`` or ``"linear"``."""
    avoid_obstacles: Final[bool]
    """Whether the error is shifted by the repulsive field."""
    repulsion: Final[dict[str, float]]
    """Repulsive field ``{eta, sigma}``."""
    tracking_point: Final[dict[str, Any]]
    """The tracked point (``{"kind": "centre"}`` or ``{"kind": "lean_aware", ...}``)."""
    def control(
        self,
        x: _Rows,
        t: float,
        reference: _Reference,
        dt: float = 0.01,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
    ) -> _Command:
        """``(v_d, status)`` for configurations ``x`` ``(5,)`` / ``(N, 5)`` among ``obstacles``."""
    def repulsive_force(
        self, q: _Rows, t: float = 0.0, obstacles: _Obstacles | None = None, robot_radius: float = 0.0
    ) -> _F64:
        """The repulsive field ``F`` of ``obstacles`` on each centre (zeros without obstacles)."""
    def reset(self) -> None:
        """Clears the memory (this law has none)."""
    @property
    def robot(self) -> SphericalRobot:
        """The robot model the law inverts (a copy)."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "spherical_fl", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The law of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(SphericalFl.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class TorqueCascade:
    """Lyapunov torque layer ``tau = Mbar (dv_d/dt + K e_v) + nbar`` around a kinematic law."""

    def __new__(
        cls,
        law: _SphericalLaw,
        robot: SphericalRobot | None = None,
        *,
        gains: _Vec = ...,
        fd_step: float = 1e-6,
        tau_max: float = ...,
    ) -> Self:
        """``robot``: the layer's own model (default: the law's); ``gains`` [1/s] ((10, 10)),
        ``fd_step`` (1e-6), ``tau_max`` [N m] (``inf``)."""
    gains: Final[_T2]
    """``K = diag(gains)`` [1/s]."""
    fd_step: Final[float]
    """Central-difference step of ``dv_d/dt``."""
    tau_max: Final[float]
    """Torque clamp [N m] (``inf``: none)."""
    def control(
        self,
        x: _Rows,
        t: float,
        reference: _Reference,
        dt: float = 0.01,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
    ) -> _Command:
        """``(tau, status)`` for states ``x`` ``(7,)`` / ``(N, 7)`` among ``obstacles``."""
    def desired_motion(
        self,
        x: _Rows,
        t: float,
        reference: _Reference,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
    ) -> tuple[_F64, _F64]:
        """``(v_d, dv_d/dt)`` (finite-difference total derivative) for states ``x``."""
    def reset(self) -> None:
        """Clears the memory (the layer keeps only its last record)."""
    @property
    def law(self) -> _SphericalLaw:
        """The kinematic law (a copy)."""
    @property
    def robot(self) -> SphericalRobot:
        """The torque layer's robot model (a copy, torque inputs)."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "torque_cascade", "law": {...}, ...}``)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The cascade of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(TorqueCascade.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

# ---- MPC ----

@final
class MpcSolution:
    """The answer of one MPC QP (``LinearMpc.solve``)."""

    @property
    def u(self) -> _F64:
        """The auxiliary input sequence ``U*`` ``(N, 2)``."""
    @property
    def u0(self) -> _F64:
        """The first input ``u*_0`` ``(2,)``."""
    @property
    def cost(self) -> float:
        """The MPC cost ``J(U*; e)`` (``inf`` when not usable)."""
    @property
    def status(self) -> str:
        """clarabel's outcome (``"solved"``, ``"almost_solved"``, ``"max_iterations"``, ...)."""
    @property
    def iterations(self) -> int:
        """clarabel iterations (0 when the hot start or the active-set step answered)."""
    @property
    def method(self) -> str:
        """``"hot_start"``, ``"active_set"``, ``"clarabel"`` or ``"none"``."""
    @property
    def polished(self) -> bool:
        """``u`` is the polished, KKT-verified exact optimum."""
    @property
    def active(self) -> list[int]:
        """The active inequality rows when polished, sorted."""
    @property
    def usable(self) -> bool:
        """``u`` is a minimiser."""

@final
class SolveInfo:
    """What the last ``LinearMpc.solve`` / ``control`` step did."""

    @property
    def status(self) -> str:
        """clarabel's outcome (see ``MpcSolution.status``)."""
    @property
    def iterations(self) -> int:
        """clarabel iterations."""
    @property
    def method(self) -> str:
        """The path that answered (see ``MpcSolution.method``)."""
    @property
    def solve_time(self) -> float:
        """Wall time of the step [s], measured in Rust."""
    @property
    def polished(self) -> bool:
        """The answer was polished to the exact optimum."""
    @property
    def control_status(self) -> str:
        """The status reported with the command (one of ``STATUS_NAMES``)."""
    @property
    def fallback(self) -> bool:
        """The command came from the fallback."""

@final
class LinearMpc:
    """Online linear MPC of the unicycle tracking error (clarabel + exact polish)."""

    def __new__(
        cls,
        *,
        horizon: int = 10,
        period: float = 0.02,
        q: _Vec | None = None,
        r: _Vec | None = None,
        p: _Vec | None = None,
        u_min: _Vec | None = None,
        u_max: _Vec | None = None,
        du_max: _Vec | None = None,
        formulation: Literal["condensed", "sparse"] | str = "condensed",
        linearization: Literal["at_time", "fixed", "along_horizon"] | str = "at_time",
        discretization: Literal["euler", "zoh"] | str = "euler",
        nominal: _Vec | None = None,
        input_bounds: Literal["fixed", "from_limits"] | str = "fixed",
        limits: _Limits | None = None,
        polish: bool = True,
        hot_start: bool = True,
        active_set: bool = True,
        max_iter: int = 100,
        tol: float = 1e-08,
        time_limit: float = ...,
    ) -> Self:
        """Settings by keyword (the names of scenario files); ``limits`` a dict or
        ``(v_min, v_max, omega_max)``."""
    horizon: Final[int]
    """Horizon ``N``."""
    period: Final[float]
    """Sampling period ``T`` [s]."""
    q: Final[_T3]
    """State weights."""
    r: Final[_T2]
    """Input weights."""
    p: Final[_T3]
    """Terminal weights."""
    u_min: Final[_T2]
    """Lower input bound."""
    u_max: Final[_T2]
    """Upper input bound."""
    du_max: Final[_T2 | None]
    """Input-rate bound (``None``: none)."""
    formulation: Final[str]
    """``"condensed"`` or ``"sparse"``."""
    linearization: Final[str]
    """``"at_time"``, ``"fixed"`` or ``"along_horizon"``."""
    discretization: Final[str]
    """``"euler"`` or ``"zoh"``."""
    nominal: Final[_T2]
    """Nominal operating point ``(v_r, omega_r)``."""
    input_bounds: Final[str]
    """``"fixed"`` or ``"from_limits"``."""
    limits: Final[dict[str, float]]
    """Command limits ``{v_min, v_max, omega_max}``."""
    polish: Final[bool]
    """Polish to the exact optimum."""
    hot_start: Final[bool]
    """Hot start from the previous active set."""
    active_set: Final[bool]
    """The exact dual active-set step before clarabel."""
    max_iter: Final[int]
    """clarabel iteration limit."""
    tol: Final[float]
    """clarabel tolerance."""
    time_limit: Final[float]
    """clarabel time limit [s]."""
    def solve(self, e: _Vec) -> MpcSolution:
        """Solves the QP at the error ``e`` ``(3,)`` with the current model."""
    def control(self, x: _Rows, t: float, reference: _Reference, dt: float | None = None) -> _Command:
        """One closed-loop step per row of ``x`` ``(3,)`` / ``(N, 3)`` (``dt`` default: ``period``)."""
    def qp_matrices(
        self, e: _Vec, formulation: Literal["condensed", "sparse"] | str | None = None
    ) -> dict[str, Any]:
        """The QP at ``e`` in clarabel's standard form (dense and CSC arrays)."""
    def set_model(self, v_r: float, omega_r: float) -> None:
        """Uses one model built at ``(v_r, omega_r)`` for every stage."""
    def set_previous_input(self, u: _Vec | None) -> None:
        """Sets ``u_{-1}`` of the ``du_max`` rows (``None``: no bound on ``u_0``)."""
    def reset(self) -> None:
        """Clears every row's memory and forgets the number of rows."""
    @property
    def last_solve(self) -> SolveInfo:
        """What the last ``solve`` / ``control`` step of row 0 did."""
    @property
    def mode(self) -> int:
        """Row 0's last mode: 0 clarabel's answer, 1 polished, 2 fallback."""
    @property
    def n_rows(self) -> int:
        """Rows ``control`` is sized for (0 before the first call / after ``reset()``)."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (``{"kind": "linear_mpc", ...}``, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The controller of a spec dict (``to_dict()`` output; a missing ``kind`` is filled in)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(LinearMpc.from_dict, (spec,))`` (without the memory)."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class ExplicitMpc:
    """Explicit MPC law: piecewise-affine ``u*(e) = F_i e + g_i`` on critical regions."""

    @staticmethod
    def build(
        *,
        progress: Callable[[dict[str, int]], object] | bool | None = None,
        v_r: float = 0.45,
        omega_r: float = -0.3,
        period: float = 0.02,
        horizon: int = 10,
        q: _Vec | None = None,
        r: _Vec | None = None,
        p: _Vec | None = None,
        u_min: _Vec | None = None,
        u_max: _Vec | None = None,
        limits: _Limits | None = None,
        box_lo: _Vec | None = None,
        box_hi: _Vec | None = None,
        discretization: Literal["euler", "zoh"] | str = "euler",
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
    ) -> ExplicitMpc:
        """Builds the law of the problem given by keywords (the Rust ``BuildSpec`` names)."""
    @staticmethod
    def load(path: _PathLike) -> ExplicitMpc:
        """A law from a ``.json`` (full) or ``.bin`` (evaluation data) file."""
    @staticmethod
    def from_bytes(data: bytes) -> ExplicitMpc:
        """A law from the compact binary form (``to_bytes()``), validated."""
    @staticmethod
    def from_json(text: str) -> ExplicitMpc:
        """A law from its JSON text, validated."""
    def save(self, path: _PathLike) -> Path:
        """Saves the law (``.json`` or ``.bin``); returns the path."""
    def to_bytes(self) -> bytes:
        """The compact binary form (what the no_std core reads)."""
    def to_json(self) -> str:
        """The full law as JSON text."""
    def evaluate(self, e: _Rows, fallback: LinearMpc | None = None) -> tuple[_F64, int | NDArray[np.int64]]:
        """``(u, region)`` at ``e`` ``(3,)`` / ``(N, 3)``; region -1 outside the box, -2 uncovered."""
    def plot_slice(
        self,
        path: _PathLike,
        fixed_axis: int = 2,
        fixed_value: float = 0.0,
        *,
        resolution: int = 300,
        annotate: bool = True,
        title: str | None = None,
        tol: float = 1e-9,
        dpi: int = 120,
    ) -> Path:
        """Plots the slice ``e[fixed_axis] = fixed_value`` of the partition to ``path`` (PNG)."""
    @property
    def n_regions(self) -> int:
        """Number of regions."""
    @property
    def problem_hash(self) -> str:
        """SHA-256 of the problem data (hex)."""
    @property
    def operating_point(self) -> tuple[float, float]:
        """``(v_r, omega_r)``."""
    @property
    def period(self) -> float:
        """Sampling period ``T`` [s]."""
    @property
    def horizon(self) -> int:
        """Horizon ``N``."""
    @property
    def discretization(self) -> str:
        """``"euler"`` or ``"zoh"``."""
    @property
    def box_lo(self) -> _F64:
        """Lower corner of the parameter box ``(3,)``."""
    @property
    def box_hi(self) -> _F64:
        """Upper corner of the parameter box ``(3,)``."""
    @property
    def has_full_law(self) -> bool:
        """The full law is held (not only the evaluation data)."""
    @property
    def regions(self) -> dict[str, Any]:
        """The regions as arrays (``H``, ``k``, ``F``, ``g``, ``neighbors``, ...)."""
    @property
    def problem(self) -> dict[str, Any] | None:
        """The problem of the full law (``build`` keywords, ``A``, ``B``), ``None`` from binary."""
    @property
    def build_stats(self) -> dict[str, float] | None:
        """Statistics of the build that made this law (``None`` for a loaded one)."""

# ---- obstacles ----

@final
class Motion:
    """How an obstacle moves: a pure function of time for its position."""

    @staticmethod
    def constant_velocity(origin: _Pair, velocity: _Pair, t0: float = 0.0) -> Motion:
        """``p(t) = origin + velocity (t - t0)``."""
    @staticmethod
    def waypoints(times: _F64 | Sequence[float], positions: _Points, looping: bool = False) -> Motion:
        """Piecewise linear through ``positions`` ``(n, 2)`` at increasing ``times`` ``(n,)``."""
    @staticmethod
    def circular(center: _Pair, radius: float, omega: float, phase: float = 0.0) -> Motion:
        """``p(t) = center + radius [cos(omega t + phase), sin(omega t + phase)]``."""
    @staticmethod
    def sinusoid(center: _Pair, amplitude: _Pair, omega: float, phase: float = 0.0) -> Motion:
        """``p(t) = center + amplitude sin(omega t + phase)``."""
    @staticmethod
    def along_reference(
        reference: _Reference, time_offset: float = 0.0, time_scale: float = 1.0, offset: _Pair | None = None
    ) -> Motion:
        """``p(t) = r(time_offset + time_scale t) + offset``."""
    @property
    def kind(self) -> str:
        """``"constant_velocity"``, ``"waypoints"``, ``"circular"``, ``"sinusoid"``, ``"along_reference"``."""
    def __eq__(self, other: object, /) -> bool:
        """Equal motion laws."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class Obstacle:
    """A convex shape (circle, box, polygon, capsule), static at ``position`` or moving."""

    @staticmethod
    def circle(radius: float, position: _Pair | None = None, *, motion: Motion | None = None) -> Obstacle:
        """A disc of ``radius`` [m]."""
    @staticmethod
    def box(
        half_extents: _Pair,
        position: _Pair | None = None,
        angle: float = 0.0,
        *,
        motion: Motion | None = None,
    ) -> Obstacle:
        """A box with ``half_extents`` ``(hx, hy)`` [m], rotated by ``angle``."""
    @staticmethod
    def polygon(
        vertices: _Points, position: _Pair | None = None, angle: float = 0.0, *, motion: Motion | None = None
    ) -> Obstacle:
        """A convex polygon with ``vertices`` ``(K, 2)`` in its own frame."""
    @staticmethod
    def capsule(
        half_length: float,
        radius: float,
        position: _Pair | None = None,
        angle: float = 0.0,
        *,
        motion: Motion | None = None,
    ) -> Obstacle:
        """A segment of ``half_length`` inflated by ``radius``, rotated by ``angle``."""
    @property
    def kind(self) -> str:
        """``"circle"``, ``"box"``, ``"polygon"`` or ``"capsule"``."""
    @property
    def angle(self) -> float:
        """Orientation [rad] (constant)."""
    @property
    def motion(self) -> Motion | None:
        """The motion law, ``None`` for a static obstacle."""
    @property
    def is_static(self) -> bool:
        """True for a static obstacle."""
    @property
    def bounding_radius(self) -> float:
        """Radius of the smallest disc about the frame origin that contains it [m]."""
    def pose(self, t: float = 0.0) -> _F64:
        """Pose ``[x, y, angle]`` at time ``t``, ``(3,)``."""
    def velocity(self, t: float = 0.0) -> _F64:
        """Velocity ``[vx, vy]`` [m/s] at time ``t``, ``(2,)``."""
    def to_dict(self) -> _Spec:
        """The obstacle as a dict (``{"shape": {...}, "motion": {...}}``, a scenario entry)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The obstacle of a dict (``to_dict()`` output), validated."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(Obstacle.from_dict, (dict,))``."""
    def __eq__(self, other: object, /) -> bool:
        """Equal shapes and motions."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class FuzzyEngine:
    """A Mamdani fuzzy engine of the leader–follower formation method (spec formation §7.2, §8,
    §9; see docs/fuzzy.md): ``"tracking"`` ``(d, alpha) -> (v_c, omega_c)``,
    ``"obstacle_avoiding"`` ``(d_TO, theta_TO) -> omega'`` and ``"vehicle_avoiding"``
    ``(d_TV, v_ap, theta_TV) -> omega'``."""

    def __new__(
        cls,
        table: Literal["tracking", "obstacle_avoiding", "vehicle_avoiding"] = "tracking",
        defuzz: Literal["grid", "exact"] = "grid",
        points: int = 361,
        extend: float = 0.4,
    ) -> Self:
        """The table's engine; the centroid on ``points`` uniform points of the output universe
        extended by ``extend`` (``"grid"``, the spec's) or exactly (``"exact"``)."""
    @property
    def table(self) -> str:
        """The table's name."""
    @property
    def n_inputs(self) -> int:
        """Number of inputs."""
    @property
    def n_outputs(self) -> int:
        """Number of outputs."""
    @property
    def input_universes(self) -> list[tuple[float, float]]:
        """The inputs' universes ``[(lo, hi), ...]``."""
    @property
    def output_universes(self) -> list[tuple[float, float]]:
        """The outputs' universes ``[(lo, hi), ...]``."""
    @property
    def input_sets(self) -> list[list[tuple[str, tuple[float, float, float, float]]]]:
        """Per input ``[("tri" | "trap", (a, b, c, d)), ...]`` in rule-index order."""
    @property
    def output_sets(self) -> list[list[tuple[str, tuple[float, float, float, float]]]]:
        """Per output, as :attr:`input_sets`."""
    @property
    def input_clamped(self) -> list[bool]:
        """Whether each input is clamped into its universe."""
    @property
    def rules(self) -> list[tuple[list[int | None], list[int | None]]]:
        """``[(antecedent, consequent), ...]`` as set indices (``None``: not part of the rule)."""
    def infer(self, x: _Rows) -> _F64:
        """``(n_inputs,)`` gives ``(n_outputs,)``, ``(N, n_inputs)`` gives ``(N, n_outputs)``."""

@final
class ObstacleField:
    """Obstacles with time-dependent queries for a robot disc (batched over points)."""

    def __new__(cls, obstacles: Iterable[Obstacle]) -> Self:
        """A field of ``obstacles`` (may be empty)."""
    def signed_distance(self, points: _Rows, radius: float = 0.0, t: float = 0.0) -> float | _F64:
        """Signed distance of the disc to the nearest obstacle (``inf`` for an empty field)."""
    def nearest(
        self, points: _Rows, radius: float = 0.0, t: float = 0.0
    ) -> tuple[float | _F64, int | NDArray[np.int64], _F64, _F64]:
        """``(distance, index, point, normal)`` of the nearest obstacle."""
    def within(self, point: _Pair, radius: float = 0.0, t: float = 0.0, *, max_distance: float) -> list[int]:
        """Indices of the obstacles within ``max_distance`` of the disc at ``point``."""
    def time_to_contact(
        self, points: _Rows, velocities: _Rows, radius: float = 0.0, t: float = 0.0, *, horizon: float
    ) -> tuple[float | _F64, int | NDArray[np.int64]]:
        """``(toi, index)`` of the first contact over ``[t, t + horizon]`` (``inf``, -1: none)."""
    def poses(self, t: float = 0.0) -> _F64:
        """Poses ``[x, y, angle]`` of all obstacles at time ``t``, ``(K, 3)``."""
    def velocities(self, t: float = 0.0) -> _F64:
        """Velocities ``[vx, vy]`` of all obstacles at time ``t``, ``(K, 2)``."""
    @property
    def obstacles(self) -> list[Obstacle]:
        """The obstacles, a new list."""
    @property
    def has_moving(self) -> bool:
        """True when some obstacle moves."""
    def __len__(self) -> int:
        """Number of obstacles."""
    def to_list(self) -> list[_Spec]:
        """The obstacles as dicts (see ``Obstacle.to_dict``)."""
    @classmethod
    def from_list(cls, items: Sequence[_Spec]) -> Self:
        """The field of a list of obstacle dicts (``to_list()`` output)."""
    def __reduce__(self) -> tuple[Callable[[list[_Spec]], Self], tuple[list[_Spec]]]:
        """Pickles as ``(ObstacleField.from_list, (list,))``."""

# ---- systems and simulation ----

@final
class System:
    """One environment: a plant, its agents (controller, reference, shift), obstacles, robot
    radius, step, integrator and control application (the system of a scenario file)."""

    def __new__(
        cls,
        model: _Model,
        controller: _Agents | None = None,
        reference: _References | None = None,
        *,
        agents: Iterable[_Agent] | None = None,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
        dt: float = 0.01,
        integrator: _Integrator | str = "rk4",
        control: _ControlApplication | str = "held",
    ) -> Self:
        """``controller`` one or a list (one agent each), or ``agents`` dicts ``{"controller",
        "reference", "time_offset", "offset", "name"}``; ``reference`` is required."""
    def batch(self, x0: _States, *, shifts: _Rows | None = None, parallel: bool = True) -> BatchSim:
        """One environment per start state, references shifted by ``shifts`` ``(N,)`` / ``(N, 3)``."""
    def simulate(
        self,
        x0: _States,
        *,
        duration: float | None = None,
        steps: int | None = None,
        stride: int = 1,
        shifts: _Rows | None = None,
        parallel: bool = True,
    ) -> Trajectory:
        """Simulates from ``x0`` for ``steps`` steps or ``duration`` seconds."""
    def to_toml(self) -> str:
        """The system as TOML text (what ``from_toml`` reads)."""
    @staticmethod
    def from_toml(source: str) -> System:
        """The system of TOML text."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The system of a dict (``to_dict()`` output)."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(System.from_dict, (spec,))``."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]
    @property
    def model(self) -> _Model:
        """The plant model (a model object)."""
    @property
    def controllers(self) -> list[_Controller]:
        """The agents' controllers, leader first."""
    @property
    def reference(self) -> _Reference:
        """The shared reference."""
    @property
    def obstacles(self) -> ObstacleField:
        """The obstacles."""
    @property
    def n_agents(self) -> int:
        """Agents per environment."""
    @property
    def robot_radius(self) -> float:
        """Robot disc radius [m]."""
    @property
    def dt(self) -> float:
        """Step [s]."""
    @property
    def integrator(self) -> str:
        """Integrator name."""
    @property
    def control(self) -> str:
        """``"held"`` or ``"every_stage"``."""

def simulate(
    model: _Model,
    controller: _Agents,
    reference: _References,
    x0: _States,
    *,
    dt: float = 0.01,
    duration: float | None = None,
    steps: int | None = None,
    integrator: _Integrator | str = "rk4",
    control: _ControlApplication | str = "held",
    stride: int = 1,
    parallel: bool = True,
    obstacles: _Obstacles | None = None,
    robot_radius: float = 0.0,
    shifts: _Rows | None = None,
) -> Trajectory:
    """Closed-loop simulation from ``x0`` (``System(...).simulate(x0, ...)``); give ``steps`` or ``duration``."""

@final
class BatchSim:
    """``N`` environments stepped together; rollouts continue from the current state."""

    def __new__(
        cls,
        model: _Model,
        controller: _Agents,
        reference: _References,
        x0: _States,
        *,
        dt: float = 0.01,
        integrator: _Integrator | str = "rk4",
        control: _ControlApplication | str = "held",
        parallel: bool = True,
        obstacles: _Obstacles | None = None,
        robot_radius: float = 0.0,
        shifts: _Rows | None = None,
    ) -> Self:
        """Built like ``simulate`` (or by ``System.batch``)."""
    def rollout(self, steps: int, stride: int = 1) -> Trajectory:
        """Advances every environment ``steps`` steps; returns the recorded trajectory."""
    @property
    def time(self) -> float:
        """Current simulation time [s]."""
    @property
    def n_envs(self) -> int:
        """Number of environments ``N``."""
    @property
    def num_envs(self) -> int:
        """Number of environments ``N`` (Gymnasium's name)."""
    def reset(
        self, seed: int | None = None, *, states: _States | None = None, noise: _Vec | None = None
    ) -> tuple[_F64, dict[str, Any]]:
        """Back to the start states (``noise``: ``(nx,)`` deviations, seeded); ``(obs, info)``."""
    def step(self, actions: _States) -> tuple[_F64, dict[str, Any]]:
        """One step with ``actions`` ``(N, nu)`` / ``(N, K, nu)`` held in place of the controllers."""
    @property
    def max_steps(self) -> int | None:
        """Steps after a reset at which ``step`` reports ``truncated`` (``None``: never)."""
    @max_steps.setter
    def max_steps(self, value: int | None) -> None: ...
    @property
    def n_agents(self) -> int:
        """Agents per environment ``K``."""
    @property
    def dt(self) -> float:
        """Time step [s]."""
    @property
    def integrator(self) -> str:
        """Integration method name."""
    @property
    def control(self) -> str:
        """``"held"`` or ``"every_stage"``."""
    @property
    def parallel(self) -> bool:
        """Whether environments run in parallel."""
    @property
    def uses_lanes(self) -> bool:
        """True when rollouts run the registry's lane kernel (same bits either way)."""
    @property
    def states(self) -> _F64:
        """Current states ``(N, nx)`` (``(N, K, nx)`` with several agents; a copy); settable."""
    @states.setter
    def states(self, value: _States) -> None: ...
    @property
    def start_states(self) -> _F64:
        """The start states :meth:`reset` returns to (shaped as :attr:`states`)."""
    @property
    def system(self) -> System:
        """The system the batch runs."""
    @property
    def model(self) -> _Model:
        """The plant model (a copy)."""

def trajectory_metrics(trajectory: Trajectory, settle_threshold: float = 0.05) -> dict[str, _F64]:
    """Metrics of every robot: metric name -> float64 ``(N,)`` (``(N, K)`` with agents)."""

def registry() -> dict[str, list[dict[str, Any]]]:
    """The plants and controllers: ``{"controllers": [...], "plants": [...]}`` with their defaults."""

# ---- formations ----

_Ttc: TypeAlias = Literal["npi", "flc", "pp", "dp", "pn"]

@final
class Formation:
    """A leader–follower formation (spec formation; docs/formation.md): differential-drive robots
    with the tracking controller ``ttc`` and its §13 gains, the ``preset`` the rest starts from, and
    any ``[formation]`` field as a keyword; or spherical robots with ``spherical={...}`` (the
    ``[formation.spherical]`` table) and no ``ttc``."""

    def __new__(cls, ttc: _Ttc | None = None, **kwargs: Any) -> Self:
        """The formation (``ttc`` ``"flc"`` unless given or ``spherical``); an unknown key or a bad
        value is a ``ParameterError`` naming the field."""
    ttc: Final[str | None]
    """The tracking controller of every robot (``None`` for spherical robots)."""
    spherical: Final[dict[str, Any] | None]
    """The spherical robots' settings (``None``: differential-drive robots)."""
    preset: Final[str]
    """``"spec"`` or ``"report"``."""
    mode: Final[str | None]
    """The supervisor mode override (``"improved"`` | ``"report"``)."""
    pn_fix: Final[bool | None]
    """PN with the spec's fix (``None``: the default, on)."""
    robots: Final[tuple[dict[str, Any], ...]]
    """Per-robot gains replacing the §13 ones (empty: none)."""
    followers: Final[tuple[tuple[float, float], ...]]
    """The followers' nominal ``(p, q)`` [m]."""
    starts: Final[tuple[tuple[float, float, float], ...]]
    """The start poses, leader first."""
    plan: Final[dict[str, Any]]
    """The leader's plan (``start``, ``speed``, ``segments``)."""
    obstacles: Final[tuple[dict[str, Any], ...]]
    """The obstacles."""
    @property
    def n_robots(self) -> int:
        """Robots per formation ``K``."""
    @property
    def is_spherical(self) -> bool:
        """``True`` for a formation of spherical robots."""
    @property
    def label(self) -> str:
        """The default label of a run: ``"FLC"`` or ``"SPHERICAL"``."""
    def to_dict(self) -> _Spec:
        """The spec as a dict (what ``from_dict`` and scenario files read)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The object of a spec dict."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(Formation.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class FormationScenario:
    """A formation scenario: a base formation and the variants compared on it."""

    @staticmethod
    def from_toml(source: str) -> FormationScenario:
        """Parses and validates a formation scenario written in TOML."""
    def to_toml(self) -> str:
        """The scenario as TOML text."""
    def variants(self) -> list[tuple[str, Formation]]:
        """The compared variants as ``(label, Formation)`` pairs."""
    def run(self) -> list[tuple[str, dict[str, Any]]]:
        """Runs every variant; ``[(label, result dict), ...]``."""
    name: Final[str]
    """Short identifier."""
    description: Final[str]
    """One-line description."""
    duration: Final[float]
    """Simulated time [s]."""
    formation: Final[dict[str, Any]]
    """The base formation's table."""
    metrics: Final[dict[str, Any]]
    """Metric settings (``settle_time``, ``noise_time``)."""
    @property
    def starts(self) -> list[list[tuple[float, float, float]]]:
        """The start rows (empty: each variant's ``starts``)."""
    @property
    def steps(self) -> int:
        """Steps of each run."""
    def to_dict(self) -> _Spec:
        """The scenario as a dict."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The scenario of a dict, validated."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(FormationScenario.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

def simulate_formation(
    formation: Formation,
    steps: int = 4000,
    starts: _F64 | Sequence[Sequence[float]] | Sequence[Sequence[Sequence[float]]] | None = None,
    record: Literal["full", "final"] = "full",
    parallel: bool = True,
) -> dict[str, Any]:
    """Runs ``N`` formations for ``steps`` steps; the arrays as a dict (``nonholo.simulate_formation``
    wraps it in a ``FormationResult``)."""

def list_formation_scenarios() -> list[tuple[str, str]]:
    """The built-in formation scenarios as ``(name, description)`` pairs."""

def load_formation_scenario(name_or_path: _PathLike) -> FormationScenario:
    """A built-in formation scenario by name, or a TOML file."""

# ---- scenarios ----

@final
class Scenario:
    """A scenario: metadata, one system and the controllers compared on every start state."""

    @staticmethod
    def from_toml(source: str) -> Scenario:
        """Parses and validates a scenario written in TOML."""
    def to_toml(self) -> str:
        """The scenario as TOML text (what ``from_toml`` reads back)."""
    def run(self) -> ScenarioResult:
        """Runs every controller on every robot."""
    def systems(self) -> list[tuple[str, System]]:
        """Every controller's system, as ``(label, System)`` pairs in file order."""
    robot_radius: Final[float]
    """Robot disc radius [m]."""
    plant: Final[dict[str, Any]]
    """The plant spec."""
    reference: Final[dict[str, Any]]
    """The reference spec."""
    initial: Final[dict[str, Any]]
    """The start states (``states``, ``shifts``, ``random``)."""
    agents: Final[tuple[dict[str, Any], ...]]
    """The agents (empty: one agent per controller)."""
    obstacles: Final[tuple[dict[str, Any], ...]]
    """The obstacles (``Obstacle.to_dict`` form)."""
    metrics: Final[dict[str, Any]]
    """Metric settings."""
    @property
    def starts(self) -> list[list[float]]:
        """The start state of every environment, ``(N, K * nx)``."""
    @property
    def name(self) -> str:
        """Short identifier."""
    @property
    def description(self) -> str:
        """One-line description."""
    @property
    def dt(self) -> float:
        """Step [s]."""
    @property
    def duration(self) -> float:
        """Simulated time [s]."""
    @property
    def steps(self) -> int:
        """Number of steps, ``round(duration / dt)``."""
    @property
    def integrator(self) -> str:
        """Integrator name."""
    @property
    def control(self) -> str:
        """``"held"`` or ``"every_stage"``."""
    @property
    def seed(self) -> int:
        """Seed of the random starts."""
    @property
    def model(self) -> str:
        """Plant model name (``"unicycle"``, ``"diffdrive"``, ``"spherical"``)."""
    @property
    def controllers(self) -> list[str]:
        """Controller labels, in file order (the tables are in ``to_dict()["controllers"]``)."""
    @property
    def n_robots(self) -> int:
        """Number of environments (start states)."""
    @property
    def n_agents(self) -> int:
        """Agents per environment."""
    def to_dict(self) -> _Spec:
        """The scenario as a dict (the TOML file's tables, what ``from_dict`` reads)."""
    @classmethod
    def from_dict(cls, d: _Spec) -> Self:
        """The scenario of a dict (e.g. an edited ``to_dict()``), validated."""
    def __reduce__(self) -> tuple[Callable[[_Spec], Self], tuple[_Spec]]:
        """Pickles as ``(Scenario.from_dict, (spec,))``."""
    def __getattribute__(self, name: str, /) -> Any:
        """Any other name: the spec field (``AttributeError`` for an unknown one)."""
    def __eq__(self, other: object, /) -> bool:
        """Equal specs."""
    __hash__: ClassVar[None]  # type: ignore[assignment]

def list_scenarios() -> list[tuple[str, str]]:
    """The built-in scenarios as ``(name, description)`` pairs."""

def builtin_source(name: str) -> str:
    """The TOML source of the built-in scenario ``name``."""

def load_scenario(name_or_path: _PathLike | Scenario) -> Scenario:
    """A built-in name or the path of a TOML file (a ``Scenario`` is returned as is)."""

def run_scenario(name_or_path: _PathLike | Scenario) -> ScenarioResult:
    """Loads (as ``load_scenario``) and runs a scenario."""
