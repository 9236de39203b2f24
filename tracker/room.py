"""How far the truck may drive on along the slot line before the yard gets in the way.

Straightening drives the tractor forward along the slot's centre line. In a yard that line
ends at the apron's wall (or another obstacle): the room is the largest station the tractor
rear axle may reach with the tractor body, lined up with the slot, still ``clearance_m`` away
from every obstacle and inside the boundary. Only the tractor is swept here: the trailer
follows behind it along ground the tractor (or the certified plan) has already covered.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon

from vehicle.params import VehicleParams
from vehicle.yard import Slot, Yard

__all__ = ["straighten_room"]

_STEP_M = 0.05


def _tractor_boxes(slot: Slot, params: VehicleParams, stations: np.ndarray) -> np.ndarray:
    body = params.tractor
    h = body.width_m / 2
    local = np.array([[-body.rear_overhang_m, -h], [body.front_m, -h], [body.front_m, h],
                      [-body.rear_overhang_m, h]])
    boxes = []
    for st in stations:
        corners = [slot.to_world(float(st) + a, s) for a, s in local]
        boxes.append(Polygon(corners))
    return np.array(boxes, dtype=object)


def _clear(yard: Yard, boxes: np.ndarray) -> np.ndarray:
    """Per box: True when it keeps the yard's clearance from everything."""
    ok = np.ones(boxes.size, dtype=bool)
    for ob in yard.obstacles:
        ok &= shapely.distance(boxes, Polygon(ob.polygon)) >= yard.clearance_m
    if yard.boundary is not None:
        area = Polygon(yard.boundary)
        inside = shapely.within(boxes, area)
        ok &= inside & (shapely.distance(boxes, area.exterior) >= yard.clearance_m)
    return ok


def straighten_room(slot: Slot, yard: Yard | None, params: VehicleParams, start_station: float,
                    limit_m: float) -> float:
    """Distance [m] the tractor may drive on from ``start_station`` along the slot line.

    Parameters
    ----------
    slot
        The target slot (its centre line is the straighten line).
    yard
        Obstacles and boundary; ``None`` or empty: the open plane (``limit_m`` is returned).
    params
        The vehicle (tractor body).
    start_station
        Station of the tractor rear axle where straightening starts [m].
    limit_m
        Never more than this.

    Returns
    -------
    float
        In [0, limit_m], resolved to a few centimetres (rounded down, never past an obstacle).
    """
    if yard is None or yard.is_empty or limit_m <= 0.0:
        return max(0.0, limit_m)
    n = math.ceil(limit_m / _STEP_M) + 1
    dist = np.minimum(np.arange(n) * _STEP_M, limit_m)
    ok = _clear(yard, _tractor_boxes(slot, params, start_station + dist))
    if ok.all():
        return float(limit_m)
    first_bad = int(np.argmin(ok))
    return float(dist[first_bad - 1]) if first_bad > 0 else 0.0
