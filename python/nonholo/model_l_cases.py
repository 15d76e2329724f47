"""The cases of the Model L study (:mod:`nonholo.studies`), as plain data.

Which built-ins the study reruns with the paper's laws, how it names the reruns and under which
control applications. Data only, without imports, so that both the study, which makes the
results, and the report, which tells them apart from the built-in scenarios by their name
(:data:`PAPER_LAW_PREFIX`), read it from here.
"""

from __future__ import annotations

__all__ = ["CONTROL_MODES", "PAPER_LAW_CASES", "PAPER_LAW_PREFIX", "is_paper_law_result"]

#: The built-in Model L scenarios rerun with the paper's laws (spec §10.3: diamond and spiral
#: with static obstacles).
PAPER_LAW_CASES: tuple[str, ...] = ("spherical-lean-diamond-static", "spherical-lean-spiral-static")

#: Name prefix of the rerun scenarios (``spherical-lean-diamond-static`` →
#: ``spherical-lean-paper-diamond-static``).
PAPER_LAW_PREFIX = "spherical-lean-paper-"

#: How the study applies the control over a step: held over the step (zero-order hold, the
#: built-ins' default) and evaluated at every RK stage (the continuous-time law of the paper's
#: simulations). The study runs both, since a singularity reached under one need not be
#: reached under the other.
CONTROL_MODES: tuple[str, ...] = ("held", "every_stage")


def is_paper_law_result(result: object) -> bool:
    """Whether ``result`` (anything with a ``name``) is a rerun of the study: its name starts with
    :data:`PAPER_LAW_PREFIX`."""
    return str(getattr(result, "name", "")).startswith(PAPER_LAW_PREFIX)
