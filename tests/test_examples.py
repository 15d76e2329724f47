"""Every script of ``examples/`` runs and produces what it says; the notebook's code runs.

Each ``examples/*.py`` runs in a subprocess (this interpreter, ``--quick``, ``--out
tmp/<name>``, working directory ``tmp``) and must write a readable PNG and an animated GIF of
several frames, and print one ``metrics: key=value ...`` line whose values are checked against
what the example demonstrates (a clearance above zero, a final error below a bound, ...).
``examples/walkthrough.ipynb``'s code cells run in order in one namespace (matplotlib on Agg,
working directory ``tmp``). The examples directory is found from this file, so the tests pass
from any working directory.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

Image = pytest.importorskip("PIL.Image")
pytest.importorskip("matplotlib")

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(EXAMPLES.glob("*.py"))
TIMEOUT = 600  # seconds per script: generous, the quick mode takes a few on a loaded machine

Metrics = dict[str, float]

#: What each example's metrics line must show (quick mode).
CHECKS: dict[str, Callable[[Metrics], None]] = {}


def check(name: str) -> Callable[[Callable[[Metrics], None]], Callable[[Metrics], None]]:
    def register(f: Callable[[Metrics], None]) -> Callable[[Metrics], None]:
        CHECKS[name] = f
        return f

    return register


@check("fl_circle")
def _fl_circle(m: Metrics) -> None:
    assert m["robots"] == 100
    assert m["max_final_error"] < 1e-3  # every robot converged (e ~ exp(-2t))
    assert m["settled_fraction"] == 1.0 and 1.0 < m["median_settling_time"] < 10.0
    assert m["batch_equals_single"] == 1


@check("apf_obstacles")
def _apf_obstacles(m: Metrics) -> None:
    assert m["apf_min_clearance"] > 0.0 and m["apf_collisions"] == 0
    assert m["fl_collisions"] > 0  # plain FL drives through the obstacles
    assert m["apf_max_final_error"] < 0.05


@check("mpc_apf")
def _mpc_apf(m: Metrics) -> None:
    assert m["min_clearance"] > 0.0 and m["collisions"] == 0
    assert m["avoid_episodes"] == 3  # one AVOID episode per robot
    assert m["fallback_steps"] == 0
    assert m["explicit_vs_online"] < 1e-9  # the explicit law is the QP's solution
    assert m["max_final_error"] < 0.1


@check("nmpc_horizon")
def _nmpc_horizon(m: Metrics) -> None:
    assert m["collisions"] == 0 and m["min_clearance"] >= m["margin"] - 1e-3
    assert m["fallbacks"] == 0
    assert m["rms_error"] < 0.5 and m["median_solve_us"] > 0.0


@check("spherical_robot")
def _spherical_robot(m: Metrics) -> None:
    assert m["min_clearance"] > 0.0 and m["collisions"] == 0
    assert m["blind_collisions"] > 0  # the cascade without the obstacle term rolls through them
    assert m["max_final_error"] < 1e-3
    assert m["max_rms_tau"] < 1.0 and m["max_tau"] < 50.0


@check("formation")
def _formation(m: Metrics) -> None:
    assert m["robots"] == 3
    assert m["obstacle_clearance"] > 0.0 and m["robot_clearance"] > 0.0
    assert m["max_mse"] < 0.2 and m["max_error_settled"] < 0.5
    assert m["convoy_windows"] == 2  # both followers fell in line at the corridor


@check("policy_loop")
def _policy_loop(m: Metrics) -> None:
    assert m["terminated"] == 0 and m["truncated"] == m["envs"]
    assert m["fl_terminated"] == m["envs"]  # without the field every start touches the disc
    assert m["min_clearance"] > 0.0
    assert m["policy_vs_rust"] < 1e-9  # the NumPy law = the Rust law, to rounding
    assert m["final_error"] < 0.1


def run(script: Path, cwd: Path, *args: str, env: dict[str, str] | None = None) -> str:
    """Runs ``script`` with ``args`` from ``cwd``; returns its stdout (fails with its output)."""
    environ = {k: v for k, v in os.environ.items() if k != "NONHOLO_EXAMPLES_QUICK"}
    environ.update({"MPLBACKEND": "Agg", **(env or {})})
    done = subprocess.run(
        [sys.executable, str(script), *args],
        cwd=cwd,
        env=environ,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
    )
    assert done.returncode == 0, f"{script.name} failed:\n{done.stdout}\n{done.stderr}"
    return done.stdout


def metrics_line(stdout: str) -> Metrics:
    """The values of the one ``metrics: key=value ...`` line of ``stdout``, as floats."""
    lines = [line for line in stdout.splitlines() if line.startswith("metrics: ")]
    assert len(lines) == 1, f"expected one metrics line in:\n{stdout}"
    pairs = [item.split("=", 1) for item in lines[0].removeprefix("metrics: ").split()]
    assert pairs and all(len(p) == 2 for p in pairs), lines[0]
    values = {key: float(value) for key, value in pairs}
    assert not any(math.isnan(v) for v in values.values()), f"NaN in {lines[0]}"
    return values


def check_images(out: Path, name: str) -> None:
    """``out/<name>.png`` is a PNG of a figure's size, ``out/<name>.gif`` an animation."""
    png, gif = out / f"{name}.png", out / f"{name}.gif"
    assert png.is_file() and gif.is_file(), sorted(p.name for p in out.iterdir())
    with Image.open(png) as im:
        assert im.format == "PNG" and im.width >= 400 and im.height >= 250
    assert 5_000 < png.stat().st_size < 5_000_000
    with Image.open(gif) as im:
        assert im.format == "GIF" and getattr(im, "n_frames", 1) > 1
        assert 150 <= im.width <= 2000 and 100 <= im.height <= 2000
        first = im.convert("RGB")
        im.seek(im.n_frames - 1)
        last = im.convert("RGB")
    assert any(lo != hi for lo, hi in first.getextrema()), "a blank first frame"
    assert first.tobytes() != last.tobytes(), "the animation does not move"
    assert 5_000 < gif.stat().st_size < 20_000_000


