"""What users run: scenario files, the command line, studies and reports."""

from scenarios.errors import InputError
from scenarios.loader import DEFAULT_SCENARIO, bundled_names, load
from scenarios.schema import Scenario

__all__ = ["DEFAULT_SCENARIO", "InputError", "Scenario", "bundled_names", "load"]
