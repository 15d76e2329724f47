"""Soak test: a million steps through each long-running entry point, watching the process's RSS.

Three workloads, each of ``--steps`` simulation steps (10⁶ by default), RSS sampled every tenth:

- ``step loop``: ``BatchSim.step`` called once per step on a small batch (``--envs`` robots,
  FL + APF plant among two discs, zero-order hold, dt = 0.01 s; a reset every 10⁴ steps), so
  every call crosses the FFI with its arrays and info dict;
- ``rollouts``: ``BatchSim.rollout(1000)`` repeated (the same batch, a new ``Trajectory`` of
  arrays per call, dropped), the NMPC (RTI) on the benchmark course for ``--nmpc`` environments
  alternating with FL + APF, so a solver's per-step memory is exercised too;
- ``formations``: ``simulate_formation`` of one 3-robot FLC formation repeated (1000 steps per
  call, ``record="full"``: a new dict of arrays per call).

RSS comes from ``/proc/self/status`` (``VmRSS``; ``resource.getrusage``'s peak elsewhere). Per
workload the script prints the RSS at the start, after the warm-up (the first tenth), at the
end, the maximum, the least-squares slope per 10⁵ steps after the warm-up, the wall time, and a
verdict line: ``flat`` when the RSS grew by less than ``--tolerance`` MB (default 4) from the
warm-up to the end and to the maximum, else ``GROWS``. Never asserts on time; exits 1 when a
workload grows.

    python benches/soak.py [--quick] [--steps 1000000] [--envs 4] [--nmpc 2] [--tolerance 4] [--plot soak.png]
"""

from __future__ import annotations

import argparse
import gc
import resource
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

import nonholo

SAMPLES = 10  # RSS samples per workload after the start (one per tenth)


def rss_mb() -> float:
    """Resident set size of this process [MB]."""
    status = Path("/proc/self/status")
    if status.exists():
        for line in status.read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    # Peak RSS (kB on Linux, bytes on macOS): an upper bound that cannot shrink.
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024.0 * 1024.0 if sys.platform == "darwin" else 1024.0)


def step_loop(steps: int, envs: int) -> Iterator[int]:
    """``BatchSim.step`` once per step; yields the steps done so far after each chunk."""
    m = nonholo.Unicycle(-1.0, 1.0, 2.0)
    rng = np.random.default_rng(1)
    b = nonholo.BatchSim(
        m,
        nonholo.FlApf(m),
        nonholo.Circle(2.0, 0.3),
        np.column_stack([rng.uniform(-2, 2, (envs, 2)), rng.uniform(-np.pi, np.pi, envs)]),
        obstacles=[nonholo.Obstacle.circle(0.3, (2.0, 0.4)), nonholo.Obstacle.circle(0.25, (-1.0, 1.8))],
        robot_radius=0.15,
        parallel=False,
    )
    actions = np.tile([0.3, 0.2], (envs, 1))
    done = 0
    while done < steps:
        chunk = min(10_000, steps - done)
        b.reset()
        for _ in range(chunk):
            b.step(actions)
        done += chunk
        yield done


