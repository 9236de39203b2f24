"""``semipark simulate``: an open-loop steering manoeuvre on the plant."""

from __future__ import annotations

import argparse
from pathlib import Path

from scenarios.commands.arguments import add_scenario_arguments
from scenarios.io.outputs import prepare_out_dir
from scenarios.spec.loader import load

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The scenario, ``--set``, ``--seconds``, ``--steer-deg`` and ``--out``."""
    add_scenario_arguments(parser)
    parser.add_argument("--seconds", type=float, default=20.0, help="duration (default 20 s)")
    parser.add_argument("--steer-deg", type=float, default=None,
                        help="steering angle held after the ramp (default: the planner's R_min)")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output directory")


def run(args: argparse.Namespace) -> int:
    """Drive the manoeuvre, print its summary; exit code 0."""
    from scenarios.jobs.open_loop import run_open_loop

    out = prepare_out_dir(args.out)
    scenario = load(args.scenario, args.overrides)
    summary = run_open_loop(scenario, out, seconds=args.seconds, steer_deg=args.steer_deg)
    print(summary)
    return 0
