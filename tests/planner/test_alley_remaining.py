"""The alley dock's remaining legs from a cusp (planner.manoeuvres.alley_remaining): exactly the
given directions, warm from the planned legs, certified for the given vehicle; bad warm starts
are ``invalid_task``."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from planner import Planner, PlanResult, PlanSettings, PlanTask, WarmLeg
from planner.ocp.alley_ocp import leg_directions, remaining_directions
from vehicle.params import VehicleParams
from vehicle.yard import Slot, dock_yard

SLOT = Slot(0.0, 0.0, 90.0, 3.6, 16.0)
VEHICLE = VehicleParams()
SETTINGS = PlanSettings(manoeuvre="alley-dock", max_legs=4, end_hitch_deg=1.0,
                        cusp_steering="at-rest")


def _task() -> PlanTask:
    yard = dock_yard(SLOT, clearance_m=0.3, apron_depth_m=36.0, apron_half_width_m=60.0,
                     left=3, right=3, occupied=(-3, -2, -1, 1, 2, 3))
    return PlanTask(start_xy=(-30.0, 18.0), start_heading_rad=0.0, goal_xy=(0.0, 30.0),
                    goal_heading_rad=math.pi / 2, vehicle=VEHICLE, slot=SLOT, yard=yard,
                    min_radius_m=15.0)


@pytest.fixture(scope="module")
def planned() -> tuple[Planner, PlanTask, PlanResult]:
    planner = Planner(SETTINGS)
    task = _task()
    result = planner.plan(task)
    assert result.success and [leg.direction for leg in result.legs] == ["forward", "reverse"]
    return planner, task, result


def _at_cusp(task: PlanTask, result: PlanResult, vehicle: VehicleParams) -> PlanTask:
    """The task from the planned cusp, at rest, with the reverse leg's start curvature."""
    s = result.legs[1].samples
    th0, th1 = float(s.tractor_heading_rad[0]), float(s.trailer_heading_rad[0])
    return dataclasses.replace(task, start_xy=(float(s.x_m[0]), float(s.y_m[0])),
                               start_heading_rad=th0, start_hitch_rad=th0 - th1,
                               start_curvature=float(s.curvature_per_m[0]), vehicle=vehicle)


def test_one_reverse_leg_remains_but_a_whole_dock_has_two() -> None:
    assert remaining_directions(1) == (-1.0,)
    assert remaining_directions(2) == leg_directions(2) == (1.0, -1.0)
    assert remaining_directions(3) == leg_directions(3)
    with pytest.raises(ValueError):
        leg_directions(1)
    with pytest.raises(ValueError):
        remaining_directions(0)


def test_from_the_planned_cusp_the_planned_reverse_leg_comes_back_certified(
        planned: tuple[Planner, PlanTask, PlanResult]) -> None:
    planner, task, result = planned
    built = dict(planner.built)
    again = planner.plan_remaining(_at_cusp(task, result, VEHICLE), result.legs[1:])
    assert again.success, again.reason
    assert [leg.direction for leg in again.legs] == ["reverse"]
    assert again.legs[0].length_m == pytest.approx(result.legs[1].length_m, rel=0.01)
    end, planned_end = again.legs[0].samples, result.legs[1].samples
    assert math.hypot(end.x_m[-1] - planned_end.x_m[-1], end.y_m[-1] - planned_end.y_m[-1]) < 0.05
    assert again.clearance_m >= 0.3
    assert planner.built["AlleyOcp"] <= built["AlleyOcp"] + 1  # one new build: the one-leg OCP


def test_the_legs_as_a_tracker_holds_them_are_the_same_warm_start(
        planned: tuple[Planner, PlanTask, PlanResult]) -> None:
    planner, task, result = planned
    warm = tuple(WarmLeg(leg.direction, leg.samples) for leg in result.legs[1:])
    again = planner.plan_remaining(_at_cusp(task, result, VEHICLE), warm)
    assert again.success, again.reason
    assert again.legs[0].length_m == pytest.approx(result.legs[1].length_m, rel=0.01)


def test_a_longer_trailer_is_certified_for_that_trailer_or_fails_with_a_reason(
        planned: tuple[Planner, PlanTask, PlanResult]) -> None:
    planner, task, result = planned
    longer = dataclasses.replace(VEHICLE, trailer_wheelbase_m=1.1 * VEHICLE.trailer_wheelbase_m)
    at_cusp = _at_cusp(task, result, longer)
    again = planner.plan_remaining(at_cusp, result.legs[1:])
    assert again.status in ("solved", "acceptable", "infeasible", "solver_failed")
    assert again.reason
    if again.success:  # independently: the legs re-integrated for the longer trailer
        assert [leg.direction for leg in again.legs] == ["reverse"]
        assert again.clearance_m >= 0.3
    else:
        assert not again.legs or again.status == "infeasible"


