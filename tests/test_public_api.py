"""The public API a notebook uses: ``planner.plan``, ``tracker.run``, ``scenarios.run``."""

from __future__ import annotations

import planner
import scenarios
import tracker


def test_planner_plan_from_the_package() -> None:
    result = planner.plan(planner.PlanTask.paper(), planner.PlanSettings())
    assert result.success and result.status == "solved"
    assert isinstance(result, planner.PlanResult)


def test_scenarios_run_returns_the_plan_and_no_tracking_when_the_plan_fails() -> None:
    outcome = scenarios.run(scenarios.load("paper-perpendicular",
                                           ["planner.model=quadratic"]))
    assert isinstance(outcome, scenarios.CaseOutcome)
    assert outcome.plan.status == "infeasible" and outcome.tracking is None


def test_tracker_exports_run_and_its_legs() -> None:
    assert callable(tracker.run) and tracker.Slot is tracker.reference.Slot
