"""Animations of runs (``nonholo.plotting.animate``, ``nonholo.animation``): GIFs rendered headless
and read back with Pillow, obstacles at each frame's time, ``nonholo run NAME --animate OUT``."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
Image = pytest.importorskip("PIL.Image")

import nonholo  # noqa: E402
from nonholo import cli, plotting  # noqa: E402
from nonholo.animation import (  # noqa: E402
    DEFAULT_ROBOT_RADIUS,
    MissingAnimationWriter,
    drawn_radius,
    frame_indices,
    heading,
    obstacle_outlines,
)
from nonholo.errors import ParameterError  # noqa: E402
from nonholo.plotting import animate  # noqa: E402

SMALL = {"dpi": 40, "figsize": (3.0, 3.0)}


def frames_of(path: Path) -> list[np.ndarray]:
    """Every frame of a GIF as an RGB array."""
    with Image.open(path) as im:
        out = []
        for i in range(im.n_frames):
            im.seek(i)
            out.append(np.asarray(im.convert("RGB"), dtype=np.int16))
    return out


def circle_run(steps: int = 300, **kwargs: Any) -> nonholo.Trajectory:
    m = nonholo.Unicycle()
    starts = np.array([[2.5, 0.0, 1.0], [1.0, -1.0, 0.0]])
    law = nonholo.FeedbackLinearization(m)
    return nonholo.simulate(m, law, nonholo.Circle(2.0, 0.5), starts, steps=steps, **kwargs)


# --- frames -------------------------------------------------------------------------------


def test_frame_indices_spread_evenly_with_both_ends() -> None:
    idx = frame_indices(301, 7)
    assert idx.tolist() == [0, 50, 100, 150, 200, 250, 300]
    dense = frame_indices(101, 100)
    assert len(dense) == 100 and len(set(dense.tolist())) == 100 and dense[0] == 0 and dense[-1] == 100
    assert frame_indices(5, 200).tolist() == [0, 1, 2, 3, 4]
    assert frame_indices(1, 3).tolist() == [0]
    with pytest.raises(ParameterError, match="max_frames"):
        frame_indices(10, 0)


def test_animate_writes_a_gif_with_the_decimated_frames(tmp_path: Path) -> None:
    traj = circle_run()
    path = animate(traj, tmp_path / "sub" / "circle.gif", max_frames=6, **SMALL)
    assert path == tmp_path / "sub" / "circle.gif" and path.stat().st_size > 0
    assert path.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    frames = frames_of(path)
    assert len(frames) == 6
    assert frames[0].shape == (120, 120, 3)
    # the robots move and the time label changes: every frame differs from the one before
    assert all(np.abs(a - b).sum() > 0 for a, b in zip(frames, frames[1:]))
    assert np.abs(frames[0] - frames[-1]).sum() > np.abs(frames[0] - frames[1]).sum() / 2


def test_fewer_samples_than_max_frames_gives_one_frame_per_sample(tmp_path: Path) -> None:
    with Image.open(animate(circle_run(steps=4), tmp_path / "a.gif", max_frames=50, **SMALL)) as im:
        assert im.n_frames == 5


def test_without_a_path_it_returns_the_animation(tmp_path: Path) -> None:
    from matplotlib.animation import FuncAnimation, PillowWriter

    anim = animate(circle_run(steps=20), max_frames=3, **SMALL)
    assert isinstance(anim, FuncAnimation)
    anim.save(tmp_path / "later.gif", writer=PillowWriter(fps=5), dpi=40)
    assert len(frames_of(tmp_path / "later.gif")) == 3


def _blue(frame: np.ndarray) -> int:
    r, _, b = np.moveaxis(frame, 2, 0)
    return int(((b - r > 80) & (b > 150)).sum())


def _orange(frame: np.ndarray) -> int:
    r, g, b = np.moveaxis(frame, 2, 0)
    return int(((r - b > 120) & (r > 200) & (g > 100) & (g < 190)).sum())


def test_several_agents_are_all_drawn(tmp_path: Path) -> None:
    spec = nonholo.load_scenario("unicycle-fleet-circle").to_dict()
    spec["duration"] = 2.0
    traj = nonholo.Scenario.from_dict(spec).run().trajectories["FL+APF"]  # K = 5 agents, 3 environments
    assert traj.n_agents == 5
    frames = frames_of(animate(traj, tmp_path / "fleet.gif", max_frames=4, dpi=60, figsize=(3.0, 3.0)))
    assert len(frames) == 4
    # one colour per robot env·K + agent: robots 0 (C0, blue) and 1 (C1, orange) are both there
    assert _blue(frames[-1]) > 20 and _orange(frames[-1]) > 20


def test_every_controller_of_a_result_is_drawn(tmp_path: Path) -> None:
    res = nonholo.run_scenario("unicycle-circle")  # FL and PID, three starts each
    frames = frames_of(animate(res, tmp_path / "both.gif", max_frames=4, **SMALL))
    assert len(frames) == 4
    # one colour per controller: FL C0 (blue), PID C1 (orange)
    assert _blue(frames[-1]) > 20 and _orange(frames[-1]) > 20


# --- obstacles ----------------------------------------------------------------------------


def moving_field() -> nonholo.ObstacleField:
    """A box sliding left to right under the circle, 1 m/s."""
    motion = nonholo.Motion.constant_velocity((-3.0, -3.2), (1.0, 0.0))
    return nonholo.ObstacleField([nonholo.Obstacle.box((0.6, 0.6), motion=motion)])


def test_outlines_lie_on_the_obstacles_at_their_time() -> None:
    field = nonholo.ObstacleField.from_list(list(nonholo.load_scenario("unicycle-obstacles").obstacles))
    kinds = {o.kind for o in field.obstacles}
    assert kinds == {"box", "polygon", "capsule", "circle"} and field.has_moving
    for t in (0.0, 7.3):
        outlines = obstacle_outlines(field, t)
        assert len(outlines) == len(field)
        for ob, outline in zip(field.obstacles, outlines):
            d = nonholo.ObstacleField([ob]).signed_distance(outline, 0.0, t)
            np.testing.assert_allclose(d, 0.0, atol=1e-12)
    # the scenario's dicts (Obstacle.to_dict form) give the same outlines
    spec = nonholo.load_scenario("unicycle-obstacles").obstacles
    for a, b in zip(obstacle_outlines(spec, 7.3), obstacle_outlines(field, 7.3)):
        np.testing.assert_array_equal(a, b)


def test_result_outline_records_are_interpolated_in_time() -> None:
    record = [
        {"outlines": [np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])], "times": [0.0], "moving": False},
        {
            "outlines": [np.zeros((3, 2)), np.full((3, 2), 2.0)],
            "times": [0.0, 4.0],
            "moving": True,
        },
    ]
    still, moving = obstacle_outlines(record, 1.0)
    np.testing.assert_array_equal(still, record[0]["outlines"][0])
    np.testing.assert_allclose(moving, 0.5)
    np.testing.assert_allclose(obstacle_outlines(record, 9.0)[1], 2.0)  # held after the last
    # the simple mappings of plotting.draw_obstacles, a moving one through `at`
    simple = [
        {"center": (1.0, 2.0), "radius": 0.5},
        {"vertices": [(0, 0), (1, 0), (0, 1)], "at": lambda t: (t, 0)},
    ]
    circle, tri = obstacle_outlines(simple, 3.0)
    np.testing.assert_allclose(np.hypot(circle[:, 0] - 1.0, circle[:, 1] - 2.0), 0.5)
    np.testing.assert_allclose(tri, [[3, 0], [4, 0], [3, 1]])


def _grey_centre(frame: np.ndarray) -> np.ndarray:
    """The median pixel (column, row) of the obstacle fill's grey."""
    r, g, b = frame[..., 0], frame[..., 1], frame[..., 2]
    mask = (np.abs(r - g) < 8) & (np.abs(g - b) < 8) & (r > 165) & (r < 205)
    rows, cols = np.nonzero(mask)
    assert rows.size > 30, "the obstacle is drawn"
    return np.array([np.median(cols), np.median(rows)])


