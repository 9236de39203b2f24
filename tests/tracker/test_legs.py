"""Legs in the tracker: validation, the reverse leg's trailer reference, cusps, parked checks
with the true vehicle's geometry."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tests.tracker.conftest import straight_path
from tracker.closed_loop import parked_checks
from tracker.legs import Leg, leg_phase
from tracker.reference import Reference, Slot
from tracker.retarget import RetargetedLeg
from tracker.settings import TrackerSettings
from vehicle.kinematics import trailer_axle
from vehicle.params import VehicleParams


def _arc_leg(direction: str, length: float = 10.0, radius: float = 20.0) -> Leg:
    """A leg on a left circle: the tractor heading turns with s (against travel reversing)."""
    s = np.arange(0.0, length + 1e-9, 0.1)
    sign = 1.0 if direction == "forward" else -1.0
    tractor = s / radius
    # d(x, y)/ds = sign * (cos θ0, sin θ0): reversing, the axle moves against the heading.
    x = sign * radius * np.sin(tractor)
    y = sign * radius * (1 - np.cos(tractor))
    trailer = tractor - 0.2
    return Leg(direction=direction, s=s, x=x, y=y, tractor_heading=tractor,
               trailer_heading=trailer, curvature=np.full(s.size, 1.0 / radius))


def test_leg_rejects_bad_direction_and_samples() -> None:
    good = _arc_leg("forward")
    with pytest.raises(ValueError, match=r"Leg\.direction must be one of 'forward', 'reverse'"):
        Leg("sideways", good.s, good.x, good.y, good.tractor_heading, good.trailer_heading,
            good.curvature)
    with pytest.raises(ValueError, match="strictly increasing"):
        Leg("forward", good.s[::-1], good.x, good.y, good.tractor_heading,
            good.trailer_heading, good.curvature)
    with pytest.raises(ValueError, match=r"Leg\.x has 3 samples"):
        Leg("forward", good.s, good.x[:3], good.y, good.tractor_heading,
            good.trailer_heading, good.curvature)


def test_reverse_leg_window_tracks_the_planned_trailer_axle() -> None:
    params = VehicleParams()
    leg = _arc_leg("reverse")
    ref = Reference(leg.path(), Slot(), params, TrackerSettings(), legs=(leg,))
    state = np.array([leg.x[0], leg.y[0], leg.tractor_heading[0], leg.trailer_heading[0],
                      0.0])
    phase = leg_phase(ref, 0, state)
    assert phase.phase == "reverse" and phase.direction == -1
    # The dwell: it steers at rest to the leg's start curvature before moving.
    assert phase.profile.t[1] == pytest.approx(
        math.atan(params.lengths[0] / 20.0) / (0.5 * params.max_steer_rate_radps))
    win = phase.window(phase.duration / 2, 30, 0.1)
    assert np.all(win.speed <= 0.0) and np.any(win.speed < 0.0)
    planned = np.column_stack([win.tractor, win.trailer[:, 2], np.zeros(31)])
    np.testing.assert_allclose(win.trailer[:, :2], trailer_axle(planned, ref.lengths),
                               atol=1e-12)
    np.testing.assert_allclose(win.hitch, 0.2, atol=1e-9)
    np.testing.assert_allclose(win.steer, math.atan(params.lengths[0] / 20.0), atol=1e-12)
    # Its tracked points lie on the leg's samples.
    x, y = np.interp(phase.profile.distance, leg.s, leg.x), np.interp(
        phase.profile.distance, leg.s, leg.y)
    assert (phase.end["x"], phase.end["y"]) == pytest.approx((x, y))


def test_a_leg_planned_for_another_trailer_keeps_its_own_trailer_path() -> None:
    """A re-plan for an estimated (here 10 % shorter) trailer: the trailer path the tracker
    drives to is the trailer axle of the lengths the leg was planned for, not of the
    reference's nominal model (which would put it L1 − 0.9 L1 deeper into the stall)."""
    params = VehicleParams()
    L0, a, L1 = (float(v) for v in params.lengths)
    short = (L0, a, 0.9 * L1)
    leg = dataclasses.replace(_arc_leg("reverse"), lengths=short)
    ref = Reference(leg.path(), Slot(), params, TrackerSettings(), legs=(leg,))
    state = np.array([leg.x[0], leg.y[0], leg.tractor_heading[0], leg.trailer_heading[0],
                      0.0])
    phase = leg_phase(ref, 0, state)
    assert phase.lengths == short
    win = phase.window(phase.duration, 5, 0.1)
    end = np.array([[leg.x[-1], leg.y[-1], leg.tractor_heading[-1], leg.trailer_heading[-1],
                     0.0]])
    np.testing.assert_allclose(win.trailer[:, :2], np.repeat(trailer_axle(end, short), 6, 0),
                               atol=1e-9)
    assert not np.allclose(win.trailer[:, :2], trailer_axle(end, ref.lengths), atol=0.5)
    # The estimate equal to the leg's lengths leaves its reference as planned ...
    same = RetargetedLeg(phase, lambda: np.array(short)).window(phase.duration / 2, 5, 0.1)
    mid = phase.window(phase.duration / 2, 5, 0.1)
    np.testing.assert_array_equal(same.tractor, mid.tractor)
    # ... and another estimate re-shapes it about the same trailer path.
    other = RetargetedLeg(phase, lambda: np.array((L0, a, L1))).window(phase.duration / 2, 5,
                                                                        0.1)
    np.testing.assert_array_equal(other.trailer, mid.trailer)
    assert not np.allclose(other.tractor, mid.tractor)


