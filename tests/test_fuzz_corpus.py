"""The scenario fuzz target's harness (``fuzz/fuzz_scenario.py``) in CI, without atheris: every
corpus file replayed, then a bounded, seeded loop of byte and token mutations of them."""

from __future__ import annotations

import importlib.util
import random
from pathlib import Path
from types import ModuleType

import pytest

import nonholo

FUZZ = Path(__file__).resolve().parents[1] / "fuzz"
CORPUS = sorted((FUZZ / "corpus" / "scenario").iterdir())
MUTATIONS = 500


def _harness() -> ModuleType:
    spec = importlib.util.spec_from_file_location("fuzz_scenario", FUZZ / "fuzz_scenario.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


HARNESS = _harness()


def test_the_corpus_holds_every_builtin_scenario() -> None:
    names = {p.name for p in CORPUS}
    for name, _ in nonholo.list_scenarios() + nonholo.list_formation_scenarios():
        assert f"builtin-{name}.toml" in names, name


@pytest.mark.parametrize("path", CORPUS, ids=[p.name for p in CORPUS])
def test_corpus_file(path: Path) -> None:
    parsed = HARNESS.check_bytes(path.read_bytes())
    if path.name.startswith("builtin-"):
        assert parsed is not None, "a built-in scenario was refused"
    try:
        nonholo.load_scenario(path)
    except nonholo.NonholoError:
        pass


def test_seeded_mutations_of_the_corpus() -> None:
    rng = random.Random(13)
    seeds = [p.read_bytes() for p in CORPUS]
    for i in range(MUTATIONS):
        data = rng.choice(seeds)
        for _ in range(rng.randrange(1, 4)):
            data = HARNESS.mutate(data, rng)
        try:
            HARNESS.check_bytes(data)
        except AssertionError as e:
            raise AssertionError(f"mutation {i}: {data!r}") from e
