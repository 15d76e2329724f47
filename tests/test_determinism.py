"""Determinism and concurrency of batch rollouts (issue 13, "reliability"; ARCHITECTURE
"Determinism"): a fleet, formation batches (wheeled and spherical), spherical batches, obstacle
scenarios (lane kernels and scalar steps, stateless and solver-based controllers) give
bit-identical arrays across runs, parallel or serial, across rayon thread counts (child
processes with ``RAYON_NUM_THREADS`` = 1 and 2) and across batch sizes (a batch of N equals N
single runs; a slice of a larger batch equals the smaller batch). Python threads running rollouts
concurrently get the serial results and overlap (the GIL is released)."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import nonholo
from conftest import assert_releases_the_gil
from nonholo import Obstacle, SphericalRobot, TaylorPredictive, TorqueCascade, Unicycle
from nonholo._native import simulate_formation as native_formation

HERE = Path(__file__).resolve().parent
Arrays = dict[str, np.ndarray]


def _jitter(base: np.ndarray, n: int, seed: int, scale: float = 0.05) -> np.ndarray:
    """``n`` starts: ``base`` plus seeded noise, row 0 exactly ``base``; the rows of ``n`` are a
    prefix of the rows of any larger ``n`` (one generator, filled row by row)."""
    rng = np.random.default_rng(seed)
    out = np.empty((n, *base.shape))
    for e in range(n):
        out[e] = base + rng.normal(0.0, scale, base.shape)
    out[0] = base
    return out


def _trajectory_arrays(tr: Any) -> Arrays:
    out = {"x": tr.x, "u": tr.u, "status": tr.status, "mode": tr.mode, "err": tr.err}
    if tr.contacts is not None:
        out["clearance"] = np.asarray(tr.contacts["clearance"])
        out["collisions"] = np.asarray(tr.contacts["collisions"])
    if tr.robot_contacts is not None:
        out["robot_clearance"] = np.asarray(tr.robot_contacts["clearance"])
    return out


def _scenario_system(name: str, label: str) -> tuple[Any, np.ndarray]:
    sc = nonholo.load_scenario(name)
    system = dict(sc.systems())[label]
    starts = np.asarray(sc.starts, dtype=float)
    if sc.n_agents > 1:
        starts = starts.reshape(len(starts), sc.n_agents, -1)
    return system, starts[0]


class Case:
    """A batch rollout: ``base`` (one start) and ``run(starts, parallel) -> arrays``."""

    def __init__(self, base: np.ndarray, run: Callable[[np.ndarray, bool], Arrays], scale: float = 0.05):
        self.base, self.run_starts, self.scale = base, run, scale

    def starts(self, n: int, seed: int = 7) -> np.ndarray:
        return _jitter(self.base, n, seed, self.scale)

    def run(self, n: int, seed: int = 7, parallel: bool = True) -> Arrays:
        return self.run_starts(self.starts(n, seed), parallel)


def _system_case(name: str, label: str, steps: int) -> Case:
    system, base = _scenario_system(name, label)
    return Case(
        base, lambda x0, parallel: _trajectory_arrays(system.simulate(x0, steps=steps, parallel=parallel))
    )


def _fl_apf_lanes(x0: np.ndarray, parallel: bool) -> Arrays:
    """FL + APF among static circles: the registry's lane kernel."""
    m = Unicycle(-1.0, 1.0, 2.0)
    field = [Obstacle.circle(0.3, (2.0, 0.4)), Obstacle.circle(0.25, (-1.0, 1.8))]
    b = nonholo.BatchSim(
        m,
        nonholo.FlApf(m),
        nonholo.Circle(2.0, 0.3),
        x0,
        obstacles=field,
        robot_radius=0.15,
        parallel=parallel,
    )
    assert b.uses_lanes
    return _trajectory_arrays(b.rollout(300))


def _spherical_lanes(x0: np.ndarray, parallel: bool) -> Arrays:
    """Model O's torque plant under the Taylor cascade, no obstacles: the spherical lane kernel."""
    law = TorqueCascade(TaylorPredictive(SphericalRobot(inputs="velocity")))
    b = nonholo.BatchSim(
        SphericalRobot(), law, nonholo.Spiral(1.0, 0.15, 0.2), x0, dt=0.005, parallel=parallel
    )
    assert b.uses_lanes
    return _trajectory_arrays(b.rollout(300))


