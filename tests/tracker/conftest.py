"""Shared fixtures: the vehicle, small paths, trackers built once per session."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tracker.nmpc import NmpcTracker
from tracker.reference import SampledPath
from tracker.settings import TrackerSettings
from vehicle.params import VehicleParams


def straight_path(x0: float, y0: float, heading_deg: float, length: float,
                  ds: float = 0.1) -> SampledPath:
    """A straight line of ``length`` metres from (x0, y0)."""
    h = math.radians(heading_deg)
    s = np.arange(0.0, length + ds / 2, ds)
    return SampledPath(s=s, x=x0 + s * math.cos(h), y=y0 + s * math.sin(h),
                       heading=np.full(s.size, h), curvature=np.zeros(s.size))


def start_state(path: SampledPath, lateral: float = 0.0) -> np.ndarray:
    """Truck at rest at the path start, lined up, ``lateral`` metres to the left."""
    h = float(path.heading[0])
    return np.array([path.x[0] - lateral * math.sin(h), path.y[0] + lateral * math.cos(h),
                     h, h, 0.0])


@pytest.fixture(scope="session")
def params() -> VehicleParams:
    return VehicleParams()


@pytest.fixture(scope="session")
def ipopt_tracker(params: VehicleParams) -> NmpcTracker:
    return NmpcTracker(params, TrackerSettings(solver="ipopt"))


@pytest.fixture(scope="session")
def rti_tracker(params: VehicleParams) -> NmpcTracker:
    return NmpcTracker(params, TrackerSettings(solver="rti"))
