"""The formation section of the demo report (spec formation §15–§17): the MSE table of the five
tracking controllers in both scenarios beside the reconstruction prototype's numbers, and the
report's stated weaknesses checked one by one on the measured runs.

The prototype numbers (:data:`PROTOTYPE`) are §17 of the reconstructed spec: an end-to-end
prototype of the reconstruction (Python, ``T_s`` = 0.01 s), not the report's lost Table 4.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .table import Table, render_markdown

__all__ = ["PROTOTYPE", "formation_markdown", "mse_table", "run_table", "spherical_table", "weakness_table"]

#: ``(ttc, case) -> (MSE L/F1/F2, max ‖e‖ for t ≥ 10 s L/F1/F2, robot clearance, obstacle clearance)``;
#: case ``"open"`` (no obstacles), ``"report"`` (corridor, report supervisor) or ``"improved"``.
#: The prototype's nPI rows use the report's weights except ``("nPI", "improved")``, which is its
#: "a_v = 1/r_w" row (the library's default weights).
PROTOTYPE: dict[tuple[str, str], tuple[tuple[float, ...], tuple[float, ...], float, float | None]] = {
    ("nPI", "open"): ((0.0038, 0.0562, 0.0790), (0.05, 0.26, 0.32), 0.103, None),
    ("nPI", "report"): ((0.0038, 0.0694, 0.1302), (0.05, 0.41, 0.99), 0.103, 0.022),
    ("nPI", "improved"): ((0.0003, 0.0580, 0.0914), (0.02, 0.35, 0.41), 0.126, 0.179),
    ("FLC", "open"): ((0.0062, 0.0412, 0.0740), (0.08, 0.07, 0.07), 0.122, None),
    ("FLC", "report"): ((0.0063, 0.0485, 0.1288), (0.09, 0.40, 0.98), 0.122, 0.103),
    ("FLC", "improved"): ((0.0063, 0.0425, 0.0795), (0.09, 0.16, 0.35), 0.122, 0.196),
    ("PP", "open"): ((0.0243, 0.0858, 0.0837), (0.16, 0.26, 0.26), 0.095, None),
    ("PP", "report"): ((0.0263, 0.1053, 0.1301), (0.22, 0.50, 1.02), 0.095, 0.038),
    ("PP", "improved"): ((0.0263, 0.0942, 0.0947), (0.22, 0.37, 0.51), 0.095, 0.166),
    ("DP", "open"): ((0.0379, 0.0717, 0.0908), (0.20, 0.25, 0.26), 0.086, None),
    ("DP", "report"): ((0.0414, 0.0889, 0.1322), (0.28, 0.50, 0.98), 0.086, -0.052),
    ("DP", "improved"): ((0.0414, 0.0796, 0.1040), (0.28, 0.38, 0.54), 0.086, 0.166),
    ("PN", "open"): ((0.0265, 0.0981, 0.1003), (0.17, 0.32, 0.32), 0.074, None),
    ("PN", "report"): ((0.0288, 0.1151, 0.1569), (0.23, 0.48, 1.01), 0.074, -0.037),
    ("PN", "improved"): ((0.0288, 0.1173, 0.1215), (0.23, 0.46, 0.62), 0.074, 0.133),
    ("plain PN", "open"): ((0.0266, 0.1014, 104.0), (0.17, 0.33, 20.6), 0.163, None),
}

TTCS = ("nPI", "FLC", "PP", "DP", "PN")
CASES = (
    ("open", "formation-open", ""),
    ("improved", "formation-corridor", ""),
    ("report", "formation-corridor", " (report)"),
)


def _triple(v: np.ndarray) -> str:
    return " / ".join(f"{x:.4f}" if abs(x) < 10 else f"{x:.1f}" for x in v)


def _triple2(v: Sequence[float]) -> str:
    return " / ".join(f"{x:.2f}" for x in v)


def _min(run: Any, key: str) -> float:
    return float(np.min(run.metrics[key]))


def mse_table(runs: Mapping[str, Mapping[str, Any]]) -> Table:
    """Per TTC and case: MSE (whole run, settled t ≥ 10 s), max error after settling and the
    clearances, each beside the prototype's. ``runs``: scenario name → label → result."""
    t = Table(
        [
            "TTC",
            "case",
            "MSE L / F1 / F2 [m²]",
            "prototype",
            "settled MSE L / F1 / F2",
            "max ‖e‖ t ≥ 10 s",
            "prototype",
            "robot clr [m]",
            "proto",
            "obstacle clr [m]",
            "proto",
        ],
        caption="Formation tracking (§15 metric; prototype = the reconstruction's §17, not the report)",
    )
    for ttc in (*TTCS, "plain PN"):
        for case, scenario, suffix in CASES:
            run = runs.get(scenario, {}).get(ttc + suffix)
            proto = PROTOTYPE.get((ttc, case))
            if run is None:
                continue
            m = run.metrics
            obstacle = _min(run, "min_obstacle_clearance")
            t.rows.append(
                [
                    ttc,
                    case,
                    _triple(m["mse"][0]),
                    _triple(np.array(proto[0])) if proto else None,
                    _triple(m["mse_settled"][0]),
                    _triple2(m["max_error_settled"][0]),
                    _triple2(proto[1]) if proto else None,
                    _min(run, "min_robot_clearance"),
                    proto[2] if proto else None,
                    obstacle if np.isfinite(obstacle) else None,
                    proto[3] if proto else None,
                ]
            )
    return t


