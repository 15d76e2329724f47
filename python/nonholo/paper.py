"""Published and reference numbers the reports compare against: plain data, no logic.

Two sources:

- :data:`PAPER_TABLES` — Tables 3–5 of Keymasi-Khalaji, Mokhtari & Bathaei, "Predictive control for
  the navigation of spherical robots in obstacle-rich environments", *Sci. Rep.* 15:13859 (2025),
  as restated in spec ``spherical.md`` §8, keyed by the name of the built-in scenario that
  reconstructs each table. The column meaning is the spec's reconstruction (e_x, e_y under FLC,
  e_x, e_y under MPC, two torques under FLC, two under MPC); *which* torque channel (φ or β) the
  paper lists first is not recoverable, hence τ₁, τ₂. Units presumably m (MSE m²) and N·m. The
  paper does not say which starting point its tables belong to.
- :data:`RECONSTRUCTION_REFERENCE` — spec ``spherical.md`` §10.1: the numbers the reconstruction's
  own simulation produced (Model O, RK4, dt = 5·10⁻³ s, defaults of §9), per scenario, starting
  point (= robot index) and controller. A re-implementation is expected to land near these, not
  near the paper's (geometry, gains and model are reconstructed).

The spec expects neither set to be reproduced exactly; compare orders of magnitude and the
FLC-vs-MPC ordering.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

__all__ = [
    "PAPER_COLUMNS",
    "PAPER_ROWS",
    "PAPER_TABLES",
    "RECONSTRUCTION_OBSTACLE_FREE",
    "RECONSTRUCTION_REFERENCE",
    "PaperTable",
    "ReferenceRun",
    "paper_table_for",
    "reference_runs_for",
]

#: The eight columns of Tables 3–5, in the paper's order (spec spherical.md §8).
PAPER_COLUMNS: tuple[str, ...] = (
    "e_x FLC",
    "e_y FLC",
    "e_x MPC",
    "e_y MPC",
    "τ₁ FLC",
    "τ₂ FLC",
    "τ₁ MPC",
    "τ₂ MPC",
)

#: The three rows of Tables 3–5: row label and the metric-key prefix it corresponds to.
PAPER_ROWS: tuple[tuple[str, str], ...] = (("RMS", "rms"), ("MAE", "mae"), ("MSE", "mse"))


@dataclass(frozen=True)
class PaperTable:
    """One of the paper's Tables 3–5: its number, what it shows and its 3 × 8 numbers.

    ``rows`` maps ``"RMS"`` / ``"MAE"`` / ``"MSE"`` to the eight values in :data:`PAPER_COLUMNS`
    order, copied from spec spherical.md §8.
    """

    number: int
    title: str
    scenario: str
    rows: Mapping[str, tuple[float, ...]]

    def value(self, row: str, column: str) -> float:
        """The number in ``row`` (``"RMS"``, ...) and ``column`` (one of :data:`PAPER_COLUMNS`)."""
        return self.rows[row][PAPER_COLUMNS.index(column)]


def _table(number: int, title: str, scenario: str, rms: tuple[float, ...], mae: tuple[float, ...],
           mse: tuple[float, ...]) -> PaperTable:  # fmt: skip
    return PaperTable(number, title, scenario, MappingProxyType({"RMS": rms, "MAE": mae, "MSE": mse}))


#: The paper's Tables 3–5 keyed by the built-in scenario reconstructing each (spec spherical.md §8).
#: ``spherical-spiral-moving`` and the Model L variants ``spherical-lean-*`` have no paper table.
PAPER_TABLES: Mapping[str, PaperTable] = MappingProxyType(
    {
        "spherical-diamond-static": _table(
            3,
            "diamond, six static obstacles",
            "spherical-diamond-static",
            (4.27, 0.90, 0.87, 0.28, 0.73, 1.21, 0.19, 0.57),
            (1.38, 0.41, 0.17, 0.12, 0.49, 0.78, 0.14, 0.25),
            (18.27, 0.81, 0.75, 0.08, 0.53, 1.46, 0.04, 0.33),
        ),
        "spherical-spiral-static": _table(
            4,
            "spiral, static obstacles",
            "spherical-spiral-static",
            (0.91, 0.80, 0.63, 0.47, 1.70, 0.49, 0.33, 0.45),
            (0.31, 0.30, 0.28, 0.26, 0.80, 0.22, 0.19, 0.28),
            (0.83, 0.64, 0.39, 0.22, 2.89, 0.24, 0.11, 0.20),
        ),
        "spherical-diamond-moving": _table(
            5,
            "diamond, moving obstacle",
            "spherical-diamond-moving",
            (0.46, 0.19, 0.21, 0.14, 0.90, 1.71, 0.41, 0.60),
            (0.14, 0.11, 0.10, 0.09, 0.55, 1.04, 0.20, 0.24),
            (0.21, 0.04, 0.04, 0.02, 0.82, 2.91, 0.17, 0.36),
        ),
    }
)


def paper_table_for(scenario: str) -> PaperTable | None:
    """The paper's table reconstructed by built-in scenario ``scenario``, or ``None``."""
    return PAPER_TABLES.get(scenario)


