"""The MPC + APF paper's figures: the recorded episode (step by step through BatchSim.step)
equals the scenario's rollout and reproduces the spec's prototype episode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import nonholo
from nonholo import mpc_apf_study as study

pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def rec() -> study.EpisodeRecord:
    return study.record_episode()


def test_the_step_by_step_run_is_the_scenario_rollout(rec: study.EpisodeRecord) -> None:
    result = nonholo.run_scenario("mpc-apf-circle")
    (traj,) = result.trajectories.values()
    assert np.array_equal(rec.x, traj.x[:, 0]) and np.array_equal(rec.t, traj.t)


def test_the_episode_matches_the_spec_prototype(rec: study.EpisodeRecord) -> None:
    (ep,) = rec.episodes
    spec = study.SPEC_EPISODE
    assert ep["ended_by"] == "arrival"
    assert ep["t_detect"] == pytest.approx(spec["t_detect"], abs=0.011)
    assert ep["t_end"] == pytest.approx(spec["t_end"], abs=0.011)
    assert np.allclose(ep["goal"], spec["goal"], atol=2e-3)
    assert np.allclose(ep["e_handover"], spec["e_handover"], atol=2e-3)
    assert rec.d_min == pytest.approx(spec["d_min"], abs=1e-3) and rec.d_min > rec.safety_radius
    # Robot-frame errors: e1 along the heading, e2 across; |e_xy| is frame-independent.
    p = rec.reference_path - rec.x[:, :2]
    assert np.allclose(np.hypot(rec.e_robot[:, 0], rec.e_robot[:, 1]), np.hypot(p[:, 0], p[:, 1]))
    assert np.all(np.abs(rec.e_robot[:, 2]) <= np.pi)


def test_the_figures_and_the_section(rec: study.EpisodeRecord, tmp_path: Path) -> None:
    from PIL import Image

    for f in (study.plot_episode(rec, tmp_path / "a.png"), study.plot_robot_errors(rec, tmp_path / "b.png")):
        with Image.open(f) as im:
            assert im.size[0] > 400 and im.size[1] > 400
    md = study.episode_markdown(tmp_path / "report")
    assert "mpc-apf-episode.png" in md and (tmp_path / "report" / "mpc-apf-robot-errors.png").is_file()
    rows = dict((a, (b, c)) for a, b, c in study.episode_table_rows(rec))
    assert rows["episodes"] == ("1", "1")
    assert rows["detection t_det [s]"] == (f"{rec.episodes[0]['t_detect']:.4g}", "8.84")
    assert "kept" in md
