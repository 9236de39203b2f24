"""The alley dock (planner.manoeuvres.alley): one cusp, certified, ends in the slot; bad input;
mirrored."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from planner.certify.alley_necessary import blocked_heading, necessary_failure
from planner.certify.verify import certified_rate
from planner.curves import metrics
from planner.curves.legs import arc_parameters
from planner.manoeuvres import alley
from planner.manoeuvres.alley import alley_end_errors
from planner.ocp.alley_ocp import AlleyOcp
from planner.plan import PlanResult, plan
from planner.settings import PlanSettings, PlanTask
from vehicle.distance import yard_signed_distances
from vehicle.geometry import tractor_polygon, trailer_polygon
from vehicle.kinematics import trailer_heading_slope
from vehicle.params import VehicleParams
from vehicle.yard import Obstacle, Slot, Yard, box_polygon, dock_yard

SLOT = Slot(0.0, 0.0, 90.0, 3.6, 16.0)
VEHICLE = VehicleParams()
ALLEY = PlanSettings(manoeuvre="alley-dock")


def _yard(apron_depth_m: float = 36.0, obstacles: tuple[Obstacle, ...] = ()) -> Yard:
    return dock_yard(SLOT, clearance_m=0.3, apron_depth_m=apron_depth_m, apron_half_width_m=60.0,
                     left=3, right=3, occupied=(-3, -2, -1, 1, 2, 3), obstacles=obstacles)


def _task(x: float = -30.0, y: float = 18.0, heading: float = 0.0,
          apron_depth_m: float = 36.0, obstacles: tuple[Obstacle, ...] = ()) -> PlanTask:
    # the goal is not used by the alley dock (the slot defines the end)
    return PlanTask(start_xy=(x, y), start_heading_rad=heading, goal_xy=(0.0, 30.0),
                    goal_heading_rad=math.pi / 2, vehicle=VEHICLE, slot=SLOT,
                    yard=_yard(apron_depth_m, obstacles))


@pytest.fixture(scope="module")
def docked() -> tuple[PlanTask, PlanResult]:
    task = _task()
    return task, plan(task, ALLEY)


def _last_state(res: PlanResult) -> np.ndarray:
    s = res.legs[-1].samples
    return np.array([s.x_m[-1], s.y_m[-1], s.tractor_heading_rad[-1],
                     s.trailer_heading_rad[-1], 0.0])


def test_dock_alley_plans_one_cusp_certified(docked: tuple[PlanTask, PlanResult]) -> None:
    task, res = docked
    assert res.success, res.reason
    assert [leg.direction for leg in res.legs] == ["forward", "reverse"]
    assert res.clearance_m >= 0.3
    assert res.max_hitch_deg <= VEHICLE.max_hitch_deg
    assert res.min_radius_m >= task.min_radius_m  # certified, no slack
    assert res.length_m == pytest.approx(sum(leg.length_m for leg in res.legs))
    # the cusp: the reverse leg starts where the forward leg ends, bodies as they were
    f, r = res.legs[0].samples, res.legs[1].samples
    assert math.hypot(f.x_m[-1] - r.x_m[0], f.y_m[-1] - r.y_m[0]) < 1e-6
    assert abs(math.remainder(f.tractor_heading_rad[-1] - r.tractor_heading_rad[0],
                              2 * math.pi)) < 1e-6
    assert abs(f.trailer_heading_rad[-1] - r.trailer_heading_rad[0]) < 1e-9
    # the reverse leg's sharpness may exceed the forward bound, never the reverse one
    sig_f = task.sharpness_per_m2
    sig_r = sig_f * VEHICLE.forward_speed_mps / VEHICLE.reverse_speed_mps
    # the certificate refined where the coarse bound cannot decide (planner.certify.verify)
    rates = [certified_rate(leg.curve, sig)
             for leg, sig in zip(res.legs, (sig_f, sig_r), strict=True)]
    assert rates[0] <= sig_f  # certified, no slack
    assert rates[1] <= sig_r


def test_dock_alley_ends_in_the_slot(docked: tuple[PlanTask, PlanResult]) -> None:
    task, res = docked
    end = alley_end_errors(_last_state(res), SLOT, VEHICLE, task.stop_margin_m)
    assert abs(end.lateral_m) <= 0.01
    assert abs(end.along_m) <= 0.01
    assert abs(end.trailer_heading_error_rad) <= math.radians(0.1)
    assert abs(end.hitch_rad) <= math.radians(ALLEY.end_hitch_deg)


def _slope(th0: float, th1: float, k0: float, d: float) -> float:
    return float(trailer_heading_slope(th0, th1, k0, d, VEHICLE.lengths))


def _dense_trailer(res: PlanResult, spacing: float = 0.01) -> list[np.ndarray]:
    """Independent re-integration: RK4 of the hitch ODE on the curves at 1 cm, states."""
    out = []
    th1 = res.legs[0].samples.trailer_heading_rad[0]
    for leg in res.legs:
        d = 1.0 if leg.direction == "forward" else -1.0
        n = max(2, math.ceil(leg.length_m / spacing))
        s = np.linspace(0.0, leg.length_m, 2 * n + 1)
        u, _ = arc_parameters(leg.curve, s)
        pts = leg.curve.point(u)
        head = np.unwrap(np.asarray(metrics.heading(leg.curve, u)))
        th0 = head if d > 0 else head + math.pi
        k0 = d * np.asarray(metrics.curvature(leg.curve, u))
        h = leg.length_m / n
        th1s = [th1]
        for i in range(n):
            a, m, b = 2 * i, 2 * i + 1, 2 * i + 2
            k1 = _slope(th0[a], th1, k0[a], d)
            k2 = _slope(th0[m], th1 + h / 2 * k1, k0[m], d)
            k3 = _slope(th0[m], th1 + h / 2 * k2, k0[m], d)
            k4 = _slope(th0[b], th1 + h * k3, k0[b], d)
            th1 = th1 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            th1s.append(th1)
        out.append(np.column_stack([pts[::2, 0], pts[::2, 1], th0[::2], th1s,
                                    np.zeros(n + 1)]))
    return out


def test_dense_reintegration_agrees_with_the_certificate(
        docked: tuple[PlanTask, PlanResult]) -> None:
    task, res = docked
    assert task.yard is not None
    dense = _dense_trailer(res)
    for leg, states in zip(res.legs, dense, strict=True):
        s_dense = np.linspace(0.0, leg.length_m, states.shape[0])
        th1 = np.interp(leg.samples.s_m, s_dense, states[:, 3])
        assert np.max(np.abs(th1 - leg.samples.trailer_heading_rad)) < 1e-4
    allst = np.vstack(dense)[::5]
    hitch = np.degrees(np.max(np.abs(allst[:, 2] - allst[:, 3])))
    assert hitch <= res.max_hitch_deg + 1e-6
    obstacles = [shapely.Polygon(o.polygon) for o in task.yard.obstacles]
    assert task.yard.boundary is not None
    outside = shapely.Polygon(task.yard.boundary).exterior
    least = math.inf
    for st in allst:
        for body in (tractor_polygon(st, VEHICLE), trailer_polygon(st, VEHICLE)):
            assert shapely.Polygon(task.yard.boundary).contains(body)
            least = min(least, outside.distance(body), *(o.distance(body) for o in obstacles))
    assert least >= res.clearance_m - 1e-6  # the certificate is a lower bound
    assert least >= 0.3


def test_mirrored_start_plans() -> None:
    res = plan(_task(x=30.0, heading=math.pi), ALLEY)
    assert res.success, res.reason
    assert [leg.direction for leg in res.legs] == ["forward", "reverse"]
    assert res.clearance_m >= 0.3
    end = alley_end_errors(_last_state(res), SLOT, VEHICLE, 0.5)
    assert abs(end.lateral_m) <= 0.01 and abs(end.hitch_rad) <= math.radians(1.0)


def test_a_wall_the_seed_stays_clear_of_is_added_not_paid_as_margin() -> None:
    # From 21 m out the seed keeps far from the apron wall, so its half-plane is pruned; the
    # solution then crosses it, and the certificate's shortfall must add the wall back to the
    # OCP rather than raise the margin by metres (which made this start "infeasible").
    res = plan(_task(x=-25.0, y=21.0), ALLEY)
    assert res.success, res.reason
    assert res.clearance_m >= 0.3 and res.clearance_by_obstacle_m["boundary"] >= 0.3


def test_too_shallow_apron_is_infeasible_with_a_reason() -> None:
    res = plan(_task(y=5.0, apron_depth_m=8.0), ALLEY)
    assert not res.success
    assert res.status == "infeasible"
    assert "alley dock" in res.reason
    assert res.legs == () or res.clearance_m < 0.3 or res.violations
    # a local solver's verdict says so; only the necessary conditions claim a proof
    assert "not a proof" in res.reason or "necessary condition" in res.reason
    # which kind of infeasible, in the user's terms; the solver's words in the details
    assert res.verdict in ("proven", "search_exhausted", "optimiser_failed")
    assert not any(word in res.reason for word in ("IPOPT", "OCP", "seed"))
    assert res.to_json_dict()["verdict"] == res.verdict
    if res.verdict != "proven":
        assert {"attempts", "search"} <= set(res.verdict_details)


def test_a_spent_budget_ends_with_the_optimiser_s_verdict(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # no seed once the plan's iterations are spent: a verdict in the user's terms, never a
    # proof and never a silent success
    monkeypatch.setattr(alley, "ITERATION_BUDGET", 0)
    res = plan(_task(), ALLEY)
    assert not res.success
    assert res.verdict == "optimiser_failed"
    assert "budget for this plan was spent" in res.reason
    assert "necessary condition" not in res.reason
    assert all(a["stopped"] and a["seeds"] == 0 for a in res.verdict_details["attempts"])


def test_pieces_per_leg_give_the_union_s_solution(docked: tuple[PlanTask, PlanResult],
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    # the forward leg down the aisle carries no separating lines: same optimum, fewer rows
    task, res = docked
    monkeypatch.setattr(alley, "PER_LEG_PIECES", False)
    union = plan(task, ALLEY)
    assert union.success, union.reason
    assert [leg.length_m for leg in res.legs] == pytest.approx(
        [leg.length_m for leg in union.legs], abs=1e-3)
    assert res.clearance_m == pytest.approx(union.clearance_m, abs=1e-4)


def test_a_leg_without_pieces_has_no_separating_lines() -> None:
    n, k = 8, 4
    per_leg, union = AlleyOcp(n, (0, k), 4, False, legs=2), AlleyOcp(n, k, 4, False, legs=2)
    assert per_leg.pieces == (0, k) and union.pieces == (k, k)
    assert union.n_w - per_leg.n_w == 4 * n * k  # a line (angle, offset) per node, body, piece
    with pytest.raises(ValueError, match="one count per leg"):
        AlleyOcp(n, (k,), 4, False, legs=2)


def test_the_plannable_tasks_pass_the_necessary_conditions() -> None:
    # a necessary condition that fired here would be a false proof
    for task in (_task(), _task(x=30.0, heading=math.pi), _task(x=-25.0, y=21.0),
                 _task(y=5.0, apron_depth_m=8.0)):
        assert necessary_failure(task, ALLEY) is None


def test_a_six_metre_apron_is_proven_infeasible_before_any_solve() -> None:
    res = plan(_task(y=3.0, apron_depth_m=6.0), ALLEY)
    assert not res.success and res.status == "infeasible"
    assert res.iterations == 0 and res.legs == ()
    assert "alley dock" in res.reason and "necessary condition" in res.reason
    assert "the trailer has to turn from 0.0° to the slot's 90.0°" in res.reason


def test_a_start_short_of_the_clearance_is_infeasible_before_any_solve() -> None:
    # the tractor's side 0.25 m from the apron's wall: the fixed start cannot keep 0.3 m
    res = plan(_task(y=36.0 - 0.25 - VEHICLE.tractor.width_m / 2), ALLEY)
    assert res.status == "infeasible" and res.iterations == 0
    assert "start pose" in res.reason and "boundary" in res.reason
    assert res.verdict == "proven" and res.verdict_details["key"] == "start"
    assert res.reason.endswith("change start.")


def test_a_bollard_where_the_parked_tractor_stands_is_infeasible_before_any_solve() -> None:
    # the parked tractor's front reaches about 1.8 m out of the entrance line
    bollard = Obstacle("bollard", box_polygon(0.0, 2.2, 0.0, 0.6, 0.6))
    res = plan(_task(obstacles=(bollard,)), ALLEY)
    assert res.status == "infeasible" and res.iterations == 0
    assert "parked rig" in res.reason and "bollard" in res.reason


def test_a_blocked_trailer_heading_has_no_clear_pose_on_a_grid() -> None:
    # independent of the Minkowski sums: the exact signed distances at poses on a grid
    yard = _yard(6.0)
    heading = math.radians(45.0)
    assert blocked_heading(yard, VEHICLE, heading)
    xs, ys = np.meshgrid(np.arange(-15.0, 15.0, 0.5), np.arange(-16.0, 6.0, 0.5))
    for psi in np.radians(np.arange(-60.0, 61.0, 15.0)):
        th0 = heading + psi
        # trailer axle on the grid, the tractor's rear axle from the kingpin
        kx = xs.ravel() + VEHICLE.trailer_wheelbase_m * math.cos(heading)
        ky = ys.ravel() + VEHICLE.trailer_wheelbase_m * math.sin(heading)
        states = np.column_stack([kx - VEHICLE.coupling_offset_m * math.cos(th0),
                                  ky - VEHICLE.coupling_offset_m * math.sin(th0),
                                  np.full(kx.size, th0), np.full(kx.size, heading),
                                  np.zeros(kx.size)])
        least = yard_signed_distances(states, VEHICLE, yard).min(axis=(0, 1))
        assert float(least.max()) < 0.3
    assert not blocked_heading(_yard(36.0), VEHICLE, heading)


@pytest.mark.parametrize("value", [1, 0, 2.5, True])
def test_max_legs_below_two_rejected(value: object) -> None:
    with pytest.raises(ValueError, match="max_legs"):
        PlanSettings(manoeuvre="alley-dock", max_legs=value)  # type: ignore[arg-type]


def test_unknown_manoeuvre_and_cusp_steering_rejected() -> None:
    with pytest.raises(ValueError, match=r"manoeuvre.*allowed: paper, alley-dock"):
        PlanSettings(manoeuvre="k-turn")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"cusp_steering.*allowed: at-rest, continuous"):
        PlanSettings(cusp_steering="sometimes")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="end_hitch_deg"):
        PlanSettings(end_hitch_deg=0.0)


def test_alley_dock_needs_vehicle_and_slot() -> None:
    task = PlanTask(start_xy=(0.0, 0.0), start_heading_rad=0.0, goal_xy=(10.0, 0.0),
                    goal_heading_rad=0.0)
    res = plan(task, ALLEY)
    assert not res.success and res.status == "invalid_task"
    assert "slot" in res.reason


def test_continuous_cusp_steering_keeps_the_curvature(
        docked: tuple[PlanTask, PlanResult]) -> None:
    _, at_rest = docked
    res = plan(_task(), PlanSettings(manoeuvre="alley-dock", cusp_steering="continuous"))
    assert res.success, res.reason
    f, r = res.legs[0].samples, res.legs[1].samples
    assert abs(f.curvature_per_m[-1] - r.curvature_per_m[0]) <= 1e-6
    # the at-rest optimum steers at the cusp; continuity costs length
    assert abs(at_rest.legs[0].samples.curvature_per_m[-1]
               - at_rest.legs[1].samples.curvature_per_m[0]) > 1e-3
    assert res.length_m >= 0.995 * at_rest.length_m  # a relaxation (up to local optima)
