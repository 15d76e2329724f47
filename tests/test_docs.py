"""Every code block of README.md and docs/*.md runs as written.

- ```python blocks of one page run in order in one namespace (a page reads like one session),
  with the working directory set to a fresh temporary directory (files a block writes, such as
  ``law.bin``, land there);
- ```toml blocks that are whole scenarios (a top-level ``name``) load with
  ``nonholo.Scenario.from_toml``; blocks marked ``# fragment`` on their first line only parse as
  TOML;
- ```json blocks parse as JSON.

Rust blocks are checked by the Rust side (``cargo test`` runs the crates' doc tests); shell, text
and other blocks are not run.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest

import nonholo

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = pytest.importorskip("tomli")

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.S | re.M)


def _blocks(page: Path, language: str) -> list[tuple[int, str]]:
    """``(line, code)`` of every fenced block of ``language`` in ``page``."""
    text = page.read_text(encoding="utf-8")
    found = [m for m in _FENCE.finditer(text) if m.group(1) == language]
    return [(text.count("\n", 0, m.start()) + 1, m.group(2)) for m in found]


def _ids(pages: list[Path]) -> list[str]:
    return [str(p.relative_to(ROOT)) for p in pages]


def test_the_pages_exist_and_have_blocks() -> None:
    assert (ROOT / "README.md").is_file() and len(PAGES) >= 4
    assert _blocks(ROOT / "README.md", "python"), "the README shows Python"


def test_the_fence_reader_finds_blocks_of_each_language(tmp_path: Path) -> None:
    page = tmp_path / "p.md"
    page.write_text("a\n```python\nx = 1\n```\n\n```toml\n# fragment\na = 1\n```\n```\nplain\n```\n")
    assert _blocks(page, "python") == [(2, "x = 1\n")]
    assert _blocks(page, "toml") == [(6, "# fragment\na = 1\n")]
    assert _blocks(page, "") == [(10, "plain\n")]


@pytest.mark.parametrize("page", PAGES, ids=_ids(PAGES))
def test_python_blocks_run(page: Path, tmp_path: Path) -> None:
    blocks = _blocks(page, "python")
    if not blocks:
        pytest.skip("no Python blocks")
    namespace: dict[str, object] = {"__name__": "__docs__"}
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        for line, code in blocks:
            try:
                exec(compile(code, f"{page.name}:{line}", "exec"), namespace)
            except Exception as exc:  # pragma: no cover - the failure message is the point
                where = f"{page.name}, block at line {line}"
                raise AssertionError(f"{where}: {type(exc).__name__}: {exc}") from exc
    finally:
        os.chdir(cwd)


@pytest.mark.parametrize("page", PAGES, ids=_ids(PAGES))
def test_toml_blocks_load(page: Path) -> None:
    blocks = _blocks(page, "toml")
    if not blocks:
        pytest.skip("no TOML blocks")
    for line, code in blocks:
        where = f"{page.name}, block at line {line}"
        data = tomllib.loads(code)  # every block is valid TOML
        if code.lstrip().startswith("# fragment"):
            continue
        assert "name" in data, f"{where}: a whole scenario needs `name` (else mark it `# fragment`)"
        # A `[formation]` table makes it a formation scenario (docs/scenarios.md).
        loader = nonholo.FormationScenario if "formation" in data else nonholo.Scenario
        scenario = loader.from_toml(code)
        assert scenario.name == data["name"], where


@pytest.mark.parametrize("page", PAGES, ids=_ids(PAGES))
def test_json_blocks_parse(page: Path) -> None:
    for line, code in _blocks(page, "json"):
        try:
            json.loads(code)
        except json.JSONDecodeError as exc:
            raise AssertionError(f"{page.name}, block at line {line}: {exc}") from exc
