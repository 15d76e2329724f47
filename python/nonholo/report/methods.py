"""The report's appendix of methods: each method's page of ``docs/`` (its equations, in the
repository's own words, with the source paper and equation numbers), so the report stands
alone. The pages are read from the ``docs/`` folder of the checkout the package runs from; an
installed wheel has none, and the appendix then says where to find them."""

from __future__ import annotations

import re
from pathlib import Path

__all__ = ["METHODS_HEADING", "METHOD_PAGES", "docs_dir", "methods_markdown"]

#: The heading of the appendix.
METHODS_HEADING = "Methods (the equations behind every section)"

#: ``(title, page)`` of every method, in the order the report runs them.
METHOD_PAGES: tuple[tuple[str, str], ...] = (
    ("Potential fields and FL + APF", "potential.md"),
    ("MPC tracking with APF avoidance", "mpc.md"),
    ("Nonlinear MPC and the safety filter", "nmpc.md"),
    ("The spherical robot", "spherical.md"),
    ("Leader–follower formations", "formation.md"),
    ("Fuzzy inference", "fuzzy.md"),
)

_HEADING = re.compile(r"^(#{1,5}) ", re.MULTILINE)
_FENCE = re.compile(r"^```.*?^```", re.MULTILINE | re.DOTALL)


def docs_dir() -> Path | None:
    """The ``docs/`` folder of the checkout this package runs from, if there is one."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        candidate = parent / "docs"
        if (candidate / "mpc.md").is_file() and (parent / "pyproject.toml").is_file():
            return candidate
    return None


def _demoted(text: str, levels: int) -> str:
    """``text`` with every Markdown heading outside code fences moved down ``levels`` levels
    (``#`` becomes ``###`` for 2), at most ``######``."""

    def demote(block: str) -> str:
        return _HEADING.sub(lambda m: "#" * min(len(m.group(1)) + levels, 6) + " ", block)

    out, last = [], 0
    for fence in _FENCE.finditer(text):
        out.append(demote(text[last : fence.start()]))
        out.append(fence.group(0))
        last = fence.end()
    out.append(demote(text[last:]))
    return "".join(out)


def methods_markdown(docs: Path | None = None) -> str:
    """The appendix: every :data:`METHOD_PAGES` page, its headings moved under the appendix's
    ``##`` (the page title becomes a ``###``). Without a ``docs/`` folder, one paragraph
    pointing to the repository."""
    docs = docs_dir() if docs is None else docs
    parts = [f"## {METHODS_HEADING}", ""]
    if docs is None or not docs.is_dir():
        parts += [
            "The method pages (`docs/*.md`: potential fields, MPC + APF, NMPC, the spherical robot, "
            "formations, fuzzy inference) ship with the repository, not with an installed wheel; "
            "run the demo from a checkout to include them here.",
            "",
        ]
        return "\n".join(parts)
    parts += [
        "Each method's page of the repository's `docs/`, as written there: the equations in our "
        "own words, the source paper and its equation numbers, what the tests show.",
        "",
    ]
    for title, page in METHOD_PAGES:
        path = docs / page
        if not path.is_file():
            parts += [f"### {title}", "", f"(`docs/{page}` is missing from this checkout.)", ""]
            continue
        parts += [_demoted(path.read_text(encoding="utf-8"), 2).rstrip(), ""]
    return "\n".join(parts)
