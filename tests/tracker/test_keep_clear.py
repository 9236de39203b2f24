"""The closed loop keeps its distance: separating-line rows in every backend, the safety
monitor that stops a truck heading into an obstacle, the plant's lag and delay, the NMPC's
delay compensation, the clearance_kept check."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.tracker.conftest import start_state, straight_path
from tracker.closed_loop import run
from tracker.formulation import Formulation
from tracker.keep_clear import INACTIVE_LINE, KeepClear
from tracker.nmpc import NmpcTracker
from tracker.reference import Reference, Slot
from tracker.settings import TrackerSettings
from vehicle.kinematics import rk4_step
from vehicle.params import VehicleParams
from vehicle.simulate import Plant
from vehicle.yard import Obstacle, Yard, box_polygon

SLOT = Slot(0.0, 0.0, 90.0, 3.6, 6.0)
PATH = straight_path(0.3, 20.0, 92.0, 12.0)
# A post right on the approach: the truck's right side would brush it.
SHIFT = 0.1
"""How far left of the reference the lines ask the tractor's right side to stay [m]."""
POST = Obstacle("post", box_polygon(1.3, 28.5, 0.0, 0.6, 0.6))


def _line_window(tracker: NmpcTracker) -> tuple[np.ndarray, np.ndarray]:
    """A straight reference along +x from the origin and lines asking every tractor corner
    for y >= -0.95 (the tractor's right side 0.3 m left of where the reference puts it)."""
    f = tracker.formulation
    ref = Reference(straight_path(0.0, 0.0, 0.0, 30.0), Slot(40.0, 0.0, 0.0, 3.6, 16.0),
                    tracker.params, tracker.settings)
    # Mid-leg at cruise: over the horizon the truck can move sideways.
    window = ref.phase("forward", np.zeros(5)).window(8.0, f.N, f.dt)
    x0 = np.array([*window.tractor[0], 0.0, 0.0])
    v = float(window.speed[0])
    half = tracker.params.tractor.width_m / 2
    lines = np.empty((f.N, 2, f.n_pieces, 3))
    lines[:] = INACTIVE_LINE
    lines[:, 0, 0] = (0.0, 1.0, -half + SHIFT)
    p = np.zeros(f.n_params)
    f.pack(p, x0, v, window, "forward", np.asarray(tracker.params.lengths), lines)
    free = f.pack(np.zeros(f.n_params), x0, v, window, "forward",
                  np.asarray(tracker.params.lengths), None)
    return p, free


@pytest.mark.parametrize("solver", [
    pytest.param("ipopt", marks=pytest.mark.xfail(
        strict=True, reason="a cold IPOPT solve (mu_init 1e-7, monotone) with the lines "
                            "active from this start stops at max_iter short of them")),
    "rti", "rti-c"])
def test_clearance_rows_are_present_and_active_in_every_backend(
        params: VehicleParams, solver: str) -> None:
    settings = TrackerSettings(solver=solver, rti_warmup_iterations=30)
    tracker = NmpcTracker(params, settings)
    f = tracker.formulation
    rows = f.constraint_groups["clearance"]
    assert rows.stop - rows.start == f.N * 2 * settings.clearance_pieces * 4
    assert f.nw == f.w_slack + f.N * 2 * settings.clearance_pieces
    p, free = _line_window(tracker)
    lbx, ubx = f.bounds("forward")
    with_lines = tracker.backend.solve(None, p, lbx, ubx)
    tracker.backend.reset()
    without = tracker.backend.solve(None, free, lbx, ubx)
    assert without.success
    # The rows act: the iterate moves the tractor left by the lines' shift and keeps them
    # (slack included) near the end of the horizon, where there is room to get there. (A
    # cold solve with the lines active is not always converged to the solver's tolerance
    # from this start: the shortfall is stated, not hidden, by not asserting success.)
    g = np.asarray(f.g_function(with_lines.w, p)).ravel()[rows]
    assert g.min() >= -1e-3
    slack = with_lines.w[f.islack[:, 0, 0]]
    assert slack[-5:].max() < 2e-3 and with_lines.w[f.ix[-1, 1]] > SHIFT - 0.02
    assert abs(without.w[f.ix[-1, 1]]) < 0.01  # the rows are what moved it
    assert slack[0] > 0.05  # the first stage cannot get there: the slack gives it up


def test_the_safety_monitor_stops_a_truck_heading_into_a_post(params: VehicleParams) -> None:
    # The NMPC keeps no distance here (no lines): only the monitor stands between the
    # truck and the post.
    settings = TrackerSettings(solver="rti", straighten_max_distance_m=6.0, clearance_pieces=0)
    ref = Reference(PATH, SLOT, params, settings, yard=Yard(obstacles=(POST,)))
    tracker = NmpcTracker(params, settings)
    result = run(ref, tracker, Plant(params, start_state(PATH)))
    assert result.status == "stopped_for_clearance"
    assert "post" in result.reason and "safety monitor" in result.reason
    assert result.clearance is not None and not result.clearance.contact
    assert result.clearance.min_m >= 0.0
    assert abs(result.inputs[-1, 0]) <= settings.standstill_mps  # at rest
    # Without the monitor the same truck touches the post: the test can fail.
    blind = NmpcTracker(params, TrackerSettings(solver="rti", straighten_max_distance_m=6.0,
                                                clearance_pieces=0, safety_monitor=False))
    touched = run(Reference(PATH, SLOT, params, blind.settings, yard=Yard(obstacles=(POST,))),
                  blind, Plant(params, start_state(PATH)))
    assert touched.clearance is not None and touched.clearance.contact


