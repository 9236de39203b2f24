"""Tracking metrics, computed independently of the controller from the true trajectory."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from shapely.geometry.base import BaseGeometry

from tracker.reference import Reference
from vehicle.geometry import min_clearance
from vehicle.kinematics import hitch_angle, trailer_axle


def point_to_polyline_distance(points: np.ndarray, polyline: np.ndarray,
                               chunk: int = 256) -> np.ndarray:
    """Exact Euclidean distance of each point (M, 2) to a polyline (K, 2), K >= 2.

    Each point is projected onto every segment (clamped to its ends); the minimum over the
    segments is the distance — not the distance to the nearest vertex.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    poly = np.asarray(polyline, dtype=float).reshape(-1, 2)
    if poly.shape[0] < 2:
        raise ValueError("polyline needs at least 2 vertices")
    a, b = poly[:-1], poly[1:]
    ab = b - a
    len2 = np.einsum("ij,ij->i", ab, ab)
    len2 = np.where(len2 > 0, len2, 1.0)  # repeated vertices: a zero-length segment is its point
    out = np.empty(pts.shape[0])
    for i in range(0, pts.shape[0], chunk):
        p = pts[i:i + chunk, None, :]
        t = np.clip(np.einsum("mkj,kj->mk", p - a[None], ab) / len2, 0.0, 1.0)
        proj = a[None] + t[..., None] * ab[None]
        out[i:i + chunk] = np.sqrt(np.min(np.sum((p - proj) ** 2, axis=-1), axis=1))
    return out


@dataclass(frozen=True)
class TrackMetrics:
    """How well the run went, from the true (not measured) trajectory.

    Errors of a phase that never ended are NaN.
    """

    forward_max_cross_track_m: float
    """Forward leg: max distance of the tractor rear axle to the planned path (exact
    point-to-polyline distance on the densified path)."""
    forward_rms_cross_track_m: float
    """Forward leg: RMS of that distance over the control steps."""
    forward_end_position_error_m: float
    """Distance of the tractor rear axle from the path's end point when the forward leg ended
    (with legs: from the last forward leg's end, when it ended)."""
    forward_end_heading_error_deg: float
    """Tractor heading − path end heading when the forward leg ended (with legs: the last
    forward leg's)."""
    straighten_end_hitch_deg: float
    """Hitch angle when straightening ended (at rest, before reversing)."""
    reverse_max_lateral_m: float
    """Reverse leg: max |lateral offset| of the trailer axle from the slot line (with legs:
    from the planned trailer-axle path of the reverse legs)."""
    final_lateral_error_m: float
    """At the end: trailer axle's signed lateral offset from the slot centre line."""
    final_heading_error_deg: float
    """At the end: trailer heading − slot heading."""
    final_stop_error_m: float
    """At the end: station of the trailer's rear edge − the stop station (negative: too deep)."""
    final_hitch_deg: float
    """At the end: hitch angle."""
    max_hitch_deg: float
    """Max |hitch angle| over the run."""
    max_steer_deg: float
    """Max |δ| over the run."""
    max_steer_rate_deg_s: float
    """Max |δ̇| applied over the run."""
    step_time_median_ms: float
    """Median solve time per control step."""
    step_time_p95_ms: float
    """95th percentile of the solve time."""
    step_time_p99_ms: float
    """99th percentile of the solve time."""
    step_time_max_ms: float
    """Longest solve."""
    fallbacks: int
    """Control steps whose solve failed (the shifted previous plan was applied)."""
    min_wall_clearance_m: float
    """Smallest distance of the swept envelope (both bodies) to the slot's side walls;
    0 means contact."""

    def as_dict(self) -> dict[str, float | int]:
        """Plain dict (JSON-ready)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _nan_if_empty(values: np.ndarray, fn: Any) -> float:
    return float(fn(values)) if values.size else math.nan


def thin_by_distance(states: np.ndarray, lengths: Any, spacing_m: float = 0.2) -> np.ndarray:
    """Indices of states at least ``spacing_m`` apart in the motion of either axle or
    heading (first and last always kept): enough for an envelope, far fewer polygons."""
    s = np.asarray(states, dtype=float).reshape(-1, 5)
    axle = trailer_axle(s, lengths)
    keep = [0]
    for i in range(1, s.shape[0]):
        j = keep[-1]
        moved = max(float(np.hypot(*(s[i, :2] - s[j, :2]))),
                    float(np.hypot(*(axle[i] - axle[j]))),
                    abs(s[i, 2] - s[j, 2]) * 10.0, abs(s[i, 3] - s[j, 3]) * 14.0)
        if moved >= spacing_m:
            keep.append(i)
    if keep[-1] != s.shape[0] - 1:
        keep.append(s.shape[0] - 1)
    return np.array(keep)


def _forward_cross_track(points: np.ndarray, reference: Reference) -> np.ndarray:
    """Distance of forward-driven tractor positions to the planned forward path: with legs,
    the nearest forward leg's (a manoeuvre may back first, so the first leg is not it)."""
    if not points.size:
        return np.zeros(0)
    forward = [leg for leg in reference.legs if leg.direction == "forward"]
    paths = ([np.column_stack([leg.x, leg.y]) for leg in forward] if reference.legs
             else [np.column_stack([reference.path.x, reference.path.y])])
    if not paths:
        return np.zeros(0)
    return np.min([point_to_polyline_distance(points, xy) for xy in paths], axis=0)


