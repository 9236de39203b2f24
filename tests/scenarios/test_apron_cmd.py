"""``semipark apron``: the bisection, the rig length, the JSON contract, exit codes."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from scenarios.cli import main
from scenarios.commands.apron import (
    TOLERANCE_M,
    HeldPlanner,
    Probe,
    bisect_depth,
    probe_depth,
    rig_length_m,
)
from vehicle.geometry import tractor_polygon, trailer_polygon
from vehicle.params import VehicleParams

KEYS = {"min_apron_depth_m", "paper_apron_depth_m", "rule_of_thumb_m", "rig_length_m", "probes"}


def _threshold_probe(threshold: float, seen: list[float]):  # type: ignore[no-untyped-def]
    def probe(depth: float) -> Probe:
        seen.append(depth)
        ok = depth >= threshold
        return Probe(depth, "solved" if ok else "infeasible", 80.0 if ok else None,
                     2 if ok else 0)
    return probe


def test_bisection_brackets_the_threshold() -> None:
    seen: list[float] = []
    minimum, probes = bisect_depth(_threshold_probe(21.3, seen), 15.0, 60.0)
    assert minimum is not None and 21.3 <= minimum <= 21.3 + TOLERANCE_M
    assert seen[0] == 60.0 and [p.apron_depth_m for p in probes] == seen
    assert max(p.apron_depth_m for p in probes if not p.ok) < minimum
    assert minimum == min(p.apron_depth_m for p in probes if p.ok)


def test_bisection_reports_none_when_the_limit_fails() -> None:
    seen: list[float] = []
    minimum, probes = bisect_depth(_threshold_probe(70.0, seen), 15.0, 60.0)
    assert minimum is None and seen == [60.0] and not probes[0].ok


def test_rig_length_is_the_straight_rigs_extent() -> None:
    params = VehicleParams()
    state = np.array([0.0, 0.0, 0.0, 0.0, 0.0])  # straight, heading +x
    xs = np.concatenate([np.asarray(tractor_polygon(state, params).exterior.xy[0]),
                         np.asarray(trailer_polygon(state, params).exterior.xy[0])])
    assert rig_length_m(params) == pytest.approx(float(xs.max() - xs.min()), abs=1e-9)


def test_apron_needs_a_yard_apron(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["apron", "paper-heading-30"]) == 2
    err = capsys.readouterr().err
    assert "yard.apron_depth_m" in err and "no yard apron" in err


def test_apron_rejects_a_bad_limit(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["apron", "dock-alley", "--limit-m", "-3"]) == 2
    assert "--limit-m must be a finite depth > 0 m" in capsys.readouterr().err


def test_apron_exit_1_when_no_depth_up_to_the_limit_works(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # The start pose (18 m in front of the entrance) does not fit in a 19 m apron.
    path = tmp_path / "a.json"
    assert main(["apron", "dock-alley", "--limit-m", "19", "--json", str(path),
                 "--out", str(tmp_path)]) == 1
    assert "no apron depth up to the limit 19 m" in capsys.readouterr().out
    data = json.loads(path.read_text())
    assert set(data) == KEYS and data["min_apron_depth_m"] is None
    assert [p["status"] for p in data["probes"]] == ["start_blocked"]


def test_apron_dock_alley_near_the_minimum(tmp_path: Path) -> None:
    path = tmp_path / "a.json"
    assert main(["apron", "dock-alley", "--low-m", "19.6", "--limit-m", "20.2", "--json",
                 str(path), "--out", str(tmp_path)]) == 0
    data = json.loads(path.read_text())
    assert set(data) == KEYS
    probes = data["probes"]
    assert all(set(p) == {"apron_depth_m", "status", "length_m", "legs"} for p in probes)
    ok = [p["apron_depth_m"] for p in probes if p["status"] == "solved"]
    bad = [p["apron_depth_m"] for p in probes if p["status"] != "solved"]
    assert data["min_apron_depth_m"] == min(ok) and (not bad or max(bad) < min(ok))
    assert all(p["legs"] == 2 and p["length_m"] > 0 for p in probes if p["status"] == "solved")
    assert data["rule_of_thumb_m"] == pytest.approx(2 * data["rig_length_m"] + 2.0)
    assert math.isclose(data["rig_length_m"], rig_length_m(VehicleParams()))
    assert (tmp_path / "plan_path.png").stat().st_size > 1000


def test_probes_share_a_planner_that_certifies_its_plans_again() -> None:
    # a plan certified at 21 m is certified again at 40 m (more room) without planning
    held = HeldPlanner()
    shallow = probe_depth("dock-alley", (), 21.0, "alley-dock", held)
    assert shallow.ok and shallow.result is not None
    assert not shallow.result.verdict_details.get("reused")
    deep = probe_depth("dock-alley", (), 40.0, "alley-dock", held)
    assert deep.ok and deep.result is not None
    assert deep.result.verdict_details.get("reused") is True
    assert deep.result.iterations == 0 and deep.length_m == shallow.length_m
    # certified in the deeper apron: its wall is farther, so the clearance to it is larger
    assert deep.result.clearance_by_obstacle_m["boundary"] > (
        shallow.result.clearance_by_obstacle_m["boundary"])
    assert deep.result.clearance_m >= 0.3
