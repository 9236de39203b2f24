"""The alley dock's canonical frame: defined by the task, not by the map it is written in.

Every alley dock is solved in the slot's frame — the slot's entrance centre at the origin,
the direction out of the slot along +y (:data:`SLOT_HEADING_DEG`) — and *mirror-canonical*:
when the start lies on the slot's right (looking out of it) the whole task is reflected about
the slot's centre line, so that the optimiser always sees the start on the left. A yard that
is translated, rotated or mirrored is then the same numerical problem, up to the rounding of
the map transform; the same search, the same seeds, the same solves.

:func:`canonical` gives the task in that frame and the :class:`TaskFrame` that maps it back;
the certificates run in the map frame, on the legs mapped back
(:mod:`planner.manoeuvres.alley_chains`), so every reported number is the map's.

Which side (:func:`reflects`): the first of these keys whose magnitude is beyond rounding
decides, a positive key keeping the task as it is, a negative one reflecting it; each key
changes sign under the reflection, so a task and its mirror image get the same canonical
task. The start's offset from the centre line (positive: left); the start heading's component
towards the left; the start hitch; the start curvature; the obstacles' first moment of area
across the centre line; the boundary's; then the second moments (across × along) of both.
A task with all of them zero is symmetric about the centre line — obstacles and boundary as
sets, start on the line heading along it, straight — and is not reflected: its mirror image
is the same task, so it gets the same canonical task too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from planner.curves.families import Bezier, PiecewiseBezier
from planner.settings import PlanTask
from vehicle.yard import Obstacle, Slot, Yard

__all__ = ["MAP_AXES", "SLOT_HEADING_DEG", "TaskFrame", "canonical", "canonical_frame", "reflects"]

SLOT_HEADING_DEG = 90.0
"""The slot's heading in the canonical frame: out of the slot along +y (the bundled yards'
own, so that their tasks are solved as they are written)."""
ON_AXIS_M = 1e-6
"""A start closer than this to the slot's centre line is on it (m): far beyond a map
transform's rounding, far below anything a truck can tell."""
KEY_TOL = 1e-9
"""Dimensionless keys (heading, hitch, κ·R_min, normalised moments) this close to zero are
zero."""
HEADING_CENTRE_RAD = 0.5
"""Canonical headings are wrapped to (c − π, c + π] about this: the branch cut (−151°) lies
away from the headings yards are laid out in (along and across the slot), where rounding would
otherwise put the start on either side of it."""


