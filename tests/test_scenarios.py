"""Scenarios: listing, loading (built-in names and TOML files), running, errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import nonholo
from conftest import raises_exactly
from nonholo import ParameterError, RunResult, Scenario, ScenarioResult, Trajectory, UnsupportedError

DEMO = """
name = "demo"
description = "FL and PID on a circle"
dt = 0.01
duration = 2.0
[plant]
model = "unicycle"
[reference]
kind = "circle"
radius = 2.0
omega = 0.5
[[controllers]]
name = "FL"
kind = "feedback_linearization"
[[controllers]]
name = "PID"
kind = "pid_heading"
[initial]
states = [[2.5, 0.0, 1.0], [0.0, 0.0, 0.0]]
"""


def test_list_scenarios() -> None:
    listing = nonholo.list_scenarios()
    assert isinstance(listing, list) and listing
    for name, description in listing:
        assert isinstance(name, str) and isinstance(description, str) and description
    assert "unicycle-circle" in [n for n, _ in listing]


def test_every_builtin_loads_and_describes_itself() -> None:
    for name, description in nonholo.list_scenarios():
        sc = nonholo.load_scenario(name)
        assert isinstance(sc, Scenario)
        assert sc.name == name and sc.description == description
        assert sc.steps == round(sc.duration / sc.dt) and sc.n_robots >= 1 and sc.controllers
        assert sc.model in ("unicycle", "diffdrive", "spherical") and sc.integrator in (
            "euler",
            "rk4",
            "exact",
        )
        assert name in repr(sc)


def test_run_builtin_circle() -> None:
    res = nonholo.run_scenario("unicycle-circle")
    assert isinstance(res, ScenarioResult)
    assert res.name == "unicycle-circle" and res.description
    sc = nonholo.load_scenario("unicycle-circle")
    assert list(res.trajectories) == sc.controllers
    assert len(res.runs) == len(sc.controllers) * sc.n_robots
    for run in res.runs:
        assert isinstance(run, RunResult)
        assert run.controller in res.trajectories and isinstance(run.robot, int)
        assert run.kind in ("feedback_linearization", "pid_heading")
        assert all(isinstance(v, float) for v in run.metrics.values())
        assert {"rms_ex", "final_error", "settling_time", "halted"} <= set(run.metrics)
    for label, tr in res.trajectories.items():
        assert isinstance(tr, Trajectory)
        assert tr.x.shape == (sc.steps + 1, sc.n_robots, 3)
        m = tr.metrics(0.05)
        runs = [r for r in res.runs if r.controller == label]
        for r in runs:
            assert r.metrics["rms_ex"] == m["rms_ex"][r.robot]
    fl = [r for r in res.runs if r.kind == "feedback_linearization"]
    assert all(r.metrics["final_error"] < 1e-3 for r in fl)


def test_to_json() -> None:
    res = nonholo.run_scenario("unicycle-circle")
    doc = json.loads(res.to_json())
    assert doc["scenario"] == res.name and doc["seed"] == res.seed
    assert len(doc["runs"]) == len(res.runs)
    assert doc["runs"][0]["metrics"]["rms_ex"] == pytest.approx(res.runs[0].metrics["rms_ex"])


def test_from_toml_and_file(tmp_path: Path) -> None:
    sc = Scenario.from_toml(DEMO)
    assert sc.name == "demo" and sc.controllers == ["FL", "PID"] and sc.n_robots == 2 and sc.steps == 200
    res = sc.run()
    assert [r.controller for r in res.runs] == ["FL", "FL", "PID", "PID"]
    f = tmp_path / "demo.toml"
    f.write_text(DEMO)
    for arg in (f, str(f)):
        res2 = nonholo.run_scenario(arg)
        assert res2.runs == res.runs
        assert np.array_equal(res2.trajectories["PID"].x, res.trajectories["PID"].x)
    assert nonholo.load_scenario(f).name == "demo"
    assert nonholo.run_scenario(sc).runs == res.runs


def test_unknown_name_lists_the_known_ones() -> None:
    with raises_exactly(ParameterError, "nope", "known scenarios", "unicycle-circle"):
        nonholo.load_scenario("nope")
    with raises_exactly(ParameterError, "known scenarios"):
        nonholo.run_scenario("missing/file.toml")
    with raises_exactly(UnsupportedError, "`name_or_path`"):
        nonholo.load_scenario(42)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("edit", "path"),
    [
        (("radius = 2.0", "radius = -1.0"), "reference.radius"),
        (("radius = 2.0", "radius = nan"), "reference.radius"),
        (("dt = 0.01", "dt = 0.0"), "dt"),
        (('kind = "circle"', 'kind = "hexagon"'), "reference"),
        (("[2.5, 0.0, 1.0]", "[2.5, 0.0]"), "initial.states"),
        (('name = "PID"', 'name = "FL"'), "controllers"),
    ],
)
def test_bad_file_names_the_field(tmp_path: Path, edit: tuple[str, str], path: str) -> None:
    src = DEMO.replace(*edit)
    assert src != DEMO
    f = tmp_path / "bad.toml"
    f.write_text(src)
    with raises_exactly(ParameterError, path) as info:
        nonholo.load_scenario(f)
    assert info.value.path.startswith(path)  # type: ignore[attr-defined]
    with raises_exactly(ParameterError, path):
        Scenario.from_toml(src)


def test_syntax_error_is_a_parameter_error() -> None:
    with raises_exactly(ParameterError, "line"):
        Scenario.from_toml("name = ")


def test_obstacle_scenario_carries_contacts_and_outlines() -> None:
    result = nonholo.run_scenario("unicycle-obstacles")
    assert len(result.obstacles) == 6
    moving = [o for o in result.obstacles if o["moving"]]
    assert len(moving) == 2 and all(len(o["outlines"]) > 1 for o in moving)
    for o in result.obstacles:
        for outline in o["outlines"]:
            assert outline.ndim == 2 and outline.shape[1] == 2 and outline.shape[0] >= 4
    tr = result.trajectories["FL"]
    assert tr.contacts is not None
    clearance = tr.contacts["clearance"]
    assert clearance.shape == (tr.t.shape[0], 3)
    m = tr.metrics()
    np.testing.assert_array_equal(m["min_clearance"], clearance.min(axis=0))  # stride 1: every step
    assert (m["min_clearance"] > 0).all() and (m["collisions"] == 0).all()
    for run in result.runs:
        assert run.metrics["min_clearance"] == m["min_clearance"][run.robot]


@pytest.mark.parametrize("horizon", [1001, 100_000, 2**32, 2**63 - 1])
@pytest.mark.parametrize("law", ["explicit", "online", "unconstrained"])
def test_a_huge_mpc_horizon_in_a_scenario_is_an_error_not_an_abort(law: str, horizon: int) -> None:
    # These used to abort the process (a 480 GB allocation, a capacity overflow in a worker).
    src = nonholo.builtin_source("mpc-apf-circle")
    assert "horizon = 10" in src and 'track_law = "explicit"' in src
    src = src.replace("horizon = 10", f"horizon = {horizon}").replace(
        'track_law = "explicit"', f'track_law = "{law}"'
    )
    with pytest.raises(nonholo.NonholoError, match="horizon"):
        Scenario.from_toml(src).run()
