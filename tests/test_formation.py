"""Formations from Python: the spec class, the batch, the scenarios, errors (spec formation §18)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import nonholo

STARTS = np.array([[0.0, 0.0, 0.0], [-1.4, 0.5, -0.3], [-1.3, -0.7, 0.4]])


def test_formation_spec_round_trips() -> None:
    f = nonholo.Formation("pn", mode="report", pn_fix=False, followers=[[0.8, -0.4], [0.8, 0.4]])
    assert f.ttc == "pn" and f.mode == "report" and f.pn_fix is False and f.n_robots == 3
    assert f.wheel_radius is None  # unset: the preset's
    assert nonholo.Formation.from_dict(f.to_dict()) == f
    assert pickle.loads(pickle.dumps(f)) == f
    obstacle = nonholo.Obstacle.circle(0.3, (5.4, -2.1))
    g = nonholo.Formation("flc", obstacles=[obstacle])
    assert len(g.obstacles) == 1


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"ttc": "foo"}, "ttc"),
        ({"ttc": "flc", "tie_brake": 0.1}, "tie_brake"),
        ({"ttc": "flc", "dt": -1.0}, "dt"),
        ({"ttc": "flc", "followers": [[-1.0, 0.0]], "starts": [[0, 0, 0], [0, 0, 0]]}, "followers"),
        ({"ttc": "flc", "starts": [[0.0, 0.0, 0.0]]}, "starts"),
        ({"ttc": "npi", "supervisor": {"q_rate": 0.0}}, "supervisor.q_rate"),
    ],
)
def test_bad_formations_name_the_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(nonholo.ParameterError, match=field):
        nonholo.Formation(**kwargs)  # type: ignore[arg-type]


def test_simulate_shapes_and_record_final() -> None:
    f = nonholo.Formation("npi")
    run = nonholo.simulate_formation(f, steps=300)
    assert run.t.shape == (301,) and run.pose.shape == (301, 1, 3, 3)
    assert run.target is not None and run.target.shape == (300, 1, 3, 3)
    assert run.command is not None and run.command.shape == (300, 1, 3, 2)
    assert run.p is not None and run.p.shape == (300, 1, 2)
    assert run.stopped is not None and run.stopped.dtype == np.bool_
    assert run.error.shape == (300, 1, 3, 2)
    assert set(run.metrics) >= {"mse", "mse_settled", "max_error_settled", "min_robot_clearance", "noise"}
    final = nonholo.simulate_formation(f, steps=300, record="final")
    assert final.pose.shape == (1, 1, 3, 3) and final.target is None
    np.testing.assert_array_equal(final.pose[0], run.pose[-1])
    for k, v in run.metrics.items():
        np.testing.assert_array_equal(final.metrics[k], v)
    with pytest.raises(ValueError, match="record"):
        _ = final.error


def test_batch_equals_single_runs_bit_for_bit() -> None:
    # 11 formations: one lane group of 8 stepped together, then three one by one.
    rng = np.random.default_rng(7)
    starts = np.repeat(STARTS[None], 11, axis=0) + rng.normal(0.0, 0.05, (11, 3, 3))
    f = nonholo.Formation("flc")
    batch = nonholo.simulate_formation(f, steps=400, starts=starts)
    serial = nonholo.simulate_formation(f, steps=400, starts=starts, parallel=False)
    np.testing.assert_array_equal(batch.pose, serial.pose)
    for e in range(11):
        one = nonholo.simulate_formation(f, steps=400, starts=starts[e])
        np.testing.assert_array_equal(one.pose[:, 0], batch.pose[:, e])
        np.testing.assert_array_equal(one.metrics["mse"][0], batch.metrics["mse"][e])


def test_bad_starts_and_steps() -> None:
    f = nonholo.Formation("flc")
    with pytest.raises(nonholo.ShapeError, match="starts"):
        nonholo.simulate_formation(f, starts=np.zeros((2, 3)))
    with pytest.raises(nonholo.ShapeError, match="complex"):
        nonholo.simulate_formation(f, starts=np.zeros((3, 3), dtype=np.complex128))
    bad = STARTS.copy()
    bad[1, 0] = np.nan
    with pytest.raises(nonholo.ParameterError, match=r"starts\[0\]\[1\]\[0\]"):
        nonholo.simulate_formation(f, starts=bad)
    for steps in (0, -1, 10**12):
        with pytest.raises(nonholo.ParameterError, match="steps"):
            nonholo.simulate_formation(f, steps=steps)
    with pytest.raises(nonholo.ParameterError, match="record"):
        nonholo.simulate_formation(f, record="some")  # type: ignore[arg-type]
    # A full record too large to hold is refused before allocating.
    with pytest.raises(nonholo.ParameterError, match="final"):
        nonholo.simulate_formation(f, steps=10_000_000, starts=np.repeat(STARTS[None], 100, axis=0))


def test_builtin_scenarios_load_and_run() -> None:
    names = [n for n, _ in nonholo.list_formation_scenarios()]
    assert names == [
        "formation-open",
        "formation-corridor",
        "formation-moving",
        "formation-sharp-turn",
        "formation-spherical",
    ]
    sc = nonholo.load_formation_scenario("formation-corridor")
    labels = [label for label, _ in sc.variants()]
    assert labels[:2] == ["nPI", "nPI (report)"] and len(labels) == 10
    assert nonholo.FormationScenario.from_toml(sc.to_toml()) == sc
    with pytest.raises(nonholo.ParameterError, match="formation-nope"):
        nonholo.load_formation_scenario("formation-nope")


def test_spherical_formation_spec() -> None:
    f = nonholo.Formation(spherical={"horizon": 0.4}, followers=[[0.8, -0.6], [0.8, 0.6]])
    assert f.is_spherical and f.ttc is None and f.label == "SPHERICAL" and f.n_robots == 3
    assert f.spherical is not None and f.spherical["horizon"] == 0.4
    assert f.spherical["robot"]["radius"] == 0.15  # the unset fields: the defaults
    assert nonholo.Formation.from_dict(f.to_dict()) == f
    assert pickle.loads(pickle.dumps(f)) == f
    wheeled = nonholo.Formation()
    assert not wheeled.is_spherical and wheeled.ttc == "flc" and wheeled.spherical is None


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"ttc": "flc", "spherical": {}}, "ttc"),
        ({"spherical": {}, "preset": "report"}, "preset"),
        ({"spherical": {}, "half_width": 0.1}, "half_width"),
        ({"spherical": {"horizon": -1.0}}, "spherical.horizon"),
        ({"spherical": {"horizon": float("nan")}}, "spherical.horizon"),
        ({"spherical": {"max_error": 0.0}}, "spherical.max_error"),
        ({"spherical": {"vehicle_repulsion": {"eta": -1.0, "sigma": 8.0}}}, "spherical.vehicle_repulsion"),
        ({"spherical": {"horizn": 0.5}}, "horizn"),
        ({"spherical": {"robot": {"radius": 0.0}}}, "spherical.robot"),
    ],
)
def test_bad_spherical_formations_name_the_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(nonholo.ParameterError, match=field):
        nonholo.Formation(**kwargs)  # type: ignore[arg-type]


def test_spherical_formation_through_the_corridor() -> None:
    runs = {r.label: r for r in nonholo.run_formation_scenario("formation-spherical")}
    improved, report = runs["Spherical"], runs["Spherical (report)"]
    assert improved.spherical and report.spherical
    assert improved.command is not None and improved.command.shape == (4000, 1, 3, 2)
    assert np.isfinite(improved.command).all() and np.isfinite(improved.pose).all()
    # No contact between the spheres or with the obstacles; both followers go through the convoy
    # and back; settled tracking within 0.12 m.
    assert improved.robot_clearance is not None and (improved.robot_clearance > 0).all()
    assert improved.obstacle_clearance is not None and (improved.obstacle_clearance > 0.05).all()
    assert all(w["closed"] is not None for w in improved.windows[0])
    assert improved.metrics["max_error_settled"].max() < 0.12
    # The report's convoy switching: the settled error grows several-fold (weakness 4) and a
    # sphere grazes an obstacle (weakness 2).
    assert report.metrics["max_error_settled"].max() > 5 * improved.metrics["max_error_settled"].max()
    assert report.metrics["min_obstacle_clearance"].min() < 0


def test_spherical_heading_is_the_direction_of_travel() -> None:
    f = nonholo.Formation(spherical={}, followers=[[0.8, -0.6], [0.8, 0.6]])
    run = nonholo.simulate_formation(f, steps=1500)
    step = np.diff(run.pose[:, 0, :, :2], axis=0)  # (T, K, 2)
    moving = np.linalg.norm(step, axis=-1) > 1e-3 * run.dt
    chord = np.arctan2(step[..., 1], step[..., 0])
    gap = np.angle(np.exp(1j * (run.pose[1:, 0, :, 2] - chord)))
    # θ is the velocity's direction at the step's end, the chord's over the step: they differ by
    # about half a step's turn.
    assert moving[200:].all() and np.abs(gap[200:][moving[200:]]).max() < 0.05


def test_spherical_batch_equals_single_runs_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    f = nonholo.Formation(spherical={}, followers=[[0.8, -0.6], [0.8, 0.6]])
    starts = np.repeat(STARTS[None], 3, axis=0) + rng.normal(0.0, 0.05, (3, 3, 3))
    batch = nonholo.simulate_formation(f, steps=300, starts=starts)
    serial = nonholo.simulate_formation(f, steps=300, starts=starts, parallel=False)
    np.testing.assert_array_equal(batch.pose, serial.pose)
    for e in range(3):
        one = nonholo.simulate_formation(f, steps=300, starts=starts[e])
        np.testing.assert_array_equal(one.pose[:, 0], batch.pose[:, e])
        assert one.command is not None and batch.command is not None
        np.testing.assert_array_equal(one.command[:, 0], batch.command[:, e])


def test_corridor_improved_vs_report() -> None:
    runs = {r.label: r for r in nonholo.run_formation_scenario("formation-corridor")}
    flc, report = runs["FLC"], runs["FLC (report)"]
    # §18 items 10 and 12: no contact in improved mode; both followers close to a convoy; improved
    # beats report on the settled maximum error (prototype 0.35 vs 0.98 m).
    assert flc.obstacle_clearance is not None and (flc.obstacle_clearance > 0).all()
    assert all(w["closed"] is not None for w in flc.windows[0])
    assert flc.metrics["max_error_settled"].max() < report.metrics["max_error_settled"].max()
    # §18 item 8: wheel limits.
    assert flc.command is not None and flc.wheels is not None
    assert np.abs(flc.command[:, :, 0]).max() <= 15.0 and np.abs(flc.command[:, :, 1:]).max() <= 27.0
    assert np.abs(flc.wheels[:, :, 0]).max() <= 15.0


def test_mse_metric_is_the_mean_squared_error() -> None:
    # §18 item 7: the metric equals the mean of e_x² + e_y² over every step.
    run = nonholo.simulate_formation(nonholo.Formation("pp"), steps=500)
    e = run.error
    np.testing.assert_allclose(run.metrics["mse"][0], (e**2).sum(axis=-1).mean(axis=0)[0], rtol=1e-12)
    np.testing.assert_allclose(run.metrics["mse_x"][0], (e[..., 0] ** 2).mean(axis=0)[0], rtol=1e-12)


def _numpy_peer():  # type: ignore[no-untyped-def]
    """The independent NumPy implementation of the formation step (``benches/formation_numpy.py``)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "benches" / "formation_numpy.py"
    spec = importlib.util.spec_from_file_location("formation_numpy", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize(("ttc", "steps", "tol"), [("pn", 1500, 1e-9), ("npi", 400, 1e-8)])
def test_agrees_with_an_independent_numpy_implementation(ttc: str, steps: int, tol: float) -> None:
    # Same maths written independently from the spec (obstacle-free, and obstacle 1 alone: the OAC
    # engages, no convoy switch; the NumPy peer has no tie-break). nPI's heading term divides by
    # T_s (gain 560), which amplifies rounding near its dead-zone edge: a shorter horizon.
    ref = _numpy_peer()
    rng = np.random.default_rng(3)
    starts = STARTS[None] + rng.uniform(-0.05, 0.05, (6, 3, 3))
    for obstacles in ((), ((1.75, -1.0, 0.25),)):
        f = nonholo.Formation(
            ttc,
            tie_break=0.0,
            obstacles=[nonholo.Obstacle.circle(r, (x, y)) for x, y, r in obstacles],
        )
        ours = nonholo.simulate_formation(f, steps=steps, starts=starts)
        theirs = ref.simulate(starts, steps, ttc=ttc, obstacles=obstacles)
        np.testing.assert_allclose(ours.pose, theirs["x"], atol=tol, rtol=0)
        assert ours.wheels is not None
        np.testing.assert_allclose(ours.wheels, theirs["filtered"][1:], atol=1e3 * tol, rtol=0)
        np.testing.assert_allclose(ours.target[..., :2], theirs["virtual"][:-1], atol=tol, rtol=0)  # type: ignore[index]