def _window(w: dict[str, Any]) -> str:
    span = w.get("narrowed")
    return "—" if span is None else f"{span[0]:.1f}–{span[1]:.1f} s"


def run_table(runs: Sequence[Any], formation: int = 0) -> Table:
    """One row per variant of a formation scenario (formation ``formation`` of each run)."""
    t = Table(
        [
            "variant",
            "MSE L / F1 / F2",
            "max ‖e‖ t ≥ 10 s",
            "robot clr",
            "obstacle clr",
            "longest stop",
            "convoy F1 / F2",
        ]
    )
    for r in runs:
        m = r.metrics
        obstacle = float(np.min(m["min_obstacle_clearance"][formation]))
        t.rows.append(
            [
                r.label,
                _triple(m["mse"][formation]),
                _triple2(m["max_error_settled"][formation]),
                float(np.min(m["min_robot_clearance"][formation])),
                obstacle if np.isfinite(obstacle) else None,
                float(np.max(m["longest_stop"][formation])),
                " / ".join(_window(w) for w in r.windows[formation]),
            ]
        )
    return t


def _get(runs: Mapping[str, Mapping[str, Any]], scenario: str, label: str) -> Any | None:
    return runs.get(scenario, {}).get(label)


def weakness_table(runs: Mapping[str, Mapping[str, Any]]) -> Table:
    """The report's weaknesses (spec §16), each with what this reproduction measures."""
    t = Table(["report's weakness", "measured here", "shown?", "removed by the library's defaults?"])
    corr = runs.get("formation-corridor", {})

    def worst(label: str, key: str = "max_error_settled") -> float | None:
        run = corr.get(label)
        return None if run is None else float(np.max(run.metrics[key]))

    moving = runs.get("formation-moving", {})
    guarded = [
        float(np.min(r.metrics["min_obstacle_clearance"]))
        for k, r in moving.items()
        if "no crossing" not in k
    ]
    unguarded = moving.get("FLC (no crossing rule)")
    if unguarded is not None and guarded:
        ug = _min(unguarded, "min_obstacle_clearance")
        t.rows.append(
            [
                "1. no dynamic obstacles",
                f"crossing disc, FLC without the crossing rule: clearance {ug:.3f} m; "
                f"with it, all TTCs ≥ {min(guarded):.3f} m",
                ug < 0,
                min(guarded) > 0,
            ]
        )
    contacts = {
        k[: -len(" (report)")]: _min(r, "min_obstacle_clearance")
        for k, r in corr.items()
        if k.endswith(" (report)")
    }
    improved = {k: _min(r, "min_obstacle_clearance") for k, r in corr.items() if k in TTCS}
    if contacts:
        touched = [k for k, v in contacts.items() if v < 0]
        text = ", ".join(f"{k} {contacts[k]:.3f} m" for k in touched) or "none"
        t.rows.append(
            [
                "2. avoidance + sharp manoeuvre can fail",
                f"report mode contacts: {text}; improved minimum {min(improved.values()):.3f} m",
                bool(touched),
                min(improved.values()) > 0,
            ]
        )
    sharp = runs.get("formation-sharp-turn", {})
    if sharp:
        low = min(_min(r, "min_obstacle_clearance") for r in sharp.values())
        t.rows.append(
            [
                "2'. obstacle inside a sharp turn (R = 0.6 m)",
                f"minimum clearance over the TTCs {low:.3f} m",
                None,
                low > 0,
            ]
        )
    rep, imp = worst("FLC (report)"), worst("FLC")
    if rep is not None and imp is not None:
        t.rows.append(
            [
                "4. switching spikes the tracking error",
                f"FLC max ‖e‖ after settling: report mode {rep:.2f} m, improved {imp:.2f} m",
                rep > 0.6,
                imp < rep,
            ]
        )
    open_ = runs.get("formation-open", {})
    bare = open_.get("FLC (no VAC, no priority)")
    if bare is not None:
        stops = [float(np.max(r.metrics["longest_stop"])) for k, r in open_.items() if k in TTCS]
        t.rows.append(
            [
                "5. jamming while the formation forms",
                "without VAC + priority the start-up crossing collides "
                f"({_min(bare, 'min_robot_clearance'):.3f} m); "
                f"with them the longest stop is {max(stops):.2f} s",
                _min(bare, "min_robot_clearance") < 0,
                all(_min(r, "min_robot_clearance") > 0 for k, r in open_.items() if k in TTCS),
            ]
        )
    noise = {k: float(np.mean(r.metrics["noise"][0, 1:])) for k, r in open_.items() if k in TTCS}
    if noise:
        order = sorted(noise, key=noise.__getitem__)
        t.rows.append(
            [
                "6. PP / DP are noisy",
                "followers' wheel-rate RMS [rad/s²]: " + ", ".join(f"{k} {noise[k]:.0f}" for k in order),
                {order[-1], order[-2]} == {"PP", "DP"},
                None,
            ]
        )
    plain, fixed = open_.get("plain PN"), open_.get("PN")
    if plain is not None and fixed is not None:
        p, f = (
            float(np.max(plain.metrics["max_error_settled"])),
            float(np.max(fixed.metrics["max_error_settled"])),
        )
        t.rows.append(
            [
                "7. PN may not converge",
                f"plain PN max ‖e‖ after settling {p:.1f} m; with the fix {f:.2f} m",
                p > 1,
                f < 0.5,
            ]
        )
    return t


