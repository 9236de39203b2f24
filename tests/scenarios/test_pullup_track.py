"""``semipark track dock-alley-pullup``: the dead-end aisle's backing start, three legs and two
cusps, parked in closed loop; and the tracker's legs keep both headings on one branch."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from scenarios.cli import main
from tracker.legs import Leg


def test_track_dock_alley_pullup_parks_through_both_cusps(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    summary_path = tmp_path / "s.json"
    assert main(["track", "dock-alley-pullup", "--out", str(tmp_path),
                 "--json", str(summary_path)]) == 0
    assert "status   parked" in capsys.readouterr().out
    summary = json.loads(summary_path.read_text())
    tracking = summary["tracking"]
    assert [leg["direction"] for leg in summary["plan"]["legs"]] == ["reverse", "forward",
                                                                      "reverse"]
    assert summary["parked"] is True and tracking["checks"]["no_contact"] is True
    assert abs(tracking["final_lateral_error_m"]) <= 0.05
    assert abs(tracking["final_heading_error_deg"]) <= 0.3
    assert tracking["min_clearance_m"] >= 0.15
    assert tracking["max_hitch_deg"] < 60.0
    # the forward leg (the second) ends where it was planned to: judged against that leg
    assert tracking["forward_end_position_error_m"] <= 0.05
    assert abs(tracking["forward_end_heading_error_deg"]) <= 0.5
    with (tmp_path / "trajectory.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    legs = [int(r["leg"]) for r in rows]
    assert legs == sorted(legs) and set(legs) == {0, 1, 2}
    # the backing leg built the planned hitch (tractor swung to the right of the trailer)
    # instead of jackknifing the other way
    plan0 = summary["plan"]["legs"][0]["samples"]
    planned = math.remainder(plan0["tractor_heading_rad"][-1] - plan0["trailer_heading_rad"][-1],
                             2 * math.pi)
    last0 = next(r for r in reversed(rows) if r["leg"] == "0")
    driven = float(last0["tractor_heading_rad"]) - float(last0["trailer_heading_rad"])
    assert planned < 0 and abs(driven - planned) <= math.radians(2.0)
    # the truck stood still at each cusp
    for k in (1, 2):
        first = next(i for i, r in enumerate(rows) if r["leg"] == str(k))
        assert abs(float(rows[first - 1]["speed_mps"])) <= 0.01


def test_a_leg_keeps_the_tractor_heading_on_the_trailer_headings_branch() -> None:
    # a reverse leg that starts heading 0 gives its tractor headings just below 2π while the
    # trailer's stay near 0: θ0 − θ1 must still be the small hitch, not 2π more
    s = np.linspace(0.0, 3.0, 31)
    tractor = 2 * math.pi - np.linspace(0.0, 0.2, s.size)
    trailer = np.linspace(0.0, 0.02, s.size)
    leg = Leg("reverse", s, -s, np.zeros(s.size), tractor, trailer, np.zeros(s.size))
    hitch = leg.tractor_heading - leg.trailer_heading
    assert np.all(np.abs(hitch) <= 0.25)
    assert hitch[-1] == pytest.approx(-0.22)
    # the headings themselves are the same angles
    assert np.allclose(np.cos(leg.tractor_heading), np.cos(tractor))
    assert np.allclose(np.sin(leg.tractor_heading), np.sin(tractor))
