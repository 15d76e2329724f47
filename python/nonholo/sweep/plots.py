"""Summary figures of a sweep: per swept parameter, each metric against the parameter's value.

One PNG per parameter, ``DIR/sweep_<path>.png``: one panel per metric, one line per controller,
the mean over every row with that value (seeds, robots and the other parameters pooled) with a
band of ± one standard deviation. Non-finite values (a settling time that never came) are left
out of the statistics. matplotlib is optional, imported on use (Agg canvas, no pyplot state).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .storage import PLOT_PREFIX

__all__ = ["DEFAULT_METRICS", "save_sweep_plots"]

#: The metrics drawn unless told otherwise (those with at least one finite value).
DEFAULT_METRICS = ("rms_ex", "rms_ey", "settling_time", "control_effort", "min_clearance", "collisions")


def _finite(values: Sequence[Any]) -> list[float]:
    out = []
    for v in values:
        if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v):
            out.append(float(v))
    return out


def _stats(values: Sequence[float]) -> tuple[float, float]:
    mean = sum(values) / len(values)
    spread = math.sqrt(sum((v - mean) ** 2 for v in values) / len(values))
    return mean, spread


def save_sweep_plots(
    rows: Sequence[Mapping[str, Any]],
    paths: Sequence[str],
    out_dir: str | Path,
    metrics: Sequence[str] | None = None,
) -> list[Path]:
    """Writes one figure per swept path of ``paths`` into ``out_dir``; returns the files. Rows with
    an ``error`` are skipped; a metric without any finite value is not drawn."""
    from ..plotting import _new_figure, _save, slug

    good = [r for r in rows if not r.get("error") and "controller" in r]
    wanted = list(metrics) if metrics is not None else list(DEFAULT_METRICS)
    shown = [m for m in wanted if _finite([r.get(m) for r in good])]
    controllers = list(dict.fromkeys(str(r["controller"]) for r in good))
    written: list[Path] = []
    if not shown:
        return written
    for path in paths:
        values = list(dict.fromkeys(r[path] for r in good))
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
        if numeric:
            values.sort()
        xs = values if numeric else list(range(len(values)))
        ncols = min(3, len(shown))
        nrows = math.ceil(len(shown) / ncols)
        fig, axes = _new_figure(nrows, ncols, figsize=(4.2 * ncols, 3.2 * nrows))
        for ax, metric in zip(axes, shown):
            for label in controllers:
                points = []
                for x, value in zip(xs, values):
                    data = _finite(
                        [r.get(metric) for r in good if r[path] == value and r["controller"] == label]
                    )
                    if data:
                        points.append((x, *_stats(data)))
                if not points:
                    continue
                px, mean, spread = zip(*points)
                ax.plot(px, mean, marker="o", label=label)
                lo = [m - s for m, s in zip(mean, spread)]
                hi = [m + s for m, s in zip(mean, spread)]
                ax.fill_between(px, lo, hi, alpha=0.2)
            ax.set_title(metric)
            ax.set_xlabel(path)
            ax.grid(True, alpha=0.3)
            if not numeric:
                ax.set_xticks(xs)
                ax.set_xticklabels([str(v) for v in values], rotation=30, ha="right", fontsize="small")
        for ax in axes[len(shown) :]:
            ax.set_visible(False)
        axes[0].legend(fontsize="small")
        fig.suptitle(f"sweep over {path}: mean ± std (seeds, robots, other parameters pooled)")
        written.append(_save(fig, Path(out_dir) / f"{PLOT_PREFIX}{slug(path)}.png", dpi=110))
    return written
