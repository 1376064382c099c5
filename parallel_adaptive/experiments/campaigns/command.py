"""The ``campaign`` command: ``python -m parallel_adaptive campaign ROBOT --runs N ...``."""

from __future__ import annotations

import math
import statistics
import sys
from typing import TYPE_CHECKING, Any

from .syntax import SYNTAX

if TYPE_CHECKING:
    import argparse

_EXAMPLE = ("example: python -m parallel_adaptive campaign five_bar --runs 20 --controller backstepping "
            "adaptive-jacobian --perturb lengths=0.05,masses=0.1 --noise q=1e-4,v=1e-3 --duration 5 --out campaign/")


def _integer(text: str) -> int | str:
    """An integer option's value; other text is passed on for run_campaign to refuse in one line."""
    try:
        return int(text)
    except ValueError:
        return text


def _seconds(text: str) -> float | str:
    """A number of seconds; other text is passed on for run_campaign to refuse in one line."""
    try:
        return float(text)
    except ValueError:
        return text


def add_campaign_command(commands: argparse._SubParsersAction[Any]) -> None:
    """Add the ``campaign`` sub-command to an argparse sub-parsers object.

    The sub-command's parser is made by ``commands.add_parser``, so it is of the
    class of the command line's parser; its ``run`` default is :func:`run_command`.

    Args:
        commands: What ``ArgumentParser.add_subparsers`` returned.
    """
    from ...controllers.registry import CONTROLLERS

    parser = commands.add_parser(
        "campaign", help="robustness campaign: controllers on drawn robots, noise and faults; CSV, report, figures",
        description="Monte-Carlo over parameter errors, noise and faults. Every run is recorded in OUT/runs.csv "
                    "as it finishes; the same command on the same OUT resumes an interrupted campaign.",
        epilog=_EXAMPLE,
    )
    parser.add_argument("robot", help="robot name in robots/ or path to a sidecar")
    parser.add_argument("--runs", type=int, required=True, help="number of draws (each controller runs on each)")
    parser.add_argument("--controller", nargs="+", default=["backstepping"], metavar="NAME[:OPTION=VALUE,...]",
                        help=f"one or more controllers, all on the same draws; NAME in {', '.join(CONTROLLERS)}, "
                             "options are keyword arguments of its class, e.g. backstepping:projection=0.5 "
                             "(default: backstepping)")
    parser.add_argument("--scenario", default=None, help="scenario of the sidecar (default: its scenarios.default)")
    parser.add_argument("--perturb", default=None, metavar="SPEC", help=f"drawn robots: {SYNTAX['perturb']} "
                        "(default: none, the plant is the nominal set)")
    parser.add_argument("--noise", default=None, metavar="SPEC", help=f"measurement noise: {SYNTAX['noise']}")
    parser.add_argument("--fault", default=None, metavar="SPEC", help=f"actuator fault: {SYNTAX['fault']}")
    parser.add_argument("--torque-limit", default=None, metavar="LIMIT", help=SYNTAX["torque_limit"])
    parser.add_argument("--duration", type=float, default=None, help="simulated time per run [s] "
                        "(default: the scenario's)")
    parser.add_argument("--seed", type=int, default=0, help="campaign seed (default: 0)")
    parser.add_argument("--around", default=None, metavar="SET", help="parameter set the draws centre on "
                        "(default: the scenario's nominal set)")
    parser.add_argument("--tolerance", type=float, default=1e-3, help="success: final |e| below this [m] "
                        "(default: 1e-3)")
    parser.add_argument("--executor", default="local", metavar="local|serial|dask://HOST:PORT",
                        help="where runs execute (default: local, a process pool sized to the cores)")
    parser.add_argument("--workers", type=_integer, default=None,
                        help="processes of the local pool, an integer >= 1 (default: one per core)")
    parser.add_argument("--run-timeout", type=_seconds, default=None, metavar="SECONDS",
                        help="wall time a run may take; a run past it is recorded as failed (timeout) and the "
                             "campaign goes on; resuming with a longer one does those runs again (default: no limit)")
    parser.add_argument("--out", required=True, help="output folder: campaign.json, runs.csv, report.md, *.png")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(run=run_command)


def run_command(args: argparse.Namespace) -> int:
    """Run the campaign the parsed command line describes and print a summary per controller.

    Prints, per controller, its successes, completed runs and median RMS task
    error, then where the outputs were written. Errors of the library's family
    (a malformed spec, an output folder that holds another campaign...) pass to
    the caller, which prints them.

    Args:
        args: The parsed ``campaign`` command line (see :func:`add_campaign_command`).

    Returns:
        The exit status: 0, or 130 when interrupted (the finished runs are kept).
    """
    from .run import run_campaign

    try:
        result = run_campaign(
            args.robot, args.runs, args.controller, args.scenario, perturb=args.perturb, noise=args.noise,
            fault=args.fault, torque_limit=args.torque_limit, duration=args.duration, seed=args.seed,
            around=args.around, tolerance=args.tolerance, out_dir=args.out, executor=args.executor,
            workers=args.workers, run_timeout=args.run_timeout, progress=not args.quiet,
            log=lambda line: print(line, flush=True),
        )
    except KeyboardInterrupt:
        print(f"interrupted: the finished runs are in {args.out}/runs.csv; the same command resumes the campaign",
              file=sys.stderr)
        return 130
    for label in result.spec.labels:
        rows = result.of(label)
        completed = [row for row in rows if row["status"] == "completed"]
        rms = [row["rms_error"] for row in completed if math.isfinite(row["rms_error"])]
        median = f"{1e3 * statistics.median(rms):.3g} mm" if rms else "–"
        angles = [row["orientation_rms_error"] for row in completed
                  if math.isfinite(row.get("orientation_rms_error", math.nan))]
        angle = f", median rms angle error {math.degrees(statistics.median(angles)):.3g} deg" if angles else ""
        print(f"{label:<32} success {sum(r['success'] for r in rows)}/{len(rows)}, completed "
              f"{len(completed)}/{len(rows)}, median rms {'|p-p_d|' if angle else '|e|'} {median}{angle}")
    print(f"written to   {args.out}/ (runs.csv, report.md, {len(result.figures)} figures); "
          f"{result.executed} runs executed, {result.skipped} already done")
    return 0
