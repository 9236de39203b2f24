"""The planning NLP: built once per configuration, reused across tasks and starts."""

import math

import numpy as np
import pytest

from planner import problem
from planner.plan import plan
from planner.problem import PlanningProblem, get_problem
from planner.settings import PlanSettings, PlanTask, Weights


def test_problem_is_built_once_and_reused_across_tasks() -> None:
    problem.clear_cache()
    before = PlanningProblem.builds
    settings = PlanSettings(model="cubic", continuity="g1", starts=2)
    for h in (20, 25, 30):
        plan(PlanTask.paper(h), settings)
    # the base grid and the doubled grid of the tightening round: two builds, then reuse
    assert PlanningProblem.builds - before <= 2
    assert get_problem("cubic", "g1", settings.grid_per_segment, settings.max_iter,
                       settings.solver_options) is get_problem(
        "cubic", "g1", settings.grid_per_segment, settings.max_iter, settings.solver_options)
    assert PlanningProblem.builds - before <= 2


def test_named_groups_and_parameters() -> None:
    prob = get_problem("hybrid", "g2")
    names = [g.name for g in prob.groups]
    assert names[:3] == ["curvature", "speed_floor", "sharpness"]
    assert {"g2_joints", "start_curvature", "end_curvature"} <= set(prob.structural)
    assert prob.degrees == (5,) * problem.G2_PIECES
    task = PlanTask.paper(0)
    p = prob.parameters(task, Weights(), sigma=0.04)
    assert p.shape == (len(problem.PARAMETER_NAMES),)
    lbg, ubg = prob.g_bounds(task)
    assert np.all(lbg <= ubg)


def test_quadratic_end_heading_group_uses_the_tolerance() -> None:
    prob = get_problem("quadratic", "g1")
    task = PlanTask.paper(0, heading_tolerance_deg=5)
    lbg, ubg = prob.g_bounds(task)
    grp = next(g for g in prob.groups if g.name == "end_heading")
    assert ubg[grp.start] == pytest.approx(math.radians(5))
    assert lbg[grp.start] == pytest.approx(-math.radians(5))


def test_unknown_model_lists_allowed() -> None:
    with pytest.raises(ValueError, match="allowed: quadratic, cubic, bspline, hybrid"):
        PlanningProblem("quintic", "g1")
    with pytest.raises(ValueError, match="allowed: g1, g2"):
        PlanningProblem("cubic", "c2")
