"""The spherical-robot paper's tables and claims in the report, on hand-made results.

Fixtures are the fakes of ``test_report`` with spherical trajectories (7 states, torque inputs)
and metrics chosen per run, so every cell and every verdict is known in advance.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import pytest

from nonholo import paper, report
from test_report import FakeResult, FakeRun, fake_result, spherical_trajectory

SPEC = Path(os.environ.get("NONHOLO_SPEC_DIR", "/work/shared/spec")) / "spherical.md"


def sph_metrics(
    ex: float,
    ey: float,
    tau_beta: float,
    tau_phi: float,
    *,
    settle: float = 2.0,
    clearance: float = 0.2,
    collisions: float = 0.0,
    halted: float = 0.0,
) -> dict[str, float]:
    """Metrics with distinct numbers per statistic: MAE = RMS/2, MSE = RMS², max = 3·RMS."""
    m: dict[str, float] = {}
    for name, v in (("ex", ex), ("ey", ey), ("tau_beta", tau_beta), ("tau_phi", tau_phi)):
        m.update({f"rms_{name}": v, f"mae_{name}": v / 2, f"mse_{name}": v * v, f"max_{name}": 3 * v})
    m.update(
        settling_time=settle,
        final_error=1e-4,
        max_error=3 * math.hypot(ex, ey),
        control_effort=tau_beta + tau_phi,
        delta_u_rms=0.01,
        halted=halted,
        min_clearance=clearance,
        collisions=collisions,
    )
    return m


def sph_result(
    name: str,
    flc: list[dict[str, float]],
    mpc: list[dict[str, float]],
    labels: tuple[str, str] = ("FLC", "MPC"),
    kinds: tuple[str, str] = ("spherical_fl", "taylor_predictive"),
) -> FakeResult:
    """A spherical scenario: controllers FLC then MPC, one metrics dict per robot each."""
    n = len(flc)
    runs = [FakeRun(labels[0], kinds[0], r, m) for r, m in enumerate(flc)]
    runs += [FakeRun(labels[1], kinds[1], r, m) for r, m in enumerate(mpc)]
    trajs = {labels[0]: spherical_trajectory(n), labels[1]: spherical_trajectory(n)}
    return FakeResult(name, f"{name}, test fixture", runs, trajs)


def better_mpc(name: str = "spherical-diamond-static", robots: int = 2) -> FakeResult:
    """MPC tracks closer, with less torque, settles sooner; nobody collides."""
    flc = [sph_metrics(0.4 + r, 0.3, 0.7, 1.2, settle=6.0, clearance=0.12) for r in range(robots)]
    mpc = [sph_metrics(0.2 + r, 0.1, 0.2, 0.5, settle=3.0, clearance=0.13) for r in range(robots)]
    return sph_result(name, flc, mpc)


def worse_mpc(name: str = "spherical-diamond-static", robots: int = 2) -> FakeResult:
    """The mirror image of :func:`better_mpc`, plus an MPC collision on robot 0."""
    res = better_mpc(name, robots)
    for run in res.runs:
        run.controller = "MPC" if run.controller == "FLC" else "FLC"
        run.kind = "taylor_predictive" if run.kind == "spherical_fl" else "spherical_fl"
    res.runs.sort(key=lambda r: r.controller != "FLC")
    mpc0 = next(r for r in res.runs if r.controller == "MPC" and r.robot == 0)
    mpc0.metrics.update(collisions=1.0, min_clearance=-0.03)
    return res


# --- the data of nonholo.paper --------------------------------------------------------------


def _spec_tables() -> dict[int, dict[str, tuple[float, ...]]]:
    """Tables 3–5 parsed from the spec's Markdown (independent of nonholo.paper)."""
    text = SPEC.read_text(encoding="utf-8")
    tables: dict[int, dict[str, tuple[float, ...]]] = {}
    for number in (3, 4, 5):
        block = text.split(f"Table {number} (", 1)[1].split("\n\n", 2)[1]
        rows = {}
        for line in block.splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if cells[0] in ("RMS", "MAE", "MSE"):
                rows[cells[0]] = tuple(float(c) for c in cells[1:])
        tables[number] = rows
    return tables


