"""Results on disk and in other containers: the ``.npz`` file of a :class:`~nonholo.Trajectory`
(:meth:`~nonholo.Trajectory.save` / :meth:`~nonholo.Trajectory.load`), its tidy
``pandas.DataFrame`` (:meth:`~nonholo.Trajectory.to_pandas`) and the time series of a
:class:`~nonholo.ScenarioResult`'s JSON (``to_json(series=True)``).

The file format (version :data:`FORMAT_VERSION`) is one ``numpy.savez_compressed`` archive, read
with ``allow_pickle=False``:

- ``format``: the string ``"nonholo.trajectory"``; ``version``: the format version (int64);
- ``t``, ``x``, ``u``, ``status``, ``mode``, ``err``, ``reference``: the arrays, as they are;
- ``contacts.<key>`` / ``robot_contacts.<key>``: the arrays of the collision records;
- ``meta``: a JSON string with ``dt``, ``state_names``, ``input_names``, ``state_units``,
  ``input_units``, ``n_agents``, ``halts`` and the collision records' other entries (``null``
  for an absent record; array entries named by ``{"array": "<npz key>"}``, tuples as
  ``{"tuple": [...]}``), so every value comes back with its type.
"""

from __future__ import annotations

import importlib
import json
import zipfile
import zlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from .errors import ParameterError, ShapeError, UnsupportedError

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "load_trajectory",
    "result_frame",
    "save_trajectory",
    "series_json",
    "trajectory_frame",
    "trajectory_series",
]

#: The ``format`` entry of a trajectory file.
FORMAT = "nonholo.trajectory"
#: The version of the trajectory file format this module writes and reads.
FORMAT_VERSION = 1

_ARRAYS = ("t", "x", "u", "status", "mode", "err", "reference")
_T = TypeVar("_T")

# The functions take the trajectory / result as ``Any`` (they are ``nonholo.Trajectory`` and
# ``nonholo.ScenarioResult``, whose methods call them): this module does not import
# ``_trajectory``, so the package keeps its import graph free of cycles.
_RECORDS = ("contacts", "robot_contacts")


# --- .npz ---------------------------------------------------------------------------------