@dataclass(frozen=True)
class ReferenceRun:
    """One run of spec spherical.md §10.1 (Model O, RK4, dt = 5·10⁻³ s, defaults of §9).

    ``clearance`` = min over t and obstacles of d_i − D_i (robot *centre* to obstacle boundary) [m];
    ``final_error_max`` bounds ‖e(T_end)‖ [m] (the spec prints "4e-5" or "<1e-5"); RMS errors [m]
    and torques [N·m] as printed (torques of the compressed rows only to two decimals);
    ``max_abs_tau`` = the largest |τ_β| or |τ_φ| in the run [N·m] (the t = 0 peak).
    """

    start: tuple[float, float]
    controller: str
    clearance: float | None
    final_error_max: float
    rms_ex: float
    rms_ey: float
    rms_tau_beta: float
    rms_tau_phi: float
    max_abs_tau: float


def _pair(
    start: tuple[float, float],
    clearance: tuple[float, float],
    final: float,
    errors: tuple[float, float, float, float],
    torques: tuple[float, float, float, float],
    peaks: tuple[float, float],
) -> tuple[ReferenceRun, ReferenceRun]:
    """A "FLC / MPC" row of the §10.1 table as two runs (each tuple: FLC values, then MPC)."""
    ex_flc, ey_flc, ex_mpc, ey_mpc = errors
    tb_flc, tp_flc, tb_mpc, tp_mpc = torques
    flc = ReferenceRun(start, "FLC", clearance[0], final, ex_flc, ey_flc, tb_flc, tp_flc, peaks[0])
    mpc = ReferenceRun(start, "MPC", clearance[1], final, ex_mpc, ey_mpc, tb_mpc, tp_mpc, peaks[1])
    return flc, mpc


#: Spec spherical.md §10.1 keyed by scenario name, then robot index (= row of the §6 start points),
#: then controller label (``"FLC"`` / ``"MPC"``). Model O only: the ``spherical-lean-*`` (Model L)
#: scenarios have no reference numbers.
RECONSTRUCTION_REFERENCE: Mapping[str, Mapping[int, Mapping[str, ReferenceRun]]] = MappingProxyType(
    {
        name: MappingProxyType(
            {i: MappingProxyType({run.controller: run for run in pair}) for i, pair in enumerate(pairs)}
        )
        for name, pairs in {
            "spherical-diamond-static": [
                _pair((13, -3), (0.123, 0.126), 4e-5, (0.377, 0.359, 0.329, 0.309),
                      (0.318, 0.319, 0.610, 0.610), (7.9, 23.7)),
                _pair((8, 2), (0.123, 0.126), 4e-5, (0.310, 0.287, 0.295, 0.272),
                      (0.31, 0.31, 0.45, 0.45), (7.6, 15.7)),
                _pair((10, -1), (0.123, 0.126), 4e-5, (0.268, 0.251, 0.264, 0.248),
                      (0.24, 0.28, 0.25, 0.31), (6.0, 7.9)),
            ],
            "spherical-spiral-static": [
                _pair((3, -2), (0.153, 0.158), 1e-5, (0.273, 0.402, 0.246, 0.379),
                      (0.36, 0.41, 0.58, 0.63), (8.4, 16.8)),
                _pair((-1, -1), (0.153, 0.158), 1e-5, (0.276, 0.348, 0.248, 0.343),
                      (0.39, 0.36, 0.61, 0.41), (8.2, 16.4)),
                _pair((2.5, 1.0), (0.153, 0.158), 1e-5, (0.225, 0.347, 0.215, 0.341),
                      (0.34, 0.32, 0.45, 0.36), (6.5, 11.1)),
            ],
            "spherical-diamond-moving": [
                _pair((13, -3), (0.314, 0.314), 1e-5, (0.315, 0.323, 0.260, 0.268),
                      (0.22, 0.22, 0.56, 0.56), (7.9, 23.7)),
                _pair((8, 2), (0.314, 0.314), 1e-5, (0.231, 0.241, 0.215, 0.225),
                      (0.21, 0.21, 0.38, 0.38), (7.6, 15.7)),
            ],
            "spherical-spiral-moving": [
                _pair((3, -2), (0.237, 0.240), 1e-5, (0.264, 0.276, 0.235, 0.247),
                      (0.34, 0.38, 0.55, 0.60), (8.4, 16.8)),
                _pair((-1, -1), (0.237, 0.240), 1e-5, (0.267, 0.191, 0.237, 0.187),
                      (0.37, 0.32, 0.59, 0.37), (8.2, 16.4)),
            ],
        }.items()
    }
)  # fmt: skip

#: The obstacle-free rows of spec §10.1 (FLC = MPC there), keyed by reference name. No built-in
#: scenario name is fixed for them; they document what the convergence tests should see.
RECONSTRUCTION_OBSTACLE_FREE: Mapping[str, ReferenceRun] = MappingProxyType(
    {
        "diamond": ReferenceRun((13, -3), "FLC = MPC", None, 1e-5, 0.197, 0.197, 0.556, 0.556, 23.7),
        "spiral": ReferenceRun((3, -2), "FLC = MPC", None, 1e-5, 0.185, 0.187, 0.50, 0.56, 16.8),
    }
)


def reference_runs_for(scenario: str) -> Mapping[int, Mapping[str, ReferenceRun]] | None:
    """Spec §10.1 runs of built-in scenario ``scenario`` (robot → controller → run), or ``None``."""
    return RECONSTRUCTION_REFERENCE.get(scenario)
