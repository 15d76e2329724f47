"""The safety campaign (``nonholo campaign``, ``docs/campaign.md``): every obstacle-aware
controller on many seeded random scenes, with collision rates, clearances, tracking, time to goal
and solver failures.

- :mod:`~nonholo.campaign.scenes`: the scene generator (one NumPy stream per scene index) and the
  safe-path certificate;
- :mod:`~nonholo.campaign.run`: the controllers, a scene as scenarios, the process pool;
- :mod:`~nonholo.campaign.table`: ``campaign.csv`` and the Markdown tables;
- :func:`run_campaign`: all of it.
"""

from __future__ import annotations

from .core import DEMO_SCENES, FULL_SCENES, CampaignResult, campaign_markdown, run_campaign
from .run import CONTROLLERS, Controller, controller_names, resolve_controllers, run_scene, scene_scenario
from .scenes import FAMILIES, generate_scene, generate_scenes, safe_path, scene_rng
from .table import read_csv, summarize, wilson

__all__ = [
    "CONTROLLERS",
    "DEMO_SCENES",
    "FAMILIES",
    "FULL_SCENES",
    "CampaignResult",
    "Controller",
    "campaign_markdown",
    "controller_names",
    "generate_scene",
    "generate_scenes",
    "read_csv",
    "resolve_controllers",
    "run_campaign",
    "run_scene",
    "safe_path",
    "scene_rng",
    "scene_scenario",
    "summarize",
    "wilson",
]
