"""``run_sweep``: a sweep from its file to its table, resumable, on any backend."""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO, Union

from ..progress import Progress
from .runner import dask_security, iter_records
from .spec import Run, SweepSpec, load_sweep, parse_sweep
from .storage import JOURNAL, Journal, prepare_dir, write_table
from .table import columns_of, rows_of

__all__ = ["SweepResult", "run_sweep"]

SpecLike = Union[SweepSpec, str, "os.PathLike[str]", Mapping[str, Any]]


@dataclass
class SweepResult:
    """The outcome of :func:`run_sweep`.

    ``table`` is the tidy table (a list of dicts, one per run × controller × robot, in product
    order) and ``columns`` its column order; ``n_runs`` the runs of the sweep, ``executed`` those
    computed by this call, ``skipped`` those found in the journal (resumed), ``failed`` the runs
    with an ``error`` row; ``files`` the paths written (``journal``, ``csv``, ``parquet``,
    ``plots``).
    """

    table: list[dict[str, Any]]
    columns: list[str]
    n_runs: int
    executed: int
    skipped: int
    failed: int
    out_dir: Path
    files: dict[str, Any] = field(default_factory=dict)

    def to_pandas(self) -> Any:
        """The table as a ``pandas.DataFrame`` (columns in table order)."""
        import pandas as pd  # type: ignore[import-untyped, unused-ignore]

        return pd.DataFrame(self.table, columns=self.columns)

    def summary(self) -> str:
        """One line: runs done / skipped (resumed) / failed and the output paths."""
        outputs = [str(self.files[k]) for k in ("csv", "parquet") if self.files.get(k)]
        plots = self.files.get("plots") or []
        text = (
            f"sweep: {self.n_runs} runs: {self.executed} done, {self.skipped} skipped (resumed), "
            f"{self.failed} failed; results: {', '.join(outputs)}"
        )
        if plots:
            text += f"; {len(plots)} plot(s) in {self.out_dir}"
        return text


def _as_spec(spec_or_path: SpecLike, max_runs: int | None) -> SweepSpec:
    if isinstance(spec_or_path, SweepSpec):
        return spec_or_path
    if isinstance(spec_or_path, Mapping):
        return parse_sweep(spec_or_path, max_runs=max_runs)
    return load_sweep(spec_or_path, max_runs=max_runs)


def run_sweep(
    spec_or_path: SpecLike,
    out_dir: str | os.PathLike[str],
    *,
    backend: str = "process",
    scheduler: str | None = None,
    workers: int | None = None,
    quiet: bool = True,
    fresh: bool = False,
    plot: bool = False,
    plot_metrics: Sequence[str] | None = None,
    max_runs: int | None = None,
    tls_ca_file: str | None = None,
    tls_cert: str | None = None,
    tls_key: str | None = None,
    progress: TextIO | None = None,
) -> SweepResult:
    """Runs a sweep (a :class:`SweepSpec`, a sweep file's path, or its tables as a dict) into
    ``out_dir``: runs already in the directory's journal are not recomputed, every finished run is
    journalled at once, and the table (``results.csv``, ``results.parquet``) is written at the end.

    ``backend``: ``"process"`` (a local pool of ``workers`` processes, default ``os.cpu_count()``),
    ``"dask"`` (``scheduler``: an address such as ``tcp://host:8786`` or ``tls://…`` with the
    ``tls_*`` files, or ``"local"`` for a ``LocalCluster`` of ``workers`` processes) or
    ``"serial"`` (in this process). A ``scheduler`` implies ``"dask"``. ``fresh`` discards the
    directory's earlier sweep; ``plot`` writes the summary figures (:mod:`nonholo.sweep.plots`);
    ``quiet=False`` shows progress on ``progress`` (default stderr). Raises ``SpecError`` for a bad
    sweep file and ``ResumeError`` for a directory of another sweep, before any run.
    """
    spec = _as_spec(spec_or_path, max_runs)
    if scheduler is not None:
        backend = "dask"
    security = dask_security(scheduler, tls_ca_file, tls_cert, tls_key)
    out = Path(out_dir)
    info = {
        "base": spec.base_name or (str(spec.base_file) if spec.base_file else None),
        "sweep_file": str(spec.path) if spec.path else None,
        "grid": list(spec.grid),
        "n_runs": spec.n_runs,
    }
    prepare_dir(out, spec.fingerprint, info, fresh=fresh)
    journal = Journal(out / JOURNAL)
    records = journal.load()
    wanted = {run.run_id for run in spec.runs()}
    skipped = len(wanted & records.keys())
    todo: Iterator[Run] = (run for run in spec.runs() if run.run_id not in records)
    tasks = ((run.run_id, run.params, run.seed) for run in todo)
    bar = Progress(spec.n_runs, desc="sweep", unit="run", quiet=quiet, stream=progress, initial=skipped)
    executed = 0
    try:
        if skipped < spec.n_runs:
            with journal:
                for record in iter_records(
                    spec.base, tasks, backend=backend, workers=workers, scheduler=scheduler, security=security
                ):
                    records.setdefault(record["run_id"], journal.append(record))
                    executed += 1
                    bar.update(failed="error" in record)
    finally:
        bar.close()

    paths = list(spec.grid)
    table: list[dict[str, Any]] = []
    failed = 0
    for run in spec.runs():
        record = records[run.run_id]
        failed += "error" in record
        table.extend(rows_of(record, paths, spec.base_seed if run.seed is None else run.seed))
    columns = columns_of(table, paths)
    written = write_table(table, columns, out)
    files: dict[str, Any] = {"journal": out / JOURNAL, "csv": written[0]}
    files["parquet"] = written[1] if len(written) > 1 else None
    if plot:
        from .plots import save_sweep_plots

        files["plots"] = save_sweep_plots(table, paths, out, plot_metrics)
    return SweepResult(table, columns, spec.n_runs, executed, skipped, failed, out, files)
