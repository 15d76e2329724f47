"""The safety campaign (``nonholo.campaign``, ``nonholo campaign``): seeded, index-stable scenes
that load as scenarios, the safe-path certificate on constructed cases, a tiny campaign end to
end through the CLI (its CSV and Markdown agree), and clear errors for bad arguments."""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path

import numpy as np
import pytest

import nonholo
from nonholo import cli
from nonholo.campaign import (
    CONTROLLERS,
    FAMILIES,
    generate_scene,
    generate_scenes,
    read_csv,
    resolve_controllers,
    run_campaign,
    safe_path,
    scene_rng,
    scene_scenario,
    summarize,
    wilson,
)
from nonholo.campaign.run import run_scene
from nonholo.campaign.table import command
from nonholo.errors import ParameterError


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


# --- the generator ----------------------------------------------------------------------------


def test_scenes_are_seeded_and_index_stable() -> None:
    a = generate_scenes(3, 6)
    assert a == generate_scenes(3, 6)  # the same seed gives the same scenes
    assert generate_scenes(3, 2, first=4) == a[4:6]  # scene k does not depend on the others drawn
    assert generate_scene(3, 5) == a[5]
    assert generate_scene(4, 5) != a[5]
    assert [s["family"] for s in a] == [FAMILIES[k % 4] for k in range(6)]
    assert scene_rng(3, 5).uniform() == np.random.default_rng(np.random.SeedSequence(3).spawn(6)[5]).uniform()


def test_scenes_are_valid_scenarios_of_every_family() -> None:
    scenes = generate_scenes(0, 8)
    for scene in scenes:
        assert scene["obstacles"], scene["family"]
        kinds = {o["motion"]["kind"] for o in scene["obstacles"]}
        if scene["family"] in ("moving_known", "moving_unknown"):
            assert kinds - {"static"}, "a moving scene has a moving obstacle"
        else:
            assert kinds == {"static"}
        if scene["family"] == "narrow":
            assert scene["gap"] > 2 * scene["robot_radius"]
        for plant in ("planar", "spherical"):
            sc = scene_scenario(scene, CONTROLLERS, plant)
            assert nonholo.Scenario.from_toml(sc.to_toml()) == sc  # loads in the scenario format
            assert sc.n_robots == 1 and len(sc.obstacles) == len(scene["obstacles"])
    shapes = {o["shape"]["kind"] for s in generate_scenes(0, 16) for o in s["obstacles"]}
    assert shapes == {"circle", "box", "polygon"}


def test_the_nmpc_is_told_the_motion_only_in_known_scenes() -> None:
    (nmpc,) = resolve_controllers(["NMPC"])
    known, unknown = generate_scene(0, 1), generate_scene(0, 2)
    assert (known["motion"], unknown["motion"]) == ("known", "unknown")
    assert nmpc.entry(known)["prediction"] == {"kind": "known"}
    assert nmpc.entry(unknown)["prediction"]["kind"] == "constant_velocity"


def test_bad_seeds_and_indices_are_parameter_errors() -> None:
    for seed, index in ((-1, 0), (0, -3), (1.5, 0), (0, True)):
        with pytest.raises(ParameterError, match=r"seed|index"):
            generate_scene(seed, index)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="n: "):
        generate_scenes(0, -1)


# --- the safe-path certificate ----------------------------------------------------------------


def _scene(obstacles: list[dict], *, goal: tuple[float, float] = (6.0, 0.0), duration: float = 25.0) -> dict:
    return {
        "seed": 0,
        "index": 0,
        "family": "static",
        "motion": "static",
        "robot_radius": 0.2,
        "start": [0.0, 0.0, 0.0],
        "goal": list(goal),
        "reference": {
            "kind": "waypoints",
            "points": [[0.0, 0.0], [3.0, 0.0], list(goal)],
            "times": [0, 7, 14],
        },
        "duration": duration,
        "obstacles": obstacles,
        "gap": None,
        "max_obstacle_speed": 0.0,
    }


