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
    mode: np.ndarray | None = None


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
    obstacles: list = field(default_factory=list)
    robot_radius: float = 0.0
    mode_names: dict[str, list[str]] = field(default_factory=dict)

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
    text = report.render_text(report.run_table(fake_result(), wide=True))
    lines = text.splitlines()
    assert lines[0].split()[:5] == ["controller", "kind", "robot", "rms_ex", "rms_ey"]
    assert set(lines[1]) <= {"-", " "}
    assert lines[2].split()[:5] == ["fl", "kind_fl", "0", "0.1", "0.01"]
    assert len({len(line) for line in lines[:2]}) == 1


def test_the_default_run_table_is_narrow() -> None:
    wide = report.run_table(fake_result(), wide=True)
    narrow = report.run_table(fake_result())
    assert narrow.headers[:3] == ["controller", "robot", "rms_ex"]
    assert set(narrow.headers) < set(wide.headers) and "control_effort" not in narrow.headers
    assert all(len(line) <= 110 for line in report.render_text(narrow).splitlines())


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


# --- controller modes -----------------------------------------------------------------------


def _moded_result(modes: list[int], robots: int = 1) -> FakeResult:
    """One supervisor-like controller whose robot 0 runs through ``modes`` (one code per step)."""
    res = fake_result("mpc-apf-circle", ("supervisor",), robots=robots)
    # The supervisor's mode names, as a scenario result carries them (the registry's).
    res.mode_names = {"supervisor": ["TRACK explicit", "TRACK fallback QP", "AVOID"]}
    traj = res.trajectories["supervisor"]
    mode = np.zeros(traj.status.shape, np.uint8)
    mode[:, 0] = modes
    traj.mode = mode
    return res


# 60 steps of 0.1 s: TRACK 2 s, AVOID 1.5 s, TRACK 1 s, fallback 0.5 s, TRACK 1 s
_MODES = [0] * 20 + [2] * 15 + [0] * 10 + [1] * 5 + [0] * 10


def _capture(monkeypatch: pytest.MonkeyPatch) -> list[dict[str, object]]:
    """Records, for every figure saved by nonholo.plotting, its axes' labels and legend texts."""
    from nonholo import plotting

    seen: list[dict[str, object]] = []
    original = plotting._save

    def spy(fig, path, dpi):  # type: ignore[no-untyped-def]
        axes = fig.axes
        seen.append(
            {
                "path": Path(path).name,
                "ylabels": [ax.get_ylabel() for ax in axes],
                "xlabels": [ax.get_xlabel() for ax in axes],
                "legends": [
                    [t.get_text() for t in ax.get_legend().get_texts()] if ax.get_legend() else []
                    for ax in axes
                ],
                "spans": [
                    sum(1 for p in ax.patches if p.get_zorder() == 0 and p.get_label() != "") for ax in axes
                ],
                "yticklabels": [[t.get_text() for t in ax.get_yticklabels()] for ax in axes],
                "title": axes[0].get_title() if axes else "",
            }
        )
        return original(fig, path, dpi)

    monkeypatch.setattr(plotting, "_save", spy)
    return seen


def test_mode_intervals_merge_runs_with_hold_semantics() -> None:
    from nonholo import plotting

    t = np.arange(61) * 0.1
    spans = plotting.mode_intervals(t, np.array(_MODES, np.uint8))
    assert [c for *_, c in spans] == [0, 2, 0, 1, 0]
    # mode[k] holds over [t[k], t[k+1]): AVOID from step 20 to step 35
    assert spans[1][:2] == pytest.approx((2.0, 3.5))
    assert spans[0][0] == 0.0 and spans[-1][1] == pytest.approx(6.0)
    assert sum(b - a for a, b, _ in spans) == pytest.approx(6.0)
    assert plotting.mode_intervals(t, np.zeros(0, np.uint8)) == []


def test_mode_table_times_episodes_switches() -> None:
    res = _moded_result(_MODES, robots=2)  # robot 1 stays at 0: not listed
    table = report.mode_table(res)
    assert table is not None
    assert table.headers == [
        "controller",
        "robot",
        "TRACK explicit [s]",
        "TRACK fallback QP [s]",
        "AVOID [s]",
        "TRACK fallback QP episodes",
        "AVOID episodes",
        "switches",
    ]
    assert len(table.rows) == 1
    row = table.rows[0]
    assert row[:2] == ["supervisor", 0]
    assert row[2:5] == pytest.approx([4.0, 0.5, 1.5])
    assert row[5:] == [1, 1, 4]
    assert report.mode_table(fake_result()) is None  # fixtures without `mode`
    assert "**Controller modes**" in report.scenario_markdown(res)
    assert "Controller modes" not in report.scenario_markdown(fake_result())


