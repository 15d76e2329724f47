"""The self-contained ``report.html``: the Markdown converter on small inputs, then a real demo run
whose page is parsed back (embedded figures, no outside references, the table numbers equal to
``results.json``)."""

from __future__ import annotations

import base64
import io
import json
import math
import re
import sys
from html.parser import HTMLParser
from pathlib import Path

import pytest

from nonholo import cli, report
from nonholo.errors import ParameterError, UnsupportedError
from nonholo.report import STATISTICS, fmt, render_html
from nonholo.report.html import markdown_to_html

sys.path.insert(0, str(Path(__file__).parent))
from test_report import fake_result  # the shared hand-made ScenarioResult

PIL = pytest.importorskip("PIL.Image")

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
GIF_MAGICS = (b"GIF87a", b"GIF89a")


class Page(HTMLParser):
    """What the tests read from a page: every tag's attributes, the ids, the headings, the text of
    ``<title>`` and every table as ``{"caption", "header", "rows", "classes"}``."""

    def __init__(self, text: str) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict[str, str]]] = []
        self.ids: list[str] = []
        self.headings: list[tuple[str, str, str]] = []  # (tag, id, text)
        self.tables: list[dict] = []
        self.title = ""
        self._open: list[str] = []
        self._text: list[str] | None = None
        self._cell_class = ""
        self._heading: tuple[str, str] | None = None
        self.feed(text)
        self.close()

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        self.tags.append((tag, a))
        if "id" in a:
            self.ids.append(a["id"])
        if tag not in ("img", "meta", "br", "hr"):
            self._open.append(tag)
        if tag == "table":
            self.tables.append({"caption": "", "header": [], "rows": [], "classes": []})
        elif tag == "tr" and self.tables:
            self.tables[-1]["rows"].append([])
            self.tables[-1]["classes"].append([])
        elif tag in ("th", "td", "caption", "title") or re.fullmatch(r"h[1-6]", tag):
            self._text = []
            self._cell_class = a.get("class", "")
            if tag.startswith("h") and tag != "th":
                self._heading = (tag, a.get("id", ""))

    def handle_endtag(self, tag: str) -> None:
        if self._open and self._open[-1] == tag:
            self._open.pop()
        if self._text is None or tag not in ("th", "td", "caption", "title", "h1", "h2", "h3", "h4"):
            return
        text, self._text = "".join(self._text).strip(), None
        if tag == "title":
            self.title = text
        elif tag == "caption":
            self.tables[-1]["caption"] = text
        elif tag == "th":
            self.tables[-1]["header"].append(text)
        elif tag == "td":
            self.tables[-1]["rows"][-1].append(text)
            self.tables[-1]["classes"][-1].append(self._cell_class)
        elif self._heading is not None:
            self.headings.append((*self._heading, text))
            self._heading = None

    def handle_data(self, data: str) -> None:
        if self._text is not None:
            self._text.append(data)

    def body_rows(self, table: dict) -> list[list[str]]:
        """The rows of ``table`` that hold ``<td>`` cells (the header row holds ``<th>``)."""
        return [r for r in table["rows"] if r]

    def attrs(self, name: str) -> list[str]:
        return [a[name] for _, a in self.tags if name in a]


def _tiny_png(path: Path, size: tuple[int, int] = (3, 2)) -> bytes:
    PIL.new("RGB", size, (200, 30, 30)).save(path, format="PNG")
    return path.read_bytes()


def _decoded(src: str) -> tuple[str, bytes]:
    m = re.fullmatch(r"data:(image/[a-z+]+);base64,([A-Za-z0-9+/=]+)", src)
    assert m is not None, src[:80]
    return m[1], base64.b64decode(m[2], validate=True)


# --- the converter ----------------------------------------------------------------------------


def test_table_alignment_caption_and_numbers() -> None:
    md = (
        "**Errors, robot 0**\n\n"
        "|  | FL e_x | note |\n"
        "| :--- | ---: | :---: |\n"
        "| RMS | 0.114 | max \\|τ\\| |\n"
        "| Max | not settled | — |\n"
    )
    page = Page(markdown_to_html(md))
    (table,) = page.tables
    assert table["caption"] == "Errors, robot 0"  # the bold line above became the caption
    assert table["header"] == ["", "FL e_x", "note"]
    assert page.body_rows(table) == [["RMS", "0.114", "max |τ|"], ["Max", "not settled", "—"]]
    # alignment from the delimiter row; numbers also set in tabular figures
    assert table["classes"][1:] == [["l", "r num", "c"], ["l", "r", "c num"]]
    assert "<p>" not in markdown_to_html(md), "the caption is not also a paragraph"


