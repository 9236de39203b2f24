"""Signed distances of the tractor and trailer bodies to a yard's obstacles, vectorised over states.

API (for the planner, tracker and scenarios)::

    BODIES = ("tractor", "trailer")
    yard_signed_distances(states (N, 5), params, yard, *, keep_within_m=inf)
        -> ndarray (2, len(yard.names), N)   # [body, obstacle (yard.names order), state]
    body_rectangles(states, params) -> (Rectangles, Rectangles)   # tractor, trailer
    rectangle_signed_distance(rect: Rectangles, polygon (m, 2)) -> ndarray (N,)
    outside_pieces(boundary (n, 2)) -> tuple of convex polygons covering the boundary's outside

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

``keep_within_m`` prunes with bounding circles: a (body, obstacle) value is computed exactly
where the circles' lower bound is within ``keep_within_m`` of the closest centre distance over
all states, and is that lower bound elsewhere. The result stays a valid lower bound everywhere
and exact near each obstacle's closest approach.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from vehicle.kinematics import trailer_axle
from vehicle.params import BodyOutline, VehicleParams
from vehicle.yard import Yard

__all__ = ["BODIES", "Rectangles", "body_rectangles", "outside_pieces",
           "rectangle_signed_distance", "yard_signed_distances"]

BODIES = ("tractor", "trailer")
"""Body names, in the order of the first axis of :func:`yard_signed_distances`."""

_TINY = 1e-12


def _unit_normals(poly: np.ndarray) -> np.ndarray:
    """Outward unit edge normals (m, 2) of a counter-clockwise polygon (m, 2)."""
    edge = np.roll(poly, -1, axis=0) - poly
    normal = np.stack([edge[:, 1], -edge[:, 0]], axis=-1)
    return normal / np.maximum(np.linalg.norm(normal, axis=-1, keepdims=True), _TINY)


def _point_segment(px: Any, py: Any, ax: np.ndarray, ay: np.ndarray, bx: np.ndarray,
                   by: np.ndarray) -> np.ndarray:
    """Distance from points (px, py) to segments a-b, component arrays broadcast together."""
    ex, ey = bx - ax, by - ay
    t = np.clip(((px - ax) * ex + (py - ay) * ey) / np.maximum(ex * ex + ey * ey, _TINY),
                0.0, 1.0)
    return np.hypot(px - ax - t * ex, py - ay - t * ey)


@dataclass(frozen=True)
class Rectangles:
    """N rectangles: centres (N,), headings (N,) and half extents along and across them."""

    cx: np.ndarray
    cy: np.ndarray
    heading: np.ndarray
    half_length: float
    half_width: float
    cos: np.ndarray = field(init=False, repr=False)
    sin: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "cos", np.cos(self.heading))
        object.__setattr__(self, "sin", np.sin(self.heading))

    def subset(self, mask: np.ndarray) -> Rectangles:
        """The rectangles selected by a boolean mask or index array."""
        return Rectangles(self.cx[mask], self.cy[mask], self.heading[mask], self.half_length,
                          self.half_width)


def _least_overlap(rect: Rectangles, u: np.ndarray, v: np.ndarray,
                   polygon: np.ndarray) -> np.ndarray:
    """Least projection overlap over both shapes' edge normals; negative: a separating axis."""
    hl, hw = rect.half_length, rect.half_width
    least = np.minimum(np.minimum(hl - u.min(0), u.max(0) + hl),
                       np.minimum(hw - v.min(0), v.max(0) + hw))
    normals = _unit_normals(polygon)
    proj = polygon @ normals.T                      # (m vertices, m normals)
    c, s = rect.cos, rect.sin
    for (nx, ny), lo, hi in zip(normals, proj.min(axis=0), proj.max(axis=0), strict=True):
        centre = rect.cx * nx + rect.cy * ny
        reach = hl * np.abs(c * nx + s * ny) + hw * np.abs(c * ny - s * nx)
        least = np.minimum(least, np.minimum(centre + reach - lo, hi - centre + reach))
    return least


