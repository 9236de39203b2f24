"""The obstacle-aware 2-D distance map: a lower bound on the tractor's remaining path length.

**Where the rear axle can be.** The yard is a union of convex pieces O (obstacles and the
boundary's outside, :meth:`planner.search.frame.SlotFrame.pieces`), d(x) the least signed
distance of the point x to them (the shared kernel of :mod:`vehicle.distance`,
:func:`vehicle.convex.pair_signed_distance`, a point being a rectangle of no extent). The
tractor's outline contains the disc of radius r0 = min(half-width, rear overhang, front)
about its rear axle, so a pose whose tractor keeps the clearance c has d(p) ≥ ρ = r0 + c at its
rear axle p: every pose of every certified motion — the search's primitives, the funnel's
legs, the shots, the plan itself — keeps its rear axle in A = {d ≥ ρ}. Nothing about the
heading or the trailer is assumed.

**The junction.** A path of the search jumps from the state n′ it reached to the funnel state
f it matched, |p_n′ − p_f| ≤ ℓ = √2·match (the match box). Both ends are in A. For a convex
piece P and a point y of the segment, let z be the point of P nearest y: both ends lie outside
the disc B(z, ρ) and y inside B(z, δ), δ = dist(y, P), so the segment holds the chord of
B(z, ρ) through y, of length ≥ 2√(ρ² − δ²); hence δ ≥ ρ′ = √(ρ² − ℓ²/4) on the whole segment,
for each piece and so for their union.

**The grid.** Nodes g = (i·h, j·h) in the slot frame (a node row on the centre line y = 0),
over a box that holds every motion a path may take (the search's box; without a boundary
widened for the shots). Each square is split into two right triangles by one of its diagonals
(:func:`_diagonals`: the less steep one, ties mirror-symmetric), a proper triangulation. A node
is *free* when d(g) ≥ τ = ρ′ − √2·h, a triangle when its three vertices are. Every point x with
d(x) ≥ ρ′ lies in free triangles only: the vertices of a triangle holding x are within its
diameter √2·h of x, and d is 1-Lipschitz. So every path above (and every junction segment)
runs through free triangles, and consecutive triangles along it share a vertex.

**The values.** D is Dijkstra's distance over the free nodes (8 neighbours, edge lengths h and
√2·h; 16 with ``connectivity=16``) from the two nodes of the centre line either side of the
docked rear axle p_dock (both 0); a triangle's edges are graph edges, so a triangle's values
are all finite or all infinite. Φ is the linear interpolation of D on the free triangles
divided by G, the largest gradient norm of that interpolation over the triangles with finite
values — computed, not assumed — so Φ is 1-Lipschitz along any curve in free triangles, and
Φ(p_dock) = 0 (it lies on the edge between the two sources).

**The bound.** A path of the search from a node at p drives to n′ (length L1, a curve in A),
jumps to f (a segment in free triangles, length ≤ ℓ) and reverses along the funnel from f to
the dock (a curve in A of length ≤ c_f). So Φ(p) ≤ L1 + ℓ + c_f + Φ(p_dock): the remaining cost
is at least Φ(p) − ℓ, the value :meth:`DistanceMap.bound` returns (clipped at 0; 0 outside
free triangles, where it knows nothing). Where p's triangle is free but unreached (D
infinite) no such path exists at all (it would join p's component to the dock's), and the
bound is +inf. The same argument with the plan's own motion (it ends within ℓ of p_dock)
proves: when the start's rear axle is unreached, no certified dock exists
(:meth:`DistanceMap.unreachable`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from vehicle.convex import Convexes, Rectangles, pair_signed_distance
from vehicle.params import VehicleParams

__all__ = ["DistanceMap", "axle_radius", "build_distance_map"]

_OCTILE = math.sqrt(4.0 - 2.0 * math.sqrt(2.0))
"""Largest gradient of the interpolated 8-neighbour distance on a triangle (≈ 1.082)."""
_ROUNDING = 1e-9
"""Taken off every bound (floating-point sums of the Dijkstra lengths)."""


def axle_radius(vehicle: VehicleParams) -> float:
    """r0: the largest disc about the tractor's rear axle inside its outline (m)."""
    t = vehicle.tractor
    return float(min(t.width_m / 2, t.rear_overhang_m, t.front_m))


