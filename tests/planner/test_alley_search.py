"""The search's path seeds the alley OCP (planner.manoeuvres.alley.search_seeds)."""

from __future__ import annotations

import importlib
import math

import pytest

from planner.plan import Planner
from planner.settings import PlanSettings, PlanTask
from vehicle.params import VehicleParams
from vehicle.yard import Slot, dock_yard

SLOT = Slot(0.0, 0.0, 90.0, 3.6, 16.0)
ALLEY = PlanSettings(manoeuvre="alley-dock")


def _task() -> PlanTask:
    yard = dock_yard(SLOT, clearance_m=0.3, apron_depth_m=36.0, apron_half_width_m=60.0,
                     left=3, right=3, occupied=(-3, -2, -1, 1, 2, 3))
    return PlanTask(start_xy=(-30.0, 18.0), start_heading_rad=0.0, goal_xy=(0.0, 30.0),
                    goal_heading_rad=math.pi / 2, vehicle=VehicleParams(), slot=SLOT, yard=yard)


def test_the_search_seed_alone_certifies_the_same_dock() -> None:
    alley = importlib.import_module("planner.manoeuvres.alley")
    hand = Planner(ALLEY, reuse=False).plan(_task())
    problems = Planner(ALLEY, reuse=False).problems
    searched = alley.plan_alley(_task(), problems, (alley.search_seeds,))
    assert hand.success and searched.success, searched.reason
    assert [leg.direction for leg in searched.legs] == ["forward", "reverse"]
    assert searched.length_m == pytest.approx(hand.length_m, rel=5e-3)
    assert searched.clearance_m >= 0.3


def test_a_search_path_whose_end_the_certified_trailer_misses_certifies(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # generated yard-0-001: the OCP from the search's path ends where its RK4 trailer is
    # docked, the certified trailer 12 mm off; the end target moved by the miss certifies
    # on the same grid, without the fallback seeds
    from scenarios import plan_settings, plan_task
    from scenarios.yardgen import generate_yard

    alley = importlib.import_module("planner.manoeuvres.alley")
    stages = importlib.import_module("planner.manoeuvres.alley_stages")
    scenario = generate_yard(1, 0).load()
    task, settings = plan_task(scenario), plan_settings(scenario)
    problems = Planner(settings, reuse=False).problems
    res = alley.plan_alley(task, problems, (alley.search_seeds,))
    assert res.success, res.reason
    assert res.violations["end_position"] <= 0.01
    monkeypatch.setattr(stages, "END_CORRECTIONS", 0)
    uncorrected = alley.plan_alley(task, Planner(settings, reuse=False).problems,
                                   (alley.search_seeds,))
    assert not uncorrected.success
    assert "end_position" in uncorrected.reason