def test_a_warm_start_of_the_wrong_directions_is_an_invalid_task(
        planned: tuple[Planner, PlanTask, PlanResult]) -> None:
    planner, task, result = planned
    at_cusp = _at_cusp(task, result, VEHICLE)
    for legs in (result.legs[:1], result.legs[::-1], ()):  # forward only; reverse first; none
        bad = planner.plan_remaining(at_cusp, legs)
        assert bad.status == "invalid_task" and not bad.success
        assert "remaining" in bad.reason


def test_remaining_legs_need_the_alley_dock_settings(
        planned: tuple[Planner, PlanTask, PlanResult]) -> None:
    planner, task, result = planned
    paper = planner.with_settings(PlanSettings())
    bad = paper.plan_remaining(_at_cusp(task, result, VEHICLE), result.legs[1:])
    assert bad.status == "invalid_task" and "alley dock only" in bad.reason


def test_one_leg_certificate_has_no_cusp(planned: tuple[Planner, PlanTask, PlanResult]) -> None:
    """The certificate of a single leg: no cusp steering to compare (it is 0), the rest as for
    a whole dock."""
    planner, task, result = planned
    again = planner.plan_remaining(_at_cusp(task, result, VEHICLE), result.legs[1:])
    assert again.success, again.reason
    assert again.violations["cusp_steering"] == 0.0
    assert again.violations["end_position"] <= 0.01
    assert all(np.isfinite(v) for v in again.violations.values())


def _moved(task: PlanTask, dx: float, dy: float, heading_deg: float, hitch_deg: float,
           trailer_scale: float) -> PlanTask:
    """``task`` (from the planned cusp) with the truck a little off it and another trailer."""
    assert task.vehicle is not None
    vehicle = dataclasses.replace(
        task.vehicle, trailer_wheelbase_m=trailer_scale * task.vehicle.trailer_wheelbase_m)
    return dataclasses.replace(
        task, start_xy=(task.start_xy[0] + dx, task.start_xy[1] + dy),
        start_heading_rad=task.start_heading_rad + math.radians(heading_deg),
        start_hitch_rad=task.start_hitch_rad + math.radians(hitch_deg), vehicle=vehicle)


@pytest.mark.parametrize("off", [
    (0.014, -0.023, -0.20, -0.43, 0.911),  # a shorter trailer, the truck a few cm off
    (0.031, 0.031, -0.50, -0.17, 0.918),
    (0.020, 0.011, -0.03, -0.20, 1.0),  # the plan's trailer: only the relieved re-solve docks
])
def test_from_a_cusp_a_little_off_the_plan_the_reverse_leg_is_certified_from_there(
        planned: tuple[Planner, PlanTask, PlanResult], off: tuple[float, ...]) -> None:
    planner, task, result = planned
    moved = _moved(_at_cusp(task, result, VEHICLE), *off)
    again = planner.plan_remaining(moved, result.legs[1:])
    assert again.success, again.reason
    (leg,) = again.legs
    assert leg.direction == "reverse"
    start = leg.samples
    assert math.hypot(start.x_m[0] - moved.start_xy[0], start.y_m[0] - moved.start_xy[1]) < 1e-6
    assert abs(math.remainder(start.tractor_heading_rad[0] - moved.start_heading_rad,
                              2 * math.pi)) < 1e-6
    # the trailer axle stops where the plan's did and the rig ends straight: the tractor ends
    # the trailer's change of length from the planned end
    assert moved.vehicle is not None
    moved_by = math.hypot(start.x_m[-1] - result.legs[1].samples.x_m[-1],
                          start.y_m[-1] - result.legs[1].samples.y_m[-1])
    assert moved_by == pytest.approx(
        abs(moved.vehicle.trailer_wheelbase_m - VEHICLE.trailer_wheelbase_m), abs=0.05)
    assert again.clearance_m >= 0.3  # the certificate's, along the whole motion
    assert again.violations["end_position"] <= 0.01


def test_a_cusp_one_reverse_leg_cannot_dock_from_is_a_status_with_both_attempts(
        planned: tuple[Planner, PlanTask, PlanResult]) -> None:
    """A 10 % longer trailer from the planned cusp: the plan's reverse leg turns at R_min, so
    one reverse leg cannot bring the longer trailer into the stall (without obstacles
    neither); the re-plan says so and gives no legs (the caller keeps the old ones)."""
    planner, task, result = planned
    longer = _moved(_at_cusp(task, result, VEHICLE), 0.0, 0.0, 0.0, 0.0, 1.1)
    for cusp in (longer, dataclasses.replace(longer, yard=None)):
        again = planner.plan_remaining(cusp, result.legs[1:])
        assert not again.success and again.status in ("infeasible", "solver_failed")
        assert not again.legs and again.reason
    assert "nor again with the nodes keeping the clearance alone" in planner.plan_remaining(
        longer, result.legs[1:]).reason
