"""Shots into the funnel: forward Dubins legs from a node to funnel states, with the trailer.

A forward leg of curvature at most 1/R_min that ends exactly on a funnel state's tractor pose
(x, y, θ0) is one of the four tangent words LSL, RSR, LSR, RSL (computed for every funnel
state at once); the trailer is integrated along it by the shared hitch ODE
(:func:`planner.search.motion.integrate`). The shot hits when the trailer arrives within one
cell of the funnel state's θ1 — then the node, the shot, a cusp and the funnel's reverse leg
dock the truck — and it counts when both bodies keep the clearance on it (certified between
samples) and the hitch stays within the limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.search.collision import YardClearance
from planner.search.motion import integrate

__all__ = ["Shot", "dubins_words", "shoot"]

_TWO_PI = 2 * math.pi
_TRAILER_STEP_M = 4.0
"""RK4 step of the trailer when shots are screened for their θ1 (the trailer's heading
relaxes over its wheelbase; the certified shot is integrated at the sample spacing)."""


def _representatives(goals: np.ndarray, cost: np.ndarray, tolerance: float) -> np.ndarray:
    """The cheapest funnel state per cell of (2 m, 2 m, tolerance/2, tolerance/2): the shot
    screens these only."""
    cell = np.array([2.0, 2.0, tolerance / 2, tolerance / 2])
    keys = np.floor(goals / cell).astype(np.int64)
    order = np.lexsort((cost, *keys.T[::-1]))
    _, first = np.unique(keys[order], axis=0, return_index=True)
    return np.sort(order[first])


def _mod(a: np.ndarray) -> np.ndarray:
    return np.remainder(a, _TWO_PI)


def dubins_words(start: np.ndarray, goals: np.ndarray, radius: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Shortest tangent word (CSC) from pose ``start`` (3,) to each of ``goals`` (G, 3).

    Returns
    -------
    lengths (G, 3), curvatures (G, 3)
        Per goal the three pieces' lengths (m, inf where no word exists) and curvatures
        (+1/R left, −1/R right, 0 straight), forward.
    """
    r = float(radius)
    x0, y0, t0 = (float(v) for v in start[:3])
    x1, y1, t1 = goals[:, 0], goals[:, 1], goals[:, 2]
    left0 = np.array([x0 - r * math.sin(t0), y0 + r * math.cos(t0)])
    right0 = np.array([x0 + r * math.sin(t0), y0 - r * math.cos(t0)])
    left1 = np.stack([x1 - r * np.sin(t1), y1 + r * np.cos(t1)])
    right1 = np.stack([x1 + r * np.sin(t1), y1 - r * np.cos(t1)])
    out_len, out_k = [], []
    for c0, c1, s0, s1 in ((left0, left1, 1, 1), (right0, right1, -1, -1),
                           (left0, right1, 1, -1), (right0, left1, -1, 1)):
        d = c1 - c0[:, None]
        dist = np.hypot(d[0], d[1])
        phi = np.arctan2(d[1], d[0])
        if s0 == s1:
            line, psi = dist, phi
        else:
            with np.errstate(invalid="ignore"):
                line = np.sqrt(dist**2 - 4 * r * r)
            psi = phi + s0 * np.arctan2(2 * r, np.nan_to_num(line))
        a0 = r * _mod(s0 * (psi - t0))
        a1 = r * _mod(s1 * (t1 - psi))
        lengths = np.stack([a0, line, a1], axis=1)
        lengths[~np.isfinite(line)] = np.inf
        out_len.append(lengths)
        out_k.append(np.broadcast_to(np.array([s0 / r, 0.0, s1 / r]), lengths.shape))
    every = np.stack(out_len)                      # (4, G, 3)
    best = np.argmin(every.sum(axis=2), axis=0)
    g = np.arange(goals.shape[0])
    return every[best, g], np.stack(out_k)[best, g]


@dataclass(frozen=True)
class Shot:
    """A hit: the funnel state, the shot's states (m, 4) and its length."""

    funnel_index: int
    states: np.ndarray
    length_m: float
    certified_m: float


def _trailer_along(start: np.ndarray, lengths: np.ndarray, kappa: np.ndarray,
                   spacing: float, vehicle_lengths: np.ndarray) -> list[np.ndarray]:
    """The three pieces' samples (G, n_j + 1, 4) from ``start`` for every candidate."""
    state = np.broadcast_to(start, (lengths.shape[0], 4))
    pieces = []
    for j in range(3):
        n = max(1, math.ceil(float(lengths[:, j].max()) / spacing))
        samples = integrate(state, np.ones(lengths.shape[0]), kappa[:, j], lengths[:, j], n,
                            vehicle_lengths)
        pieces.append(samples)
        state = samples[:, -1]
    return pieces


