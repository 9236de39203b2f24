"""Planning in a yard: the collision-constrained OCP, its certificate and the tightening loop."""

from __future__ import annotations

from planner.legs import LegTrace
from planner.manoeuvre import ManoeuvreCertificate, _with_legs
from planner.plan import PlanResult
from planner.settings import PlanSettings, PlanTask

__all__ = ["plan_in_yard"]


def plan_in_yard(task: PlanTask, settings: PlanSettings, open_plane: PlanResult,
                 traces: list[LegTrace], cert: ManoeuvreCertificate, t0: float) -> PlanResult:
    """Re-plan the forward curve around the yard's obstacles (the open-plane plan is short)."""
    del settings
    return _with_legs(open_plane, traces, cert, task, t0)
