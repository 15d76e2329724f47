"""Results on disk and in other containers: ``Trajectory.save`` / ``load`` (.npz, bit for bit),
``to_pandas`` (tidy frames), ``ScenarioResult.to_json(series=True)`` and the ``run`` flags
``--json OUT --series``."""

from __future__ import annotations

import json
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import nonholo
from nonholo import Trajectory, cli
from nonholo._results_io import FORMAT_VERSION
from nonholo.errors import ParameterError, ShapeError

CIRCLE = nonholo.Circle(2.0, 0.5)
STARTS = np.array([[2.5, 0.0, 1.0], [1.0, -1.0, 0.0], [0.0, 2.2, 3.0]])


def _strict_json(text: str) -> Any:
    """JSON that must not hold NaN / Infinity (not JSON)."""

    def refuse(name: str) -> None:
        raise AssertionError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


# --- trajectories of every kind -----------------------------------------------------------


def plain() -> Trajectory:
    m = nonholo.Unicycle()
    return nonholo.simulate(m, nonholo.FeedbackLinearization(m), CIRCLE, STARTS, steps=120)


def with_obstacles() -> Trajectory:
    m = nonholo.Unicycle()
    field = nonholo.ObstacleField(
        [
            nonholo.Obstacle.circle(0.4, (0.0, 2.0)),
            nonholo.Obstacle.box(
                (0.3, 0.2), motion=nonholo.Motion.constant_velocity((-2.0, 0.0), (0.5, 0.0))
            ),
        ]
    )
    # FL alone drives through the disc on the circle: contact events in the record
    return nonholo.simulate(
        m, nonholo.FeedbackLinearization(m), CIRCLE, STARTS, steps=600, obstacles=field, robot_radius=0.2
    )


def fleet() -> Trajectory:
    m = nonholo.Unicycle()
    circle = nonholo.Circle(3.0, 0.25)
    field = nonholo.ObstacleField([nonholo.Obstacle.circle(0.3, (3.0 * np.cos(1.9), 3.0 * np.sin(1.9)))])
    law = nonholo.FeedbackLinearization(m)
    agents = [{"controller": law, "time_offset": k * 8 * np.pi / 3} for k in range(3)]
    system = nonholo.System(m, reference=circle, agents=agents, obstacles=field, robot_radius=0.15)
    a = 2 * np.pi / 3 * np.arange(3)
    starts = np.column_stack([3 * np.cos(a), 3 * np.sin(a), a + np.pi / 2])
    return system.simulate(np.stack([starts, starts + np.array([0.3, 0.0, 0.0])]), steps=200)


def halted() -> Trajectory:
    # A start at 1.5e308 m overflows the tracking error: robot 0 is halted, the others run.
    m = nonholo.Unicycle()
    starts = np.array([[1.5e308, 0.0, 0.0], *STARTS[1:]])
    traj = nonholo.simulate(m, nonholo.FeedbackLinearization(m), nonholo.Circle(1.0, 10.0), starts, steps=4)
    assert traj.halts and traj.halts[0][0] == 0
    return traj


KINDS = {"plain": plain, "obstacles": with_obstacles, "fleet": fleet, "halted": halted}


def assert_same(a: Trajectory, b: Trajectory) -> None:
    """Every attribute equal, arrays bit for bit with their dtypes, records with their types."""
    for name in Trajectory.__slots__:
        va, vb = getattr(a, name), getattr(b, name)
        if isinstance(va, np.ndarray):
            assert vb.dtype == va.dtype and vb.shape == va.shape, name
            assert vb.tobytes() == va.tobytes(), name
        elif isinstance(va, dict):
            assert list(vb) == list(va), name
            for key in va:
                if isinstance(va[key], np.ndarray):
                    assert vb[key].dtype == va[key].dtype and vb[key].tobytes() == va[key].tobytes(), key
                else:
                    assert vb[key] == va[key] and type(vb[key]) is type(va[key]), key
                    if key == "events":
                        assert [tuple(map(type, e)) for e in vb[key]] == [
                            tuple(map(type, e)) for e in va[key]
                        ]
                        assert all(type(e) is tuple for e in vb[key])
        else:
            assert vb == va and type(vb) is type(va), name


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_save_load_round_trips_every_field(kind: str, tmp_path: Path) -> None:
    traj = KINDS[kind]()
    written = traj.save(tmp_path / "traj.npz")
    assert written == tmp_path / "traj.npz"
    back = Trajectory.load(written)
    assert_same(traj, back)
    np.testing.assert_array_equal(back.metrics()["rms_ex"], traj.metrics()["rms_ex"])


