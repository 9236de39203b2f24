"""plan(): verified success and clear failure on the paper scenario; error paths."""

import json
import math
import re

import numpy as np
import pytest

from planner import metrics
from planner.curves import BSpline, PiecewiseBezier
from planner.plan import PlanError, PlanResult, plan
from planner.settings import PlanSettings, PlanTask

DUBINS = {0: 49.10, 10: 46.29, 20: 44.23, 30: 42.83}
SMOOTH = {0: 50.15, 10: 47.07, 20: 44.77, 30: 43.18}
R_OK = 15.0  # the certified lower bound itself: no slack
FINE = 1e-8  # certificate gap for the independent rechecks
JSON_KEYS = {"status", "success", "model", "continuity", "length_m", "min_radius_m",
             "start_heading_deg", "end_heading_deg", "lower_bound_length_m", "length_ratio",
             "solve_time_s", "iterations", "segments"}


def _check_success(r: PlanResult, heading: int) -> None:
    assert r.success, r.reason
    assert r.min_radius_m >= R_OK
    assert metrics.certified_min_radius(r.curve, FINE, R_OK).lower_m >= R_OK  # recheck, independent
    assert r.start_heading_deg == pytest.approx(heading, abs=1e-6)
    assert r.end_heading_deg == pytest.approx(90.0, abs=1e-6)
    assert r.length_m >= r.lower_bound_length_m
    assert r.lower_bound_length_m == pytest.approx(DUBINS[heading], abs=5e-3)


@pytest.mark.parametrize("heading", [0, 30])
def test_hybrid_g1_within_half_a_percent_of_dubins(heading: int) -> None:
    r = plan(PlanTask.paper(heading), PlanSettings(model="hybrid", continuity="g1"))
    _check_success(r, heading)
    assert r.length_m <= 1.005 * r.lower_bound_length_m
    assert isinstance(r.curve, PiecewiseBezier)
    assert [s.degree for s in r.curve.segments] == [3, 2, 3]


def _check_g2(r: PlanResult, task: PlanTask, start_curvature: float = 0.0) -> None:
    """The g2 promises, rechecked from the curve alone."""
    assert isinstance(r.curve, PiecewiseBezier)
    assert all(seg.degree == 5 for seg in r.curve.segments)
    sigma = task.sharpness_per_m2
    assert r.max_sharpness_per_m2 <= sigma
    assert metrics.certified_max_curvature_rate(r.curve, FINE, sigma).upper_per_m2 <= sigma
    assert np.max(metrics.joint_curvature_jumps(r.curve)) < 1e-8
    assert np.max(metrics.joint_tangent_angles(r.curve)) < 1e-6
    s = r.sample(0.5)
    assert s["curvature"][0] == pytest.approx(start_curvature, abs=1e-8)
    assert s["curvature"][-1] == pytest.approx(0.0, abs=1e-8)
    assert s["s"][-1] == pytest.approx(r.length_m, rel=1e-6)


@pytest.mark.parametrize("heading", [0, 30])
def test_hybrid_g2_near_the_smooth_optimum(heading: int) -> None:
    settings = PlanSettings(model="hybrid", continuity="g2")
    task = PlanTask.paper(heading)
    r = plan(task, settings)
    _check_success(r, heading)
    _check_g2(r, task)
    assert r.status == "solved"
    assert r.length_m <= 1.005 * SMOOTH[heading]


def test_hybrid_g2_with_a_goal_tolerance_is_no_longer_than_the_exact_optimum() -> None:
    # 90° ± 5°: the relaxed optimum can only be shorter (the old NLP found 50.42 m here)
    settings = PlanSettings()
    task = PlanTask.paper(0, heading_tolerance_deg=5.0)
    r = plan(task, settings)
    assert r.success and r.status == "solved", r.reason
    _check_g2(r, task)
    assert abs(r.end_heading_deg - 90.0) <= 5.0 + 1e-6
    assert r.length_m >= r.lower_bound_length_m
    assert r.length_m <= 1.005 * SMOOTH[0]
    assert r.min_radius_m >= R_OK


@pytest.mark.parametrize(("x", "y", "heading", "radius", "steer_deg", "tol"), [
    (-15.0, 5.0, 0.0, 20.0, 5.0, 0.0),
    (-5.0, 15.0, 30.0, 12.0, 5.0, 5.0),
    (-5.0, 15.0, 0.0, 20.0, 0.0, 0.0),  # too close to turn in: the answer is a loop
])
def test_hybrid_g2_envelope_corners(x: float, y: float, heading: float, radius: float,
                                    steer_deg: float, tol: float) -> None:
    from vehicle.params import VehicleParams

    kappa0 = math.tan(math.radians(steer_deg)) / VehicleParams().tractor_wheelbase_m
    task = PlanTask.from_degrees((x, y), heading, (0, 50), 90, tol, kappa0, radius)
    settings = PlanSettings()
    r = plan(task, settings)
    assert r.success, r.reason
    _check_g2(r, task, kappa0)
    assert r.min_radius_m >= radius
    assert metrics.certified_min_radius(r.curve, FINE, radius).lower_m >= radius
    assert r.start_heading_deg == pytest.approx(heading, abs=1e-6)
    assert r.length_m >= r.lower_bound_length_m


