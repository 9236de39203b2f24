"""The README's Python API block runs as written and does what its comments say."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

README = Path(__file__).resolve().parents[1] / "README.md"


def _api_block() -> str:
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Python API"):]
    match = re.search(r"```python\n(.*?)```", section, flags=re.S)
    assert match is not None, "the README's Python API section has no python block"
    return match.group(1)


def test_the_readme_api_block_plans_tracks_and_runs_a_scenario() -> None:
    names: dict[str, Any] = {}
    exec(compile(_api_block(), str(README), "exec"), names)
    assert names["result"].success
    lengths = names["lengths"]
    assert len(lengths) == 3 and lengths == sorted(lengths, reverse=True)
    hold, planner = names["hold"], names["planner"]
    built = dict(hold.built)
    assert built  # "builds its problems once": another task builds nothing new
    assert hold.plan(planner.PlanTask.paper(start_heading_deg=20.0)).success
    assert dict(hold.built) == built
    assert names["track"].status == "parked"
    assert names["outcome"].parked and names["outcome"].plan.clearance_m >= 0.3
