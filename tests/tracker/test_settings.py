"""Settings validation: every bad value named, allowed values listed."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tests.tracker.conftest import straight_path
from tracker.nmpc import NmpcTracker
from tracker.reference import Reference, SampledPath, Slot
from tracker.settings import (
    InputWeights,
    ParkTolerances,
    StateWeights,
    TrackerSettings,
    TrackerWeights,
)
from vehicle.params import Limits, VehicleParams


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"solver": "acados"}, r"solver must be one of 'ipopt', 'rti', 'rti-c'; got 'acados'"),
    ({"qp_solver": "gurobi"}, r"qp_solver must be one of 'qrqp', 'osqp'; got 'gurobi'"),
    ({"solver": "rti-c", "qp_solver": "osqp"}, r"qp_solver must be 'qrqp' with solver 'rti-c'"),
    ({"horizon": 1}, r"horizon must be an integer >= 2"),
    ({"horizon": 3.0}, r"horizon must be an integer"),
    ({"dt_s": 0.0}, r"dt_s must be > 0"),
    ({"dt_s": float("nan")}, r"dt_s must be a finite number"),
    ({"max_consecutive_failures": 0}, r"max_consecutive_failures must be an integer >= 1"),
    ({"reference_accel_fraction": 1.5}, r"reference_accel_fraction must be in \(0, 1\]"),
    ({"max_hitch_deg": 95.0}, r"max_hitch_deg must be < 90"),
    ({"forward_speed_kmh": -1.0}, r"forward_speed_kmh must be > 0"),
    ({"straighten_max_distance_m": -1.0}, r"straighten_max_distance_m must be >= 0"),
    ({"weights": {"forward": {}}}, r"weights must be a TrackerWeights"),
    ({"solver_options": [("tol", 1)]}, r"solver_options must be a mapping"),
])
def test_bad_settings_are_named(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        TrackerSettings(**kwargs)


def test_weights_and_tolerances_validate() -> None:
    with pytest.raises(ValueError, match=r"StateWeights.lateral must be >= 0"):
        StateWeights(lateral=-1.0)
    with pytest.raises(ValueError, match=r"InputWeights.speed must be a finite number"):
        InputWeights(speed=float("inf"))
    with pytest.raises(ValueError, match=r"ParkTolerances.lateral_m must be > 0"):
        ParkTolerances(lateral_m=0.0)
    with pytest.raises(ValueError, match=r"phase must be one of 'forward', 'straighten', "
                                         r"'reverse'; got 'park'"):
        TrackerWeights().for_phase("park")


def test_settings_are_frozen_and_options_read_only() -> None:
    s = TrackerSettings(solver_options={"tol": 1e-8})
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.horizon = 10  # type: ignore[misc]
    with pytest.raises(TypeError):
        s.solver_options["tol"] = 1.0  # type: ignore[index]
    assert "solver_options" in TrackerSettings.field_names()


def test_sampled_path_and_slot_validate() -> None:
    s = np.array([0.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="strictly increasing"):
        SampledPath(s=s, x=s, y=s, heading=s, curvature=s)
    with pytest.raises(ValueError, match=r"SampledPath.x has 2 samples, s has 3"):
        SampledPath(s=np.arange(3.0), x=np.zeros(2), y=np.zeros(3), heading=np.zeros(3),
                    curvature=np.zeros(3))
    with pytest.raises(ValueError, match=r"Slot.width_m must be > 0"):
        Slot(width_m=0.0)


def test_limits_are_resolved_once_and_shared() -> None:
    params = VehicleParams()
    settings = TrackerSettings(reverse_speed_kmh=3.0, max_hitch_deg=50.0)
    limits = settings.limits(params)
    assert limits == Limits.resolve(params, reverse_speed_kmh=3.0, max_hitch_deg=50.0)
    assert limits.forward_speed_mps == params.forward_speed_mps
    assert limits.reverse_speed_mps == 3.0 / 3.6
    assert limits.accel_mps2 == params.max_accel_mps2
    assert limits.max_hitch_rad == math.radians(50.0)
    assert (limits.max_steer_rad, limits.max_steer_rate_radps) == (
        params.max_steer_rad, params.max_steer_rate_radps)
    tracker = NmpcTracker(params, dataclasses.replace(settings, horizon=5))
    ref = Reference(straight_path(0.0, 0.0, 0.0, 5.0), Slot(x_m=10.0, y_m=0.0, heading_deg=0.0),
                    params, settings, limits=tracker.limits)
    assert ref.limits is tracker.limits
    assert ref.reverse_speed == limits.reverse_speed_mps  # speed_margin 0: cruise at the limit
    assert tracker.speed_limits["reverse"] == (-limits.reverse_speed_mps, 0.0)
    assert tracker.max_hitch == limits.max_hitch_rad
    assert settings.speed_limits_mps(params) == (limits.forward_speed_mps,
                                                limits.reverse_speed_mps)
