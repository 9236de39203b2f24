"""Properties of plan() over the scenario envelope, checked independently of the planner.

Every success is re-verified here from the returned curve with :mod:`planner.metrics` and
:mod:`planner.dubins` alone (not with the planner's own ``_verify``): certified radius, start
and end poses and headings, joints, and length against the Dubins bound at the curve's
actual end heading. Metamorphic: a rigid motion (translation, rotation, mirror) of the whole
task gives the same length and certified radius.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import event, example, given
from hypothesis import strategies as st

from planner import metrics
from planner.dubins import dubins_lower_bound, dubins_shortest
from planner.plan import PlanResult, plan
from planner.settings import PlanSettings, PlanTask
from tests.hardening.conftest import scaled

STATUSES = {"solved", "acceptable", "infeasible", "solver_failed", "verification_failed",
            "invalid_task"}
RADIUS_REL_TOL = 1e-4
GOAL = (0.0, 50.0)
LENGTH_SPREAD = 1e-3
"""Relative length difference tolerated between plans of rigidly moved copies of a task."""
LOOP_RATIO = 1.10
"""Plans longer than this times the Dubins bound: the model is far from the optimum (loops)."""

G1 = PlanSettings(model="hybrid", continuity="g1")
G2 = PlanSettings(model="hybrid", continuity="g2")

xs = st.floats(-15.0, -5.0)
ys = st.floats(5.0, 15.0)
headings = st.floats(0.0, 30.0)
radii = st.floats(12.0, 20.0)
tolerances = st.sampled_from([0.0, 5.0])


def _task(x: float, y: float, heading: float, r_min: float, tol: float = 0.0) -> PlanTask:
    return PlanTask.from_degrees((x, y), heading, GOAL, 90.0, tol, 0.0, r_min)


def _wrap_deg(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def check_result(task: PlanTask, settings: PlanSettings, res: PlanResult) -> None:
    """The contract of a PlanResult; for a success, every certificate recomputed here."""
    assert res.status in STATUSES, res.status
    assert res.success == (res.status in ("solved", "acceptable"))
    assert res.reason and isinstance(res.reason, str)
    assert (res.model, res.continuity) == (settings.model, settings.continuity)
    if not res.success:
        with pytest.raises(RuntimeError, match=res.status):
            res.raise_for_status()
        return
    curve = res.curve
    assert curve is not None
    r_min = task.min_radius_m
    pw = curve.to_bezier()
    first = np.asarray(pw.segments[0].control_points, dtype=float)
    last = np.asarray(pw.segments[-1].control_points, dtype=float)
    chord = max(1.0, math.dist(task.start_xy, task.goal_xy))
    # end points and headings
    assert np.hypot(*(first[0] - task.start_xy)) <= 1e-5 * chord
    assert np.hypot(*(last[-1] - task.goal_xy)) <= 1e-5 * chord
    start_err = _wrap_deg(metrics.start_heading_deg(curve) - math.degrees(task.start_heading_rad))
    assert abs(start_err) <= 1e-4
    end_deg = metrics.end_heading_deg(curve)
    end_err = _wrap_deg(end_deg - math.degrees(task.goal_heading_rad))
    assert abs(end_err) <= math.degrees(task.heading_tolerance_rad) + 1e-4
    # the radius over the whole curve, no cusp
    cert = metrics.certified_min_radius(curve, rel_tol=RADIUS_REL_TOL)
    assert not cert.cusp
    assert cert.lower_m >= r_min * (1.0 - RADIUS_REL_TOL)
    assert res.min_radius_m <= cert.upper_m * (1.0 + 1e-9)  # the reported R is really attained
    # joints: C0 and G1 everywhere; G2 when asked for
    if pw.n_segments > 1:
        assert np.max(metrics.joint_gaps(curve)) <= 1e-5 * chord
        assert np.max(metrics.joint_tangent_angles(curve)) <= 1e-5
    if settings.continuity == "g2":
        if pw.n_segments > 1:
            jumps = metrics.joint_curvature_jumps(curve)
            assert np.all(np.isfinite(jumps)) and np.max(jumps) <= 1e-5 / r_min
        k0 = float(metrics.curvature(pw, 0.0))
        k1 = float(metrics.curvature(pw, float(pw.n_segments)))
        assert abs(k0 - task.start_curvature) <= 1e-5 / r_min and abs(k1) <= 1e-5 / r_min
        rate = metrics.certified_max_curvature_rate(curve)
        assert rate.upper_per_m2 <= settings.sharpness_per_m2 * (1.0 + 3e-3)
    # length: no path with this radius reaching this end pose can be shorter than Dubins'
    length = metrics.length(curve)
    assert length == pytest.approx(res.length_m, rel=1e-9)
    radius = min(r_min, cert.lower_m)
    exact = dubins_shortest(task.start_xy, task.start_heading_rad, task.goal_xy,
                            math.radians(end_deg), radius).total_length
    assert length >= exact * (1.0 - 1e-7)
    bound = dubins_lower_bound(task.start_xy, task.start_heading_rad, task.goal_xy,
                               task.goal_heading_rad, task.heading_tolerance_rad, r_min)
    assert res.lower_bound_length_m == pytest.approx(bound.total_length, rel=1e-9)
    assert length >= bound.total_length * (1.0 - 1e-6)
    assert res.length_ratio == pytest.approx(length / bound.total_length, rel=1e-9)


# ----------------------------------------------------------------- over the envelope


@scaled(30)
@given(xs, ys, headings, radii, tolerances)
@example(-10.0, 10.0, 0.0, 15.0, 0.0)  # the paper's leg
@example(-5.0, 5.0, 30.0, 20.0, 0.0)  # the corner closest to the goal with the largest R
@example(-15.0, 15.0, 0.0, 12.0, 5.0)
def test_hybrid_g1_plans_pass_independent_checks(x, y, heading, r_min, tol):
    task = _task(x, y, heading, r_min, tol)
    check_result(task, G1, plan(task, G1))


@scaled(8)
@given(st.sampled_from([("quadratic", "g1"), ("cubic", "g1"), ("cubic", "g2"),
                        ("bspline", "g1"), ("bspline", "g2")]),
       xs, ys, headings, radii, tolerances)
def test_every_model_returns_a_known_status_and_honest_successes(model, x, y, heading, r_min,
                                                                 tol):
    settings = PlanSettings(model=model[0], continuity=model[1])
    task = _task(x, y, heading, r_min, tol)
    check_result(task, settings, plan(task, settings))


@scaled(15)
@given(xs, ys, headings, radii, tolerances)
def test_hybrid_g2_plans_pass_independent_checks(x, y, heading, r_min, tol):
    task = _task(x, y, heading, r_min, tol)
    check_result(task, G2, plan(task, G2))


# ----------------------------------------------------------------- metamorphic


def transformed(task: PlanTask, angle_deg: float, dx: float, dy: float,
                mirror: bool) -> PlanTask:
    """The task moved rigidly: mirror in the y axis (optional), rotate about the origin, shift."""
    a = math.radians(angle_deg)
    c, s = math.cos(a), math.sin(a)

    def point(p: tuple[float, float]) -> tuple[float, float]:
        x, y = (-p[0], p[1]) if mirror else p
        return (c * x - s * y + dx, s * x + c * y + dy)

    def heading(h: float) -> float:
        return (math.pi - h if mirror else h) + a

    return PlanTask(point(task.start_xy), heading(task.start_heading_rad), point(task.goal_xy),
                    heading(task.goal_heading_rad), task.heading_tolerance_rad,
                    -task.start_curvature if mirror else task.start_curvature,
                    task.min_radius_m)


def _turns(res: PlanResult) -> float:
    """Net signed turning (deg) along the curve: end heading − start heading, unwrapped."""
    assert res.curve is not None
    pw = res.curve.to_bezier()
    u = np.linspace(0.0, pw.n_segments, 400 * pw.n_segments)
    h = np.unwrap(np.asarray(metrics.heading(pw, u)))
    return float(np.degrees(h[-1] - h[0]))


_BASE: dict[tuple[object, ...], PlanResult] = {}


def _base(x: float, y: float, heading: float, r_min: float,
          settings: PlanSettings = G1) -> tuple[PlanTask, PlanResult]:
    task = _task(x, y, heading, r_min)
    key = (x, y, heading, r_min, settings.continuity)
    if key not in _BASE:
        _BASE[key] = plan(task, settings)
    return task, _BASE[key]


@scaled(12)
@given(xs, ys, headings, radii, st.floats(-180.0, 180.0), st.floats(-1000.0, 1000.0),
       st.floats(-1000.0, 1000.0), st.booleans())
@example(-10.0, 10.0, 0.0, 15.0, 170.0, 0.0, 0.0, False)  # start heading crosses ±180°
@example(-10.0, 10.0, 0.0, 15.0, 0.0, 0.0, 0.0, True)
# shrunk: hybrid/g1 (cubic–quadratic–cubic) cannot certify R >= 17 m from here (16.9 m it
# can; the G2 quintics can): an honest "infeasible", which a rigid motion must keep
@example(-5.0, 5.0, 0.0, 17.0, 0.0, 0.0, 0.0, False)
# shrunk: a neighbouring local optimum 0.04 % shorter; a radius 1.7e-4 below the base's
@example(-15.0, 5.0, 30.0, 12.0, 0.0, 1.0, 1.0, False)
@example(-15.0, 5.0, 30.0, 12.0, 0.0, 0.0, 1.0, False)
# shrunk: a loop (RLR, 36 % above Dubins): rotated by 1° the plan is 16 % longer (xfail below)
@example(-10.5, 10.0, 0.0, 20.0, 1.0, 0.0, 0.0, False)
def test_rigid_motion_gives_the_same_plan(x, y, heading, r_min, angle, dx, dy, mirror):
    check_rigid_motion(G1, x, y, heading, r_min, angle, dx, dy, mirror)


@scaled(6)
@given(xs, ys, headings, radii, st.floats(-180.0, 180.0), st.floats(-1000.0, 1000.0),
       st.floats(-1000.0, 1000.0), st.booleans())
def test_rigid_motion_gives_the_same_g2_plan(x, y, heading, r_min, angle, dx, dy, mirror):
    check_rigid_motion(G2, x, y, heading, r_min, angle, dx, dy, mirror)


def check_rigid_motion(settings: PlanSettings, x: float, y: float, heading: float,
                       r_min: float, angle: float, dx: float, dy: float, mirror: bool) -> None:
    task, base = _base(x, y, heading, r_min, settings)
    moved = transformed(task, angle, dx, dy, mirror)
    res = plan(moved, settings)
    check_result(moved, settings, res)
    # what the model cannot do here it cannot do anywhere else either
    assert res.success == base.success, (base.reason, res.reason)
    if not base.success:
        return
    if base.length_ratio > LOOP_RATIO:
        # the cubic–quadratic–cubic far above Dubins (the loop words RLR/LRL): its local
        # optima there depend on the frame; equality is pinned by the strict xfail below
        event("loop regime: equality not asserted")
        return
    # Not bit-equal: the NLP's iterates depend on the frame, and a shift of a metre can tip
    # IPOPT into a neighbouring local optimum (found: 48.3296 m vs 48.3492 m, both certified,
    # example below). The radius sits anywhere in [R_min(1 - 1e-4), R_min(1 + 2e-4)].
    assert res.length_m == pytest.approx(base.length_m, rel=LENGTH_SPREAD)
    assert res.min_radius_m == pytest.approx(base.min_radius_m, rel=5e-4)
    assert res.lower_bound_length_m == pytest.approx(base.lower_bound_length_m, rel=1e-9)
    # a mirror image turns the other way; rotations and shifts keep the turning
    assert _turns(res) == pytest.approx(-_turns(base) if mirror else _turns(base), abs=1e-3)
    mirrored_word = base.dubins_word.translate(str.maketrans("LR", "RL"))
    assert res.dubins_word == (mirrored_word if mirror else base.dubins_word)


@pytest.mark.parametrize("offset", [3e5, 1e6])
def test_far_from_the_origin_gives_the_same_plan(offset):
    task, base = _base(-10.0, 10.0, 0.0, 15.0)
    moved = transformed(task, 0.0, offset, offset, False)
    res = plan(moved, G1)  # planned with the start at the origin, certified back in place
    check_result(moved, G1, res)
    assert res.success, res.reason
    assert res.length_m == pytest.approx(base.length_m, rel=LENGTH_SPREAD)


@pytest.mark.xfail(strict=True, reason=(
    "planner bug (found by the rigid-motion property): in the loop regime the hybrid/g1 plan "
    "depends on the frame: from (-10.5, 10) at 0° with R_min 20 m it is 189.84 m (RLR, Dubins "
    "139.93 m); the same task rotated by 1° gives 220.02 m (0.5°, 5°, 90°: 189.84 m)"))
def test_loop_plan_does_not_depend_on_the_frame():
    task, base = _base(-10.5, 10.0, 0.0, 20.0)
    res = plan(transformed(task, 1.0, 0.0, 0.0, False), G1)
    assert base.success and res.success
    assert res.length_m == pytest.approx(base.length_m, rel=LENGTH_SPREAD)
