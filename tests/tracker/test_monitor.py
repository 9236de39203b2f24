"""The safety monitor's stop candidates: the held-wheel stop and the stop that retraces the
horizon's path, each certified between samples; a step is accepted when one of them keeps
clear, and a refused step drives the certified stop."""

from __future__ import annotations

import numpy as np
import pytest

import tracker.drive
from tests.tracker.conftest import DyingBackend, start_state, straight_path
from tracker.closed_loop import run
from tracker.monitor import SafetyMonitor
from tracker.nmpc import NmpcTracker
from tracker.paths import clothoid_path
from tracker.reference import Reference, Slot
from tracker.settings import TrackerSettings
from vehicle.clearance import certify_trajectory_clearance
from vehicle.kinematics import rk4_step
from vehicle.params import VehicleParams
from vehicle.simulate import Plant
from vehicle.yard import Obstacle, Yard, box_polygon

DT, ACCEL, V = 0.1, 0.5, 2.0


def _roll(params: VehicleParams, x0: np.ndarray, inputs: np.ndarray) -> np.ndarray:
    out = [x0]
    for u in inputs:
        out.append(np.asarray(rk4_step(out[-1], u, params.lengths, DT), dtype=float).ravel())
    return np.array(out)


def _certified(params: VehicleParams, yard: Yard, x0: np.ndarray, inputs: np.ndarray) -> float:
    states = _roll(params, x0, inputs)
    return certify_trajectory_clearance(states, np.abs(inputs[:, 0]), DT, params, yard).min_m


def _unwinding(params: VehicleParams, steer: float, n: int = 30) -> np.ndarray:
    """A plan at V that unwinds the steering from ``steer`` to straight at the rate limit."""
    rate, plan, d = params.max_steer_rate_radps, [], steer
    for _ in range(n):
        r = max(-rate, -d / DT)
        plan.append([V, r])
        d += r * DT
    return np.array(plan)


def _held(plan: np.ndarray) -> np.ndarray:
    """The first input, then braking at ACCEL to rest with the wheels held."""
    steps, v = [plan[0]], float(plan[0, 0])
    while v > 1e-9:
        v = max(0.0, v - ACCEL * DT)
        steps.append(np.array([v, 0.0]))
    return np.array(steps)


def test_a_swing_the_held_wheels_would_not_survive_is_accepted_on_its_retraced_path(
        params: VehicleParams) -> None:
    # Mid-swing, steering left and unwinding: held wheels go on turning left into the post;
    # the horizon straightens out, and so does the stop that retraces it.
    x0 = np.array([0.0, 0.0, 0.0, 0.0, 0.4])
    plan = _unwinding(params, 0.4)
    yard = Yard(obstacles=(Obstacle("post", box_polygon(8.0, 4.0, 0.0, 0.6, 0.6)),))
    assert _certified(params, yard, x0, _held(plan)) < 0.0  # the old stop would touch
    assert _certified(params, yard, x0, plan) > 0.5
    monitor = SafetyMonitor(params, yard, ACCEL, DT)
    assert monitor.check(x0, plan, params.lengths) is None
    assert monitor.stop_candidate == "retrace"
    stop = np.vstack([plan[:1], monitor.stop])
    assert np.abs(monitor.stop[:, 1]).max() > 0.1  # it steers (unwinds) as the horizon does
    # Independently: the stop keeps clear, brakes at the limit to rest within the
    # steering limits, and ends on the horizon's path (straight, heading as the horizon's).
    assert _certified(params, yard, x0, stop) >= 0.0
    assert np.all(np.abs(np.diff(stop[:, 0])) <= ACCEL * DT + 1e-12) and stop[-1, 0] == 0.0
    assert np.all(np.abs(stop[:, 1]) <= params.max_steer_rate_radps + 1e-12)
    end, horizon = _roll(params, x0, stop)[-1], _roll(params, x0, plan)
    assert abs(end[4]) < 1e-9
    nearest = int(np.argmin(np.hypot(horizon[:, 0] - end[0], horizon[:, 1] - end[1])))
    assert abs(end[2] - horizon[nearest, 2]) < 2e-3
    assert np.hypot(*(end[:2] - horizon[nearest, :2])) < DT * V


