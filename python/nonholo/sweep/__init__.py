"""Parameter and seed sweeps of a scenario, on this machine or on a Dask cluster.

A sweep file (TOML, ``docs/sweeps.md``) names a base scenario, values set on every run, a grid
of dotted paths into the scenario document with their values, and seeds; its runs are the
Cartesian product grid × seeds. :func:`run_sweep` runs them on a local process pool, a Dask
cluster or in-process, journals every finished run (a rerun resumes where a killed one stopped)
and returns the tidy table, one row per run × controller × robot.

>>> from nonholo.sweep import parse_sweep
>>> spec = parse_sweep({"base": "unicycle-circle", "grid": {"controllers.1.speed": [0.3, 0.45]},
...                     "seeds": {"count": 3}})
>>> spec.n_runs
6

Modules: :mod:`~nonholo.sweep.spec` (the file, paths, run ids), :mod:`~nonholo.sweep.runner`
(workers and backends), :mod:`~nonholo.sweep.storage` (journal, fingerprint, results files),
:mod:`~nonholo.sweep.table` (rows and columns), :mod:`~nonholo.sweep.plots` (summary figures),
:mod:`~nonholo.sweep.core` (:func:`run_sweep`), :mod:`~nonholo.sweep.cli` (``nonholo sweep``).
"""

from __future__ import annotations

from .cli import add_sweep_parser
from .core import SweepResult, run_sweep
from .runner import BACKENDS, WorkerError
from .spec import DEFAULT_MAX_RUNS, Run, SpecError, SweepSpec, load_sweep, parse_sweep
from .storage import ResumeError

__all__ = [
    "BACKENDS",
    "DEFAULT_MAX_RUNS",
    "ResumeError",
    "Run",
    "SpecError",
    "SweepResult",
    "SweepSpec",
    "WorkerError",
    "add_sweep_parser",
    "load_sweep",
    "parse_sweep",
    "run_sweep",
]