def _box(x: float, y: float, hx: float, hy: float) -> dict:
    return {
        "shape": {"kind": "box", "half_extents": [hx, hy]},
        "motion": {"kind": "static", "position": [x, y]},
    }


def _wall(gap: float) -> list[dict]:
    """Two boxes across the path at x = 3 reaching beyond the certificate's region, ``gap`` apart."""
    return [_box(3.0, gap / 2 + 5.0, 0.2, 5.0), _box(3.0, -gap / 2 - 5.0, 0.2, 5.0)]


def test_safe_path_on_constructed_cases() -> None:
    assert safe_path(_scene([]))
    assert safe_path(_scene([_box(3.0, 0.0, 0.4, 0.4)]))  # an obstacle on the path: go around
    # the start, or the goal, inside an obstacle inflated by the robot radius
    circle = {
        "shape": {"kind": "circle", "radius": 0.3},
        "motion": {"kind": "static", "position": [0.0, 0.4]},
    }
    assert not safe_path(_scene([circle]))
    assert not safe_path(_scene([_box(6.0, 0.3, 0.2, 0.2)]))
    # a passage: wider than the robot's diameter with the margins passes, narrower does not
    assert safe_path(_scene(_wall(0.8)))
    assert not safe_path(_scene(_wall(0.38)))
    assert not safe_path(_scene(_wall(0.45)))  # wider than the disc, not by the margin
    # a wall closed everywhere
    assert not safe_path(_scene([_box(3.0, 0.0, 0.2, 10.0)]))


def test_safe_path_with_moving_obstacles() -> None:
    def crossing(velocity: float, origin: tuple[float, float], radius: float = 0.3) -> dict:
        motion = {"kind": "constant_velocity", "origin": list(origin), "velocity": [0.0, velocity]}
        return {"shape": {"kind": "circle", "radius": radius}, "motion": motion}

    scene = _scene([crossing(0.4, (3.0, -4.0))])
    scene["max_obstacle_speed"] = 0.4
    assert safe_path(scene)  # the robot can wait for the disc to pass
    sweeper = _scene([crossing(0.3, (0.0, -1.5))])  # drives over the start at t = 5 s
    sweeper["max_obstacle_speed"] = 0.3
    assert safe_path(sweeper)  # ... but the robot can leave first
    # a disc that sits on the goal over the whole scene (moving a centimetre)
    parked = {
        "shape": {"kind": "circle", "radius": 0.5},
        "motion": {"kind": "waypoints", "times": [0.0, 35.0], "positions": [[6.0, 0.0], [6.0, 0.01]]},
    }
    late = _scene([parked], duration=35.0)
    late["max_obstacle_speed"] = 0.01
    assert not safe_path(late)
    # a disc that covers the start at t = 0
    covered = _scene([crossing(0.3, (0.0, 0.2))])
    covered["max_obstacle_speed"] = 0.3
    assert not safe_path(covered)


def test_the_generator_sets_the_certificate() -> None:
    scene = generate_scene(0, 3)
    assert scene["family"] == "narrow"
    assert scene["safe_path"] == safe_path(scene)
    closed = copy.deepcopy(scene)
    closed["obstacles"].append(_box(*scene["goal"], 0.3, 0.3))  # an obstacle on the goal
    assert not safe_path(closed)


# --- statistics -------------------------------------------------------------------------------


def test_wilson_interval() -> None:
    assert wilson(0, 0) == (0.0, 1.0)
    lo, hi = wilson(0, 1000)
    assert lo == 0.0 and 0.003 < hi < 0.004  # ~ 3.84 / n for zero events
    lo, hi = wilson(50, 100)
    assert lo == pytest.approx(0.4038, abs=1e-4) and hi == pytest.approx(0.5962, abs=1e-4)


