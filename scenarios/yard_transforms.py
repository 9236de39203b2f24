"""Rigid maps of a scenario mapping: mirror, translate, rotate (the yard and the start together).

A task is a property of the yard, not of the frame it is written in: mirrored about the slot's
centre line, moved or turned, the same truck faces the same yard, so a planner should give the
same verdict and the same length. These functions produce those copies of a scenario mapping
(what :func:`scenarios.load_mapping` takes); every position and heading in it moves — start,
goal, slot, boundary, obstacles — and a reflection also swaps the slot's left and right (stall
``+k`` becomes ``-k``), the hitch and the steering change sign. Vehicle and settings stay.
"""

from __future__ import annotations

import copy
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["mirrored", "rotated", "translated"]

_RIG_TRACTOR = re.compile(r"^rig([+-])(\d+)-tractor$")
"""The generator's name for a parked rig's tractor (:mod:`scenarios.yardgen`): it follows its
stall's number through a reflection."""


@dataclass(frozen=True)
class _Rigid:
    """p ↦ m·p + t with m orthogonal (det −1: a reflection)."""

    m: np.ndarray
    t: np.ndarray

    @property
    def reflects(self) -> bool:
        return bool(np.linalg.det(self.m) < 0.0)

    def point(self, xy: Sequence[float]) -> list[float]:
        p = self.m @ np.asarray(xy, dtype=float) + self.t
        return [float(p[0]), float(p[1])]

    def heading(self, deg: float) -> float:
        h = math.radians(deg)
        u = self.m @ np.array([math.cos(h), math.sin(h)])
        return float(math.degrees(math.atan2(u[1], u[0])))


def _rotation(angle_deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    return np.array([[c, -s], [s, c]])


def _move_pose(section: dict[str, Any], rigid: _Rigid, flip: tuple[str, ...] = ()) -> None:
    section["x_m"], section["y_m"] = rigid.point((section["x_m"], section["y_m"]))
    if "heading_deg" in section:
        section["heading_deg"] = rigid.heading(section["heading_deg"])
    for key in flip:
        if key in section and rigid.reflects:
            section[key] = -section[key] + 0.0  # no "-0.0" in the mapping


def _move_obstacle(obstacle: dict[str, Any], rigid: _Rigid) -> None:
    if obstacle.get("box") is not None:
        obstacle["box"].setdefault("heading_deg", 0.0)  # the schema's default turns too
        _move_pose(obstacle["box"], rigid)
    if obstacle.get("polygon") is not None:
        obstacle["polygon"] = [rigid.point(p) for p in obstacle["polygon"]]
    match = _RIG_TRACTOR.match(str(obstacle.get("name", "")))
    if match and rigid.reflects:
        sign = "-" if match.group(1) == "+" else "+"
        obstacle["name"] = f"rig{sign}{match.group(2)}-tractor"


def _mirror_stalls(stalls: dict[str, Any]) -> None:
    stalls["left"], stalls["right"] = stalls.get("right", 0), stalls.get("left", 0)
    if "occupied" in stalls:
        stalls["occupied"] = sorted(-k for k in stalls["occupied"])


def _apply(mapping: Mapping[str, Any], rigid: _Rigid) -> dict[str, Any]:
    out = copy.deepcopy(dict(mapping))
    _move_pose(out["start"], rigid, flip=("hitch_deg", "steer_deg"))
    _move_pose(out["slot"], rigid)
    if out.get("goal") is not None:
        _move_pose(out["goal"], rigid)
    yard = out.get("yard")
    if yard is not None:
        if yard.get("boundary") is not None:
            yard["boundary"] = [rigid.point(p) for p in yard["boundary"]]
        for obstacle in yard.get("obstacles", []):
            _move_obstacle(obstacle, rigid)
        if yard.get("stalls") is not None and rigid.reflects:
            _mirror_stalls(yard["stalls"])
    return out


def mirrored(mapping: Mapping[str, Any]) -> dict[str, Any]:
    """The scenario reflected about its slot's centre line.

    Parameters
    ----------
    mapping
        A scenario mapping (not modified).

    Returns
    -------
    dict
        The mirror image: the slot in place, its left and right swapped (stall ``+k`` ↔ ``-k``),
        every other position reflected, headings ``θ ↦ 2φ − θ`` (φ the slot's heading), hitch
        and steering negated.
    """
    slot = mapping["slot"]
    phi = math.radians(slot["heading_deg"])
    c, s = math.cos(2.0 * phi), math.sin(2.0 * phi)
    m = np.array([[c, s], [s, -c]])
    origin = np.array([slot["x_m"], slot["y_m"]], dtype=float)
    return _apply(mapping, _Rigid(m, origin - m @ origin))


def translated(mapping: Mapping[str, Any], dx_m: float, dy_m: float) -> dict[str, Any]:
    """The scenario moved by (``dx_m``, ``dy_m``): every position, headings unchanged.

    Parameters
    ----------
    mapping
        A scenario mapping (not modified).
    dx_m, dy_m
        The shift [m].

    Returns
    -------
    dict
        The moved copy.
    """
    return _apply(mapping, _Rigid(np.eye(2), np.array([dx_m, dy_m], dtype=float)))


def rotated(mapping: Mapping[str, Any], angle_deg: float,
            about: Sequence[float] = (0.0, 0.0)) -> dict[str, Any]:
    """The scenario turned by ``angle_deg`` (counter-clockwise) about the point ``about``.

    Parameters
    ----------
    mapping
        A scenario mapping (not modified).
    angle_deg
        The rotation [deg].
    about
        The fixed point (x, y) [m].

    Returns
    -------
    dict
        The turned copy: positions rotated about ``about``, every heading plus ``angle_deg``.
    """
    m = _rotation(angle_deg)
    pivot = np.asarray(about, dtype=float)
    return _apply(mapping, _Rigid(m, pivot - m @ pivot))
