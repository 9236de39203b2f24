"""Speed profiles, phases and the synthetic test paths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.tracker.conftest import straight_path
from tracker.paths import clothoid_path
from tracker.reference import Reference, Slot, SpeedProfile
from tracker.settings import TrackerSettings
from vehicle.params import VehicleParams


def _numeric_accel(profile: SpeedProfile) -> np.ndarray:
    t = np.linspace(0.0, profile.duration, 4001)
    _, v = profile.at(t)
    return np.diff(v) / np.diff(t)


def test_trapezoid_reaches_speed_distance_and_rest() -> None:
    p = SpeedProfile.trapezoid(40.0, 2.5, 0.3, dwell=1.0)
    t = np.linspace(0.0, p.duration, 2001)
    s, v = p.at(t)
    assert p.distance == pytest.approx(40.0)
    assert v.max() == pytest.approx(2.5)
    assert v[0] == 0.0 and v[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(s[t <= 1.0] == 0.0)  # dwell at rest
    assert np.max(np.abs(_numeric_accel(p))) <= 0.3 + 1e-9
    # Past the end the profile holds.
    assert p.at(p.duration + 5.0)[0] == pytest.approx(40.0)


def test_short_distance_gives_a_triangle() -> None:
    p = SpeedProfile.trapezoid(2.0, 3.0, 0.5)
    _, v = p.at(np.linspace(0, p.duration, 501))
    assert v.max() == pytest.approx(1.0)  # sqrt(d a)
    assert p.distance == pytest.approx(2.0)


def test_braking_early_is_continuous_and_ends_at_rest() -> None:
    p = SpeedProfile.trapezoid(30.0, 2.0, 0.4)
    b = p.braked_at(9.0, 0.4)
    s0, v0 = p.at(9.0)
    s1, v1 = b.at(9.0)
    assert (s1, v1) == pytest.approx((s0, v0))
    assert b.distance == pytest.approx(float(s0) + float(v0) ** 2 / 0.8)
    assert b.at(b.duration)[1] == pytest.approx(0.0)
    assert np.max(np.abs(_numeric_accel(b))) <= 0.4 + 1e-9


def test_phases_end_at_goal_and_stop_position() -> None:
    params = VehicleParams()
    settings = TrackerSettings(stop_margin_m=0.5)
    path = straight_path(0.0, 30.0, 90.0, 20.0)
    ref = Reference(path, Slot(depth_m=16.0), params, settings)
    x0 = np.array([0.0, 30.0, math.pi / 2, math.pi / 2, 0.0])
    fwd = ref.phase("forward", x0)
    win = fwd.window(fwd.duration, 10, 0.1)
    assert win.tractor[-1] == pytest.approx([0.0, 50.0, math.pi / 2])
    assert np.all(win.speed == 0.0)
    # Stop: the trailer's rear edge 0.5 m before the back wall, i.e. axle at -15.5 + 2.4.
    assert ref.stop_station == pytest.approx(-15.5 + params.trailer.rear_overhang_m)
    x_end = np.array([0.0, 50.0, math.pi / 2, math.pi / 2, 0.0])
    rev = ref.phase("reverse", x_end)
    w0, w1 = rev.window(0.0, 30, 0.1), rev.window(rev.duration, 30, 0.1)
    axle_start = 50.0 + params.coupling_offset_m - params.trailer_wheelbase_m
    assert w0.trailer[0, :2] == pytest.approx([0.0, axle_start])
    assert w1.trailer[-1, 1] == pytest.approx(ref.stop_station)
    assert np.all(rev.window(5.0, 30, 0.1).speed <= 0.0)
    assert np.max(np.abs(rev.window(20.0, 30, 0.1).speed)) == pytest.approx(
        params.reverse_speed_mps)
    with pytest.raises(ValueError, match="phase must be one of"):
        ref.phase("park", x0)


def test_densified_path_keeps_samples_and_tangents() -> None:
    coarse = clothoid_path(start=(-10.0, 10.0, 20.0), ds=1.0)
    fine = coarse.densified(0.05)
    assert np.max(np.diff(fine.s)) <= 0.05 + 1e-12
    x, y, _, _ = fine.at(coarse.s)
    assert x == pytest.approx(coarse.x, abs=1e-9) and y == pytest.approx(coarse.y, abs=1e-9)
    dx, dy = np.gradient(fine.x, fine.s), np.gradient(fine.y, fine.s)
    assert np.max(np.abs(np.arctan2(dy, dx) - np.angle(np.exp(1j * fine.heading)))) < 2e-3


@pytest.mark.parametrize("heading", [0.0, 10.0, 20.0, 30.0])
def test_clothoid_paths_reach_the_goal_curvature_continuous(heading: float) -> None:
    p = clothoid_path(start=(-10.0, 10.0, heading), radius_m=15.0, sharpness_per_m2=0.02)
    assert (p.x[-1], p.y[-1]) == pytest.approx((0.0, 50.0), abs=1e-3)
    assert math.degrees(p.heading[-1]) == pytest.approx(90.0, abs=1e-3)
    assert np.max(np.abs(p.curvature)) <= 1 / 15 + 1e-12
    assert np.max(np.abs(np.diff(p.curvature) / np.diff(p.s))) <= 0.02 + 1e-9
    assert p.curvature[0] == 0.0 and p.curvature[-1] == 0.0