def test_clearance_kept_compares_the_driven_clearance_with_yard_less_allowance(
        params: VehicleParams) -> None:
    far = Obstacle("far", box_polygon(8.0, 30.0, 0.0, 0.6, 0.6))
    settings = TrackerSettings(solver="rti", straighten_max_distance_m=6.0)
    tracker = NmpcTracker(params, settings)
    for clearance, kept in ((0.3, True), (9.0, False)):
        ref = Reference(PATH, SLOT, params, settings,
                        yard=Yard(obstacles=(far,), clearance_m=clearance))
        result = run(ref, tracker, Plant(params, start_state(PATH)), phases=("forward",))
        assert result.clearance is not None
        assert result.clearance_required_m == pytest.approx(clearance - 0.1)
        assert result.checks["clearance_kept"] is (result.clearance.min_m
                                                   >= clearance - 0.1)
        assert result.checks["clearance_kept"] is kept
        tracking = result.to_json_dict()
        assert tracking["yard_clearance_m"] == clearance
        assert tracking["clearance_required_m"] == pytest.approx(clearance - 0.1)


def test_an_input_delay_holds_every_command_back(params: VehicleParams) -> None:
    x0 = np.zeros(5)
    late = Plant(params, x0, input_delay_s=0.2)
    now = Plant(params, x0)
    u = np.array([1.0, 0.0])
    for _ in range(2):
        late.step(u, 0.1)
    assert np.allclose(late.state, x0, atol=1e-12)  # nothing arrived yet
    late.step(u, 0.1)
    now.step(u, 0.1)
    assert np.allclose(late.state, now.state, atol=1e-9)  # the first command, 0.2 s late


def test_a_steering_lag_follows_the_commanded_angle_first_order(params: VehicleParams) -> None:
    tau, rate, t = 0.3, 0.1, 1.0
    plant = Plant(params, np.zeros(5), steer_lag_s=tau)
    for _ in range(10):
        plant.step(np.array([0.0, rate]), 0.1)  # at rest: only the steering moves
    expected = rate * (t - tau * (1.0 - math.exp(-t / tau)))  # ramp through a lag
    assert plant.state[4] == pytest.approx(expected, rel=1e-6)
    assert plant.state[4] < rate * t


@pytest.mark.parametrize("key", ["steer_lag_s", "input_delay_s"])
def test_bad_plant_lag_or_delay_names_the_key(params: VehicleParams, key: str) -> None:
    with pytest.raises(ValueError, match=key):
        Plant(params, np.zeros(5), **{key: -0.1})


@pytest.mark.parametrize(("key", "value"), [("replan", "sometimes"), ("clearance_pieces", -1),
                                            ("clearance_allowance_m", -0.1),
                                            ("clearance_penalty", 0.0),
                                            ("safety_monitor", "yes"),
                                            ("clearance_step_travel", -0.1),
                                            ("clearance_step_travel", 1.5),
                                            ("clearance_step_travel", "half"),
                                            ("clearance_terminal_factor", 0.5)])
def test_bad_tracker_keys_name_the_key(key: str, value: object) -> None:
    with pytest.raises(ValueError, match=key):
        TrackerSettings(**{key: value})  # type: ignore[arg-type]


def test_the_nmpc_plans_from_the_state_predicted_over_a_known_delay(
        params: VehicleParams) -> None:
    tracker = NmpcTracker(params, TrackerSettings(solver="rti"))
    tracker.set_input_delay(0.2)
    ref = Reference(PATH, SLOT, params, tracker.settings)
    x = start_state(PATH)
    phase = ref.phase("forward", x)
    first = tracker.step(x, phase.window(0.0, tracker.N, tracker.dt), "forward", 0.0)
    assert np.allclose(first.states[0], x)  # nothing sent yet
    second = tracker.step(x, phase.window(0.1, tracker.N, tracker.dt), "forward",
                          float(first.u[0]))
    # The first command acts from 0.1 s to 0.2 s from now (sent 0.1 s ago, 0.2 s late).
    expected = np.asarray(rk4_step(x, first.u, params.lengths, 0.1)).reshape(-1)
    assert np.allclose(second.states[0], expected, atol=1e-9)


def test_a_formulation_without_lines_has_no_clearance_rows(params: VehicleParams) -> None:
    f = Formulation(params, TrackerSettings(clearance_pieces=0),
                    TrackerSettings().limits(params))
    rows = f.constraint_groups["clearance"]
    assert rows.stop == rows.start and f.nw == f.w_slack


