"""The table model of the report: :class:`Table` (headers and raw cells) and its rendering.

:func:`fmt` formats one cell (floats to 4 significant digits), :func:`render_markdown` and
:func:`render_text` a whole table, as GitHub-flavoured Markdown or padded plain text.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Union

__all__ = ["Cell", "Table", "fmt", "render_markdown", "render_text"]

#: A raw table cell; :func:`fmt` turns it into text.
Cell = Union[str, float, int, bool, None]


@dataclass
class Table:
    """A table as data: a caption, column headers and rows of raw cells."""

    headers: list[str]
    rows: list[list[Cell]] = field(default_factory=list)
    caption: str = ""
    #: Per column, ``"l"`` or ``"r"``; default: first column left, the rest right.
    align: list[str] | None = None

    def alignment(self) -> list[str]:
        """The alignment per column: :attr:`align`, else the first column left, the rest right."""
        return self.align or ["l"] + ["r"] * (len(self.headers) - 1)


def fmt(value: Cell, digits: int = 4) -> str:
    """A cell as text: floats to ``digits`` significant digits, ``None`` as an em dash."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "n/a"
        if math.isinf(value):
            return "∞" if value > 0 else "−∞"
        if value == 0.0:
            return "0"
        return f"{value:.{digits}g}"
    return str(value)


def _md_escape(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_markdown(table: Table, digits: int = 4) -> str:
    """A GitHub-flavoured Markdown table (with its caption in bold above it, if any)."""
    cells = [[_md_escape(fmt(c, digits)) for c in row] for row in table.rows]
    sep = {"l": ":---", "r": "---:", "c": ":---:"}
    lines = []
    if table.caption:
        lines += [f"**{_md_escape(table.caption)}**", ""]
    lines.append("| " + " | ".join(_md_escape(h) for h in table.headers) + " |")
    lines.append("| " + " | ".join(sep[a] for a in table.alignment()) + " |")
    lines += ["| " + " | ".join(row) + " |" for row in cells]
    return "\n".join(lines) + "\n"


def render_text(table: Table, digits: int = 4) -> str:
    """A plain-text table with padded columns, for a terminal."""
    cells = [[fmt(c, digits) for c in row] for row in table.rows]
    widths = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(table.headers)]

    def line(values: Sequence[str]) -> str:
        parts = [v.ljust(w) if a == "l" else v.rjust(w) for v, w, a in zip(values, widths, table.alignment())]
        return "  ".join(parts).rstrip()

    out = [line(table.headers), line(["-" * w for w in widths])] + [line(r) for r in cells]
    if table.caption:
        out.insert(0, table.caption)
    return "\n".join(out) + "\n"
