"""A yard: named convex obstacles, an optional drivable boundary and the clearance to keep.

This is the data every layer shares — the scenario builds it, the planner keeps its motion
``clearance_m`` away from every obstacle and from the boundary's outside, the tracker measures
the driven clearance against it. Obstacles are convex polygons (boxes, parked trailers,
pillars; a non-convex area is given as several convex pieces), counter-clockwise, in world
coordinates. The boundary is the drivable area (the apron plus the target slot); everything
outside it is an obstacle called ``"boundary"``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["BOUNDARY", "Obstacle", "Slot", "Yard", "box_polygon"]

BOUNDARY = "boundary"
"""The name under which the outside of the drivable boundary is reported."""


def _as_polygon(owner: str, points: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 3:
        raise ValueError(f"{owner}: a polygon needs >= 3 points [x, y], got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"{owner}: polygon points must be finite")
    if np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    area2 = float(np.sum(pts[:, 0] * np.roll(pts[:, 1], -1) - np.roll(pts[:, 0], -1) * pts[:, 1]))
    if area2 < 0.0:
        pts = pts[::-1]
    return pts


def box_polygon(x_m: float, y_m: float, heading_deg: float, length_m: float,
                width_m: float) -> np.ndarray:
    """Corners (4, 2), counter-clockwise, of a box centred at (x, y), its length along heading."""
    h = math.radians(heading_deg)
    along = np.array([math.cos(h), math.sin(h)]) * length_m / 2
    side = np.array([-math.sin(h), math.cos(h)]) * width_m / 2
    c = np.array([x_m, y_m])
    return np.array([c - along - side, c + along - side, c + along + side, c - along + side])


@dataclass(frozen=True)
class Slot:
    """The target stall: entrance centre (x, y), heading pointing *out* of it, width, depth (m).

    A truck parked in it faces ``heading_deg``; its back wall lies ``depth_m`` behind the
    entrance along the centre line.
    """

    x_m: float
    y_m: float
    heading_deg: float
    width_m: float
    depth_m: float

    def __post_init__(self) -> None:
        for name in ("x_m", "y_m", "heading_deg", "width_m", "depth_m"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"Slot.{name} must be finite")
        if not (self.width_m > 0.0 and self.depth_m > 0.0):
            raise ValueError("Slot.width_m and Slot.depth_m must be > 0")

    @property
    def heading_rad(self) -> float:
        return math.radians(self.heading_deg)

    @property
    def direction(self) -> np.ndarray:
        """Unit vector along the centre line, pointing out of the slot."""
        return np.array([math.cos(self.heading_rad), math.sin(self.heading_rad)])

    @property
    def normal(self) -> np.ndarray:
        """Unit vector to the slot's left (looking out of it): stall +k lies this way."""
        return np.array([-math.sin(self.heading_rad), math.cos(self.heading_rad)])

    def to_world(self, along: float, side: float) -> np.ndarray:
        """World point ``along`` metres out of the entrance and ``side`` metres to its left."""
        return np.array([self.x_m, self.y_m]) + along * self.direction + side * self.normal

    def polygon(self, side_offset: float = 0.0) -> np.ndarray:
        """Corners (4, 2), counter-clockwise, of the slot (or of a stall beside it)."""
        h = self.width_m / 2
        return np.array([self.to_world(-self.depth_m, side_offset - h),
                         self.to_world(0.0, side_offset - h),
                         self.to_world(0.0, side_offset + h),
                         self.to_world(-self.depth_m, side_offset + h)])


@dataclass(frozen=True)
class Obstacle:
    """A named convex obstacle (polygon vertices counter-clockwise, world frame, m)."""

    name: str
    polygon: np.ndarray = field(compare=False)

    def __post_init__(self) -> None:
        pts = _as_polygon(f"obstacle {self.name!r}", self.polygon)
        d = np.roll(pts, -1, axis=0) - pts
        cross = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
        if np.any(cross < -1e-9 * float(np.max(np.abs(d)) ** 2)):
            raise ValueError(f"obstacle {self.name!r}: polygon must be convex "
                             "(give a non-convex area as several convex obstacles)")
        object.__setattr__(self, "polygon", pts)


@dataclass(frozen=True)
class Yard:
    """Obstacles, an optional drivable boundary, and the clearance every body must keep.

    ``boundary`` is a simple polygon (counter-clockwise, world frame) that already contains
    the target slot; ``None`` means the open plane. ``obstacles`` are convex.
    """

    obstacles: tuple[Obstacle, ...] = ()
    boundary: np.ndarray | None = field(default=None, compare=False)
    clearance_m: float = 0.0

    def __post_init__(self) -> None:
        if not math.isfinite(self.clearance_m) or self.clearance_m < 0.0:
            raise ValueError(f"Yard.clearance_m must be a finite number >= 0, "
                             f"got {self.clearance_m!r}")
        if self.boundary is not None:
            object.__setattr__(self, "boundary", _as_polygon("yard boundary", self.boundary))
        names = [o.name for o in self.obstacles]
        dup = sorted({n for n in names if names.count(n) > 1} | ({BOUNDARY} & set(names)))
        if dup:
            raise ValueError(f"yard obstacle names must be unique and not {BOUNDARY!r}: {dup}")

    @property
    def is_empty(self) -> bool:
        """True for the open plane: nothing to keep clear of."""
        return not self.obstacles and self.boundary is None

    @property
    def names(self) -> tuple[str, ...]:
        """Obstacle names, then ``"boundary"`` when there is one (the report's keys)."""
        return tuple(o.name for o in self.obstacles) + ((BOUNDARY,) if self.boundary is not None
                                                        else ())
