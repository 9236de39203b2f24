"""Shared yards of the planner's tests."""

from __future__ import annotations

from vehicle.yard import Obstacle, Slot, Yard, box_polygon, dock_yard


def boxed_in_yard(slot: Slot, x: float, y: float) -> Yard:
    """A dock yard with the start (x, y), heading +x, walled in on all four sides: no path
    leaves the box, whatever the search's resolution."""
    walls = [Obstacle("ahead", box_polygon(x + 7.5, y, 0, 1.0, 8.0)),
             Obstacle("behind", box_polygon(x - 15.0, y, 0, 1.0, 8.0)),
             Obstacle("left", box_polygon(x - 3.5, y + 2.4, 0, 24.0, 1.0)),
             Obstacle("right", box_polygon(x - 3.5, y - 2.4, 0, 24.0, 1.0))]
    return dock_yard(slot, clearance_m=0.3, apron_depth_m=36.0, apron_half_width_m=30.0,
                     obstacles=walls)