def test_a_moving_obstacle_moves_between_frames(tmp_path: Path) -> None:
    field = moving_field()
    traj = circle_run(steps=600, obstacles=field, robot_radius=0.15)  # 6 s: the box slides 6 m
    path = animate(traj, tmp_path / "moving.gif", obstacles=field, max_frames=3, dpi=60, figsize=(3.0, 3.0))
    frames = frames_of(path)
    first, last = _grey_centre(frames[0]), _grey_centre(frames[-1])
    assert last[0] - first[0] > 40  # pixels to the right (the axes span about 9 m in 140 px)
    assert abs(last[1] - first[1]) < 5  # same height
    # a static obstacle stays put
    still = nonholo.ObstacleField([nonholo.Obstacle.box((0.6, 0.6), (0.0, -3.2))])
    frames = frames_of(
        animate(traj, tmp_path / "still.gif", obstacles=still, max_frames=3, dpi=60, figsize=(3.0, 3.0))
    )
    np.testing.assert_allclose(_grey_centre(frames[0]), _grey_centre(frames[-1]), atol=1.0)


def test_the_robot_radius_comes_from_the_collision_record() -> None:
    field = moving_field()
    with_record = circle_run(steps=10, obstacles=field, robot_radius=0.3)
    assert drawn_radius([with_record], 0.05) == 0.3
    bare = circle_run(steps=10)
    assert drawn_radius([bare], 0.05, fallback=0.2) == 0.05
    assert drawn_radius([bare], None, fallback=0.2) == 0.2
    assert drawn_radius([bare]) == DEFAULT_ROBOT_RADIUS
    with pytest.raises(ParameterError, match="robot_radius"):
        drawn_radius([bare], -1.0)