def rollouts(steps: int, envs: int, nmpc_envs: int) -> Iterator[int]:
    """``BatchSim.rollout(1000)`` repeated, NMPC and FL + APF alternating."""
    course = nonholo.load_scenario("unicycle-nmpc-course")
    systems = dict(course.systems())
    base = np.asarray(course.starts, dtype=float)[0]
    nmpc = systems["NMPC-RTI"].batch(np.repeat(base[None], nmpc_envs, axis=0), parallel=False)
    fl = systems["FL-APF"].batch(np.repeat(base[None], envs, axis=0), parallel=False)
    done, per = 0, 1000
    while done < steps:
        chunk = min(per, steps - done)
        for b in (nmpc, fl):
            b.reset()
        # Half the chunk each, so the step count is the same whatever the mix.
        nmpc.rollout(chunk // 2, stride=10)
        fl.rollout(chunk - chunk // 2)
        done += chunk
        yield done


def formations(steps: int) -> Iterator[int]:
    """``simulate_formation`` of one formation, 1000 steps per call, full record."""
    f = nonholo.Formation("flc")
    done, per = 0, 1000
    while done < steps:
        chunk = min(per, steps - done)
        res = nonholo.simulate_formation(f, steps=chunk, record="full")
        del res
        done += chunk
        yield done


def soak(
    name: str, steps: int, work: Callable[[], Iterator[int]], tolerance: float
) -> tuple[bool, list[tuple[int, float]]]:
    gc.collect()
    t0 = time.perf_counter()
    curve = [(0, rss_mb())]
    every = max(steps // SAMPLES, 1)
    next_at = every
    for done in work():
        if done >= next_at or done == steps:
            gc.collect()
            curve.append((done, rss_mb()))
            next_at += every
    took = time.perf_counter() - t0
    start, warm = curve[0][1], curve[1][1]
    end, peak = curve[-1][1], max(r for _, r in curve)
    after = curve[1:]
    if len(after) >= 2:
        xs = np.array([s for s, _ in after], dtype=float)
        ys = np.array([r for _, r in after])
        slope = float(np.polyfit(xs, ys, 1)[0]) * 1e5
    else:
        slope = 0.0
    flat = end - warm < tolerance and peak - warm < tolerance
    print(f"{name}: {steps:,} steps in {took:.1f} s ({steps / took / 1e3:.1f} k steps/s)")
    print("  RSS MB  " + "  ".join(f"{r:.1f}" for _, r in curve))
    print(
        f"  start {start:.1f}  after warm-up {warm:.1f}  end {end:.1f}  max {peak:.1f}  "
        f"growth after warm-up {end - warm:+.2f} MB  slope {slope:+.3f} MB per 1e5 steps"
    )
    print(f"  verdict: {'flat' if flat else 'GROWS'} (tolerance {tolerance:g} MB)")
    return flat, curve


def plot(curves: dict[str, list[tuple[int, float]]], path: str) -> None:
    """The soak figure: resident memory against steps, one line per workload."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for name, curve in curves.items():
        ax.plot([s for s, _ in curve], [r for _, r in curve], marker="o", ms=3, label=name)
    ax.set_xlabel("steps")
    ax.set_ylabel("RSS [MB]")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("soak: resident memory over the run (flat after warm-up)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"figure: {path}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="10^5 steps per workload")
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--envs", type=int, default=4, help="environments of the step loop and FL + APF")
    ap.add_argument("--nmpc", type=int, default=2, help="NMPC environments of the rollouts")
    ap.add_argument("--tolerance", type=float, default=4.0, help="MB of growth still called flat")
    ap.add_argument("--plot", metavar="PNG", help="write the soak figure (RSS against steps) there")
    args = ap.parse_args()
    steps = 100_000 if args.quick else args.steps
    print(
        f"nonholo {nonholo.__version__}: soak of {steps:,} steps per workload, RSS every {steps // SAMPLES:,}"
    )
    workloads: dict[str, Callable[[], Iterator[int]]] = {
        "step loop (BatchSim.step)": lambda: step_loop(steps, args.envs),
        "rollouts (BatchSim.rollout, NMPC + FL-APF)": lambda: rollouts(steps, args.envs, args.nmpc),
        "formations (simulate_formation)": lambda: formations(steps),
    }
    results = {name: soak(name, steps, work, args.tolerance) for name, work in workloads.items()}
    ok = [flat for flat, _ in results.values()]
    if args.plot:
        plot({name: curve for name, (_, curve) in results.items()}, args.plot)
    print(f"overall: {'flat' if all(ok) else 'GROWS'}")
    sys.exit(0 if all(ok) else 1)


if __name__ == "__main__":
    main()
