"""The paper's tables as text: ours beside the paper's, the difference, and notes."""

from __future__ import annotations

from scenarios.paper.schemes import PaperEntry, PaperReport

__all__ = ["format_report"]

_TITLES = {
    "quadratic": "Quadratic Bezier, P0 = (-10, 10), P2 = (0, 50)  (paper §3.1)",
    "cubic": "Cubic Bezier, Table 2",
    "bspline": "Cubic B-spline through the data points (paper §3.3)",
    "hybrid": "Hybrid cubic–quadratic–cubic (paper §3.4, Table 3; result §4.2)",
}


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