def test_hybrid_g2_small_sharpness_falls_back_to_a_loop() -> None:
    # σ_max = 0.01: the Dubins LSR has no smooth neighbour; later words are tried in turn
    task = PlanTask.paper(0, max_sharpness_per_m2=0.01)
    r = plan(task, PlanSettings())
    assert r.success, r.reason
    _check_g2(r, task)


def test_quadratic_is_infeasible_with_a_reason() -> None:
    r = plan(PlanTask.paper(0), PlanSettings(model="quadratic", continuity="g1"))
    assert not r.success and r.status == "infeasible"
    assert "heading and radius constraints cannot both hold" in r.reason
    assert "4.57 m" in r.reason
    with pytest.raises(PlanError, match="infeasible"):
        r.raise_for_status()


def test_cubic_at_zero_degrees_reports_its_best_radius() -> None:
    r = plan(PlanTask.paper(0), PlanSettings(model="cubic", continuity="g1"))
    assert r.status == "infeasible"
    # the paper's Table 2 best is 9.78 m (scheme 8): the optimiser finds about the same
    m = re.search(r"largest radius it certifies under them is about ([0-9.]+) m", r.reason)
    assert m, r.reason
    assert 9.0 <= float(m.group(1)) < 15.0
    assert "cannot meet R >= 15 m" in r.reason


def test_cubic_and_bspline_succeed_at_thirty_degrees() -> None:
    for model in ("cubic", "bspline"):
        r = plan(PlanTask.paper(30), PlanSettings(model=model, continuity="g1"))
        _check_success(r, 30)
    assert isinstance(r.curve, BSpline)


def test_json_has_the_issue_keys() -> None:
    r = plan(PlanTask.paper(30), PlanSettings(model="bspline", continuity="g1"))
    d = json.loads(json.dumps(r.to_json_dict()))
    assert JSON_KEYS <= set(d)
    seg = d["segments"][0]
    assert seg["kind"] == "bspline" and seg["degree"] == 3 and "knots" in seg
    assert len(seg["control_points"]) == 5


def test_bad_tasks_return_a_status_not_a_raise() -> None:
    same = PlanTask.from_degrees((0, 0), 0, (0, 0), 90)
    r = plan(same, PlanSettings(model="cubic", continuity="g1"))
    assert r.status == "invalid_task" and "coincides" in r.reason
    tight = PlanTask.from_degrees((-10, 10), 0, (0, 50), 90, start_curvature=0.2)
    r = plan(tight, PlanSettings(model="hybrid", continuity="g2"))
    assert r.status == "invalid_task" and "tighter than R_min" in r.reason
    away = PlanTask.from_degrees((-10, 10), 180, (0, 50), 90)
    r = plan(away, PlanSettings(model="quadratic", continuity="g1"))
    assert r.status == "infeasible" and "contradict" in r.reason
    huge = PlanTask.paper(0, min_radius_m=200.0)
    r = plan(huge, PlanSettings(model="cubic", continuity="g1", starts=1))
    # R 200 m from 20 m away: the answer is a loop (Dubins LRL) the cubic follows only far
    # above the bound (its certified 1884 m is 1.43× it), so it is infeasible for this model
    assert r.status == "infeasible" and r.dubins_word == "LRL"
    assert re.search(r"is a loop \(LRL, [0-9.]+ m\); the cubic model \(g1\) cannot follow it "
                     r"within 0.5 % \(its best certified curve is [0-9.]+ m", r.reason), r.reason
    assert r.length_ratio > 1.005


def test_bad_settings_raise_with_allowed_values() -> None:
    with pytest.raises(ValueError, match="allowed: quadratic, cubic, bspline, hybrid"):
        PlanSettings(model="spline")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="allowed: g1, g2"):
        PlanSettings(continuity="c1")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown weights"):
        PlanSettings(weights={"lenght": 1.0})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="starts must be an integer >= 1"):
        PlanSettings(starts=0)
    with pytest.raises(ValueError, match="min_radius_m must be > 0"):
        PlanTask.paper(0, min_radius_m=-1)
    with pytest.raises(ValueError, match="must be finite"):
        PlanTask.from_degrees((math.nan, 0), 0, (1, 1), 0)


@pytest.mark.parametrize("continuity", ["g1", "g2"])
def test_deterministic(continuity: str) -> None:
    s = PlanSettings(model="hybrid", continuity=continuity, starts=3, seed=7)  # type: ignore[arg-type]
    a = plan(PlanTask.paper(10, heading_tolerance_deg=5.0), s)
    b = plan(PlanTask.paper(10, heading_tolerance_deg=5.0), s)
    assert a.success and a.length_m == b.length_m
    assert a.to_json_dict()["segments"] == b.to_json_dict()["segments"]


@pytest.mark.parametrize(("continuity", "heading"), [("g1", 17), ("g1", 0), ("g2", 17)])
def test_success_never_claims_a_radius_below_r_min(continuity: str, heading: int) -> None:
    # g1 from 17° once printed "solved ... certified R >= 14.999 m (R_min 15 m)"
    r = plan(PlanTask.paper(heading), PlanSettings(model="hybrid", continuity=continuity))  # type: ignore[arg-type]
    assert r.success, r.reason
    assert r.min_radius_m >= 15.0
    assert metrics.certified_min_radius(r.curve, FINE, 15.0).lower_m >= 15.0
    claimed = re.search(r"certified R >= ([0-9.]+) m \(R_min 15 m\)", r.reason)
    assert claimed and float(claimed.group(1)) >= 15.0, r.reason
