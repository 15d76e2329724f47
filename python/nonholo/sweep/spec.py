"""Sweep files: parsing, the dotted paths into a scenario document, and the runs of a sweep.

A sweep file names a base scenario (``base`` or ``base_file``), optional values applied to every
run (``[set]``), the swept values (``[grid]``) and the seeds; its runs are the Cartesian product
grid × seeds (``docs/sweeps.md``). Paths address the base scenario's canonical document
(:meth:`nonholo.Scenario.to_dict`, what :meth:`nonholo.Scenario.to_toml` writes: every default
filled in), so ``"controllers.0.pid.kp"`` exists even where the file left it out. Every problem
of the file is a :class:`SpecError` naming the field, raised before anything runs.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Union

from ..errors import NonholoError, ParameterError

__all__ = ["DEFAULT_MAX_RUNS", "Run", "SpecError", "SweepSpec", "load_sweep", "parse_sweep"]

#: The largest number of runs a sweep may have unless its file raises ``max_runs``.
DEFAULT_MAX_RUNS = 1_000_000

_FIELDS = ("base", "base_file", "description", "seeds", "max_runs", "set", "grid")
_SEED_MAX = 2**64 - 1

Segment = Union[str, int]


class SpecError(ParameterError):
    """A problem of a sweep file (a missing base, a path not in the base scenario, a value of the
    wrong type, too many runs); the message starts with the field."""


@dataclass(frozen=True)
class Run:
    """One run of a sweep: its position in the product, its stable id, the swept values (path →
    value, in ``[grid]`` order) and its seed (``None``: the base scenario's own seed)."""

    index: int
    run_id: str
    params: dict[str, Any]
    seed: int | None


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep: the base scenario, the values set on every run, the grid and the seeds.

    ``base_source`` is the base's TOML text, ``base`` its canonical document with ``overrides``
    (the ``[set]`` table) applied; ``grid`` maps each swept path to its values; ``seeds`` is
    ``None`` when the file gives none (one run per grid point, with the base's seed).
    """

    base_source: str
    base: dict[str, Any]
    overrides: dict[str, Any]
    grid: dict[str, list[Any]]
    seeds: Sequence[int] | None
    max_runs: int = DEFAULT_MAX_RUNS
    base_name: str | None = None
    base_file: Path | None = None
    path: Path | None = None
    description: str = ""

    @property
    def n_runs(self) -> int:
        """The number of runs, ``∏ len(grid values) × len(seeds)``."""
        return math.prod(len(v) for v in self.grid.values()) * (1 if self.seeds is None else len(self.seeds))

    @property
    def fingerprint(self) -> str:
        """A hash of the base scenario and the ``[set]`` values: a sweep directory holds the runs of
        one fingerprint (the grid and the seeds may change between resumptions)."""
        return _digest({"base_source": self.base_source, "set": self.overrides})[:16]

    @property
    def base_seed(self) -> int:
        """The base scenario's own ``seed``."""
        return int(self.base.get("seed", 0))

    def runs(self) -> Iterator[Run]:
        """The runs in product order: the grid paths in file order, the seeds innermost."""
        base_digest = self.fingerprint
        paths = list(self.grid)
        seeds: Sequence[int | None] = [None] if self.seeds is None else self.seeds
        for index, combo in enumerate(itertools.product(*self.grid.values(), seeds)):
            params = dict(zip(paths, combo[:-1]))
            seed = combo[-1]
            yield Run(index, run_id(base_digest, params, seed), params, seed)

    def document(self, run: Run) -> dict[str, Any]:
        """The scenario document of ``run``: the base with the run's values and seed set."""
        return apply_values(self.base, run.params, run.seed)


def run_id(base_digest: str, params: Mapping[str, Any], seed: int | None) -> str:
    """The stable id of a run: a hash of the base (source and ``[set]``), the values and the seed."""
    return _digest({"base": base_digest, "params": dict(params), "seed": seed})[:16]


def _digest(value: Any) -> str:
    text = json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def apply_values(base: Mapping[str, Any], params: Mapping[str, Any], seed: int | None) -> dict[str, Any]:
    """A deep copy of ``base`` with every ``path → value`` of ``params`` set (paths as
    :func:`parse_path` reads them) and, unless ``seed`` is ``None``, its top-level ``seed``."""
    doc = copy.deepcopy(dict(base))
    for path, value in params.items():
        segments = parse_path(path)
        parent: Any = doc
        for segment in segments[:-1]:
            parent = parent[segment]
        parent[segments[-1]] = copy.deepcopy(value)
    if seed is not None:
        doc["seed"] = seed
    return doc


# --- paths --------------------------------------------------------------------------------

_INDEX = re.compile(r"\[(\d+)\]")


def parse_path(path: str) -> tuple[Segment, ...]:
    """The segments of a dotted path: ``"controllers.0.gains"`` (or ``"controllers[0].gains"``) →
    ``("controllers", 0, "gains")``; all-digit segments are list indices."""
    text = _INDEX.sub(r".\1", path.strip())
    parts = text.split(".")
    if not path.strip() or any(p == "" for p in parts):
        raise SpecError(f"path {path!r}: expected dotted keys such as `controllers.0.gains`")
    return tuple(int(p) if p.isdigit() else p for p in parts)


def normal_path(path: str) -> str:
    """The dotted form of a path (``"controllers[0].gains"`` → ``"controllers.0.gains"``)."""
    return ".".join(str(s) for s in parse_path(path))


def lookup(doc: Any, path: str, where: str) -> Any:
    """The value at ``path`` in ``doc``, or a :class:`SpecError` naming ``where`` and the first
    segment that does not exist."""
    value = doc
    done: list[str] = []
    for segment in parse_path(path):
        here = ".".join(done) or "the scenario"
        if isinstance(value, dict):
            key = str(segment)
            if key not in value:
                keys = ", ".join(f"`{k}`" for k in value) or "none"
                raise SpecError(
                    f"{where}: path `{path}` does not exist in the base scenario: {here} has no "
                    f"`{key}` (its keys: {keys})"
                )
            value = value[key]
        elif isinstance(value, list):
            if not isinstance(segment, int) or segment >= len(value):
                raise SpecError(
                    f"{where}: path `{path}` does not exist in the base scenario: {here} is a list "
                    f"of {len(value)} value(s), `{segment}` is not an index of it"
                )
            value = value[segment]
        else:
            raise SpecError(
                f"{where}: path `{path}` does not exist in the base scenario: {here} is a "
                f"{_type_name(value)}, not a table or a list"
            )
        done.append(str(segment))
    return value


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list):
        return "list"
    if isinstance(value, dict):
        return "table"
    return type(value).__name__


def check_type(where: str, base_value: Any, value: Any) -> Any:
    """``value`` where the base has ``base_value``: of the same type, else a :class:`SpecError`
    (an integer is accepted where the base has a float and returned as a float, so ``1`` and
    ``1.0`` are one value; never a boolean for a number)."""
    want, got = _type_name(base_value), _type_name(value)
    if want == got or (want == "float" and got == "integer"):
        return _coerce(base_value, value)
    article = "an" if want[0] in "aeiou" else "a"
    raise SpecError(
        f"{where}: expected {article} {want} like the base scenario's {base_value!r}, got {got} {value!r}"
    )


def _coerce(base_value: Any, value: Any) -> Any:
    """Integers to floats wherever the base has a float (inside lists and tables too)."""
    if isinstance(base_value, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(base_value, list) and isinstance(value, list) and base_value:
        return [_coerce(base_value[min(i, len(base_value) - 1)], v) for i, v in enumerate(value)]
    if isinstance(base_value, dict) and isinstance(value, dict):
        return {k: _coerce(base_value[k], v) if k in base_value else v for k, v in value.items()}
    return value


def _flatten(table: Mapping[str, Any], where: str, prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": v}}`` → ``{"a.b": v}`` (unquoted dotted TOML keys are nested tables)."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, dict):
            out.update(_flatten(value, where, path))
        else:
            out[path] = value
    return out


# --- the file -----------------------------------------------------------------------------


def _toml_loads(text: str, where: str) -> dict[str, Any]:
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        try:
            import tomli as tomllib  # type: ignore[no-redef, import-not-found, unused-ignore]
        except ImportError as exc:
            raise ImportError("reading sweep files needs tomli on Python < 3.11: pip install tomli") from exc
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{where}: invalid TOML: {exc}") from exc


def load_sweep(path: str | os.PathLike[str], *, max_runs: int | None = None) -> SweepSpec:
    """Reads and checks a sweep file (``base_file`` is relative to it); ``max_runs`` overrides the
    file's. Raises :class:`SpecError` naming the field for any problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise SpecError(f"sweep file {str(path)!r}: no such file") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(f"sweep file {str(path)!r}: cannot be read ({exc})") from exc
    data = _toml_loads(text, str(path))
    return parse_sweep(data, root=path.parent, path=path, max_runs=max_runs)


def parse_sweep(
    data: Mapping[str, Any],
    *,
    root: str | Path = ".",
    path: str | Path | None = None,
    max_runs: int | None = None,
) -> SweepSpec:
    """A :class:`SweepSpec` of the tables of a sweep file (``root``: the folder ``base_file`` is
    relative to; ``path``: the file, for messages). Every path is checked against the base before
    any run, and the number of runs against ``max_runs``."""
    unknown = [k for k in data if k not in _FIELDS]
    if unknown:
        expected = ", ".join(f"`{k}`" for k in _FIELDS)
        raise SpecError(f"{unknown[0]}: unknown field, expected one of {expected}")
    base_name, base_file, source = _base_source(data, Path(root))
    base = _base_document(source, "base_file" if base_file is not None else "base")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise SpecError(f"description: expected a string, got {_type_name(description)}")

    overrides = _values_table(data, "set", single=True)
    grid = _values_table(data, "grid", single=False)
    _check_paths(base, overrides, grid)
    doc = apply_values(base, overrides, None)
    seeds = _seeds(data.get("seeds"))
    limit = _max_runs(data.get("max_runs") if max_runs is None else max_runs)
    spec = SweepSpec(
        base_source=source,
        base=doc,
        overrides=overrides,
        grid=grid,
        seeds=seeds,
        max_runs=limit,
        base_name=base_name,
        base_file=base_file,
        path=None if path is None else Path(path),
        description=description,
    )
    n = spec.n_runs
    if n > limit:
        raise SpecError(
            f"max_runs: the sweep has {n} runs (grid × seeds), over max_runs = {limit}; raise "
            "`max_runs` in the sweep file (or --max-runs) to run it"
        )
    return spec


def _base_source(data: Mapping[str, Any], root: Path) -> tuple[str | None, Path | None, str]:
    """``(base name, base file, TOML text)`` of the ``base`` / ``base_file`` fields."""
    import nonholo

    name, file = data.get("base"), data.get("base_file")
    if name is None and file is None:
        raise SpecError("base: required field is missing (give `base = NAME` or `base_file = PATH`)")
    if name is not None and file is not None:
        raise SpecError("base: give either `base` or `base_file`, not both")
    if name is not None:
        if not isinstance(name, str):
            raise SpecError(f"base: expected a built-in scenario name, got {_type_name(name)}")
        known = [str(n) for n, _ in nonholo.list_scenarios()]
        if name not in known:
            formations = {str(n) for n, _ in nonholo.list_formation_scenarios()}
            if name in formations:
                raise SpecError(f"base: {name!r} is a formation scenario; sweeps run scenarios only")
            raise SpecError(f"base: unknown scenario {name!r}; known scenarios: {', '.join(known)}")
        return name, None, str(nonholo.builtin_source(name))
    if not isinstance(file, str):
        raise SpecError(f"base_file: expected a path, got {_type_name(file)}")
    resolved = (root / file).resolve()
    try:
        return None, resolved, resolved.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise SpecError(f"base_file: {file!r} does not exist (looked for {str(resolved)!r})") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(f"base_file: {file!r} cannot be read ({exc})") from exc


def _base_document(source: str, where: str) -> dict[str, Any]:
    """The canonical document (``Scenario.to_dict()``) of the base's TOML text."""
    import nonholo

    if re.search(r"^\s*\[formation\]", source, re.MULTILINE):
        raise SpecError(f"{where}: a formation scenario; sweeps run scenarios only")
    try:
        return dict(nonholo.Scenario.from_toml(source).to_dict())
    except NonholoError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise SpecError(f"{where}: the base scenario does not load: {first}") from exc


def _values_table(data: Mapping[str, Any], name: str, *, single: bool) -> dict[str, Any]:
    """``[set]`` (one value per path) or ``[grid]`` (a non-empty list per path), flattened to
    normalised dotted paths in file order."""
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise SpecError(f'{name}: expected a table of `"dotted.path" = value`, got {_type_name(table)}')
    out: dict[str, Any] = {}
    for raw, value in _flatten(table, name).items():
        try:
            path = normal_path(raw)
        except SpecError as exc:
            raise SpecError(f"{name}.{raw!r}: {exc}") from exc
        where = f'{name}."{path}"'
        if path in out:
            raise SpecError(f"{where}: the path is given twice")
        if parse_path(path)[0] == "seed":
            raise SpecError(f"{where}: set the seeds with the top-level `seeds`, not a path")
        if not single:
            if not isinstance(value, list):
                raise SpecError(f"{where}: expected a list of values, got {_type_name(value)} {value!r}")
            if not value:
                raise SpecError(f"{where}: expected at least one value, got an empty list")
        out[path] = value
    return out


def _check_paths(base: Mapping[str, Any], overrides: dict[str, Any], grid: dict[str, list[Any]]) -> None:
    """Every path exists in the base and every value has the base value's type (integers made
    floats where the base has floats, in place); no two paths overlap (one inside the other); no
    value is given twice for a path."""
    seen: list[tuple[str, tuple[Segment, ...]]] = []
    for table, values in (("set", overrides), ("grid", grid)):
        for path, value in values.items():
            where = f'{table}."{path}"'
            segments = parse_path(path)
            for other_where, other in seen:
                n = min(len(other), len(segments))
                if other[:n] == segments[:n]:
                    raise SpecError(f"{where}: overlaps {other_where} (one path is inside the other)")
            seen.append((where, segments))
            base_value = lookup(base, path, where)
            if table == "set":
                overrides[path] = check_type(where, base_value, value)
                continue
            items = [check_type(f"{where}[{i}]", base_value, item) for i, item in enumerate(value)]
            keys = [json.dumps(item, sort_keys=True) for item in items]
            for i, key in enumerate(keys):
                if key in keys[:i]:
                    raise SpecError(f"{where}[{i}]: the value {items[i]!r} is given twice")
            grid[path] = items


def _seeds(value: Any) -> Sequence[int] | None:
    """The ``seeds`` field: a list of distinct integers ≥ 0, or ``{start = 0, count = N}``."""
    if value is None:
        return None
    if isinstance(value, dict):
        unknown = [k for k in value if k not in ("start", "count")]
        if unknown:
            raise SpecError(f"seeds.{unknown[0]}: unknown field, expected one of `start`, `count`")
        if "count" not in value:
            raise SpecError("seeds.count: required field is missing")
        start, count = value.get("start", 0), value["count"]
        for key, v, low in (("start", start, 0), ("count", count, 1)):
            if not isinstance(v, int) or isinstance(v, bool):
                raise SpecError(f"seeds.{key}: expected an integer, got {_type_name(v)} {v!r}")
            if v < low:
                raise SpecError(f"seeds.{key}: must be >= {low}, got {v}")
        if start + count - 1 > _SEED_MAX:
            raise SpecError(f"seeds: the seeds must stay below 2**64, got start + count = {start + count}")
        return range(start, start + count)
    if not isinstance(value, list):
        raise SpecError(f"seeds: expected a list of integers or {{start, count}}, got {_type_name(value)}")
    if not value:
        raise SpecError("seeds: expected at least one seed, got an empty list")
    for i, seed in enumerate(value):
        if not isinstance(seed, int) or isinstance(seed, bool):
            raise SpecError(f"seeds[{i}]: expected an integer, got {_type_name(seed)} {seed!r}")
        if not 0 <= seed <= _SEED_MAX:
            raise SpecError(f"seeds[{i}]: must be between 0 and 2**64 - 1, got {seed}")
    if len(set(value)) != len(value):
        dup = next(s for s in value if value.count(s) > 1)
        raise SpecError(f"seeds: seed {dup} is given twice")
    return tuple(value)


def _max_runs(value: Any) -> int:
    if value is None:
        return DEFAULT_MAX_RUNS
    if not isinstance(value, int) or isinstance(value, bool):
        raise SpecError(f"max_runs: expected an integer, got {_type_name(value)} {value!r}")
    if value < 1:
        raise SpecError(f"max_runs: must be >= 1, got {value}")
    return value
