"""Signed distance of rectangles to convex polygons, batched over (rectangle, polygon) pairs.

The kernel behind ``vehicle.distance``: every array operation runs over all pairs at once,
so the cost is a few dozen numpy calls whatever the number of obstacles. Polygons are padded
to a common vertex count by repeating their last vertex (a zero-length edge changes no
distance; its missing normal is replaced by a real one, a duplicate axis changes no overlap).

Signed distance: the gap where disjoint (least vertex-to-edge distance: the nearest pair of
two disjoint convex polygons always involves a vertex), minus the penetration depth where
they overlap (least overlap over both shapes' edge normals: the separating-axis theorem).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Convexes", "Rectangles", "circle_lower", "pair_signed_distance"]

_TINY = 1e-12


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

    @property
    def size(self) -> int:
        return int(self.cx.size)


@dataclass(frozen=True)
class Convexes:
    """K convex polygons padded to M vertices, with their unit edge normals and extents."""

    x: np.ndarray
    """(K, M) vertex x."""
    y: np.ndarray
    """(K, M) vertex y."""
    nx: np.ndarray
    """(K, M) outward unit normal of the edge from vertex j to j + 1."""
    ny: np.ndarray
    lo: np.ndarray
    """(K, M) least projection of the polygon on each of its normals."""
    hi: np.ndarray
    """(K, M) largest projection."""
    cx: np.ndarray
    """(K,) centre of the bounding circle (vertex mean)."""
    cy: np.ndarray
    radius: np.ndarray
    """(K,) radius of the bounding circle about (cx, cy)."""

    @classmethod
    def of(cls, polygons: Sequence[np.ndarray]) -> Convexes:
        """From counter-clockwise convex polygons, each (m, 2)."""
        polys = [np.asarray(p, dtype=float) for p in polygons]
        m = max((p.shape[0] for p in polys), default=3)
        k = len(polys)
        x, y = np.zeros((k, m)), np.zeros((k, m))
        nx, ny, lo, hi = (np.zeros((k, m)) for _ in range(4))
        for i, p in enumerate(polys):
            padded = np.vstack([p, np.repeat(p[-1:], m - p.shape[0], axis=0)])
            edge = np.roll(padded, -1, axis=0) - padded
            length = np.hypot(edge[:, 0], edge[:, 1])
            normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1)
            normal /= np.maximum(length, _TINY)[:, None]
            normal[length <= _TINY] = normal[int(np.argmax(length))]
            proj = p @ normal.T
            x[i], y[i], nx[i], ny[i] = padded[:, 0], padded[:, 1], normal[:, 0], normal[:, 1]
            lo[i], hi[i] = proj.min(axis=0), proj.max(axis=0)
        centre = np.array([p.mean(axis=0) for p in polys]).reshape(k, 2)
        radius = np.array([np.max(np.hypot(*(p - c).T)) for p, c in zip(polys, centre,
                                                                         strict=True)])
        return cls(x, y, nx, ny, lo, hi, centre[:, 0], centre[:, 1], radius.reshape(k))


def circle_lower(rect: Rectangles, conv: Convexes, i: np.ndarray, k: np.ndarray) -> np.ndarray:
    """(P,) lower bound on the signed distance of pairs (rectangle i, polygon k).

    The signed distance of the polygon's bounding-circle centre to the rectangle, less the
    radius: outside, the circle's gap; inside, minus the circle's depth (which a polygon in
    the circle cannot exceed)."""
    dx, dy = conv.cx[k] - rect.cx[i], conv.cy[k] - rect.cy[i]
    c, s = rect.cos[i], rect.sin[i]
    u = np.abs(c * dx + s * dy) - rect.half_length
    v = np.abs(c * dy - s * dx) - rect.half_width
    centre = np.hypot(np.maximum(u, 0.0), np.maximum(v, 0.0)) + np.minimum(np.maximum(u, v), 0.0)
    return centre - conv.radius[k]


def _point_segment(px: Any, py: Any, ax: np.ndarray, ay: np.ndarray, bx: np.ndarray,
                   by: np.ndarray) -> np.ndarray:
    ex, ey = bx - ax, by - ay
    t = np.clip(((px - ax) * ex + (py - ay) * ey) / np.maximum(ex * ex + ey * ey, _TINY),
                0.0, 1.0)
    return np.hypot(px - ax - t * ex, py - ay - t * ey)


_CORNERS = np.array([[-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0], [1.0, 1.0]])
"""The rectangle's corners as signs of its half-length and half-width."""


def _gap(u: np.ndarray, v: np.ndarray, hl: float, hw: float) -> np.ndarray:
    """Gap between disjoint shapes from polygon vertices (M, P) in the rectangles' frames."""
    gap = np.hypot(np.maximum(np.abs(u) - hl, 0.0), np.maximum(np.abs(v) - hw, 0.0)).min(0)
    un, vn = np.concatenate([u[1:], u[:1]]), np.concatenate([v[1:], v[:1]])
    px, py = (_CORNERS * [hl, hw]).T[:, :, None, None]      # every corner at once: (4, 1, 1)
    return np.minimum(gap, _point_segment(px, py, u, v, un, vn).min(axis=(0, 1)))


def pair_signed_distance(rect: Rectangles, conv: Convexes, i: np.ndarray, k: np.ndarray,
                         cap: np.ndarray | None = None) -> np.ndarray:
    """Signed distance of rectangle ``i[p]`` to polygon ``k[p]`` for every pair p.

    Parameters
    ----------
    rect, conv
        The rectangles and the polygons.
    i, k
        (P,) indices of the pairs.
    cap
        (P,) optional: where the separating-axis gap (a lower bound on the true gap) exceeds
        ``cap``, return that lower bound instead of refining it.
    """
    c, s = rect.cos[i], rect.sin[i]
    dx, dy = conv.x[k].T - rect.cx[i], conv.y[k].T - rect.cy[i]
    u, v = c * dx + s * dy, c * dy - s * dx          # (M, P): vertices in the rectangle frames
    hl, hw = rect.half_length, rect.half_width
    least = np.minimum(np.minimum(hl - u.min(0), u.max(0) + hl),
                       np.minimum(hw - v.min(0), v.max(0) + hw))
    nx, ny = conv.nx[k].T, conv.ny[k].T
    centre = rect.cx[i] * nx + rect.cy[i] * ny
    reach = hl * np.abs(c * nx + s * ny) + hw * np.abs(c * ny - s * nx)
    theirs = np.minimum(centre + reach - conv.lo[k].T, conv.hi[k].T - centre + reach)
    least = np.minimum(least, theirs.min(0))
    out = -least                                     # the depth inside; the axis gap outside
    refine = least < 0.0
    if cap is not None:
        refine &= out <= cap
    if np.any(refine):
        out[refine] = _gap(u[:, refine], v[:, refine], hl, hw)
    return out