@dataclass(frozen=True)
class DistanceMap:
    """Dijkstra distances on a triangulated grid of rear-axle positions (module docstring).

    Attributes
    ----------
    x0, cell
        The node columns are at ``x0 + i·cell`` (x0 a multiple of cell), the rows at
        ``(j − j0)·cell`` (row ``j0`` on the centre line).
    j0
        The centre line's row.
    values
        (nx, ny) Dijkstra distance (m); +inf where not free or unreached.
    free
        (nx, ny) the free nodes.
    up
        (nx − 1, ny − 1) per square: split along ↗ (else ↘).
    lipschitz
        G: the largest gradient norm of the interpolation on the free triangles.
    jump_m
        ℓ: the longest junction (m).
    inflation_m
        ρ = r0 + clearance (m), and ``threshold_m`` τ the free nodes' least distance.
    """

    x0: float
    cell: float
    j0: int
    values: np.ndarray
    free: np.ndarray
    up: np.ndarray
    lipschitz: float
    jump_m: float
    inflation_m: float
    threshold_m: float

    def _locate(self, points: np.ndarray) -> tuple[np.ndarray, ...]:
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        gx, gy = (p[:, 0] - self.x0) / self.cell, p[:, 1] / self.cell + self.j0
        i, j = np.floor(gx).astype(int), np.floor(gy).astype(int)
        nx, ny = self.values.shape
        inside = (i >= 0) & (j >= 0) & (i < nx - 1) & (j < ny - 1)
        i, j = np.where(inside, i, 0), np.where(inside, j, 0)
        return gx - i, gy - j, i, j, inside

    def _triangle(self, u: np.ndarray, v: np.ndarray, i: np.ndarray, j: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
        """The interpolated D and whether the triangle holding (u, v) of square (i, j) is
        free."""
        d, f = self.values, self.free
        d00, d10, d01, d11 = d[i, j], d[i + 1, j], d[i, j + 1], d[i + 1, j + 1]
        f00, f10, f01, f11 = f[i, j], f[i + 1, j], f[i, j + 1], f[i + 1, j + 1]
        up = self.up[i, j]                      # ↗ diagonal (g00–g11), else ↘ (g10–g01)
        with np.errstate(invalid="ignore"):
            a = np.where(v <= u, d00 + u * (d10 - d00) + v * (d11 - d10),
                         d00 + v * (d01 - d00) + u * (d11 - d01))
            b = np.where(u + v <= 1.0, d00 + u * (d10 - d00) + v * (d01 - d00),
                         d11 + (1 - u) * (d01 - d11) + (1 - v) * (d10 - d11))
        fa = np.where(v <= u, f00 & f10 & f11, f00 & f01 & f11)
        fb = np.where(u + v <= 1.0, f00 & f10 & f01, f10 & f01 & f11)
        return np.where(up, a, b), np.where(up, fa, fb)

    def potential(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Φ at rear-axle positions (M, 2) and whether each lies in a free triangle (where
        not, Φ says nothing and is returned as 0)."""
        u, v, i, j, inside = self._locate(points)
        value, free = self._triangle(u, v, i, j)
        free = free & inside
        with np.errstate(invalid="ignore"):
            phi = np.where(free, value / self.lipschitz, 0.0)
        return np.where(np.isnan(phi), math.inf, phi), free

    def bound(self, points: np.ndarray) -> np.ndarray:
        """Lower bounds (M,) on the remaining path length from rear-axle positions (M, 2):
        Φ − ℓ clipped at 0; +inf where no path to the dock exists."""
        phi, _ = self.potential(points)
        return np.maximum(phi - self.jump_m - _ROUNDING, 0.0)

    def unreachable(self, point: np.ndarray) -> bool:
        """True when ``point`` lies in free triangles none of which the dock's reach: no
        path keeping the rear axle in A joins it to the dock (a proof, module docstring)."""
        phi, free = self.potential(np.asarray(point, dtype=float)[None, :2])
        return bool(free[0] and math.isinf(phi[0]))

    def describe(self) -> dict[str, float]:
        """The map's parameters (a verdict's evidence)."""
        return {"cell_m": self.cell, "inflation_m": self.inflation_m,
                "free_threshold_m": self.threshold_m, "lipschitz": self.lipschitz,
                "jump_m": self.jump_m, "nodes": float(self.values.size),
                "free_nodes": float(self.free.sum())}


def _free_nodes(gx: np.ndarray, gy: np.ndarray, pieces: list[np.ndarray], threshold: float,
                stride: int = 4) -> np.ndarray:
    """(nx, ny) whether each node has d ≥ ``threshold``. Coarse first: d is 1-Lipschitz, so a
    node within r of a node of every ``stride``-th row and column is decided by that node's
    value when it is more than r from the threshold; the others are computed exactly."""
    coarse = (slice(None, None, stride), slice(None, None, stride))
    cx, cy = gx[coarse], gy[coarse]
    ci = np.minimum((np.arange(gx.shape[0]) + stride // 2) // stride, cx.shape[0] - 1)
    cj = np.minimum((np.arange(gx.shape[1]) + stride // 2) // stride, cx.shape[1] - 1)
    off_x = np.abs(gx - cx[ci][:, cj]).max()
    off_y = np.abs(gy - cy[ci][:, cj]).max()
    reach = float(np.hypot(off_x, off_y)) + 1e-9
    value = _node_distances(cx.ravel(), cy.ravel(), pieces, threshold + reach).reshape(cx.shape)
    near = value[ci][:, cj]
    free = near >= threshold + reach
    undecided = (near > threshold - reach) & ~free
    exact = _node_distances(gx[undecided], gy[undecided], pieces, threshold)
    free[undecided] = exact >= threshold
    return free


def _node_distances(px: np.ndarray, py: np.ndarray, pieces: list[np.ndarray],
                    cap: float) -> np.ndarray:
    """(N,) least signed distance of points to the pieces; where above ``cap``, a lower bound
    above ``cap`` (the free test needs no more)."""
    out = np.full(px.size, math.inf)
    if not pieces:
        return out
    conv = Convexes.of(pieces)
    points = Rectangles(px, py, np.zeros(px.size), 0.0, 0.0)
    idx = np.arange(px.size)
    caps = np.full(px.size, cap)
    for k in range(len(pieces)):
        near = np.hypot(px - conv.cx[k], py - conv.cy[k]) - conv.radius[k] <= cap
        if np.any(near):
            i = idx[near]
            dist = pair_signed_distance(points, conv, i, np.full(i.size, k), caps[near])
            out[near] = np.minimum(out[near], dist)
    return out


_OFFSETS_8 = ((1, 0), (0, 1), (1, 1), (1, -1))
_OFFSETS_16 = (*_OFFSETS_8, (2, 1), (1, 2), (2, -1), (1, -2))


def _graph(free: np.ndarray, cell: float, connectivity: int) -> coo_matrix:
    nx, ny = free.shape
    ids = np.arange(nx * ny).reshape(nx, ny)
    rows, cols, weights = [], [], []
    for di, dj in (_OFFSETS_8 if connectivity == 8 else _OFFSETS_16):
        a = free[max(0, -di):nx - max(0, di), max(0, -dj):ny - max(0, dj)]
        b = free[max(0, di):nx - max(0, -di), max(0, dj):ny - max(0, -dj)]
        ia = ids[max(0, -di):nx - max(0, di), max(0, -dj):ny - max(0, dj)]
        ib = ids[max(0, di):nx - max(0, -di), max(0, dj):ny - max(0, -dj)]
        both = a & b
        rows.append(ia[both])
        cols.append(ib[both])
        weights.append(np.full(int(both.sum()), cell * math.hypot(di, dj)))
    r, c, w = (np.concatenate(x) for x in (rows, cols, weights))
    return coo_matrix((w, (r, c)), shape=(nx * ny, nx * ny))


_TRIANGLES = (((0, 0), (1, 0), (1, 1)), ((0, 0), (0, 1), (1, 1)),
              ((0, 0), (1, 0), (0, 1)), ((1, 0), (0, 1), (1, 1)))
"""The triangles of a square: the ↗ diagonal's two, then the ↘ diagonal's two."""


def _gradient_norms(d: np.ndarray, cell: float, tri: tuple) -> np.ndarray:
    """(nx−1, ny−1) the interpolation's gradient norm on one kind of triangle (+inf where a
    vertex is infinite: no finite interpolation)."""
    nx, ny = d.shape
    v0, v1, v2 = (d[di:nx - 1 + di, dj:ny - 1 + dj] for di, dj in tri)
    p = np.array(tri, dtype=float)
    inv = np.linalg.inv(np.array([p[1] - p[0], p[2] - p[0]]))
    with np.errstate(invalid="ignore"):
        a, b = v1 - v0, v2 - v0
        g = np.hypot(inv[0, 0] * a + inv[0, 1] * b, inv[1, 0] * a + inv[1, 1] * b) / cell
    return np.where(np.isfinite(v0 + v1 + v2), g, np.inf)


def _diagonals(d: np.ndarray, j0: int, cell: float) -> tuple[np.ndarray, float]:
    """Per square whether it is split along ↗ (else ↘), and G: the largest gradient norm of
    the interpolation over the triangles with finite values.

    A square takes the diagonal whose two triangles are the less steep (a grid distance has
    kinks along the diagonals through its sources, and across a kink only the diagonal along
    it interpolates with the distance's own slope); ties keep ↗ in the rows with y ≥ 0 and ↘
    below, so the choice is mirror-symmetric."""
    g = [_gradient_norms(d, cell, tri) for tri in _TRIANGLES]
    up_g, down_g = np.maximum(g[0], g[1]), np.maximum(g[2], g[3])
    upper_rows = (np.arange(d.shape[1] - 1) >= j0)[None, :]
    with np.errstate(invalid="ignore"):
        up = np.where(upper_rows, ~(down_g < up_g - 1e-9), up_g < down_g - 1e-9)
    steep = np.where(up, up_g, down_g)
    finite = steep[np.isfinite(steep)]
    return up, float(finite.max()) if finite.size else 0.0


def build_distance_map(pieces: list[np.ndarray], dock: np.ndarray, lo: np.ndarray,
                       hi: np.ndarray, *, inflation_m: float, jump_m: float, cell_m: float,
                       connectivity: int = 8) -> DistanceMap | None:
    """The map over the box [lo, hi] (slot frame) towards the docked rear axle ``dock``.

    Parameters
    ----------
    pieces
        The yard's convex pieces in the slot frame (counter-clockwise).
    dock
        The docked rear-axle position (2,), on the centre line.
    lo, hi
        A box holding every position a path may take (the map's grid covers it).
    inflation_m
        ρ: r0 plus the clearance.
    jump_m
        ℓ: the longest junction (< 2ρ).
    cell_m
        h: the grid's cell.
    connectivity
        8 or 16 neighbours.

    Returns
    -------
    DistanceMap or None
        None when a source node is not free (the docked axle is not in A: nothing to map).
    """
    if connectivity not in (8, 16):
        raise ValueError(f"connectivity must be 8 or 16, got {connectivity!r}")
    if not 0.0 < jump_m < 2.0 * inflation_m:
        raise ValueError(f"jump_m must be in (0, 2·inflation_m), got {jump_m!r}")
    h = float(cell_m)
    threshold = math.sqrt(inflation_m**2 - jump_m**2 / 4) - math.sqrt(2.0) * h
    # the box in whole cells, rounded first so that a mirrored box gives the same grid
    i_lo, i_hi = math.floor(round(lo[0] / h, 6)) - 1, math.ceil(round(hi[0] / h, 6)) + 1
    j_half = math.ceil(round(max(abs(lo[1]), abs(hi[1])) / h, 6)) + 1
    xs = h * np.arange(i_lo, i_hi + 1)
    ys = h * np.arange(-j_half, j_half + 1)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    free = _free_nodes(gx, gy, pieces, threshold)
    i_dock = math.floor(float(dock[0]) / h) - i_lo
    sources = [(i_dock, j_half), (i_dock + 1, j_half)]
    if not all(0 <= i < free.shape[0] and free[i, j] for i, j in sources):
        return None
    ny = free.shape[1]
    graph = _graph(free, h, connectivity).tocsr()
    d = dijkstra(graph, directed=False, indices=[i * ny + j for i, j in sources],
                 min_only=True).reshape(free.shape)
    d[~free] = math.inf
    up, g = _diagonals(d, j_half, h)
    return DistanceMap(float(xs[0]), h, j_half, d, free, up, max(g, 1e-12), float(jump_m),
                       float(inflation_m), float(threshold))
