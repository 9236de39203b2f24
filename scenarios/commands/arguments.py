"""Arguments shared by the subcommands that take a scenario."""

from __future__ import annotations

import argparse
from pathlib import Path

from scenarios.spec.loader import DEFAULT_SCENARIO

__all__ = ["add_output_arguments", "add_scenario_arguments"]


def add_scenario_arguments(parser: argparse.ArgumentParser, optional: bool = True) -> None:
    """Add the positional ``scenario`` (a bundled name or a YAML path) and ``--set KEY=VALUE``.

    Parameters
    ----------
    parser
        The subcommand's parser.
    optional
        Whether the scenario may be omitted (it then defaults to the paper's task).
    """
    if optional:
        parser.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO,
                            help=f"bundled name or YAML path (default: {DEFAULT_SCENARIO})")
    else:
        parser.add_argument("scenario", help="bundled name or YAML path")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override a value, e.g. start.heading_deg=17")


def add_output_arguments(parser: argparse.ArgumentParser, json_help: str, out_help: str,
                         out_metavar: str | None = "DIR") -> None:
    """Add ``--json PATH`` (default none) and ``--out DIR`` (default ``out``).

    Parameters
    ----------
    parser
        The subcommand's parser.
    json_help, out_help
        What the subcommand writes there.
    out_metavar
        The name ``--help`` shows for the directory (None: argparse's ``OUT``).
    """
    parser.add_argument("--json", type=Path, default=None, metavar="PATH", help=json_help)
    parser.add_argument("--out", type=Path, default=Path("out"), metavar=out_metavar,
                        help=out_help)
