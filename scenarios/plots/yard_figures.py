"""Drawing a yard: boundary, stalls, parked trailers, obstacles, and the point of least clearance.

The point of least clearance is located at the samples of a motion (the certified value
between samples is the certificate's job; a figure only needs where it happens): the body,
the obstacle (or the boundary) and the nearest pair of points between them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from matplotlib.axes import Axes
from shapely import ops
from shapely.geometry import Polygon

from scenarios.spec.schema import Scenario
from scenarios.spec.yard_build import obstacle_kinds, yard_slot
from scenarios.spec.yard_spec import stall_width_m
from vehicle.distance import yard_signed_distances
from vehicle.geometry import tractor_polygon, trailer_polygon
from vehicle.params import VehicleParams
from vehicle.yard import BOUNDARY, Slot, Yard

__all__ = ["LEAST_COLOUR", "LeastClearance", "draw_least_clearance", "draw_yard",
           "least_clearance"]

LEAST_COLOUR = "magenta"
"""The point of least clearance (apart from the directions' green and red)."""

_FILL = {"parked trailer": "0.55", "parked tractor": "0.4", "box": "tab:brown",
         "polygon": "tab:brown"}


@dataclass(frozen=True)
class LeastClearance:
    """Where a motion comes closest to the yard (at its samples)."""

    distance_m: float
    """Distance at that sample (0 when touching or overlapping)."""
    obstacle: str
    """Obstacle name, or ``"boundary"``."""
    body: str
    """'tractor' or 'trailer'."""
    index: int
    """Sample index."""
    body_point: tuple[float, float]
    """Nearest point on the body."""
    obstacle_point: tuple[float, float]
    """Nearest point on the obstacle (or the boundary)."""


def _targets(yard: Yard) -> list[tuple[str, object]]:
    targets: list[tuple[str, object]] = [(o.name, Polygon(o.polygon)) for o in yard.obstacles]
    if yard.boundary is not None:
        targets.append((BOUNDARY, Polygon(yard.boundary).exterior))
    return targets


_CANDIDATE_BAND_M = 1e-6
"""Samples this close to the least exact distance are measured again with shapely (the two
agree to rounding, so every sample shapely finds least is among them)."""


def least_clearance(states: np.ndarray, params: VehicleParams,
                    yard: Yard | None) -> LeastClearance | None:
    """The sample, body and obstacle of least distance (None for an empty yard).

    The exact distances of every sample (:func:`vehicle.distance.yard_signed_distances`,
    vectorised) pick the candidates; the nearest points come from shapely at those alone.
    """
    rows = np.asarray(states, dtype=float).reshape(-1, 5)
    if yard is None or yard.is_empty or rows.shape[0] == 0:
        return None
    exact = np.maximum(yard_signed_distances(rows, params, yard), 0.0)
    best: LeastClearance | None = None
    for b, (body, outline) in enumerate((("tractor", tractor_polygon),
                                         ("trailer", trailer_polygon))):
        for o, (name, target) in enumerate(_targets(yard)):
            near = np.flatnonzero(exact[b, o] <= exact[b, o].min() + _CANDIDATE_BAND_M)
            polys = np.array([outline(rows[k], params) for k in near], dtype=object)
            dist = shapely.distance(polys, target)
            if name == BOUNDARY:  # a body leaving the area touches (or crosses) the ring
                dist = np.where(shapely.within(polys, Polygon(yard.boundary)), dist, 0.0)
            j = int(np.argmin(dist))
            if best is None or dist[j] < best.distance_m:
                pa, pb = ops.nearest_points(polys[j], target)
                best = LeastClearance(float(dist[j]), name, body, int(near[j]), (pa.x, pa.y),
                                      (pb.x, pb.y))
    return best


def _stall_outline(slot: Slot, width_m: float, k: int) -> np.ndarray:
    stall = Slot(slot.x_m, slot.y_m, slot.heading_deg, width_m, slot.depth_m)
    return stall.polygon(k * width_m)


def draw_yard(ax: Axes, scenario: Scenario, yard: Yard | None) -> None:
    """Boundary, stall outlines, parked vehicles and obstacles (named) on ``ax``."""
    if yard is None:
        return
    if yard.boundary is not None:
        ring = np.vstack([yard.boundary, yard.boundary[:1]])
        ax.plot(ring[:, 0], ring[:, 1], color="k", linewidth=1.5, label="yard boundary")
    spec = scenario.yard
    if spec is not None and spec.stalls is not None:
        st = spec.stalls
        slot = yard_slot(scenario)
        for n, k in enumerate([*range(-st.right, 0), *range(1, st.left + 1)]):
            pts = _stall_outline(slot, stall_width_m(st, slot.width_m), k)
            ring = np.vstack([pts, pts[:1]])
            ax.plot(ring[:, 0], ring[:, 1], color="0.5", linewidth=0.8, linestyle=":",
                    label="stalls" if n == 0 else None)
    kinds = obstacle_kinds(scenario)
    labelled: set[str] = set()
    for ob in yard.obstacles:
        kind = kinds.get(ob.name, "box")
        label = None if kind in labelled else ("obstacle" if kind in ("box", "polygon")
                                               else kind)
        labelled.add(kind)
        ax.fill(ob.polygon[:, 0], ob.polygon[:, 1], color=_FILL.get(kind, "tab:brown"),
                alpha=0.6, zorder=1, label=label)
        _label_obstacle(ax, np.asarray(ob.polygon, dtype=float), ob.name)


def _label_obstacle(ax: Axes, polygon: np.ndarray, name: str) -> None:
    """The name along the obstacle's longest side, inside it (a parked trailer's name runs
    along the trailer, so neighbouring stalls' names do not run together); beside it when
    that side is too short for the text. Clipped to the axes either way."""
    edges = np.diff(np.vstack([polygon, polygon[:1]]), axis=0)
    longest = edges[int(np.argmax(np.hypot(edges[:, 0], edges[:, 1])))]
    angle = float(np.degrees(np.arctan2(longest[1], longest[0])))
    angle = (angle + 90.0) % 180.0 - 90.0  # upright text: within ±90°
    centre = polygon.mean(axis=0)
    if float(np.hypot(*longest)) >= 0.6 * len(name):
        ax.text(centre[0], centre[1], name, fontsize=6, ha="center", va="center",
                rotation=angle, rotation_mode="anchor", zorder=2, clip_on=True,
                gid="obstacle-label")
    else:
        ax.annotate(name, (centre[0], float(polygon[:, 1].max())), xytext=(0, 2),
                    textcoords="offset points", fontsize=6, ha="center", va="bottom",
                    zorder=2, annotation_clip=True, clip_on=True, gid="obstacle-label")


def draw_least_clearance(ax: Axes, least: LeastClearance | None,
                         certified_m: float | None = None, note: str = "") -> None:
    """Mark the point of least clearance: the nearest pair of points and the value
    (``note`` is appended to its legend entry, e.g. what the plan certified)."""
    if least is None:
        return
    (bx, by), (ox, oy) = least.body_point, least.obstacle_point
    value = least.distance_m if certified_m is None else certified_m
    ax.plot([bx, ox], [by, oy], color=LEAST_COLOUR, linewidth=1.5, zorder=5)
    ax.plot([bx], [by], marker="x", color=LEAST_COLOUR, markersize=8, zorder=5,
            label=f"least clearance {value:.3f} m ({least.body}, {least.obstacle}){note}")
    ax.annotate(f"{value:.3f} m", (bx, by), xytext=(0, -8), textcoords="offset points",
                fontsize=7, color=LEAST_COLOUR, zorder=7, ha="center", va="top",
                bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1.0})
