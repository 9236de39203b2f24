"""Figures of a tracking run and its optional GIF (its JSON and CSV: scenarios.io.track_files)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import animation
from matplotlib.figure import Figure

from scenarios.plots.figures import (
    TRACTOR_COLOUR,
    TRAILER_COLOUR,
    draw_bodies,
    draw_limit,
    draw_slot,
    new_figure,
    plane_axes,
    save,
)
from scenarios.plots.yard_figures import draw_least_clearance, draw_yard, least_clearance
from scenarios.spec import convert
from scenarios.spec.schema import Scenario
from scenarios.spec.yard_build import build_yard
from tracker.closed_loop import TrackResult
from tracker.metrics import point_to_polyline_distance
from tracker.reference import SampledPath
from vehicle.kinematics import hitch_angle, trailer_axle
from vehicle.params import VehicleParams


def figure_scene(scenario: Scenario, params: VehicleParams, path: SampledPath,
                 result: TrackResult) -> Figure:
    """Slot, planned path, driven path, bodies every few metres and the swept envelope."""
    fig, ax = plane_axes(f"{scenario.name}: planned and driven", figsize=(7.5, 8.5))
    if result.envelope is not None and not result.envelope.is_empty:
        geoms = getattr(result.envelope, "geoms", [result.envelope])
        for i, g in enumerate(geoms):
            xs, ys = g.exterior.xy
            ax.fill(xs, ys, color="0.85", zorder=0, label="swept envelope" if i == 0 else None)
    sl = scenario.slot
    yard = build_yard(scenario)
    draw_yard(ax, scenario, yard)
    draw_slot(ax, sl.x_m, sl.y_m, sl.heading_deg, sl.width_m, sl.depth_m)
    ax.plot(path.x, path.y, color="k", linestyle="--", linewidth=1.2, label="planned path")
    ax.plot(result.state[:, 0], result.state[:, 1], color=TRACTOR_COLOUR, linewidth=1.5,
            label="tractor rear axle (driven)")
    axle = trailer_axle(result.state, params.lengths)
    ax.plot(axle[:, 0], axle[:, 1], color=TRAILER_COLOUR, linewidth=1.5,
            label="trailer axle (driven)")
    steps = np.diff(result.state[:, :2], axis=0)
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(steps[:, 0], steps[:, 1]))])
    picks = np.searchsorted(travelled, np.arange(0.0, travelled[-1] + 1e-9, 12.0))
    draw_bodies(ax, result.state[np.unique(np.minimum(picks, len(travelled) - 1))], params,
                alpha=0.25)
    _mark_least(ax, result, params, yard)
    ax.legend(loc="upper left", fontsize=7)
    return fig


def _mark_least(ax: Any, result: TrackResult, params: VehicleParams,
                yard: Any) -> np.ndarray:
    """Mark the point of least clearance; return the marked points (k, 2) for the limits."""
    least = least_clearance(result.state, params, yard)
    certified = None if result.clearance is None else float(result.clearance.min_m)
    draw_least_clearance(ax, least, certified)
    if least is None:
        return np.zeros((0, 2))
    return np.array([least.body_point, least.obstacle_point])


def figure_path_profiles(path: SampledPath, min_radius_m: float) -> Figure:
    """Curvature and heading of the planned path against arc length."""
    fig, (ax_k, ax_h) = new_figure(2, 1, figsize=(7, 6), sharex=True)
    ax_k.plot(path.s, path.curvature, color="k")
    draw_limit(ax_k, 1.0 / min_radius_m, label=f"±1/R_min (R_min = {min_radius_m:g} m)")
    draw_limit(ax_k, -1.0 / min_radius_m)
    ax_k.set_ylabel("curvature [1/m]")
    ax_k.legend(fontsize=8)
    ax_k.grid(True, alpha=0.3)
    ax_h.plot(path.s, np.degrees(np.unwrap(path.heading)), color="k")
    ax_h.set_ylabel("heading [deg]")
    ax_h.set_xlabel("arc length s [m]")
    ax_h.grid(True, alpha=0.3)
    fig.suptitle("planned path: curvature and heading")
    return fig


def _phase_spans(ax: Any, result: TrackResult) -> None:
    colours = {"forward": "tab:green", "straighten": "tab:purple", "reverse": "tab:red"}
    for name, colour in colours.items():
        mask = result.phase == name
        if mask.any():
            idx = np.flatnonzero(mask)
            ax.axvspan(result.t[idx[0]], result.t[idx[-1] + 1], color=colour, alpha=0.07,
                       label=name)


def figure_time_series(result: TrackResult, params: VehicleParams,
                       speed_limits: tuple[float, float] | None = None) -> Figure:
    """Hitch angle, steering angle and rate, and speed against time, limits dashed.

    ``speed_limits``: the (forward, reverse) limits the controller kept [m/s]
    (:meth:`tracker.settings.TrackerSettings.speed_limits_mps`; default the vehicle's).
    """
    fwd, rev = speed_limits or (params.forward_speed_mps, params.reverse_speed_mps)
    fig, axes = new_figure(4, 1, figsize=(8, 9), sharex=True)
    t, tu = result.t, result.t[:-1]
    series = [
        (t, np.degrees(hitch_angle(result.state)), "hitch angle [deg]", params.max_hitch_deg),
        (t, np.degrees(result.state[:, 4]), "steering angle [deg]", params.max_steer_deg),
        (tu, np.degrees(result.inputs[:, 1]), "steering rate [deg/s]",
         params.max_steer_rate_deg_s),
        (tu, result.inputs[:, 0], "speed [m/s]", fwd),
    ]
    for ax, (x, y, label, limit) in zip(axes, series, strict=True):
        _phase_spans(ax, result)
        if x is tu:  # inputs are held over each step
            ax.step(x, y, where="post", color="k", linewidth=1.0)
        else:
            ax.plot(x, y, color="k", linewidth=1.0)
        draw_limit(ax, limit, label="limit")
        draw_limit(ax, -limit if "speed" not in label else -rev)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=4, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("closed loop: hitch, steering and speed")
    return fig


def figure_errors(result: TrackResult, path: SampledPath, scenario: Scenario,
                  params: VehicleParams) -> Figure:
    """Forward cross-track error of the tractor; lateral error of the trailer axle in reverse."""
    fig, (ax_f, ax_r) = new_figure(2, 1, figsize=(8, 6))
    fwd = np.flatnonzero(result.phase == "forward")
    if fwd.size:
        rows = np.append(fwd, fwd[-1] + 1)
        poly = np.column_stack([path.x, path.y])
        err = point_to_polyline_distance(result.state[rows, :2], poly)
        ax_f.plot(result.t[rows], 100 * err, color=TRACTOR_COLOUR)
    draw_limit(ax_f, 10.0, label="target 0.10 m")
    ax_f.set_ylabel("tractor cross-track [cm]")
    ax_f.set_xlabel("time [s]")
    ax_f.legend(fontsize=8)
    ax_f.grid(True, alpha=0.3)
    rev = np.flatnonzero(result.phase == "reverse")
    if rev.size:
        rows = np.append(rev, rev[-1] + 1)
        h = math.radians(scenario.slot.heading_deg)
        axle = trailer_axle(result.state[rows], params.lengths)
        rel = axle - np.array([scenario.slot.x_m, scenario.slot.y_m])
        lateral = -rel[:, 0] * math.sin(h) + rel[:, 1] * math.cos(h)
        ax_r.plot(result.t[rows], 100 * lateral, color=TRAILER_COLOUR)
    draw_limit(ax_r, 5.0, label="target ±0.05 m")
    draw_limit(ax_r, -5.0)
    ax_r.set_ylabel("trailer-axle lateral [cm]")
    ax_r.set_xlabel("time [s]")
    ax_r.legend(fontsize=8)
    ax_r.grid(True, alpha=0.3)
    fig.suptitle("tracking errors (true state)")
    return fig


def write_figures(out: Path, scenario: Scenario, params: VehicleParams, path: SampledPath,
                  result: TrackResult) -> list[Path]:
    """All tracking figures as PNG files."""
    return [
        save(figure_scene(scenario, params, path, result), out / "scene.png"),
        save(figure_path_profiles(path, scenario.planner.min_radius_m), out / "path_profiles.png"),
        save(figure_time_series(result, params,
                                convert.tracker_settings(scenario).speed_limits_mps(params)),
             out / "time_series.png"),
        save(figure_errors(result, path, scenario, params), out / "tracking_errors.png"),
    ]


def write_gif(out: Path, scenario: Scenario, params: VehicleParams, path: SampledPath,
              result: TrackResult, frames: int = 80) -> Path:
    """An animation of the manoeuvre (Pillow writer: no ffmpeg needed)."""
    from vehicle.geometry import tractor_polygon, trailer_polygon

    fig, ax = plane_axes(f"{scenario.name}", figsize=(5.5, 6.5))
    sl = scenario.slot
    yard = build_yard(scenario)
    draw_yard(ax, scenario, yard)
    draw_slot(ax, sl.x_m, sl.y_m, sl.heading_deg, sl.width_m, sl.depth_m)
    marked = _mark_least(ax, result, params, yard)
    ax.plot(path.x, path.y, color="k", linestyle="--", linewidth=1.0)
    fronts = result.state[:, :2] + params.tractor.front_m * np.column_stack(
        [np.cos(result.state[:, 2]), np.sin(result.state[:, 2])])
    xs = np.concatenate([result.state[:, 0], path.x, marked[:, 0]])
    ys = np.concatenate([result.state[:, 1], path.y, [sl.y_m - sl.depth_m], fronts[:, 1],
                         marked[:, 1]])
    ax.set_aspect("equal", adjustable="box")  # fixed limits: the frame must not move
    ax.set_xlim(xs.min() - 15, xs.max() + 15)
    ax.set_ylim(ys.min() - 5, ys.max() + 5)
    tractor_patch = ax.fill([], [], color=TRACTOR_COLOUR, alpha=0.6)[0]
    trailer_patch = ax.fill([], [], color=TRAILER_COLOUR, alpha=0.6)[0]
    trace, = ax.plot([], [], color=TRACTOR_COLOUR, linewidth=1.0)
    idx = np.unique(np.linspace(0, len(result.t) - 1, frames).astype(int))

    def draw(i: int) -> tuple[Any, ...]:
        state = result.state[i]
        tractor_patch.set_xy(np.column_stack(tractor_polygon(state, params).exterior.xy))
        trailer_patch.set_xy(np.column_stack(trailer_polygon(state, params).exterior.xy))
        trace.set_data(result.state[: i + 1, 0], result.state[: i + 1, 1])
        ax.set_title(f"{scenario.name}  t = {result.t[i]:5.1f} s")
        return tractor_patch, trailer_patch, trace

    anim = animation.FuncAnimation(fig, draw, frames=idx, blit=False)
    target = out / "animation.gif"
    anim.save(target, writer=animation.PillowWriter(fps=12))
    return target
