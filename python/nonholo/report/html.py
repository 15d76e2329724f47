"""The report as one self-contained HTML page: :func:`render_html` turns the report's Markdown into
an HTML document with no external reference; :func:`write_html` writes it to disk.

The blocks come from :func:`~nonholo.report.blocks.parse_blocks`; inline markup is ``code``,
``**bold**``, ``*italic*``, ``[links](#anchor)``, ``![images](file.png)`` and backslash escapes
(:data:`INLINE_RULES`). Every piece of text is escaped, raw HTML included. Images are read from
disk (paths relative to ``base_dir``) and embedded as base64 ``data:`` URIs; a file that cannot be
read keeps its alt text beside a visible note. Headings get GitHub's anchors as ids (so the
overview table's ``#anchor`` links resolve), a table of contents links to every ``##`` section,
and a small inline style sheet (:data:`CSS`) sets the tables: alignment from the Markdown,
tabular figures, a sticky header row, zebra rows.

The page links out only to ``http(s)://`` and ``mailto:`` addresses (citations); a relative link to
a file is shown as its text and path.
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import unquote

from ..errors import ParameterError, UnsupportedError
from .blocks import Block, Code, Heading, ListBlock, Paragraph, Quote, Rule, Table, parse_blocks
from .tables import _anchor

__all__ = [
    "CSS",
    "IMAGE_TYPES",
    "INLINE_RULES",
    "InlineRule",
    "heading_id",
    "markdown_to_html",
    "render_html",
    "write_html",
]

#: MIME type of each image suffix that is embedded; other files are not images to the report.
IMAGE_TYPES: dict[str, str] = {
    ".png": "image/png",
    ".gif": "image/gif",
    ".jpg": "image/jpeg",
    ".jpeg": "image/jpeg",
    ".webp": "image/webp",
    ".svg": "image/svg+xml",
}

#: The page's whole style sheet, inlined in ``<head>``.
CSS = """
body { margin: 0; color: #1f2328; background: #fff;
  font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", sans-serif; }
main { max-width: 1200px; margin: 0 auto; padding: 1rem 1.5rem 3rem; }
h1, h2, h3, h4, h5, h6 { line-height: 1.25; margin: 1.6em 0 0.6em; }
h2 { border-bottom: 1px solid #d0d7de; padding-bottom: 0.3em; }
a { color: #0969da; }
code, pre { font-family: ui-monospace, SFMono-Regular, Menlo, Consolas, monospace; font-size: 0.9em;
  background: #f6f8fa; border-radius: 4px; }
code { padding: 0.1em 0.3em; }
pre { padding: 0.8em 1em; overflow-x: auto; }
pre code { padding: 0; background: none; }
blockquote { margin: 0 0 1em; padding: 0 1em; color: #59636e; border-left: 0.25em solid #d0d7de; }
.table-wrap { overflow: auto; max-height: 85vh; margin: 0 0 1.2em; border: 1px solid #d0d7de;
  border-radius: 4px; }
table { border-collapse: collapse; font-size: 0.88em; min-width: 100%; }
caption { caption-side: top; text-align: left; font-weight: 600; padding: 0.5em 0.6em; }
th, td { padding: 0.3em 0.6em; border-bottom: 1px solid #e1e4e8; vertical-align: top; }
thead th { position: sticky; top: 0; z-index: 1; background: #eef1f4; border-bottom: 1px solid #d0d7de; }
tbody tr:nth-child(even) { background: #f6f8fa; }
tbody tr:hover { background: #fff8c5; }
.l { text-align: left; }
.r { text-align: right; }
.c { text-align: center; }
td.num { font-variant-numeric: tabular-nums; white-space: nowrap; }
img { max-width: 100%; height: auto; }
figure { margin: 1em 0; }
figcaption { color: #59636e; font-size: 0.9em; }
.missing { display: inline-block; padding: 0.5em 1em; border: 1px dashed #cf222e; color: #cf222e;
  background: #fff5f5; }
.file-ref { color: #59636e; }
nav.toc { margin: 1em 0 2em; padding: 0.6em 1.2em; background: #f6f8fa; border-radius: 4px; }
nav.toc p { margin: 0.3em 0; font-weight: 600; }
nav.toc ol { margin: 0.3em 0; padding-left: 1.6em; columns: 2 22em; }
""".strip()


@dataclass
class _Context:
    """What rendering needs besides the text: where images live, the heading ids taken so far and
    the ``(id, text)`` of every ``##`` heading (the table of contents)."""

    base_dir: Path
    ids: set[str] = field(default_factory=set)
    sections: list[tuple[str, str]] = field(default_factory=list)


# --- inline -----------------------------------------------------------------------------------


def _text(text: str) -> str:
    """Element content, escaped (``&``, ``<``, ``>``; quotes need no escape outside attributes)."""
    return html.escape(text, quote=False)


def _is_external(url: str) -> bool:
    return re.match(r"^(https?://|mailto:)", url, re.I) is not None


def _missing(alt: str, src: str, why: str) -> str:
    note = f"[image {why}: {alt or 'no description'} — {src}]"
    return f'<span class="missing" role="img" aria-label="{html.escape(alt)}">{_text(note)}</span>'


def _image(ctx: _Context, alt: str, src: str) -> str:
    """An ``<img>`` with the file embedded as a ``data:`` URI, or the alt text and a note."""
    if src.startswith("data:image/"):
        return f'<img src="{html.escape(src)}" alt="{html.escape(alt)}">'
    if re.match(r"^[a-z][a-z0-9+.-]*:", src, re.I):  # a URL: the page would not be self-contained
        return _missing(alt, src, "not embedded (external)")
    path = ctx.base_dir / unquote(src)
    mime = IMAGE_TYPES.get(path.suffix.lower())
    if mime is None:
        return _missing(alt, src, "not embedded (not an image type)")
    try:
        data = path.read_bytes()
    except OSError:
        return _missing(alt, src, "missing")
    uri = f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"
    return f'<img src="{uri}" alt="{html.escape(alt)}">'


def _link(ctx: _Context, text: str, href: str) -> str:
    label = _inline(ctx, text)
    if href.startswith("#") or _is_external(href):
        return f'<a href="{html.escape(href)}">{label}</a>'
    return f'{label} <span class="file-ref">({_text(href)})</span>'


@dataclass(frozen=True)
class InlineRule:
    """One kind of inline markup: its pattern, its HTML and its plain text (for ids and the
    table of contents)."""

    name: str
    pattern: re.Pattern[str]
    html: Callable[[_Context, re.Match[str]], str]
    text: Callable[[re.Match[str]], str]


#: The inline markup, tried at each position: the earliest match wins, ties go to the rule listed
#: first (code spans first: nothing inside them is markup).
INLINE_RULES: tuple[InlineRule, ...] = (
    InlineRule(
        "code",
        re.compile(r"(`+)(.+?)\1"),
        lambda ctx, m: f"<code>{_text(m[2].strip())}</code>",
        lambda m: m[2].strip(),
    ),
    InlineRule("escape", re.compile(r"\\([!-/:-@\[-`{-~])"), lambda ctx, m: _text(m[1]), lambda m: m[1]),
    InlineRule(
        "image",
        re.compile(r"!\[([^\]]*)\]\(\s*([^)\s]*)\s*\)"),
        lambda ctx, m: _image(ctx, _plain(m[1]), m[2]),
        lambda m: _plain(m[1]),
    ),
    InlineRule(
        "link",
        re.compile(r"\[((?:\\.|[^\]\\])+)\]\(\s*([^)\s]+)\s*\)"),
        lambda ctx, m: _link(ctx, m[1], m[2]),
        lambda m: _plain(m[1]),
    ),
    InlineRule(
        "strong",
        re.compile(r"\*\*(?=\S)(.+?)(?<=\S)\*\*"),
        lambda ctx, m: f"<strong>{_inline(ctx, m[1])}</strong>",
        lambda m: _plain(m[1]),
    ),
    InlineRule(
        "em",
        re.compile(r"\*(?=[^\s*])(.+?)(?<=[^\s*])\*"),
        lambda ctx, m: f"<em>{_inline(ctx, m[1])}</em>",
        lambda m: _plain(m[1]),
    ),
)

_IMAGE = next(r.pattern for r in INLINE_RULES if r.name == "image")


def _tokens(text: str) -> Iterator[tuple[str, InlineRule | None, re.Match[str] | None]]:
    """``(text, rule, match)`` pieces of ``text``: the plain text before each match, then the match
    (``None`` after the last piece)."""
    pos = 0
    while pos < len(text):
        found = [(m, rule) for rule in INLINE_RULES if (m := rule.pattern.search(text, pos))]
        if not found:
            break
        m, rule = min(found, key=lambda f: f[0].start())  # min keeps the first of equal starts
        yield text[pos : m.start()], rule, m
        pos = m.end()
    yield text[pos:], None, None


def _inline(ctx: _Context, text: str) -> str:
    """Inline Markdown as escaped HTML (a line break inside a paragraph is a space)."""
    out = []
    for plain, rule, m in _tokens(text):
        out.append(_text(plain))
        if rule is not None and m is not None:
            out.append(rule.html(ctx, m))
    return "".join(out).replace("\n", " ")


def _plain(text: str) -> str:
    """Inline Markdown reduced to its text: the alt or label of images and links, markers dropped."""
    out = []
    for plain, rule, m in _tokens(text):
        out.append(plain)
        if rule is not None and m is not None:
            out.append(rule.text(m))
    return "".join(out).replace("\n", " ")


def heading_id(text: str, taken: set[str]) -> str:
    """The id of a heading of inline Markdown ``text``: GitHub's anchor of its plain text (what the
    overview table links to), with ``-1``, ``-2``, … appended while taken; adds it to ``taken``."""
    base = _anchor(_plain(text)) or "section"
    anchor, n = base, 0
    while anchor in taken:
        n += 1
        anchor = f"{base}-{n}"
    taken.add(anchor)
    return anchor


# --- blocks -----------------------------------------------------------------------------------

#: Cells set in tabular figures: numbers as :func:`~nonholo.report.fmt` writes them, ∞, n/a, —.
_NUMBER = re.compile(r"^[−+-]?(\d+(\.\d*)?|\.\d+)([eE][−+-]?\d+)?$|^[−+-]?∞$|^n/a$|^—$")


def _heading(ctx: _Context, block: Heading) -> str:
    anchor = heading_id(block.text, ctx.ids)
    if block.level == 2:
        ctx.sections.append((anchor, _plain(block.text)))
    return f'<h{block.level} id="{html.escape(anchor)}">{_inline(ctx, block.text)}</h{block.level}>'


def _figure(ctx: _Context, line: str) -> str:
    m = _IMAGE.fullmatch(line.strip())
    assert m is not None
    alt = _plain(m[1])
    caption = f"<figcaption>{_text(alt)}</figcaption>" if alt else ""
    return f"<figure>{_image(ctx, alt, m[2])}{caption}</figure>"


def _paragraph(ctx: _Context, block: Paragraph) -> str:
    if all(_IMAGE.fullmatch(line.strip()) for line in block.lines):  # figures, one per line
        return "\n".join(_figure(ctx, line) for line in block.lines)
    return f"<p>{_inline(ctx, chr(10).join(line.strip() for line in block.lines))}</p>"


def _cell(ctx: _Context, tag: str, text: str, align: str) -> str:
    cls = f"{align} num" if tag == "td" and _NUMBER.match(text) else align
    return f'<{tag} class="{cls}">{_inline(ctx, text)}</{tag}>'


def _table(ctx: _Context, block: Table) -> str:
    caption = f"<caption>{_inline(ctx, block.caption)}</caption>" if block.caption else ""
    head = "".join(_cell(ctx, "th", h, a) for h, a in zip(block.header, block.align))
    rows = [
        "<tr>" + "".join(_cell(ctx, "td", c, a) for c, a in zip(row, block.align)) + "</tr>"
        for row in block.rows
    ]
    return (
        f'<div class="table-wrap"><table>{caption}\n<thead><tr>{head}</tr></thead>\n'
        f"<tbody>\n{chr(10).join(rows)}\n</tbody></table></div>"
    )


def _list(ctx: _Context, block: ListBlock) -> str:
    items = "\n".join(f"<li>{_inline(ctx, item)}</li>" for item in block.items)
    if not block.ordered:
        return f"<ul>\n{items}\n</ul>"
    start = f' start="{block.start}"' if block.start != 1 else ""
    return f"<ol{start}>\n{items}\n</ol>"


def _code(ctx: _Context, block: Code) -> str:
    cls = f' class="language-{html.escape(block.language)}"' if block.language else ""
    return f"<pre><code{cls}>{_text(block.text)}</code></pre>"


def _quote(ctx: _Context, block: Quote) -> str:
    return "<blockquote>\n" + "\n".join(_block(ctx, b) for b in block.blocks) + "\n</blockquote>"


def _rule(ctx: _Context, block: Rule) -> str:
    return "<hr>"


#: The HTML of each kind of block.
_RENDERERS: dict[type, Callable[[_Context, Any], str]] = {
    Heading: _heading,
    Paragraph: _paragraph,
    Table: _table,
    ListBlock: _list,
    Code: _code,
    Quote: _quote,
    Rule: _rule,
}


def _block(ctx: _Context, block: Block) -> str:
    return _RENDERERS[type(block)](ctx, block)


# --- the document -----------------------------------------------------------------------------


def markdown_to_html(markdown: str, base_dir: str | Path = ".") -> str:
    """The HTML of ``markdown``'s blocks, without a table of contents or a ``<html>`` wrapper;
    images are read relative to ``base_dir``."""
    ctx = _Context(Path(base_dir))
    return "\n".join(_block(ctx, b) for b in parse_blocks(markdown.splitlines()))


def _toc(sections: list[tuple[str, str]]) -> str:
    items = "\n".join(
        f'<li><a href="#{html.escape(anchor)}">{_text(text)}</a></li>' for anchor, text in sections
    )
    return f'<nav class="toc" aria-label="Contents"><p>Contents</p>\n<ol>\n{items}\n</ol></nav>'


def render_html(markdown: str, base_dir: str | Path = ".", *, title: str | None = None) -> str:
    """``markdown`` as one self-contained HTML document: the inline :data:`CSS`, images read from
    ``base_dir`` and embedded as ``data:`` URIs, a table of contents of the ``##`` sections (after
    a leading ``#`` heading), and ``title`` (default: the first heading's text) as ``<title>``.

    Raises :class:`~nonholo.errors.UnsupportedError` if ``markdown`` is not a string and
    :class:`~nonholo.errors.ParameterError` if ``base_dir`` is not a directory.
    """
    if not isinstance(markdown, str):
        raise UnsupportedError(f"`markdown` must be a str, got {type(markdown).__name__}")
    base = Path(base_dir)
    if not base.is_dir():
        raise ParameterError(f"`base_dir` must be a directory (images are read from it), got {base}")
    ctx = _Context(base)
    blocks = parse_blocks(markdown.splitlines())
    body = [_block(ctx, b) for b in blocks]
    if ctx.sections:
        leading = bool(blocks) and isinstance(blocks[0], Heading) and blocks[0].level == 1
        body.insert(1 if leading else 0, _toc(ctx.sections))
    if title is None:
        first = next((b for b in blocks if isinstance(b, Heading)), None)
        title = _plain(first.text) if first is not None else "report"
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        '<meta name="generator" content="nonholo">\n'
        f"<title>{_text(title)}</title>\n<style>\n{CSS}\n</style>\n</head>\n<body>\n<main>\n"
        + "\n".join(body)
        + "\n</main>\n</body>\n</html>\n"
    )


def write_html(markdown: str, path: str | Path, *, title: str | None = None) -> Path:
    """Writes :func:`render_html` of ``markdown`` to ``path`` (images read relative to its folder,
    which is made if needed); returns ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render_html(markdown, path.parent, title=title), encoding="utf-8")
    return path
