"""``semipark paper``: re-evaluate the paper's schemes, print them beside its numbers.

Prints the four tables (ours, the paper's, the difference, and a note where the paper is
wrong), writes Figs. 4–10 into ``--out`` and the tables as JSON to ``--json``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from scenarios.io.outputs import check_writable_file, prepare_out_dir, write_json
from scenarios.paper.schemes import PaperEntry, PaperReport, reproduce

__all__ = ["add_arguments", "format_report", "run"]

_TITLES = {
    "quadratic": "Quadratic Bezier, P0 = (-10, 10), P2 = (0, 50)  (paper §3.1)",
    "cubic": "Cubic Bezier, Table 2",
    "bspline": "Cubic B-spline through the data points (paper §3.3)",
    "hybrid": "Hybrid cubic–quadratic–cubic (paper §3.4, Table 3; result §4.2)",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``semipark paper``."""
    parser.add_argument(
        "--json", type=Path, default=None, metavar="PATH", help="write the tables as JSON to PATH"
    )
    parser.add_argument(
        "--out", type=Path, default=None, metavar="DIR", help="write the figures (PNG) into DIR"
    )


def _num(value: float | None, width: int = 8) -> str:
    return f"{'—':>{width}}" if value is None else f"{value:{width}.2f}"


def _diff(value: float | None, width: int = 7) -> str:
    # 3 decimals: the paper prints 2, so a difference below 0.005 is a match
    return f"{'':>{width}}" if value is None else f"{value:+{width}.3f}"


def _row(e: PaperEntry) -> str:
    return (
        f"  {e.label:22s} {e.length_m:8.2f} {_num(e.paper_length_m)} {_diff(e.length_diff_m)}"
        f"   {e.min_radius_m:8.2f} {_num(e.paper_min_radius_m)} {_diff(e.min_radius_diff_m)}"
        f"   {e.start_heading_deg:7.1f} {e.end_heading_deg:7.1f}"
    )


def format_report(report: PaperReport) -> str:
    """The tables as text: ours, the paper's, the difference; notes below each table."""
    head = (
        f"  {'scheme':22s} {'L [m]':>8s} {'paper':>8s} {'diff':>7s}   {'R [m]':>8s} "
        f"{'paper':>8s} {'diff':>7s}   {'φs [°]':>7s} {'φe [°]':>7s}"
    )
    lines: list[str] = []
    for name, entries in report.tables().items():
        lines.append(_TITLES[name])
        lines.append(head)
        lines.extend(_row(e) for e in entries)
        for e in entries:
            if e.note:
                lines.append(f"    * {e.label}: {e.note}")
        lines.append(f"    = {report.notes[name]}")
        lines.append("")
    lines.append(
        "L: adaptive Gauss–Legendre arc length. R: certified lower bound on the radius "
        "over the whole curve (not sampled)."
    )
    lines.append(
        "Dubins lower bound on L for R >= 15 m to (0, 50) at 90°: "
        + ", ".join(f"{b:.2f} m from {h:g}°" for h, b in report.dubins_bounds_m.items())
    )
    return "\n".join(lines)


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