def _gap(rect: Rectangles, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Distance between disjoint convex polygons: the least vertex-to-edge distance."""
    hl, hw = rect.half_length, rect.half_width
    to_rect = np.hypot(np.maximum(np.abs(u) - hl, 0.0), np.maximum(np.abs(v) - hw, 0.0)).min(0)
    un, vn = np.roll(u, -1, axis=0), np.roll(v, -1, axis=0)
    gap = to_rect
    for px in (-hl, hl):
        for py in (-hw, hw):
            gap = np.minimum(gap, _point_segment(px, py, u, v, un, vn).min(0))
    return gap


def _local(rect: Rectangles, poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Polygon vertices (m, N) in each rectangle's frame."""
    c, s = rect.cos, rect.sin
    dx, dy = poly[:, :1] - rect.cx, poly[:, 1:] - rect.cy
    return c * dx + s * dy, c * dy - s * dx


def rectangle_signed_distance(rect: Rectangles, polygon: Any,
                              keep_within_m: float = math.inf) -> np.ndarray:
    """Signed distance of each rectangle to one convex polygon.

    Parameters
    ----------
    rect
        N rectangles.
    polygon
        (m, 2) counter-clockwise convex polygon.
    keep_within_m
        Exact only where a cheap lower bound is within this of the least value (module
        docstring); elsewhere that lower bound. ``inf``: exact everywhere.

    Returns
    -------
    numpy.ndarray
        (N,): the gap where disjoint, minus the penetration depth where they overlap.
    """
    poly = np.asarray(polygon, dtype=float)
    u, v = _local(rect, poly)
    overlap = _least_overlap(rect, u, v, poly)
    out = -overlap                                   # exact inside; the axis gap outside
    apart = overlap < 0.0
    if math.isfinite(keep_within_m) and np.any(apart):
        # the axis gap is a lower bound on the true gap; refine only near the least value
        first = int(np.argmin(out))
        least = out[first] if not apart[first] else float(
            _gap(rect.subset(np.array([first])), u[:, [first]], v[:, [first]])[0])
        apart &= out <= least + keep_within_m
    if np.any(apart):
        out[apart] = _gap(rect.subset(apart), u[:, apart], v[:, apart])
    return out


def _merge_convex(pieces: list[Polygon]) -> list[Polygon]:
    """Greedily merge edge-sharing pieces whose union is still convex (fewer, fatter pieces)."""
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                union = pieces[i].union(pieces[j])
                if (union.geom_type == "Polygon" and pieces[i].intersection(pieces[j]).length > 0
                        and union.convex_hull.area - union.area <= 1e-9 * union.area):
                    pieces[i] = union.simplify(0.0)
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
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


def _rectangles(body: BodyOutline, x: np.ndarray, y: np.ndarray,
                heading: np.ndarray) -> Rectangles:
    shift = (body.front_m - body.rear_overhang_m) / 2
    return Rectangles(x + shift * np.cos(heading), y + shift * np.sin(heading), heading,
                      body.length_m / 2, body.width_m / 2)


def body_rectangles(states: Any, params: VehicleParams) -> tuple[Rectangles, Rectangles]:
    """Tractor and trailer outlines at states (N, 5), as :class:`Rectangles`."""
    s = np.asarray(states, dtype=float).reshape(-1, 5)
    axle = trailer_axle(s, params.lengths)
    return (_rectangles(params.tractor, s[:, 0], s[:, 1], s[:, 2]),
            _rectangles(params.trailer, axle[:, 0], axle[:, 1], s[:, 3]))


def _pruned(rect: Rectangles, polygon: np.ndarray, keep_within_m: float) -> np.ndarray:
    """Signed distance of rectangles to one convex polygon, exact only near the closest approach."""
    if not math.isfinite(keep_within_m):
        return rectangle_signed_distance(rect, polygon)
    centre = polygon.mean(axis=0)
    radius = float(np.max(np.hypot(*(polygon - centre).T)))
    # the polygon's bounding circle against each rectangle: a cheap lower bound
    u, v = _local(rect, centre[None, :])
    lower = np.hypot(np.maximum(np.abs(u[0]) - rect.half_length, 0.0),
                     np.maximum(np.abs(v[0]) - rect.half_width, 0.0)) - radius
    first = int(np.argmin(lower))
    least = float(rectangle_signed_distance(rect.subset(np.array([first])), polygon)[0])
    near = lower <= least + keep_within_m
    out = lower
    out[near] = rectangle_signed_distance(rect.subset(near), polygon, keep_within_m)
    return out


def _to_boundary(rect: Rectangles, boundary: np.ndarray, keep_within_m: float) -> np.ndarray:
    out = np.min([_pruned(rect, p, keep_within_m) for p in outside_pieces(boundary)], axis=0)
    margin = _box_margin(boundary)
    lo, hi = boundary.min(axis=0) - margin, boundary.max(axis=0) + margin
    reach = math.hypot(rect.half_length, rect.half_width)
    beyond = ((rect.cx - reach < lo[0]) | (rect.cx + reach > hi[0])
              | (rect.cy - reach < lo[1]) | (rect.cy + reach > hi[1]))
    out[beyond] = np.minimum(out[beyond], -margin)
    return out


def yard_signed_distances(states: Any, params: VehicleParams, yard: Yard, *,
                          keep_within_m: float = math.inf) -> np.ndarray:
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
        Bounding-circle pruning (see the module docstring); ``inf``: every value exact.

    Returns
    -------
    numpy.ndarray
        (2, len(yard.names), N): ``[body, obstacle, state]``, bodies in :data:`BODIES` order,
        obstacles in ``yard.names`` order (the boundary last).
    """
    rects = body_rectangles(states, params)
    out = np.empty((len(BODIES), len(yard.names), rects[0].cx.size))
    for b, rect in enumerate(rects):
        for k, obstacle in enumerate(yard.obstacles):
            out[b, k] = _pruned(rect, obstacle.polygon, keep_within_m)
        if yard.boundary is not None:
            out[b, -1] = _to_boundary(rect, yard.boundary, keep_within_m)
    return out
