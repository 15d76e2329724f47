"""The ``nonholo`` command line: list, run and report the built-in scenarios.

``nonholo list`` · ``nonholo run FILE.toml|NAME [--json OUT] [--plot DIR]`` ·
``nonholo demo [--out DIR] [--only NAME ...] [--no-plots]``. Also ``python -m nonholo``.
A library error is one line on stderr and exit code 2; see ``docs/cli.md``. Results with several
agents per environment are shown folded (:meth:`nonholo.ScenarioResult.fold_agents`): the table
of ``run`` has one row per robot ``env·K + agent``, with its ``env`` and ``agent`` columns.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from ._trajectory import folded
from .campaign.cli import add_campaign_parser
from .errors import NonholoError, ParameterError
from .sweep.cli import add_sweep_parser

__all__ = ["build_parser", "main"]

PROG = "nonholo"


class CliError(Exception):
    """A usage problem found by the CLI itself (unknown scenario, missing file)."""


def _api() -> Any:
    """The package front end, imported on use so ``--help`` works even without the native module."""
    import nonholo

    return nonholo


def _known(api: Any) -> list[tuple[str, str]]:
    return [(str(n), str(d)) for n, d in [*api.list_scenarios(), *api.list_formation_scenarios()]]


def _formation_names(api: Any) -> set[str]:
    return {str(n) for n, _ in api.list_formation_scenarios()}


def _is_formation(api: Any, target: str) -> bool:
    """A built-in formation scenario, or a TOML file with a ``[formation]`` table."""
    if target in _formation_names(api):
        return True
    path = Path(target)
    if not path.is_file():
        return False
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return False
    try:
        import tomllib
    except ImportError:  # Python < 3.11: a `[formation]` table header is enough
        return re.search(r"^\s*\[formation\]", text, re.MULTILINE) is not None
    try:
        return "formation" in tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return False


def _resolve(api: Any, target: str) -> str:
    """A scenario argument: an existing file path, or a built-in name (else a CliError)."""
    path = Path(target)
    if path.is_file():
        return str(path)
    names = [n for n, _ in _known(api)]
    if target in names:
        return target
    if path.suffix.lower() == ".toml" or "/" in target or "\\" in target or path.exists():
        why = "is not a file" if path.exists() else "does not exist"
        raise CliError(f"scenario file {target!r} {why}")
    raise CliError(f"unknown scenario {target!r}; known scenarios: {', '.join(names) or '(none)'}")


def _run_one(api: Any, target: str) -> Any:
    resolved = _resolve(api, target)
    try:
        if _is_formation(api, resolved):
            return api.run_formation_scenario(resolved)
        return api.run_scenario(resolved)
    except NonholoError as exc:
        if resolved == target and Path(target).is_file() and target not in str(exc):
            raise CliError(f"{target}: {_one_line(exc)}") from exc
        raise


def _one_line(exc: BaseException) -> str:
    """A message on one line: a multi-line one (a TOML parser's source excerpt with a caret) keeps
    its first and last lines of prose."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    prose = [line for line in lines if not re.match(r"^(\d+\s*)?\|", line)]
    if len(prose) > 2:
        prose = [prose[0], prose[-1]]
    return ": ".join(prose) or type(exc).__name__


def _writable_dir(path: Path, what: str) -> None:
    """Makes ``path`` a directory (creating its parents) and checks it can be written, so a bad
    output path fails before a run, not after (``CliError`` naming ``what``)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f"{what} {str(path)!r}: cannot create the directory ({exc.strerror or exc})") from exc
    if not os.access(path, os.W_OK | os.X_OK):
        raise CliError(f"{what} {str(path)!r}: the directory is not writable")


def _check_outputs(args: argparse.Namespace) -> None:
    """Checks every output path of ``args`` (``--json``, ``--plot``, ``--out``) before any run."""
    json_path = getattr(args, "json", None)
    if json_path is not None:
        path = Path(json_path)
        if path.is_dir():
            raise CliError(f"--json {json_path!r}: is a directory (give a file name)")
        _writable_dir(path.parent if path.parent != Path() else Path("."), "--json")
    for flag in ("plot", "out"):
        value = getattr(args, flag, None)
        if value is not None:
            _writable_dir(Path(value), f"--{flag}")


# --- subcommands --------------------------------------------------------------------------


def cmd_list(args: argparse.Namespace, out: TextIO) -> int:
    scenarios = _known(_api())
    width = max((len(n) for n, _ in scenarios), default=0)
    for name, description in scenarios:
        out.write(f"{name.ljust(width)}  {description}".rstrip() + "\n")
    return 0


def _check_run_options(api: Any, args: argparse.Namespace) -> None:
    """The options of ``run`` that go together (``--series`` with ``--json``, ``--frames`` with
    ``--animate``, neither for a formation scenario) and the ``--animate`` file, before the run."""
    if args.series and args.json is None:
        raise CliError("--series needs --json OUT (it adds the time series to that JSON)")
    if args.frames is not None and args.animate is None:
        raise CliError("--frames needs --animate OUT")
    if args.frames is not None and args.frames < 1:
        raise CliError(f"--frames {args.frames}: must be >= 1")
    if args.animate is None:
        if args.series and _is_formation(api, _resolve(api, args.scenario)):
            raise CliError("--series is not available for formation scenarios")
        return
    from .animation import check_animation_path

    path = Path(args.animate)
    if path.is_dir():
        raise CliError(f"--animate {args.animate!r}: is a directory (give a file name, e.g. run.gif)")
    try:
        check_animation_path(path)
    except ParameterError as exc:
        raise CliError(f"--animate {_one_line(exc)}") from exc
    _writable_dir(path.parent if path.parent != Path() else Path("."), "--animate")
    if _is_formation(api, _resolve(api, args.scenario)):
        raise CliError("--series and --animate are not available for formation scenarios")


def cmd_run(args: argparse.Namespace, out: TextIO) -> int:
    from . import report

    _check_outputs(args)
    api = _api()
    _check_run_options(api, args)
    ran = _run_one(api, args.scenario)
    if isinstance(ran, list):
        return _report_formation_run(api, args, ran, out)
    # several agents per environment: one row and one line per robot env·K + agent (the JSON
    # keeps the scenario layer's record)
    result = folded(ran)
    header = f"{result.name}: {result.description}" if result.description else str(result.name)
    out.write(header + "\n\n" + report.render_text(report.run_table(result, wide=args.wide)))
    if args.json is not None:
        path = Path(args.json)
        if path.parent != Path():
            path.parent.mkdir(parents=True, exist_ok=True)
        # the series in the scenario layer's layout, like the runs (robot = environment, agent)
        path.write_text(ran.to_json(series=True) if args.series else result.to_json(), encoding="utf-8")
        out.write(f"\nJSON written to {path}\n")
    if args.plot is not None:
        from . import plotting

        files = plotting.save_scenario_plots(result, args.plot)
        out.write(f"\nplots written to {Path(args.plot)}: {', '.join(p.name for p in files.values())}\n")
    if args.animate is not None:
        from .plotting import animate

        # the scenario's own obstacles: exact at every frame (the result keeps outlines only)
        obstacles = api.load_scenario(_resolve(api, args.scenario)).obstacles
        frames = 200 if args.frames is None else args.frames
        written = animate(ran, args.animate, obstacles=obstacles, max_frames=frames)
        out.write(f"\nanimation written to {written}\n")
    return 0


def _report_formation_run(api: Any, args: argparse.Namespace, runs: list[Any], out: TextIO) -> int:
    """``nonholo run`` of a formation scenario: a table per variant, JSON metrics, figures."""
    import json

    from .report.formation import run_table
    from .report.table import render_text

    name = args.scenario
    descriptions = dict(_known(api))
    header = f"{name}: {descriptions[name]}" if name in descriptions else name
    out.write(header + "\n\n" + render_text(run_table(runs)))
    if args.json is not None:
        path = Path(args.json)
        if path.parent != Path():
            path.parent.mkdir(parents=True, exist_ok=True)
        doc = {r.label: {k: v.tolist() for k, v in r.metrics.items()} | {"windows": r.windows} for r in runs}
        path.write_text(json.dumps({"name": name, "runs": doc}, indent=1), encoding="utf-8")
        out.write(f"\nJSON written to {path}\n")
    if args.plot is not None:
        from . import formation_plots as fp
        from .plotting import slug

        folder = Path(args.plot)
        written = [
            fp.plot_formation_paths(r, folder / f"{slug(name)}_{slug(r.label)}_paths.png") for r in runs
        ]
        out.write(f"\nplots written to {folder}: {', '.join(p.name for p in written)}\n")
    return 0


def cmd_demo(args: argparse.Namespace, out: TextIO) -> int:
    from . import report

    _check_outputs(args)
    api = _api()
    known = [n for n, _ in _known(api)]
    names = known
    if args.only:
        unknown = [n for n in args.only if n not in known]
        if unknown:
            listing = ", ".join(known) or "(none)"
            raise CliError(f"unknown scenario {unknown[0]!r}; known scenarios: {listing}")
        names = [n for n in known if n in args.only]
    from . import plotting
    from .progress import Progress

    started = time.perf_counter()
    plotting.FIGURES.reset()
    bar = Progress(len(names), desc="demo", unit="scenario", quiet=args.quiet, lines="each")
    if not args.quiet:
        plotting.FIGURES.progress = bar.write
    results = []
    formations: list[tuple[str, list[Any]]] = []
    for name in names:
        if name in _formation_names(api):
            formations.append((name, api.run_formation_scenario(name)))
        else:
            results.append(folded(api.run_scenario(name)))
        bar.update(f"ran {name}")
    bar.close()
    from . import studies

    # The Model L study reruns the lean static scenarios with the paper's laws (spec §10.3).
    cases = [n for n in studies.PAPER_LAW_CASES if n in names]
    if cases:
        results += studies.paper_laws_on_model_l(cases)
        if not args.quiet:
            print("ran the paper's laws on Model L", file=sys.stderr)
    extra = []
    if "mpc-apf-circle" in names:
        from . import mpc_apf_study

        extra.append(mpc_apf_study.episode_markdown(args.out, plots=not args.no_plots))
        extra.append(studies.explicit_partition_markdown(args.out, plots=not args.no_plots))
    if studies.NMPC_COURSE in names:
        extra.append(studies.nmpc_horizon_markdown(args.out, plots=not args.no_plots))
    if formations:
        from .report.formation import formation_markdown

        Path(args.out).mkdir(parents=True, exist_ok=True)
        extra.append(formation_markdown(formations, args.out, plots=not args.no_plots))
    campaign_scenes = args.campaign_scenes
    if campaign_scenes is None:  # the full demo runs the smaller campaign; --only runs none
        from .campaign import DEMO_SCENES

        campaign_scenes = 0 if args.only else DEMO_SCENES
    if campaign_scenes > 0:
        from .campaign import campaign_markdown

        extra.append(campaign_markdown(args.out, scenes=campaign_scenes))
        if not args.quiet:
            print(f"ran the safety campaign ({campaign_scenes} scenes)", file=sys.stderr)
    from .report.methods import methods_markdown

    path = report.write_report(
        results, args.out, plots=not args.no_plots, extra_sections=extra, appendix=[methods_markdown()]
    )
    plotting.FIGURES.progress = None
    out.write(
        f"report written to {path} and {path.parent / 'report.html'} "
        f"({len(results) + len(formations)} scenario(s); results in {path.parent / 'results.json'})\n"
    )
    total, figures = time.perf_counter() - started, plotting.FIGURES.seconds
    rest = total - figures
    out.write(
        f"demo took {total:.1f} s: figures and animations {figures:.1f} s ({plotting.FIGURES.files} "
        f"files), simulation, tables and report {rest:.1f} s"
        + (f" (the whole demo is {total / rest:.1f}x the time without figures)\n" if rest > 0 else "\n")
    )
    return 0


# --- parser -------------------------------------------------------------------------------


def _count(text: str) -> int:
    """An integer >= 0 (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
    return value


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("nonholo")
    except Exception:  # any metadata problem just means "unknown"
        return "unknown"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Run and report nonholonomic-robot control scenarios (spherical and "
        "differential-drive robots, tracking, obstacles, formations).",
        epilog="Library errors print one line on stderr and exit with code 2.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser(
        "list",
        help="list the built-in scenarios",
        description="Print one built-in scenario per line: its name, then its description.",
    )
    p.set_defaults(func=cmd_list)

    p = sub.add_parser(
        "run",
        help="run one scenario and print its metrics",
        description="Run a scenario (a TOML file or a built-in name) and print a metrics table "
        "(one row per controller and robot).",
    )
    p.add_argument("scenario", metavar="FILE.toml|NAME", help="scenario file or built-in scenario name")
    p.add_argument(
        "--json", metavar="OUT", help="also write the result as JSON (ScenarioResult.to_json) to OUT"
    )
    p.add_argument("--plot", metavar="DIR", help="also write PNG plots (paths, errors, inputs) into DIR")
    p.add_argument(
        "--wide",
        action="store_true",
        help="print every metric column (default: the main ones, about 110 characters wide)",
    )
    p.add_argument(
        "--series",
        action="store_true",
        help="with --json: add every trajectory's time series (t, x, u, err, clearance) to the JSON",
    )
    p.add_argument(
        "--animate",
        metavar="OUT",
        help="also write an animation of every controller's robots to OUT (.gif, or .mp4 with ffmpeg)",
    )
    p.add_argument("--frames", metavar="N", type=int, help="with --animate: at most N frames (default 200)")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser(
        "demo",
        help="run every built-in scenario and write a Markdown and an HTML report",
        description="Run every built-in scenario and write DIR/report.md, DIR/results.json, PNG "
        "figures (paths, tracking errors, inputs) per scenario, and DIR/report.html: the same report "
        "as one self-contained page (figures embedded, no external files) to open or send.",
    )
    p.add_argument(
        "--out", metavar="DIR", default="nonholo-report", help="output directory (default: ./nonholo-report)"
    )
    p.add_argument(
        "--only", metavar="NAME", action="append", help="run only this built-in scenario (repeatable)"
    )
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures (tables only)")
    p.add_argument(
        "--campaign-scenes",
        metavar="N",
        type=_count,
        help="scenes of the report's safety campaign (default 60; 0 with --only; 0 = no campaign)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="do not print progress on stderr")
    p.set_defaults(func=cmd_demo)

    add_sweep_parser(sub)
    add_campaign_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``nonholo`` script; returns the process exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args, sys.stdout))
    except (CliError, NonholoError) as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:  # unwritable output, unreadable scenario file
        print(f"{PROG}: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return 2
    except ImportError as exc:  # e.g. an optional dependency missing
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