def test_every_example_is_checked_and_listed() -> None:
    names = {p.stem for p in SCRIPTS}
    assert len(names) >= 5 and names == set(CHECKS), (names, set(CHECKS))
    listing = (EXAMPLES / "README.md").read_text(encoding="utf-8")
    for name in [*sorted(names), "walkthrough.ipynb", "batch_rollout"]:
        assert name in listing, f"examples/README.md does not list {name}"
    for script in SCRIPTS:
        text = script.read_text(encoding="utf-8")
        assert text.startswith('"""') and "docs/" in text.split('"""')[1], (
            f"{script.name}: docstring, doc page"
        )
        assert "from __future__ import annotations" in text and 'if __name__ == "__main__":' in text


@pytest.mark.parametrize("script", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_example_runs_and_shows_what_it_says(script: Path, tmp_path: Path) -> None:
    out = tmp_path / script.stem
    stdout = run(script, tmp_path, "--quick", "--out", str(out))
    check_images(out, script.stem)
    CHECKS[script.stem](metrics_line(stdout))


def test_quick_mode_by_environment_and_the_default_output_directory(tmp_path: Path) -> None:
    stdout = run(EXAMPLES / "fl_circle.py", tmp_path, env={"NONHOLO_EXAMPLES_QUICK": "1"})
    assert metrics_line(stdout)["robots"] == 100  # the quick batch
    check_images(tmp_path / "examples-out" / "fl_circle", "fl_circle")


def test_the_notebook_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    notebook = json.loads((EXAMPLES / "walkthrough.ipynb").read_text(encoding="utf-8"))
    assert notebook["nbformat"] == 4 and notebook["cells"]
    kinds = [c["cell_type"] for c in notebook["cells"]]
    assert kinds.count("markdown") >= 3 and kinds.count("code") >= 4
    code = [c for c in notebook["cells"] if c["cell_type"] == "code"]
    assert all(c["outputs"] == [] and c["execution_count"] is None for c in code), "outputs are kept empty"
    pytest.importorskip("pandas")  # the notebook tabulates with pandas
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": "__main__"}
    try:
        for i, cell in enumerate(code):
            source = "".join(cell["source"])
            exec(compile(source, f"walkthrough.ipynb[code cell {i}]", "exec"), namespace)
        table = namespace["table"]
        assert list(table.index) == ["FL", "FL+APF"]  # type: ignore[attr-defined]
        assert table.loc["FL+APF", "obstacle_contacts"] == 0  # type: ignore[attr-defined]
        assert table.loc["FL", "obstacle_contacts"] > 0  # type: ignore[attr-defined]
        assert plt.get_fignums(), "the notebook draws figures"
        assert (tmp_path / "fleet.npz").is_file()
    finally:
        plt.close("all")
