"""Fuzz target of the scenario parser: bytes -> TOML text -> ``Scenario.from_toml`` (and
``FormationScenario.from_toml``) -> a very short run.

The property checked by :func:`check_bytes` (the harness; ``tests/test_fuzz_corpus.py`` replays
the corpus and a seeded mutation loop through it without atheris):

* the parser either raises a typed nonholo error (a subclass of ``nonholo.NonholoError``) or
  returns a scenario; anything else (a ``pyo3_runtime.PanicException``, a bare ``ValueError``,
  ``TypeError``, ``OverflowError``, ``KeyError``, ...) propagates and is a finding;
* a parsed scenario is self-consistent: finite ``dt > 0`` and ``duration >= 0``, ``steps`` equal
  to ``round(duration / dt)``, at least one controller and one robot, and it round-trips through
  ``to_toml`` / ``from_toml`` and ``to_dict`` / ``from_dict`` unchanged;
* when it is small enough (robots x agents x controllers bounded), it runs for at most
  :data:`MAX_STEPS` steps (a copy with a shorter ``duration``) and every recorded state, input,
  error and time is finite (halts are the documented outcome of a run that goes bad).

Run the fuzzer (atheris is not a test dependency; install it into the venv first)::

    python3 -m pip install atheris
    python3 fuzz/fuzz_scenario.py fuzz/corpus/scenario -max_total_time=3600

See ``fuzz/README.md``.
"""

from __future__ import annotations

import math
import random
import re
import sys
from typing import Any

import numpy as np

from nonholo import FormationScenario, NonholoError, Scenario

MAX_STEPS = 8
"""Steps of the short run of a valid scenario."""
MAX_ROBOTS = 8
"""Environments x agents x controllers above which a valid scenario is only parsed, not run."""
MAX_FORMATION_ROBOTS = 8
"""Robots per formation above which a formation scenario is not run."""


def _finite(name: str, a: Any) -> None:
    arr = np.asarray(a)
    if arr.dtype.kind == "f":
        assert np.all(np.isfinite(arr)), f"{name} holds NaN or infinity: {arr!r}"


def _check_scenario(sc: Scenario) -> None:
    dt, duration = sc.dt, sc.duration
    assert math.isfinite(dt) and dt > 0.0, f"dt = {dt!r}"
    assert math.isfinite(duration) and duration >= 0.0, f"duration = {duration!r}"
    # round(duration / dt), halves away from zero (Rust's f64::round, not Python's round).
    assert abs(sc.steps - duration / dt) <= 0.5 + 1e-9 * max(1.0, duration / dt), (sc.steps, duration, dt)
    assert sc.controllers, "a scenario without controllers"
    assert sc.n_robots >= 1 and sc.n_agents >= 1, (sc.n_robots, sc.n_agents)
    assert sc.model in ("unicycle", "diffdrive", "spherical"), sc.model
    back = Scenario.from_toml(sc.to_toml())
    assert back == sc, "to_toml / from_toml changed the scenario"
    d = sc.to_dict()
    assert Scenario.from_dict(d) == sc, "to_dict / from_dict changed the scenario"
    d["duration"] = min(duration, MAX_STEPS * dt)
    if sc.n_robots > 1:
        # The short run keeps the first start only (the others exercise the same code).
        initial = dict(d.get("initial") or {})
        states = list(initial.get("states") or [])
        if states:
            initial["states"] = states[:1]
            initial.pop("random", None)
        elif isinstance(initial.get("random"), dict):
            initial["random"] = {**initial["random"], "count": 1}
        initial["shifts"] = list(initial.get("shifts") or [])[:1]
        d["initial"] = initial
    if sc.n_agents * len(sc.controllers) > MAX_ROBOTS:
        return
    try:
        short = Scenario.from_dict(d)
        assert short.steps <= MAX_STEPS + 1, short.steps
        result = short.run()
    except NonholoError:
        return
    for label, tr in result.trajectories.items():
        for field in ("t", "x", "u", "err"):
            _finite(f"{label}: {field}", getattr(tr, field))
        assert tr.x.shape[0] == tr.t.shape[0], (label, tr.x.shape, tr.t.shape)