@dataclass(frozen=True)
class TaskFrame:
    """A rigid map from a local frame to the map: ``world = R(angle) · F · local + origin``,
    ``F`` = diag(−1, 1) when ``reflect`` (x ↦ −x, a reflection about the local y axis), else
    the identity.

    Headings map linearly (θ_w = angle + θ_l, or angle + π − θ_l reflected), so unwrapped
    heading samples stay continuous; curvature, hitch and steering change sign with a
    reflection (:attr:`sign`).
    """

    angle_rad: float
    reflect: bool
    origin: np.ndarray

    @property
    def sign(self) -> float:
        """+1, or −1 for a reflection: the factor of curvatures and hitch angles."""
        return -1.0 if self.reflect else 1.0

    @property
    def matrix(self) -> np.ndarray:
        """The linear part R(angle)·F (2, 2)."""
        c, s = math.cos(self.angle_rad), math.sin(self.angle_rad)
        m = np.array([[c, -s], [s, c]])
        return m * np.array([self.sign, 1.0]) if self.reflect else m

    def shifted(self, local_origin: Sequence[float] | np.ndarray) -> TaskFrame:
        """The frame whose origin is this frame's point ``local_origin`` (same axes)."""
        return replace(self, origin=self.to_world(np.asarray(local_origin, dtype=float)))

    def to_world(self, local: np.ndarray) -> np.ndarray:
        """Local points (..., 2) in the map."""
        return np.asarray(local, dtype=float) @ self.matrix.T + self.origin

    def to_local(self, world: np.ndarray) -> np.ndarray:
        """Map points (..., 2) in the local frame."""
        return (np.asarray(world, dtype=float) - self.origin) @ self.matrix

    def heading_to_world(self, local: float | np.ndarray) -> np.ndarray:
        """Local heading(s) in the map (not wrapped)."""
        h = np.asarray(local, dtype=float)
        return self.angle_rad + (math.pi - h if self.reflect else h)

    def heading_to_local(self, world: float | np.ndarray) -> np.ndarray:
        """Map heading(s) in the local frame (not wrapped)."""
        h = np.asarray(world, dtype=float) - self.angle_rad
        return math.pi - h if self.reflect else h

    def curve_to_world(self, curve: PiecewiseBezier) -> PiecewiseBezier:
        """A chain of Bézier segments in the map (Bézier curves are affine invariant)."""
        return PiecewiseBezier([Bezier(self.to_world(np.asarray(seg.control_points, float)))
                                for seg in curve.segments])

    def ends_to_world(self, ends: PlanTask) -> PlanTask:
        """A leg's end poses and start curvature (a task without vehicle or yard) in the map."""
        return replace(ends, start_xy=_pair(self.to_world(np.asarray(ends.start_xy))),
                       goal_xy=_pair(self.to_world(np.asarray(ends.goal_xy))),
                       start_heading_rad=float(self.heading_to_world(ends.start_heading_rad)),
                       goal_heading_rad=float(self.heading_to_world(ends.goal_heading_rad)),
                       start_curvature=self.sign * ends.start_curvature)

    def task_to_local(self, task: PlanTask, slot: Slot | None = None) -> PlanTask:
        """``task`` in the local frame: poses, yard (obstacles keep their names), slot
        (``slot`` when given: the exact canonical slot), hitch and curvature signs."""
        yard = task.yard
        if yard is not None:
            obstacles = tuple(Obstacle(o.name, self._polygon(o.polygon)) for o in yard.obstacles)
            boundary = None if yard.boundary is None else self._polygon(yard.boundary)
            yard = Yard(obstacles, boundary, yard.clearance_m)
        if slot is None and task.slot is not None:
            s = task.slot
            (x, y), = self.to_local(np.array([[s.x_m, s.y_m]]))
            slot = replace(s, x_m=float(x), y_m=float(y), heading_deg=math.degrees(
                _wrapped(float(self.heading_to_local(s.heading_rad)))))
        return replace(
            task, start_xy=_pair(self.to_local(np.asarray(task.start_xy))),
            start_heading_rad=_wrapped(float(self.heading_to_local(task.start_heading_rad))),
            goal_xy=_pair(self.to_local(np.asarray(task.goal_xy))),
            goal_heading_rad=_wrapped(float(self.heading_to_local(task.goal_heading_rad))),
            start_curvature=self.sign * task.start_curvature + 0.0,
            start_hitch_rad=self.sign * task.start_hitch_rad + 0.0, yard=yard, slot=slot)

    def _polygon(self, world: np.ndarray) -> np.ndarray:
        """A counter-clockwise polygon in the local frame, counter-clockwise: a reflection
        reverses the order, as :class:`vehicle.yard.Obstacle` does to a reflected polygon, so
        a task and its mirror image list the same vertices in the same order."""
        local = self.to_local(np.asarray(world, dtype=float))
        return local[::-1] if self.reflect else local


MAP_AXES = TaskFrame(0.0, False, np.zeros(2))
"""The map's own frame (the identity)."""


def _pair(p: np.ndarray) -> tuple[float, float]:
    return float(p[0]), float(p[1])


def _wrapped(h: float) -> float:
    return HEADING_CENTRE_RAD + math.remainder(h - HEADING_CENTRE_RAD, 2 * math.pi)


def _slot_frame(slot: Slot) -> TaskFrame:
    """The slot's frame, not reflected: entrance centre at the origin, out of the slot +y."""
    return TaskFrame(math.radians(slot.heading_deg - SLOT_HEADING_DEG), False,
                     np.array([slot.x_m, slot.y_m], dtype=float))


def _moments(polygons: list[np.ndarray]) -> tuple[float, float, float, float]:
    """Σ ∫x dA, Σ ∫x·y dA over counter-clockwise polygons (exact, by the shoelace forms), with
    the normalisers Σ|A|·L and Σ|A|·L² (L the largest coordinate, at least 1 m)."""
    mx = mxy = area = 0.0
    scale = 1.0
    for p in polygons:
        x0, y0 = p[:, 0], p[:, 1]
        x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
        cr = x0 * y1 - x1 * y0
        area += abs(float(cr.sum()) / 2.0)
        mx += float(np.sum(cr * (x0 + x1))) / 6.0
        mxy += float(np.sum(cr * (x0 * (2 * y0 + y1) + x1 * (y0 + 2 * y1)))) / 24.0
        scale = max(scale, float(np.abs(p).max()))
    return mx, mxy, max(area, 1e-300) * scale, max(area, 1e-300) * scale ** 2


