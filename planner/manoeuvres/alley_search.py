"""The search's path as the alley OCP's seed (:mod:`planner.manoeuvres.alley`): the first
seed source.

The search (:mod:`planner.search`) gives the manoeuvre's shape — the number of legs, their
directions, the cusp poses and the states along each leg. Here each leg is resampled to the
OCP's nodes (x, y, φ, z, ψ) in the planner's local frame (the start at the origin), φ the
heading of travel, z = R_min · dφ/ds from the sampled headings, ψ = θ0 − θ1; the first node
is the start itself and the last leg ends straight, as the OCP requires. The seed need not be
feasible (the funnel junction may jump by a cell): the OCP refines, the certificates decide.
"""

from __future__ import annotations

import math

import numpy as np

from planner.ocp.alley_ocp import Seed
from planner.search import SearchResult

__all__ = ["search_seed"]

_Z_SEED = 0.95


def _nodes(states: np.ndarray, direction: float, offset: np.ndarray, radius: float,
           n: int) -> tuple[np.ndarray, float]:
    """One leg's states (m, 4) as n + 1 OCP nodes, and its length."""
    step = np.hypot(*np.diff(states[:, :2], axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(step)])
    length = float(s[-1])
    grid = np.linspace(0.0, length, n + 1)
    th0 = np.unwrap(states[:, 2])
    th1 = th0 - (states[:, 2] - states[:, 3])
    x = np.interp(grid, s, states[:, 0]) - offset[0]
    y = np.interp(grid, s, states[:, 1]) - offset[1]
    t0 = np.interp(grid, s, th0)
    psi = t0 - np.interp(grid, s, th1)
    phi = t0 + (0.0 if direction > 0 else math.pi)
    z = np.clip(radius * np.gradient(phi, grid) if length > 0 else np.zeros(n + 1),
                -_Z_SEED, _Z_SEED)
    return np.column_stack([x, y, phi, z, psi]), max(length, 1.0)


def _inputs(nodes: np.ndarray, length: float, radius: float, sigma: float, n: int
            ) -> np.ndarray:
    """The inputs u = (dz/ds) / (σ·R_min) that take the nodes' z from one to the next (within
    the bound): the seed's curvature and its input agree where the path's sharpness allows."""
    return np.clip(np.diff(nodes[:, 3]) * n / (length * sigma * radius), -_Z_SEED, _Z_SEED)


def search_seed(result: SearchResult, offset: np.ndarray, radius: float, n: int,
                start: np.ndarray, sigmas: dict[float, float] | None = None
                ) -> tuple[Seed, tuple[float, ...]]:
    """The OCP seed of a found search path and its legs' directions.

    Parameters
    ----------
    result
        A ``found`` search result (legs in the world frame).
    offset
        The local frame's origin (the start's rear axle, world).
    radius
        R_min (z = κ·R_min).
    n
        Intervals per leg.
    start
        The OCP's first node (x, y, φ, z, ψ), fixed.
    sigmas
        The sharpness bound per direction (+1, −1): with them the inputs follow the nodes'
        curvature; without, zero.
    """
    legs: list[np.ndarray] = []
    lengths: list[float] = []
    for leg in result.legs:
        nodes, length = _nodes(leg.states, leg.direction, offset, radius, n)
        if legs:  # one branch of φ: each leg starts at the previous end's φ + π
            nodes[:, 2] += legs[-1][-1, 2] + math.pi - nodes[0, 2]
        legs.append(nodes)
        lengths.append(length)
    legs[0][0] = start
    legs[-1][-1, 3] = 0.0
    directions = tuple(float(leg.direction) for leg in result.legs)
    inputs = [np.zeros(n) if sigmas is None else _inputs(x, ln, radius, sigmas[d], n)
              for x, ln, d in zip(legs, lengths, directions, strict=True)]
    return Seed(legs, inputs, np.array(lengths), directions), directions
