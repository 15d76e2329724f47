"""The ``nonholo sweep FILE.toml`` subcommand (``docs/cli.md``)."""

from __future__ import annotations

import argparse
from typing import Any, TextIO

__all__ = ["add_sweep_parser", "cmd_sweep"]


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def cmd_sweep(args: argparse.Namespace, out: TextIO) -> int:
    """Runs the sweep of ``args`` and prints its summary line on ``out``."""
    from .core import run_sweep

    result = run_sweep(
        args.sweep,
        args.out,
        backend="dask" if args.scheduler else "process",
        scheduler=args.scheduler,
        workers=args.workers,
        quiet=args.quiet,
        fresh=args.fresh,
        plot=args.plot,
        plot_metrics=args.plot_metric,
        max_runs=args.max_runs,
        tls_ca_file=args.tls_ca_file,
        tls_cert=args.tls_cert,
        tls_key=args.tls_key,
    )
    out.write(result.summary() + "\n")
    return 0


def add_sweep_parser(sub: Any) -> argparse.ArgumentParser:
    """Adds ``sweep`` to the subcommands ``sub`` (``argparse`` subparsers); returns its parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "sweep",
        help="run a parameter and seed sweep of a scenario",
        description="Run every combination of a sweep file's [grid] values and seeds on a base "
        "scenario, locally or on a Dask cluster; write DIR/runs.jsonl (journal: a rerun resumes) "
        "and the tidy table DIR/results.csv (+ results.parquet). See docs/sweeps.md.",
    )
    p.add_argument("sweep", metavar="FILE.toml", help="the sweep file")
    p.add_argument(
        "--out", metavar="DIR", default="nonholo-sweep", help="output directory (default: ./nonholo-sweep)"
    )
    p.add_argument(
        "--workers",
        metavar="N",
        type=_positive,
        help="local worker processes (default: the CPU count); with --scheduler local, the cluster's",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster: a scheduler address (tcp://host:8786, tls://...) or `local` "
        "(a LocalCluster on this machine); needs nonholo[distributed]",
    )
    p.add_argument("--tls-ca-file", metavar="FILE", help="CA certificate of a tls:// scheduler")
    p.add_argument("--tls-cert", metavar="FILE", help="client certificate for a tls:// scheduler")
    p.add_argument("--tls-key", metavar="FILE", help="client private key for a tls:// scheduler")
    p.add_argument("--fresh", action="store_true", help="discard an earlier sweep in DIR instead of resuming")
    p.add_argument("--max-runs", metavar="N", type=_positive, help="override the file's max_runs")
    p.add_argument("--plot", action="store_true", help="also write one PNG per swept parameter into DIR")
    p.add_argument(
        "--plot-metric", metavar="NAME", action="append", help="metric to plot (repeatable; default: a few)"
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_sweep)
    return p