def _keys(task: PlanTask, frame: TaskFrame) -> list[tuple[float, float]]:
    """The side keys of ``task`` in the (unreflected) slot frame with the magnitude below
    which each is zero, in order (module docstring): positive keeps, negative reflects."""
    (x, _), = frame.to_local(np.array([task.start_xy]))
    heading = float(frame.heading_to_local(task.start_heading_rad))
    keys = [(-float(x), ON_AXIS_M), (-math.cos(heading), KEY_TOL),
            (task.start_hitch_rad, KEY_TOL), (task.start_curvature * task.min_radius_m, KEY_TOL)]
    obstacles: list[np.ndarray] = []
    boundary: list[np.ndarray] = []
    if task.yard is not None:
        obstacles = [frame.to_local(np.asarray(o.polygon, dtype=float))
                     for o in task.yard.obstacles]
        if task.yard.boundary is not None:
            boundary = [frame.to_local(np.asarray(task.yard.boundary, dtype=float))]
    moments = [_moments(polys) for polys in (obstacles, boundary)]
    keys += [(-mx, KEY_TOL * n1) for mx, _, n1, _ in moments]
    keys += [(-mxy, KEY_TOL * n2) for _, mxy, _, n2 in moments]
    return keys


def reflects(task: PlanTask) -> bool:
    """Whether the canonical frame of ``task`` (it has a slot) is reflected: the first key
    beyond rounding is negative (module docstring)."""
    assert task.slot is not None
    for key, zero in _keys(task, _slot_frame(task.slot)):
        if abs(key) > zero:
            return key < 0.0
    return False


def canonical_frame(task: PlanTask) -> TaskFrame:
    """The map of ``task``'s canonical frame (slot frame, mirror-canonical) to its own."""
    assert task.slot is not None
    return replace(_slot_frame(task.slot), reflect=reflects(task))


def canonical(task: PlanTask) -> tuple[PlanTask, TaskFrame]:
    """``task`` (with a slot) in its canonical frame, and the frame (module docstring).

    The canonical slot is exactly ``Slot(0, 0, SLOT_HEADING_DEG, width, depth)``: the same
    bits for every copy of the yard; the obstacles come in canonical order (:func:`_place`),
    each with its name, and every polygon from its lowest vertex (:func:`_from_lowest`).
    """
    assert task.slot is not None
    frame = canonical_frame(task)
    slot = replace(task.slot, x_m=0.0, y_m=0.0, heading_deg=SLOT_HEADING_DEG)
    local = frame.task_to_local(task, slot)
    yard = local.yard
    if yard is not None:
        obstacles = sorted((Obstacle(o.name, _from_lowest(o.polygon)) for o in yard.obstacles),
                           key=_place)
        boundary = None if yard.boundary is None else _from_lowest(yard.boundary)
        local = replace(local, yard=Yard(tuple(obstacles), boundary, yard.clearance_m))
    return local, frame


def _from_lowest(polygon: np.ndarray) -> np.ndarray:
    """The polygon's vertices from its lowest (to :data:`ON_AXIS_M`; of two, the one on the
    slot's right, +x), in the same cyclic order: copies of a polygon listed from another
    vertex become the same array. (A stall-aligned box of :func:`vehicle.yard.box_polygon`
    and a dock's boundary start there already.)"""
    q = np.round(np.asarray(polygon, dtype=float) / ON_AXIS_M)
    first = min(range(q.shape[0]), key=lambda i: (q[i, 1], -q[i, 0]))
    return np.roll(polygon, -first, axis=0)


def _place(obstacle: Obstacle) -> tuple[int, int, str]:
    """Obstacles in canonical order: by the centroid of their vertices from the slot's right
    to its left (−x), then along the slot (to :data:`ON_AXIS_M`), then by name; a task and its
    copies (whose obstacles a scenario may list in another order, a mirror image by its stall
    numbers) list them alike, so the optimiser's constraints come in the same order too (a
    dock's stalls, numbered from the right, keep theirs)."""
    cx, cy = np.asarray(obstacle.polygon, dtype=float).mean(axis=0)
    return -round(float(cx) / ON_AXIS_M), round(float(cy) / ON_AXIS_M), obstacle.name
