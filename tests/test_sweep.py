"""`nonholo sweep`: sweep files, the run table, the process pool and Dask backends, resuming."""

from __future__ import annotations

import csv
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

import nonholo
from nonholo import ParameterError
from nonholo.cli import main
from nonholo.sweep import ResumeError, SpecError, load_sweep, parse_sweep, run_sweep
from nonholo.sweep.runner import dask_security, execute
from nonholo.sweep.storage import JOURNAL

# 2 s of the FL-vs-PID circle: a run takes a few milliseconds.
CIRCLE = """
base = "unicycle-circle"
seeds = [3, 4]

[set]
duration = 2.0

[grid]
"controllers.0.gains" = [[1.0, 1.0], [2.0, 2.0], [-1.0, 1.0]]   # the last one is refused: > 0
controllers.1.speed = [0.3, 0.45]                                # a nested table: same path
"""

# A scenario whose starts are drawn from its seed (`[initial] random`).
RANDOM_STARTS = """
name = "random-circle"
description = "FL on a circle from two random starts"
dt = 0.01
duration = 1.0
seed = 0

[plant]
model = "unicycle"

[reference]
kind = "circle"
radius = 2.0
omega = 0.2

[[controllers]]
name = "FL"
kind = "feedback_linearization"

[initial]
random = { count = 2, low = [-3.0, -3.0, -3.0], high = [3.0, 3.0, 3.0] }
"""


def _write(folder: Path, text: str, name: str = "sweep.toml") -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def _same(a: Any, b: Any) -> bool:
    """Equal tables, NaN equal to NaN (JSON writes both the same)."""
    return json.dumps(a.table) == json.dumps(b.table) and a.columns == b.columns


def _journal_lines(out: Path) -> list[str]:
    """The complete lines of a journal (a torn last line left out)."""
    path = out / JOURNAL
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    return text[: text.rfind("\n") + 1].splitlines(keepends=True)


# --- the sweep file -----------------------------------------------------------------------


def test_runs_are_the_product_with_the_seeds_innermost_and_stable_ids(tmp_path: Path) -> None:
    spec = load_sweep(_write(tmp_path, CIRCLE))
    assert spec.n_runs == 3 * 2 * 2
    assert list(spec.grid) == ["controllers.0.gains", "controllers.1.speed"]
    runs = list(spec.runs())
    assert [r.index for r in runs] == list(range(12))
    assert [(r.params["controllers.1.speed"], r.seed) for r in runs[:4]] == [
        (0.3, 3),
        (0.3, 4),
        (0.45, 3),
        (0.45, 4),
    ]
    assert len({r.run_id for r in runs}) == 12
    # the same file elsewhere, and the grid keys in another order, give the same ids
    other = tmp_path / "other"
    other.mkdir()
    swapped = CIRCLE.replace('"controllers.0.gains" = [[1.0, 1.0], [2.0, 2.0], [-1.0, 1.0]]', "")
    swapped += '"controllers[0].gains" = [[1.0, 1.0], [2.0, 2.0], [-1.0, 1.0]]\n'
    again = load_sweep(_write(other, swapped))
    assert list(again.grid) == ["controllers.1.speed", "controllers.0.gains"]
    assert {r.run_id for r in again.runs()} == {r.run_id for r in runs}
    assert again.fingerprint == spec.fingerprint
    # another [set] is another base: other ids, another fingerprint
    longer = load_sweep(_write(other, CIRCLE.replace("duration = 2.0", "duration = 3.0")))
    assert longer.fingerprint != spec.fingerprint
    assert not {r.run_id for r in longer.runs()} & {r.run_id for r in runs}


def test_a_run_document_is_the_base_with_the_values_and_loads_from_toml(tmp_path: Path) -> None:
    spec = load_sweep(_write(tmp_path, CIRCLE))
    run = list(spec.runs())[3]  # gains [1, 1], speed 0.45, seed 4
    text = nonholo.Scenario.from_dict(spec.document(run)).to_toml()
    scenario = nonholo.Scenario.from_toml(text)
    doc = scenario.to_dict()
    assert doc["controllers"][0]["gains"] == [1.0, 1.0]
    assert doc["controllers"][1]["speed"] == 0.45
    assert (scenario.seed, scenario.duration, scenario.name) == (4, 2.0, "unicycle-circle")
    # the rest is the base's
    base = nonholo.load_scenario("unicycle-circle").to_dict()
    assert doc["reference"] == base["reference"] and doc["initial"] == base["initial"]