def test_rows_are_as_wide_as_the_header() -> None:
    page = Page(markdown_to_html("| a | b | c |\n| --- | --- | --- |\n| 1 |\n| 1 | 2 | 3 | 4 |\n"))
    assert page.body_rows(page.tables[0]) == [["1", "", ""], ["1", "2", "3"]]


def test_image_embedded_as_data_uri(tmp_path: Path) -> None:
    png = _tiny_png(tmp_path / "fig.png")
    sub = tmp_path / "figs"
    sub.mkdir()
    (sub / "anim.gif").write_bytes(b"")
    PIL.new("P", (4, 4)).save(sub / "anim.gif", format="GIF")
    md = "![paths: <robot> & co](fig.png)\n\n![animated](figs/anim.gif)\n"
    page = Page(markdown_to_html(md, tmp_path))
    imgs = [a for tag, a in page.tags if tag == "img"]
    assert [a["alt"] for a in imgs] == ["paths: <robot> & co", "animated"]
    assert _decoded(imgs[0]["src"]) == ("image/png", png)
    mime, gif = _decoded(imgs[1]["src"])
    assert mime == "image/gif" and gif == (sub / "anim.gif").read_bytes() and gif[:6] in GIF_MAGICS
    # an image alone on its line is a figure captioned with its alt text
    html = markdown_to_html(md, tmp_path)
    assert html.count("<figure>") == 2 and "<figcaption>paths: &lt;robot&gt; &amp; co</figcaption>" in html


def test_missing_image_keeps_alt_and_a_note(tmp_path: Path) -> None:
    html = markdown_to_html("![the paths](gone.png)\n\n![a text file](notes.txt)\n", tmp_path)
    assert "<img" not in html
    assert html.count('class="missing"') == 2
    assert "the paths" in html and "gone.png" in html and "missing" in html
    assert "not an image type" in html and "notes.txt" in html


def test_external_image_is_not_fetched() -> None:
    html = markdown_to_html("![logo](https://example.org/logo.png)\n")
    assert "<img" not in html and "not embedded (external)" in html and "src=" not in html


def test_text_is_escaped() -> None:
    md = (
        "# A <b>bold</b> & title\n\n"
        "x < y && `a<b>` <script>alert(1)</script>\n\n"
        "| <td> | & |\n| --- | --- |\n| 1 < 2 | a&b |\n"
    )
    html = render_html(md)
    assert "<script>" not in html and "<b>" not in html and "<td> " not in html
    assert "x &lt; y &amp;&amp; <code>a&lt;b&gt;</code> &lt;script&gt;" in html
    assert "<title>A &lt;b&gt;bold&lt;/b&gt; &amp; title</title>" in html
    page = Page(html)
    assert page.title == "A <b>bold</b> & title"
    assert page.tables[0]["header"] == ["<td>", "&"] and page.body_rows(page.tables[0]) == [["1 < 2", "a&b"]]


def test_inline_markup() -> None:
    html = markdown_to_html(
        "A **bold** word, an *italic* one (*Sci. Rep.* 15), `e_x * 2` and snake_case_names; "
        "a [section](#mpc-apf-circle), a [paper](https://doi.org/10.1/x) and [a file](docs/cli.md). "
        "Literal \\*stars\\* and 2 * 3 * 4."
    )
    assert "<strong>bold</strong>" in html and "<em>italic</em>" in html and "<em>Sci. Rep.</em>" in html
    assert "<code>e_x * 2</code>" in html and "snake_case_names" in html
    assert '<a href="#mpc-apf-circle">section</a>' in html
    assert '<a href="https://doi.org/10.1/x">paper</a>' in html
    assert "a file <span" in html and "(docs/cli.md)" in html and 'href="docs' not in html
    assert "Literal *stars* and 2 * 3 * 4." in html