def test_the_kinds_cover_what_the_file_holds() -> None:
    obst, flt, stop = with_obstacles(), fleet(), halted()
    assert obst.contacts is not None and obst.contacts["events"], "contact events recorded"
    assert flt.n_agents == 3 and flt.robot_contacts is not None and flt.reference.ndim == 4
    assert stop.halts and all(isinstance(h[2], str) for h in stop.halts)


def test_a_scenario_fleet_round_trips(tmp_path: Path) -> None:
    res = nonholo.run_scenario("unicycle-fleet-circle")
    traj = res.trajectories["FL"]
    assert traj.n_agents == 5 and traj.contacts["events"]
    assert_same(traj, Trajectory.load(traj.save(tmp_path / "fleet.npz")))


def test_save_writes_exactly_the_given_name(tmp_path: Path) -> None:
    traj = plain()
    path = traj.save(tmp_path / "run.traj")
    assert path.name == "run.traj" and path.is_file() and not (tmp_path / "run.traj.npz").exists()
    assert zipfile.is_zipfile(path)
    assert_same(traj, Trajectory.load(str(path)))


def test_the_file_is_a_plain_npz_without_pickles(tmp_path: Path) -> None:
    path = with_obstacles().save(tmp_path / "t.npz")
    with np.load(path, allow_pickle=False) as npz:
        assert str(npz["format"]) == "nonholo.trajectory" and int(npz["version"]) == FORMAT_VERSION
        assert {"t", "x", "u", "status", "mode", "err", "reference", "meta", "contacts.clearance"} <= set(
            npz.files
        )
        meta = json.loads(str(npz["meta"]))
    assert meta["state_names"] == ["x", "y", "theta"] and meta["robot_contacts"] is None


# --- load refuses other files -------------------------------------------------------------


def _rewrite(src: Path, dst: Path, **changes: Any) -> Path:
    """``src`` with some entries replaced (``None`` drops one)."""
    with np.load(src, allow_pickle=False) as npz:
        entries = {k: npz[k] for k in npz.files}
    for key, value in changes.items():
        key = key.replace("__", ".")
        if value is None:
            entries.pop(key)
        else:
            entries[key] = value
    with dst.open("wb") as f:
        np.savez(f, **entries)
    return dst


def test_load_errors(tmp_path: Path) -> None:
    good = with_obstacles().save(tmp_path / "good.npz")
    with pytest.raises(FileNotFoundError):
        Trajectory.load(tmp_path / "missing.npz")
    with pytest.raises(ParameterError, match="directory"):
        Trajectory.load(tmp_path)
    text = tmp_path / "notes.txt"
    text.write_text("not a trajectory\n")
    with pytest.raises(ParameterError, match="not a nonholo trajectory file"):
        Trajectory.load(text)
    np.save(tmp_path / "one.npy", np.zeros(3))
    with pytest.raises(ParameterError, match="single NumPy array"):
        Trajectory.load(tmp_path / "one.npy")
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    with pytest.raises(ParameterError, match="format"):
        Trajectory.load(tmp_path / "other.npz")
    with pytest.raises(ParameterError, match=r"version 99.*reads version 1"):
        Trajectory.load(_rewrite(good, tmp_path / "v99.npz", version=np.array(99)))
    with pytest.raises(ParameterError, match="missing entries err"):
        Trajectory.load(_rewrite(good, tmp_path / "noerr.npz", err=None))
    with pytest.raises(ParameterError, match="not a nonholo trajectory file"):
        Trajectory.load(_rewrite(good, tmp_path / "meta.npz", meta=np.array("{nope")))


def test_load_checks_shapes_and_dtypes_through_init(tmp_path: Path) -> None:
    traj = with_obstacles()
    good = traj.save(tmp_path / "good.npz")
    with pytest.raises(ShapeError, match="`x`: expected dtype float64, got float32"):
        Trajectory.load(_rewrite(good, tmp_path / "f32.npz", x=traj.x.astype(np.float32)))
    with pytest.raises(ShapeError, match="`u`: expected shape"):
        Trajectory.load(_rewrite(good, tmp_path / "short.npz", u=traj.u[:-1]))
    with pytest.raises(ShapeError, match="contacts"):
        Trajectory.load(_rewrite(good, tmp_path / "clear.npz", contacts__clearance=np.zeros(3)))


