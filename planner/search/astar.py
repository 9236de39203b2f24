"""Hybrid A* over (x, y, θ0, θ1) in both directions, finished by the docking funnel.

Nodes are states reached by motion primitives (:mod:`planner.search.motion`); a node is kept
when its cell — (x, y) in ``xy_cell_m`` squares, θ0 and θ1 in ``heading_cell_deg`` sectors,
its direction of travel — has not been reached more cheaply with as few cusps. A primitive is
admitted when both bodies keep the clearance everywhere on it (certified between samples,
:mod:`planner.search.collision`) and the hitch stays within the vehicle's limit. Cost: length
+ ``cusp_penalty_m`` per cusp + ``steer_penalty_m`` per full-lock change of the steering.
The heuristic (:mod:`planner.search.heuristic`) is admissible, so the first finish popped is
the cheapest in the search's graph. A child within one cell of a funnel state
(:mod:`planner.search.funnel`) is a finish: its cost is the child's plus the cusp into the
reverse leg (when it drove forward) plus the funnel's cost to go.

Everything runs in the slot's frame (:mod:`planner.search.frame`) with a grid centred on the
slot's centre line and a mirror-symmetric steering set, so the answer is the yard's, not the
frame's: translating or rotating the yard changes nothing, mirroring it mirrors the path.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import rsplan

from planner.search.collision import YardClearance
from planner.search.distance_map import DistanceMap, axle_radius, build_distance_map
from planner.search.frame import SlotFrame
from planner.search.funnel import Funnel, build_funnel
from planner.search.heuristic import CostToGo
from planner.search.motion import Primitives, integrate
from planner.search.shot import Shot, shoot

if TYPE_CHECKING:
    from planner.settings import PlanTask

__all__ = ["SearchLeg", "SearchResult", "SearchSettings", "search_alley", "task_distance_map"]

SearchStatus = Literal["found", "exhausted", "budget"]


@dataclass(frozen=True)
class SearchSettings:
    """Resolution and costs of the search (defaults: the issue's 0.5 m / 5°)."""

    xy_cell_m: float = 0.5
    """Cell size in x and y (m)."""
    heading_cell_deg: float = 5.0
    """Sector of θ0 and θ1 (deg)."""
    step_m: float = 2.0
    """Length of a primitive (m)."""
    spacing_m: float = 0.5
    """Sample spacing along a primitive (m); the clearance is certified between samples."""
    steering: int = 2
    """Curvatures per side: ``2·steering + 1`` values in [−1/R_min, 1/R_min]."""
    cusp_penalty_m: float = 10.0
    """Cost of a cusp (m)."""
    steer_penalty_m: float = 1.0
    """Cost of a change of steering from straight to full lock (m)."""
    max_nodes: int = 20000
    """Expansions before the search gives up (status ``budget``)."""
    funnel_straight_m: float = 30.0
    """Funnel: the straight drive out of the stall (m)."""
    funnel_arc_m: float = 36.0
    """Funnel: the longest arc after it (m)."""
    funnel_line_m: float = 24.0
    """Funnel: the longest straight after the arc (m)."""
    funnel_branch_m: float = 2.0
    """Funnel: branches leave every this many metres."""
    margin_m: float = 1e-3
    """Kept beyond the yard's clearance (m)."""
    match_cells: float = 2.0
    """A node finishes within this many cells (Chebyshev, in x, y, θ0, θ1) of a funnel
    state: the OCP closes the junction."""
    reeds_shepp: bool = True
    """Use the obstacle-free Reeds–Shepp length of the tractor in the heuristic."""
    weight: float = 2.0
    """Weighted A*: nodes are ordered by g + weight·h (1: the cheapest path in the search's
    graph; above 1 at most that factor dearer, found with far fewer expansions)."""
    heuristic: bool = True
    """False: no heuristic at all (Dijkstra; for checking the heuristic's admissibility)."""
    distance_map: bool = True
    """Use the obstacle-aware 2-D distance map in the heuristic
    (:mod:`planner.search.distance_map`), and its proof that the dock is out of reach."""
    map_cell_m: float = 0.25
    """The distance map's grid cell (m)."""
    map_connectivity: int = 8
    """Neighbours of a node of the distance map's Dijkstra (8 or 16)."""

    @property
    def resolution(self) -> str:
        """The resolution as the verdict states it."""
        return f"{self.xy_cell_m:g} m / {self.heading_cell_deg:g}°"


@dataclass(frozen=True)
class SearchLeg:
    """A leg of the search's path: direction (+1/−1) and states (m, 4) in the world."""

    direction: float
    states: np.ndarray
    length_m: float


@dataclass(frozen=True)
class SearchResult:
    """What the search found: status, legs (world frame) and its counters."""

    status: SearchStatus
    legs: tuple[SearchLeg, ...] = ()
    cost: float = math.inf
    cusps: int = 0
    expanded: int = 0
    evaluated: int = 0
    """States whose distances were computed."""
    funnel_states: int = 0
    time_s: float = 0.0
    max_cusps: int = 0
    resolution: str = ""
    clearance_m: float = math.nan
    """Least certified clearance of the path's primitives (m), NaN when none was found."""
    junction_m: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    """Where the path joins the funnel: position (m), θ0 and θ1 mismatch (deg)."""
    heuristic_start_m: float = math.nan
    """The heuristic's bound at the start (m): never above the cost of any finish."""
    funnel_samples: int = 0
    """The last leg's final samples that are the funnel's reverse leg (the samples before
    them, if any, are the search's own; the junction lies between)."""
    details: dict[str, float] = field(default_factory=dict)
    proven: bool = False
    """``exhausted`` and proven: the distance map shows that no motion keeping the clearance
    takes the tractor's rear axle from the start to the docked position
    (:meth:`planner.search.distance_map.DistanceMap.unreachable`); ``details`` holds the
    map's parameters."""

    @property
    def found(self) -> bool:
        return self.status == "found"

    @property
    def length_m(self) -> float:
        return float(sum(leg.length_m for leg in self.legs))


@dataclass
class _Nodes:
    """Flat node storage (index = node id)."""

    state: list[np.ndarray] = field(default_factory=list)
    g: list[float] = field(default_factory=list)
    parent: list[int] = field(default_factory=list)
    direction: list[float] = field(default_factory=list)
    kappa: list[float] = field(default_factory=list)
    cusps: list[int] = field(default_factory=list)
    clearance: list[np.ndarray] = field(default_factory=list)
    samples: list[np.ndarray | None] = field(default_factory=list)
    certified: list[float] = field(default_factory=list)
    rs: list[float] = field(default_factory=list)
    """Reeds–Shepp lower bound per node (inherited until computed)."""
    rs_exact: list[bool] = field(default_factory=list)

    def add(self, state: np.ndarray, g: float, parent: int, d: float, k: float, cusps: int,
            clearance: np.ndarray, samples: np.ndarray | None, certified: float) -> int:
        self.state.append(state)
        self.g.append(g)
        self.parent.append(parent)
        self.direction.append(d)
        self.kappa.append(k)
        self.cusps.append(cusps)
        self.clearance.append(clearance)
        self.samples.append(samples)
        self.certified.append(certified)
        self.rs_exact.append(False)
        return len(self.g) - 1


@dataclass(frozen=True)
class _Problem:
    frame: SlotFrame
    start: np.ndarray
    dock: np.ndarray
    clear: YardClearance
    prims: Primitives
    funnel: Funnel
    h: CostToGo
    dmap: DistanceMap | None
    lo: np.ndarray
    hi: np.ndarray
    lengths: np.ndarray
    max_hitch: float
    radius: float
    max_cusps: int
    start_kappa: float
    rs_allowance: float
    s: SearchSettings


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.remainder(a + math.pi, 2 * math.pi) - math.pi


def _key(pb: _Problem, state: np.ndarray, d: float) -> tuple[int, int, int, int, int]:
    """The node's cell: centred on y = 0 and θ = 0, so it is mirror-symmetric."""
    c, sector = pb.s.xy_cell_m, math.radians(pb.s.heading_cell_deg)
    x, y = state[0] / c, state[1] / c
    t0, t1 = _wrap(state[2:4]) / sector
    return (int(np.floor(x + 0.5)), int(np.floor(y + 0.5)), int(np.floor(t0 + 0.5)),
            int(np.floor(t1 + 0.5)), int(d))


def _bounds(task: PlanTask, frame: SlotFrame, start: np.ndarray, dock: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    assert task.yard is not None
    drive = frame.drivable(task.yard)
    pts = np.vstack([start[None, :2], dock[None, :2]])
    if drive is not None:
        return drive.min(axis=0) - 1.0, drive.max(axis=0) + 1.0
    return pts.min(axis=0) - 60.0, pts.max(axis=0) + 60.0


def _docked(task: PlanTask) -> np.ndarray:
    """The docked state in the slot frame: the trailer axle at the stop position (rear edge
    ``stop_margin_m`` before the back wall, as the certificate's stop axle), straight."""
    assert task.slot is not None and task.vehicle is not None
    v = task.vehicle
    axle = -(task.slot.depth_m - task.stop_margin_m) + v.trailer.rear_overhang_m
    return np.array([axle + v.trailer_wheelbase_m - v.coupling_offset_m, 0.0, 0.0, 0.0])


def _rs_allowance(radius: float, s: SearchSettings) -> float:
    """The most a Reeds–Shepp length can take to bridge the funnel junction (a cell in x, y,
    θ0): the largest over a grid of the cell's offsets, plus the slack of that grid (a
    tenth), so the Reeds–Shepp bound stays below the true cost to go."""
    c, t = s.match_cells * s.xy_cell_m, s.match_cells * math.radians(s.heading_cell_deg)
    worst = 0.0
    for dx in (-c, 0.0, c):
        for dy in (-c, 0.0, c):
            for dt in (-t, 0.0, t):
                path = rsplan.planner.path((0.0, 0.0, 0.0), (dx, dy, dt), radius, 0.0, radius,
                                           length_tolerance=0.0)
                worst = max(worst, float(path.total_length))
    return 1.1 * worst


def _funnel_key(task: PlanTask, s: SearchSettings) -> tuple[object, ...]:
    """What the funnel depends on: the yard, the slot and stop, the vehicle, R_min and the
    search's settings (not the start)."""
    assert task.yard is not None
    yard = task.yard
    polys = tuple(np.asarray(o.polygon).tobytes() for o in yard.obstacles)
    ring = b"" if yard.boundary is None else np.asarray(yard.boundary).tobytes()
    return (polys, ring, yard.clearance_m, task.slot, task.stop_margin_m, task.vehicle,
            task.min_radius_m, s)


def _map_box(task: PlanTask, box: tuple[np.ndarray, np.ndarray], funnel: Funnel
             ) -> tuple[np.ndarray, np.ndarray]:
    """The box the distance map must cover: every motion a path of the search may take.

    In a yard with a boundary that is the boundary's box (``box``: every certified motion
    stays inside). Without one, the search's box and the funnel's, widened by 2·R_min + 1 m:
    a shot (a forward tangent word) stays within 2·R_min of its ends' hull."""
    assert task.yard is not None
    if task.yard.boundary is not None:
        return box
    pad = 2.0 * task.min_radius_m + 1.0
    return (np.minimum(box[0], funnel.states[:, :2].min(axis=0)) - pad,
            np.maximum(box[1], funnel.states[:, :2].max(axis=0)) + pad)


def _distance_map(task: PlanTask, s: SearchSettings, frame: SlotFrame, dock: np.ndarray,
                  funnel: Funnel, box: tuple[np.ndarray, np.ndarray],
                  key: tuple[object, ...], cache: dict[tuple[object, ...], Any] | None
                  ) -> DistanceMap | None:
    """The distance map of the task (:mod:`planner.search.distance_map`), from ``cache`` when
    it holds one for the same yard, vehicle, settings and box."""
    assert task.yard is not None and task.vehicle is not None
    if not (s.distance_map and s.heuristic):
        return None
    lo, hi = _map_box(task, box, funnel)
    full = ("distance_map", key, lo.tobytes(), hi.tobytes())
    if cache is not None and full in cache:
        return cache[full]
    dmap = build_distance_map(frame.pieces(task.yard), dock[:2], lo, hi,
                              inflation_m=axle_radius(task.vehicle) + task.yard.clearance_m,
                              jump_m=math.sqrt(2.0) * s.match_cells * s.xy_cell_m,
                              cell_m=s.map_cell_m, connectivity=s.map_connectivity)
    _remember(cache, full, dmap)
    return dmap


def _remember(cache: dict[tuple[object, ...], Any] | None, key: tuple[object, ...],
              value: object) -> None:
    """Keep ``value`` in ``cache`` (the oldest entries go beyond :data:`_FUNNELS_KEPT`
    funnels and as many maps)."""
    if cache is None:
        return
    while len(cache) >= 2 * _FUNNELS_KEPT:
        cache.pop(next(iter(cache)))
    cache[key] = value


def _with_map(task: PlanTask, pb: _Problem, cache: dict[tuple[object, ...], Any] | None
              ) -> _Problem:
    """``pb`` with its distance map (from ``cache`` when it holds it)."""
    dmap = _distance_map(task, pb.s, pb.frame, pb.dock, pb.funnel, (pb.lo, pb.hi),
                         _funnel_key(task, pb.s), cache)
    return replace(pb, dmap=dmap)


def _start_state(task: PlanTask, frame: SlotFrame) -> np.ndarray:
    th0 = float(frame.heading(task.start_heading_rad))
    return np.array([*frame.points(np.asarray(task.start_xy)), th0, th0 - task.start_hitch_rad])


def _problem(task: PlanTask, s: SearchSettings, max_cusps: int,
             funnels: dict[tuple[object, ...], Any] | None = None) -> _Problem:
    assert task.slot is not None and task.vehicle is not None and task.yard is not None
    v = task.vehicle
    frame = SlotFrame(task.slot)
    start = _start_state(task, frame)
    dock = _docked(task)
    req = task.yard.clearance_m + s.margin_m
    r = task.min_radius_m
    step_move = 2.0 * s.spacing_m      # beyond the largest between-sample move: refine
    clear = YardClearance(frame.pieces(task.yard), v, req, req + step_move)
    prims = Primitives.symmetric(r, s.steering, s.step_m, s.spacing_m)
    sector = math.radians(s.heading_cell_deg)
    scale = s.match_cells * np.array([s.xy_cell_m, s.xy_cell_m, sector, sector])
    arcs = np.unique(np.abs(prims.kappa[prims.kappa != 0]))
    key = _funnel_key(task, s)
    funnel = None if funnels is None else funnels.get(key)
    if funnel is None:
        funnel = build_funnel(dock, clear, v.lengths, np.concatenate([arcs, -arcs]), scale,
                              straight_m=s.funnel_straight_m, arc_m=s.funnel_arc_m,
                              line_m=s.funnel_line_m, branch_every_m=s.funnel_branch_m,
                              spacing_m=s.spacing_m, steer_penalty_m=s.steer_penalty_m,
                              radius_m=r, max_hitch=v.max_hitch_rad)
        _remember(funnels, key, funnel)
    lo, hi = _bounds(task, frame, start, dock)
    h = CostToGo(dock, s.match_cells * s.xy_cell_m)
    return _Problem(frame, start, dock, clear, prims, funnel, h, None, lo, hi, v.lengths,
                    v.max_hitch_rad, r, max_cusps, task.start_curvature,
                    _rs_allowance(r, s), s)


@dataclass(frozen=True)
class _Children:
    """The admitted children of one batch of expansions."""

    parent: np.ndarray       # (C,) node ids
    states: np.ndarray       # (C, 4) end states
    samples: np.ndarray      # (C, n+1, 4)
    direction: np.ndarray
    kappa: np.ndarray
    g: np.ndarray
    cusps: np.ndarray
    clearance: np.ndarray    # (C, 2) end clearances per body
    certified: np.ndarray    # (C,) least certified clearance on the primitive


def _expand(pb: _Problem, nodes: _Nodes, ids: list[int]) -> _Children:
    """Every primitive from every node of ``ids`` at once (one integration, one distance
    evaluation for the batch)."""
    p, s = pb.prims, pb.s
    b = len(ids)
    par = np.repeat(np.array(ids), p.size)
    d_prev = np.repeat([nodes.direction[i] for i in ids], p.size)
    k_prev = np.repeat([nodes.kappa[i] for i in ids], p.size)
    d, k = np.tile(p.direction, b), np.tile(p.kappa, b)
    cusp = (d_prev != 0.0) & (d != d_prev)
    cusps = np.repeat([nodes.cusps[i] for i in ids], p.size) + cusp.astype(int)
    allowed = cusps <= pb.max_cusps
    par, d, k, cusp, cusps, k_prev = (x[allowed] for x in (par, d, k, cusp, cusps, k_prev))
    n, h = p.samples, p.length_m / p.samples
    start = np.array([nodes.state[i] for i in ids]).repeat(p.size, axis=0)[allowed]
    samples = integrate(start, d, k, p.length_m, n, pb.lengths)
    inside = np.all((samples[..., :2] >= pb.lo) & (samples[..., :2] <= pb.hi), axis=(1, 2))
    psi = samples[..., 2] - samples[..., 3]
    _, a, l1 = (float(x) for x in pb.lengths)
    rate = np.abs(k) + np.sqrt(1 + (a * k) ** 2) / l1
    hitch = np.abs(psi)
    keep = inside & np.all(np.maximum(hitch[:, :-1], hitch[:, 1:]) + (rate * h / 2)[:, None]
                           <= pb.max_hitch, axis=1)
    values = np.full((2, d.size, n + 1), -math.inf)
    values[:, :, 0] = np.array([nodes.clearance[i] for i in ids]).repeat(p.size, axis=0)[allowed].T
    if np.any(keep):
        sub = samples[keep, 1:].reshape(-1, 4)
        values[:, keep, 1:] = pb.clear.of_states(sub).reshape(2, int(keep.sum()), n)
    speeds = pb.clear.speed_bounds(k, psi, h)
    c0, c1 = values[..., :-1], values[..., 1:]
    bound = np.minimum(np.minimum(c0, c1), (c0 + c1 - speeds * h) / 2).min(axis=(0, 2))
    ok = keep & (bound >= pb.clear.required_m)
    g0 = np.repeat([nodes.g[i] for i in ids], p.size)[allowed]
    g = (g0 + p.length_m + s.cusp_penalty_m * cusp
         + s.steer_penalty_m * np.abs(k - k_prev) * pb.radius)
    return _Children(par[ok], samples[ok, -1], samples[ok], d[ok], k[ok], g[ok], cusps[ok],
                     values[:, ok, -1].T, bound[ok])


def _finish_costs(pb: _Problem, ch: _Children) -> tuple[np.ndarray, np.ndarray]:
    """Per child the funnel state it reaches (−1: none) and the total cost through it."""
    if ch.states.shape[0] == 0:
        return np.zeros(0, int), np.zeros(0)
    idx, cost_f = pb.funnel.match(ch.states)
    fwd = ch.direction > 0
    k_f = pb.funnel.kappa[np.maximum(idx, 0)]
    total = (ch.g + cost_f + pb.s.cusp_penalty_m * fwd
             + pb.s.steer_penalty_m * np.abs(ch.kappa - k_f) * pb.radius)
    ok = (idx >= 0) & (ch.cusps + fwd <= pb.max_cusps)
    return np.where(ok, idx, -1), np.where(ok, total, np.inf)


def _reeds_shepp(pb: _Problem, state: np.ndarray) -> float:
    """Obstacle-free Reeds–Shepp length of the tractor from ``state`` to the docked pose."""
    end = (float(pb.dock[0]), float(pb.dock[1]), float(pb.dock[2]))
    path = rsplan.planner.path((float(state[0]), float(state[1]), float(state[2])), end,
                               pb.radius, 0.0, pb.radius, length_tolerance=0.0)
    return float(path.total_length)


def _heuristic(pb: _Problem, states: np.ndarray, direction: np.ndarray,
               inherited: np.ndarray) -> np.ndarray:
    """The lower bound (:mod:`planner.search.heuristic`); ``inherited`` is a Reeds–Shepp
    bound carried from the parent (its length less the primitive's: RS is a metric)."""
    if not pb.s.heuristic:
        return np.zeros(states.shape[0])
    straight = pb.h(states[:, :2])
    if pb.dmap is not None:
        straight = np.maximum(straight, pb.dmap.bound(states[:, :2]))
    return np.maximum(straight, inherited) + pb.s.cusp_penalty_m * (direction > 0)


_BATCH = 8
"""Open nodes expanded together: the cheapest ``_BATCH`` (one vectorised step)."""


def _push_children(pb: _Problem, nodes: _Nodes, ch: _Children, heap: list,
                   best: dict, count: int) -> int:
    fin_idx, fin_cost = _finish_costs(pb, ch)
    inherited = np.array([nodes.rs[i] for i in ch.parent]) - pb.prims.length_m
    hv = _heuristic(pb, ch.states, ch.direction, inherited)
    for j in range(ch.states.shape[0]):
        key = _key(pb, ch.states[j], ch.direction[j])
        g, cu = float(ch.g[j]), int(ch.cusps[j])
        old = best.get(key)
        if (old is not None and old[0] <= g + 1e-9 and old[1] <= cu) or math.isinf(hv[j]):
            continue
        best[key] = (g, cu)
        c = nodes.add(ch.states[j], g, int(ch.parent[j]), float(ch.direction[j]),
                      float(ch.kappa[j]), cu, ch.clearance[j], ch.samples[j],
                      float(ch.certified[j]))
        nodes.rs.append(float(inherited[j]))
        heapq.heappush(heap, (g + pb.s.weight * float(hv[j]), -g, count, c, -1))
        count += 1
        if fin_idx[j] >= 0:
            heapq.heappush(heap, (float(fin_cost[j]), -float(fin_cost[j]), count, c,
                                  int(fin_idx[j])))
            count += 1
    return count


def _pop_batch(pb: _Problem, nodes: _Nodes, heap: list, count: int
               ) -> tuple[list[int], tuple[int, int, float] | None, int]:
    """Up to ``_BATCH`` open nodes, cheapest first, each with its exact Reeds–Shepp bound
    (a node whose bound rises is pushed back); or a finish when one is cheapest."""
    batch: list[int] = []
    while heap and len(batch) < _BATCH:
        f, neg_g, _, i, fin = heap[0]
        if fin >= 0:
            if batch:
                break
            heapq.heappop(heap)
            return [], (i, fin, f), count
        heapq.heappop(heap)
        if not nodes.rs_exact[i] and pb.s.reeds_shepp and pb.s.heuristic:
            nodes.rs[i] = _reeds_shepp(pb, nodes.state[i]) - pb.rs_allowance
            nodes.rs_exact[i] = True
            bound = _heuristic(pb, nodes.state[i][None], np.array([nodes.direction[i]]),
                               np.array([nodes.rs[i]]))[0]
            if -neg_g + pb.s.weight * bound > f + 1e-9:
                heapq.heappush(heap, (-neg_g + pb.s.weight * bound, neg_g, count, i, -1))
                count += 1
                continue
        batch.append(i)
    return batch, None, count


@dataclass
class _Outcome:
    """How the A* loop ended: status, expansions and, when found, the finishing node, its
    funnel state, the path's cost and a shot between them (None: a direct match)."""

    status: SearchStatus
    expanded: int
    node: int = -1
    funnel_index: int = -1
    cost: float = math.inf
    shot: Shot | None = None


_SHOTS = 6
"""Shots from open nodes per search (each screens the whole funnel: the costly step)."""


def _try_shots(pb: _Problem, nodes: _Nodes, batch: list[int], shot_cells: set) -> _Outcome | None:
    """From the batch's reversing nodes (a forward shot after them is a cusp, the funnel a
    second), one shot each from cells (2 m, 2 m, 10°) not shot from before."""
    f = pb.funnel
    tol = pb.s.match_cells * math.radians(pb.s.heading_cell_deg)
    for i in batch:
        if len(shot_cells) >= _SHOTS:
            return None
        if nodes.direction[i] >= 0 or nodes.cusps[i] + 2 > pb.max_cusps:
            continue
        st = nodes.state[i]
        cell = (int(st[0] // 2), int(st[1] // 2), int(_wrap(st[2:3])[0] // math.radians(10)))
        if cell in shot_cells:
            continue
        shot_cells.add(cell)
        shot, _ = shoot(st, f.states, f.cost, pb.radius, pb.clear, pb.max_hitch, tol,
                        pb.s.spacing_m, pb.lengths)
        if shot is not None:
            cost = (nodes.g[i] + shot.length_m + 2 * pb.s.cusp_penalty_m
                    + float(f.cost[shot.funnel_index]))
            return _Outcome("found", 0, i, shot.funnel_index, cost, shot)
    return None


def _search(pb: _Problem, nodes: _Nodes) -> _Outcome:
    """The A* loop (module docstring), with shots into the funnel from reversing nodes."""
    heap: list[tuple[float, float, int, int, int]] = []
    best: dict[tuple[int, int, int, int, int], tuple[float, int]] = {}
    shot_cells: set = set()
    count = 0
    at_start = pb.clear.of_states(pb.start[None])[:, 0]
    root = nodes.add(pb.start, 0.0, -1, 0.0, pb.start_kappa, 0, at_start, None,
                     float(at_start.min()))
    nodes.rs.append(0.0)
    if np.all(nodes.clearance[root] >= pb.clear.required_m):
        idx, cost_f = pb.funnel.match(pb.start[None])
        if idx[0] >= 0:
            heapq.heappush(heap, (float(cost_f[0]), 0.0, count, root, int(idx[0])))
            count += 1
    h0 = float(_heuristic(pb, pb.start[None], np.zeros(1), np.zeros(1))[0])
    heapq.heappush(heap, (pb.s.weight * h0, 0.0, count, root, -1))
    count += 1
    expanded = 0
    while heap:
        if expanded >= pb.s.max_nodes:
            return _Outcome("budget", expanded)
        batch, finish, count = _pop_batch(pb, nodes, heap, count)
        if finish is not None:
            return _Outcome("found", expanded, finish[0], finish[1], finish[2])
        if not batch:
            break
        hit = _try_shots(pb, nodes, batch, shot_cells)
        if hit is not None:
            hit.expanded = expanded
            return hit
        expanded += len(batch)
        count = _push_children(pb, nodes, _expand(pb, nodes, batch), heap, best, count)
    return _Outcome("exhausted", expanded)


def _legs(pb: _Problem, nodes: _Nodes, last: int, fin: int, shot: Shot | None
          ) -> tuple[list[tuple[float, np.ndarray]], float, tuple[float, float, float], int]:
    """The path's legs (direction, slot-frame states) from the start to the dock, the least
    certified clearance on it and the funnel junction's mismatch."""
    chain = []
    i = last
    while i >= 0:
        chain.append(i)
        i = nodes.parent[i]
    chain.reverse()
    legs: list[tuple[float, list[np.ndarray]]] = []
    least = math.inf
    for i in chain[1:]:
        samples = nodes.samples[i]
        assert samples is not None
        d = nodes.direction[i]
        least = min(least, nodes.certified[i])
        if legs and legs[-1][0] == d:
            legs[-1][1].append(samples[1:])
        else:
            legs.append((d, [samples]))
    into = pb.funnel.path(fin)
    end = nodes.state[last]
    if shot is not None:           # from a reversing node: the shot forward, then the funnel
        legs.append((1.0, [shot.states]))
        least = min(least, shot.certified_m)
        end = shot.states[-1]
    if legs and legs[-1][0] < 0:   # reversing already: the funnel continues the leg
        legs[-1][1].append(into)
    else:
        legs.append((-1.0, [into]))
    jump = into[0] - end
    junction = (float(np.hypot(*jump[:2])), float(np.degrees(abs(_wrap(jump[2:3])[0]))),
                float(np.degrees(abs(_wrap(jump[3:4])[0]))))
    return [(d, np.concatenate(parts)) for d, parts in legs], least, junction, into.shape[0]


def _leg_length(states: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(states[:, :2], axis=0).T)))


def _shot_from_start(pb: _Problem) -> SearchResult | None:
    """One cusp straight away: the cheapest certified forward shot from the start into the
    funnel (:mod:`planner.search.shot`), then the funnel's reverse leg."""
    f = pb.funnel
    tol = pb.s.match_cells * math.radians(pb.s.heading_cell_deg)
    shot, hits = shoot(pb.start, f.states, f.cost, pb.radius, pb.clear, pb.max_hitch, tol,
                       pb.s.spacing_m, pb.lengths)
    if shot is None:
        return None
    into = f.path(shot.funnel_index)
    legs = ((1.0, shot.states), (-1.0, into))
    world = tuple(SearchLeg(d, pb.frame.states(st), _leg_length(st)) for d, st in legs)
    jump = into[0] - shot.states[-1]
    cost = shot.length_m + pb.s.cusp_penalty_m + float(f.cost[shot.funnel_index])
    return SearchResult("found", world, cost, 1, expanded=0, evaluated=pb.clear.evaluated,
                        funnel_states=int(f.cost.size), max_cusps=pb.max_cusps,
                        resolution=pb.s.resolution,
                        clearance_m=min(shot.certified_m, _funnel_clearance(pb, into))
                        - pb.s.margin_m,
                        junction_m=(float(np.hypot(*jump[:2])),
                                    float(np.degrees(abs(_wrap(jump[2:3])[0]))),
                                    float(np.degrees(abs(_wrap(jump[3:4])[0])))),
                        funnel_samples=into.shape[0], details={"shot_hits": float(hits)})


def _funnel_clearance(pb: _Problem, path: np.ndarray) -> float:
    """Least sampled clearance of a funnel leg (every interval of it is certified clear)."""
    return float(pb.clear.of_states(path).min())


def task_distance_map(task: PlanTask, settings: SearchSettings | None = None
                      ) -> tuple[DistanceMap | None, SlotFrame]:
    """The distance map the search of ``task`` uses (None when ``settings`` turn it off or
    the docked axle is not in the free space) and the slot frame it is in."""
    pb = _with_map(task, _problem(task, settings or SearchSettings(), 0), None)
    return pb.dmap, pb.frame


_FUNNELS_KEPT = 8
"""Funnels (and as many distance maps) a cache passed to :func:`search_alley` keeps (one per
yard and vehicle)."""


def search_alley(task: PlanTask, settings: SearchSettings | None = None,
                 max_cusps: int = 3,
                 funnels: dict[tuple[object, ...], Any] | None = None) -> SearchResult:
    """Search the alley dock of ``task`` (vehicle, slot and yard set) with at most
    ``max_cusps`` cusps.

    Parameters
    ----------
    task
        The alley-dock task: start state, slot (the end), yard (with its clearance),
        vehicle, R_min.
    settings
        Resolution and costs.
    max_cusps
        Most cusps of the path (the number of legs less one).
    funnels
        A cache of funnels and distance maps across calls (a held Planner keeps one): they
        depend on the yard, the slot, the vehicle and R_min, not on the start (the map on
        the start only through the search's box in a yard without a boundary).

    Returns
    -------
    SearchResult
        ``found`` with the legs in the world frame; ``exhausted`` when every cell reachable
        with the allowed cusps was expanded without reaching the funnel; ``budget`` when
        ``settings.max_nodes`` expansions did not decide.
    """
    t0 = time.perf_counter()
    s = settings or SearchSettings()
    pb = _problem(task, s, max_cusps, funnels)
    if max_cusps >= 1:
        hit = _shot_from_start(pb)
        if hit is not None:
            return replace(hit, time_s=time.perf_counter() - t0)
    pb = _with_map(task, pb, funnels)   # only now: a shot that hits needs no map
    if pb.dmap is not None and pb.dmap.unreachable(pb.start):
        return SearchResult("exhausted", time_s=time.perf_counter() - t0, max_cusps=max_cusps,
                            evaluated=pb.clear.evaluated, funnel_states=int(pb.funnel.cost.size),
                            resolution=s.resolution, heuristic_start_m=math.inf,
                            details=pb.dmap.describe(), proven=True)
    nodes = _Nodes()
    out = _search(pb, nodes)
    status, expanded, last, fin, cost = (out.status, out.expanded, out.node, out.funnel_index,
                                         out.cost)
    h0 = float(_heuristic(pb, pb.start[None], np.zeros(1),
                          np.array([_reeds_shepp(pb, pb.start) - pb.rs_allowance
                                    if s.reeds_shepp else 0.0]))[0])
    common = {"expanded": expanded, "evaluated": pb.clear.evaluated, "heuristic_start_m": h0,
              "funnel_states": int(pb.funnel.cost.size), "max_cusps": max_cusps,
              "resolution": s.resolution}
    if status != "found":
        return SearchResult(status, time_s=time.perf_counter() - t0, **common)  # type: ignore[arg-type]
    legs, least, junction, tail = _legs(pb, nodes, last, fin, out.shot)
    world = tuple(SearchLeg(d, pb.frame.states(st), _leg_length(st)) for d, st in legs)
    return SearchResult("found", world, float(cost), len(world) - 1,
                        time_s=time.perf_counter() - t0, clearance_m=least - s.margin_m
                        if math.isfinite(least) else least, junction_m=junction,
                        funnel_samples=tail, **common)  # type: ignore[arg-type]