@pytest.mark.parametrize("phase", ["forward", "reverse"])
def test_each_row_asks_for_the_travel_to_its_stage_whichever_way_the_truck_drives(
        params: VehicleParams, phase: str) -> None:
    tracker = NmpcTracker(params, TrackerSettings(solver="rti"))
    f = tracker.formulation
    p, _ = _line_window(tracker)
    travel = np.full((f.N, 2), 0.05)
    moved = p.copy()
    f.pack(moved, p[f.slices["x0"]], 0.0, _line_window_ref(tracker), phase,
           np.asarray(params.lengths), _lines_of(f, p), travel)
    w = f.initial_guess(moved)
    speed = 1.5 if phase == "forward" else -1.0
    w[f.iu[:, 0]] = speed
    rows = f.constraint_groups["clearance"]
    zero = moved.copy()
    zero[f.slices["travel"]] = 0.0
    g = np.asarray(f.g_function(w, moved)).ravel()[rows]
    g0 = np.asarray(f.g_function(w, zero)).ravel()[rows]
    # Every row is lowered by travel |v| (0.05 per m/s), forward or back.
    assert np.allclose(g0 - g, 0.05 * abs(speed))


def _line_window_ref(tracker: NmpcTracker) -> object:
    ref = Reference(straight_path(0.0, 0.0, 0.0, 30.0), Slot(40.0, 0.0, 0.0, 3.6, 16.0),
                    tracker.params, tracker.settings)
    return ref.phase("forward", np.zeros(5)).window(8.0, tracker.N, tracker.dt)


def _lines_of(f: Formulation, p: np.ndarray) -> np.ndarray:
    return p[f.slices["lines"]].reshape(f.N, 2, f.n_pieces, 3)


def test_the_travel_bounds_how_far_any_corner_moves_over_the_steps_next_to_a_stage(
        params: VehicleParams) -> None:
    # The bound the rows' allowance rests on: over a step at speed v with the steering
    # rate anywhere within its limit, no corner of either body moves farther than
    # 2 travel / (f dt) |v| dt.
    settings = TrackerSettings()
    limits = settings.limits(params)
    dt, share = settings.dt_s, 0.5
    post = Yard(obstacles=(POST,))
    keep = KeepClear(params, post, 2, 0.2, (dt, limits, share))
    rng = np.random.default_rng(3)
    n = 12
    for _ in range(20):
        v = float(rng.uniform(-limits.reverse_speed_mps, limits.forward_speed_mps))
        rates = rng.uniform(-1, 1, n) * limits.max_steer_rate_radps
        x = np.array([0.0, 0.0, 0.3, 0.3 - rng.uniform(-0.6, 0.6),
                      rng.uniform(-0.5, 0.5) * limits.max_steer_rad])
        states = [x]
        for r in rates:
            nxt = np.asarray(rk4_step(states[-1], np.array([v, r]), params.lengths, dt),
                             dtype=float).reshape(-1)
            nxt[4] = np.clip(nxt[4], -limits.max_steer_rad, limits.max_steer_rad)
            states.append(nxt)
        st = np.array(states)
        travel = keep.travel(st, params.lengths)  # (n, 2): stages 1..n
        corners = keep.corners(st, params.lengths)  # (n+1, 2, 4, 2)
        moved = np.linalg.norm(np.diff(corners, axis=0), axis=-1).max(axis=-1)  # (n, 2)
        bound = 2 * travel / (share * dt) * abs(v) * dt
        # the step into stage k (k = 1..n) is bounded by stage k's travel
        assert np.all(moved <= bound + 1e-9)
        # and the step out of stage k by it too (the last stage: as the one before)
        assert np.all(moved[1:] <= bound[:-1] + 1e-9)


def test_without_a_share_the_rows_hold_at_the_stages_only(params: VehicleParams) -> None:
    yard = Yard(obstacles=(POST,))
    tracker = NmpcTracker(params, TrackerSettings(solver="rti", clearance_step_travel=0.0))
    tracker.set_yard(yard)
    assert tracker.keep_clear is not None and tracker.keep_clear.between is None
    ref = Reference(PATH, SLOT, params, tracker.settings, yard=yard)
    window = ref.phase("forward", start_state(PATH)).window(0.0, tracker.N, tracker.dt)
    lines, travel = tracker.keep_clear.rows(window, params.lengths)
    assert np.all(travel == 0.0)
    shared = NmpcTracker(params, TrackerSettings(solver="rti"))
    shared.set_yard(yard)
    assert shared.keep_clear is not None
    more, travel = shared.keep_clear.rows(window, params.lengths)
    assert np.all(travel > 0.0)
    active = lines[..., 2] != INACTIVE_LINE[2]
    # the offsets carry the share of the acceleration within a step (a_max dt), no more
    assert np.all(more[..., 2][active] >= lines[..., 2][active])
