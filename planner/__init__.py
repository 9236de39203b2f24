"""Certified paths: curve families, certificates, Dubins bounds, the planning NLP/OCPs, plan()."""

from planner import metrics
from planner.dubins import dubins_lower_bound, dubins_shortest
from planner.legs import Leg, LegSamples
from planner.plan import PlanError, PlanResult, plan
from planner.settings import PlanSettings, PlanTask, Weights

__all__ = ["Leg", "LegSamples", "PlanError", "PlanResult", "PlanSettings", "PlanTask",
           "Weights", "dubins_lower_bound", "dubins_shortest", "metrics", "plan"]
