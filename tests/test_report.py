"""The report writer and the plots on a small hand-made result (no native module needed)."""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from nonholo import report


@dataclass
class FakeTrajectory:
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    status: np.ndarray
    err: np.ndarray
    reference: np.ndarray
    state_names: list[str]
    input_names: list[str]
    dt: float
    halts: list = field(default_factory=list)


@dataclass
class FakeRun:
    controller: str
    kind: str
    robot: int
    metrics: dict[str, float]


@dataclass
class FakeResult:
    name: str
    description: str
    runs: list[FakeRun]
    trajectories: dict[str, FakeTrajectory]
    seed: int = 7

    def to_json(self) -> str:
        return json.dumps(
            {
                "scenario": self.name,
                "description": self.description,
                "seed": self.seed,
                "runs": [
                    {"controller": r.controller, "kind": r.kind, "robot": r.robot, "metrics": r.metrics}
                    for r in self.runs
                ],
            }
        )


def _metrics(scale: float) -> dict[str, float]:
    m = {}
    for i, stat in enumerate(("rms", "mae", "mse", "max")):
        m[f"{stat}_ex"] = scale * (1 + i) / 10
        m[f"{stat}_ey"] = scale * (1 + i) / 100
        m[f"{stat}_v"] = scale * (1 + i) * 0.123456
        m[f"{stat}_omega"] = scale * (1 + i) * 2.0
    m.update(
        final_error=scale * 1e-3,
        max_error=scale,
        settling_time=4.25,
        control_effort=12.3456789,
        delta_u_rms=0.01,
        halted=0.0,
    )
    return m


def _trajectory(n: int, phase: float, steps: int = 60) -> FakeTrajectory:
    dt = 0.1
    t = np.arange(steps + 1) * dt
    ref = np.stack([np.cos(0.2 * t), np.sin(0.2 * t)], axis=1)
    x = np.zeros((steps + 1, n, 3))
    for r in range(n):
        decay = np.exp(-t)[:, None] * (0.3 + 0.1 * r + phase)
        x[:, r, :2] = ref - decay
        x[:, r, 2] = 0.2 * t + np.pi / 2
    u = np.stack([np.full((steps, n), 0.2), 0.2 + 0.1 * np.sin(t[:-1])[:, None] * np.ones(n)], axis=2)
    err = ref[:, None, :] - x[:, :, :2]
    return FakeTrajectory(
        t, x, u, np.zeros((steps, n), np.uint8), err, ref, ["x", "y", "theta"], ["v", "omega"], dt
    )


def fake_result(
    name: str = "circle",
    controllers: tuple[str, ...] = ("fl", "taylor"),
    robots: int = 1,
) -> FakeResult:
    runs, trajs = [], {}
    for ci, c in enumerate(controllers):
        trajs[c] = _trajectory(robots, 0.2 * ci)
        for r in range(robots):
            runs.append(FakeRun(c, f"kind_{c}", r, _metrics(1.0 + ci + 10 * r)))
    return FakeResult(name, f"{name} reference, test fixture", runs, trajs)


def test_fmt_significant_digits_and_specials() -> None:
    assert report.fmt(0.123456) == "0.1235"
    assert report.fmt(123456.0) == "1.235e+05"
    assert report.fmt(1.0) == "1"
    assert report.fmt(0.0) == "0"
    assert report.fmt(math.nan) == "n/a"
    assert report.fmt(math.inf) == "∞"
    assert report.fmt(None) == "—"
    assert report.fmt(3) == "3"
    assert report.fmt(True) == "yes"


def test_error_table_markdown_matches_paper_layout() -> None:
    res = fake_result()
    md = report.render_markdown(report.error_table(res))
    expected = (
        "**Tracking error e = r − p [m] (MSE in m²)**\n\n"
        "|  | fl e_x | fl e_y | taylor e_x | taylor e_y |\n"
        "| :--- | ---: | ---: | ---: | ---: |\n"
        "| RMS | 0.1 | 0.01 | 0.2 | 0.02 |\n"
        "| MAE | 0.2 | 0.02 | 0.4 | 0.04 |\n"
        "| MSE | 0.3 | 0.03 | 0.6 | 0.06 |\n"
        "| Max | 0.4 | 0.04 | 0.8 | 0.08 |\n"
    )
    assert md == expected


