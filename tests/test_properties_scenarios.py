"""Property tests (issue 13) of the scenario entry points: ``load_scenario`` (names and paths),
``Scenario.from_toml`` (any text), ``Scenario.from_dict`` (a built-in's dict with any field
replaced by an edge value) and the results IO (``Trajectory.save`` / ``load`` of any file,
``ScenarioResult.to_json``): a typed error or a valid, round-tripping object, never a panic."""

from __future__ import annotations

import copy
import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import nonholo
from _properties import REFUSED, check_call, edge_floats
from nonholo import NonholoError, Scenario, Trajectory

BUILTINS = [name for name, _ in nonholo.list_scenarios()]
DICTS = {name: nonholo.load_scenario(name).to_dict() for name in BUILTINS}
EDGE_VALUES = st.one_of(
    edge_floats(),
    st.sampled_from([0, -1, 2**31, 2**63 - 1, 2**64, "", "nan", None, [], {}, [[]], True]),
    st.lists(edge_floats(), max_size=4),
)


def _paths(d: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(d, dict):
        for k, v in d.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(d, list):
        for i, v in enumerate(d[:3]):
            out += _paths(v, (*prefix, i))
    return out


PATHS = {name: _paths(d) for name, d in DICTS.items()}


def _short(sc: Scenario) -> Scenario | None:
    """``sc`` with at most 5 steps and one start, or ``None`` when that is not a valid scenario."""
    d = sc.to_dict()
    d["duration"] = min(sc.duration, 5 * sc.dt)
    init = dict(d.get("initial") or {})
    if init.get("states"):
        init["states"] = init["states"][:1]
        init.pop("random", None)
    elif isinstance(init.get("random"), dict):
        init["random"] = {**init["random"], "count": 1}
    init["shifts"] = list(init.get("shifts") or [])[:1]
    d["initial"] = init
    try:
        return Scenario.from_dict(d)
    except NonholoError:
        return None


@settings(deadline=None)
@given(name=st.sampled_from(BUILTINS), data=st.data(), value=EDGE_VALUES, run=st.booleans())
def test_from_dict_with_any_field_replaced_is_typed_or_valid(
    name: str, data: st.DataObject, value: Any, run: bool
) -> None:
    d = copy.deepcopy(DICTS[name])
    path = data.draw(st.sampled_from(PATHS[name]))
    node = d
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    before = copy.deepcopy(d)
    sc = check_call(Scenario.from_dict, d, check_finite=False)
    assert d == before or json.dumps(d, default=str) == json.dumps(before, default=str), (
        "from_dict mutated its dict"
    )
    if sc is REFUSED:
        return
    assert np.isfinite(sc.dt) and sc.dt > 0 and np.isfinite(sc.duration) and sc.duration >= 0
    assert Scenario.from_toml(sc.to_toml()) == sc and Scenario.from_dict(sc.to_dict()) == sc
    if run and sc.n_agents * len(sc.controllers) <= 10:
        short = _short(sc)
        if short is not None:
            res = check_call(short.run, check_finite=False)
            if res is not REFUSED:
                for tr in res.trajectories.values():
                    assert np.all(np.isfinite(tr.x)) and np.all(np.isfinite(tr.u))
                json.loads(res.to_json())


@settings(deadline=None)
@given(text=st.one_of(st.text(max_size=200), st.sampled_from(BUILTINS).map(nonholo.builtin_source)))
def test_from_toml_of_any_text_is_typed_or_valid(text: str) -> None:
    sc = check_call(Scenario.from_toml, text, check_finite=False)
    if sc is not REFUSED:
        assert Scenario.from_toml(sc.to_toml()) == sc


@settings(deadline=None)
@given(
    name=st.one_of(
        st.sampled_from(BUILTINS),
        st.text(max_size=30),
        st.sampled_from(["", ".", "/", "\x00", "/dev/null", "~"]),
    )
)
def test_load_scenario_of_any_name_is_typed(name: str) -> None:
    sc = check_call(nonholo.load_scenario, name, check_finite=False)
    assert sc is REFUSED or isinstance(sc, Scenario)
    check_call(nonholo.builtin_source, name, check_finite=False)


@settings(deadline=None)
@given(
    body=st.one_of(
        st.binary(max_size=64), st.sampled_from(BUILTINS).map(lambda n: nonholo.builtin_source(n).encode())
    )
)
def test_load_scenario_of_any_file_is_typed(body: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.toml"
        path.write_bytes(body)
        check_call(nonholo.load_scenario, path, check_finite=False)
        check_call(nonholo.load_scenario, str(path), check_finite=False)


# ---- results IO ----

_RES = Scenario.from_dict({**DICTS["unicycle-circle"], "duration": 0.05}).run()
_TRAJ = next(iter(_RES.trajectories.values()))


@settings(deadline=None)
@given(x_value=edge_floats(), data=st.data())
def test_trajectory_save_load_round_trips_or_is_typed(x_value: float, data: st.DataObject) -> None:
    x = _TRAJ.x.copy()
    x[-1, 0, 0] = x_value
    tr = check_call(lambda: Trajectory(**{**_attrs(_TRAJ), "x": x}), check_finite=False)
    if tr is REFUSED:
        return
    with tempfile.TemporaryDirectory() as tmp:
        path = tr.save(Path(tmp) / "t.npz")
        back = Trajectory.load(path)
        assert np.array_equal(back.x, tr.x, equal_nan=True) and np.array_equal(back.t, tr.t)
        # A truncated file (flipped bytes: the test below).
        raw = path.read_bytes()
        path.write_bytes(raw[: data.draw(st.integers(0, len(raw)))])
        out = check_call(Trajectory.load, path, check_finite=False)
        assert out is REFUSED or isinstance(out, Trajectory)


def _attrs(tr: Trajectory) -> dict[str, Any]:
    import inspect

    names = [p for p in inspect.signature(Trajectory.__init__).parameters if p != "self"]
    return {n: getattr(tr, n) for n in names if hasattr(tr, n)}


def test_result_json_of_a_short_run_is_strict_json() -> None:
    text = _RES.to_json(series=True)
    json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(AssertionError(f"non-JSON constant {c}")))


def test_loading_a_corrupted_trajectory_file_is_a_typed_error() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = _TRAJ.save(Path(tmp) / "t.npz")
        raw = path.read_bytes()
        bad = Path(tmp) / "bad.npz"
        for i in range(0, len(raw), 7):
            flipped = bytearray(raw)
            flipped[i] ^= 0xFF
            bad.write_bytes(bytes(flipped))
            out = check_call(Trajectory.load, bad, check_finite=False)
            assert out is REFUSED or isinstance(out, Trajectory)
