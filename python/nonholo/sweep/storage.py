"""A sweep's output directory: the journal of finished runs, the fingerprint, the results table.

``DIR/sweep.json`` holds the sweep's fingerprint (the base scenario and ``[set]``); a sweep of
another fingerprint refuses the directory unless ``fresh``. ``DIR/runs.jsonl`` is the journal:
one JSON record per finished run (:mod:`nonholo.sweep.runner`), written and flushed as each run
finishes and fsynced right after by a background thread (one fsync per burst of runs), so a
killed sweep loses only the runs in flight; a torn last line (the process died while writing it)
is ignored and cut off before the next append. ``DIR/results.csv`` (and
``DIR/results.parquet`` when pyarrow is importable) is the tidy table, rewritten at the end.
"""

from __future__ import annotations

import csv
import json
import math
import os
import threading
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from ..errors import NonholoError

__all__ = ["JOURNAL", "MANIFEST", "Journal", "ResumeError", "prepare_dir", "write_table"]

JOURNAL = "runs.jsonl"
MANIFEST = "sweep.json"
CSV = "results.csv"
PARQUET = "results.parquet"
PLOT_PREFIX = "sweep_"


class ResumeError(NonholoError, RuntimeError):
    """The output directory holds the journal of another sweep (another base scenario or
    ``[set]``): resuming into it would mix two experiments. Use ``fresh`` or another directory."""


def prepare_dir(out_dir: Path, fingerprint: str, info: Mapping[str, Any], *, fresh: bool) -> None:
    """Makes ``out_dir`` ready for the sweep of ``fingerprint``: with ``fresh`` the sweep's own
    files are removed first (nothing else); a directory of another fingerprint is refused
    (:class:`ResumeError`); then ``sweep.json`` is written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    manifest = out_dir / MANIFEST
    if fresh:
        for name in (JOURNAL, MANIFEST, CSV, PARQUET):
            (out_dir / name).unlink(missing_ok=True)
        for png in out_dir.glob(f"{PLOT_PREFIX}*.png"):
            png.unlink()
    if manifest.exists():
        try:
            old = json.loads(manifest.read_text(encoding="utf-8")).get("fingerprint")
        except (OSError, ValueError, AttributeError):
            old = None
        if old != fingerprint:
            raise ResumeError(
                f"--out {str(out_dir)!r}: the directory holds another sweep (fingerprint {old}, this "
                f"sweep {fingerprint}: another base scenario or [set]); use --fresh to start over "
                "or another directory"
            )
    elif (out_dir / JOURNAL).exists() and (out_dir / JOURNAL).stat().st_size > 0:
        raise ResumeError(
            f"--out {str(out_dir)!r}: the directory has a journal but no {MANIFEST}; use --fresh "
            "to start over or another directory"
        )
    _write_atomic(manifest, json.dumps({"fingerprint": fingerprint, **info}, indent=1) + "\n")


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


class Journal:
    """The append-only record of finished runs (``runs.jsonl``), one JSON object per line."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._file: IO[str] | None = None
        self._dirty = threading.Event()
        self._stop = False
        self._syncer: threading.Thread | None = None

    def load(self) -> dict[str, dict[str, Any]]:
        """The records by run id (the first record of an id wins; torn or foreign lines are
        skipped)."""
        records: dict[str, dict[str, Any]] = {}
        if not self.path.exists():
            return records
        with self.path.open("r", encoding="utf-8", errors="replace") as f:
            for line in f:
                if not line.endswith("\n"):
                    break  # torn last line: the process died while writing it
                try:
                    record = json.loads(line)
                except ValueError:
                    continue
                if isinstance(record, dict) and isinstance(record.get("run_id"), str):
                    records.setdefault(record["run_id"], record)
        return records

    def __enter__(self) -> Journal:
        self._cut_torn_tail()
        self._file = self.path.open("a", encoding="utf-8")
        self._dirty = threading.Event()
        self._stop = False
        self._syncer = threading.Thread(target=self._sync_loop, name="nonholo-sweep-fsync", daemon=True)
        self._syncer.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._file is None:
            return
        self._stop = True
        self._dirty.set()
        if self._syncer is not None:
            self._syncer.join()
        os.fsync(self._file.fileno())
        self._file.close()
        self._file = None

    def _sync_loop(self) -> None:
        """fsyncs the file whenever lines were written since the last fsync (a burst of finished
        runs costs one fsync, and the sweep never waits for the disk)."""
        assert self._file is not None
        fd = self._file.fileno()
        while True:
            self._dirty.wait()
            self._dirty.clear()
            if self._stop:
                return
            os.fsync(fd)

    def _cut_torn_tail(self) -> None:
        """Truncates the file after its last newline, so the next line starts on its own."""
        if not self.path.exists():
            return
        with self.path.open("rb+") as f:
            size = f.seek(0, os.SEEK_END)
            end = size
            while end > 0:
                step = min(4096, end)
                f.seek(end - step)
                chunk = f.read(step)
                at = chunk.rfind(b"\n")
                if at >= 0:
                    end = end - step + at + 1
                    break
                end -= step
            if end != size:
                f.truncate(end)

    def append(self, record: Mapping[str, Any]) -> dict[str, Any]:
        """Writes ``record`` as one line and flushes it (a killed process loses nothing written),
        then has the background thread fsync it (an OS crash loses at most the lines of the last
        fsync in progress); returns the record as read back from JSON (the form every table is
        built from, so a resumed sweep's table is the same bits)."""
        assert self._file is not None, "the journal is not open"
        line = json.dumps(record, separators=(",", ":"))
        self._file.write(line + "\n")
        self._file.flush()
        self._dirty.set()
        parsed: dict[str, Any] = json.loads(line)
        return parsed


def _cell(value: Any) -> Any:
    """A CSV cell: floats in ``repr`` form (``inf``, ``nan`` spelt so), ``None`` empty."""
    if value is None:
        return ""
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return value


def write_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str], out_dir: Path) -> list[Path]:
    """Writes ``results.csv`` (and ``results.parquet`` when pyarrow is importable); returns the
    paths written. A column a row lacks is empty (CSV) or null (Parquet)."""
    path = out_dir / CSV
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", encoding="utf-8", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row.get(c)) for c in columns])
    os.replace(tmp, path)
    written = [path]
    parquet = _write_parquet(rows, columns, out_dir / PARQUET)
    if parquet is not None:
        written.append(parquet)
    return written


def _write_parquet(rows: Iterable[Mapping[str, Any]], columns: Sequence[str], path: Path) -> Path | None:
    try:
        import pyarrow as pa  # type: ignore[import-untyped, unused-ignore]
        import pyarrow.parquet as pq  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        return None
    rows = list(rows)
    table = pa.table({c: pa.array([row.get(c) for row in rows]) for c in columns})
    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)
    return path
