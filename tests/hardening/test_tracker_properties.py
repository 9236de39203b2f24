"""Properties of the closed loop on verified plans over the scenario envelope.

A full run (plan with the fast G1 hybrid, RTI tracking, forward + straighten + reverse) takes
a few seconds, so the closed-loop property draws only a handful of examples; the one-step
NMPC property is cheap and draws more.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import event, example, given
from hypothesis import strategies as st

from scenarios.jobs.pipeline import run_scenario
from scenarios.spec.loader import load
from tests.hardening.conftest import scaled
from tracker.closed_loop import STATUSES
from tracker.nmpc import NmpcTracker
from tracker.reference import Reference, SampledPath, Slot
from tracker.settings import TrackerSettings
from vehicle.params import VehicleParams

PARAMS = VehicleParams()


def _hitch_deg(states: np.ndarray) -> np.ndarray:
    psi = (states[:, 2] - states[:, 3] + math.pi) % (2 * math.pi) - math.pi
    return np.degrees(np.abs(psi))


@scaled(6)
@given(st.floats(-15.0, -5.0), st.floats(5.0, 15.0), st.floats(0.0, 30.0),
       st.floats(-10.0, 10.0), st.floats(8.0, 13.0), st.floats(12.0, 20.0))
# the long trailer on the tightest radius: the largest hitch of the envelope (~52°)
@example(-5.0, 15.0, 0.0, 10.0, 13.0, 12.0)
def test_closed_loop_on_verified_plans(x, y, heading, hitch, trailer, r_min):
    scenario = load("paper-perpendicular", (
        f"start.x_m={x!r}", f"start.y_m={y!r}", f"start.heading_deg={heading!r}",
        f"start.hitch_deg={hitch!r}", f"vehicle.trailer_wheelbase_m={trailer!r}",
        f"planner.min_radius_m={r_min!r}", "planner.continuity=g1", "tracker.solver=rti"))
    outcome = run_scenario(scenario)
    event(f"plan {outcome.plan.status}, track {outcome.status}")
    if not outcome.plan.success:  # honest planner failures are the planner tests' business
        assert outcome.tracking is None and outcome.status.startswith("plan_")
        return
    tr = outcome.tracking
    assert tr is not None
    assert tr.status in STATUSES and tr.reason
    assert np.all(np.isfinite(tr.state)) and np.all(np.isfinite(tr.inputs))
    limit = scenario.vehicle.max_hitch_deg
    true_hitch = _hitch_deg(tr.state)
    assert true_hitch.max() <= limit, (true_hitch.max(), limit)
    assert tr.metrics.max_hitch_deg == np.float64(true_hitch.max()) or math.isclose(
        tr.metrics.max_hitch_deg, true_hitch.max(), rel_tol=1e-9, abs_tol=1e-9)
    assert tr.parked == (all(tr.checks.values()) and "reverse" in tr.phase_end)
    assert tr.success == (tr.status == "parked") == tr.parked
    assert tr.metrics.fallbacks == int(np.sum(tr.fallback))
    # the actuators' limits hold on what was applied
    rate = np.degrees(np.abs(tr.inputs[:, 1]))
    assert rate.max() <= scenario.vehicle.max_steer_rate_deg_s * (1 + 1e-9)
    assert np.degrees(np.abs(tr.state[:, 4])).max() <= scenario.vehicle.max_steer_deg + 1e-6
    dv = np.diff(np.concatenate([[0.0], tr.inputs[:, 0]]))
    assert np.max(np.abs(dv)) <= PARAMS.max_accel_mps2 * tr.t[1] + 1e-6


# ----------------------------------------------------------------- one NMPC step


_TRACKERS: dict[str, NmpcTracker] = {}


def _tracker(solver: str) -> NmpcTracker:
    if solver not in _TRACKERS:
        _TRACKERS[solver] = NmpcTracker(PARAMS, TrackerSettings(horizon=15, solver=solver))
    return _TRACKERS[solver]


def _arc(radius: float, length: float = 40.0, ds: float = 0.1) -> SampledPath:
    s = np.arange(0.0, length + ds / 2, ds)
    th = s / radius
    return SampledPath(s=s, x=radius * np.sin(th), y=radius * (1 - np.cos(th)), heading=th,
                       curvature=np.full(s.size, 1.0 / radius))


@scaled(25)
@given(st.sampled_from(["ipopt", "rti"]), st.floats(12.0, 20.0), st.floats(-0.5, 0.5),
       st.floats(-0.5, 0.5), st.floats(-5.0, 5.0), st.floats(-10.0, 10.0),
       # v_prev up to the forward speed limit: the previous step's input kept it
       st.floats(-35.0, 35.0), st.floats(0.0, PARAMS.forward_speed_mps))
# shrunk: a cold RTI step at speed; qrqp reported success on a QP step with
# |v_0 - v_prev| = 0.138 m/s against the 0.05 m/s bound (now checked, retried with OSQP)
@example("rti", 12.0, 0.125, 0.0, 0.0, 0.0, 0.0, 0.125)
def test_one_nmpc_step_respects_the_limits(solver, radius, dx, dy, dheading, hitch, steer,
                                           v_prev):
    tracker = _tracker(solver)
    tracker.reset()
    path = _arc(radius)
    ref = Reference(path, Slot(x_m=100.0, y_m=0.0, heading_deg=0.0), PARAMS, tracker.settings)
    th0 = math.radians(dheading)
    x = np.array([dx, dy, th0, th0 - math.radians(hitch), math.radians(steer)])
    window = ref.phase("forward", x).window(5.0, tracker.N, tracker.dt)
    sr = tracker.step(x, window, "forward", v_prev)
    assert isinstance(sr.status, str) and sr.status
    assert np.all(np.isfinite(sr.u)), (sr.status, sr.u)
    lo, hi = tracker.speed_limits["forward"]
    assert lo - 1e-6 <= sr.u[0] <= hi + 1e-6
    assert abs(sr.u[1]) <= PARAMS.max_steer_rate_radps + 1e-6
    assert abs(sr.u[0] - v_prev) <= tracker.accel * tracker.dt + 1e-6
    assert sr.fallback == (not sr.success)
    assert sr.consecutive_failures == (0 if sr.success else 1)
