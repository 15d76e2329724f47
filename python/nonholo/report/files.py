"""The report on disk: ``report.md`` with its figures and the self-contained ``report.html``
(:func:`write_report`), and ``results.json`` (:func:`write_results_json`)."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .. import plotting
from .._trajectory import Trajectory
from ..model_l_cases import is_paper_law_result
from .html import write_html
from .sections import render_report

__all__ = ["write_report", "write_results_json"]


def write_results_json(results: Sequence[Any], path: str | Path) -> Path:
    """``{"scenarios": [ScenarioResult.to_json(), ...]}`` to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"scenarios": [json.loads(r.to_json()) for r in results]}
    path.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    return path


#: The scenarios whose run ``write_report`` also animates (a GIF beside the figures, embedded in
#: ``report.html``): one per method family, each with moving or static obstacles.
ANIMATED: tuple[str, ...] = ("mpc-apf-circle", "unicycle-fleet-circle", "spherical-spiral-moving")

#: Frames of each report animation.
ANIMATION_FRAMES = 60


def _animation(res: Any, path: Path) -> Path:
    """The GIF of a built-in scenario's result, with the scenario's own obstacles (their exact
    motion; the result keeps outlines at a few instants only)."""
    import nonholo

    obstacles = None
    try:
        _label, system = nonholo.load_scenario(res.name).systems()[0]
        obstacles = system.obstacles
    except nonholo.NonholoError:  # not a built-in: the result's outlines
        obstacles = None
    return plotting.animate(res, path, obstacles=obstacles, max_frames=ANIMATION_FRAMES)


def write_report(
    results: Sequence[Any],
    out_dir: str | Path,
    *,
    plots: bool = True,
    title: str = "nonholo demo report",
    extra_sections: Sequence[str] = (),
    appendix: Sequence[str] = (),
) -> Path:
    """Writes ``report.md``, ``results.json`` and (if ``plots``) the PNGs — and a GIF for the
    :data:`ANIMATED` scenarios — into ``out_dir``, and ``report.html`` beside ``report.md``: the
    same report as one page with the figures embedded (:func:`~nonholo.report.html.render_html`).

    Returns the path of ``report.md``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    images: dict[str, dict[str, str]] = {}
    if plots:
        stems: set[str] = set()
        for res in results:
            stem = plotting.slug(res.name)
            while stem in stems:  # two scenarios with one slug keep separate files
                stem += "_"
            stems.add(stem)
            if is_paper_law_result(res):  # the Model L study shows its paths only
                obstacles = getattr(res, "obstacles", None)
                files = {
                    "paths": plotting.plot_paths(res, out / f"{stem}_paths.png", obstacles=obstacles),
                    "lean": plotting.plot_lean(res, out / f"{stem}_lean.png"),
                }
            else:
                files = plotting.save_scenario_plots(res, out, stem=stem)
                if res.name in ANIMATED and all(isinstance(t, Trajectory) for t in res.trajectories.values()):
                    files["animation"] = _animation(res, out / f"{stem}_animation.gif")
            images[res.name] = {k: p.name for k, p in files.items()}
    write_results_json(results, out / "results.json")
    report = out / "report.md"
    markdown = render_report(results, images, title, extra_sections, appendix)
    report.write_text(markdown, encoding="utf-8")
    write_html(markdown, out / "report.html", title=title)
    return report
