"""The ``nonholo campaign`` subcommand (``docs/campaign.md``)."""

from __future__ import annotations

import argparse
from typing import Any, TextIO

__all__ = ["add_campaign_parser", "cmd_campaign"]


def _int(low: int, what: str) -> Any:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected {what}, got {value}")
        return value

    return parse


def cmd_campaign(args: argparse.Namespace, out: TextIO) -> int:
    """Runs the campaign of ``args``, writes its files and prints the table and a summary line."""
    from .core import run_campaign

    result = run_campaign(
        args.scenes,
        args.seed,
        controllers=args.controllers,
        out_dir=args.out,
        jobs=args.jobs,
        quiet=args.quiet,
    )
    if not args.quiet:
        out.write(result.markdown() + "\n")
    files = ", ".join(str(p) for p in result.files)
    out.write(
        f"campaign: {result.scenes} scenes x {len(result.controllers)} controllers in {result.seconds:.1f} s "
        f"({result.jobs} process(es)); {files}\n"
    )
    return 0


def add_campaign_parser(sub: Any) -> argparse.ArgumentParser:
    """Adds ``campaign`` to the subcommands ``sub``; returns its parser."""
    from .run import controller_names

    p: argparse.ArgumentParser = sub.add_parser(
        "campaign",
        help="run the safety campaign: every obstacle-aware controller on seeded random scenes",
        description="Draw N seeded random scenes (static circles, boxes and polygons, moving obstacles "
        "of known and unknown motion, narrow passages), run every obstacle-aware controller on each, "
        "and write DIR/campaign.csv (one row per scene and controller) and DIR/campaign.md (collision "
        "rate with a 95%% Wilson interval, collisions where a safe path exists, min clearance, tracking "
        "RMS, time to goal, solver failures). See docs/campaign.md.",
    )
    p.add_argument(
        "--scenes",
        metavar="N",
        type=_int(1, "a positive integer"),
        default=1000,
        help="scenes (default 1000)",
    )
    p.add_argument(
        "--seed", metavar="S", type=_int(0, "an integer >= 0"), default=0, help="campaign seed (default 0)"
    )
    p.add_argument(
        "--controllers",
        metavar="NAME",
        nargs="+",
        choices=controller_names(),
        help="controllers to run (default: all): " + ", ".join(controller_names()),
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        default="nonholo-campaign",
        help="output directory (default: ./nonholo-campaign)",
    )
    p.add_argument(
        "--jobs",
        metavar="J",
        type=_int(1, "a positive integer"),
        help="worker processes (default: the CPU count)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr and no table on stdout")
    p.set_defaults(func=cmd_campaign)
    return p
