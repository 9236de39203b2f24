"""Signed distances of the tractor and trailer bodies to a yard's obstacles, vectorised over states.

API (for the planner, tracker and scenarios)::

    BODIES = ("tractor", "trailer")
    yard_signed_distances(states (N, 5), params, yard, *, keep_within_m=inf, travel=None)
        -> ndarray (2, len(yard.names), N)   # [body, obstacle (yard.names order), state]
    body_rectangles(states, params) -> (Rectangles, Rectangles)   # tractor, trailer
    rectangle_signed_distance(rect: Rectangles, polygon (m, 2)) -> ndarray (N,)   # exact
    outside_pieces(boundary (n, 2)) -> tuple of convex polygons covering the boundary's outside
    start_overlaps(yard, state (5,), params) -> list[StartOverlap(name, depth_m)], worst first

Sign convention: positive = the gap between body and obstacle, negative = the penetration
depth (the shortest translation that separates them). For two convex polygons both are exact:
the gap from vertex-to-edge distances (the nearest pair of two disjoint convex polygons always
involves a vertex), the depth from the separating-axis theorem (the Minkowski difference of two
convex polygons has only their edge normals as face normals, so the least overlap over those
axes is the depth). Every value is 1-Lipschitz under body motion: if no body point moves more
than D, no value changes by more than D — the fact the certificates in ``vehicle.clearance``
rest on.

The boundary's outside is the set difference of a large box and the drivable polygon, split
into convex pieces (constrained Delaunay triangles merged while the union stays convex); the
signed distance to the boundary is the least over the pieces. Where the body is inside the
drivable area it equals the exact distance to the boundary ring; where it is not it is
negative, its magnitude the depth into the deepest piece (a minimum of 1-Lipschitz functions,
so the certificates hold for it too). A body entirely beyond the box counts as at least the box
margin outside.

``keep_within_m`` prunes: a (body, obstacle) value is computed exactly only where a cheap
lower bound — the obstacle's bounding circle against the body rectangle, then the separating
axis gap, and with ``travel`` the bound from the nearest computed samples (a value cannot
drop faster than the body travels) — is within ``keep_within_m`` of an exact value already
found; elsewhere it is that lower bound. The result is a lower bound everywhere and exact at
each (body, obstacle) minimum. A certificate whose band exceeds the largest between-sample
move gets exactly the per-obstacle bounds it would get from exact values everywhere.
"""

from __future__ import annotations

import functools
import itertools
import math
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from vehicle.convex import Convexes, Rectangles, circle_lower, pair_signed_distance
from vehicle.kinematics import trailer_axle
from vehicle.params import BodyOutline, VehicleParams
from vehicle.yard import StartOverlap, Yard

__all__ = ["BODIES", "Rectangles", "body_rectangles", "outside_pieces",
           "rectangle_signed_distance", "start_overlaps", "yard_signed_distances"]

BODIES = ("tractor", "trailer")
"""Body names, in the order of the first axis of :func:`yard_signed_distances`."""

_STRIDE = 8
"""With a travel bound, the samples computed first: every this many (and the last)."""


def _edges(piece: Polygon) -> set[tuple[tuple[float, float], tuple[float, float]]]:
    pts = [(round(x, 9), round(y, 9)) for x, y in piece.exterior.coords]
    return {(p, q) if p <= q else (q, p) for p, q in itertools.pairwise(pts)}


def _convex_union(a: Polygon, b: Polygon) -> Polygon | None:
    union = a.union(b)
    if union.geom_type == "Polygon" and union.convex_hull.area - union.area <= 1e-9 * union.area:
        return union.simplify(0.0)
    return None


def _merge_convex(pieces: list[Polygon]) -> list[Polygon]:
    """Greedily merge pieces that share an edge while their union stays convex (fewer,
    fatter pieces: cheaper distances, and depths that mean more)."""
    pieces = list(pieces)
    edges = [_edges(p) for p in pieces]
    i = 0
    while i < len(pieces):
        for j in range(len(pieces)):
            if j == i or not edges[i] & edges[j]:
                continue
            union = _convex_union(pieces[i], pieces[j])
            if union is not None:
                pieces[i], edges[i] = union, _edges(union)
                del pieces[j], edges[j]
                i = min(i, j)
                break
        else:
            i += 1
    return pieces


def _box_margin(boundary: np.ndarray) -> float:
    span = float(np.max(np.ptp(boundary, axis=0)))
    return 2.0 * span + 100.0


