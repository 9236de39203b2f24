"""A study's tables: one flat row per case, summary.csv and the summary.md table."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["METRIC_COLUMNS", "markdown", "rows", "write_csv"]


METRIC_COLUMNS: tuple[tuple[str, str, str], ...] = (
    # (column, section of the record, key in it)
    ("plan_length_m", "plan", "length_m"),
    ("plan_lower_bound_m", "plan", "lower_bound_length_m"),
    ("plan_length_ratio", "plan", "length_ratio"),
    ("plan_min_radius_m", "plan", "min_radius_m"),
    ("forward_max_cross_track_m", "tracking", "forward_max_cross_track_m"),
    ("forward_end_position_error_m", "tracking", "forward_end_position_error_m"),
    ("forward_end_heading_error_deg", "tracking", "forward_end_heading_error_deg"),
    ("final_lateral_error_m", "tracking", "final_lateral_error_m"),
    ("final_heading_error_deg", "tracking", "final_heading_error_deg"),
    ("final_stop_error_m", "tracking", "final_stop_error_m"),
    ("max_hitch_deg", "tracking", "max_hitch_deg"),
    ("min_wall_clearance_m", "tracking", "min_wall_clearance_m"),
    ("plan_clearance_m", "plan", "clearance_m"),
    ("min_clearance_m", "tracking", "min_clearance_m"),
    ("step_time_median_ms", "tracking", "step_time_median_ms"),
    ("step_time_p99_ms", "tracking", "step_time_p99_ms"),
    ("fallbacks", "tracking", "fallbacks"),
    ("plan_time_s", "", "plan_time_s"),
    ("track_time_s", "", "track_time_s"),
    ("time_s", "", "time_s"),
)
def _value(record: dict[str, Any], section: str, key: str) -> Any:
    holder = record.get(section) if section else record
    if not isinstance(holder, dict):
        return None
    return holder.get(key)


def rows(records: Sequence[dict[str, Any]], keys: Sequence[str]) -> list[dict[str, Any]]:
    """One flat row per case: id, varied values, verdict, metrics.

    Parameters
    ----------
    records
        A study's records (:func:`scenarios.read_results` or :func:`scenarios.run_study`).
    keys
        The varied keys, one column each.

    Returns
    -------
    list of dict
        The columns of ``summary.csv``: ``case_id``, ``index``, the keys, ``status``,
        ``parked`` and :data:`METRIC_COLUMNS` (None where a case has no value).
    """
    table = []
    for r in records:
        row: dict[str, Any] = {"case_id": r["case_id"], "index": r["index"]}
        row.update({k: r["varied"].get(k) for k in keys})
        row.update({"status": r["status"], "parked": r["parked"]})
        row.update({col: _value(r, sec, key) for col, sec, key in METRIC_COLUMNS})
        table.append(row)
    return table


def write_csv(path: Path, table: Sequence[dict[str, Any]]) -> Path:
    """Write ``table`` (from :func:`rows`) as CSV, one column per key of its rows."""
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(table[0]) if table else ["case_id"])
        writer.writeheader()
        writer.writerows(table)
    return path


def _cell(value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}" if math.isfinite(value) else "—"
    return str(value)


def markdown(table: Sequence[dict[str, Any]], keys: Sequence[str]) -> str:
    """A compact markdown table of the headline numbers (``summary.md``).

    Parameters
    ----------
    table
        From :func:`rows`.
    keys
        The varied keys, shown first.
    """
    cols = [*keys, "status", "parked", "plan_length_m", "plan_length_ratio",
            "forward_max_cross_track_m", "final_lateral_error_m", "final_heading_error_deg",
            "max_hitch_deg", "step_time_median_ms", "time_s"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_cell(row.get(c)) for c in cols) + " |" for row in table]
    parked = sum(bool(row["parked"]) for row in table)
    lines.append("")
    lines.append(f"{parked} of {len(table)} case(s) parked.")
    return "\n".join(lines) + "\n"
