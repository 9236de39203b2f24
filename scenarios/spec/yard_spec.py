"""The scenario's optional ``yard:`` section: clearance, apron or boundary, stalls, obstacles.

Strict like the rest of the schema (unknown keys, wrong types, NaN and out-of-range values
are rejected with the dotted key). Rules that need geometry — self-intersecting polygons,
overlaps with the start pose or the target slot, stall widths against the trailer — are
checked when the yard is built (:mod:`scenarios.spec.yard_build`), also with the dotted key.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

PARKED = ("trailer", "rig")
"""Allowed values of ``yard.stalls.parked``."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False,
                              use_attribute_docstrings=True)


class BoxSpec(_Section):
    x_m: float
    """Centre, x (world)."""
    y_m: float
    """Centre, y (world)."""
    heading_deg: float = 0.0
    """Direction of the box's length, counter-clockwise from +x."""
    length_m: float = Field(gt=0)
    """Extent along ``heading_deg``."""
    width_m: float = Field(gt=0)
    """Extent across ``heading_deg``."""


class ObstacleSpec(_Section):
    name: str = Field(min_length=1)
    """Shown in reports and errors; unique in the yard."""
    box: BoxSpec | None = None
    """A rotated rectangle (give either ``box`` or ``polygon``)."""
    polygon: list[list[float]] | None = None
    """A convex polygon [[x, y], ...] in world coordinates (>= 3 points)."""


class StallsSpec(_Section):
    width_m: float | None = Field(None, gt=0)
    """Stall centre spacing (stall k's centre line lies k·width_m beside the slot's); omitted,
    the slot's ``width_m``, so varying ``slot.width_m`` varies every stall with it."""
    left: int = Field(0, ge=0)
    """Stalls to the slot's left, looking out of it (numbered 1, 2, ...)."""
    right: int = Field(0, ge=0)
    """Stalls to its right (numbered -1, -2, ...)."""
    occupied: list[int] = []
    """Stalls holding a parked vehicle: numbers in -right..-1 and 1..left."""
    parked: Literal["trailer", "rig"] = "trailer"
    """What an occupied stall holds: a trailer, or a trailer with its tractor (a rig)."""


def stall_width_m(stalls: StallsSpec, slot_width_m: float) -> float:
    """The stall pitch: ``stalls.width_m`` when given, else the slot's width."""
    return slot_width_m if stalls.width_m is None else stalls.width_m


class YardSpec(_Section):
    clearance_m: float = Field(0.3, ge=0)
    """Every body keeps at least this distance from every obstacle and the boundary."""
    apron_depth_m: float | None = Field(None, gt=0)
    """A wall this far in front of the slot's entrance line (slot frame)."""
    apron_half_width_m: float | None = Field(None, gt=0)
    """The apron's extent to each side of the slot's centre line."""
    boundary: list[list[float]] | None = None
    """Instead of ``apron_*``: the drivable area [[x, y], ...] (world); the slot is added."""
    stalls: StallsSpec | None = None
    """Stalls beside the target slot, some occupied."""
    obstacles: list[ObstacleSpec] = []
    """Named boxes and convex polygons."""
