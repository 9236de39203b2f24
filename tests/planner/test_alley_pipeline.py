"""The alley dock's seed sources (the seam a global search plugs into) and its stages."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator

import pytest

from planner import Planner, PlanResult, PlanSettings, PlanTask, plan
from planner.manoeuvres import alley, alley_stages
from planner.ocp.alley_ocp import Seed, leg_directions
from vehicle.params import VehicleParams
from vehicle.yard import Slot, dock_yard

SLOT = Slot(0.0, 0.0, 90.0, 3.6, 16.0)
ALLEY = PlanSettings(manoeuvre="alley-dock")
TASK = PlanTask(start_xy=(-30.0, 18.0), start_heading_rad=0.0, goal_xy=(0.0, 30.0),
                goal_heading_rad=math.pi / 2, vehicle=VehicleParams(), slot=SLOT,
                yard=dock_yard(SLOT, clearance_m=0.3, apron_depth_m=36.0,
                               apron_half_width_m=60.0, left=3, right=3,
                               occupied=(-3, -2, -1, 1, 2, 3)))


@pytest.fixture(scope="module")
def default() -> PlanResult:
    return plan(TASK, ALLEY)


def test_sources_are_asked_in_order_per_number_of_legs(default: PlanResult) -> None:
    asked: list[tuple[float, ...]] = []

    def nothing(su: alley_stages.AlleySetup, directions: tuple[float, ...]) -> Iterator[Seed]:
        asked.append(directions)
        return iter(())

    res = alley.plan_alley(TASK, Planner(ALLEY).problems, (nothing, alley.hand_seeds))
    assert asked == [leg_directions(2)]  # two legs certified: no other count was asked
    hand = alley.plan_alley(TASK, Planner(ALLEY).problems, (alley.hand_seeds,))
    assert res.success and res.to_json_dict()["legs"] == hand.to_json_dict()["legs"]
    assert res.length_m == hand.length_m and res.reason == hand.reason
    # the default sources (the search's path first) certify the same dock
    assert default.success and default.length_m == pytest.approx(hand.length_m, rel=5e-3)


def test_the_search_path_goes_first_and_sets_the_number_of_legs() -> None:
    """The default sources ask the search first; the hand seeds are its fallback and are
    not asked when the search's seed certifies."""
    asked: list[str] = []

    def hand(su: alley_stages.AlleySetup, directions: tuple[float, ...]) -> Iterator[Seed]:
        asked.append("hand")
        yield from alley.hand_seeds(su, directions)

    assert alley.SEED_SOURCES[0] is alley.search_seeds
    res = alley.plan_alley(TASK, Planner(ALLEY).problems, (alley.search_seeds, hand))
    assert res.success and asked == []


def test_a_seed_on_another_grid_from_a_first_source_is_used(default: PlanResult) -> None:
    """A source (as a search would be) yields one seed on its own grid, first: the planner
    resamples it and certifies from it; the hand seeds are not asked."""
    hand_asked = []

    def coarse_source(su: alley_stages.AlleySetup, directions: tuple[float, ...]
                      ) -> Iterator[Seed]:
        first = next(iter(alley.hand_seeds(su, directions)))
        yield dataclasses.replace(alley_stages.resampled(first, 10), source="search")

    def hand(su: alley_stages.AlleySetup, directions: tuple[float, ...]) -> Iterator[Seed]:
        hand_asked.append(directions)
        yield from alley.hand_seeds(su, directions)

    res = alley.plan_alley(TASK, Planner(ALLEY).problems, (coarse_source, hand))
    assert res.success, res.reason
    assert [leg.direction for leg in res.legs] == ["forward", "reverse"]
    assert hand_asked == []
    assert res.length_m == pytest.approx(default.length_m, rel=0.02)


def test_no_source_means_no_seed_and_an_honest_failure() -> None:
    res = alley.plan_alley(TASK, Planner(dataclasses.replace(ALLEY, max_legs=3)).problems, ())
    assert not res.success and res.status == "solver_failed"
    assert "nothing was tried" in res.reason
    assert [a["seeds"] for a in res.verdict_details["attempts"]] == [0, 0]


def test_the_stages_pass_frozen_values() -> None:
    su = alley_stages.setup(TASK, ALLEY, Planner(ALLEY).problems)
    sd = next(iter(alley.hand_seeds(su, leg_directions(2))))
    at = alley_stages.attempt(su, sd, union=False)
    assert at.seed is sd and len(at.bounds.chosen) == 2
    for value in (su, sd, at, at.bounds):
        with pytest.raises(dataclasses.FrozenInstanceError):
            value.source = "x"  # type: ignore[misc]