def shoot(start: np.ndarray, goals: np.ndarray, goal_cost: np.ndarray, radius: float,
          clear: YardClearance, max_hitch: float, tolerance: float, spacing: float,
          vehicle_lengths: np.ndarray, tries: int = 8) -> tuple[Shot | None, int]:
    """The cheapest certified shot from ``start`` (x, y, θ0, θ1) into funnel states
    ``goals`` (G, 4) with costs to go ``goal_cost``; also how many hit in θ1.

    Candidates are tried cheapest first (shot length + cost to go), at most ``tries`` of
    them for the clearance (the costly part).
    """
    lengths, kappa = dubins_words(start[:3], goals[:, :3], radius)
    ok = np.all(np.isfinite(lengths), axis=1)
    idx = np.intersect1d(np.flatnonzero(ok), _representatives(goals, goal_cost, tolerance))
    if idx.size == 0:
        return None, 0
    pieces = _trailer_along(start, lengths[idx], kappa[idx], _TRAILER_STEP_M, vehicle_lengths)
    th1 = pieces[-1][:, -1, 3]
    miss = np.abs(np.remainder(th1 - goals[idx, 3] + math.pi, _TWO_PI) - math.pi)
    on_target = miss <= tolerance
    hit = idx[on_target]
    if hit.size == 0:
        return None, 0
    hits = int(hit.size)
    total = lengths[hit].sum(axis=1) + goal_cost[hit]
    by_cost = np.argsort(total, kind="stable")           # positions in ``hit``, cheapest first
    rows = np.flatnonzero(on_target)[by_cost]            # the same candidates' rows in pieces
    order = hit[by_cost][_screened(pieces, rows, clear, tries)]
    for g in order:
        shot = _certified(start, lengths[g], kappa[g], clear, max_hitch, spacing,
                          vehicle_lengths)
        if shot is not None:
            states, least = shot
            return Shot(int(g), states, float(lengths[g].sum()), least), hits
    return None, hits


_SCREEN_SLACK_M = 0.1
"""A screened candidate may fall this far short of the clearance at a coarse sample (its
trailer there is the coarse integration's) and still be certified."""


_SCREEN_CHUNK = 16
"""Candidates screened per clearance evaluation (in cost order, until enough pass)."""


def _screened(pieces: list[np.ndarray], rows: np.ndarray, clear: YardClearance,
              wanted: int) -> np.ndarray:
    """Positions in ``rows`` (candidates' rows of ``pieces``, cheapest first) of the first
    ``wanted`` whose coarse samples (the screening integration's) all keep the clearance less
    :data:`_SCREEN_SLACK_M`: a cheap filter, so that the costly certification is spent on
    shots that can pass (it still decides). Screened in cost order, a chunk at a time, and no
    further than needed: the same candidates as screening all of them and keeping the
    cheapest ``wanted``."""
    passed: list[np.ndarray] = []
    count = 0
    for at in range(0, rows.size, _SCREEN_CHUNK):
        chunk = rows[at:at + _SCREEN_CHUNK]
        samples = np.concatenate([p[chunk] for p in pieces], axis=1)
        m = samples.shape[1]
        values = clear.of_states(samples.reshape(-1, 4)).reshape(2, -1, m)
        ok = np.flatnonzero(values.min(axis=(0, 2)) >= clear.required_m - _SCREEN_SLACK_M)
        passed.append(at + ok)
        count += ok.size
        if count >= wanted:
            break
    out = np.concatenate(passed) if passed else np.zeros(0, dtype=int)
    return out[:wanted]


def _certified(start: np.ndarray, lengths: np.ndarray, kappa: np.ndarray,
               clear: YardClearance, max_hitch: float, spacing: float,
               vehicle_lengths: np.ndarray) -> tuple[np.ndarray, float] | None:
    """The shot's samples and least certified clearance, or None when a piece is not clear
    (the clearance between samples from the point-speed bounds) or the hitch leaves the
    limit."""
    state = start
    parts = [start[None]]
    least = math.inf
    for j in range(3):
        if lengths[j] <= 0.0:
            continue
        n = max(1, math.ceil(float(lengths[j]) / spacing))
        h = float(lengths[j]) / n
        samples = integrate(state, np.ones(1), kappa[j:j + 1], float(lengths[j]), n,
                            vehicle_lengths)
        psi = samples[..., 2] - samples[..., 3]
        _, a, l1 = (float(x) for x in vehicle_lengths)
        rate = abs(kappa[j]) + math.sqrt(1 + (a * kappa[j]) ** 2) / l1
        if float(np.max(np.abs(psi))) + rate * h / 2 > max_hitch:
            return None
        values = clear.of_states(samples.reshape(-1, 4)).reshape(2, 1, n + 1)
        speeds = clear.speed_bounds(kappa[j:j + 1], psi, h)
        c0, c1 = values[..., :-1], values[..., 1:]
        bound = float(np.min(np.minimum(np.minimum(c0, c1), (c0 + c1 - speeds * h) / 2)))
        if bound < clear.required_m:
            return None
        least = min(least, bound)
        parts.append(samples[0, 1:])
        state = samples[0, -1]
    return np.concatenate(parts), least