#: ``(table label, scenario, run label)`` of the spherical comparison: the spheres beside the
#: differential-drive FLC formation on the same corridor, both supervisor modes.
SPHERICAL_ROWS = (
    ("spheres, improved", "formation-spherical", "Spherical"),
    ("spheres, report mode", "formation-spherical", "Spherical (report)"),
    ("diff-drive FLC, improved", "formation-corridor", "FLC"),
    ("diff-drive FLC, report mode", "formation-corridor", "FLC (report)"),
)


def spherical_table(runs: Mapping[str, Mapping[str, Any]]) -> Table:
    """The spherical formation (beyond both sources) beside the differential-drive FLC formation
    on the corridor: MSE, settled error, clearances and the convoy windows, both supervisors."""
    t = Table(
        [
            "formation",
            "MSE L / F1 / F2 [m²]",
            "settled MSE L / F1 / F2",
            "max ‖e‖ t ≥ 10 s",
            "robot clr [m]",
            "obstacle clr [m]",
            "convoy F1 / F2",
        ],
        caption="Spherical robots (Model O, Taylor law + torque cascade) vs differential-drive FLC, corridor",
    )
    for name, scenario, label in SPHERICAL_ROWS:
        run = _get(runs, scenario, label)
        if run is None:
            continue
        m = run.metrics
        t.rows.append(
            [
                name,
                _triple(m["mse"][0]),
                _triple(m["mse_settled"][0]),
                _triple2(m["max_error_settled"][0]),
                _min(run, "min_robot_clearance"),
                _min(run, "min_obstacle_clearance"),
                " / ".join(_window(w) for w in run.windows[0]),
            ]
        )
    return t