def test_a_stop_no_candidate_can_make_is_refused_and_names_the_obstacle(
        params: VehicleParams) -> None:
    # A short plan (1 s) keeps clear of a post beyond its end, but no stop from 2 m/s ends
    # before the post: both candidates run into it.
    x0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    plan = np.tile([V, 0.0], (10, 1))
    front = params.tractor.length_m - params.tractor.rear_overhang_m
    yard = Yard(obstacles=(Obstacle("post", box_polygon(front + 3.6, 0.0, 0.0, 0.6, 0.6)),))
    assert _certified(params, yard, x0, plan) > 1.0
    monitor = SafetyMonitor(params, yard, ACCEL, DT)
    verdict = monitor.check(x0, plan, params.lengths)
    assert verdict is not None and verdict.motion == "stop"
    assert verdict.candidate in ("retrace", "held")
    assert verdict.report.min_m < 0.0 and verdict.report.obstacle == "post"
    assert "post" in verdict.reason(3.0) and "stop" in verdict.reason(3.0)
    # The horizon touching is refused as such.
    long_plan = np.tile([V, 0.0], (30, 1))
    verdict = monitor.check(x0, long_plan, params.lengths)
    assert verdict is not None and verdict.motion == "horizon"


@pytest.fixture
def certified(monkeypatch: pytest.MonkeyPatch) -> list[np.ndarray]:
    """The stop each accepted step of the runs' monitors certified, in order."""
    stops: list[np.ndarray] = []

    class Recording(SafetyMonitor):
        def check(self, *args, **kwargs):  # type: ignore[no-untyped-def]
            verdict = super().check(*args, **kwargs)
            if verdict is None:
                stops.append(self.stop.copy())
            return verdict

    monkeypatch.setattr(tracker.drive, "SafetyMonitor", Recording)
    return stops


@pytest.mark.parametrize("lag", [0.0, 0.3])
def test_a_refused_step_drives_the_stop_certified_the_step_before_and_never_touches(
        params: VehicleParams, certified: list[np.ndarray], lag: float) -> None:
    # The NMPC keeps no distance (no lines) from a post on the approach: the monitor stops it.
    settings = TrackerSettings(solver="rti", straighten_max_distance_m=6.0, clearance_pieces=0)
    path = straight_path(0.3, 20.0, 92.0, 12.0)
    post = Obstacle("post", box_polygon(1.3, 28.5, 0.0, 0.6, 0.6))
    ref = Reference(path, Slot(0.0, 0.0, 90.0, 3.6, 6.0), params, settings,
                    yard=Yard(obstacles=(post,)))
    result = run(ref, NmpcTracker(params, settings),
                 Plant(params, start_state(path), steer_lag_s=lag))
    assert result.status == "stopped_for_clearance" and "post" in result.reason
    assert result.clearance is not None and not result.clearance.contact
    assert result.clearance.min_m >= 0.0
    braking = np.flatnonzero(result.phase == "braking")
    assert braking.size > 0 and braking[-1] == len(result.phase) - 1
    driven, stop = result.inputs[braking[0]:], certified[-1]
    # The certified stop's inputs, steering included, until the truck is at rest.
    n = min(len(driven), len(stop))
    assert n >= 2
    np.testing.assert_allclose(driven[:n], stop[:n], atol=1e-9)
    assert abs(result.inputs[-1, 0]) <= settings.standstill_mps


def test_stopping_for_clearance_drives_the_certified_stop_with_its_steering(
        params: VehicleParams) -> None:
    settings = TrackerSettings(solver="rti", clearance_pieces=0)
    path = straight_path(0.0, 0.0, 0.0, 30.0)
    post = Obstacle("post", box_polygon(15.0, 20.0, 0.0, 0.6, 0.6))
    ref = Reference(path, Slot(40.0, 0.0, 0.0, 3.6, 16.0), params, settings,
                    yard=Yard(obstacles=(post,)))
    d = tracker.drive.Drive(ref, NmpcTracker(params, settings), Plant(params, start_state(path)))
    assert d.monitor is not None
    for v in (0.05, 0.1, 0.15):
        d.apply(np.array([v, 0.0]), "forward", None)
    # A certified stop that steers while it brakes (as a retraced one does mid-swing).
    stop = np.array([[0.1, 0.2], [0.05, -0.3], [0.0, 0.1]])
    d.monitor.stop = stop
    before = len(d.rec.inputs)
    d.stop_for_clearance()
    np.testing.assert_allclose(np.array(d.rec.inputs[before:before + 3]), stop, atol=1e-12)
    assert abs(d.v_prev) <= settings.standstill_mps