def test_modes_shaded_on_errors_and_inputs_and_timeline_saved(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from nonholo import plotting

    seen = _capture(monkeypatch)
    res = _moded_result(_MODES)
    files = plotting.save_scenario_plots(res, tmp_path)
    assert sorted(files) == ["errors", "inputs", "modes", "paths"]
    for p in files.values():
        assert p.exists() and p.stat().st_size > 1000
    by_name = {s["path"]: s for s in seen}
    for kind in ("errors", "inputs"):
        info = by_name[f"mpc-apf-circle_{kind}.png"]
        # each mode once in the legend, in code order, before the data series
        assert info["legends"][0] == ["TRACK explicit", "TRACK fallback QP", "AVOID", "supervisor"]
        assert all(n == 5 for n in info["spans"])  # five intervals shaded in every panel
    assert by_name["mpc-apf-circle_inputs.png"]["ylabels"] == ["v [m/s]", "omega [rad/s]"]
    modes = by_name["mpc-apf-circle_modes.png"]
    assert modes["yticklabels"][0] == ["TRACK explicit", "TRACK fallback QP", "AVOID"]
    # no shading and no timeline without modes
    seen.clear()
    files = plotting.save_scenario_plots(fake_result(), tmp_path / "plain")
    assert sorted(files) == ["errors", "inputs", "paths"]
    assert all(n == 0 for s in seen for n in s["spans"])


def test_constant_mode_is_shaded_but_needs_no_timeline(tmp_path: Path) -> None:
    from nonholo import plotting

    res = _moded_result([2] * 60)
    assert not plotting.modes_vary(res)
    assert sorted(plotting.save_scenario_plots(res, tmp_path)) == ["errors", "inputs", "paths"]
    assert plotting.modes_vary(_moded_result(_MODES))


def test_write_report_embeds_mode_timeline(tmp_path: Path) -> None:
    text = report.write_report([_moded_result(_MODES)], tmp_path).read_text()
    assert "![mpc-apf-circle: controller modes](mpc-apf-circle_modes.png)" in text


def test_several_moded_robots_get_strips(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from nonholo import plotting

    res = _moded_result(_MODES, robots=2)
    res.trajectories["supervisor"].mode[:, 1] = [0] * 30 + [2] * 30
    seen = _capture(monkeypatch)
    plotting.plot_errors(res, tmp_path / "e.png")
    assert seen[0]["spans"] == [7, 7]  # 5 + 2 intervals per panel
    assert set(seen[0]["legends"][0]) >= {"TRACK explicit", "AVOID"}


# --- spherical trajectories: units and plots ------------------------------------------------


def spherical_trajectory(n: int, steps: int = 80) -> FakeTrajectory:
    """A 7-state spherical-robot rollout (x, y, ψ, β, φ, β̇, φ̇) with torque inputs."""
    dt = 0.1
    t = np.arange(steps + 1) * dt
    ref = np.stack([10 * np.cos(0.08 * t), 10 * np.sin(0.08 * t)], axis=1)
    x = np.zeros((steps + 1, n, 7))
    for r in range(n):
        x[:, r, :2] = ref + np.exp(-t)[:, None] * (1.0 + r)
        x[:, r, 3] = 0.1 * t
        x[:, r, 4] = 0.05 * np.sin(t)
        x[:, r, 5] = 0.1
        x[:, r, 6] = 0.05 * np.cos(t)
    u = np.stack([0.3 * np.exp(-t[:-1]), 0.1 * np.cos(t[:-1])], axis=1)[:, None, :] * np.ones((1, n, 1))
    err = ref[:, None, :] - x[:, :, :2]
    states = ["x", "y", "psi", "beta", "phi", "beta_dot", "phi_dot"]
    return FakeTrajectory(
        t, x, u, np.zeros((steps, n), np.uint8), err, ref, states, ["tau_beta", "tau_phi"], dt
    )


def test_units_of_spherical_names() -> None:
    from nonholo import plotting

    assert plotting.input_unit("tau_beta") == plotting.input_unit("tau_phi") == "N·m"
    assert plotting.input_unit("beta_dot") == plotting.input_unit("phi_dot") == "rad/s"
    assert plotting.state_unit("phi_dot") == "rad/s"
    assert plotting.state_unit("psi") == "rad" and plotting.state_unit("x") == "m"
    assert plotting.state_unit("unknown") == ""


def test_spherical_plots_label_torques(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from nonholo import plotting

    traj = spherical_trajectory(2)
    res = FakeResult(
        "spherical-diamond-static",
        "fixture",
        [FakeRun(c, "k", r, {}) for c in ("FLC", "MPC") for r in range(2)],
        {"FLC": traj, "MPC": spherical_trajectory(2)},
    )
    seen = _capture(monkeypatch)
    files = plotting.save_scenario_plots(res, tmp_path)
    assert sorted(files) == ["errors", "inputs", "paths"]
    by_name = {s["path"]: s for s in seen}
    assert by_name["spherical-diamond-static_inputs.png"]["ylabels"] == ["tau_beta [N·m]", "tau_phi [N·m]"]
    assert by_name["spherical-diamond-static_paths.png"]["xlabels"] == ["x [m]"]
    assert "MPC · robot 1" in by_name["spherical-diamond-static_paths.png"]["legends"][0]


# --- explicit-MPC partition slices ----------------------------------------------------------

BOX_LO, BOX_HI = (-1.0, -1.0, -1.0), (1.0, 1.0, 1.0)


def _halfspace(axis: int, sign: float, bound: float) -> tuple[np.ndarray, np.ndarray]:
    """The region {x : sign·x[axis] ≤ bound} intersected with the box [−1, 1]³."""
    rows = [np.eye(3)[i] for i in range(3)] + [-np.eye(3)[i] for i in range(3)]
    H = np.array([*rows, sign * np.eye(3)[axis]])
    k = np.array([1.0] * 6 + [bound])
    return H, k


def _two_half_boxes(split: float = 0.25) -> tuple[list[np.ndarray], list[np.ndarray]]:
    left = _halfspace(0, 1.0, split)  # e1 ≤ split
    right = _halfspace(0, -1.0, -split)  # e1 ≥ split
    return [left[0], right[0]], [left[1], right[1]]


def test_partition_slice_labels_count_each_half() -> None:
    from nonholo import plotting

    H, k = _two_half_boxes(0.25)
    a, b, labels = plotting.partition_slice_labels(H, k, BOX_LO, BOX_HI, 2, 0.0, resolution=200)
    assert labels.shape == (200, 200)
    assert a[0] == pytest.approx(-0.995) and b[-1] == pytest.approx(0.995)
    # cell centres −1 + (i + ½)/100: e1 ≤ 0.25 for i ≤ 124 → 125 columns left, 75 right
    assert np.count_nonzero(labels == 0) == 125 * 200
    assert np.count_nonzero(labels == 1) == 75 * 200
    assert np.all(labels[:, :125] == 0) and np.all(labels[:, 125:] == 1)
    # slicing along e1 instead: the free axes are (e2, e3) and the whole slice is one region
    _, _, across = plotting.partition_slice_labels(H, k, BOX_LO, BOX_HI, 0, 0.5, resolution=50)
    assert np.all(across == 1)


def test_partition_slice_first_region_wins_gaps_are_unlabelled_and_slice_matters() -> None:
    from nonholo import plotting

    whole = _halfspace(0, 1.0, 1.0)  # the box
    corner = _halfspace(1, 1.0, 0.0)  # e2 ≤ 0: listed after the box, so never wins
    _, _, labels = plotting.partition_slice_labels(
        [whole[0], corner[0]], [whole[1], corner[1]], BOX_LO, BOX_HI, 2, 0.0, resolution=40
    )
    assert np.all(labels == 0)
    # a region that exists only for e3 ≤ 0, and a gap 0.5 < e1
    low = (
        np.vstack([_halfspace(2, 1.0, 0.0)[0], [1.0, 0.0, 0.0]]),
        np.append(_halfspace(2, 1.0, 0.0)[1], 0.5),
    )
    for e3, expected in ((-0.5, 30 * 40), (0.5, 0)):
        _, _, labels = plotting.partition_slice_labels(
            [low[0]], [low[1]], BOX_LO, BOX_HI, 2, e3, resolution=40
        )
        assert np.count_nonzero(labels == 0) == expected
        assert np.count_nonzero(labels == -1) == 40 * 40 - expected


def test_partition_slice_rejects_bad_input() -> None:
    from nonholo import plotting
    from nonholo.errors import ParameterError, ShapeError

    H, k = _two_half_boxes()
    with pytest.raises(ParameterError, match="fixed_axis"):
        plotting.partition_slice_labels(H, k, BOX_LO, BOX_HI, 3, 0.0)
    with pytest.raises(ParameterError, match="fixed_value"):
        plotting.partition_slice_labels(H, k, BOX_LO, BOX_HI, 2, 2.0)
    with pytest.raises(ParameterError, match="box_lo"):
        plotting.partition_slice_labels(H, k, BOX_HI, BOX_LO, 2, 0.0)
    with pytest.raises(ShapeError, match="box_lo"):
        plotting.partition_slice_labels(H, k, (0.0, 0.0), BOX_HI, 2, 0.0)
    with pytest.raises(ShapeError, match="regions_k"):
        plotting.partition_slice_labels(H, k[:1], BOX_LO, BOX_HI, 2, 0.0)
    with pytest.raises(ShapeError, match="region 1"):
        plotting.partition_slice_labels([H[0], H[1][:, :2]], k, BOX_LO, BOX_HI, 2, 0.0)


def _pixels_of(img: np.ndarray, rgb: tuple[float, float, float]) -> int:
    return int(np.count_nonzero(np.all(np.abs(img[..., :3] - np.asarray(rgb)) < 1.5 / 255, axis=-1)))


def test_partition_slice_plot_colours_pixels_by_region(tmp_path: Path) -> None:
    from matplotlib.image import imread

    from nonholo import plotting

    H, k = _two_half_boxes(0.25)
    # a third region that covers nothing of this slice, and a gap: e1 > 0.75 is in no region
    H[1] = np.vstack([H[1], [1.0, 0.0, 0.0]])
    k[1] = np.append(k[1], 0.75)
    far = _halfspace(2, -1.0, -0.9)  # e3 ≥ 0.9: absent at e3 = 0
    path = plotting.plot_partition_slice(
        [*H, far[0]], [*k, far[1]], BOX_LO, BOX_HI, 2, 0.0, tmp_path / "slice.png", annotate=False, dpi=100
    )
    img = imread(path)
    left = _pixels_of(img, plotting._region_color(0))
    right = _pixels_of(img, plotting._region_color(1))
    absent = _pixels_of(img, plotting._region_color(2))
    assert left > 10_000 and absent == 0
    # areas on the slice: e1 ∈ [−1, 0.25] : [0.25, 0.75] = 1.25 : 0.5
    assert left / right == pytest.approx(2.5, rel=0.03)
    # the gap is white and has the area of the right region (0.25 wide vs 0.5): count white
    # pixels inside the image area only (the figure border is white too) via the row through the middle
    row = img[img.shape[0] // 2, :, :3]
    is_left = np.all(np.abs(row - plotting._region_color(0)) < 1.5 / 255, axis=-1)
    is_right = np.all(np.abs(row - plotting._region_color(1)) < 1.5 / 255, axis=-1)
    cols_left, cols_right = np.flatnonzero(is_left), np.flatnonzero(is_right)
    assert cols_left.max() < cols_right.min()  # left region left of the right one
    width = (cols_right.max() - cols_left.min() + 1) / 1.75  # pixels per unit of e1
    gap = row[cols_right.max() + 1 : cols_right.max() + 1 + int(0.2 * width)]
    assert np.all(gap > 0.99)  # white right of the right region, inside the axes


def test_partition_slice_plot_with_labels_and_title(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from nonholo import plotting

    seen = _capture(monkeypatch)
    H, k = _two_half_boxes(0.0)
    plotting.plot_partition_slice(H, k, BOX_LO, BOX_HI, 1, 0.0, tmp_path / "s.png", resolution=30)
    assert seen[0]["xlabels"] == ["e₁ [m]"] and seen[0]["ylabels"] == ["e₃ [rad]"]
    assert seen[0]["title"] == "explicit MPC partition, slice e₂ = 0\n2 of 2 regions visible, 0.0 % uncovered"
