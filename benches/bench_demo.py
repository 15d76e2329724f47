"""The demo with every figure and animation against ``nonholo demo --no-plots``, same run.

Runs both commands (each in a fresh process, into temporary directories, ``--repeats`` times,
interleaved) and prints the wall times, their ratio (target: the full demo within 8x of the
demo without figures) and the demo's own split of its time (figures and animations vs the
rest, from its last output line). Never asserts on time.

    python benches/bench_demo.py [--repeats 1] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run(extra: list[str], only: list[str]) -> tuple[float, str]:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "nonholo", "demo", "--out", str(Path(tmp) / "report"), "-q", *extra]
        for name in only:
            cmd += ["--only", name]
        t0 = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, check=True)
        return time.perf_counter() - t0, done.stdout.strip().splitlines()[-1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--only", action="append", default=[], help="built-in scenario (repeatable)")
    args = ap.parse_args()
    bare, full, split = [], [], ""
    for _ in range(args.repeats):
        bare.append(run(["--no-plots"], args.only)[0])
        t, split = run([], args.only)
        full.append(t)
    b, f = statistics.median(bare), statistics.median(full)
    print(f"nonholo demo --no-plots  median {b:7.1f} s  (runs: {', '.join(f'{x:.1f}' for x in bare)})")
    print(f"nonholo demo             median {f:7.1f} s  (runs: {', '.join(f'{x:.1f}' for x in full)})")
    print(f"ratio {f / b:.1f}x (target <= 8x)")
    print(f"the full demo's own split: {split}")


if __name__ == "__main__":
    main()
