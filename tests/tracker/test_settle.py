"""The hitch-settling shuffle: on the model it straightens the tractor and puts the trailer
back where it stood, within the steering and speed limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tracker.settings import TrackerSettings
from tracker.settle import settle_curvature, settle_inputs
from vehicle.kinematics import hitch_angle, rk4_step, trailer_axle
from vehicle.params import VehicleParams

P = VehicleParams()
DT = 0.1


def _drive(x: np.ndarray, inputs: list[np.ndarray]) -> list[np.ndarray]:
    states = [x]
    for u in inputs:
        states.append(rk4_step(states[-1], u, P.lengths, DT, substeps=8))
    return states


@pytest.mark.parametrize("hitch_deg", [-2.4, -1.6, 1.7, 2.5])
def test_the_shuffle_straightens_the_tractor_and_returns_the_trailer(hitch_deg: float) -> None:
    psi = math.radians(hitch_deg)
    theta1 = math.radians(90.0)
    x0 = np.array([0.3, -4.0, theta1 + psi, theta1, math.radians(-3.0)])
    inputs = settle_inputs(psi, float(x0[4]), 1.0, P.lengths, P.max_steer_rad,
                           0.5 * P.max_steer_rate_radps, 1.1, 0.3, DT)
    states = _drive(x0, inputs)
    end = states[-1]
    assert abs(math.degrees(float(hitch_angle(end)))) < 0.01
    assert abs(end[4]) < 1e-9  # wheels straight at the end
    axle0, axle1 = trailer_axle(x0, P.lengths), trailer_axle(end, P.lengths)
    assert float(np.hypot(*(axle1 - axle0))) < 0.01  # back where it stood
    # the trailer turns by about psi0 * d / (2 L1): a tenth of a degree here, not more
    turned = abs(math.degrees(end[3] - theta1))
    assert turned <= abs(hitch_deg) * 1.0 / P.lengths[2] * 0.75
    speeds = np.array([u[0] for u in inputs])
    rates = np.array([u[1] for u in inputs])
    assert speeds.max() <= 1.1 + 1e-12 and speeds.min() >= -1.1 - 1e-12
    assert np.all(np.abs(np.diff(np.concatenate([[0.0], speeds, [0.0]]))) <= 0.3 * DT + 1e-9)
    assert np.all(np.abs(rates) <= 0.5 * P.max_steer_rate_radps + 1e-12)
    assert np.all((speeds == 0.0) | (rates == 0.0))  # the steering moves only at rest


def test_the_steering_turns_the_tractor_back_toward_the_trailer() -> None:
    left = settle_curvature(math.radians(2.0), 1.0, P.lengths, P.max_steer_rad)
    right = settle_curvature(math.radians(-2.0), 1.0, P.lengths, P.max_steer_rad)
    assert left < 0.0 < right and math.isclose(left, -right, rel_tol=1e-6)
    # a shorter shuffle needs more steering for the same hitch
    assert abs(settle_curvature(math.radians(2.0), 0.5, P.lengths, P.max_steer_rad)) > abs(left)


def test_a_hitch_beyond_the_steering_gets_the_limit() -> None:
    limit = math.radians(5.0)
    assert settle_curvature(math.radians(20.0), 1.0, P.lengths, limit) == -limit
    assert settle_curvature(math.radians(-20.0), 1.0, P.lengths, limit) == limit


@pytest.mark.parametrize("changes, message", [
    ({"settle_hitch_deg": 2.0}, "settle_hitch_deg must be below tolerances.hitch_deg = 2.0"),
    ({"settle_hitch_deg": -1.0}, "settle_hitch_deg must be >= 0.0"),
    ({"settle_distance_m": 0.0}, "settle_distance_m must be > 0.0"),
])
def test_settle_settings_are_checked(changes: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        TrackerSettings(**changes)  # type: ignore[arg-type]