@functools.lru_cache(maxsize=32)
def _cached_pieces(key: bytes, n: int) -> tuple[np.ndarray, ...]:
    boundary = np.frombuffer(key, dtype=float).reshape(n, 2)
    margin = _box_margin(boundary)
    lo, hi = boundary.min(axis=0) - margin, boundary.max(axis=0) + margin
    box = shapely.box(lo[0], lo[1], hi[0], hi[1])
    outside = Polygon(box.exterior.coords, [boundary])
    triangles = list(shapely.get_parts(shapely.constrained_delaunay_triangles(outside)))
    pieces = _merge_convex([shapely.orient_polygons(t) for t in triangles])
    out = []
    for piece in pieces:
        ring = np.asarray(shapely.orient_polygons(piece).exterior.coords)[:-1]
        out.append(ring)
    return tuple(out)


def outside_pieces(boundary: Any) -> tuple[np.ndarray, ...]:
    """Convex pieces (each (m, 2), counter-clockwise) covering a box around ``boundary`` minus it.

    The box extends ``2 × span + 100`` m beyond the boundary's bounding box on every side.
    """
    b = np.ascontiguousarray(np.asarray(boundary, dtype=float))
    return _cached_pieces(b.tobytes(), b.shape[0])


def _convexes(polygons: list[np.ndarray]) -> Convexes:
    """:meth:`Convexes.of` of the polygons, built once per distinct set (a yard is checked
    at every control step)."""
    arrays = [np.ascontiguousarray(np.asarray(p, dtype=float)) for p in polygons]
    return _cached_convexes(tuple((a.tobytes(), a.shape[0]) for a in arrays))


@functools.lru_cache(maxsize=32)
def _cached_convexes(key: tuple[tuple[bytes, int], ...]) -> Convexes:
    conv = Convexes.of([np.frombuffer(b, dtype=float).reshape(n, 2) for b, n in key])
    for array in vars(conv).values():
        array.flags.writeable = False                # shared by every caller
    return conv


def _rectangles(body: BodyOutline, x: np.ndarray, y: np.ndarray,
                heading: np.ndarray) -> Rectangles:
    shift = (body.front_m - body.rear_overhang_m) / 2
    return Rectangles(x + shift * np.cos(heading), y + shift * np.sin(heading), heading,
                      body.length_m / 2, body.width_m / 2)


def body_rectangles(states: Any, params: VehicleParams) -> tuple[Rectangles, Rectangles]:
    """Tractor and trailer outlines at states (N, 5), as :class:`~vehicle.convex.Rectangles`."""
    s = np.asarray(states, dtype=float).reshape(-1, 5)
    axle = trailer_axle(s, params.lengths)
    return (_rectangles(params.tractor, s[:, 0], s[:, 1], s[:, 2]),
            _rectangles(params.trailer, axle[:, 0], axle[:, 1], s[:, 3]))


def rectangle_signed_distance(rect: Rectangles, polygon: Any) -> np.ndarray:
    """Exact signed distance (N,) of each rectangle to one convex polygon (m, 2), CCW."""
    conv = Convexes.of([np.asarray(polygon, dtype=float)])
    i = np.arange(rect.size)
    return pair_signed_distance(rect, conv, i, np.zeros_like(i))


