"""The report's Markdown read into blocks (:func:`parse_blocks`), for :mod:`~nonholo.report.html`.

The subset the report emits: ATX headings (``#`` … ``######``), paragraphs, GitHub pipe tables
with an alignment row, bullet (``-``, ``*``, ``+``) and numbered (``1.``) lists, fenced code
blocks, block quotes and thematic breaks. Each block keeps its inline Markdown as text; a bold-only
line right above a table (how :func:`~nonholo.report.render_markdown` writes a caption) becomes
that table's caption.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Union

__all__ = ["Block", "Code", "Heading", "ListBlock", "Paragraph", "Quote", "Rule", "Table", "parse_blocks"]


@dataclass
class Heading:
    """``#`` … ``######``: the level and the heading's inline Markdown."""

    level: int
    text: str


@dataclass
class Paragraph:
    """Consecutive non-blank lines that start no other block."""

    lines: list[str]


@dataclass
class Table:
    """A pipe table: header cells, per-column alignment (``"l"``, ``"r"`` or ``"c"``), body rows
    (as wide as the header) and the caption taken from a bold line right above it."""

    header: list[str]
    align: list[str]
    rows: list[list[str]]
    caption: str = ""


@dataclass
class ListBlock:
    """A bullet or numbered list (numbered from ``start``); each item is inline Markdown."""

    ordered: bool
    items: list[str]
    start: int = 1


@dataclass
class Code:
    """A fenced code block: its info string's language and its text, verbatim."""

    language: str
    text: str


@dataclass
class Quote:
    """A block quote: the blocks of its lines with the ``>`` stripped."""

    blocks: list[Block]


@dataclass
class Rule:
    """A thematic break (``---``, ``***``, ``___``)."""


#: Any block :func:`parse_blocks` returns.
Block = Union[Heading, Paragraph, Table, ListBlock, Code, Quote, Rule]

_FENCE = re.compile(r"^\s{0,3}(`{3,}|~{3,})\s*([\w+-]*)")
_HEADING = re.compile(r"^\s{0,3}(#{1,6})\s+(.*?)(?:\s+#+)?\s*$")
_RULE = re.compile(r"^\s{0,3}([-*_])(?:\s*\1){2,}\s*$")
_ITEM = re.compile(r"^\s{0,3}(?:[-*+]|(\d{1,9})[.)])\s+(.*)$")
_QUOTE = re.compile(r"^\s{0,3}>\s?(.*)$")
_ALIGN_CELL = re.compile(r"^\s*(:?)-+(:?)\s*$")
_CELL_SPLIT = re.compile(r"(?<!\\)\|")
#: Whether a block starts at line ``i``, and the reader of a block: ``(block, next line)``.
_Starts = Callable[[list[str], int], bool]
_Parse = Callable[[list[str], int], tuple[Block, int]]

_BOLD_LINE = re.compile(r"^\s*\*\*(?=\S)(.+?)(?<=\S)\*\*\s*$")
_ALIGN = {(False, False): "l", (True, False): "l", (False, True): "r", (True, True): "c"}


def _cells(line: str) -> list[str]:
    """The cells of one pipe-table line (outer pipes optional; ``\\|`` stays for the inline pass)."""
    text = line.strip()
    if text.startswith("|"):
        text = text[1:]
    if text.endswith("|") and not text.endswith("\\|"):
        text = text[:-1]
    return [c.strip() for c in _CELL_SPLIT.split(text)]


def _alignment(line: str) -> list[str] | None:
    """The column alignments of a delimiter row (``:---``, ``---:``, ``:---:``), else ``None``."""
    if "-" not in line or "|" not in line:
        return None
    found = [_ALIGN_CELL.match(c) for c in _cells(line)]
    return [_ALIGN[bool(m[1]), bool(m[2])] for m in found if m] if all(found) else None


def _parse_fence(lines: list[str], i: int) -> tuple[Block, int]:
    opening = _FENCE.match(lines[i])
    assert opening is not None
    marker, body, i = opening[1], [], i + 1
    while i < len(lines) and not lines[i].strip().startswith(marker):
        body.append(lines[i])
        i += 1
    return Code(opening[2], "\n".join(body)), i + 1


def _parse_heading(lines: list[str], i: int) -> tuple[Block, int]:
    m = _HEADING.match(lines[i])
    assert m is not None
    return Heading(len(m[1]), m[2]), i + 1