def _spherical_findings(runs: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """What the spherical runs show, in sentences computed from them."""
    improved = _get(runs, "formation-spherical", "Spherical")
    report = _get(runs, "formation-spherical", "Spherical (report)")
    if improved is None or report is None:
        return []
    imp_f = float(np.max(improved.metrics["max_error_settled"][0, 1:]))
    rep_f = float(np.max(report.metrics["max_error_settled"][0, 1:]))
    rep_o = _min(report, "min_obstacle_clearance")
    imp_o = _min(improved, "min_obstacle_clearance")
    imp_r = _min(improved, "min_robot_clearance")
    return [
        f"With the improved supervisor the spheres pass the corridor without contact (robot "
        f"clearance {imp_r:.3f} m, obstacle clearance {imp_o:.3f} m) and the followers settle "
        f"within {imp_f:.2f} m of their slots. Under the report's convoy switching the same "
        f"spheres reach {rep_f:.2f} m after settling and "
        + (
            f"graze an obstacle (clearance {rep_o:.3f} m): the switching weakness of the report "
            "carries over to robots that cannot turn on the spot."
            if rep_o < 0
            else f"keep {rep_o:.3f} m from the obstacles."
        )
    ]


def formation_markdown(
    results: Sequence[tuple[str, Sequence[Any]]], out_dir: str | Path | None = None, *, plots: bool = True
) -> str:
    """The formation section: tables, the weaknesses and (with ``plots``) the figures of the FLC
    runs, written into ``out_dir``. ``results``: ``(scenario name, [FormationResult, ...])``."""
    runs = {name: {r.label: r for r in rs} for name, rs in results}
    lines = [
        "## Leader–follower formations (formation report, reconstructed)",
        "",
        "Three differential-drive robots (the leader tracks the planned 10 m course; followers "
        "0.8 m behind, 0.4 m to either side) under each tracking controller, obstacle-free and "
        "through the corridor, with the improved supervisor (the library's default) and the "
        "report's. The method: `docs/formation.md`.",
        "",
        render_markdown(mse_table(runs)),
        "",
        render_markdown(weakness_table(runs)),
    ]
    if "formation-spherical" in runs:
        lines += [
            "",
            "### Spherical robots in formation (beyond both sources)",
            "",
            "Three pendulum-driven spheres (Model O, R = 0.15 m, slots 0.8 m behind and 0.6 m to "
            "either side), each under the Taylor predictive law and its torque cascade towards its "
            "virtual follower, with the same supervisor and priority rule; the obstacles and the "
            "other robots repel through tanh fields, and a reference governor holds the reference "
            'within reach (`docs/formation.md`, "Spherical formations").',
            "",
            render_markdown(spherical_table(runs)),
            "",
            *_spherical_findings(runs),
        ]
    if plots and out_dir is not None:
        from .. import formation_plots as fp
        from . import formation as _self  # noqa: F401  (keeps the import graph explicit)

        out = Path(out_dir)
        for scenario, label in (
            ("formation-corridor", "FLC"),
            ("formation-corridor", "FLC (report)"),
            ("formation-moving", "FLC"),
            ("formation-sharp-turn", "FLC"),
            ("formation-spherical", "Spherical"),
        ):
            run = runs.get(scenario, {}).get(label)
            if run is None:
                continue
            stem = f"{scenario}_{label}".lower().replace(" ", "_").replace("(", "").replace(")", "")
            files = [fp.plot_formation_paths(run, out / f"{stem}_paths.png")]
            if scenario in ("formation-corridor", "formation-spherical"):
                files += [
                    fp.plot_formation_errors(run, out / f"{stem}_errors.png"),
                    fp.plot_formation_wheels(run, out / f"{stem}_wheels.png"),
                    fp.plot_formation_offsets(run, out / f"{stem}_offsets.png"),
                ]
            lines += ["", f"### {scenario}: {label}", ""] + [f"![{f.stem}]({f.name})" for f in files]
    return "\n".join(lines) + "\n"