@pytest.mark.skipif(not SPEC.exists(), reason="spec spherical.md not available")
def test_paper_tables_equal_the_spec_text() -> None:
    spec = _spec_tables()
    by_number = {t.number: t for t in paper.PAPER_TABLES.values()}
    assert sorted(by_number) == [3, 4, 5]
    for number, rows in spec.items():
        assert dict(by_number[number].rows) == rows, f"Table {number}"
    header = re.search(r"\| \| (e_x FLC.*?) \|\n", SPEC.read_text(encoding="utf-8"))
    assert header is not None
    assert tuple(h.strip() for h in header.group(1).split("|")) == paper.PAPER_COLUMNS


def test_paper_tables_are_self_consistent() -> None:
    # spec §11 T17: MSE = RMS² to rounding (|RMS² − MSE| < 0.05) and MAE ≤ RMS in every cell
    assert list(paper.PAPER_TABLES) == [
        "spherical-diamond-static",
        "spherical-spiral-static",
        "spherical-diamond-moving",
    ]
    gaps = []
    for name, table in paper.PAPER_TABLES.items():
        assert table.scenario == name
        assert list(table.rows) == [r for r, _ in paper.PAPER_ROWS]
        for rms, mae, mse in zip(table.rows["RMS"], table.rows["MAE"], table.rows["MSE"]):
            gaps.append(abs(rms * rms - mse))
            assert mae <= rms
    assert max(gaps) < 0.05
    assert max(gaps) == pytest.approx(abs(4.27**2 - 18.27))  # the spec's largest gap, 0.037
    t3 = paper.paper_table_for("spherical-diamond-static")
    assert t3 is not None and t3.value("RMS", "e_x FLC") == 4.27 and t3.value("MSE", "τ₂ MPC") == 0.33
    assert paper.paper_table_for("spherical-spiral-moving") is None
    assert paper.paper_table_for("spherical-lean-diamond-static") is None


def test_reconstruction_reference_matches_the_start_points() -> None:
    starts = {
        "spherical-diamond-static": [(13, -3), (8, 2), (10, -1)],
        "spherical-spiral-static": [(3, -2), (-1, -1), (2.5, 1.0)],
        "spherical-diamond-moving": [(13, -3), (8, 2)],
        "spherical-spiral-moving": [(3, -2), (-1, -1)],
    }
    assert list(paper.RECONSTRUCTION_REFERENCE) == list(starts)
    for name, points in starts.items():
        runs = paper.reference_runs_for(name)
        assert runs is not None and sorted(runs) == list(range(len(points)))
        for robot, start in enumerate(points):
            assert set(runs[robot]) == {"FLC", "MPC"}
            assert all(run.start == start for run in runs[robot].values())
    first = paper.RECONSTRUCTION_REFERENCE["spherical-diamond-static"][0]
    assert (first["FLC"].rms_ex, first["MPC"].rms_tau_phi, first["MPC"].max_abs_tau) == (0.377, 0.610, 23.7)
    last = paper.RECONSTRUCTION_REFERENCE["spherical-spiral-moving"][1]["MPC"]
    assert (last.clearance, last.rms_ey, last.rms_tau_beta) == (0.240, 0.187, 0.59)
    # §10.1: MPC has the lower position-error RMS in every obstacle run
    for runs in paper.RECONSTRUCTION_REFERENCE.values():
        for pair in runs.values():
            assert math.hypot(pair["MPC"].rms_ex, pair["MPC"].rms_ey) < math.hypot(
                pair["FLC"].rms_ex, pair["FLC"].rms_ey
            )
    assert paper.reference_runs_for("spherical-lean-diamond-static") is None


# --- paper_table ----------------------------------------------------------------------------


def _distinct() -> FakeResult:
    """Every metric of every run distinct: value = base + 0.01·channel, base per controller/robot."""
    flc = [sph_metrics(1.01 + r, 1.02 + r, 1.03 + r, 1.04 + r) for r in range(3)]
    mpc = [sph_metrics(2.01 + r, 2.02 + r, 2.03 + r, 2.04 + r) for r in range(3)]
    return sph_result("spherical-diamond-static", flc, mpc)


