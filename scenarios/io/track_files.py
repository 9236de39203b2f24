"""Files of a tracking run: ``summary.json`` and ``trajectory.csv`` (no plotting)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

from scenarios.io.outputs import write_json
from scenarios.spec.schema import Scenario
from tracker.closed_loop import TrackResult

TRAJECTORY_COLUMNS = ("t_s", "phase", "x_m", "y_m", "tractor_heading_rad", "trailer_heading_rad",
                      "steer_rad", "speed_mps", "steer_rate_radps", "solve_ms", "solver_status",
                      "leg", "replan_status", "replan_planning_s", "model_trailer_length_m")

HTML_NAME = "view.html"
"""The interactive view (:mod:`scenarios.plots.interactive`) in a result directory."""


def write_summary(path: Path, scenario: Scenario, plan: dict[str, Any],
                  tracking: dict[str, Any] | None, status: str, parked: bool) -> Path:
    """``summary.json``: the plan JSON, the tracking metrics, the verdict and the scenario."""
    return write_json(path, {
        "status": status, "parked": parked, "plan": plan, "tracking": tracking,
        "scenario": scenario.model_dump(mode="json"),
    })


def write_trajectory(out: Path, result: TrackResult) -> Path:
    """``trajectory.csv``: one row per sample; a row's inputs act from its time to the next."""
    path = out / "trajectory.csv"
    n = len(result.inputs)
    replans = {r.step: r for r in result.replans}
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(TRAJECTORY_COLUMNS)
        for i, t in enumerate(result.t):
            x, y, th0, th1, delta = (float(v) for v in result.state[i])
            if i < n:
                v, rate = (float(c) for c in result.inputs[i])
                tail: list[Any] = [result.phase[i], f"{v:.6f}", f"{rate:.6f}",
                                   f"{1e3 * float(result.solve_time_s[i]):.3f}",
                                   result.step_status[i], _leg_of(result, i)]
            else:  # the final sample: nothing is applied after it
                tail = [result.phase[-1] if n else "", "", "", "", "",
                        _leg_of(result, n - 1) if n else 0]
            replan = replans.get(i)
            tail += (["", ""] if replan is None
                     else [replan.status, f"{replan.planning_time_s:.3f}"])
            tail.append(_model_length(result, i))
            writer.writerow([f"{t:.3f}", tail[0], f"{x:.6f}", f"{y:.6f}", f"{th0:.8f}",
                             f"{th1:.8f}", f"{delta:.8f}", *tail[1:]])
    return path


def _model_length(result: TrackResult, sample: int) -> str:
    """The model's trailer length from a sample on (the online estimate; empty when the
    result does not carry it)."""
    lengths = result.model_trailer_length_m
    return f"{float(lengths[sample]):.4f}" if sample < lengths.size else ""


def _leg_of(result: TrackResult, step: int) -> int:
    """0-based leg of a step (0 when the result carries no legs)."""
    return int(result.leg[step]) if step < result.leg.size else 0
