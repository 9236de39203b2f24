"""A study's plots: headline metrics against each varied key."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from scenarios.plots.figures import new_figure, save

__all__ = ["PLOTTED", "plot_against"]

PLOTTED = ("plan_length_m", "forward_max_cross_track_m", "final_lateral_error_m",
           "final_heading_error_deg", "max_hitch_deg", "step_time_median_ms")


def plot_against(out: Path, table: Sequence[dict[str, Any]], key: str) -> Path:
    """Headline metrics against one varied key (other keys' cases as separate points).

    Parameters
    ----------
    out
        The directory the PNG is written to (``study_<key>.png``).
    table
        From :func:`scenarios.study_rows`.
    key
        A varied key; its values may be numbers or labels.

    Returns
    -------
    Path
        The PNG written.
    """
    fig, axes = new_figure(2, 3, figsize=(12, 6.5))
    xs = [row[key] for row in table]
    numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs)
    labels = sorted({str(x) for x in xs}) if not numeric else []
    for ax, metric in zip(axes.flat, PLOTTED, strict=True):
        ys = [row.get(metric) for row in table]
        pts = [(x if numeric else labels.index(str(x)), y) for x, y in zip(xs, ys, strict=True)
               if isinstance(y, (int, float)) and math.isfinite(y)]
        colours = ["tab:green" if row["parked"] else "tab:red" for row, y in zip(table, ys,
                   strict=True) if isinstance(y, (int, float)) and math.isfinite(y)]
        if pts:
            ax.scatter([p[0] for p in pts], [p[1] for p in pts], c=colours, s=25)
        if not numeric:
            ax.set_xticks(range(len(labels)), labels, rotation=20)
        ax.set_xlabel(key)
        ax.set_ylabel(metric)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"study: metrics against {key} (green parked, red not)")
    return save(fig, out / f"study_{key.replace('.', '_')}.png")
