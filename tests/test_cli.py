"""The ``nonholo`` command line: against the real scenario runner, and against a fake for its plumbing."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import pytest

import nonholo
from nonholo import cli, report, studies
from nonholo.errors import ParameterError
from nonholo.report.methods import METHODS_HEADING

sys.path.insert(0, str(Path(__file__).parent))
from test_report import fake_result  # the shared hand-made ScenarioResult

RUN_KEYS = {"controller", "kind", "robot", "metrics"}
METRIC_KEYS = {
    "rms_ex",
    "rms_ey",
    "mae_ex",
    "mae_ey",
    "mse_ex",
    "mse_ey",
    "max_ex",
    "max_ey",
    "final_error",
    "max_error",
    "settling_time",
}


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# --- with a fake runner: the CLI's own logic ------------------------------------------------


@pytest.fixture
def fake_api(monkeypatch: pytest.MonkeyPatch) -> dict[str, object]:
    results = {"circle": fake_result("circle"), "formation": fake_result("formation", ("lf",), robots=2)}
    calls: list[str] = []

    def list_scenarios() -> list[tuple[str, str]]:
        return [(n, r.description) for n, r in results.items()]

    def run_scenario(name: str) -> object:
        calls.append(name)
        return results[name]

    monkeypatch.setattr(nonholo, "list_scenarios", list_scenarios, raising=False)
    monkeypatch.setattr(nonholo, "run_scenario", run_scenario, raising=False)
    monkeypatch.setattr(nonholo, "list_formation_scenarios", lambda: [], raising=False)
    return {"results": results, "calls": calls}


def test_fake_list_pads_names_to_a_column(capsys: pytest.CaptureFixture[str], fake_api: dict) -> None:
    code, out, err = run_cli(capsys, "list")
    assert code == 0 and err == ""
    assert out.splitlines() == [
        "circle     circle reference, test fixture",
        "formation  formation reference, test fixture",
    ]


def test_fake_run_prints_table_and_writes_json(
    capsys: pytest.CaptureFixture[str], fake_api: dict, tmp_path: Path
) -> None:
    out_json = tmp_path / "sub" / "r.json"
    code, out, _ = run_cli(capsys, "run", "formation", "--json", str(out_json))
    assert code == 0
    lines = out.splitlines()
    assert lines[0] == "formation: formation reference, test fixture"
    assert lines[2].split()[:4] == ["controller", "robot", "rms_ex", "rms_ey"]
    assert [line.split()[:2] for line in lines[4:6]] == [["lf", "0"], ["lf", "1"]]
    assert json.loads(out_json.read_text())["scenario"] == "formation"
    code, out, _ = run_cli(capsys, "run", "formation", "--wide")
    lines = out.splitlines()
    assert lines[2].split()[:5] == ["controller", "kind", "robot", "rms_ex", "rms_ey"]
    assert [line.split()[:3] for line in lines[4:6]] == [["lf", "kind_lf", "0"], ["lf", "kind_lf", "1"]]


def test_fake_unknown_name_lists_known(capsys: pytest.CaptureFixture[str], fake_api: dict) -> None:
    code, out, err = run_cli(capsys, "run", "nope")
    assert code == 2 and out == ""
    assert err.strip() == "nonholo: error: unknown scenario 'nope'; known scenarios: circle, formation"
    assert fake_api["calls"] == []


def test_fake_library_error_is_one_line(
    capsys: pytest.CaptureFixture[str], fake_api: dict, monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(name: str) -> object:
        raise ParameterError("dt must be positive, got -1")

    monkeypatch.setattr(nonholo, "run_scenario", broken)
    code, _, err = run_cli(capsys, "run", "circle")
    assert code == 2
    assert err == "nonholo: error: dt must be positive, got -1\n"


def test_fake_demo_only_subset(capsys: pytest.CaptureFixture[str], fake_api: dict, tmp_path: Path) -> None:
    code, out, _ = run_cli(capsys, "demo", "--out", str(tmp_path), "--only", "circle", "--no-plots", "-q")
    assert code == 0 and fake_api["calls"] == ["circle"]
    assert str(tmp_path / "report.md") in out
    text = (tmp_path / "report.md").read_text()
    body, appendix = text.split(f"## {METHODS_HEADING}")
    assert "| [circle](#circle) |" in body and "formation" not in body  # the methods appendix follows
    assert "### Leader–follower formations" in appendix
    code, _, err = run_cli(capsys, "demo", "--out", str(tmp_path), "--only", "bogus")
    assert code == 2 and "unknown scenario 'bogus'" in err


def test_help_for_every_subcommand(capsys: pytest.CaptureFixture[str]) -> None:
    for argv in ([], ["list"], ["run"], ["demo"]):
        code, out, _ = run_cli(capsys, *argv, "--help")
        assert code == 0
        assert out.startswith("usage: nonholo")
    code, _, err = run_cli(capsys)
    assert code == 2 and "usage: nonholo" in err
    code, _, err = run_cli(capsys, "run")  # missing argument: argparse's usage error
    assert code == 2 and "FILE.toml|NAME" in err


# --- with the real scenario runner ----------------------------------------------------------


def test_list_every_line_starts_with_a_known_name(capsys: pytest.CaptureFixture[str]) -> None:
    known = nonholo.list_scenarios() + nonholo.list_formation_scenarios()
    assert known, "no built-in scenarios"
    names = {n for n, _ in known}
    code, out, err = run_cli(capsys, "list")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert len(lines) == len(known)
    for line, (name, description) in zip(lines, known):
        assert line.split()[0] in names
        assert line.startswith(name + " ") or line == name
        assert line.rstrip().endswith(description.strip())


def test_run_name_writes_json(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    name = nonholo.list_scenarios()[0][0]
    out_json = tmp_path / "result.json"
    code, out, err = run_cli(capsys, "run", name, "--json", str(out_json))
    assert code == 0, err
    doc = json.loads(out_json.read_text())
    assert {"scenario", "description", "seed", "runs"} <= set(doc)
    assert doc["scenario"] == name and doc["runs"]
    for run in doc["runs"]:
        assert RUN_KEYS <= set(run)
        assert METRIC_KEYS <= set(run["metrics"])
        assert f"\n{run['controller']} " in "\n" + out.split("\n", 2)[2]


def test_run_with_plots(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    name = nonholo.list_scenarios()[0][0]
    code, _, err = run_cli(capsys, "run", name, "--plot", str(tmp_path))
    assert code == 0, err
    pngs = list(tmp_path.glob("*.png"))
    assert len(pngs) == 3 and all(p.stat().st_size > 1000 for p in pngs)


@pytest.mark.parametrize("target", ["no/such/scenario.toml", "missing.toml"])
def test_run_bad_path_exits_2(capsys: pytest.CaptureFixture[str], target: str) -> None:
    code, out, err = run_cli(capsys, "run", target)
    assert code == 2 and out == ""
    assert err.startswith("nonholo: error:") and target in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_run_bad_name_exits_2_and_lists_known(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run_cli(capsys, "run", "definitely-not-a-scenario")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    for name, _ in nonholo.list_scenarios():
        assert name in err


def test_run_invalid_toml_exits_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("this is [not valid toml\n")
    code, _, err = run_cli(capsys, "run", str(bad))
    assert code == 2
    assert err.startswith("nonholo: error:") and err.count("\n") == 1


def _check_demo(out_dir: Path, names: list[str], formations: Sequence[str] = ()) -> None:
    text = (out_dir / "report.md").read_text()
    formation_pngs = sorted(p for p in out_dir.glob("formation-*.png"))
    if formations:
        assert "## Leader–follower formations" in text and "prototype" in text
        assert formation_pngs, "the formation section draws its figures"
        for png in formation_pngs:
            assert png.stat().st_size > 1000 and f"]({png.name})" in text
    else:
        assert not formation_pngs
    for name in names:
        assert f"| [{name}](#" in text, f"no overview row for {name}"
        assert f"## {name}" in text
        assert "| RMS |" in text
    doc = json.loads((out_dir / "results.json").read_text())
    # the Model L study (paper's laws) follows the built-ins when its scenarios ran
    study = [
        studies.paper_law_scenario(n, control).name
        for n in studies.PAPER_LAW_CASES
        if n in names
        for control in studies.CONTROL_MODES
    ]
    assert [s["scenario"] for s in doc["scenarios"]] == names + study
    if study:
        assert "## Model L under the paper's laws" in text
    pngs = [p for p in out_dir.glob("*.png") if p not in formation_pngs]
    # paths, errors, inputs per scenario; a mode timeline where a controller switches modes
    for name in names:
        for kind in ("paths", "errors", "inputs"):
            assert (out_dir / f"{name}_{kind}.png").is_file(), f"{name}_{kind}.png"
    modes = {p.name[: -len("_modes.png")] for p in pngs if p.name.endswith("_modes.png")}
    partition = len(studies.EXPLICIT_SLICES) if "mpc-apf-circle" in names else 0
    if partition:
        assert "## Explicit MPC partition" in text and "**66 regions**" in text
    horizon = 1 if studies.NMPC_COURSE in names else 0
    if horizon:
        assert "## NMPC horizon" in text and (out_dir / "nmpc_horizon.gif").read_bytes()[:3] == b"GIF"
    episode = 2 if "mpc-apf-circle" in names else 0  # the paper's episode and robot-frame errors
    if episode:
        assert "## The MPC + APF obstacle episode" in text and "| detection t_det [s] |" in text
    for name in set(names) & set(report.files.ANIMATED):
        gif = out_dir / f"{name}_animation.gif"
        assert gif.read_bytes()[:3] == b"GIF" and f"]({gif.name})" in text
    # the Model L study: paths and the lean angle per run
    assert len(pngs) == 3 * len(names) + len(modes) + 2 * len(study) + partition + horizon + episode
    assert modes <= set(names)
    if "mpc-apf-circle" in names:
        assert "mpc-apf-circle" in modes, "the supervisor switches TRACK -> AVOID -> TRACK"
    for png in pngs:
        assert png.stat().st_size > 1000
        assert f"]({png.name})" in text


def test_demo_only_one(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    name = nonholo.list_scenarios()[0][0]
    code, out, err = run_cli(capsys, "demo", "--out", str(tmp_path), "--only", name)
    assert code == 0, err
    assert str(tmp_path / "report.md") in out
    _check_demo(tmp_path, [name])


def test_full_demo(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    # (No wall-time assertion: machines are shared; the demo's time is measured by
    # benches/bench_demo.py.)
    code, _, err = run_cli(capsys, "demo", "--out", str(tmp_path), "-q")
    assert code == 0, err
    formations = [n for n, _ in nonholo.list_formation_scenarios()]
    _check_demo(tmp_path, [n for n, _ in nonholo.list_scenarios()], formations)


def test_run_formation_scenario_prints_a_table_and_writes_json(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out_json = tmp_path / "f.json"
    code, out, err = run_cli(
        capsys, "run", "formation-open", "--json", str(out_json), "--plot", str(tmp_path)
    )
    assert code == 0, err
    assert out.startswith("formation-open: ") and "MSE L / F1 / F2" in out
    for label in ("nPI", "FLC", "PP", "DP", "PN", "plain PN"):
        assert f"\n{label} " in out
    doc = json.loads(out_json.read_text())
    assert doc["name"] == "formation-open" and {"mse", "min_robot_clearance"} <= set(doc["runs"]["FLC"])
    assert len(list(tmp_path.glob("formation-open_*_paths.png"))) == 7


def test_python_dash_m_list() -> None:
    env = dict(os.environ)
    src = str(Path(nonholo.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
    proc = subprocess.run(
        [sys.executable, "-m", "nonholo", "list"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[0].split()[0] == nonholo.list_scenarios()[0][0]
    proc = subprocess.run(
        [sys.executable, "-m", "nonholo", "run", "nope"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def test_fake_run_plot_without_matplotlib(
    capsys: pytest.CaptureFixture[str], fake_api: dict, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    code, _, err = run_cli(capsys, "run", "circle", "--plot", str(tmp_path))
    assert code == 2
    assert err == "nonholo: error: plotting needs matplotlib: install it with `pip install nonholo[plot]`\n"


def test_bad_output_paths_fail_before_the_run(
    capsys: pytest.CaptureFixture[str], fake_api: dict, tmp_path: Path
) -> None:
    """An output path that cannot be written is an error (exit 2, one line naming the flag and
    the path) before any scenario runs."""
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    for argv in (
        ("run", "circle", "--json", str(blocker / "r.json")),
        ("run", "circle", "--plot", str(blocker / "plots")),
        ("run", "circle", "--json", str(tmp_path)),
        ("demo", "--out", str(blocker / "report")),
    ):
        code, _, err = run_cli(capsys, *argv)
        assert code == 2, argv
        assert err.startswith("nonholo: error: --") and err.count("\n") == 1, err
        assert str(blocker) in err or str(tmp_path) in err
    assert fake_api["calls"] == [], "a scenario ran before its output path was checked"
