"""Body footprints, swept envelopes and clearances (shapely polygons in the ground frame)."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
from shapely import affinity, ops
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from vehicle.kinematics import trailer_axle
from vehicle.params import BodyOutline, VehicleParams


def _rectangle(body: BodyOutline, x: float, y: float, heading: float) -> Polygon:
    """Outline of ``body`` whose reference axle centre is at (x, y) facing ``heading``."""
    half = body.width_m / 2
    box = Polygon([(-body.rear_overhang_m, -half), (body.front_m, -half),
                   (body.front_m, half), (-body.rear_overhang_m, half)])
    box = affinity.rotate(box, heading, origin=(0.0, 0.0), use_radians=True)
    return affinity.translate(box, x, y)


def tractor_polygon(state: Any, params: VehicleParams) -> Polygon:
    """Tractor outline at ``state`` (5,)."""
    s = np.asarray(state, dtype=float)
    return _rectangle(params.tractor, float(s[0]), float(s[1]), float(s[2]))


def trailer_polygon(state: Any, params: VehicleParams) -> Polygon:
    """Trailer outline at ``state`` (5,)."""
    s = np.asarray(state, dtype=float)
    ax, ay = trailer_axle(s, params.lengths)
    return _rectangle(params.trailer, float(ax), float(ay), float(s[3]))


def swept_envelope(states: Any, params: VehicleParams) -> BaseGeometry:
    """Area swept by both bodies along a trajectory of states (N, 5).

    Consecutive footprints are joined by their convex hull, so the envelope has no gaps
    between samples; with samples a few decimetres apart this over-approximates the true
    sweep only by the chord error of each corner's arc.
    """
    s = np.asarray(states, dtype=float).reshape(-1, 5)
    pieces = []
    for body in (tractor_polygon, trailer_polygon):
        prints = [body(row, params) for row in s]
        if len(prints) == 1:
            pieces.append(prints[0])
        pieces.extend(a.union(b).convex_hull for a, b in itertools.pairwise(prints))
    return ops.unary_union(pieces)


def slot_walls(x_m: float, y_m: float, heading_deg: float, width_m: float,
               depth_m: float) -> tuple[LineString, LineString]:
    """The two side walls of a slot whose entrance centre is (x, y).

    ``heading_deg`` points out of the slot (the direction a truck parked in it faces); the
    walls run ``depth_m`` back from the entrance, ``width_m / 2`` either side of the centre line.
    """
    h = math.radians(heading_deg)
    along = np.array([math.cos(h), math.sin(h)])
    side = np.array([-math.sin(h), math.cos(h)])
    entrance = np.array([x_m, y_m])
    walls = []
    for sign in (-1.0, 1.0):
        a = entrance + sign * side * width_m / 2
        b = a - along * depth_m
        walls.append(LineString([tuple(a), tuple(b)]))
    return walls[0], walls[1]


def min_clearance(envelope: BaseGeometry, obstacles: tuple[BaseGeometry, ...]) -> float:
    """Smallest distance from ``envelope`` to any obstacle; negative-free: 0 means contact."""
    return min(float(envelope.distance(o)) for o in obstacles)


def _corners(body: BodyOutline, x: np.ndarray, y: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Corners (N, 4, 2), counter-clockwise, of ``body`` at reference-axle poses (N,)."""
    half = body.width_m / 2
    local = np.array([[-body.rear_overhang_m, -half], [body.front_m, -half],
                      [body.front_m, half], [-body.rear_overhang_m, half]])
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    return np.stack([x[:, None] + c * local[:, 0] - s * local[:, 1],
                     y[:, None] + s * local[:, 0] + c * local[:, 1]], axis=-1)


def tractor_corners(states: Any, params: VehicleParams) -> np.ndarray:
    """Tractor outline corners (N, 4, 2), counter-clockwise, for states (N, 5) (or (5,))."""
    s = np.asarray(states, dtype=float).reshape(-1, 5)
    return _corners(params.tractor, s[:, 0], s[:, 1], s[:, 2])


def trailer_corners(states: Any, params: VehicleParams) -> np.ndarray:
    """Trailer outline corners (N, 4, 2), counter-clockwise, for states (N, 5) (or (5,))."""
    s = np.asarray(states, dtype=float).reshape(-1, 5)
    axle = trailer_axle(s, params.lengths)
    return _corners(params.trailer, axle[:, 0], axle[:, 1], s[:, 3])