def test_paper_table_layout_and_cells() -> None:
    res = _distinct()
    table = report.paper_table(res, robot=1)
    assert table.headers == ["", *paper.PAPER_COLUMNS]
    assert table.headers[1:] == [
        "e_x FLC",
        "e_y FLC",
        "e_x MPC",
        "e_y MPC",
        "τ₁ FLC",
        "τ₂ FLC",
        "τ₁ MPC",
        "τ₂ MPC",
    ]
    assert [row[0] for row in table.rows] == ["RMS", "MAE", "MSE", "paper RMS", "paper MAE", "paper MSE"]
    # robot 1: FLC base 2.0x, MPC base 3.0x; τ₁ = τ_β (x.x3), τ₂ = τ_φ (x.x4)
    rms = [2.01, 2.02, 3.01, 3.02, 2.03, 2.04, 3.03, 3.04]
    assert table.rows[0][1:] == pytest.approx(rms)
    assert table.rows[1][1:] == pytest.approx([v / 2 for v in rms])
    assert table.rows[2][1:] == pytest.approx([v * v for v in rms])
    t3 = paper.PAPER_TABLES["spherical-diamond-static"]
    assert [tuple(row[1:]) for row in table.rows[3:]] == [t3.rows[r] for r in ("RMS", "MAE", "MSE")]
    assert "τ₁ = τ_β, τ₂ = τ_φ" in table.caption and "Table 3" in table.caption
    assert "robot 1 (start (12, 2))" in table.caption  # the fixture: reference (10, 0) + (1 + r)(1, 1)
    md = report.render_markdown(table)
    assert "| RMS | 2.01 | 2.02 | 3.01 | 3.02 | 2.03 | 2.04 | 3.03 | 3.04 |" in md
    assert "| paper MSE | 18.27 | 0.81 | 0.75 | 0.08 | 0.53 | 1.46 | 0.04 | 0.33 |" in md


def test_paper_table_without_paper_rows() -> None:
    res = _distinct()
    assert len(report.paper_table(res, 0, include_paper=False).rows) == 3
    res.name = "spherical-spiral-moving"  # no paper table
    table = report.paper_table(res, 0)
    assert [row[0] for row in table.rows] == ["RMS", "MAE", "MSE"]
    assert "paper" not in table.caption.split("layout")[1]


def test_paper_table_finds_controllers_by_kind_and_leaves_missing_cells_empty() -> None:
    flc = [sph_metrics(0.4, 0.3, 0.7, 1.2)]
    mpc = [sph_metrics(0.2, 0.1, 0.2, 0.5)]
    res = sph_result("spherical-spiral-static", flc, mpc, labels=("fl", "predictive"))
    assert report.has_paper_layout(res)
    assert report.paper_table(res, 0).rows[0][1:] == pytest.approx([0.4, 0.3, 0.2, 0.1, 0.7, 1.2, 0.2, 0.5])
    del res.runs[1].metrics["rms_tau_phi"]
    assert report.paper_table(res, 0).rows[0][8] is None
    res.runs.pop()  # no MPC run any more: not the paper's layout, cells empty
    assert not report.has_paper_layout(res)
    assert report.paper_table(res, 0).rows[0][3:5] == [None, None]
    assert not report.has_paper_layout(fake_result())  # unicycle fixture


def test_is_spherical_by_name_or_states() -> None:
    assert report.is_spherical(better_mpc())
    res = better_mpc()
    res.name = "custom"
    assert report.is_spherical(res)  # states beta, phi
    assert not report.is_spherical(fake_result("circle"))


# --- claims ---------------------------------------------------------------------------------


def _by_key(checks: list[report.ClaimCheck], robot: int) -> dict[str, report.ClaimCheck]:
    return {c.claim: c for c in checks if c.robot == robot}


def test_claims_hold_when_mpc_is_better() -> None:
    checks = report.check_claims([better_mpc()])
    assert len(checks) == 2 * 4
    assert all(c.holds is True and c.verdict == "holds" for c in checks)
    c = _by_key(checks, 1)
    assert c["a"].flc == pytest.approx(math.hypot(1.4, 0.3)) and c["a"].mpc == pytest.approx(
        math.hypot(1.2, 0.1)
    )
    assert c["b"].flc == pytest.approx(math.hypot(0.7, 1.2)) and c["b"].mpc == pytest.approx(
        math.hypot(0.2, 0.5)
    )
    assert (c["c"].flc, c["c"].mpc) == (6.0, 3.0)
    assert (c["d"].flc, c["d"].mpc) == (0.12, 0.13)
    assert c["d"].note == "collisions FLC 0, MPC 0"


