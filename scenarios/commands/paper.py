"""``semipark paper``: re-evaluate the paper's schemes, print them beside its numbers.

Prints the four tables (ours, the paper's, the difference, and a note where the paper is
wrong), writes Figs. 4–10 into ``--out`` and the tables as JSON to ``--json``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from scenarios.io.outputs import check_writable_file, prepare_out_dir, write_json
from scenarios.paper.schemes import reproduce
from scenarios.paper.tables import format_report

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``semipark paper``."""
    parser.add_argument(
        "--json", type=Path, default=None, metavar="PATH", help="write the tables as JSON to PATH"
    )
    parser.add_argument(
        "--out", type=Path, default=None, metavar="DIR", help="write the figures (PNG) into DIR"
    )


def run(args: argparse.Namespace) -> int:
    """Reproduce the tables; outputs are checked writable before any work."""
    out_dir = prepare_out_dir(args.out) if args.out is not None else None
    json_path = check_writable_file(args.json) if args.json is not None else None
    report = reproduce()
    print(format_report(report))
    if out_dir is not None:
        from scenarios.plots.paper import write_figures  # matplotlib only when asked

        paths = write_figures(report, out_dir)
        print(f"\nfigures: {len(paths)} PNG files in {out_dir}")
    if json_path is not None:
        write_json(json_path, report.to_json())
        print(f"json: {json_path}")
    return 0