def _forward_goal(reference: Reference) -> dict[str, float]:
    """The pose the forward phase's end is judged against: the path's end, with legs the
    last forward leg's (the last forward phase is the one ``phase_end`` keeps)."""
    forward = [leg for leg in reference.legs if leg.direction == "forward"]
    if not forward:
        return reference.goal
    leg = forward[-1]
    return {"x": float(leg.x[-1]), "y": float(leg.y[-1]),
            "heading": float(leg.tractor_heading[-1])}


def _forward_end(states: np.ndarray, reference: Reference,
                 phase_end: dict[str, int]) -> tuple[float, float]:
    """Position [m] and heading [deg] error of the tractor where the forward phase ended."""
    if "forward" not in phase_end:
        return math.nan, math.nan
    goal = _forward_goal(reference)
    xf = states[phase_end["forward"]]
    return (math.hypot(xf[0] - goal["x"], xf[1] - goal["y"]),
            math.degrees(_wrap(xf[2] - goal["heading"])))


def compute_metrics(t: np.ndarray, states: np.ndarray, inputs: np.ndarray, phases: np.ndarray,
                    solve_times: np.ndarray, fallbacks: np.ndarray, reference: Reference,
                    phase_end: dict[str, int], envelope: BaseGeometry | None,
                    true_lengths: Any = None) -> TrackMetrics:
    """Metrics of a run.

    Parameters
    ----------
    t, states
        Times (n+1,) and true states (n+1, 5).
    inputs, phases, solve_times, fallbacks
        Per control step (n,): applied inputs (n, 2), phase name, solve time [s], fallback flag.
    reference
        The reference the run tracked (path, slot, stop station, model lengths).
    phase_end
        Index into ``states`` at which each finished phase ended.
    envelope
        Swept envelope of the run (None: clearance NaN).
    true_lengths
        (L0, a, L1) of the true vehicle (the plant's): the final pose errors are those of
        the real trailer axle. None: the model's.
    """
    del t  # the metrics are per sample; times are kept in the signature for clarity
    lengths, slot = reference.lengths, reference.slot
    fwd = np.flatnonzero(phases == "forward")
    fwd_states = states[np.append(fwd, fwd[-1] + 1)] if fwd.size else states[:0]
    cross = _forward_cross_track(fwd_states[:, :2], reference)
    end_pos, end_head = _forward_end(states, reference, phase_end)
    straighten_hitch = (math.degrees(float(hitch_angle(states[phase_end["straighten"]])))
                        if "straighten" in phase_end else math.nan)
    rev = np.flatnonzero(phases == "reverse")
    axle = trailer_axle(states, lengths)
    rev_lat = _reverse_lateral(axle[rev + 1], reference) if rev.size else np.zeros(0)
    final = states[-1]
    final_axle = trailer_axle(states[-1], reference.lengths if true_lengths is None
                              else true_lengths)
    times_ms = np.asarray(solve_times, dtype=float) * 1e3
    hitch = np.abs(hitch_angle(states))
    clearance = (min_clearance(envelope, slot.walls()) if envelope is not None else math.nan)
    return TrackMetrics(
        forward_max_cross_track_m=_nan_if_empty(cross, np.max),
        forward_rms_cross_track_m=_nan_if_empty(cross, lambda c: np.sqrt(np.mean(c**2))),
        forward_end_position_error_m=end_pos,
        forward_end_heading_error_deg=end_head,
        straighten_end_hitch_deg=straighten_hitch,
        reverse_max_lateral_m=_nan_if_empty(rev_lat, np.max),
        final_lateral_error_m=float(slot.lateral(final_axle)),
        final_heading_error_deg=math.degrees(_wrap(final[3] - slot.heading_rad)),
        final_stop_error_m=_stop_error(final_axle, reference),
        final_hitch_deg=math.degrees(float(hitch_angle(final))),
        max_hitch_deg=math.degrees(float(np.max(hitch))),
        max_steer_deg=math.degrees(float(np.max(np.abs(states[:, 4])))),
        max_steer_rate_deg_s=math.degrees(_nan_if_empty(np.abs(inputs[:, 1]), np.max)),
        step_time_median_ms=_nan_if_empty(times_ms, np.median),
        step_time_p95_ms=_nan_if_empty(times_ms, lambda v: np.percentile(v, 95)),
        step_time_p99_ms=_nan_if_empty(times_ms, lambda v: np.percentile(v, 99)),
        step_time_max_ms=_nan_if_empty(times_ms, np.max),
        fallbacks=int(np.sum(fallbacks)),
        min_wall_clearance_m=float(clearance),
    )


def _stop_error(final_axle: np.ndarray, reference: Reference) -> float:
    """Station of the trailer's rear edge minus the stop station (negative: too deep)."""
    rear = reference.params.trailer.rear_overhang_m
    return (float(reference.slot.station(final_axle)) - rear) - (reference.stop_station - rear)


def _reverse_lateral(axle: np.ndarray, reference: Reference) -> np.ndarray:
    """Distance of the trailer axle from where it should be while reversing: the slot line,
    or with legs the planned trailer-axle path of the reverse legs."""
    if not reference.legs:
        return np.asarray(np.abs(reference.slot.lateral(axle)))
    planned = [trailer_axle(leg.states(leg.s), leg.planned_for(reference.lengths))
               for leg in reference.legs if leg.direction == "reverse"]
    return np.min([point_to_polyline_distance(axle, p) for p in planned], axis=0)


def _wrap(angle: float) -> float:
    return float((angle + math.pi) % (2 * math.pi) - math.pi)