def _encode(value: Any, where: str) -> Any:
    """A JSON-able form of a record entry that decodes back to the same value and types."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, np.generic):
        return _encode(value.item(), where)
    if isinstance(value, tuple):
        return {"tuple": [_encode(v, where) for v in value]}
    if isinstance(value, list):
        return [_encode(v, where) for v in value]
    if isinstance(value, Mapping) and all(isinstance(k, str) for k in value):
        return {"dict": {k: _encode(v, f"{where}.{k}") for k, v in value.items()}}
    raise UnsupportedError(f"`{where}`: cannot store a {type(value).__name__} in a trajectory file")


def _decode(value: Any) -> Any:
    if isinstance(value, list):
        return [_decode(v) for v in value]
    if isinstance(value, dict):
        if set(value) == {"tuple"}:
            return tuple(_decode(v) for v in value["tuple"])
        if set(value) == {"dict"}:
            return {k: _decode(v) for k, v in value["dict"].items()}
        raise ValueError(f"unexpected entry {value!r}")
    return value


def save_trajectory(traj: Any, path: str | Path) -> Path:
    """Writes ``traj`` to ``path`` (exactly that name: no suffix is added) and returns the path."""
    arrays: dict[str, NDArray[Any]] = {
        "format": np.array(FORMAT),
        "version": np.array(FORMAT_VERSION, dtype=np.int64),
    }
    for name in _ARRAYS:
        arrays[name] = np.ascontiguousarray(getattr(traj, name))
    records: dict[str, Any] = {}
    for record in _RECORDS:
        contents = getattr(traj, record)
        if contents is None:
            records[record] = None
            continue
        entries: list[list[Any]] = []
        for key, value in contents.items():
            if isinstance(value, np.ndarray):
                if value.dtype.hasobject:
                    raise UnsupportedError(f"`{record}[{key!r}]`: cannot store an object array")
                arrays[f"{record}.{key}"] = value
                entries.append([str(key), {"array": f"{record}.{key}"}])
            else:
                entries.append([str(key), _encode(value, f"{record}[{key!r}]")])
        records[record] = entries
    meta = {
        "dt": traj.dt,
        "state_names": traj.state_names,
        "input_names": traj.input_names,
        "state_units": traj.state_units,
        "input_units": traj.input_units,
        "n_agents": traj.n_agents,
        "halts": [list(h) for h in traj.halts],
        **records,
    }
    arrays["meta"] = np.array(json.dumps(meta, allow_nan=True))
    path = Path(path)
    with path.open("wb") as f:
        np.savez_compressed(f, **arrays)  # type: ignore[arg-type]
    return path


def _not_ours(path: Path, why: str) -> ParameterError:
    return ParameterError(f"{str(path)!r} is not a nonholo trajectory file ({why})")


def load_trajectory(path: str | Path, cls: Callable[..., _T]) -> _T:
    """The trajectory of a file written by :func:`save_trajectory`, built by ``cls`` (the
    ``Trajectory`` class, whose ``__init__`` validates it: :class:`ShapeError` for a wrong shape
    or dtype).

    Raises ``FileNotFoundError`` for a missing file and :class:`ParameterError` for a file that is
    not a nonholo trajectory (another kind of file, a missing entry, another format version)."""
    path = Path(path)
    if path.is_dir():
        raise ParameterError(f"{str(path)!r} is a directory, not a nonholo trajectory file")
    if not path.exists():
        raise FileNotFoundError(2, "No such file or directory", str(path))
    try:
        npz = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, zlib.error, NotImplementedError) as exc:
        raise _not_ours(path, "not a NumPy .npz archive") from exc
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise _not_ours(path, "a single NumPy array, not an .npz archive")
    with npz:
        try:
            return _from_npz(npz, path, cls)
        # Entries are read (and decompressed) lazily: a corrupted member fails here.
        except (
            KeyError,
            TypeError,
            ValueError,
            json.JSONDecodeError,
            zipfile.BadZipFile,
            zlib.error,
            OSError,
            EOFError,
            NotImplementedError,  # zipfile: a corrupted header's "version"
        ) as exc:
            if isinstance(exc, (ShapeError, ParameterError)):
                raise
            raise _not_ours(path, f"{type(exc).__name__}: {exc}") from exc


def _scalar_string(npz: Any, key: str, path: Path) -> str:
    value = npz[key]
    if value.shape != () or value.dtype.kind != "U":
        raise _not_ours(path, f"`{key}` is not a string")
    return str(value)


def _from_npz(npz: Any, path: Path, cls: Callable[..., _T]) -> _T:
    files = set(npz.files)
    if "format" not in files or _scalar_string(npz, "format", path) != FORMAT:
        raise _not_ours(path, f"no `format` entry {FORMAT!r}")
    version = npz["version"] if "version" in files else None
    if version is None or version.shape != () or version.dtype.kind not in "iu":
        raise _not_ours(path, "no integer `version` entry")
    if int(version) != FORMAT_VERSION:
        raise ParameterError(
            f"{str(path)!r}: trajectory file format version {int(version)}, this nonholo reads version "
            f"{FORMAT_VERSION}"
        )
    missing = [k for k in (*_ARRAYS, "meta") if k not in files]
    if missing:
        raise _not_ours(path, f"missing entries {', '.join(missing)}")
    meta = json.loads(_scalar_string(npz, "meta", path))
    if not isinstance(meta, dict):
        raise _not_ours(path, "`meta` is not a JSON object")
    records: dict[str, dict[str, Any] | None] = {}
    for record in _RECORDS:
        entries = meta[record]
        if entries is None:
            records[record] = None
            continue
        contents: dict[str, Any] = {}
        for key, value in entries:
            if isinstance(value, dict) and set(value) == {"array"}:
                contents[str(key)] = npz[str(value["array"])]
            else:
                contents[str(key)] = _decode(value)
        records[record] = contents
    arrays = {name: npz[name] for name in _ARRAYS}
    if not isinstance(meta["dt"], (int, float)) or isinstance(meta["dt"], bool):
        raise _not_ours(path, "`dt` is not a number")
    traj = cls(
        arrays["t"],
        arrays["x"],
        arrays["u"],
        arrays["status"],
        arrays["err"],
        arrays["reference"],
        meta["dt"],
        _strings(meta, "state_names", path),
        _strings(meta, "input_names", path),
        [tuple(h) for h in meta["halts"]],
        records["contacts"],
        arrays["mode"],
        n_agents=int(meta["n_agents"]),
        state_units=_strings(meta, "state_units", path),
        input_units=_strings(meta, "input_units", path),
        robot_contacts=records["robot_contacts"],
    )
    _check_records(traj)
    return traj


def _strings(meta: dict[str, Any], key: str, path: Path) -> list[str]:
    value = meta[key]
    if not isinstance(value, list) or not all(isinstance(s, str) for s in value):
        raise _not_ours(path, f"`{key}` is not a list of strings")
    return value


def _robots(traj: Any) -> tuple[int, ...]:
    return tuple(traj.status.shape[1:])


def _check_records(traj: Any) -> None:
    """The collision records' arrays have the trajectory's shapes: ``clearance (T+1, *robots)``,
    the per-robot totals ``robots``, float64 (:class:`ShapeError` otherwise)."""
    robots = _robots(traj)
    for record in _RECORDS:
        contents = getattr(traj, record)
        for key, value in (contents or {}).items():
            if not isinstance(value, np.ndarray):
                continue
            want = (len(traj), *robots) if key == "clearance" else robots
            if value.dtype != np.float64 or value.shape != want:
                raise ShapeError(
                    f"`{record}[{key!r}]`: expected float64 of shape {want}, got {value.dtype.name} "
                    f"of shape {value.shape}"
                )


# --- pandas -------------------------------------------------------------------------------


def _pandas() -> Any:
    try:
        return importlib.import_module("pandas")
    except ImportError as exc:
        raise ImportError("to_pandas needs pandas: install it with `pip install pandas`") from exc


def trajectory_frame(traj: Any) -> Any:
    """The tidy frame of :meth:`Trajectory.to_pandas` (see there for the layout)."""
    pd = _pandas()
    robots = _robots(traj)
    t1 = len(traj)
    rows = t1 * int(np.prod(robots))
    grid = np.indices((t1, *robots)).reshape(1 + len(robots), rows)
    columns: dict[str, Any] = {"t": traj.t[grid[0]], "env": grid[1]}
    if len(robots) == 2:
        columns["agent"] = grid[2]
    taken = set(columns)
    for j, name in enumerate(traj.state_names):
        key = name if name not in taken else f"x_{name}"
        columns[key] = traj.x[..., j].reshape(rows)
        taken.add(key)
    nan_row = np.full((1, *robots, traj.u.shape[-1]), np.nan)
    u = np.concatenate([traj.u, nan_row]).reshape(rows, -1)
    for j, name in enumerate(traj.input_names):
        key = name if name not in taken else f"u_{name}"
        columns[key] = u[:, j]
        taken.add(key)
    err = traj.err.reshape(rows, 2)
    columns["err_x"], columns["err_y"] = err[:, 0], err[:, 1]
    ref = traj.reference if traj.reference.ndim > 2 else traj.reference.reshape(t1, *[1] * len(robots), 2)
    ref = np.broadcast_to(ref, (t1, *robots, 2)).reshape(rows, 2)
    columns["ref_x"], columns["ref_y"] = ref[:, 0], ref[:, 1]
    for name in ("status", "mode"):
        codes = getattr(traj, name).reshape(-1)
        data = np.concatenate([codes, np.zeros(rows - codes.size, dtype=np.uint8)])
        mask = np.arange(rows) >= codes.size
        columns[name] = pd.arrays.IntegerArray(data, mask)
    for record, column in (("contacts", "clearance"), ("robot_contacts", "robot_clearance")):
        contents = getattr(traj, record)
        if contents is not None and "clearance" in contents:
            columns[column] = np.asarray(contents["clearance"]).reshape(rows)
    return pd.DataFrame(columns)


def result_frame(result: Any) -> Any:
    """The frame of :meth:`ScenarioResult.to_pandas`: every trajectory's frame with a
    ``controller`` column first, controllers in result order."""
    pd = _pandas()
    frames = []
    for label, traj in result.trajectories.items():
        frame = trajectory_frame(traj)
        frame.insert(0, "controller", label)
        frames.append(frame)
    if not frames:
        return pd.DataFrame({"controller": []})
    return pd.concat(frames, ignore_index=True)


# --- JSON ---------------------------------------------------------------------------------


def _listed(a: Any) -> Any:
    """Nested lists of an array, non-finite values as ``None`` (JSON ``null``)."""
    arr = np.asarray(a, dtype=np.float64)
    if np.isfinite(arr).all():
        return arr.tolist()
    out = arr.astype(object)
    out[~np.isfinite(arr)] = None
    return out.tolist()


def trajectory_series(traj: Any) -> dict[str, Any]:
    """The time series of one trajectory as JSON-able lists: ``state_names``, ``input_names``,
    ``t``, ``x``, ``u``, ``err`` and, with a collision record, ``clearance`` (and
    ``robot_clearance`` with several agents), in the trajectory's own layout."""
    out: dict[str, Any] = {
        "state_names": list(traj.state_names),
        "input_names": list(traj.input_names),
        "t": _listed(traj.t),
        "x": _listed(traj.x),
        "u": _listed(traj.u),
        "err": _listed(traj.err),
    }
    for record, key in (("contacts", "clearance"), ("robot_contacts", "robot_clearance")):
        contents = getattr(traj, record)
        if contents is not None and "clearance" in contents:
            out[key] = _listed(contents["clearance"])
    return out


def series_json(result: Any) -> str:
    """``result.to_json()`` with a ``"series"`` entry: controller label -> :func:`trajectory_series`
    of its trajectory (compact JSON: the series are long)."""
    doc = json.loads(result.json) if result.json else {}
    doc["series"] = {label: trajectory_series(traj) for label, traj in result.trajectories.items()}
    return json.dumps(doc, separators=(",", ":"), allow_nan=False)