def _formation_case(spherical: bool) -> Case:
    if spherical:
        _, f = nonholo.load_formation_scenario("formation-spherical").variants()[0]
    else:
        f = nonholo.Formation("flc")

    def run(starts: np.ndarray, parallel: bool) -> Arrays:
        out = native_formation(f, steps=300, starts=starts, parallel=parallel)
        return {k: v for k, v in out.items() if isinstance(v, np.ndarray) and k != "t"}

    return Case(np.asarray(f.starts, dtype=float), run)


Z0 = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
CASES: dict[str, Case] = {
    "fleet": _system_case("unicycle-fleet-circle", "FL+APF", 200),
    "obstacles_moving": _system_case("unicycle-obstacles", "FL", 300),
    "spherical_moving": _system_case("spherical-spiral-moving", "MPC", 200),
    "nmpc_course": _system_case("unicycle-nmpc-course", "NMPC-RTI", 40),
    "mpc_apf": _system_case("mpc-apf-circle", "MPC+APF", 150),
    "fl_apf_lanes": Case(np.array([2.0, -0.5, 1.5]), _fl_apf_lanes, 0.3),
    "spherical_lanes": Case(Z0, _spherical_lanes),
    "formation": _formation_case(False),
    "formation_spherical": _formation_case(True),
}
N = 5  # environments of the compared batches (lanes: a full register and a tail)


def assert_identical(a: Arrays, b: Arrays, what: str) -> None:
    assert a.keys() == b.keys(), what
    for k in a:
        assert a[k].dtype == b[k].dtype and a[k].shape == b[k].shape, f"{what}: {k}"
        # Bit for bit (array_equal would take -0.0 for 0.0 and, with equal_nan, hide NaNs).
        assert a[k].tobytes() == b[k].tobytes(), f"{what}: `{k}` differs"


def env_slice(a: Arrays, envs: slice) -> Arrays:
    """The environments ``envs`` of every array (axis 1, after time; axis 0 of the per-env
    summaries ``collisions`` and the formations' convoy ``windows``)."""
    out = {}
    for k, v in a.items():
        axis = 0 if k in ("collisions", "windows") else 1
        idx: list[Any] = [slice(None)] * v.ndim
        idx[axis] = envs
        out[k] = np.ascontiguousarray(v[tuple(idx)])
    return out


def run_all(n: int = N) -> Arrays:
    return {f"{case}/{k}": v for case, c in CASES.items() for k, v in c.run(n).items()}


def save_all(path: str) -> None:
    """What a child process writes: every case's arrays in one ``.npz``."""
    np.savez(path, **run_all())


def test_the_cases_record_something() -> None:
    for case, c in CASES.items():
        out = c.run(2)
        assert out and all(v.size for v in out.values()), case
        if "status" in out:
            assert np.all(out["status"] != 5), f"{case}: halted"


@pytest.mark.parametrize("case", sorted(CASES))
def test_repeated_parallel_and_serial_runs_are_bit_identical(case: str) -> None:
    c = CASES[case]
    first = c.run(N)
    assert_identical(first, c.run(N), f"{case}: second run")
    assert_identical(first, c.run(N, parallel=False), f"{case}: serial")


@pytest.mark.parametrize("case", sorted(CASES))
def test_batch_equals_single_runs_and_slices_of_larger_batches(case: str) -> None:
    c = CASES[case]
    batch = c.run(N)
    larger = c.run(2 * N + 3)
    assert_identical(env_slice(larger, slice(0, N)), batch, f"{case}: slice of a larger batch")
    starts = c.starts(N)
    for e in range(N):
        single = c.run_starts(starts[e : e + 1], True)
        assert_identical(env_slice(batch, slice(e, e + 1)), single, f"{case}: env {e} vs its single run")


def _child(threads: int, path: Path) -> None:
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    code = (
        f"import sys; sys.path.insert(0, {str(HERE)!r}); "
        "import test_determinism as t; t.save_all(sys.argv[1])"
    )
    subprocess.run([sys.executable, "-c", code, str(path)], check=True, env=env, cwd=path.parent, timeout=300)