def test_paths_reach_defaults_the_file_left_out_and_seeds_default_to_the_base_seed() -> None:
    spec = parse_sweep({"base": "mpc-apf-circle", "grid": {"controllers.0.pid.kp": [2.0, 4]}})
    assert spec.n_runs == 2 and spec.seeds is None
    assert [r.seed for r in spec.runs()] == [None, None]
    assert spec.base["controllers"][0]["pid"]["kp"] == 4.0  # a default, not in the built-in's file
    assert parse_sweep({"base": "unicycle-circle", "seeds": {"start": 5, "count": 3}}).seeds == range(5, 8)


@pytest.mark.parametrize(
    ("data", "field"),
    [
        ({}, "base: required field is missing"),
        ({"base": "unicycle-circle", "base_file": "x.toml"}, "base: give either"),
        ({"base": "no-such-scenario"}, "base: unknown scenario 'no-such-scenario'"),
        ({"base": "formation-open"}, "base: 'formation-open' is a formation scenario"),
        ({"base_file": "missing.toml"}, "base_file: 'missing.toml' does not exist"),
        ({"base": "unicycle-circle", "grdi": {}}, "grdi: unknown field"),
        ({"base": "unicycle-circle", "grid": {"controllers.0.gains.k": [1]}}, 'grid."controllers.0.gains.k"'),
        ({"base": "unicycle-circle", "grid": {"controllers.5.gains": [[1, 1]]}}, "is not an index"),
        ({"base": "unicycle-circle", "grid": {"plant.vmax": [1.0]}}, "plant has no `vmax`"),
        ({"base": "unicycle-circle", "grid": {"dt.x": [1.0]}}, "dt is a float, not a table"),
        ({"base": "unicycle-circle", "grid": {"dt": ["fast"]}}, 'grid."dt"[0]: expected a float'),
        ({"base": "mpc-apf-circle", "grid": {"controllers.0.horizon": [5, 7.5]}}, "[1]: expected an integer"),
        ({"base": "unicycle-circle", "grid": {"controllers.0.gains": [2.0]}}, "expected a list like"),
        ({"base": "unicycle-circle", "set": {"duration": "long"}}, 'set."duration": expected a float'),
        ({"base": "unicycle-circle", "grid": {"dt": 0.01}}, 'grid."dt": expected a list of values'),
        ({"base": "unicycle-circle", "grid": {"dt": []}}, "at least one value"),
        ({"base": "unicycle-circle", "grid": {"seed": [1, 2]}}, "top-level `seeds`"),
        ({"base": "unicycle-circle", "set": {"dt": 0.02}, "grid": {"dt": [0.01]}}, "overlaps"),
        ({"base": "unicycle-circle", "grid": {"initial.states": [[]], "initial.states.0": [[]]}}, "overlaps"),
        (
            {"base": "unicycle-circle", "grid": {"dt": [0.01, 0.02, 0.01]}},
            'grid."dt"[2]: the value 0.01 is given',
        ),
        ({"base": "unicycle-circle", "grid": {"dt": [1, 1.0]}}, 'grid."dt"[1]: the value 1.0 is given twice'),
        ({"base": "unicycle-circle", "seeds": [1, 1]}, "seeds: seed 1 is given twice"),
        ({"base": "unicycle-circle", "seeds": [-1]}, "seeds[0]: must be between"),
        ({"base": "unicycle-circle", "seeds": "all"}, "seeds: expected a list"),
        ({"base": "unicycle-circle", "seeds": {"count": 0}}, "seeds.count: must be >= 1"),
        ({"base": "unicycle-circle", "seeds": {"start": 0}}, "seeds.count: required"),
        ({"base": "unicycle-circle", "max_runs": 0}, "max_runs: must be >= 1"),
    ],
)
def test_a_bad_sweep_file_is_a_spec_error_naming_the_field(
    data: dict[str, Any], field: str, tmp_path: Path
) -> None:
    with pytest.raises(SpecError) as info:
        parse_sweep(data, root=tmp_path)
    assert field in str(info.value)
    assert isinstance(info.value, ParameterError) and isinstance(info.value, nonholo.NonholoError)