def test_load_never_unpickles(tmp_path: Path) -> None:
    good = plain().save(tmp_path / "good.npz")
    with pytest.raises(ParameterError, match="not a nonholo trajectory file"):
        Trajectory.load(_rewrite(good, tmp_path / "obj.npz", x=np.array([object()], dtype=object)))


# --- pandas -------------------------------------------------------------------------------


def test_to_pandas_is_one_row_per_sample_and_robot() -> None:
    traj = with_obstacles()
    df = traj.to_pandas()
    t1, n = len(traj), traj.n_envs
    assert len(df) == t1 * n
    columns = "t env x y theta v omega err_x err_y ref_x ref_y status mode clearance"
    assert list(df.columns) == columns.split()
    k, env = 37, 2
    row = df.iloc[k * n + env]
    assert row["t"] == traj.t[k] and row["env"] == env
    np.testing.assert_array_equal(row[["x", "y", "theta"]].to_numpy(float), traj.x[k, env])
    np.testing.assert_array_equal(row[["v", "omega"]].to_numpy(float), traj.u[k, env])
    np.testing.assert_array_equal(row[["err_x", "err_y"]].to_numpy(float), traj.err[k, env])
    np.testing.assert_array_equal(row[["ref_x", "ref_y"]].to_numpy(float), traj.reference[k])
    assert row["clearance"] == traj.contacts["clearance"][k, env]
    assert row["status"] == traj.status[k, env] and row["mode"] == traj.mode[k, env]
    last = df[df["t"] == traj.t[-1]]
    assert len(last) == n and last[["v", "omega"]].isna().all().all()
    assert last["status"].isna().all() and str(df["status"].dtype) == "UInt8"
    assert df["v"].notna().sum() == traj.u.shape[0] * n
    # the error column is what the trajectory holds, reshaped: r - p
    np.testing.assert_array_equal(df["err_x"].to_numpy().reshape(t1, n), traj.err[..., 0])


def test_to_pandas_with_agents_has_an_agent_column() -> None:
    traj = fleet()
    df = traj.to_pandas()
    n, k = traj.n_envs, traj.n_agents
    assert list(df.columns[:3]) == ["t", "env", "agent"] and "robot_clearance" in df.columns
    assert len(df) == len(traj) * n * k
    sel = df[(df["env"] == 1) & (df["agent"] == 2)]
    np.testing.assert_array_equal(sel[["x", "y", "theta"]].to_numpy(), traj.x[:, 1, 2])
    np.testing.assert_array_equal(sel[["ref_x", "ref_y"]].to_numpy(), traj.reference[:, 1, 2])
    np.testing.assert_array_equal(
        sel["robot_clearance"].to_numpy(), traj.robot_contacts["clearance"][:, 1, 2]
    )


def test_scenario_result_to_pandas_has_a_controller_column() -> None:
    res = nonholo.run_scenario("unicycle-circle")
    df = res.to_pandas()
    assert df.columns[0] == "controller"
    assert list(df["controller"].unique()) == list(res.trajectories)
    assert len(df) == sum(len(t) * t.n_envs for t in res.trajectories.values())
    pid = df[(df["controller"] == "PID") & (df["env"] == 1)]
    np.testing.assert_array_equal(pid["x"].to_numpy(), res.trajectories["PID"].x[:, 1, 0])
    # env matches the runs' robot index
    assert {(r.controller, r.robot) for r in res.runs} == set(zip(df["controller"], df["env"]))