def test_thread_counts_give_bit_identical_results(tmp_path: Path) -> None:
    one, two = tmp_path / "one.npz", tmp_path / "two.npz"
    _child(1, one)
    _child(2, two)
    here = run_all()
    with np.load(one) as a, np.load(two) as b:
        assert set(a.files) == set(b.files) == set(here)
        for k in a.files:
            assert a[k].tobytes() == b[k].tobytes(), f"{k}: RAYON_NUM_THREADS=1 vs 2"
            assert a[k].tobytes() == here[k].tobytes(), f"{k}: child vs this process"


# ---- concurrency ----

CONCURRENT = ["fleet", "fl_apf_lanes", "nmpc_course", "formation", "spherical_lanes"]


def test_threads_running_rollouts_concurrently_get_the_serial_results() -> None:
    serial = {case: CASES[case].run(N, 11) for case in CONCURRENT}
    results: dict[tuple[str, int], Arrays] = {}
    errors: list[BaseException] = []
    barrier = threading.Barrier(2 * len(CONCURRENT))

    def work(case: str, copy: int) -> None:
        try:
            barrier.wait(timeout=60)
            results[(case, copy)] = CASES[case].run(N, 11, parallel=copy % 2 == 0)
        except BaseException as e:
            errors.append(e)

    threads = [threading.Thread(target=work, args=(c, i)) for c in CONCURRENT for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    assert not errors, errors
    for (case, copy), out in results.items():
        assert_identical(out, serial[case], f"{case} (thread {copy}) vs serial")
    assert len(results) == 2 * len(CONCURRENT)


def test_one_batch_sim_shared_by_threads_stays_consistent() -> None:
    """Rollouts of one BatchSim from several threads are serialised by the object, never torn:
    every recorded segment is one that a serial run also produces."""
    m = Unicycle()
    b = nonholo.BatchSim(m, nonholo.FeedbackLinearization(m), nonholo.Circle(2.0, 0.3), np.zeros((64, 3)))
    errors: list[BaseException] = []

    def work() -> None:
        try:
            for _ in range(5):
                b.rollout(50)
        except BaseException as e:
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    # A borrow conflict is a clean RuntimeError (pyo3's "Already borrowed"), never a crash.
    assert all(isinstance(e, RuntimeError) for e in errors), errors
    ref = nonholo.BatchSim(m, nonholo.FeedbackLinearization(m), nonholo.Circle(2.0, 0.3), np.zeros((64, 3)))
    done = round(b.time / b.dt)
    assert done % 50 == 0 and done >= 50
    np.testing.assert_array_equal(ref.rollout(done).x[-1], b.states)


def test_formation_batches_release_the_gil() -> None:
    f = nonholo.Formation("flc")

    def run(n: int) -> None:
        native_formation(
            f, steps=400, starts=_jitter(np.asarray(f.starts, dtype=float), n, 3), record="final"
        )

    assert_releases_the_gil(run, (200, 800, 3200, 12800))


@pytest.mark.parametrize("parallel", [True, False])
def test_solver_rollouts_release_the_gil(parallel: bool) -> None:
    system, base = _scenario_system("unicycle-nmpc-course", "NMPC-RTI")

    def run(n: int) -> None:
        system.simulate(_jitter(base, n, 3), steps=20, stride=20, parallel=parallel)

    assert_releases_the_gil(run, (4, 16, 64, 256))


def test_step_loop_releases_the_gil() -> None:
    """One step of a large batch (built beforehand) runs with the GIL released."""
    m = Unicycle()
    sims = []
    for n in (100_000, 400_000, 1_600_000):
        b = nonholo.BatchSim(
            m,
            nonholo.FeedbackLinearization(m),
            nonholo.Circle(2.0, 0.3),
            np.zeros((n, 3)),
            obstacles=[Obstacle.circle(0.3, (5.0, 5.0))],
            robot_radius=0.1,
        )
        sims.append((b, np.full((n, 2), 0.1)))
    assert_releases_the_gil(lambda bu: bu[0].step(bu[1]), sims)
