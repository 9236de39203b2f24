"""Geometric seeds and the constrained pieces for the alley dock's OCP
(:mod:`planner.manoeuvres.alley`).

Everything here is in the planner's local frame (the start's rear axle at the origin). A seed
is a node array ``(N+1, 5)`` per leg — (x, y, φ, z, ψ) as in :mod:`planner.ocp.alley_ocp` — with
zero inputs and the legs' lengths. It need not be feasible: IPOPT moves it; it only has to
put the cusps and the swing on the right side.
"""

from __future__ import annotations

import math

import numpy as np

from planner.curves.dubins import dubins_shortest
from planner.ocp.alley_ocp import Seed
from planner.ocp.pieces import Piece
from planner.settings import PlanTask
from vehicle.kinematics import trailer_heading_slope
from vehicle.params import VehicleParams
from vehicle.separation import separating_lines
from vehicle.yard import BOUNDARY, Slot

__all__ = ["BACK_M", "SEED_SHAPES", "ZIG_M", "init_lines", "seed", "yard_pieces"]

SEED_SHAPES = ((54.0, 10.0), (40.0, 5.0), (70.0, 15.0))
"""Seed shapes (turn out of the slot in degrees, line after it in m), tried in order."""
ZIG_M = 4.0
"""Length of the straight back-and-forth legs a pull-up seed inserts (m)."""
BACK_M = 10.0
"""Length of the straight reverse leg that a seed starting in reverse backs first (m)."""
_OUT_M = 2.0
_Z_SEED = 0.95  # seed curvatures a little inside the bound, so the seed is interior


def _hitch_along(psi0: float, z: np.ndarray, ds: float, r: float, v: VehicleParams,
                 direction: float) -> np.ndarray:
    """ψ along a seed path (Euler on the shared model's ODE; enough for a seed)."""
    psi = np.empty(z.size)
    psi[0] = psi0
    for k in range(z.size - 1):
        kap = z[k] / r  # curvature along the travel; the steering curvature is direction·kap
        slope = float(trailer_heading_slope(psi[k], 0.0, direction * kap, direction, v.lengths))
        psi[k + 1] = psi[k] + ds * (kap - slope)
    return psi


def _exit_path(task: PlanTask, v: VehicleParams, slot: Slot, offset: np.ndarray, n: int,
               stop: np.ndarray, turn_deg: float, line_m: float) -> tuple[np.ndarray, float]:
    """The last (reverse) leg's nodes: the way out of the slot driven forward (straight out,
    an arc at R_min away from the side the truck comes from, the side it pulls past to, a
    line), reversed; its length."""
    r = task.min_radius_m
    t = np.array([math.cos(task.start_heading_rad), math.sin(task.start_heading_rad)])
    turn = 1.0 if float(t @ slot.normal) > 0 else -1.0
    end_xy = stop + (v.trailer_wheelbase_m - v.coupling_offset_m) * slot.direction - offset
    pieces = ((_OUT_M, 0.0), (r * math.radians(turn_deg), turn / r), (line_m, 0.0))
    l_r = sum(p[0] for p in pieces)
    s = np.linspace(0.0, l_r, n + 1)
    edges = np.cumsum([0.0] + [p[0] for p in pieces])
    kap = np.array([pieces[min(int(np.searchsorted(edges, si, side="right")) - 1, 2)][1]
                    for si in s[:-1]] + [0.0])
    th = slot.heading_rad + np.concatenate([[0.0], np.cumsum(kap[:-1] * (l_r / n))])
    mid = 0.5 * (th[1:] + th[:-1])
    x = end_xy[0] + np.concatenate([[0.0], np.cumsum(l_r / n * np.cos(mid))])
    y = end_xy[1] + np.concatenate([[0.0], np.cumsum(l_r / n * np.sin(mid))])
    out_psi = _hitch_along(0.0, kap * r, l_r / n, r, v, 1.0)
    # reversed: travel heading θ0 + π, travel curvature −κ (s runs the other way)
    rev = np.column_stack([x, y, th + math.pi, -_Z_SEED * kap * r, out_psi])[::-1].copy()
    return rev, l_r


def _dubins_leg(p0: np.ndarray, h0: float, z0: float, psi0: float, cusp: np.ndarray, r: float,
                v: VehicleParams, n: int) -> tuple[np.ndarray, float]:
    """A forward leg along the Dubins path from (p0, h0) to the pose ``cusp`` (x, y, φ)."""
    path = dubins_shortest(tuple(p0), h0, tuple(cusp[:2]), float(cusp[2]), r)
    length = path.total_length
    sf = np.linspace(0.0, length, n + 1)
    poses = np.array([path.pose_at(si) for si in sf])
    edges = np.cumsum([0.0, *path.lengths])
    zf = np.array([path.curvatures[min(int(np.searchsorted(edges, si, side="right")) - 1, 2)]
                   for si in sf]) * r * _Z_SEED
    zf[0], zf[-1] = z0, 0.0
    psi = _hitch_along(psi0, zf, length / n, r, v, 1.0)
    return np.column_stack([poses[:, :2], np.unwrap(poses[:, 2]), zf, psi]), max(length, 1.0)


def _straight_leg(p0: np.ndarray, travel: float, length: float, direction: float, psi0: float,
                  r: float, v: VehicleParams, n: int) -> np.ndarray:
    """A straight leg of ``length`` from ``p0`` with heading of travel ``travel``."""
    s = np.linspace(0.0, length, n + 1)
    psi = _hitch_along(psi0, np.zeros(n + 1), length / n, r, v, direction)
    return np.column_stack([p0[0] + s * math.cos(travel), p0[1] + s * math.sin(travel),
                            np.full(n + 1, travel), np.zeros(n + 1), psi])