def test_input_table_columns_per_controller_and_input() -> None:
    table = report.input_table(fake_result())
    assert table.headers == ["", "fl v", "fl omega", "taylor v", "taylor omega"]
    assert [r[0] for r in table.rows] == ["RMS", "MAE", "MSE", "Max"]
    md = report.render_markdown(table)
    assert "| RMS | 0.1235 | 2 | 0.2469 | 4 |" in md


def test_multi_robot_labels_and_summary() -> None:
    res = fake_result(controllers=("lf",), robots=3)
    assert report.run_labels(res) == ["lf r0", "lf r1", "lf r2"]
    md = report.render_markdown(report.summary_table(res))
    lines = md.splitlines()
    assert lines[0].startswith("| controller | kind | robot | final error [m] |")
    assert "| lf | kind_lf | 2 | 0.021 | 21 | 4.25 | 12.35 | 0.01 | no |" in lines


def test_summary_adds_obstacle_columns_and_unsettled() -> None:
    res = fake_result(controllers=("fl",))
    res.runs[0].metrics.update(collisions=2.0, min_clearance=-0.05, settling_time=math.inf)
    table = report.summary_table(res)
    assert table.headers[-2:] == ["collisions", "min clearance [m]"]
    assert table.rows[0][-2:] == [2, -0.05]
    assert "not settled" in report.render_markdown(table)


def test_run_table_text_is_aligned() -> None:
    text = report.render_text(report.run_table(fake_result()))
    lines = text.splitlines()
    assert lines[0].split()[:5] == ["controller", "kind", "robot", "rms_ex", "rms_ey"]
    assert set(lines[1]) <= {"-", " "}
    assert lines[2].split()[:5] == ["fl", "kind_fl", "0", "0.1", "0.01"]
    assert len({len(line) for line in lines[:2]}) == 1


def test_overview_has_one_row_per_scenario() -> None:
    results = [fake_result("circle"), fake_result("diamond", ("fl",))]
    md = report.render_markdown(report.overview_table(results))
    rows = [line for line in md.splitlines() if line.startswith("| [")]
    assert len(rows) == 2
    assert rows[0] == "| [circle](#circle) | circle reference, test fixture | fl, taylor | 1 | 0.1005 | fl |"


def test_write_report_without_plots(tmp_path: Path) -> None:
    results = [fake_result("circle"), fake_result("formation", ("lf",), robots=2)]
    path = report.write_report(results, tmp_path, plots=False)
    text = path.read_text()
    assert path == tmp_path / "report.md"
    assert "## circle" in text and "## formation" in text
    assert "| RMS |" in text and "robot 1**" in text
    doc = json.loads((tmp_path / "results.json").read_text())
    assert [s["scenario"] for s in doc["scenarios"]] == ["circle", "formation"]
    assert not list(tmp_path.glob("*.png"))


def test_write_report_with_plots(tmp_path: Path) -> None:
    results = [fake_result("circle"), fake_result("formation", ("lf",), robots=3)]
    path = report.write_report(results, tmp_path)
    text = path.read_text()
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    kinds = ("paths", "errors", "inputs")
    assert pngs == sorted(f"{s}_{k}.png" for s in ("circle", "formation") for k in kinds)
    for name in pngs:
        assert (tmp_path / name).stat().st_size > 1000
        assert f"]({name})" in text


def test_missing_matplotlib_names_the_extra(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from nonholo import plotting

    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)  # import of it now raises ImportError
    with pytest.raises(ImportError, match=r"pip install nonholo\[plot\]") as info:
        plotting.plot_paths(fake_result(), tmp_path / "p.png")
    assert isinstance(info.value, plotting.MissingPlotDependency)
    assert not (tmp_path / "p.png").exists()


def test_per_robot_tables_group_columns_by_controller() -> None:
    res = fake_result(controllers=("fl", "pid"), robots=2)
    assert report.robots(res) == [0, 1]
    table = report.error_table(res, robot=1)
    assert table.headers == ["", "fl e_x", "fl e_y", "pid e_x", "pid e_y"]
    assert table.caption.endswith(", robot 1")
    assert table.rows[0] == ["RMS", 1.1, 0.11, 1.2, 0.12]
    assert report.input_table(res, robot=0).headers == ["", "fl v", "fl omega", "pid v", "pid omega"]
    md = report.scenario_markdown(res)
    assert md.count("**Tracking error") == 2 and md.count("**Inputs") == 2
