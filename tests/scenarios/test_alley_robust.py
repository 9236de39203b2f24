"""Robust over the aisle: representative cases of the alley-dock studies in docs/yards.md, run
through ``semipark study`` (one worker), each judged by the issue's closed-loop targets."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from scenarios.cli import main

NOISE = ("plant.noise.position_m=0.02", "plant.noise.heading_deg=0.2")


def _study(out: Path, sets: tuple[str, ...], vary: str) -> list[dict[str, Any]]:
    argv = ["study", "dock-alley", "--workers", "1", "--vary", vary, "--out", str(out)]
    for item in sets:
        argv += ["--set", item]
    assert main(argv) == 0
    records = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    return sorted(records, key=lambda r: r["index"])


def _within_targets(record: dict[str, Any], scale: float = 1.0) -> None:
    """Parked, no contact, trailer lateral <= 0.05 m and heading <= 0.3° (x scale), driven
    clearance >= 0.15 m, the final hitch within the tolerance."""
    t = record["tracking"]
    assert record["status"] == "parked" and record["parked"] is True, record["reason"]
    assert t["checks"]["no_contact"] is True and t["min_clearance_m"] >= 0.15
    assert abs(t["final_lateral_error_m"]) <= 0.05 * scale
    assert abs(t["final_heading_error_deg"]) <= 0.3 * scale
    assert abs(t["final_hitch_deg"]) <= 2.0


def test_parked_rigs_beside_wider_stalls_from_the_right(tmp_path: Path) -> None:
    # mirrored start (x > 0, heading 180 + 10), whole rigs parked in the neighbours, stalls
    # between and at the widths (varied through slot.width_m alone)
    records = _study(tmp_path / "rig", ("start.x_m=40", "start.y_m=12",
                                        "start.heading_deg=170", "yard.stalls.parked=rig"),
                     "slot.width_m=3.95,4.3")
    assert [r["varied"]["slot.width_m"] for r in records] == [3.95, 4.3]
    for r in records:
        _within_targets(r)
        names = r["tracking"]["clearance_by_obstacle_m"]
        assert "stall+1-tractor" in names and "stall-1-tractor" in names
        assert r["plan"]["clearance_m"] >= 0.3


def test_noise_ends_with_the_hitch_settled_in_the_stall(tmp_path: Path) -> None:
    # this seed's noise leaves the tractor more than 2° to the trailer at the stop (the
    # tolerance; of seeds 0-13 only 11 and 12 do): without the settling shuffle it fails the
    # hitch check, with it every check passes
    records = _study(tmp_path / "settle", (*NOISE, "plant.seed=12"),
                     "tracker.settle_hitch_deg=0,1.5")
    off, on = records
    assert off["status"] == "not_parked" and off["tracking"]["checks"]["hitch"] is False
    assert abs(off["tracking"]["final_hitch_deg"]) > 2.0
    _within_targets(on, scale=2.0)
    assert abs(on["tracking"]["final_hitch_deg"]) <= 0.5
    assert abs(on["tracking"]["final_stop_error_m"]) <= 0.1
    # the shuffle is a phase of its own, after the reverse leg, and only in the settled run
    assert on["tracking"]["steps"] > off["tracking"]["steps"] + 20
