"""``run_campaign``: draw the scenes, run the controllers, write ``campaign.csv`` and ``campaign.md``."""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from .run import iter_scene_rows, resolve_controllers
from .table import command, markdown, summarize, write_csv

__all__ = ["DEMO_SCENES", "FULL_SCENES", "CampaignResult", "campaign_markdown", "run_campaign"]

_MAX_SCENES = 10_000_000


@dataclass
class CampaignResult:
    """A finished campaign: ``rows`` (one per scene × controller, scene order then controller
    order), the ``controllers``, ``scenes``, ``seed``, the regenerating ``command``, the wall time
    ``seconds`` and the ``files`` written (none without ``out_dir``)."""

    rows: list[dict[str, Any]]
    controllers: list[str]
    scenes: int
    seed: int
    command: str
    seconds: float
    jobs: int
    files: list[Path] = field(default_factory=list)

    def summary(self) -> list[dict[str, Any]]:
        """Per-controller statistics (``table.summarize``)."""
        return summarize(self.rows, self.controllers)

    def markdown(self, heading: str = "#") -> str:
        """The campaign's Markdown section (``table.markdown``)."""
        return markdown(
            self.rows, self.controllers, scenes=self.scenes, seed=self.seed, cmd=self.command, heading=heading
        )

    def to_pandas(self) -> Any:
        """The rows as a ``pandas.DataFrame`` (needs pandas)."""
        try:
            import pandas as pd  # type: ignore[import-untyped, unused-ignore]
        except ImportError as exc:
            raise ImportError("CampaignResult.to_pandas needs pandas: pip install pandas") from exc
        return pd.DataFrame(self.rows)


def _count(name: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParameterError(f"{name}: expected an integer, got {type(value).__name__}")
    if not low <= value <= (_MAX_SCENES if name == "scenes" else 2**63 - 1):
        raise ParameterError(f"{name}: must be >= {low}, got {value}")
    return value


def run_campaign(
    scenes: int = 1000,
    seed: int = 0,
    *,
    controllers: Sequence[str] | None = None,
    out_dir: str | Path | None = None,
    jobs: int | None = 1,
    quiet: bool = True,
) -> CampaignResult:
    """Runs ``controllers`` (default: all of ``nonholo.campaign.CONTROLLERS``) on scenes ``0 …
    scenes - 1`` of ``seed``; with ``out_dir`` writes ``campaign.csv`` and ``campaign.md`` there.
    ``jobs``: worker processes (``None``: the CPU count; ``1``: this process, no pool). Progress on
    stderr unless ``quiet``."""
    _count("scenes", scenes, 1)
    _count("seed", seed, 0)
    if jobs is None:
        jobs = os.cpu_count() or 1
    _count("jobs", jobs, 1)
    chosen = resolve_controllers(controllers)
    names = [c.name for c in chosen]
    out = None
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
    from ..progress import Progress

    bar = Progress(scenes, desc="campaign", unit="scene", quiet=quiet)
    started = time.perf_counter()
    by_scene: dict[int, list[dict[str, Any]]] = {}
    for rows in iter_scene_rows(seed, range(scenes), chosen, jobs=min(jobs, scenes)):
        by_scene[rows[0]["scene"]] = rows
        bar.update(failed=any(r["error"] for r in rows))
    bar.close()
    seconds = time.perf_counter() - started
    rows = [r for k in sorted(by_scene) for r in by_scene[k]]
    result = CampaignResult(
        rows=rows,
        controllers=names,
        scenes=scenes,
        seed=seed,
        command=command(scenes, seed, None if controllers is None else names),
        seconds=seconds,
        jobs=jobs,
    )
    if out is not None:
        csv_path, md_path = out / "campaign.csv", out / "campaign.md"
        write_csv(rows, csv_path)
        md_path.write_text(
            result.markdown() + f"Ran in {seconds:.1f} s ({jobs} worker process(es)).\n", encoding="utf-8"
        )
        result.files = [csv_path, md_path]
    return result


#: Scenes of the campaign the demo runs (the full campaign is ``FULL_SCENES``).
DEMO_SCENES = 60
FULL_SCENES = 1000


def campaign_markdown(
    out_dir: str | Path, *, scenes: int = DEMO_SCENES, seed: int = 0, jobs: int | None = None
) -> str:
    """The report's "Safety campaign" section: runs a campaign of ``scenes`` scenes into
    ``out_dir`` (``campaign.csv``, ``campaign.md``) and returns its tables under a ``##``
    heading, with the scene count, the measured wall time and the command of the full campaign."""
    result = run_campaign(scenes, seed, out_dir=out_dir, jobs=jobs)
    body = result.markdown(heading="##")
    full = command(FULL_SCENES, seed, None)
    per_scene = result.seconds * result.jobs / max(1, scenes)
    if scenes < FULL_SCENES:
        note = (
            f"The demo runs a smaller seeded campaign: **{scenes} scenes** per controller (scenes 0 to "
            f"{scenes - 1} of seed {seed}, the first {scenes} of the full campaign's), in "
            f"{result.seconds:.1f} s on {result.jobs} process(es) here (about {per_scene:.2f} s of one "
            f"core per scene for all {len(result.controllers)} controllers, so the full campaign would add "
            f"about {per_scene * FULL_SCENES / result.jobs:.0f} s to the demo). The full campaign of "
            f"{FULL_SCENES} scenes per controller: `{full} --out DIR`. The rows are in `campaign.csv`."
        )
    else:
        note = (
            f"The full campaign, {scenes} scenes per controller, ran in {result.seconds:.1f} s on "
            f"{result.jobs} process(es). The rows are in `campaign.csv`."
        )
    head, rest = body.split("\n\n", 1)
    return f"{head}\n\n{note}\n\n{rest}"
