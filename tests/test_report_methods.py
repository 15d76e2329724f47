"""The report's methods appendix: every method page of docs/ under one heading, headings moved
down (never inside code), and the indented code blocks those pages use."""

from __future__ import annotations

from pathlib import Path

from nonholo.report import blocks
from nonholo.report.methods import METHOD_PAGES, METHODS_HEADING, _demoted, docs_dir, methods_markdown


def test_every_method_page_is_in_the_appendix() -> None:
    docs = docs_dir()
    assert docs is not None and (docs / "mpc.md").is_file()
    md = methods_markdown()
    assert md.startswith(f"## {METHODS_HEADING}")
    for _title, page in METHOD_PAGES:
        first = (docs / page).read_text(encoding="utf-8").splitlines()[0]
        assert first.startswith("# ")
        assert "\n##" + first + "\n" in md, page  # the page title, two levels down
    # no heading of a page outranks the appendix
    heads = [b for b in blocks.parse_blocks(md.splitlines()) if isinstance(b, blocks.Heading)]
    assert heads[0].level == 2 and all(h.level >= 3 for h in heads[1:])


def test_headings_move_down_outside_code_only(tmp_path: Path) -> None:
    text = "# Title\n\n## Part\n\n```python\n# a comment\n```\n\n###### deep\n"
    assert _demoted(text, 2) == "### Title\n\n#### Part\n\n```python\n# a comment\n```\n\n###### deep\n"
    assert "installed wheel" in methods_markdown(tmp_path / "nowhere")


def test_indented_code_is_code_but_does_not_interrupt_a_paragraph() -> None:
    lines = ["closed form,", "", "    d = max(a, b),", "", "    s = d - r", "", "after", "    still text"]
    parsed = blocks.parse_blocks(lines)
    assert [type(b).__name__ for b in parsed] == ["Paragraph", "Code", "Paragraph"]
    code = parsed[1]
    assert isinstance(code, blocks.Code) and code.text == "d = max(a, b),\n\ns = d - r"
