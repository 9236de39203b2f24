"""The NMPC on short references: straight, curve, hitch limit, reverse instability."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.tracker.conftest import start_state, straight_path
from tracker.closed_loop import run
from tracker.nmpc import NmpcTracker
from tracker.paths import clothoid_path
from tracker.reference import Reference, Slot
from tracker.settings import TrackerSettings
from vehicle.kinematics import step_function, trailer_axle
from vehicle.params import VehicleParams
from vehicle.simulate import Plant


def _check_limits(result, params: VehicleParams, settings: TrackerSettings) -> None:
    v = result.inputs[:, 0]
    dv = np.diff(np.concatenate([[0.0], v]))
    assert np.max(np.abs(dv)) <= params.max_accel_mps2 * settings.dt_s + 1e-6
    assert np.max(np.abs(result.inputs[:, 1])) <= params.max_steer_rate_radps + 1e-9
    assert np.max(np.abs(result.state[:, 4])) <= params.max_steer_rad + 1e-9


@pytest.mark.parametrize("solver", ["ipopt", "rti"])
def test_straight_line_converges_from_an_offset(solver: str, params: VehicleParams,
                                                ipopt_tracker: NmpcTracker,
                                                rti_tracker: NmpcTracker) -> None:
    tracker = ipopt_tracker if solver == "ipopt" else rti_tracker
    path = straight_path(0.0, 0.0, 0.0, 30.0)
    ref = Reference(path, Slot(x_m=40.0, y_m=0.0, heading_deg=0.0), params, tracker.settings)
    plant = Plant(params, start_state(path, lateral=0.3))
    result = run(ref, tracker, plant, phases=("forward",), envelope=False)
    assert result.status == "not_parked"  # no reverse leg in this run
    assert result.phase_end["forward"] == len(result.t) - 1
    final = result.state[-1]
    assert abs(final[1]) < 0.01 and abs(final[2]) < math.radians(0.2)
    assert final[0] == pytest.approx(30.0, abs=0.03)
    assert result.metrics.fallbacks == 0
    assert np.all(result.inputs[:, 0] >= -1e-9)  # forward phase never reverses
    assert np.all(result.iterations >= 1) and np.all(result.solve_time_s > 0)
    _check_limits(result, params, tracker.settings)


@pytest.mark.parametrize("solver", ["ipopt", "rti"])
def test_curve_is_tracked_within_a_centimetre(solver: str, params: VehicleParams,
                                              ipopt_tracker: NmpcTracker,
                                              rti_tracker: NmpcTracker) -> None:
    tracker = ipopt_tracker if solver == "ipopt" else rti_tracker
    path = clothoid_path(start=(-10.0, 10.0, 30.0))
    ref = Reference(path, Slot(), params, tracker.settings)
    result = run(ref, tracker, Plant(params, start_state(path)), phases=("forward",),
                 envelope=False)
    m = result.metrics
    assert m.forward_max_cross_track_m < 0.01
    assert m.forward_end_position_error_m < 0.01
    assert abs(m.forward_end_heading_error_deg) < 0.05
    assert not result.fallback.any()
    if solver == "ipopt":
        assert set(result.step_status) <= {"Solve_Succeeded", "Solved_To_Acceptable_Level"}
    else:
        assert all(s.startswith("qrqp: ") for s in result.step_status)
    _check_limits(result, params, tracker.settings)


def test_hitch_limit_holds_where_the_path_would_break_it(params: VehicleParams) -> None:
    # On R = 15 m the steady hitch is about 37°; with a 20° limit the NMPC must give up
    # tracking accuracy instead.
    settings = TrackerSettings(max_hitch_deg=20.0, horizon=20)
    tracker = NmpcTracker(params, settings)
    path = clothoid_path(start=(-10.0, 10.0, 0.0))
    ref = Reference(path, Slot(), params, settings)
    result = run(ref, tracker, Plant(params, start_state(path)), phases=("forward",),
                 envelope=False)
    assert result.metrics.max_hitch_deg <= 20.0 + 0.05
    assert result.metrics.max_hitch_deg > 19.0  # the limit was active
    assert result.metrics.forward_max_cross_track_m > 0.1


def _lined_up_in_front(params: VehicleParams, lateral: float, skew_deg: float) -> np.ndarray:
    th = math.pi / 2 + math.radians(skew_deg)
    return np.array([lateral, 45.0, th, th, 0.0])


def test_reversing_is_unstable_open_loop(params: VehicleParams) -> None:
    # Wheels straight, reversing at 4 km/h: a 1.5° hitch grows (jackknife tendency).
    x0 = _lined_up_in_front(params, 0.0, 0.0)
    x0[3] -= math.radians(1.5)
    plant = Plant(params, x0)
    for _ in range(150):
        plant.step([-params.reverse_speed_mps, 0.0], 0.1)
    assert abs(math.degrees(plant.state[2] - plant.state[3])) > 4.0


@pytest.mark.parametrize("solver", ["ipopt", "rti"])
def test_reverse_stabilises_the_trailer(solver: str, params: VehicleParams,
                                        ipopt_tracker: NmpcTracker,
                                        rti_tracker: NmpcTracker) -> None:
    tracker = ipopt_tracker if solver == "ipopt" else rti_tracker
    slot = Slot(depth_m=16.0)
    path = straight_path(0.0, 30.0, 90.0, 15.0)
    ref = Reference(path, slot, params, tracker.settings)
    x0 = _lined_up_in_front(params, 0.15, 1.5)
    x0[3] -= math.radians(1.5)  # hitch 1.5°, trailer axle ~0.4 m off the line
    lat0 = abs(float(slot.lateral(trailer_axle(x0, params.lengths))))
    assert lat0 > 0.1
    result = run(ref, tracker, Plant(params, x0), phases=("reverse",))
    m = result.metrics
    assert abs(m.final_lateral_error_m) < 0.02
    assert abs(m.final_heading_error_deg) < 0.2
    assert abs(m.final_stop_error_m) < 0.05
    assert m.min_wall_clearance_m > 0.0
    assert np.all(result.inputs[:, 0] <= 1e-9)  # reverse never drives forward
    assert all(result.checks.values())


def test_iteration_cap_applies_only_iterates_that_keep_the_limits(
        params: VehicleParams) -> None:
    # a warm cap of 2 IPOPT iterations: cold steps still converge, warm ones often stop at it
    import tracker.nmpc as nmpc
    from tracker.backends import IpoptBackend

    settings = TrackerSettings(solver="ipopt", horizon=15)
    tracker = NmpcTracker(params, settings)
    tracker.backend = IpoptBackend(tracker.formulation, settings.solver_options, warm_max_iter=2)
    path = straight_path(0.0, 0.0, 0.0, 30.0)
    ref = Reference(path, Slot(x_m=40.0, y_m=0.0, heading_deg=0.0), params, settings)
    phase = ref.phase("forward", start_state(path, lateral=0.3))
    x = start_state(path, lateral=0.3)
    first = tracker.step(x, phase.window(0.0, settings.horizon, settings.dt_s), "forward", 0.0)
    assert first.success and first.status == "Solve_Succeeded" and first.iterations > 2
    F = step_function(params, settings.dt_s)
    applied, v = 0, float(first.u[0])
    plant = Plant(params, x)
    step = first
    for k in range(1, 40):
        x = plant.step(step.u, settings.dt_s)
        step = tracker.step(x, phase.window(k * settings.dt_s, settings.horizon,
                                            settings.dt_s), "forward", v)
        assert abs(step.u[0] - v) <= tracker.accel * settings.dt_s + 1e-6  # limits kept
        if step.status == nmpc.CAPPED_APPLIED:
            applied += 1  # its plan keeps the limits, independently rechecked
            assert step.success and not step.fallback and step.iterations >= 2
            xs, us = step.states, step.inputs
            assert np.max(np.abs(xs[:, 2] - xs[:, 3])) <= tracker.max_hitch
            defects = [np.max(np.abs(np.asarray(F(xs[i], us[i])).ravel() - xs[i + 1]))
                       for i in range(len(us))]
            assert max(defects) <= 0.05
        v = float(step.u[0])
    assert applied > 0
    # an iterate that breaks a limit is never applied: IPOPT continues past the cap
    class NeverFeasible(IpoptBackend):
        def capped_ok(self, w: np.ndarray, p: np.ndarray) -> bool:
            return False

    tracker.backend = NeverFeasible(tracker.formulation, settings.solver_options,
                                    warm_max_iter=2)
    longest = 0
    for k in range(40, 60):
        x = plant.step(step.u, settings.dt_s)
        step = tracker.step(x, phase.window(k * settings.dt_s, settings.horizon,
                                            settings.dt_s), "forward", float(step.u[0]))
        assert step.status == "Solve_Succeeded"
        assert step.success and not step.fallback
        longest = max(longest, step.iterations)
    assert longest > 2  # some steps did go on past the cap


@pytest.mark.parametrize("solver", ["ipopt", "rti"])
def test_model_lengths_are_parameters_not_a_rebuild(solver: str, params: VehicleParams) -> None:
    # the same built problem predicts with whatever lengths the step is given
    settings = TrackerSettings(solver=solver, horizon=10)
    tracker = NmpcTracker(params, settings)
    path = clothoid_path(start=(-10.0, 10.0, 30.0))
    ref = Reference(path, Slot(0.0, 0.0, 90.0, 3.6, 16.0), params, settings)
    x = start_state(path)
    x[3] -= 0.2  # a hitch angle: the trailer's response depends on L1
    window = ref.phase("forward", x).window(0.0, settings.horizon, settings.dt_s)
    backend = tracker.backend
    predicted = {}
    for scale in (1.0, 1.1):
        lengths = params.scaled(trailer_wheelbase=scale).lengths
        tracker.reset()
        tracker.set_model_lengths(lengths)
        sr = tracker.step(x, window, "forward", 0.0)
        assert sr.success and tracker.backend is backend
        F = step_function(params.scaled(trailer_wheelbase=scale), settings.dt_s)
        defects = [np.max(np.abs(np.asarray(F(sr.states[k], sr.inputs[k])).ravel()
                                 - sr.states[k + 1])) for k in range(settings.horizon)]
        assert max(defects) <= 1e-6
        predicted[scale] = sr.states[:, 3]
    assert np.max(np.abs(predicted[1.1] - predicted[1.0])) > 1e-4
    tracker.reset()
    assert tracker.model_lengths.tolist() == params.lengths.tolist()
    with pytest.raises(ValueError, match="lengths must be 3 finite numbers"):
        tracker.set_model_lengths([3.8, 0.3])


def test_the_step_timer_is_the_trackers_clock(params: VehicleParams,
                                              rti_tracker: NmpcTracker,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    # a benchmark on a shared machine times the steps in CPU time by setting the clock;
    # a fake clock that advances 0.25 s per reading makes every step "take" exactly 0.25 s
    readings = iter(np.arange(0.0, 1e4, 0.25))
    monkeypatch.setattr(NmpcTracker, "clock", staticmethod(lambda: float(next(readings))))
    path = straight_path(0.0, 0.0, 0.0, 5.0)
    ref = Reference(path, Slot(x_m=40.0, y_m=0.0, heading_deg=0.0), params,
                    rti_tracker.settings)
    result = run(ref, rti_tracker, Plant(params, start_state(path)), phases=("forward",),
                 envelope=False)
    steps = result.step_status != "hold"
    assert steps.sum() > 0
    np.testing.assert_array_equal(result.solve_time_s[steps], 0.25)