def test_claims_do_not_hold_when_mpc_is_worse() -> None:
    checks = report.check_claims([worse_mpc()])
    assert all(c.holds is False and c.verdict == "does not hold" for c in checks if c.claim != "d")
    assert _by_key(checks, 0)["d"].holds is False  # MPC collided on robot 0
    assert _by_key(checks, 0)["d"].note == "collisions FLC 0, MPC 1"
    assert _by_key(checks, 1)["d"].holds is True
    assert report.claims_summary([worse_mpc()]) == [
        "(a) lower position-error RMS for MPC than FLC: holds in 0 of 2 cases, does not hold in 2",
        "(b) lower torques for MPC than FLC: holds in 0 of 2 cases, does not hold in 2",
        "(c) faster convergence for MPC than FLC: holds in 0 of 2 cases, does not hold in 2",
        "(d) no collision for either controller: holds in 1 of 2 cases, does not hold in 1",
    ]


def test_claims_edge_cases() -> None:
    res = better_mpc(robots=3)
    flc = {r.robot: r.metrics for r in res.runs if r.controller == "FLC"}
    mpc = {r.robot: r.metrics for r in res.runs if r.controller == "MPC"}
    # robot 0: neither settles -> (c) does not hold; a positive clearance with a recorded contact fails (d)
    flc[0]["settling_time"] = mpc[0]["settling_time"] = math.inf
    flc[0]["collisions"] = 1.0
    # robot 1: only MPC settles -> holds; equal errors -> (a) does not hold (strict); zero clearance fails
    flc[1]["settling_time"] = math.inf
    mpc[1].update(rms_ex=flc[1]["rms_ex"], rms_ey=flc[1]["rms_ey"], min_clearance=0.0)
    # robot 2: a missing metric -> n/a; no obstacles (clearance ∞) -> (d) holds
    del mpc[2]["rms_tau_phi"]
    mpc[2]["settling_time"] = math.nan
    flc[2]["min_clearance"] = mpc[2]["min_clearance"] = math.inf
    checks = report.check_claims([res])
    c0, c1, c2 = (_by_key(checks, r) for r in range(3))
    assert (c0["c"].holds, c0["d"].holds, c0["a"].holds) == (False, False, True)
    assert (c1["c"].holds, c1["a"].holds, c1["d"].holds) == (True, False, False)
    assert (c2["b"].holds, c2["c"].holds, c2["d"].holds) == (None, None, True)
    assert c2["b"].verdict == "n/a" and c2["b"].mpc is None
    summary = report.claims_summary([res])
    assert summary[1].endswith("holds in 2 of 3 cases, does not hold in 0, not measurable in 1")
    assert summary[2].endswith("holds in 1 of 3 cases, does not hold in 1, not measurable in 1")
    md = report.render_markdown(report.claims_table([res]))
    assert (
        "| spherical-diamond-static | 0 | (c) | reach time: first ‖e‖ < threshold [s] "
        "| not settled | not settled |" in md
    )


def test_claims_note_halted_runs() -> None:
    res = better_mpc(robots=1)
    flc = next(r for r in res.runs if r.controller == "FLC")
    flc.metrics["halted"] = 1.0
    res.trajectories["FLC"].halts = [(0, 812, "|cos φ| < 0.05")]
    checks = report.check_claims([res])
    assert all(c.note.endswith("FLC halted at step 812 (|cos φ| < 0.05)") for c in checks)
    assert checks[3].note.startswith("collisions FLC 0, MPC 0; ")


def test_claims_table_covers_every_spherical_scenario_and_robot() -> None:
    results = [
        better_mpc("spherical-diamond-static", 3),
        fake_result("circle"),
        worse_mpc("spherical-lean-x", 2),
    ]
    table = report.claims_table(results)
    assert table.headers == ["scenario", "robot", "claim", "quantity", "FLC", "MPC", "result", "note"]
    assert len(table.rows) == (3 + 2) * 4
    assert [(row[0], row[1]) for row in table.rows[::4]] == [
        ("spherical-diamond-static", 0),
        ("spherical-diamond-static", 1),
        ("spherical-diamond-static", 2),
        ("spherical-lean-x", 0),
        ("spherical-lean-x", 1),
    ]
    assert [row[2] for row in table.rows[:4]] == ["(a)", "(b)", "(c)", "(d)"]
    assert report.claims_summary(results)[0].endswith("holds in 3 of 5 cases, does not hold in 2")
    assert report.claims_table([fake_result()]).rows == []
    assert report.claims_markdown([fake_result()]) == ""