def test_controllers_are_resolved_with_clear_errors() -> None:
    assert [c.name for c in resolve_controllers(["FL+SF", "NMPC"])] == ["NMPC", "FL+SF"]  # table order
    with pytest.raises(ParameterError, match="unknown campaign controller 'PID'; known: FL, FL\\+APF"):
        resolve_controllers(["PID"])
    with pytest.raises(ParameterError, match="given twice"):
        resolve_controllers(["NMPC", "NMPC"])
    with pytest.raises(ParameterError, match="at least one"):
        resolve_controllers([])
    with pytest.raises(ParameterError, match="scenes: must be >= 1"):
        run_campaign(0)
    with pytest.raises(ParameterError, match="jobs"):
        run_campaign(1, jobs=0)


# --- end to end -------------------------------------------------------------------------------


def _md_rows(text: str) -> dict[str, list[str]]:
    """The summary table's rows of ``campaign.md`` by controller."""
    table = text.split("| controller | claims safety |", 1)[1].split("\n\n", 1)[0]
    rows = [line.strip("|").split(" | ") for line in table.splitlines()[2:]]
    return {cells[0].strip(): [c.strip() for c in cells] for cells in rows}


def test_a_tiny_campaign_through_the_cli(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "camp"
    code, stdout, _ = run_cli(
        capsys, "campaign", "--scenes", "4", "--seed", "2", "--out", str(out), "--jobs", "1", "-q"
    )
    assert code == 0
    assert stdout.startswith("campaign: 4 scenes x 9 controllers") and str(out / "campaign.csv") in stdout
    rows = read_csv(out / "campaign.csv")
    names = [c.name for c in CONTROLLERS]
    assert len(rows) == 4 * len(names)
    assert [(r["scene"], r["controller"]) for r in rows] == [(k, n) for k in range(4) for n in names]
    assert not any(r["error"] for r in rows)
    assert all(r["seed"] == 2 for r in rows)
    text = (out / "campaign.md").read_text(encoding="utf-8")
    assert f"regenerate with `{command(4, 2, None)}`" in text
    table = _md_rows(text)
    for s in summarize(rows, names):
        cells = table[s["controller"]]
        assert cells[1] == ("yes" if s["claims_safety"] else "no")
        assert cells[2] == str(s["runs"]) == "4"
        assert cells[3].startswith(f"{100 * s['rate']:.1f} %")
        assert cells[4] == f"{s['safe_collided']} / {s['safe_runs']}"
        clear = [r["min_clearance"] for r in rows if r["controller"] == s["controller"]]
        assert cells[5].split(" / ")[0] == f"{min(clear):.3f}"
        rms = [r["rms_error"] for r in rows if r["controller"] == s["controller"]]
        assert cells[6] == f"{np.median(rms):.3f}"
        assert cells[7] == f"{s['reached']} / 4"
        failures = sum(r["solver_failure_steps"] for r in rows if r["controller"] == s["controller"])
        assert cells[9].endswith(f"({failures})")
    # every collision of a method that claims safety on a scene with a safe path is listed
    bad = [r for r in rows if r["claims_safety"] and r["safe_path"] and r["collided"]]
    listed = {
        name: re.findall(r"(\d+) \(\w+, -?[\d.]+ m\)", scenes)
        for name, scenes in re.findall(r"^- (\S+), \d+ run\(s\): scenes (.*)$", text, re.M)
    }
    expected: dict[str, list[str]] = {}
    for r in bad:
        expected.setdefault(r["controller"], []).append(str(r["scene"]))
    assert listed == expected
    # the rows are the library's metrics of the scene's scenario
    scene = generate_scene(2, 1)
    result = scene_scenario(scene, resolve_controllers(["FL+APF"]), "planar").run()
    (row,) = [r for r in rows if r["scene"] == 1 and r["controller"] == "FL+APF"]
    m = result.runs[0].metrics
    assert row["min_clearance"] == m["min_clearance"] and row["collisions"] == m["collisions"]
    assert row["rms_error"] == math.hypot(m["rms_ex"], m["rms_ey"])


def test_a_pool_gives_the_serial_rows(tmp_path: Path) -> None:
    names = ["FL+APF", "Sph-Taylor"]
    serial = run_campaign(3, 5, controllers=names, jobs=1)
    pooled = run_campaign(3, 5, controllers=names, jobs=2, out_dir=tmp_path)
    assert pooled.rows == serial.rows or _same(pooled.rows, serial.rows)
    assert pooled.command == "nonholo campaign --scenes 3 --seed 5 --controllers FL+APF Sph-Taylor"
    assert read_csv(tmp_path / "campaign.csv") == pooled.rows or _same(
        read_csv(tmp_path / "campaign.csv"), pooled.rows
    )


def _same(a: list[dict], b: list[dict]) -> bool:
    """Equal rows, NaN equal to NaN."""

    def key(v: object) -> object:
        return "nan" if isinstance(v, float) and math.isnan(v) else v

    return [{k: key(v) for k, v in r.items()} for r in a] == [{k: key(v) for k, v in r.items()} for r in b]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--scenes", "0"], "expected a positive integer, got 0"),
        (["--scenes", "many"], "expected a positive integer, got 'many'"),
        (["--seed", "-1"], "expected an integer >= 0"),
        (["--jobs", "0"], "expected a positive integer"),
        (["--controllers", "PID"], "invalid choice: 'PID'"),
        (["--controllers"], "expected at least one argument"),
    ],
)
def test_bad_arguments_exit_with_code_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str], message: str
) -> None:
    code, _, err = run_cli(capsys, "campaign", *argv, "--out", str(tmp_path / "x"))
    assert code == 2 and message in err
    assert not (tmp_path / "x").exists()


