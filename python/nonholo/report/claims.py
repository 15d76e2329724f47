"""The spherical-robot paper's four claims, tested on the measured numbers.

:data:`CLAIMS` states them, :func:`check_claims` tests each on every robot of every result with
the paper's layout (:func:`~nonholo.report.paper_layout.has_paper_layout`) and
:func:`claims_table`, :func:`claims_summary` and :func:`claims_markdown` lay the verdicts out.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from .._trajectory import folded
from .paper_layout import has_paper_layout, paper_run
from .results import _metric, _settling, robots
from .table import Cell, Table, fmt, render_markdown

__all__ = [
    "CLAIMS",
    "CLAIMS_HEADING",
    "ClaimCheck",
    "check_claims",
    "claims_markdown",
    "claims_summary",
    "claims_table",
]

#: The paper's claims tested by :func:`check_claims`: key, statement, compared quantity.
CLAIMS: tuple[tuple[str, str, str], ...] = (
    ("a", "lower position-error RMS for MPC than FLC", "√(RMS e_x² + RMS e_y²) [m]"),
    ("b", "lower torques for MPC than FLC", "√(RMS τ_β² + RMS τ_φ²) [N·m]"),
    ("c", "faster convergence for MPC than FLC", "reach time: first ‖e‖ < threshold [s]"),
    ("d", "no collision for either controller", "min clearance [m]"),
)


@dataclass(frozen=True)
class ClaimCheck:
    """One claim tested on one robot of one scenario.

    ``flc`` and ``mpc`` are the compared quantity of :data:`CLAIMS` (``inf`` = never settled /
    no obstacle); ``holds`` is ``None`` when a number is missing; ``note`` names halted runs and,
    for claim (d), the collision counts.
    """

    scenario: str
    robot: int
    claim: str
    flc: float | None
    mpc: float | None
    holds: bool | None
    note: str = ""

    @property
    def verdict(self) -> str:
        """``"holds"``, ``"does not hold"`` or ``"n/a"``."""
        return "n/a" if self.holds is None else ("holds" if self.holds else "does not hold")


def _norm(run: Any, a: str, b: str) -> float | None:
    va, vb = _metric(run, a), _metric(run, b)
    return None if va is None or vb is None else math.hypot(va, vb)


def _lower(mpc: float | None, flc: float | None) -> bool | None:
    """``mpc < flc`` strictly (``inf < inf`` is false: neither settled); ``None`` if unknown/NaN."""
    if mpc is None or flc is None or math.isnan(mpc) or math.isnan(flc):
        return None
    return mpc < flc


def _collision_free(run: Any) -> bool | None:
    clearance, collisions = _metric(run, "min_clearance"), _metric(run, "collisions")
    if clearance is None or math.isnan(clearance):
        return None
    return clearance > 0.0 and (collisions is None or collisions == 0.0)


def _traj_of(result: Any, run: Any) -> Any | None:
    return getattr(result, "trajectories", {}).get(run.controller) if run is not None else None


def _halt_note(result: Any, label: str, run: Any) -> str:
    halted = _metric(run, "halted")
    if not halted:
        return ""
    traj = _traj_of(result, run)
    for env, step, reason, *_agent in getattr(traj, "halts", None) or []:
        if int(env) == int(run.robot):
            return f"{label} halted at step {step} ({reason})"
    return f"{label} halted"


def _convergence(run: Any) -> float | None:
    """How fast the start-up error is removed: ``reach_time`` (first time ‖e‖ is below the
    settling threshold), else ``settling_time`` for results without it. The settling time of an
    obstacle run is set by the last obstacle passage, not by convergence."""
    reach = _metric(run, "reach_time")
    return _metric(run, "settling_time") if reach is None else reach


def check_claims(results: Iterable[Any]) -> list[ClaimCheck]:
    """The paper's claims (:data:`CLAIMS`) on every robot of every spherical result with FLC and MPC.

    (a) MPC has the lower √(rms_ex² + rms_ey²); (b) MPC has the lower √(rms_tau_beta² +
    rms_tau_phi²), the RMS of the torque vector; (c) MPC reaches ‖e‖ below the settling threshold
    first (``reach_time``; never counts as ∞, and two runs that never get there, or get there at
    the same sample, do not make the claim hold); (d) both runs have
    ``collisions == 0`` and ``min_clearance > 0``. Comparisons are strict.
    """
    checks: list[ClaimCheck] = []
    for res in map(folded, results):
        if not has_paper_layout(res):
            continue
        for robot in robots(res):
            flc, mpc = paper_run(res, robot, "FLC"), paper_run(res, robot, "MPC")
            halts = "; ".join(n for n in (_halt_note(res, "FLC", flc), _halt_note(res, "MPC", mpc)) if n)
            name = str(res.name)
            pos = (_norm(flc, "rms_ex", "rms_ey"), _norm(mpc, "rms_ex", "rms_ey"))
            tau = (_norm(flc, "rms_tau_beta", "rms_tau_phi"), _norm(mpc, "rms_tau_beta", "rms_tau_phi"))
            settle = (_convergence(flc), _convergence(mpc))
            for key, (f, m) in (("a", pos), ("b", tau), ("c", settle)):
                checks.append(ClaimCheck(name, robot, key, f, m, _lower(m, f), halts))
            free = (_collision_free(flc), _collision_free(mpc))
            holds = None if None in free else all(free)
            counts = [_metric(r, "collisions") for r in (flc, mpc)]
            parts = [halts] if halts else []
            if None not in counts:
                parts.insert(0, f"collisions FLC {fmt(counts[0])}, MPC {fmt(counts[1])}")
            clear = (_metric(flc, "min_clearance"), _metric(mpc, "min_clearance"))
            checks.append(ClaimCheck(name, robot, "d", clear[0], clear[1], holds, "; ".join(parts)))
    return checks


def _claim_cell(claim: str, value: float | None) -> Cell:
    return _settling(value) if claim == "c" else value


def claims_table(results: Iterable[Any]) -> Table:
    """One row per spherical scenario, robot and claim: the FLC and MPC numbers and the verdict."""
    quantity = {key: q for key, _, q in CLAIMS}
    rows: list[list[Cell]] = [
        [
            c.scenario,
            c.robot,
            f"({c.claim})",
            quantity[c.claim],
            _claim_cell(c.claim, c.flc),
            _claim_cell(c.claim, c.mpc),
            c.verdict,
            c.note,
        ]
        for c in check_claims(results)
    ]
    return Table(
        ["scenario", "robot", "claim", "quantity", "FLC", "MPC", "result", "note"],
        rows,
        caption="The paper's claims, measured per scenario and robot",
        align=["l", "r", "l", "l", "r", "r", "l", "l"],
    )


def claims_summary(results: Iterable[Any]) -> list[str]:
    """One line per claim: in how many (scenario, robot) cases it holds, does not hold, or is n/a."""
    checks = check_claims(results)
    lines = []
    for key, statement, _ in CLAIMS:
        mine = [c for c in checks if c.claim == key]
        held = sum(c.holds is True for c in mine)
        failed = sum(c.holds is False for c in mine)
        line = f"({key}) {statement}: holds in {held} of {len(mine)} cases, does not hold in {failed}"
        unknown = len(mine) - held - failed
        lines.append(line + (f", not measurable in {unknown}" if unknown else ""))
    return lines


#: The heading of :func:`claims_markdown`'s section.
CLAIMS_HEADING = "The paper's claims in this reproduction"


def claims_markdown(results: Sequence[Any]) -> str:
    """The report section testing the paper's claims on the measured numbers (empty without any
    spherical result with FLC and MPC). Every verdict and count is computed from the metrics."""
    table = claims_table(results)
    if not table.rows:
        return ""
    scenarios = list(dict.fromkeys(str(row[0]) for row in table.rows))
    parts = [
        f"## {CLAIMS_HEADING}",
        "",
        "Keymasi-Khalaji, Mokhtari & Bathaei (*Sci. Rep.* 15:13859, 2025) compare their Taylor-series "
        "predictive controller (MPC) with feedback linearisation (FLC), both driving a torque law, and "
        "state that MPC tracks more closely (a), needs less torque (b) and converges faster (c), and "
        "that the robot avoids every obstacle (d). Each claim is tested below on every robot "
        f"(starting point) of {len(scenarios)} scenario(s): {', '.join(scenarios)}. Convergence (c): "
        "the first time ‖e‖ is below the scenario's settling threshold (0.05 m unless the scenario "
        "sets another), i.e. how fast the start-up error is removed (the settling time of an obstacle "
        "run is set by the last obstacle passage instead). A case is one (scenario, robot) pair.",
        "",
    ]
    parts += [f"- {line}" for line in claims_summary(results)]
    parts += ["", render_markdown(table)]
    return "\n".join(parts)