def test_headings_get_ids_and_a_table_of_contents() -> None:
    md = (
        "# nonholo demo report\n\nIntro.\n\n"
        "## mpc-apf-circle\n\ntext\n\n### Detail: *one*\n\n"
        "## The paper's claims in this reproduction\n\n"
        "## Leader–follower formations (formation report, reconstructed)\n\n"
        "## mpc-apf-circle\n\n#### Deep\n"
    )
    page = Page(render_html(md))
    assert page.headings == [
        ("h1", "nonholo-demo-report", "nonholo demo report"),
        ("h2", "mpc-apf-circle", "mpc-apf-circle"),
        ("h3", "detail-one", "Detail: one"),
        ("h2", "the-papers-claims-in-this-reproduction", "The paper's claims in this reproduction"),
        ("h2", "leaderfollower-formations-formation-report-reconstructed", page.headings[4][2]),
        ("h2", "mpc-apf-circle-1", "mpc-apf-circle"),
        ("h4", "deep", "Deep"),
    ]
    assert len(set(page.ids)) == len(page.ids), "ids are unique"
    toc = [h for _, a in page.tags if (h := a.get("href", "")).startswith("#")]
    assert toc == ["#" + i for t, i, _ in page.headings if t == "h2"]
    assert page.title == "nonholo demo report"
    html = render_html(md)
    assert html.index("</h1>") < html.index('<nav class="toc"') < html.index("<p>Intro.</p>")


def test_lists_code_quotes_and_rules() -> None:
    md = (
        "- (a) lower RMS: holds in 3 of 3\n- (b) *lower* torques\n  continued here\n\n"
        "3. third\n4. fourth\n\n"
        "```python\nif a < b and c > d:\n    print('**not bold**')\n```\n\n"
        "> quoted **text**\n> - item\n\n---\n"
    )
    html = markdown_to_html(md)
    assert (
        "<ul>\n<li>(a) lower RMS: holds in 3 of 3</li>\n<li>(b) <em>lower</em> torques continued here</li>"
        in html
    )
    assert '<ol start="3">\n<li>third</li>\n<li>fourth</li>\n</ol>' in html
    code = "if a &lt; b and c &gt; d:\n    print('**not bold**')"  # verbatim, only escaped
    assert f'<pre><code class="language-python">{code}</code></pre>' in html
    assert (
        "<blockquote>\n<p>quoted <strong>text</strong></p>\n<ul>\n<li>item</li>\n</ul>\n</blockquote>" in html
    )
    assert html.endswith("<hr>")


def test_bad_input_raises_typed_errors(tmp_path: Path) -> None:
    with pytest.raises(UnsupportedError, match="markdown"):
        render_html(b"# bytes")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="base_dir"):
        render_html("# x", tmp_path / "nowhere")


def test_write_report_writes_the_html_beside_the_markdown(tmp_path: Path) -> None:
    path = report.write_report([fake_result("circle")], tmp_path, plots=False, title="T & t")
    page = Page((tmp_path / "report.html").read_text(encoding="utf-8"))
    assert path == tmp_path / "report.md" and page.title == "T & t"
    assert ("h2", "circle", "circle") in page.headings
    assert any(t["caption"].startswith("Tracking error") for t in page.tables)


# --- a real demo run --------------------------------------------------------------------------

#: Fast built-ins (seconds) with the partition slices, mode table and figures, and a formation section.
SCENARIOS = ("mpc-apf-circle", "formation-sharp-turn")

#: Summary-table header -> ``results.json`` metric key (``report.tables.summary_table``).
SUMMARY_KEYS = {
    "final error [m]": "final_error",
    "max error [m]": "max_error",
    "settling time [s]": "settling_time",
    "control effort": "control_effort",
    "Δu RMS": "delta_u_rms",
    "halted": "halted",
    "collisions": "collisions",
    "min clearance [m]": "min_clearance",
    "robot collisions": "robot_collisions",
    "min robot clearance [m]": "min_robot_clearance",
}


def _summary_cell(key: str, value: float) -> str:
    """A metric as ``summary_table`` + ``fmt`` write it."""
    if key == "halted":
        return fmt(bool(value))
    if key in ("collisions", "robot_collisions") and math.isfinite(value):
        return fmt(int(value))
    if key == "settling_time" and not math.isfinite(value):
        return "not settled"
    return fmt(float(value))


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("demo")
    argv = ["demo", "--out", str(out), "-q"]
    for name in SCENARIOS:
        argv += ["--only", name]
    assert cli.main(argv) == 0
    return out