def _chained(legs: list[np.ndarray]) -> list[np.ndarray]:
    """The legs with φ on one branch: each leg starts at the previous end's φ + π."""
    out = [legs[0]]
    for leg in legs[1:]:
        leg = leg.copy()
        leg[:, 2] += out[-1][-1, 2] + math.pi - leg[0, 2]
        out.append(leg)
    return out


def seed(task: PlanTask, v: VehicleParams, slot: Slot, offset: np.ndarray, n: int,
         stop: np.ndarray, turn_deg: float, line_m: float, directions: tuple[float, ...]
         ) -> Seed:
    """The seed for legs of ``directions`` (see :func:`planner.ocp.alley_ocp.leg_directions`).

    Two legs: the Dubins path from the start to where the exit path (:func:`_exit_path`)
    ends, then that path. A leading reverse leg backs the truck straight for :data:`BACK_M`
    before the Dubins leg; a pull-up (forward, reverse, forward, reverse) backs straight from
    the cusp and drives the same line forward again, so IPOPT starts from the one-cusp
    manoeuvre and spreads the cusps where the apron has room.
    """
    r = task.min_radius_m
    rev, l_r = _exit_path(task, v, slot, offset, n, stop, turn_deg, line_m)
    cusp = rev[0, :3] - np.array([0.0, 0.0, math.pi])
    legs: list[np.ndarray] = []
    lengths: list[float] = []
    p0, h0 = np.zeros(2), task.start_heading_rad
    z0, psi0 = task.start_curvature * r, task.start_hitch_rad
    if directions[0] < 0:  # back up first, then the one-cusp seed from there
        back = _straight_leg(p0, h0 + math.pi, BACK_M, -1.0, psi0, r, v, n)
        back[0, 3] = -z0
        legs.append(back)
        lengths.append(BACK_M)
        p0, z0, psi0 = back[-1, :2], 0.0, float(back[-1, 4])
    fwd, l_f = _dubins_leg(p0, h0, z0, psi0, cusp, r, v, n)
    legs.append(fwd)
    lengths.append(l_f)
    for d in directions[len(legs):-1]:  # the pull-up: straight back and forth at the cusp
        last = legs[-1][-1]
        travel = float(last[2]) + math.pi
        leg = _straight_leg(last[:2], travel, ZIG_M, d, float(last[4]), r, v, n)
        legs.append(leg)
        lengths.append(ZIG_M)
    legs.append(rev)
    lengths.append(l_r)
    assert len(legs) == len(directions)
    return Seed(_chained(legs), [np.zeros(n) for _ in legs], np.array(lengths), directions)


def yard_pieces(task: PlanTask, offset: np.ndarray) -> tuple[list[Piece], np.ndarray]:
    """Obstacles and non-supporting boundary edges (segments), and the supporting edges as
    half-planes ``(H, 3)`` (outward normal, offset): local frame."""
    assert task.yard is not None
    out = [Piece(o.name, np.asarray(o.polygon, dtype=float) - offset)
           for o in task.yard.obstacles]
    planes = []
    if task.yard.boundary is not None:
        b = np.asarray(task.yard.boundary, dtype=float) - offset
        for i in range(b.shape[0]):
            e = b[(i + 1) % b.shape[0]] - b[i]
            if float(np.hypot(*e)) == 0.0:  # a repeated vertex: its neighbours' edges hold it
                continue
            nrm = np.array([e[1], -e[0]]) / float(np.hypot(*e))  # outward (CCW polygon)
            if np.all((b - b[i]) @ nrm <= 1e-9 * (1.0 + float(np.abs(b).max()))):
                planes.append([nrm[0], nrm[1], float(nrm @ b[i])])
            else:
                out.append(Piece(BOUNDARY, np.array([b[i], b[(i + 1) % b.shape[0]]])))
    return out, np.array(planes).reshape(-1, 3)


def init_lines(corners: np.ndarray, polys: np.ndarray) -> np.ndarray:
    """Lines (N, 2, K, 2) from the piece's centroid towards the body's, midway between."""
    body_c = corners.mean(axis=2)
    d = body_c[:, :, None, :] - polys.mean(axis=1)[None, None, :, :]
    phi = np.arctan2(d[..., 1], d[..., 0])
    nrm = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    lo = np.einsum("nbkd,nbid->nbki", nrm, corners).min(axis=-1)
    hi = np.einsum("nbkd,kvd->nbkv", nrm, polys).max(axis=-1)
    return np.stack([phi, 0.5 * (lo + hi)], axis=-1)


def best_lines(corners: np.ndarray, polys: np.ndarray, req: float = 0.0) -> np.ndarray:
    """Lines (N, 2, K, 2) (angle, offset) for a seed that is a solution (a plan's legs): the
    best separating axis from each piece to each body
    (:func:`vehicle.separation.separating_lines`), placed in the gap so that both the body's
    rows (which keep ``req`` beyond the line) and the piece's hold: ``(gap − req) / 2`` from
    the piece, on its support where the gap is short of ``req``. The centroid direction of
    :func:`init_lines` is no separating axis for a trailer deep in a stall between long
    neighbours, and from such lines IPOPT does not find the plan again; a line midway in
    the gap puts every body row of a solution that keeps exactly ``req`` (its active
    clearance rows) ``req / 2`` short, so the warm start is infeasible where the plan is
    not."""
    sep = separating_lines(corners, polys)
    phi = np.arctan2(sep.normal[..., 1], sep.normal[..., 0])
    return np.stack([phi, sep.support + 0.5 * np.maximum(sep.gap - req, 0.0)], axis=-1)
