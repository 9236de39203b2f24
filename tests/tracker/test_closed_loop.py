"""The whole manoeuvre, failures injected, determinism, status handling."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from tests.tracker.conftest import DyingBackend, start_state, straight_path
from tracker.backends import BackendResult
from tracker.closed_loop import TrackingError, run
from tracker.nmpc import NmpcTracker
from tracker.paths import clothoid_path
from tracker.reference import Reference, Slot
from tracker.settings import TrackerSettings
from vehicle.params import VehicleParams
from vehicle.simulate import Mismatch, Noise, Plant


def _assert_stops_between_phases(result: Any, params: VehicleParams) -> None:
    for name in ("forward", "straighten"):
        i = result.phase_end[name]
        assert abs(result.inputs[i - 1, 0]) <= 0.01  # at rest when the phase ends
    dv = np.diff(np.concatenate([[0.0], result.inputs[:, 0]]))
    assert np.max(np.abs(dv)) <= params.max_accel_mps2 * 0.1 + 1e-6


def _assert_speed_limits(result: Any, params: VehicleParams, settings: TrackerSettings,
                         cruises: bool = False) -> None:
    """The configured speeds are limits the truck keeps, in both directions (no margin);
    ``cruises``: the legs are long enough to reach them, so it drove close to them."""
    fwd, rev = settings.speed_limits_mps(params)
    v, phase = result.inputs[:, 0], result.phase
    ahead = np.isin(phase, ("forward", "straighten"))
    assert np.all(v[ahead] <= fwd) and np.all(v[ahead] >= 0.0)
    assert np.all(v[phase == "reverse"] >= -rev) and np.all(v[phase == "reverse"] <= 0.0)
    if cruises:
        assert np.max(v) > 0.9 * fwd and np.min(v) < -0.9 * rev


def test_paper_scenario_is_parked_with_ipopt(params: VehicleParams,
                                            ipopt_tracker: NmpcTracker) -> None:
    # Start heading 30°, the shortest of the paper's cases; slot entrance (0, 0) facing +y.
    path = clothoid_path(start=(-10.0, 10.0, 30.0))
    ref = Reference(path, Slot(0.0, 0.0, 90.0, 3.6, 16.0), params, ipopt_tracker.settings)
    result = run(ref, ipopt_tracker, Plant(params, start_state(path)))
    result.raise_for_status()
    assert result.success and result.parked and result.status == "parked"
    assert list(result.phase_end) == ["forward", "straighten", "reverse"]
    assert list(dict.fromkeys(result.phase)) == ["forward", "straighten", "reverse"]
    m = result.metrics
    # The targets.
    assert m.forward_max_cross_track_m <= 0.10
    assert m.forward_end_position_error_m <= 0.05
    assert abs(m.forward_end_heading_error_deg) <= 0.2
    assert abs(m.final_lateral_error_m) <= 0.05
    assert abs(m.final_heading_error_deg) <= 0.3
    assert abs(m.final_stop_error_m) <= 0.05
    assert m.max_hitch_deg < params.max_hitch_deg
    assert m.min_wall_clearance_m > 0.0
    assert m.fallbacks == 0
    _assert_stops_between_phases(result, params)
    _assert_speed_limits(result, params, ipopt_tracker.settings, cruises=True)
    # Per-step records line up.
    n = len(result.t) - 1
    assert result.state.shape == (n + 1, 5) and result.inputs.shape == (n, 2)
    assert result.step_status.shape == result.iterations.shape == result.solve_time_s.shape
    assert result.envelope is not None and result.envelope.area > 0


def test_short_manoeuvre_is_parked_with_rti(params: VehicleParams,
                                            rti_tracker: NmpcTracker) -> None:
    # A straight 12 m approach, slightly skewed, and a shallow slot keep this quick.
    slot = Slot(0.0, 0.0, 90.0, 3.6, 6.0)
    path = straight_path(0.3, 20.0, 92.0, 12.0)
    settings = TrackerSettings(solver="rti", straighten_max_distance_m=6.0)
    ref = Reference(path, slot, params, settings)
    result = run(ref, rti_tracker, Plant(params, start_state(path)))
    assert result.status == "parked", result.reason
    m = result.metrics
    assert abs(m.final_lateral_error_m) <= 0.05 and abs(m.final_heading_error_deg) <= 0.3
    assert abs(m.final_stop_error_m) <= 0.05
    assert np.all(result.iterations[1:] >= 1)
    _assert_speed_limits(result, params, settings)


def test_speed_limits_hold_with_mismatch_and_noise(params: VehicleParams) -> None:
    # a longer trailer and sensor noise: the controller lags and wants to catch up
    slot = Slot(0.0, 0.0, 90.0, 3.6, 6.0)
    path = straight_path(0.3, 20.0, 92.0, 12.0)
    settings = TrackerSettings(solver="rti", straighten_max_distance_m=6.0,
                               forward_speed_kmh=8.0, reverse_speed_kmh=3.0,
                               estimate_trailer_length=False)
    tracker = NmpcTracker(params, settings)
    ref = Reference(path, slot, params, settings)
    plant = Plant(params, start_state(path), Mismatch(trailer_wheelbase_scale=1.1),
                  Noise(position_m=0.02, heading_deg=0.2), seed=3)
    result = run(ref, tracker, plant, envelope=False)
    # The run completes; the parked checks judge the true (10 % longer) trailer, which the
    # controller's model stops 0.1·L1 deep of the stop position: only `stop` may fail.
    assert result.status in ("parked", "not_parked"), result.reason
    assert {k for k, ok in result.checks.items() if not ok} <= {"stop"}
    assert abs(result.metrics.final_stop_error_m + 0.1 * params.trailer_wheelbase_m) < 0.1
    _assert_speed_limits(result, params, settings)


def _forward_only(params: VehicleParams, tracker: NmpcTracker, **plant_kw: Any) -> Any:
    path = straight_path(0.0, 0.0, 0.0, 12.0)
    ref = Reference(path, Slot(x_m=30.0, y_m=0.0, heading_deg=0.0), params, tracker.settings)
    return run(ref, tracker, Plant(params, start_state(path, 0.1), **plant_kw),
               phases=("forward",), envelope=False)


def test_injected_failures_fall_back_and_are_counted(params: VehicleParams,
                                                     ipopt_tracker: NmpcTracker,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    real = ipopt_tracker.backend
    calls = {"n": 0}
    fail_at = {20, 21, 22, 40}

    class Flaky:
        def solve(self, *args: Any) -> BackendResult:
            calls["n"] += 1
            if calls["n"] in fail_at:
                raise RuntimeError("injected")
            return real.solve(*args)

        def reset(self) -> None:
            real.reset()

    monkeypatch.setattr(ipopt_tracker, "backend", Flaky())
    result = _forward_only(params, ipopt_tracker)
    assert result.metrics.fallbacks == 4
    failed = np.flatnonzero(result.fallback)
    assert failed.tolist() == [19, 20, 21, 39]
    assert all(s == "exception: injected" for s in result.step_status[failed])
    # The fallback applied the previous plan's next inputs: the truck kept moving smoothly.
    assert np.all(np.abs(np.diff(result.inputs[15:45, 0])) <= 0.05 + 1e-9)
    assert abs(result.state[-1, 1]) < 0.02  # and still tracked the line


def test_too_many_failures_stop_the_truck(params: VehicleParams, ipopt_tracker: NmpcTracker,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    # failing from the 30th solve on: at speed by then
    monkeypatch.setattr(ipopt_tracker, "backend", DyingBackend(ipopt_tracker, after=30))
    result = _forward_only(params, ipopt_tracker)
    assert result.status == "stopped_after_failures"
    assert not result.success and not result.parked
    assert "5 consecutive solver failures" in result.reason
    assert "Infeasible_Problem_Detected" in result.reason
    assert result.phase[-1] == "braking"
    assert abs(result.inputs[-1, 0]) <= 0.01  # brought to rest
    assert result.metrics.fallbacks == 4  # the fifth failure triggers the stop
    with pytest.raises(TrackingError, match=r"tracking stopped_after_failures: 5 consecutive"):
        result.raise_for_status()


def test_timeout_has_a_clear_status(params: VehicleParams) -> None:
    tracker = NmpcTracker(params, TrackerSettings(horizon=10, max_time_s=2.0))
    result = _forward_only(params, tracker)
    assert result.status == "timeout"
    assert "max_time_s=2.0" in result.reason
    assert result.t[-1] == pytest.approx(2.0)


def test_noise_is_seeded_and_runs_are_deterministic(params: VehicleParams,
                                                    ipopt_tracker: NmpcTracker) -> None:
    noise = Noise(position_m=0.02, heading_deg=0.2)
    a = _forward_only(params, ipopt_tracker, noise=noise, seed=3)
    b = _forward_only(params, ipopt_tracker, noise=noise, seed=3)
    c = _forward_only(params, ipopt_tracker, noise=noise, seed=4)
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.measured, b.measured)
    assert not np.array_equal(a.measured, c.measured)
    # The controller saw the noise, the truth stayed close to the line.
    assert np.max(np.abs(a.measured[:, 1] - a.state[:, 1])) > 0.02
    assert a.metrics.forward_max_cross_track_m < 0.12


def test_bad_phase_names_are_rejected(params: VehicleParams,
                                      ipopt_tracker: NmpcTracker) -> None:
    path = straight_path(0.0, 0.0, 0.0, 5.0)
    ref = Reference(path, Slot(), params)
    with pytest.raises(ValueError, match=r"phases must be drawn from 'forward'"):
        run(ref, ipopt_tracker, Plant(params, start_state(path)), phases=("park",))
    assert math.isfinite(ref.stop_station)


def test_a_reference_and_controller_with_different_limits_are_refused(
        params: VehicleParams, rti_tracker: NmpcTracker) -> None:
    path = straight_path(0.0, 0.0, 0.0, 10.0)
    slower = TrackerSettings(solver="rti", forward_speed_kmh=5.0)
    reference = Reference(path, Slot(9.0, 0.0, 0.0, 3.6, 6.0), params, slower)
    with pytest.raises(ValueError, match=r"reference keeps .* but the controller"):
        run(reference, rti_tracker, Plant(params, start_state(path)), phases=("forward",))


def test_a_reference_for_another_vehicle_is_refused(rti_tracker: NmpcTracker) -> None:
    path = straight_path(0.0, 0.0, 0.0, 10.0)
    longer = VehicleParams().scaled(trailer_wheelbase=1.1)
    reference = Reference(path, Slot(9.0, 0.0, 0.0, 3.6, 6.0), longer,
                          limits=rti_tracker.limits)
    with pytest.raises(ValueError, match="vehicle lengths"):
        run(reference, rti_tracker, Plant(longer, start_state(path)), phases=("forward",))