def test_finer_samples_of_the_same_motion_accept_a_close_pass_the_step_samples_refuse(
        params: VehicleParams) -> None:
    # Straight past a post 0.06 m beside the wider body's left side: clear everywhere, but
    # the between-sample allowance at the control step (half of 0.2 m of travel) exceeds
    # the gap.
    x0 = np.zeros(5)
    plan = np.tile([V, 0.0], (30, 1))
    half = max(params.tractor.width_m, params.trailer.width_m) / 2
    post = Obstacle("post", box_polygon(6.0, half + 0.06 + 0.3, 0.0, 0.6, 0.6))
    yard = Yard(obstacles=(post,))
    states = _roll(params, x0, plan)
    sampled = certify_trajectory_clearance(states, np.abs(plan[:, 0]), DT, params, yard)
    assert 0.05 < sampled.sampled_min_m <= 0.06 + 1e-9 and sampled.min_m < 0.0
    coarse = SafetyMonitor(params, yard, ACCEL, DT, substeps=1)
    verdict = coarse.check(x0, plan, params.lengths)
    assert verdict is not None and verdict.motion == "horizon"
    fine = SafetyMonitor(params, yard, ACCEL, DT)
    assert fine.substeps == 4 and fine.check(x0, plan, params.lengths) is None
    with pytest.raises(ValueError, match="substeps"):
        SafetyMonitor(params, yard, ACCEL, DT, substeps=0)


def test_a_motion_inside_the_margin_is_refused(params: VehicleParams) -> None:
    # A straight pass beside a post: accepted while the certified distance is above the
    # monitor's margin, refused (naming the post) once the margin asks for more than it keeps
    # (one sample a step, as _certified certifies).
    x0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    plan = np.tile([V, 0.0], (30, 1))
    half = max(params.tractor.width_m, params.trailer.width_m) / 2
    yard = Yard(obstacles=(Obstacle("post", box_polygon(8.0, half + 0.4, 0.0, 0.6, 0.6)),))
    kept = min(_certified(params, yard, x0, plan), _certified(params, yard, x0, _held(plan)))
    assert 0.0 < kept < 0.2
    assert SafetyMonitor(params, yard, ACCEL, DT, substeps=1, margin_m=kept - 0.02).check(
        x0, plan, params.lengths) is None
    verdict = SafetyMonitor(params, yard, ACCEL, DT, substeps=1, margin_m=kept + 0.02).check(
        x0, plan, params.lengths)
    assert verdict is not None and verdict.report.obstacle == "post"


def test_after_too_many_solver_failures_the_truck_drives_the_stop_certified_last(
        params: VehicleParams, certified: list[np.ndarray],
        monkeypatch: pytest.MonkeyPatch) -> None:
    settings = TrackerSettings(solver="rti", clearance_pieces=0)
    path = clothoid_path(start=(-10.0, 10.0, 30.0))  # the solver dies in the first turn
    post = Obstacle("post", box_polygon(30.0, 0.0, 0.0, 0.6, 0.6))  # far aside: never refused
    ref = Reference(path, Slot(0.0, 0.0, 90.0, 3.6, 16.0), params, settings,
                    yard=Yard(obstacles=(post,)))
    nmpc = NmpcTracker(params, settings)
    # failing from the 30th solve on: at speed, in the first turn
    monkeypatch.setattr(nmpc, "backend", DyingBackend(nmpc, after=30))
    result = run(ref, nmpc, Plant(params, start_state(path)))
    assert result.status == "stopped_after_failures"
    braking = np.flatnonzero(result.phase == "braking")
    assert braking.size > 0 and braking[-1] == len(result.phase) - 1
    driven, stop = result.inputs[braking[0]:], certified[-1]
    # The stop the last accepted step certified (it steers on round the turn), not a
    # held-wheel brake of its own.
    n = min(len(driven), len(stop))
    assert n >= 2 and np.abs(stop[1:n, 1]).max() > 1e-3
    np.testing.assert_allclose(driven[:n], stop[:n], atol=1e-9)
    assert abs(result.inputs[-1, 0]) <= settings.standstill_mps
