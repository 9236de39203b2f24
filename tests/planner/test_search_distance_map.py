"""The search's obstacle-aware distance map (planner.search.distance_map): a lower bound on
the rear axle's remaining path, checked against exact shortest paths; its proof that the dock
is out of reach; determinism and mirror symmetry."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from scipy.sparse.csgraph import dijkstra
from shapely.geometry import Polygon

from planner.search import SearchSettings, search_alley, task_distance_map
from planner.search.distance_map import DistanceMap, axle_radius, build_distance_map
from planner.settings import PlanTask
from tests.planner.conftest import boxed_in_yard
from vehicle.params import VehicleParams
from vehicle.yard import Obstacle, Slot, Yard, box_polygon, dock_yard

RHO = 1.3
JUMP = math.sqrt(2.0)
DOCK = np.array([0.0, 0.0])
LO, HI = np.array([-12.0, -14.0]), np.array([22.0, 14.0])
WALL = box_polygon(8.0, 0.0, 0.0, 1.0, 12.0)      # across the way, 8 m from the dock


def _ccw(poly: np.ndarray) -> np.ndarray:
    return poly if Polygon(poly).exterior.is_ccw else poly[::-1]


def _map(pieces: list[np.ndarray]) -> DistanceMap:
    m = build_distance_map([_ccw(np.asarray(p, float)) for p in pieces], DOCK, LO, HI,
                           inflation_m=RHO, jump_m=JUMP, cell_m=0.25)
    assert m is not None
    return m


def _geodesic(obstacle: Polygon, points: np.ndarray) -> np.ndarray:
    """Exact shortest paths to the dock around ``obstacle`` inflated by RHO, through a
    visibility graph of the inflation's polygon (its vertices lie on the true offset curve, so
    the polygon is inside the true inflation: these lengths are at most the true ones)."""
    grown = obstacle.buffer(RHO, quad_segs=64)
    inner = grown.buffer(-1e-7)
    verts = np.asarray(grown.exterior.coords)[:-1]
    nodes = np.vstack([verts, DOCK[None]])
    n = nodes.shape[0]
    a, b = np.triu_indices(n, 1)
    lines = shapely.linestrings(np.stack([nodes[a], nodes[b]], axis=1))
    ok = ~shapely.intersects(lines, inner)
    w = np.full((n, n), np.inf)
    w[a[ok], b[ok]] = np.hypot(*(nodes[a[ok]] - nodes[b[ok]]).T)
    w = np.minimum(w, w.T)
    w[~np.isfinite(w)] = 0.0
    to_dock = dijkstra(w, directed=False, indices=n - 1)
    out = np.empty(points.shape[0])
    for q, p in enumerate(points):
        seg = shapely.linestrings(np.stack([np.broadcast_to(p, nodes.shape), nodes], axis=1))
        seen = ~shapely.intersects(seg, inner)
        out[q] = np.min(np.where(seen, np.hypot(*(nodes - p).T) + to_dock, np.inf))
    return out


def _free_points(obstacle: Polygon, step: float = 0.73) -> np.ndarray:
    xs, ys = np.arange(LO[0] + 1, HI[0] - 1, step), np.arange(LO[1] + 1, HI[1] - 1, step)
    pts = np.array([(x, y) for x in xs for y in ys])
    return pts[shapely.distance(shapely.points(pts), obstacle) >= RHO]


def test_potential_is_at_most_the_exact_shortest_path_around_a_wall() -> None:
    wall = Polygon(WALL)
    m = _map([WALL])
    pts = _free_points(wall)
    phi, free = m.potential(pts)
    assert np.all(free)
    exact = _geodesic(wall, pts)
    assert np.all(phi <= exact + 1e-9), float(np.max(phi - exact))
    assert np.all(m.bound(pts) <= np.maximum(exact - JUMP, 0.0) + 1e-9)
    # behind the wall the map knows the way round: far above the straight line
    behind = pts[(pts[:, 0] > 10.0) & (np.abs(pts[:, 1]) < 2.0)]
    assert behind.size
    straight = np.hypot(*(behind - DOCK).T)
    assert np.all(m.bound(behind) > straight - JUMP + 2.0)
    assert np.all(m.bound(behind) >= 0.85 * exact[(pts[:, 0] > 10.0)
                                                 & (np.abs(pts[:, 1]) < 2.0)] - JUMP)


def test_in_the_open_the_map_is_at_most_the_straight_line_and_near_it() -> None:
    m = _map([])
    rng = np.random.default_rng(3)
    pts = rng.uniform(LO + 1, HI - 1, size=(500, 2))
    phi, free = m.potential(pts)
    straight = np.hypot(*(pts - DOCK).T)
    assert np.all(free)
    assert np.all(phi <= straight + 1e-9)
    assert np.all(phi >= straight / math.sqrt(4 - 2 * math.sqrt(2)) - 0.3)


def test_an_enclosed_region_is_proven_unreachable() -> None:
    ring = [box_polygon(15.0, 0.0, 0.0, 1.0, 10.0), box_polygon(5.0, 0.0, 0.0, 1.0, 10.0),
            box_polygon(10.0, 4.5, 0.0, 11.0, 1.0), box_polygon(10.0, -4.5, 0.0, 11.0, 1.0)]
    m = _map(ring)
    inside, outside = np.array([10.0, 0.0]), np.array([-5.0, 8.0])
    assert m.unreachable(inside)
    assert math.isinf(float(m.bound(inside[None])[0]))
    assert not m.unreachable(outside)
    assert math.isfinite(float(m.bound(outside[None])[0]))
    # a point the rear axle cannot occupy proves nothing
    assert not m.unreachable(np.array([15.0, 0.0]))


# ---------------------------------------------------------------- on an alley-dock yard

V = VehicleParams()
SLOT = Slot(0.0, 0.0, 90.0, 3.6, 16.0)
FAST = SearchSettings(funnel_straight_m=24.0, funnel_arc_m=16.0, funnel_line_m=6.0,
                      funnel_branch_m=2.0, max_nodes=400)


def _yard(mirror: bool = False) -> Yard:
    post = Obstacle("post", box_polygon(-6.0, 22.0, 0.0, 1.0, 1.0))
    yard = dock_yard(SLOT, clearance_m=0.3, apron_depth_m=36.0, apron_half_width_m=20.0,
                     left=1, right=1, occupied=[-1, 1], obstacles=[post])
    if not mirror:
        return yard
    flip = np.array([-1.0, 1.0])
    assert yard.boundary is not None
    return Yard(tuple(Obstacle(o.name, (o.polygon * flip)[::-1]) for o in yard.obstacles),
                yard.boundary[::-1] * flip, yard.clearance_m)


def _task(x: float, y: float, heading_deg: float, yard: Yard) -> PlanTask:
    return PlanTask(start_xy=(x, y), start_heading_rad=math.radians(heading_deg),
                    goal_xy=(0.0, 0.0), goal_heading_rad=0.0, vehicle=V, yard=yard,
                    slot=SLOT, min_radius_m=15.0)


def test_the_inflation_is_the_tractor_disc_plus_the_clearance() -> None:
    m, _ = task_distance_map(_task(-8.0, 26.0, 0.0, _yard()), FAST)
    assert m is not None
    assert axle_radius(V) == pytest.approx(min(V.tractor.width_m / 2, V.tractor.rear_overhang_m))
    assert m.inflation_m == pytest.approx(axle_radius(V) + 0.3)
    assert m.lipschitz <= math.sqrt(4 - 2 * math.sqrt(2)) + 1e-9


def test_the_map_is_deterministic_and_mirror_symmetric() -> None:
    task = _task(-8.0, 26.0, 0.0, _yard())
    a, frame = task_distance_map(task, FAST)
    b, _ = task_distance_map(task, FAST)
    m, _ = task_distance_map(_task(8.0, 26.0, 180.0, _yard(mirror=True)), FAST)
    assert a is not None and b is not None and m is not None
    np.testing.assert_array_equal(a.values, b.values)
    assert (a.x0, a.j0, a.lipschitz) == (m.x0, m.j0, m.lipschitz)
    np.testing.assert_array_equal(a.free, m.free[:, ::-1])
    np.testing.assert_allclose(a.values, m.values[:, ::-1], rtol=0, atol=1e-9)
    rng = np.random.default_rng(5)
    pts = rng.uniform([-30.0, -20.0], [-1.0, 20.0], size=(400, 2))
    np.testing.assert_allclose(a.bound(pts), m.bound(pts * [1.0, -1.0]), rtol=0, atol=1e-9)
    assert frame is not None


def test_the_map_is_below_the_remaining_length_of_a_found_path() -> None:
    task = _task(-1.5, 26.0, 95.0, _yard())
    res = search_alley(task, FAST, max_cusps=0)
    assert res.found, res.status
    m, frame = task_distance_map(task, FAST)
    assert m is not None
    pts = frame.points(np.concatenate([leg.states[:, :2] for leg in res.legs]))
    remaining = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts[::-1], axis=0).T))])
    bound = m.bound(pts)
    assert np.all(bound <= remaining[::-1] + 1e-9)
    assert res.heuristic_start_m <= res.cost


def test_a_boxed_in_start_is_a_proven_verdict_before_any_solve() -> None:
    from planner import Planner, PlanSettings

    x, y = 5.0, 24.0
    yard = boxed_in_yard(SLOT, x, y)
    res = Planner(PlanSettings(manoeuvre="alley-dock")).plan(_task(x, y, 0.0, yard))
    assert res.status == "infeasible" and res.verdict == "proven"
    assert res.iterations == 0
    assert "rear axle cannot get from the start" in res.reason and "\n" not in res.reason
    details = res.verdict_details
    assert details["key"] == "start" and details["search"]["proven"]
    assert details["search"]["inflation_m"] == pytest.approx(axle_radius(V) + 0.3)
