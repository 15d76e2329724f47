"""Metric tables and Markdown reports of scenario results.

Data apart from rendering: ``*_table`` functions turn results into :class:`Table` values (headers
and raw cells), ``render_markdown`` / ``render_text`` format them (numbers to 4 significant
digits), and :func:`write_report` writes ``report.md``, ``results.json`` and the figures of
:mod:`nonholo.plotting`, and beside them ``report.html``: the same report as one self-contained
page (:func:`render_html`: figures embedded as ``data:`` URIs, inline CSS, a table of contents),
the file to open and send. Everything works on any object with the ``ScenarioResult`` attributes
(``name``, ``description``, ``runs``, ``trajectories``, ``to_json``).

Spherical-robot scenarios (``spherical-*``, controllers labelled ``"FLC"`` and ``"MPC"``) get
the layout of the paper they reproduce (Keymasi-Khalaji et al., *Sci. Rep.* 15:13859, 2025;
spec ``spherical.md`` §8): :func:`paper_table` per robot with the paper's own Table 3–5 below it
(numbers in :mod:`nonholo.paper`), :func:`reference_table` against the spec's §10.1 reference run,
and :func:`claims_table` / :func:`claims_summary`, which test the paper's four claims on the
measured numbers. Scenarios whose controller switches modes (the MPC + APF supervisor) get
:func:`mode_table`.

Several agents per environment (``ScenarioResult.n_agents = K > 1``): every function folds the
result first (:meth:`nonholo.ScenarioResult.fold_agents`), so robot ``r`` is agent ``r % K`` of
environment ``r // K`` — the robot numbers of the figures. The summary, run and mode tables then
add the columns ``env`` and ``agent`` after ``robot`` (``env`` is the ``robot`` of
``results.json``, which keeps the scenario layer's record), and one robot's tables are captioned
``robot r (env e, agent a)``.

The modules:

- :mod:`~nonholo.report.table`: the :class:`Table` model, :func:`fmt` and the renderers;
- :mod:`~nonholo.report.results`: what the tables read from a result (metrics, robots, labels);
- :mod:`~nonholo.report.tables`: error, input, summary, run, overview and mode tables;
- :mod:`~nonholo.report.paper_layout`: the spherical-robot paper's table layout and §10.1 runs;
- :mod:`~nonholo.report.claims`: the paper's claims tested on the measured numbers;
- :mod:`~nonholo.report.model_l`: the section of the Model L study (:mod:`nonholo.studies`);
- :mod:`~nonholo.report.sections`: one scenario's section and the whole report as Markdown;
- :mod:`~nonholo.report.blocks`: the report's Markdown read into blocks (headings, tables, ...);
- :mod:`~nonholo.report.html`: those blocks as one self-contained HTML page;
- :mod:`~nonholo.report.files`: ``report.md``, ``report.html``, the figures and ``results.json``
  on disk.
"""

from __future__ import annotations

from .claims import CLAIMS, ClaimCheck, check_claims, claims_markdown, claims_summary, claims_table
from .claims import CLAIMS_HEADING as CLAIMS_HEADING
from .files import write_report, write_results_json
from .html import render_html, write_html
from .model_l import MODEL_L_HEADING as MODEL_L_HEADING
from .model_l import model_l_markdown
from .paper_layout import PAPER_CELLS as PAPER_CELLS
from .paper_layout import PAPER_CONTROLLERS as PAPER_CONTROLLERS
from .paper_layout import has_paper_layout, is_spherical, paper_run, paper_table, reference_table
from .results import input_names, robots, run_labels
from .sections import render_report, scenario_markdown
from .table import Cell as Cell
from .table import Table, fmt, render_markdown, render_text
from .tables import RUN_COLUMNS as RUN_COLUMNS
from .tables import STATISTICS as STATISTICS
from .tables import error_table, input_table, mode_table, overview_table, run_table, summary_table

__all__ = [
    "CLAIMS",
    "ClaimCheck",
    "Table",
    "check_claims",
    "claims_markdown",
    "claims_summary",
    "claims_table",
    "error_table",
    "fmt",
    "has_paper_layout",
    "input_names",
    "input_table",
    "is_spherical",
    "mode_table",
    "model_l_markdown",
    "overview_table",
    "paper_run",
    "paper_table",
    "reference_table",
    "render_html",
    "render_markdown",
    "render_report",
    "render_text",
    "robots",
    "run_labels",
    "run_table",
    "scenario_markdown",
    "summary_table",
    "write_html",
    "write_report",
    "write_results_json",
]