def _parse_table(lines: list[str], i: int) -> tuple[Block, int]:
    header = _cells(lines[i])
    width = len(header)
    align = ((_alignment(lines[i + 1]) or []) + ["l"] * width)[:width]
    rows, i = [], i + 2
    while i < len(lines) and "|" in lines[i]:
        rows.append((_cells(lines[i]) + [""] * width)[:width])
        i += 1
    return Table(header, align, rows), i


def _parse_quote(lines: list[str], i: int) -> tuple[Block, int]:
    inner = []
    while i < len(lines) and (m := _QUOTE.match(lines[i])):
        inner.append(m[1])
        i += 1
    return Quote(parse_blocks(inner)), i


def _parse_rule(lines: list[str], i: int) -> tuple[Block, int]:
    return Rule(), i + 1


def _parse_list(lines: list[str], i: int) -> tuple[Block, int]:
    first = _ITEM.match(lines[i])
    assert first is not None
    ordered = first[1] is not None
    items: list[str] = []
    while i < len(lines) and lines[i].strip():
        m = _ITEM.match(lines[i])
        if m is not None and (m[1] is not None) == ordered:
            items.append(m[2])
        elif m is None and lines[i][:1].isspace():  # an indented continuation of the last item
            items[-1] += "\n" + lines[i].strip()
        else:
            break
        i += 1
    return ListBlock(ordered, items, int(first[1]) if ordered else 1), i


def _matches(pattern: re.Pattern[str]) -> _Starts:
    return lambda lines, i: pattern.match(lines[i]) is not None


def _is_table(lines: list[str], i: int) -> bool:
    return "|" in lines[i] and i + 1 < len(lines) and _alignment(lines[i + 1]) is not None


def _is_indented(lines: list[str], i: int) -> bool:
    return lines[i].startswith(("    ", "\t")) and bool(lines[i].strip())


def _parse_indented(lines: list[str], i: int) -> tuple[Block, int]:
    """An indented code block (four spaces or a tab), through blank lines inside it."""
    body: list[str] = []
    while i < len(lines) and (_is_indented(lines, i) or not lines[i].strip()):
        body.append(lines[i][4:] if lines[i].startswith("    ") else lines[i][1:])
        i += 1
    while body and not body[-1].strip():
        body.pop()
    return Code("", "\n".join(body)), i


#: The blocks that may interrupt a paragraph, tried in this order.
_INTERRUPTING: tuple[tuple[_Starts, _Parse], ...] = (
    (_matches(_FENCE), _parse_fence),
    (_matches(_HEADING), _parse_heading),
    (_is_table, _parse_table),
    (_matches(_QUOTE), _parse_quote),
    (_matches(_RULE), _parse_rule),
    (_matches(_ITEM), _parse_list),
)

#: How each block starts and how it is read, tried in this order; any other line opens a
#: paragraph. An indented code block cannot interrupt a paragraph (as in CommonMark).
_BLOCK_RULES: tuple[tuple[_Starts, _Parse], ...] = (*_INTERRUPTING, (_is_indented, _parse_indented))


def _parse_paragraph(lines: list[str], i: int) -> tuple[Block, int]:
    para = [lines[i]]
    i += 1
    while i < len(lines) and lines[i].strip() and not any(starts(lines, i) for starts, _ in _INTERRUPTING):
        para.append(lines[i])
        i += 1
    return Paragraph(para), i


def _caption(block: Block) -> str | None:
    """The text of a paragraph that is one bold span (a table caption), else ``None``."""
    if not isinstance(block, Paragraph):
        return None
    m = _BOLD_LINE.match(" ".join(block.lines))
    return m[1] if m is not None and "**" not in m[1] else None


def parse_blocks(lines: list[str]) -> list[Block]:
    """The blocks of Markdown ``lines``, in order (blank lines separate them)."""
    blocks: list[Block] = []
    i = 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        parse = next((p for starts, p in _BLOCK_RULES if starts(lines, i)), _parse_paragraph)
        block, i = parse(lines, i)
        caption = _caption(blocks[-1]) if blocks and isinstance(block, Table) else None
        if isinstance(block, Table) and caption is not None:
            block.caption = caption
            blocks[-1] = block
        else:
            blocks.append(block)
    return blocks
