"""Picklable case functions for study-mechanics tests (the real pipeline has its own tests)."""

import os
from pathlib import Path
from typing import Any

from scenarios.spec.loader import load


def geometry_case(source: str, overrides: tuple[str, ...]) -> dict[str, Any]:
    """A cheap but real function of the resolved scenario: the start-to-goal distance."""
    s = load(source, overrides)
    gap = ((s.goal.x_m - s.start.x_m) ** 2 + (s.goal.y_m - s.start.y_m) ** 2) ** 0.5
    return {"status": "ok", "parked": True, "distance_m": gap, "heading": s.start.heading_deg}


def dying_case(marker: str, source: str, overrides: tuple[str, ...]) -> dict[str, Any]:
    """Kills its worker process on the case whose heading is 20, once (a crash mid-study)."""
    if "start.heading_deg=20" in overrides and not Path(marker).exists():
        Path(marker).write_text("died")
        os._exit(9)
    return geometry_case(source, overrides)
