"""The Markdown documents of the report: one scenario's section (:func:`scenario_markdown`) and
the whole report (:func:`render_report`: overview, the paper's claims, the Model L study, extra
sections, then every scenario)."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

from .._trajectory import folded
from ..model_l_cases import is_paper_law_result
from .claims import claims_markdown
from .model_l import MODEL_L_HEADING, model_l_markdown
from .paper_layout import has_paper_layout, paper_table, reference_table
from .results import _multi_robot, n_agents, robots
from .table import fmt, render_markdown
from .tables import error_table, input_table, mode_table, overview_table, summary_table

__all__ = ["render_report", "scenario_markdown"]


def _seed(result: Any) -> Any:
    seed = getattr(result, "seed", None)
    if seed is None:
        try:
            seed = json.loads(result.to_json()).get("seed")
        except (AttributeError, ValueError, TypeError):
            seed = None
    return seed


def _steps(result: Any) -> tuple[int, float] | None:
    for traj in getattr(result, "trajectories", {}).values():
        try:
            return len(traj.t) - 1, float(traj.dt)
        except (AttributeError, TypeError):
            return None
    return None


def scenario_markdown(result: Any, images: Mapping[str, str] | None = None) -> str:
    """The Markdown section of one scenario: description, figures and its tables.

    ``images`` maps ``"paths"`` / ``"errors"`` / ``"inputs"`` (and ``"modes"``) to paths relative to
    the report. A spherical result with FLC and MPC runs (:func:`has_paper_layout`) gets, per robot,
    :func:`paper_table` (with the paper's own table when there is one) in place of the generic error
    and input tables, then :func:`reference_table`; any other result gets :func:`error_table` and
    :func:`input_table` per robot. A result with controller modes also gets :func:`mode_table`.
    With ``K > 1`` agents per environment, robot ``r`` is agent ``r % K`` of environment ``r // K``
    (:meth:`nonholo.ScenarioResult.fold_agents`), as in the figures.
    """
    result = folded(result)
    images = images or {}
    parts = [f"## {result.name}", ""]
    if result.description:
        parts += [str(result.description), ""]
    seed = _seed(result)
    steps = _steps(result)
    facts = [f"{len(result.runs)} run(s)"]
    if steps:
        facts.append(f"{steps[0]} steps of {fmt(steps[1])} s")
    control = getattr(result, "control", None)
    if control:
        facts.append(
            "control held over each step" if control == "held" else "control evaluated at every RK stage"
        )
    agents = n_agents(result)
    if agents > 1:
        facts.append(
            f"{agents} agents per environment (robot r is agent r mod {agents} of environment r div {agents})"
        )
    if seed is not None:
        facts.append(f"seed {seed}")
    parts += ["; ".join(facts) + ".", ""]
    if "paths" in images:
        parts += [f"![{result.name}: paths]({images['paths']})", ""]
    if "animation" in images:
        parts += [f"![{result.name}: animation]({images['animation']})", ""]
    paper = has_paper_layout(result)
    # one table per robot when there are several: columns stay one group per controller
    per_robot: list[int | None] = list(robots(result)) if _multi_robot(result) else [None]
    if paper:
        parts += [render_markdown(paper_table(result, r)) for r in robots(result)]
    else:
        parts += [render_markdown(error_table(result, r)) for r in per_robot]
    if "errors" in images:
        parts += [f"![{result.name}: tracking error]({images['errors']})", ""]
    if not paper:
        for r in per_robot:
            inputs = input_table(result, r)
            if len(inputs.headers) > 1:
                parts += [render_markdown(inputs)]
    if "inputs" in images:
        parts += [f"![{result.name}: inputs]({images['inputs']})", ""]
    modes = mode_table(result)
    if modes is not None:
        parts += [render_markdown(modes)]
    if "modes" in images:
        parts += [f"![{result.name}: controller modes]({images['modes']})", ""]
    reference = reference_table(result) if paper else None
    if reference is not None:
        parts += [render_markdown(reference)]
    parts += ["**Settling time, final error, effort**", "", render_markdown(summary_table(result))]
    return "\n".join(parts)


def render_report(
    results: Sequence[Any],
    images: Mapping[str, Mapping[str, str]] | None = None,
    title: str = "nonholo demo report",
    extra_sections: Sequence[str] = (),
    appendix: Sequence[str] = (),
) -> str:
    """The whole report: an overview table with one row per scenario, the section testing the
    paper's claims (:func:`claims_markdown`, when there are spherical results), the
    ``extra_sections``, then one section per scenario, then the ``appendix`` sections.

    ``images`` maps a scenario name to its ``scenario_markdown`` images.
    """
    images = images or {}
    parts = [
        f"# {title}",
        "",
        "Every built-in scenario, run by `nonholo demo`. Errors are e = r − p (reference minus "
        "tracked point), in the world frame; statistics over the whole run.",
        "",
        render_markdown(
            overview_table(results, {r.name: MODEL_L_HEADING for r in results if is_paper_law_result(r)})
        ),
    ]
    studies = [r for r in results if is_paper_law_result(r)]
    scenarios = [r for r in results if not is_paper_law_result(r)]
    claims = claims_markdown(scenarios)
    if claims:
        parts.append(claims)
    if studies:
        parts.append(model_l_markdown(studies, images))
    parts += [section for section in extra_sections if section]
    for res in scenarios:
        parts.append(scenario_markdown(res, images.get(res.name)))
    parts += [section for section in appendix if section]
    return "\n".join(parts)