def test_a_grid_over_the_run_limit_is_refused_unless_max_runs_is_raised() -> None:
    values = [0.05 + i / 1e4 for i in range(1000)]
    grid = {"controllers.0.lookahead": values, "controllers.1.speed": values}
    data: dict[str, Any] = {"base": "unicycle-circle", "grid": grid, "seeds": {"count": 2}}
    with pytest.raises(ParameterError, match=r"max_runs: the sweep has 2000000 runs .* max_runs = 1000000"):
        parse_sweep(data)
    assert parse_sweep({**data, "max_runs": 2_000_000}).n_runs == 2_000_000  # nothing enumerated
    with pytest.raises(SpecError, match="max_runs = 10"):
        parse_sweep({"base": "unicycle-circle", "seeds": {"count": 11}}, max_runs=10)


def test_a_base_file_is_relative_to_the_sweep_file_and_checked(tmp_path: Path) -> None:
    (tmp_path / "scenarios").mkdir()
    _write(tmp_path / "scenarios", RANDOM_STARTS, "random.toml")
    spec = load_sweep(_write(tmp_path, 'base_file = "scenarios/random.toml"\nseeds = [1, 2]\n'))
    assert spec.base_file == (tmp_path / "scenarios" / "random.toml").resolve()
    assert spec.base["initial"]["random"]["count"] == 2
    _write(tmp_path / "scenarios", RANDOM_STARTS.replace('kind = "circle"', 'kind = "squircle"'), "bad.toml")
    with pytest.raises(SpecError, match=r"base_file: the base scenario does not load: reference\.kind"):
        load_sweep(_write(tmp_path, 'base_file = "scenarios/bad.toml"\n'))
    with pytest.raises(SpecError, match="invalid TOML"):
        load_sweep(_write(tmp_path, 'base = "unicycle-circle"\n[grid\n'))
    with pytest.raises(SpecError, match="no such file"):
        load_sweep(tmp_path / "nope.toml")


# --- running ------------------------------------------------------------------------------


def test_a_failing_run_is_an_error_record_not_an_exception() -> None:
    spec = parse_sweep({"base": "unicycle-circle", "set": {"duration": 0.5}})
    record = execute(spec.base, ("id", {"controllers.0.gains": [-1.0, 1.0]}, 7))
    assert record == {
        "run_id": "id",
        "params": {"controllers.0.gains": [-1.0, 1.0]},
        "seed": 7,
        "error": "ParameterError: controllers[0].gains: must be > 0",
    }
    ok = execute(spec.base, ("id", {}, 7))
    assert [(r["controller"], r["robot"]) for r in ok["runs"]] == [
        (c, i) for c in ("FL", "PID") for i in range(3)
    ]


