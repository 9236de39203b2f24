"""The admissible cost-to-go bound of the search.

Every path the search returns ends on a funnel leg: from the node the tractor drives to a
state n' within the match box of a funnel state f (position within √2·``match_m``), then
reverses along the funnel from f at cost c_f ≥ the funnel leg's length ≥ |p_f − p_dock|
(a path is no shorter than its chord). So the remaining cost is at least

    |p − p_n'| + c_f ≥ |p − p_f| − √2·match + |p_f − p_dock| ≥ |p − p_dock| − √2·match,

the straight-line distance to the docked rear axle less the match tolerance — plus one cusp
penalty when the node drives forward (the funnel leg reverses). Tabulating
min_f (|p − p_f| + c_f) over the funnel would give nothing more: the dock itself (c = 0)
attains that minimum. The search takes the larger of this bound and the obstacle-free
Reeds–Shepp length of the tractor to the docked pose less the most a Reeds–Shepp path needs
to bridge the match box (:func:`planner.search.astar._rs_allowance`), and the obstacle-aware
distance map's bound (:mod:`planner.search.distance_map`: the same path, its rear axle kept
in the free space, costs at least the map's geodesic less the match box).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["CostToGo"]


class CostToGo:
    """``|p − p_dock| − √2·match_m`` (clipped at 0) for rear-axle positions p.

    Parameters
    ----------
    dock
        The docked rear-axle position (2,).
    match_m
        Position tolerance of a funnel match (per axis).
    """

    def __init__(self, dock: np.ndarray, match_m: float) -> None:
        self.dock = np.asarray(dock, dtype=float)[:2]
        self.allowance = math.sqrt(2.0) * float(match_m)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Lower bounds (M,) of the cost to go from rear-axle positions (M, 2)."""
        d = np.asarray(points, dtype=float) - self.dock
        return np.maximum(np.hypot(d[:, 0], d[:, 1]) - self.allowance, 0.0)