def test_demo_page_is_self_contained(demo: Path) -> None:
    text = (demo / "report.html").read_text(encoding="utf-8")
    page = Page(text)
    assert page.title == "nonholo demo report"
    assert not any(tag in ("script", "link", "iframe", "object") for tag, _ in page.tags)
    # every reference stays in the page: anchors, data: URIs, or citations on the web
    for name in ("src", "href", "srcset", "poster", "data"):
        for url in page.attrs(name):
            assert re.match(r"#|data:|https?://", url), f"{name}={url[:60]}"
    ids = set(page.ids)
    for href in page.attrs("href"):
        if href.startswith("#"):
            assert href[1:] in ids, f"dangling link {href}"
    # one <img> per Markdown image, in order, each the very bytes of its file, a real PNG/GIF
    markdown = (demo / "report.md").read_text(encoding="utf-8")
    files = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", markdown)
    srcs = [a["src"] for tag, a in page.tags if tag == "img"]
    assert len(files) >= 7 and len(srcs) == len(files)  # 4 of the scenario, 2 partition slices, 1 formation
    for name, src in zip(files, srcs):
        mime, data = _decoded(src)
        assert data == (demo / name).read_bytes(), name
        assert data[:8] == PNG_MAGIC if mime == "image/png" else data[:6] in GIF_MAGICS
        with PIL.open(io.BytesIO(data)) as image:
            assert image.format == mime.split("/")[1].upper() and image.size[0] > 0 and image.size[1] > 0
    # the contents list every ## section of the Markdown
    sections = [h for h in re.findall(r"^## (.+)$", markdown, re.M)]
    assert [t for tag, _, t in page.headings if tag == "h2"] == sections
    assert "Explicit MPC partition" in sections and "mpc-apf-circle" in sections
    toc_links = [a["href"] for tag, a in page.tags if tag == "a"][: len(sections)]
    assert toc_links == ["#" + i for tag, i, _ in page.headings if tag == "h2"]


def test_demo_tables_show_the_numbers_of_results_json(demo: Path) -> None:
    doc = json.loads((demo / "results.json").read_text(encoding="utf-8"))
    (scenario,) = [s for s in doc["scenarios"] if s["scenario"] == "mpc-apf-circle"]
    runs = {(r["controller"], r["robot"]): r["metrics"] for r in scenario["runs"]}
    assert len(runs) == 3
    page = Page((demo / "report.html").read_text(encoding="utf-8"))
    prefix = dict(STATISTICS)
    checked = {"error": 0, "input": 0, "max |u|": 0, "summary": 0}

    for table in page.tables:
        caption = table["caption"]
        robot = re.search(r", robot (\d+)$", caption)
        if caption.startswith(("Tracking error", "Inputs")) and robot is not None:
            kind = "error" if caption.startswith("Tracking") else "input"
            for row in page.body_rows(table):
                for header, cell in zip(table["header"][1:], row[1:]):
                    controller, column = header.rsplit(" ", 1)
                    name = {"e_x": "ex", "e_y": "ey"}.get(column, column) if kind == "error" else column
                    value = runs[controller, int(robot[1])][f"{prefix[row[0]]}_{name}"]
                    assert cell == fmt(float(value)), (caption, row[0], header)
                    checked[kind] += 1
                    checked["max |u|"] += kind == "input" and row[0] == "Max"
        elif caption == "Settling time, final error, effort":
            header = table["header"]
            assert header[:3] == ["controller", "kind", "robot"]
            assert set(header[3:]) <= set(SUMMARY_KEYS), "every summary column is checked"
            for row in page.body_rows(table):
                metrics = runs[row[0], int(row[2])]
                for h, cell in zip(header[3:], row[3:]):
                    assert cell == _summary_cell(SUMMARY_KEYS[h], metrics[SUMMARY_KEYS[h]]), (row[:3], h)
                    checked["summary"] += 1

    # every robot's RMS/MAE/MSE/Max of e_x, e_y; every run's input statistics with its max |v|,
    # max |omega|; and the summary row of every run
    assert checked == {"error": 3 * 4 * 2, "input": 3 * 4 * 2, "max |u|": 3 * 2, "summary": 3 * 8}
    # the overview's lowest RMS ‖e‖ is the best √(rms_ex² + rms_ey²) of the runs
    overview = next(t for t in page.tables if t["header"][:1] == ["scenario"])
    (row,) = [r for r in page.body_rows(overview) if r[0] == "mpc-apf-circle"]
    best = min(math.hypot(m["rms_ex"], m["rms_ey"]) for m in runs.values())
    assert row[overview["header"].index("lowest RMS ‖e‖ [m]")] == fmt(best)