# --- §10.1 comparison -----------------------------------------------------------------------


def test_reference_table_pairs_measured_and_spec_rows() -> None:
    res = _distinct()
    res.robot_radius = 0.15
    table = report.reference_table(res)
    assert table is not None
    assert [tuple(row[:4]) for row in table.rows[:4]] == [
        (0, "(11, 1)", "FLC", "measured"),
        (0, "(13, -3)", "FLC", "spec §10.1"),
        (0, "(11, 1)", "MPC", "measured"),
        (0, "(13, -3)", "MPC", "spec §10.1"),
    ]
    assert len(table.rows) == 3 * 2 * 2
    measured, spec = table.rows[0], table.rows[1]
    assert measured[4:] == pytest.approx([0.2, 1e-4, 1.01, 1.02, 1.03, 1.04, 3 * 1.04])
    assert spec[4:] == [0.123, "< 4e-05", 0.377, 0.359, 0.318, 0.319, 7.9]
    assert "robot radius 0.15 m" in table.caption
    res.name = "spherical-lean-diamond-static"
    assert report.reference_table(res) is None


# --- the report -----------------------------------------------------------------------------


def test_report_has_paper_sections_and_keeps_generic_tables(tmp_path: Path) -> None:
    results = [
        better_mpc("spherical-diamond-static", 3),
        better_mpc("spherical-spiral-moving", 2),
        fake_result(),
    ]
    text = report.render_report(results)
    heading = "## The paper's claims in this reproduction"
    assert text.count(heading) == 1
    assert text.index(heading) < text.index("## spherical-diamond-static")
    claims = text.split(heading)[1].split("\n## ")[0]
    for line in report.claims_summary(results):
        assert f"- {line}" in claims
    assert "holds in 5 of 5 cases" in claims
    assert "2 scenario(s): spherical-diamond-static, spherical-spiral-moving" in claims
    sections = {part.split("\n", 1)[0]: part for part in text.split("\n## ")[1:]}
    diamond, spiral, circle = (
        sections[n] for n in ("spherical-diamond-static", "spherical-spiral-moving", "circle")
    )
    assert diamond.count("in the paper's layout") == 3 and diamond.count("| paper RMS |") == 3
    assert spiral.count("in the paper's layout") == 2 and "| paper RMS |" not in spiral
    for section in (diamond, spiral):
        assert "**Tracking error" not in section and "**Inputs" not in section
        assert "spec §10.1" in section and "**Settling time, final error, effort**" in section
    assert "**Tracking error" in circle and "**Inputs" in circle and "paper's layout" not in circle
    assert heading not in report.render_report([fake_result()])


def test_claims_section_follows_the_numbers() -> None:
    good = report.claims_markdown([better_mpc()])
    bad = report.claims_markdown([worse_mpc()])
    assert "holds in 2 of 2 cases, does not hold in 0" in good
    assert "holds in 0 of 2 cases, does not hold in 2" in bad
    # the prose is the same, only the measured parts differ
    prose = [line for line in good.splitlines() if line and not line.startswith(("- ", "|"))]
    assert prose == [line for line in bad.splitlines() if line and not line.startswith(("- ", "|"))]


def test_write_report_with_plots_for_spherical_results(tmp_path: Path) -> None:
    results = [better_mpc("spherical-diamond-static", 3), fake_result()]
    text = report.write_report(results, tmp_path).read_text()
    pngs = sorted(p.name for p in tmp_path.glob("spherical*.png"))
    assert pngs == [f"spherical-diamond-static_{k}.png" for k in ("errors", "inputs", "paths")]
    for name in pngs:
        assert f"]({name})" in text and (tmp_path / name).stat().st_size > 1000
    assert "## The paper's claims in this reproduction" in text