def test_leg_rejects_bad_lengths() -> None:
    good = _arc_leg("reverse")
    with pytest.raises(ValueError, match=r"Leg\.lengths must be"):
        dataclasses.replace(good, lengths=(4.0, 0.3, -1.0))
    with pytest.raises(ValueError, match=r"Leg\.lengths must be"):
        dataclasses.replace(good, lengths=(4.0, math.nan, 10.0))


def test_reference_legs_must_end_reversing() -> None:
    leg = _arc_leg("forward")
    with pytest.raises(ValueError, match="must end with a reverse leg"):
        Reference(leg.path(), Slot(), VehicleParams(), legs=(leg,))


def test_reverse_leg_path_heading_is_the_travel_direction() -> None:
    leg = _arc_leg("reverse")
    path = leg.path()
    step = np.diff(np.column_stack([path.x, path.y]), axis=0)
    travel = np.arctan2(step[:, 1], step[:, 0])
    np.testing.assert_allclose(np.angle(np.exp(1j * (travel - path.heading[:-1]))), 0.0,
                               atol=0.01)


def test_parked_checks_place_the_trailer_with_the_true_lengths() -> None:
    params = VehicleParams()
    slot = Slot(0.0, 0.0, 90.0, 3.6, 16.0)
    ref = Reference(straight_path(0.0, 20.0, 90.0, 10.0), slot, params)
    L0, a, L1 = params.lengths
    # The model's trailer axle exactly at the stop, lined up in the slot.
    y = ref.stop_station + (L1 - a)
    final = np.array([0.0, y, math.pi / 2, math.pi / 2, 0.0])
    model = parked_checks(final, ref, math.nan, ref.settings)
    assert model["stop"] and model["lateral"] and model["heading"]
    longer = parked_checks(final, ref, math.nan, ref.settings,
                           true_lengths=(L0, a, 1.1 * L1))
    assert not longer["stop"], "a 10 % longer trailer ends 0.1 L1 deeper than the model says"
    assert longer["lateral"] and longer["heading"]


def test_for_legs_weights_reverse_legs_with_reverse_leg() -> None:
    settings = TrackerSettings()
    legs = settings.for_legs()
    assert legs.weights.reverse == settings.weights.reverse_leg
    assert legs.weights.forward == settings.weights.forward
    assert settings.weights.reverse != settings.weights.reverse_leg  # the paper's stay
    # Along the horizon the reverse leg leaves the hitch to the model; at its end it asks
    # for the planned hitch as the paper's reverse does, and holds the trailer heading
    # harder (it ends at rest in the stall, turned no more than the heading tolerance).
    leg_t, rev_t = settings.weights.reverse_leg.Q_t, settings.weights.reverse.Q_t
    assert settings.weights.reverse_leg.Q_p.hitch == 0.0
    assert leg_t.hitch == rev_t.hitch and leg_t.trailer_lateral == rev_t.trailer_lateral
    assert leg_t.trailer_heading == 10 * rev_t.trailer_heading
