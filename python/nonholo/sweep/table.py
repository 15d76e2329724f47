"""The tidy table of a sweep: one row per run × controller × robot (× agent).

Columns, in order: the swept paths (a list or table value as compact JSON text), ``seed``,
``run_id``, ``controller``, ``kind``, ``robot``, ``agent`` (only with several agents per
environment), the metrics (sorted by name; ``inf`` = never, e.g. a settling time) and ``error``
(only when a run failed: its one row carries the parameters, the seed, the id and the message).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

__all__ = ["KEY_COLUMNS", "columns_of", "rows_of"]

#: The columns between the parameters and the metrics.
KEY_COLUMNS = ("seed", "run_id", "controller", "kind", "robot", "agent")


def param_cell(value: Any) -> Any:
    """A parameter value as a table cell: numbers, strings and booleans as they are, lists and
    tables as compact JSON text."""
    if isinstance(value, (list, dict)):
        return json.dumps(value, separators=(",", ":"))
    return value


def rows_of(record: Mapping[str, Any], paths: Sequence[str], seed: int) -> list[dict[str, Any]]:
    """The table rows of one journal record (``seed``: the run's seed, the base's when the sweep
    gives none)."""
    head: dict[str, Any] = {p: param_cell(record["params"][p]) for p in paths}
    head["seed"] = seed
    head["run_id"] = record["run_id"]
    if "error" in record:
        return [{**head, "error": str(record["error"])}]
    rows = []
    for run in record.get("runs", []):
        row = dict(head)
        row.update({k: run[k] for k in ("controller", "kind", "robot", "agent") if k in run})
        row.update({k: float(v) if v is not None else float("nan") for k, v in run["metrics"].items()})
        rows.append(row)
    return rows


def columns_of(rows: Iterable[Mapping[str, Any]], paths: Sequence[str]) -> list[str]:
    """Every column of ``rows`` in table order (parameters, keys, sorted metrics, ``error``)."""
    seen: set[str] = set()
    for row in rows:
        seen.update(row)
    fixed = [*paths, *KEY_COLUMNS]
    metrics = sorted(c for c in seen if c not in fixed and c != "error")
    out = [c for c in fixed if c in seen or c in paths or c in ("seed", "run_id")]
    return out + metrics + (["error"] if "error" in seen else [])
