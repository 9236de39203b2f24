"""An open-loop manoeuvre on the plant: ramp the steering to a fixed angle and hold it.

It shows the vehicle model and the plant at work without planner or tracker, and checks the
settled hitch angle against the closed-form steady state.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from scenarios.io.outputs import write_json
from scenarios.plots.figures import draw_bodies, draw_slot, plane_axes, save
from scenarios.spec import convert
from scenarios.spec.schema import Scenario
from vehicle.kinematics import hitch_angle, steady_state_hitch, trailer_axle


def run_open_loop(scenario: Scenario, out: Path, seconds: float = 20.0,
                  steer_deg: float | None = None, dt: float = 0.05) -> str:
    """Simulate, write ``open_loop.png`` and ``open_loop.json`` into ``out``; return a summary."""
    params = scenario.vehicle_params()
    if steer_deg is None:
        steer_deg = math.degrees(math.atan(params.tractor_wheelbase_m
                                           / scenario.planner.min_radius_m))
    steer = math.radians(steer_deg)
    plant = convert.plant(scenario)
    states = [plant.state.copy()]
    for _ in range(round(seconds / dt)):
        rate = float(np.clip((steer - plant.state[4]) / dt, -params.max_steer_rate_radps,
                             params.max_steer_rate_radps))
        states.append(plant.step([params.forward_speed_mps, rate], dt))
    traj = np.array(states)

    fig, ax = plane_axes(f"{scenario.name}: open-loop, steering held at {steer_deg:.2f}°")
    sl = scenario.slot
    draw_slot(ax, sl.x_m, sl.y_m, sl.heading_deg, sl.width_m, sl.depth_m)
    ax.plot(traj[:, 0], traj[:, 1], color="tab:blue", label="tractor rear axle")
    axle = trailer_axle(traj, plant.true_params.lengths)
    ax.plot(axle[:, 0], axle[:, 1], color="tab:orange", label="trailer axle")
    draw_bodies(ax, traj, params, every=max(1, len(traj) // 6))
    ax.legend(loc="best", fontsize=8)
    save(fig, out / "open_loop.png")

    radius = params.tractor_wheelbase_m / math.tan(steer) if steer else math.inf
    final_hitch = math.degrees(float(hitch_angle(traj[-1])))
    steady = (math.degrees(steady_state_hitch(radius, plant.true_params.lengths))
              if radius > plant.true_params.trailer_wheelbase_m else None)
    write_json(out / "open_loop.json", {
        "scenario": scenario.name, "seconds": seconds, "steer_deg": steer_deg,
        "turning_radius_m": radius, "final_state": traj[-1].tolist(),
        "final_hitch_deg": final_hitch, "steady_state_hitch_deg": steady,
        "max_abs_hitch_deg": float(np.degrees(np.max(np.abs(hitch_angle(traj))))),
    })
    steady_text = f", steady state {steady:.2f}°" if steady is not None else ""
    return (f"{scenario.name}: open-loop {seconds:g} s at {steer_deg:.2f}° steering "
            f"(R = {radius:.2f} m): final hitch {final_hitch:.2f}°{steady_text}; "
            f"wrote {out / 'open_loop.png'} and {out / 'open_loop.json'}")