def test_an_unwritable_out_dir_is_a_clear_error(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    code, _, err = run_cli(capsys, "campaign", "--scenes", "1", "--out", str(blocker / "sub"), "-q")
    assert code == 2 and err.startswith("nonholo: error:")


def test_the_demo_report_has_the_campaign_section(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    name = nonholo.list_scenarios()[0][0]
    argv = ["demo", "--out", str(tmp_path), "--only", name, "--no-plots", "--campaign-scenes", "2", "-q"]
    code, _, err = run_cli(capsys, *argv)
    assert code == 0, err
    text = (tmp_path / "report.md").read_text(encoding="utf-8")
    section = text.split("## Safety campaign", 1)[1]
    assert "**2 scenes** per controller" in section
    assert "regenerate with `nonholo campaign --scenes 2 --seed 0`" in section
    assert "`nonholo campaign --scenes 1000 --seed 0 --out DIR`" in section  # the full campaign
    rows = read_csv(tmp_path / "campaign.csv")
    assert len(rows) == 2 * len(CONTROLLERS)
    assert "Safety campaign" in (tmp_path / "report.html").read_text(encoding="utf-8")
    # with --only and no --campaign-scenes: no campaign
    out = tmp_path / "none"
    code, _, err = run_cli(capsys, "demo", "--out", str(out), "--only", name, "--no-plots", "-q")
    assert code == 0, err
    assert "## Safety campaign" not in (out / "report.md").read_text(encoding="utf-8")
    code, _, err = run_cli(capsys, "demo", "--out", str(out), "--campaign-scenes", "-1")
    assert code == 2 and "expected an integer >= 0" in err


@pytest.mark.parametrize("index", [8, 12, 16, 65])
def test_the_nmpc_keeps_clear_in_the_scenes_where_it_once_collided(index: int) -> None:
    """Issue 13 regressions, found by the campaign (seed 0): a detour's guess applied after its
    first QP ran out of iterations (scenes 8, 16: through a box), a soft plan driving at full speed
    into an obstacle the robot had stopped in front of (12), and QPs out of iterations at a third of
    the steps until the fallback plan ran out and a moving obstacle hit the stopped robot (65)."""
    (row,) = run_scene(0, index, resolve_controllers(["NMPC"]))
    assert row["error"] == "" and row["safe_path"], row
    assert not row["collided"], (index, row["min_clearance"])
    assert row["min_clearance"] > 0.0
