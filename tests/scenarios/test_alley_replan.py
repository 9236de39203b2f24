"""Re-planning at the alley dock's cusp (scenarios.jobs.pipeline.cusp_replanner): the remaining
reverse leg from the truck at the cusp, certified for the estimated trailer; a track with a
longer trailer records the re-plan in summary.json and trajectory.csv and parks."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from scenarios.cli import main
from scenarios.jobs.pipeline import cusp_replanner, plan_scenario, tracker_legs
from scenarios.spec.loader import load
from tracker.replan import REPLAN_ACCEPTED, ReplanRequest


def test_the_replanner_gives_back_the_reverse_leg_at_the_planned_cusp() -> None:
    scenario = load("dock-alley")
    result = plan_scenario(scenario)
    assert result.success
    legs = tracker_legs(result)
    rev = legs[1]
    state = np.array([rev.x[0], rev.y[0], rev.tractor_heading[0], rev.trailer_heading[0],
                      0.0])  # the wheels straight: with at-rest cusp steering it steers there
    params = scenario.vehicle_params()
    lengths = (params.tractor_wheelbase_m, params.coupling_offset_m, params.trailer_wheelbase_m)
    out = cusp_replanner(scenario)(ReplanRequest(state, lengths, 30.0, 1, legs[1:]))
    assert out.status == REPLAN_ACCEPTED, out.reason
    assert out.legs is not None and [leg.direction for leg in out.legs] == ["reverse"]
    assert float(out.legs[0].s[-1]) == pytest.approx(float(rev.s[-1]), rel=0.01)
    assert out.legs[0].lengths == lengths  # the tracker takes its trailer path from these
    assert out.planning_time_s > 0.0


def test_a_bad_request_is_a_status_not_a_crash() -> None:
    scenario = load("dock-alley")
    legs = tracker_legs(plan_scenario(scenario))
    params = scenario.vehicle_params()
    lengths = (params.tractor_wheelbase_m, params.coupling_offset_m, params.trailer_wheelbase_m)
    state = np.array([legs[1].x[0], legs[1].y[0], legs[1].tractor_heading[0],
                      legs[1].trailer_heading[0], 0.0])
    wrong = (dataclasses.replace(legs[1], direction="forward"),)
    out = cusp_replanner(scenario)(ReplanRequest(state, lengths, 30.0, 1, wrong))
    assert out.status == "invalid_task" and out.legs is None


@pytest.mark.parametrize("scale", [1.1, 0.9])
def test_track_with_another_trailer_records_the_cusp_replan_and_parks(
        scale: float, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A longer or shorter trailer: one re-plan at the cusp, and the truck parks (stop,
    heading, clearance kept). A re-plan for the shorter trailer is driven to its own
    trailer path: read with the nominal length it would end 1 m deeper in the stall."""
    summary_path = tmp_path / "s.json"
    code = main(["track", "dock-alley", "--set",
                 f"plant.mismatch.trailer_wheelbase_scale={scale}",
                 "--out", str(tmp_path), "--json", str(summary_path)])
    text = capsys.readouterr().out
    assert code == 0 and "status   parked" in text
    assert "replan   t = " in text and "cusp before leg 1" in text
    summary = json.loads(summary_path.read_text())
    (record,) = summary["tracking"]["replans"]
    assert record["reason"] == "cusp before leg 1"
    assert record["planning_time_s"] > 0.0
    # accepted with new legs, or an honest failure with the old legs kept and why
    assert record["accepted"] == (record["status"] == REPLAN_ACCEPTED)
    if not record["accepted"]:
        assert record["message"].startswith("old legs kept: ")
        assert record["status"] in ("infeasible", "solver_failed")
    with (tmp_path / "trajectory.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    marked = [r for r in rows if r["replan_status"]]
    assert len(marked) == 1 and marked[0]["replan_status"] == record["status"]
    assert float(marked[0]["replan_planning_s"]) == pytest.approx(record["planning_time_s"],
                                                                 abs=1e-3)
    assert rows.index(marked[0]) == record["step"]
    # the model's trailer length: nominal at the start, the estimate of the true one at the end
    model = [float(r["model_trailer_length_m"]) for r in rows]
    assert model[0] == 10.0 and abs(model[-1] - 10.0 * scale) <= 0.1
