"""The search front end (planner.search): its primitives, paths, heuristic and symmetry."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from planner.search import SearchSettings, search_alley
from planner.search.motion import integrate
from planner.settings import PlanTask
from tests.planner.conftest import boxed_in_yard
from vehicle.clearance import certify_path_clearance
from vehicle.kinematics import rk4_step
from vehicle.params import VehicleParams
from vehicle.yard import Obstacle, Slot, Yard, dock_yard

V = VehicleParams()
SLOT = Slot(0.0, 0.0, 90.0, 3.6, 16.0)
FAST = SearchSettings(funnel_straight_m=24.0, funnel_arc_m=16.0, funnel_line_m=6.0,
                      funnel_branch_m=2.0, max_nodes=400)


def _yard(mirror: bool = False) -> Yard:
    yard = dock_yard(SLOT, clearance_m=0.3, apron_depth_m=36.0, apron_half_width_m=20.0,
                     left=1, right=1, occupied=[-1, 1])
    if not mirror:
        return yard
    flip = np.array([-1.0, 1.0])
    assert yard.boundary is not None
    return Yard(tuple(Obstacle(o.name, o.polygon * flip) for o in yard.obstacles),
                yard.boundary * flip, yard.clearance_m)


def _task(x: float, y: float, heading_deg: float, yard: Yard) -> PlanTask:
    return PlanTask(start_xy=(x, y), start_heading_rad=math.radians(heading_deg),
                    goal_xy=(0.0, 0.0), goal_heading_rad=0.0, vehicle=V, yard=yard,
                    slot=SLOT, min_radius_m=15.0)


def test_primitives_follow_the_shared_model() -> None:
    state = np.array([1.0, 2.0, 0.3, 0.1])
    d, k = np.array([1.0, -1.0, -1.0]), np.array([1 / 15, 0.0, -1 / 20])
    out = integrate(state, d, k, 4.0, 16, V.lengths)
    for j in range(3):
        x = np.array([*state, math.atan(k[j] * V.tractor_wheelbase_m)])
        for _ in range(400):  # 4 m at 1 m/s in time steps of 10 ms
            x = rk4_step(x, np.array([d[j], 0.0]), V.lengths, 0.01)
        np.testing.assert_allclose(out[j, -1], x[:4], atol=1e-7)


@pytest.fixture(scope="module")
def near_stall() -> tuple[PlanTask, object]:
    task = _task(-0.8, 26.0, 92.0, _yard())
    return task, search_alley(task, FAST, max_cusps=1)


def test_found_path_keeps_the_clearance_by_the_certificate(near_stall: tuple) -> None:
    task, res = near_stall
    assert res.found, res.status
    for i, leg in enumerate(res.legs):
        parts = [leg.states]
        if i == len(res.legs) - 1 and res.funnel_samples < leg.states.shape[0]:
            cut = leg.states.shape[0] - res.funnel_samples
            parts = [leg.states[:cut], leg.states[cut:]]   # the junction is no motion
        for part in parts:
            if part.shape[0] < 2:
                continue
            s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(part[:, :2], axis=0).T))])
            states = np.column_stack([part, np.zeros(part.shape[0])])
            # chords understate the arc by < 1e-4 m per 0.5 m sample at R 15 m: widen s
            cert = certify_path_clearance(s * 1.001, states, 1 / 15.0, V, task.yard)
            assert cert.holds(task.yard.clearance_m), cert


def test_search_ends_docked(near_stall: tuple) -> None:
    task, res = near_stall
    last = res.legs[-1]
    assert last.direction < 0
    end = last.states[-1]
    axle = end[:2] + V.coupling_offset_m * np.array([math.cos(end[2]), math.sin(end[2])]) \
        - V.trailer_wheelbase_m * np.array([math.cos(end[3]), math.sin(end[3])])
    stop = SLOT.to_world(-(SLOT.depth_m - task.stop_margin_m) + V.trailer.rear_overhang_m, 0.0)
    np.testing.assert_allclose(axle, stop, atol=1e-9)
    assert abs(math.remainder(end[3] - SLOT.heading_rad, 2 * math.pi)) < 1e-9


def test_heuristic_never_exceeds_the_cost() -> None:
    task = _task(-0.6, 24.0, 91.0, _yard())
    astar = search_alley(task, FAST, max_cusps=0)
    dijkstra = search_alley(task, SearchSettings(**{**FAST.__dict__, "heuristic": False,
                                                     "max_nodes": 4000}), max_cusps=0)
    assert astar.found and dijkstra.found
    assert astar.heuristic_start_m <= dijkstra.cost + 1e-9
    assert dijkstra.cost <= astar.cost <= FAST.weight * dijkstra.cost


def test_mirrored_yard_gives_the_mirrored_path(near_stall: tuple) -> None:
    _, res = near_stall
    mirrored = search_alley(_task(0.8, 26.0, 88.0, _yard(mirror=True)), FAST, max_cusps=1)
    assert mirrored.found
    assert mirrored.cost == pytest.approx(res.cost, rel=1e-6)
    assert len(mirrored.legs) == len(res.legs)
    for a, b in zip(res.legs, mirrored.legs, strict=True):
        back = b.states.copy()
        back[:, 0] *= -1.0
        back[:, 2:4] = math.pi - back[:, 2:4]
        np.testing.assert_allclose(np.cos(back[:, 2:4]), np.cos(a.states[:, 2:4]), atol=1e-6)
        np.testing.assert_allclose(back[:, :2], a.states[:, :2], atol=1e-6)


def test_walled_in_start_is_search_exhausted() -> None:
    x, y, h = -20.0, 22.0, 0.0
    yard = boxed_in_yard(SLOT, x, y)
    res = search_alley(_task(x, y, h, yard), FAST, max_cusps=3)
    assert res.status == "exhausted"
    assert res.proven and res.expanded == 0     # the distance map: the rear axle is boxed in
    blind = search_alley(_task(x, y, h, yard), replace(FAST, distance_map=False), max_cusps=3)
    assert blind.status == "exhausted" and not blind.proven
    assert blind.expanded < FAST.max_nodes
