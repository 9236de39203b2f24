"""``semipark track dock-alley``: the alley dock in closed loop, legs in trajectory.csv, and the
goal rules of the two manoeuvres."""

from __future__ import annotations

import csv
import json
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from scenarios.cli import main
from scenarios.jobs.pipeline import legs_path
from tracker.legs import Leg

ALLEY_YAML = (resources.files("scenarios") / "library" / "dock-alley.yaml").read_text(
    encoding="utf-8")


def _track_parked(scenario: str, out: Path, capsys: pytest.CaptureFixture[str]
                  ) -> tuple[dict[str, Any], list[dict[str, str]]]:
    """``semipark track`` parks within the issue's targets: the summary and the CSV rows."""
    summary_path = out / "s.json"
    assert main(["track", scenario, "--out", str(out), "--json", str(summary_path)]) == 0
    assert "status   parked" in capsys.readouterr().out
    summary = json.loads(summary_path.read_text())
    tracking = summary["tracking"]
    assert summary["parked"] is True and tracking["checks"]["no_contact"] is True
    assert abs(tracking["final_lateral_error_m"]) <= 0.05
    assert abs(tracking["final_heading_error_deg"]) <= 0.3
    assert tracking["min_clearance_m"] >= 0.15
    with (out / "trajectory.csv").open() as handle:
        return summary, list(csv.DictReader(handle))


def test_track_dock_alley_parks_and_writes_legs(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    summary, rows = _track_parked("dock-alley", tmp_path, capsys)
    assert [leg["direction"] for leg in summary["plan"]["legs"]] == ["forward", "reverse"]
    legs = [int(r["leg"]) for r in rows]
    assert legs == sorted(legs) and set(legs) == {0, 1}
    assert {r["phase"] for r in rows if r["leg"] == "0"} == {"forward"}
    assert {r["phase"] for r in rows if r["leg"] == "1"} == {"reverse"}
    # At the cusp the truck stood still before reversing.
    cusp = next(i for i, r in enumerate(rows) if r["leg"] == "1")
    assert abs(float(rows[cusp - 1]["speed_mps"])) <= 0.01


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "case.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_alley_dock_with_a_goal_is_rejected(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    text = ALLEY_YAML + "goal: {x_m: 0.0, y_m: 30.0, heading_deg: 90.0}\n"
    assert main(["check", str(_write(tmp_path, text))]) == 2
    err = capsys.readouterr().err
    assert "goal" in err and "not allowed with planner.manoeuvre = 'alley-dock'" in err


def test_paper_manoeuvre_without_a_goal_is_rejected(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    text = ALLEY_YAML.replace("manoeuvre: alley-dock", "manoeuvre: paper")
    assert main(["check", str(_write(tmp_path, text))]) == 2
    err = capsys.readouterr().err
    assert "goal" in err and "required key is missing" in err and "alley-dock" in err


def test_legs_path_joins_the_legs_at_the_cusp() -> None:
    s = np.arange(0.0, 5.01, 0.1)
    fwd = Leg("forward", s, s, np.zeros(s.size), np.zeros(s.size), np.zeros(s.size),
              np.zeros(s.size))
    rev = Leg("reverse", s, 5.0 - s, np.zeros(s.size), np.zeros(s.size), np.zeros(s.size),
              np.zeros(s.size))
    path = legs_path((fwd, rev))
    assert path.s.size == 2 * s.size - 1 and path.length == pytest.approx(10.0)
    assert path.x[s.size - 1] == pytest.approx(5.0) and path.x[-1] == pytest.approx(0.0)
    # Heading is the direction of travel: 0 forward, ±180° reversing.
    assert abs(abs(path.heading[-1]) - np.pi) < 1e-9 and path.heading[0] == 0.0


def test_track_a_backing_start_parks_through_every_cusp(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    # Facing the apron's wall: one cusp cannot dock (tests/planner/test_alley_pullups.py), the
    # plan backs first; the tracker drives all three legs and stops at both cusps.
    text = ALLEY_YAML.replace("start: {x_m: -30.0, y_m: 18.0, heading_deg: 0.0",
                              "start: {x_m: -30.0, y_m: 26.0, heading_deg: 90.0")
    assert "y_m: 26.0" in text
    summary, rows = _track_parked(str(_write(tmp_path, text)), tmp_path, capsys)
    assert [leg["direction"] for leg in summary["plan"]["legs"]] == ["reverse", "forward",
                                                                     "reverse"]
    # measured against the forward leg, not the first (backing) one
    assert summary["tracking"]["forward_max_cross_track_m"] <= 0.10
    legs = [int(r["leg"]) for r in rows]
    assert legs == sorted(legs) and set(legs) == {0, 1, 2}
    for leg, phase in ((0, "reverse"), (1, "forward"), (2, "reverse")):
        assert {r["phase"] for r in rows if r["leg"] == str(leg)} == {phase}
    for leg in (1, 2):  # stood still at each cusp
        cusp = next(i for i, r in enumerate(rows) if r["leg"] == str(leg))
        assert abs(float(rows[cusp - 1]["speed_mps"])) <= 0.01
