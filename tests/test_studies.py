"""The Model L study of the demo (spec spherical.md §10.3): the paper's centre-tracking laws on
Model L go singular, reported as halted runs, never NaN."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import nonholo
from nonholo import studies
from nonholo.report import render_report


def _laws(spec: dict) -> list[dict]:
    return [studies._innermost_law(c) for c in spec["controllers"]]


def test_paper_law_scenario_swaps_the_tracking_point_and_renames() -> None:
    name = "spherical-lean-diamond-static"
    original = nonholo.load_scenario(name).to_dict()
    assert all(law["tracking_point"]["kind"] == "lean_aware" for law in _laws(original))
    sc = studies.paper_law_scenario(name)
    spec = sc.to_dict()
    assert all(law["tracking_point"] == {"kind": "centre"} for law in _laws(spec))
    assert sc.name == "spherical-lean-paper-diamond-static" and sc.model == "spherical"
    assert sc.control == "held"
    # Everything else is the built-in's: the same plant, reference, obstacles and starts.
    for key in ("plant", "reference", "obstacles", "initial", "dt", "duration", "robot_radius"):
        assert spec[key] == original[key], key
    stage = studies.paper_law_scenario(name, "every_stage")
    assert stage.control == "every_stage" and stage.name.endswith("-every-stage")
    # The TOML form reads back as the same scenario.
    assert nonholo.Scenario.from_toml(sc.to_toml()) == sc
    with pytest.raises(ValueError, match="tracking_point"):
        studies.paper_law_scenario("unicycle-circle")
    with pytest.raises(ValueError, match="control"):
        studies.paper_law_scenario(name, "sometimes")


def test_builtin_source_unknown_name() -> None:
    with pytest.raises(nonholo.ParameterError, match="known scenarios"):
        nonholo.builtin_source("no-such-scenario")


@pytest.fixture(scope="module")
def paper_runs() -> list[object]:
    return studies.paper_laws_on_model_l()


def test_the_paper_laws_go_singular_on_model_l_as_halts(paper_runs: list[object]) -> None:
    halted = 0
    total = 0
    for res in paper_runs:
        for label, traj in res.trajectories.items():  # type: ignore[attr-defined]
            assert np.isfinite(traj.x).all() and np.isfinite(traj.u).all(), label
            for env, step, reason, _agent in traj.halts:
                assert "cos" in reason or "singular" in reason.lower(), reason
                # frozen at the last valid state: |cos φ| still above the margin
                phi = traj.x[step, env, 4]
                assert abs(math.cos(phi)) > 0.04
        for run in res.runs:  # type: ignore[attr-defined]
            total += 1
            halted += int(run.metrics["halted"])
    # Two cases x two controllers x three starts, under each control application.
    assert total == 12 * len(studies.CONTROL_MODES)
    assert [res.control for res in paper_runs] == list(studies.CONTROL_MODES) * 2  # type: ignore[attr-defined]
    # spec §10.3: 5 of its 8 runs; this reproduction: most runs singular
    assert halted >= 5, f"{halted} of {total} singular"
    table = studies.singularity_table(paper_runs)
    assert len(table.rows) == total
    assert sum(str(r[4]).startswith("singular") for r in table.rows) == halted
    summary = studies.singularity_summary(paper_runs)
    for control in studies.CONTROL_MODES:
        mine = [r for r in table.rows if r[1] == control]
        k = sum(str(r[4]).startswith("singular") for r in mine)
        spec_k = sum(str(r[4]).startswith("singular") for r in mine if r[3] in (0, 1))
        assert f"{control}: {k} of 12 runs went singular, {spec_k} of the 8 runs the spec counts" in summary
    assert summary.count("the spec reports 5 of 8") == len(studies.CONTROL_MODES)


def test_the_lean_aware_builtins_complete(paper_runs: list[object]) -> None:
    for name in studies.PAPER_LAW_CASES:
        res = nonholo.run_scenario(name)
        assert all(r.metrics["halted"] == 0.0 for r in res.runs), name
        assert all(r.metrics["collisions"] == 0.0 for r in res.runs), name


def test_report_has_the_model_l_section(paper_runs: list[object]) -> None:
    text = render_report(paper_runs)
    assert "## Model L under the paper's laws" in text
    assert "went singular" in text
    # the study is not counted among the paper's claims
    assert "The paper's claims in this reproduction" not in text


def test_singularity_table_ignores_other_results() -> None:
    other = SimpleNamespace(name="unicycle-circle", runs=[], trajectories={})
    assert studies.singularity_table([other]).rows == []


def test_explicit_partition_section(tmp_path: object) -> None:
    from pathlib import Path

    out = Path(str(tmp_path))
    text = studies.explicit_partition_markdown(out)
    assert "## Explicit MPC partition" in text and "**66 regions**" in text
    for stem, _, _ in studies.EXPLICIT_SLICES:
        png = out / f"{stem}.png"
        assert png.is_file() and png.stat().st_size > 1000
        assert f"]({png.name})" in text
    assert "![" not in studies.explicit_partition_markdown(out, plots=False)
