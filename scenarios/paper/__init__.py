"""The paper's curve schemes re-evaluated beside its printed numbers, and its tables as text."""

from scenarios.paper.schemes import (
    GOAL,
    GOAL_HEADING_DEG,
    MIN_RADIUS_M,
    START,
    PaperEntry,
    PaperReport,
    reproduce,
)
from scenarios.paper.tables import format_report

__all__ = ["GOAL", "GOAL_HEADING_DEG", "MIN_RADIUS_M", "START", "PaperEntry", "PaperReport",
           "format_report", "reproduce"]