def test_heading_is_theta_else_the_direction_of_travel() -> None:
    traj = circle_run(steps=10)
    np.testing.assert_array_equal(heading(traj, 1), traj.x[:, 1, 2])
    t = np.arange(5.0)
    x = np.zeros((5, 1, 2))
    x[:, 0, 1] = [0.0, 0.0, 1.0, 2.0, 2.0]  # still, moving along +y, still again
    u, status, err = np.zeros((4, 1, 1)), np.zeros((4, 1), np.uint8), np.zeros((5, 1, 2))
    walker = nonholo.Trajectory(t, x, u, status, err, np.zeros((5, 2)), 1.0, ["x", "y"], ["u"])
    # standing still keeps the direction of travel (the first one before moving)
    np.testing.assert_allclose(heading(walker, 0), np.pi / 2)
    # a spherical robot rolls where it goes, whatever its frame's yaw psi says
    x = np.zeros((5, 1, 5))
    x[:, 0, 0] = [0.0, 1.0, 2.0, 3.0, 4.0]  # rolling along +x
    x[:, 0, 2] = 1.0  # psi
    names = ["x", "y", "psi", "beta", "phi"]
    ball = nonholo.Trajectory(t, x, u, status, err, np.zeros((5, 2)), 1.0, names, ["u"])
    np.testing.assert_allclose(heading(ball, 0), 0.0)


def test_animate_is_the_plotting_function() -> None:
    assert plotting.animate is animate and "animate" in plotting.__all__


# --- errors -------------------------------------------------------------------------------


def test_unknown_suffix_and_missing_ffmpeg(tmp_path: Path) -> None:
    traj = circle_run(steps=5)
    with pytest.raises(ParameterError, match=r"\.gif or \.mp4"):
        animate(traj, tmp_path / "a.png")
    from matplotlib.animation import writers

    if writers.is_available("ffmpeg"):
        path = animate(traj, tmp_path / "a.mp4", max_frames=3, **SMALL)
        assert path.stat().st_size > 0
    else:
        with pytest.raises(MissingAnimationWriter, match="ffmpeg") as info:
            animate(traj, tmp_path / "a.mp4", max_frames=3, **SMALL)
        assert isinstance(info.value, ImportError)
        assert not (tmp_path / "a.mp4").exists()


def test_missing_matplotlib_names_the_extra(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    traj = circle_run(steps=5)
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(ImportError, match=r"nonholo\[plot\]"):
        animate(traj, tmp_path / "a.gif")


# --- the command line ---------------------------------------------------------------------


def test_cli_animate_writes_one_gif_of_every_controller(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "anim" / "run.gif"
    code = cli.main(["run", "unicycle-circle", "--animate", str(out), "--frames", "5"])
    assert code == 0 and f"animation written to {out}" in capsys.readouterr().out
    assert len(frames_of(out)) == 5


def test_cli_animate_moves_the_scenario_obstacles(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "obstacles.gif"
    assert cli.main(["run", "unicycle-obstacles", "--animate", str(out), "--frames", "3"]) == 0
    frames = frames_of(out)
    assert len(frames) == 3 and np.abs(frames[0] - frames[-1]).sum() > 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--animate", "{tmp}"], "is a directory"),
        (["--animate", "{tmp}/run.png"], ".gif or .mp4"),
        (["--frames", "3"], "--frames needs --animate"),
        (["--animate", "{tmp}/run.gif", "--frames", "0"], "must be >= 1"),
    ],
)
def test_cli_animate_is_checked_before_the_run(
    argv: list[str],
    message: str,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("the scenario ran")

    monkeypatch.setattr(nonholo, "run_scenario", refuse)
    code = cli.main(["run", "unicycle-circle", *[a.format(tmp=tmp_path) for a in argv]])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.splitlines()) == 1, err


def test_cli_animate_refuses_formations(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert cli.main(["run", "formation-open", "--animate", str(tmp_path / "f.gif")]) == 2
    assert "not available for formation scenarios" in capsys.readouterr().err
