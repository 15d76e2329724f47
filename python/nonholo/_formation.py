"""Formation results: :class:`FormationResult` (the arrays of one run of ``N`` formations) and the
front-end functions :func:`simulate_formation` and :func:`run_formation_scenario`.

Array layout (C order, float64 unless noted): ``t (T+1,)``, ``pose (T+1, N, K, 3)`` (leader
first), ``target`` and ``weights (T, N, K, 3)``, ``command`` and ``wheels (T, N, K, 2)``
(``[ω_R, ω_L]`` rad/s: the saturated command and the filtered wheel speeds that drove the robot),
``stopped``/``saturated``/``crossing (T, N, K)`` bool, ``robot_clearance``/``obstacle_clearance
(T+1, N, K)`` [m], ``p``/``q (T, N, K−1)`` [m] and ``convoy (T, N, K−1)`` bool. With
``record="final"`` only ``pose`` (the final poses, ``(1, N, K, 3)``), ``metrics`` and the convoy
windows are filled: ``window_table (N, K−1, 6)`` (narrowed from / to, closed from / to [s], NaN
for never; the largest ``p`` [m]; the steps in the convoy), and ``windows`` the same as a dict per
follower, built on first use.

A formation of spherical robots (``Formation(spherical={})``, ``spherical`` true) fills the same
arrays with the sphere's meaning: ``command`` the torques ``[τ_β, τ_φ]`` N·m, ``wheels`` the
rolling rates ``[β̇, φ̇]`` rad/s, ``weights`` ``(1, |F_O|/η_O, |F_V|/η_V)`` and θ of ``pose`` the
direction of travel (docs/formation.md, "Spherical formations").

>>> import nonholo
>>> run = nonholo.simulate_formation(nonholo.Formation("flc"), steps=4000)
>>> bool((run.metrics["max_error_settled"] < 0.15).all())
True
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _native

_F64 = NDArray[np.float64]
_Bool = NDArray[np.bool_]

_ARRAYS = (
    "target",
    "weights",
    "command",
    "wheels",
    "stopped",
    "saturated",
    "crossing",
    "robot_clearance",
    "obstacle_clearance",
    "p",
    "q",
    "convoy",
)


@dataclass(frozen=True)
class FormationResult:
    """One run of ``N`` formations of ``K`` robots (see the module docstring for the arrays)."""

    label: str
    dt: float
    spherical: bool
    t: _F64
    pose: _F64
    metrics: dict[str, _F64]
    window_table: _F64
    target: _F64 | None = None
    weights: _F64 | None = None
    command: _F64 | None = None
    wheels: _F64 | None = None
    stopped: _Bool | None = None
    saturated: _Bool | None = None
    crossing: _Bool | None = None
    robot_clearance: _F64 | None = None
    obstacle_clearance: _F64 | None = None
    p: _F64 | None = None
    q: _F64 | None = None
    convoy: _Bool | None = None
    formation: _native.Formation | None = field(default=None, compare=False)

    @classmethod
    def from_dict(
        cls, d: dict[str, Any], label: str = "", formation: _native.Formation | None = None
    ) -> FormationResult:
        """A result from the native dict."""
        arrays = {name: d[name] for name in _ARRAYS if name in d}
        return cls(
            label=label,
            dt=float(d["dt"]),
            spherical=bool(d.get("spherical", False)),
            t=d["t"],
            pose=d["pose"],
            metrics=dict(d["metrics"]),
            window_table=d["windows"],
            formation=formation,
            **arrays,
        )

    @cached_property
    def windows(self) -> list[list[dict[str, Any]]]:
        """Each formation's followers' convoy windows: ``narrowed`` and ``closed`` (``(from, to)``
        [s], or ``None``: never), ``max_p`` [m] and ``convoy_steps``."""

        def span(a: float, b: float) -> tuple[float, float] | None:
            return None if np.isnan(a) else (float(a), float(b))

        return [
            [
                {
                    "narrowed": span(r[0], r[1]),
                    "closed": span(r[2], r[3]),
                    "max_p": float(r[4]),
                    "convoy_steps": int(r[5]),
                }
                for r in rows
            ]
            for rows in self.window_table
        ]

    @property
    def n_formations(self) -> int:
        """Formations ``N``."""
        return int(self.pose.shape[1])

    @property
    def n_robots(self) -> int:
        """Robots per formation ``K``."""
        return int(self.pose.shape[2])

    @property
    def error(self) -> _F64:
        """Position tracking error ``e_z = p* − p``, ``(T, N, K, 2)`` (needs a full record)."""
        if self.target is None:
            raise ValueError("the run was recorded with record='final': no per-step arrays")
        return self.target[..., :2] - self.pose[:-1, ..., :2]

    def metric_table(self, formation: int = 0) -> list[dict[str, float]]:
        """One dict of metrics per robot of formation ``formation``."""
        return [{k: float(v[formation, i]) for k, v in self.metrics.items()} for i in range(self.n_robots)]


def simulate_formation(
    formation: _native.Formation,
    steps: int = 4000,
    starts: Any = None,
    record: str = "full",
    parallel: bool = True,
) -> FormationResult:
    """Runs ``N`` formations of ``formation`` for ``steps`` steps (``starts``: ``None``, ``(K, 3)``
    or ``(N, K, 3)`` poses, leader first). A batch equals ``N`` single runs bit for bit."""
    d = _native.simulate_formation(formation, steps, starts, record, parallel)  # type: ignore[arg-type]
    return FormationResult.from_dict(d, label=formation.label, formation=formation)


def run_formation_scenario(name_or_path: str) -> list[FormationResult]:
    """Loads a built-in formation scenario (or a TOML file) and runs every variant."""
    sc = _native.load_formation_scenario(name_or_path)
    formations = dict(sc.variants())
    return [FormationResult.from_dict(d, label=label, formation=formations[label]) for label, d in sc.run()]