def test_a_small_sweep_on_the_process_pool(tmp_path: Path) -> None:
    out = tmp_path / "out"
    result = run_sweep(_write(tmp_path, CIRCLE), out, workers=2)
    assert (result.n_runs, result.executed, result.skipped, result.failed) == (12, 12, 0, 4)
    # one row per run × controller × robot, an error row per failed run
    assert len(result.table) == 8 * 2 * 3 + 4
    assert result.columns[:7] == [
        "controllers.0.gains",
        "controllers.1.speed",
        "seed",
        "run_id",
        "controller",
        "kind",
        "robot",
    ]
    assert result.columns[-1] == "error"
    for metric in ("rms_ex", "rms_ey", "settling_time", "max_v", "collisions", "min_clearance"):
        assert metric in result.columns
    first = result.table[0]
    assert (first["controllers.0.gains"], first["controllers.1.speed"]) == ("[1.0,1.0]", 0.3)
    assert first["seed"] == 3
    assert (first["controller"], first["kind"], first["robot"]) == ("FL", "feedback_linearization", 0)
    assert all(isinstance(first[m], float) for m in result.columns[7:-1])
    assert first["min_clearance"] == float("inf")  # no obstacles
    errors = [r for r in result.table if "error" in r]
    assert len(errors) == 4 and {r["controllers.0.gains"] for r in errors} == {"[-1.0,1.0]"}
    assert errors[0]["error"] == "ParameterError: controllers[0].gains: must be > 0"
    assert "controller" not in errors[0]
    # the two seeds label repeats: the base draws no random starts, so the metrics agree
    by_seed = {s: [r["rms_ex"] for r in result.table if r["seed"] == s and "error" not in r] for s in (3, 4)}
    assert by_seed[3] == by_seed[4]
    # the files: journal, CSV, Parquet
    assert len(_journal_lines(out)) == 12
    with (out / "results.csv").open(encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(result.table) and list(rows[0]) == result.columns
    assert float(rows[0]["rms_ex"]) == first["rms_ex"] and rows[0]["min_clearance"] == "inf"
    assert "results.csv" in result.summary() and "12 done, 0 skipped (resumed), 4 failed" in result.summary()
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    frame = pd.read_parquet(out / "results.parquet")
    assert list(frame.columns) == result.columns and len(frame) == len(result.table)
    assert frame["rms_ex"].iloc[0] == first["rms_ex"]
    assert result.to_pandas().shape == frame.shape


def test_seeds_draw_the_random_starts(tmp_path: Path) -> None:
    _write(tmp_path, RANDOM_STARTS, "random.toml")
    text = 'base_file = "random.toml"\nseeds = [1, 2]\n[grid]\n"controllers.0.gains" = [[2.0, 2.0]]\n'
    sweep = _write(tmp_path, text)
    result = run_sweep(sweep, tmp_path / "out", backend="serial")
    error = {s: [r["max_error"] for r in result.table if r["seed"] == s] for s in (1, 2)}
    assert len(error[1]) == 2 and error[1] != error[2]
    again = run_sweep(sweep, tmp_path / "again", backend="serial")
    assert _same(result, again)


@pytest.fixture(scope="module")
def cluster() -> Any:
    """A Dask cluster of two single-threaded worker processes on this machine."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
    ) as c:
        yield c


BIG = """
base = "unicycle-circle"
seeds = { start = 0, count = 10 }

[set]
duration = 2.0

[grid]
"controllers.0.gains" = [[1.0, 1.0], [1.5, 1.5], [2.0, 2.0], [3.0, 3.0], [0.0, 1.0]]
"controllers.1.speed" = [0.3, 0.4, 0.45, 0.5]
"""


def test_a_dask_local_cluster_gives_the_process_pool_table(tmp_path: Path, cluster: Any) -> None:
    sweep = _write(tmp_path, BIG)
    pool = run_sweep(sweep, tmp_path / "pool", workers=2)
    dask = run_sweep(sweep, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert pool.n_runs == dask.n_runs == 200
    assert pool.executed == dask.executed == 200 and pool.failed == dask.failed == 40
    assert len(pool.table) == 160 * 6 + 40
    assert _same(pool, dask)
    csv_pool = (tmp_path / "pool" / "results.csv").read_bytes()
    assert csv_pool == (tmp_path / "dask" / "results.csv").read_bytes()


@pytest.mark.filterwarnings("ignore:Port .* is already in use")
def test_scheduler_local_starts_a_cluster(tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    spec = parse_sweep({"base": "unicycle-circle", "set": {"duration": 0.5}, "seeds": [0, 1, 2]})
    result = run_sweep(spec, tmp_path / "out", scheduler="local", workers=1)
    assert result.executed == 3 and _same(result, run_sweep(spec, tmp_path / "serial", backend="serial"))


def test_the_dask_backend_names_the_extra_when_distributed_is_missing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)
    spec = parse_sweep({"base": "unicycle-circle", "set": {"duration": 0.5}})
    with pytest.raises(ImportError, match=r"nonholo\[distributed\]"):
        run_sweep(spec, tmp_path / "out", scheduler="tcp://127.0.0.1:1")


def test_tls_options_make_a_security_requiring_encryption(tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    files = {}
    for name in ("ca.pem", "cert.pem", "key.pem"):
        files[name] = tmp_path / name
        files[name].write_text("-----BEGIN CERTIFICATE-----\n", encoding="utf-8")
    ca, cert, key = (str(files[n]) for n in ("ca.pem", "cert.pem", "key.pem"))
    security = dask_security("tls://sched:8786", ca, cert, key)
    assert security.require_encryption is True
    assert (security.tls_ca_file, security.tls_client_cert, security.tls_client_key) == (ca, cert, key)
    assert dask_security("tcp://sched:8786") is None
    with pytest.raises(ParameterError, match="need a tls:// scheduler"):
        dask_security("tcp://sched:8786", ca, cert, key)
    with pytest.raises(ParameterError, match="tls_key: required"):
        dask_security("tls://sched:8786", ca, cert)
    with pytest.raises(ParameterError, match=r"tls_cert: .* is not a file"):
        dask_security("tls://sched:8786", ca, str(tmp_path / "none.pem"), key)


def test_a_pool_whose_workers_cannot_start_is_a_worker_error(tmp_path: Path) -> None:
    # a script read from stdin: `spawn` cannot import the parent's main module in the workers
    _write(tmp_path, CIRCLE)
    script = "from nonholo.sweep import run_sweep\nrun_sweep('sweep.toml', 'out', workers=1)\n"
    done = subprocess.run(
        [sys.executable, "-"], input=script.encode(), cwd=tmp_path, capture_output=True, timeout=300
    )
    assert done.returncode != 0
    assert b"WorkerError: a worker process of the sweep died" in done.stderr
    assert b'`if __name__ == "__main__":` guard' in done.stderr


# --- resuming -----------------------------------------------------------------------------

# NMPC runs of about a tenth of a second each: a subprocess is killed in the middle of them.
SLOW = """
base = "unicycle-nmpc-course"
seeds = { count = 12 }

[set]
duration = 4.0

[grid]
"controllers.0.horizon" = [10, 20]
"""


def test_a_killed_sweep_resumes_without_recomputing_its_journalled_runs(tmp_path: Path) -> None:
    sweep = _write(tmp_path, SLOW)
    out = tmp_path / "out"
    n_runs = load_sweep(sweep).n_runs
    command = [sys.executable, "-m", "nonholo", "sweep", str(sweep), "--out", str(out)]
    command += ["--workers", "1", "-q"]
    with (tmp_path / "stderr.txt").open("wb") as err:
        proc = subprocess.Popen(
            command, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=err, start_new_session=True
        )
        try:
            deadline = time.monotonic() + 300.0
            while len(_journal_lines(out)) < 3 and proc.poll() is None and time.monotonic() < deadline:
                time.sleep(0.02)
        finally:
            os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its pool workers
            proc.wait(timeout=60)
    before = _journal_lines(out)
    assert proc.returncode == -signal.SIGKILL, (tmp_path / "stderr.txt").read_text()
    assert 3 <= len(before) < n_runs

    resumed = run_sweep(sweep, out, workers=2)
    assert (resumed.skipped, resumed.executed) == (len(before), n_runs - len(before))
    after = _journal_lines(out)
    assert after[: len(before)] == before  # the journalled runs keep their original lines
    ids = [json.loads(line)["run_id"] for line in after]
    assert len(ids) == len(set(ids)) == n_runs
    assert set(ids) == {r.run_id for r in load_sweep(sweep).runs()}

    straight = run_sweep(sweep, tmp_path / "straight", workers=2)
    assert _same(resumed, straight)
    assert (out / "results.csv").read_bytes() == (tmp_path / "straight" / "results.csv").read_bytes()
    assert run_sweep(sweep, out, backend="serial").executed == 0  # all done: nothing to run


def test_a_torn_last_line_is_ignored_and_cut_off(tmp_path: Path) -> None:
    sweep = _write(tmp_path, CIRCLE)
    out = tmp_path / "out"
    whole = run_sweep(sweep, out, backend="serial")
    lines = _journal_lines(out)
    (out / JOURNAL).write_text("".join(lines[:9]) + lines[9][:25], encoding="utf-8")
    resumed = run_sweep(sweep, out, backend="serial")
    assert (resumed.skipped, resumed.executed) == (9, 3)
    assert _same(whole, resumed)
    after = _journal_lines(out)
    assert after[:9] == lines[:9] and len(after) == 12
    assert all(json.loads(line) for line in after)


def test_another_base_refuses_the_directory_unless_fresh(tmp_path: Path) -> None:
    out = tmp_path / "out"
    run_sweep(_write(tmp_path, CIRCLE), out, backend="serial")
    other = _write(tmp_path, CIRCLE.replace("duration = 2.0", "duration = 1.0"), "other.toml")
    with pytest.raises(ResumeError, match="holds another sweep"):
        run_sweep(other, out, backend="serial")
    assert len(_journal_lines(out)) == 12  # untouched
    fresh = run_sweep(other, out, backend="serial", fresh=True)
    assert (fresh.executed, fresh.skipped) == (12, 0) and len(_journal_lines(out)) == 12


def test_a_grown_grid_runs_only_the_new_points(tmp_path: Path) -> None:
    out = tmp_path / "out"
    run_sweep(_write(tmp_path, CIRCLE), out, backend="serial")
    grown = _write(tmp_path, CIRCLE.replace("[0.3, 0.45]", "[0.3, 0.45, 0.6]"), "grown.toml")
    result = run_sweep(grown, out, backend="serial")
    assert (result.n_runs, result.skipped, result.executed) == (18, 12, 6)
    assert _same(result, run_sweep(grown, tmp_path / "straight", backend="serial"))


# --- progress, plots, command line --------------------------------------------------------


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_is_a_bar_on_a_tty_and_plain_lines_elsewhere(tmp_path: Path) -> None:
    spec = parse_sweep({"base": "unicycle-circle", "set": {"duration": 0.2}, "seeds": {"count": 20}})
    lines = io.StringIO()
    run_sweep(spec, tmp_path / "a", backend="serial", quiet=False, progress=lines)
    assert lines.getvalue().splitlines()[-1] == "sweep: 20/20 runs (0 failed)"
    assert len(lines.getvalue().splitlines()) == 10
    quiet = io.StringIO()
    run_sweep(spec, tmp_path / "b", backend="serial", progress=quiet)
    assert quiet.getvalue() == ""
    pytest.importorskip("tqdm")
    bar = _Tty()
    run_sweep(spec, tmp_path / "c", backend="serial", quiet=False, progress=bar)
    assert "20/20" in bar.getvalue() and "sweep" in bar.getvalue()


def test_plots_one_png_per_swept_parameter(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    result = run_sweep(_write(tmp_path, CIRCLE), tmp_path / "out", backend="serial", plot=True)
    names = sorted(p.name for p in result.files["plots"])
    assert names == ["sweep_controllers.0.gains.png", "sweep_controllers.1.speed.png"]
    for path in result.files["plots"]:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sweep = _write(tmp_path, CIRCLE)
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "2", "-q"]) == 0
    printed = capsys.readouterr()
    assert printed.out.startswith("sweep: 12 runs: 12 done, 0 skipped (resumed), 4 failed; results: ")
    assert str(out / "results.csv") in printed.out and printed.err == ""
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "2", "-q"]) == 0
    assert "0 done, 12 skipped (resumed), 4 failed" in capsys.readouterr().out

    bad = _write(tmp_path, 'base = "unicycle-circle"\n[grid]\n"plant.vmax" = [1.0]\n', "bad.toml")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert err.startswith('nonholo: error: grid."plant.vmax": path `plant.vmax` does not exist')
    assert len(err.strip().splitlines()) == 1
    other = _write(tmp_path, 'base = "unicycle-lemniscate"\n', "other.toml")
    assert main(["sweep", str(other), "--out", str(out), "-q"]) == 2
    assert "holds another sweep" in capsys.readouterr().err
    assert main(["sweep", str(sweep), "--workers", "0"]) == 2