def _check_formation_scenario(fs: FormationScenario) -> None:
    assert math.isfinite(fs.duration) and fs.duration >= 0.0, fs.duration
    assert fs.steps >= 0, fs.steps
    variants = fs.variants()
    assert variants, "a formation scenario without variants"
    back = FormationScenario.from_toml(fs.to_toml())
    assert back == fs, "to_toml / from_toml changed the formation scenario"
    d = fs.to_dict()
    assert FormationScenario.from_dict(d) == fs, "to_dict / from_dict changed the formation scenario"
    if len(variants) * max(f.n_robots for _, f in variants) * max(1, len(fs.starts)) > MAX_FORMATION_ROBOTS:
        return
    if fs.steps == 0:
        return
    d["duration"] = fs.duration * min(1.0, MAX_STEPS / fs.steps)
    try:
        short = FormationScenario.from_dict(d)
        assert short.steps <= MAX_STEPS + 1, short.steps
        runs = short.run()
    except NonholoError:
        return
    for label, res in runs:
        for key in ("t", "pose"):
            if key in res:
                _finite(f"{label}: {key}", res[key])


def check_text(text: str) -> object | None:
    """The property on one TOML text: the parsed (and briefly run) scenario, or ``None`` when
    both parsers refused it with a typed error. Anything else raises."""
    parsed: object | None = None
    try:
        sc = Scenario.from_toml(text)
    except NonholoError:
        pass
    else:
        _check_scenario(sc)
        parsed = sc
    try:
        fs = FormationScenario.from_toml(text)
    except NonholoError:
        pass
    else:
        _check_formation_scenario(fs)
        parsed = fs if parsed is None else parsed
    return parsed


def check_bytes(data: bytes) -> object | None:
    """The harness: ``data`` decoded as UTF-8 (undecodable bytes replaced, as a text editor
    would) and checked by :func:`check_text`."""
    return check_text(data.decode("utf-8", errors="replace"))


TOKENS = (
    b"0",
    b"-1",
    b"1e300",
    b"-1e300",
    b"1e-300",
    b"nan",
    b"inf",
    b"-inf",
    b"9223372036854775807",
    b"18446744073709551616",
    b"2147483648",
    b"[]",
    b"[[]]",
    b'""',
    b"true",
    b"{}",
    b"1000000",
    b"0.0",
    b'\n[[controllers]]\nkind = "nmpc"\n',
    b'\n[[obstacles]]\nshape = { kind = "circle", radius = 0.1 }\n',
)
"""Replacements the token mutation splices in (edge values of every TOML type)."""


def mutate(data: bytes, rng: random.Random) -> bytes:
    """One seeded mutation of ``data``: a number or value replaced by an edge token, a byte
    flipped, inserted or deleted, a line duplicated or dropped, or the text truncated."""
    op = rng.randrange(7)
    if op == 0 or not data:
        spots = [m.span() for m in re.finditer(rb"-?[0-9][0-9eE.+_-]*|\"[^\"\n]*\"|true|false", data)]
        if spots:
            a, b = rng.choice(spots)
            return data[:a] + rng.choice(TOKENS) + data[b:]
        return data + rng.choice(TOKENS)
    if op == 1:
        i = rng.randrange(len(data))
        return data[:i] + bytes([data[i] ^ (1 << rng.randrange(8))]) + data[i + 1 :]
    if op == 2:
        i = rng.randrange(len(data) + 1)
        return data[:i] + bytes([rng.randrange(256)]) + data[i:]
    if op == 3:
        i = rng.randrange(len(data))
        return data[:i] + data[i + rng.randrange(1, 9) :]
    lines = data.split(b"\n")
    j = rng.randrange(len(lines))
    if op == 4:
        lines.insert(j, lines[j])
    elif op == 5:
        del lines[j]
    else:
        return data[: rng.randrange(len(data) + 1)]
    return b"\n".join(lines)


def main(argv: list[str]) -> None:
    import atheris  # only here: not a dependency of the test suite

    def test_one_input(data: bytes) -> None:
        check_bytes(data)

    # Coverage guidance from the Python side (this harness, nonholo's Python package): the Rust
    # extension is not instrumented.
    atheris.instrument_all()
    atheris.Setup(argv, test_one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main(sys.argv)