def test_to_pandas_without_pandas_names_it(monkeypatch: pytest.MonkeyPatch) -> None:
    traj = plain()
    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` now raises ImportError
    with pytest.raises(ImportError, match="pandas"):
        traj.to_pandas()
    with pytest.raises(ImportError, match="pip install pandas"):
        nonholo.run_scenario("unicycle-circle").to_pandas()


# --- JSON with the time series ------------------------------------------------------------


def test_to_json_series_adds_the_trajectories_and_keeps_the_rest() -> None:
    res = nonholo.run_scenario("unicycle-obstacles")
    plain_doc = json.loads(res.to_json())
    assert res.to_json(series=False) == res.to_json()
    doc = _strict_json(res.to_json(series=True))
    assert set(doc) == set(plain_doc) | {"series"}
    assert {k: doc[k] for k in plain_doc} == plain_doc
    assert list(doc["series"]) == list(res.trajectories)
    for label, traj in res.trajectories.items():
        s = doc["series"][label]
        assert s["state_names"] == traj.state_names and s["input_names"] == traj.input_names
        np.testing.assert_array_equal(np.array(s["t"]), traj.t)
        np.testing.assert_array_equal(np.array(s["x"]), traj.x)  # floats survive JSON exactly
        np.testing.assert_array_equal(np.array(s["u"]), traj.u)
        np.testing.assert_array_equal(np.array(s["err"]), traj.err)
        np.testing.assert_array_equal(np.array(s["clearance"]), traj.contacts["clearance"])


def short_fleet_file(tmp_path: Path) -> Path:
    """The built-in fleet scenario (K = 5 agents per environment), 1 s long, as a TOML file."""
    spec = nonholo.load_scenario("unicycle-fleet-circle").to_dict()
    spec["duration"] = 1.0
    path = tmp_path / "fleet.toml"
    path.write_text(nonholo.Scenario.from_dict(spec).to_toml(), encoding="utf-8")
    return path


def test_to_json_series_of_a_fleet_keeps_the_agent_axis(tmp_path: Path) -> None:
    res = nonholo.run_scenario(str(short_fleet_file(tmp_path)))
    doc = _strict_json(res.to_json(series=True))
    traj = res.trajectories["FL"]
    s = doc["series"]["FL"]
    assert np.array(s["x"]).shape == traj.x.shape == (len(traj), traj.n_envs, 5, 3)
    np.testing.assert_array_equal(np.array(s["robot_clearance"]), traj.robot_contacts["clearance"])
    # a folded result writes its own (folded) layout
    flat = _strict_json(res.fold_agents().to_json(series=True))["series"]["FL"]
    assert np.array(flat["x"]).shape == (len(traj), traj.n_envs * 5, 3)


def test_to_json_series_writes_non_finite_values_as_null() -> None:
    traj = plain()
    x = traj.x.copy()
    x[3, 1, 2] = np.nan
    args = (traj.t, x, traj.u, traj.status, traj.err, traj.reference, traj.dt)
    bad = Trajectory(*args, traj.state_names, traj.input_names)
    res = nonholo.ScenarioResult("hand", "", [], {"L": bad}, json='{"scenario": "hand"}')
    doc = _strict_json(res.to_json(series=True))
    assert doc["scenario"] == "hand" and doc["series"]["L"]["x"][3][1][2] is None
    assert doc["series"]["L"]["x"][3][1][1] == traj.x[3, 1, 1]
    assert "clearance" not in doc["series"]["L"]


# --- the command line ---------------------------------------------------------------------


def test_cli_json_series(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "out" / "r.json"
    assert cli.main(["run", "unicycle-circle", "--json", str(out), "--series"]) == 0
    assert "JSON written to" in capsys.readouterr().out
    doc = _strict_json(out.read_text())
    res = nonholo.run_scenario("unicycle-circle")
    assert doc["runs"] == json.loads(res.to_json())["runs"]
    np.testing.assert_array_equal(np.array(doc["series"]["PID"]["u"]), res.trajectories["PID"].u)
    plain_out = tmp_path / "plain.json"
    assert cli.main(["run", "unicycle-circle", "--json", str(plain_out)]) == 0
    assert "series" not in json.loads(plain_out.read_text())


def test_cli_series_of_a_fleet_is_in_the_scenario_layout(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "fleet.json"
    assert cli.main(["run", str(short_fleet_file(tmp_path)), "--json", str(out), "--series"]) == 0
    doc = _strict_json(out.read_text())
    assert np.array(doc["series"]["FL"]["x"]).shape[1:] == (3, 5, 3)  # (T+1, N, K, nx), not folded
    assert {"agent"} <= set(doc["runs"][0])


@pytest.fixture
def no_run(monkeypatch: pytest.MonkeyPatch) -> None:
    """The scenario runners fail the test: the options must be refused before any run."""

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("the scenario ran")

    monkeypatch.setattr(nonholo, "run_scenario", refuse)
    monkeypatch.setattr(nonholo, "run_formation_scenario", refuse)


def test_cli_series_needs_json(capsys: pytest.CaptureFixture[str], no_run: None) -> None:
    assert cli.main(["run", "unicycle-circle", "--series"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("nonholo: error: --series needs --json OUT") and len(err.splitlines()) == 1


def test_cli_series_is_refused_for_formations(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, no_run: None
) -> None:
    assert cli.main(["run", "formation-open", "--json", str(tmp_path / "f.json"), "--series"]) == 2
    assert "not available for formation scenarios" in capsys.readouterr().err
    assert not (tmp_path / "f.json").exists()
