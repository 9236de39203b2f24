"""What users run: scenario files, the command line, studies and reports."""

from typing import Any

from scenarios.spec.errors import InputError
from scenarios.spec.loader import DEFAULT_SCENARIO, bundled_names, load
from scenarios.spec.schema import Scenario

__all__ = ["DEFAULT_SCENARIO", "CaseOutcome", "InputError", "Scenario", "bundled_names", "load",
           "run"]


def __getattr__(name: str) -> Any:
    """``run`` (plan then track one scenario) and ``CaseOutcome``, loaded on first use: the
    pipeline pulls in the planner and the NMPC, which the CLI's input checks do not need."""
    if name in ("run", "CaseOutcome"):
        from scenarios.jobs import pipeline

        return pipeline.run_scenario if name == "run" else pipeline.CaseOutcome
    raise AttributeError(f"module 'scenarios' has no attribute {name!r}")
