"""Results with several agents per environment (K > 1): ``fold_agents``, and the built-in fleet
``unicycle-fleet-circle`` (K = 5) through the plots and the report."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import nonholo
from nonholo import plotting, report
from nonholo._trajectory import folded

FLEET = "unicycle-fleet-circle"


@pytest.fixture(scope="module")
def fleet() -> nonholo.ScenarioResult:
    return nonholo.run_scenario(FLEET)


def _hand_made(n: int = 2, k: int = 3, steps: int = 4, per_robot: bool = True) -> nonholo.Trajectory:
    """A trajectory of ``n`` environments of ``k`` agents whose every number says where it is."""
    t = np.arange(steps + 1) * 0.5
    env = np.arange(n)[None, :, None, None]
    agent = np.arange(k)[None, None, :, None]
    step = np.arange(steps + 1)[:, None, None, None]
    x = (100.0 * env + 10.0 * agent + step + np.arange(3) / 10).astype(np.float64)
    u = x[:-1, :, :, :2] * 2
    status = (env[..., 0] + agent[..., 0] + step[:-1, ..., 0]).astype(np.uint8)
    mode = (agent[..., 0] * np.ones((steps, n, k))).astype(np.uint8)
    err = x[:, :, :, :2] / 1000
    ref = x[:, :, :, :2] + 0.5 if per_robot else np.zeros((steps + 1, 2))
    clearance = x[:, :, :, 0] - 50.0
    contacts = {
        "robot_radius": 0.2,
        "clearance": clearance,
        "min_clearance": clearance.min(axis=0),
        "collisions": np.ones((n, k)),
        "time_in_collision": np.zeros((n, k)),
        "events": [(1, 2, 3, 1.5, 0)],  # (env, agent, step, time, obstacle)
    }
    robot_contacts = dict(contacts, events=[(1, 0, 2, 1.0, 2)])  # the other is agent 2 of env 1
    return nonholo.Trajectory(
        t,
        x,
        u,
        status,
        err,
        ref,
        0.5,
        ["x", "y", "theta"],
        ["v", "omega"],
        halts=[(1, 2, "stopped", 1)],
        contacts=contacts,
        mode=mode,
        n_agents=k,
        robot_contacts=robot_contacts,
    )


def test_fold_agents_shapes_and_values() -> None:
    n, k, steps = 2, 3, 4
    traj = _hand_made(n, k, steps)
    flat = traj.fold_agents()
    assert flat.n_agents == 1 and flat.n_envs == n * k and flat.n_steps == steps
    assert flat.x.shape == (steps + 1, n * k, 3) and flat.u.shape == (steps, n * k, 2)
    assert flat.status.shape == flat.mode.shape == (steps, n * k)
    assert flat.err.shape == flat.reference.shape == (steps + 1, n * k, 2)
    for env in range(n):
        for agent in range(k):
            r = env * k + agent
            for name in ("x", "u", "status", "mode", "err", "reference"):
                np.testing.assert_array_equal(getattr(flat, name)[:, r], getattr(traj, name)[:, env, agent])
            for contacts in ("contacts", "robot_contacts"):
                mine, theirs = getattr(flat, contacts), getattr(traj, contacts)
                np.testing.assert_array_equal(mine["clearance"][:, r], theirs["clearance"][:, env, agent])
                assert mine["min_clearance"][r] == theirs["min_clearance"][env, agent]
    assert np.shares_memory(flat.x, traj.x)  # a view, no copy
    assert flat.halts == [(1 * k + 1, 2, "stopped", 0)]
    assert flat.contacts is not None and flat.robot_contacts is not None
    assert flat.contacts["events"] == [(1 * k + 2, 0, 3, 1.5, 0)]  # the obstacle index stays
    assert flat.robot_contacts["events"] == [(1 * k + 0, 0, 2, 1.0, 1 * k + 2)]  # the other robot folds
    assert flat.contacts["collisions"].shape == (n * k,) and flat.contacts["robot_radius"] == 0.2
    assert flat.t is traj.t and flat.state_names == traj.state_names
    # a shared reference stays shared; one agent per environment: nothing to fold
    shared = _hand_made(n, k, steps, per_robot=False).fold_agents()
    assert shared.reference.shape == (steps + 1, 2)
    assert flat.fold_agents() is flat


def test_fold_a_builtin_fleet(fleet: nonholo.ScenarioResult) -> None:
    k = fleet.n_agents
    assert k == 5
    flat = fleet.fold_agents()
    assert flat.n_agents == k and flat.to_json() == fleet.to_json()
    assert folded(flat) is flat and flat.fold_agents() is flat
    for label, traj in fleet.trajectories.items():
        n = traj.n_envs
        ft = flat.trajectories[label]
        assert ft.x.shape == (traj.x.shape[0], n * k, traj.x.shape[-1])
        assert ft.reference.shape == (traj.x.shape[0], n * k, 2)  # one reference per agent
        for env in range(n):
            for agent in range(k):
                np.testing.assert_array_equal(ft.x[:, env * k + agent], traj.x[:, env, agent])
    assert len(flat.runs) == len(fleet.runs)
    for before, after in zip(fleet.runs, flat.runs):
        assert before.agent is not None and after.agent is None
        assert after.robot == before.robot * k + before.agent
        assert after.metrics == before.metrics and after.controller == before.controller
    # the folded trajectories measure what the scenario layer measured, robot by robot
    for run in flat.runs[:k]:
        metrics = flat.trajectories[run.controller].metrics()
        assert metrics["rms_ex"][run.robot] == pytest.approx(run.metrics["rms_ex"])
    # one agent per environment: the result itself
    single = nonholo.run_scenario("unicycle-circle")
    assert single.fold_agents() is single


def test_fleet_plots(fleet: nonholo.ScenarioResult, tmp_path: Path) -> None:
    files = plotting.save_scenario_plots(fleet, tmp_path)
    assert {"paths", "errors", "inputs"} <= set(files)
    for path in files.values():
        assert path.is_file() and path.stat().st_size > 1000
    items = plotting.series(fleet)
    robots = 3 * fleet.n_agents
    assert len(items) == 2 * robots
    assert [s.robot for s in items] == list(range(robots)) * 2
    # 30 series: one legend entry per controller
    legend = [s.label for s in items if not s.label.startswith("_")]
    assert legend == ["FL+APF · robots 0–14", "FL · robots 0–14"]
    assert plotting._reference(fleet).shape == (fleet.trajectories["FL"].t.shape[0], robots, 2)


def test_per_robot_reference_of_one_agent_plots(fleet: nonholo.ScenarioResult, tmp_path: Path) -> None:
    """K = 1 with shifted references (T+1, N, 2): the folded fleet is such a result."""
    flat = fleet.fold_agents()
    traj = flat.trajectories["FL"]
    assert traj.n_agents == 1 and traj.reference.ndim == 3
    assert plotting.plot_paths(flat, tmp_path / "p.png").stat().st_size > 1000


def test_fleet_scenario_markdown(fleet: nonholo.ScenarioResult) -> None:
    md = report.scenario_markdown(fleet)
    assert "5 agents per environment" in md
    assert "**Tracking error e = r − p [m] (MSE in m²), robot 7 (env 1, agent 2)**" in md
    assert md.count("**Tracking error") == 15 and md.count("**Inputs") == 15
    summary = report.summary_table(fleet)
    assert summary.headers[:5] == ["controller", "kind", "robot", "env", "agent"]
    assert "robot collisions" in summary.headers and "min robot clearance [m]" in summary.headers
    rows = {(row[0], row[2]): row for row in summary.rows}
    assert rows[("FL", 7)][3:5] == [1, 2]
    modes = report.mode_table(fleet)
    assert modes is not None and modes.headers[:4] == ["controller", "robot", "env", "agent"]
    assert report.overview_table([fleet]).rows[0][3] == 15  # robots


def test_fleet_run_table_matches_the_runs(fleet: nonholo.ScenarioResult) -> None:
    assert report.run_table(fleet).headers[:4] == ["controller", "robot", "env", "agent"]
    table = report.run_table(fleet, wide=True)
    head = table.headers
    assert head[:5] == ["controller", "kind", "robot", "env", "agent"]
    assert len(table.rows) == len(fleet.runs) == 30
    k = fleet.n_agents
    rms = head.index("rms_ex")
    for row, run in zip(table.rows, fleet.runs):
        assert row[0] == run.controller and row[3:5] == [run.robot, run.agent]
        assert row[2] == run.robot * k + run.agent
        assert row[rms] == run.metrics["rms_ex"]
    doc = json.loads(fleet.to_json())  # the JSON keeps the scenario layer's (robot, agent)
    assert [(r["robot"], r["agent"]) for r in doc["runs"]] == [(row[3], row[4]) for row in table.rows]