def _grid(conv: Convexes, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pair indices (rectangle, polygon) of every polygon with every column, polygon-major."""
    k, c = np.meshgrid(np.arange(conv.cx.size), cols, indexing="ij")
    return c.ravel(), k.ravel()


def _lipschitz(values: np.ndarray, cols: np.ndarray, travel: np.ndarray) -> np.ndarray:
    """(K, N) lower bound from the values at the columns ``cols``: c_i >= c_j - |D_i - D_j|."""
    n = travel.size
    pos = np.clip(np.searchsorted(cols, np.arange(n), side="right") - 1, 0, cols.size - 2)
    j0, j1 = cols[pos], cols[pos + 1]
    out = np.maximum(values[:, pos] - (travel - travel[j0]),
                     values[:, pos + 1] - (travel[j1] - travel))
    out[:, cols] = values
    return out


def _body(rect: Rectangles, conv: Convexes, keep: float, travel: np.ndarray | None) -> np.ndarray:
    """(K, N) signed distances of one body's rectangles to every polygon (module docstring)."""
    n, kk = rect.size, conv.cx.size
    if not math.isfinite(keep):
        every = np.arange(n)
        return np.array([pair_signed_distance(rect, conv, every, np.full(n, j))
                         for j in range(kk)]).reshape(kk, n)
    thin = travel is not None and n > 2 * _STRIDE
    cols = np.unique(np.r_[np.arange(0, n, _STRIDE), n - 1]) if thin else np.arange(n)
    i, k = _grid(conv, cols)
    coarse = circle_lower(rect, conv, i, k).reshape(kk, cols.size)
    first = cols[np.argmin(coarse, axis=1)]
    least = pair_signed_distance(rect, conv, first, np.arange(kk))      # exact: upper bounds
    rows, at = np.nonzero(coarse <= least[:, None] + keep)
    sub = coarse[rows, at]
    exact = pair_signed_distance(rect, conv, cols[at], rows, cap=least[rows] + keep)
    coarse[rows, at] = np.maximum(sub, exact)
    if not thin:
        return coarse
    assert travel is not None
    least = np.minimum(least, coarse.min(axis=1))
    out = _lipschitz(coarse, cols, travel)
    need = out <= least[:, None] + keep
    need[:, cols] = False
    rows, at = np.nonzero(need)
    if rows.size:
        band = least[rows] + keep
        lower = np.maximum(out[rows, at], circle_lower(rect, conv, at, rows))
        near = lower <= band
        lower[near] = pair_signed_distance(rect, conv, at[near], rows[near], cap=band[near])
        out[rows, at] = lower
    return out


def _beyond(rect: Rectangles, boundary: np.ndarray) -> np.ndarray:
    """Rectangles reaching past the box the outside pieces cover (they are that far out)."""
    margin = _box_margin(boundary)
    lo, hi = boundary.min(axis=0) - margin, boundary.max(axis=0) + margin
    reach = math.hypot(rect.half_length, rect.half_width)
    return ((rect.cx - reach < lo[0]) | (rect.cx + reach > hi[0])
            | (rect.cy - reach < lo[1]) | (rect.cy + reach > hi[1]))


def yard_signed_distances(states: Any, params: VehicleParams, yard: Yard, *,
                          keep_within_m: float = math.inf,
                          travel: np.ndarray | None = None) -> np.ndarray:
    """Signed distance of each body to each obstacle of ``yard`` (and its boundary's outside).

    Parameters
    ----------
    states
        (N, 5) vehicle states (x, y, θ0, θ1, δ); δ does not move the bodies.
    params
        Vehicle whose ``tractor`` and ``trailer`` outlines and lengths are used.
    yard
        Obstacles and optional boundary.
    keep_within_m
        Pruning band (see the module docstring); ``inf``: every value exact.
    travel
        (2, N) per body, nondecreasing: no point of the body moves farther than
        ``travel[b, j] - travel[b, i]`` between samples i < j. Lets far samples be bounded
        from their neighbours instead of computed (only with a finite ``keep_within_m``).

    Returns
    -------
    numpy.ndarray
        (2, len(yard.names), N): ``[body, obstacle, state]``, bodies in :data:`BODIES` order,
        obstacles in ``yard.names`` order (the boundary last).
    """
    rects = body_rectangles(states, params)
    n = rects[0].size
    out = np.empty((len(BODIES), len(yard.names), n))
    polygons = [o.polygon for o in yard.obstacles]
    pieces = () if yard.boundary is None else outside_pieces(yard.boundary)
    if not polygons and not pieces:
        return out
    conv = _convexes([*polygons, *pieces])
    for b, rect in enumerate(rects):
        walk = None if travel is None else np.asarray(travel, dtype=float)[b]
        values = _body(rect, conv, keep_within_m, walk)
        out[b, :len(polygons)] = values[:len(polygons)]
        if yard.boundary is not None:
            assert yard.boundary is not None
            bound = values[len(polygons):].min(axis=0)
            far = _beyond(rect, yard.boundary)
            bound[far] = np.minimum(bound[far], -_box_margin(yard.boundary))
            out[b, -1] = bound
    return out


def start_overlaps(yard: Yard, state: Any, params: VehicleParams) -> list[StartOverlap]:
    """Obstacles (and the boundary) the bodies at ``state`` overlap or come closer than
    ``yard.clearance_m`` to, each with its shortfall, worst first.

    Parameters
    ----------
    yard
        The yard.
    state
        The start state (5,).
    params
        The vehicle.
    """
    dist = yard_signed_distances(np.asarray(state, dtype=float).reshape(1, 5), params, yard)
    least = dist[:, :, 0].min(axis=0)
    out = [StartOverlap(name, float(yard.clearance_m - d))
           for name, d in zip(yard.names, least, strict=True) if d < yard.clearance_m]
    return sorted(out, key=lambda o: -o.depth_m)
