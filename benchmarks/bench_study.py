"""Study scaling: the same cases on 1 and 2 local workers, side by side in one run.

    python benchmarks/bench_study.py [--quick] [--json PATH]

Reports wall times, the speed-up (target ≥ 1.8× on 2 workers for 16 cases), that both runs
give identical results, and two overheads: the study machinery's (wall time not spent inside
case functions) and each case's time outside the solver calls (planning NLP and NMPC solves).
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from scenarios.pipeline import run_case
from scenarios.study import build_cases, parse_vary, run_study

SOURCE = "paper-perpendicular"


def _content(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    timing = ("time_s", "plan_time_s", "track_time_s", "solve_time_total_s")
    out = []
    for r in records:
        row = {k: v for k, v in r.items() if k not in timing}
        row["plan"] = {k: v for k, v in r["plan"].items() if k != "solve_time_s"}
        if r.get("tracking"):
            row["tracking"] = {k: v for k, v in r["tracking"].items()
                               if not k.startswith("step_time")}
        out.append(row)
    return out


def measure(quick: bool = False) -> dict[str, Any]:
    varies = (["start.heading_deg=0,30", "start.x_m=-12,-8"] if quick else
              ["start.heading_deg=0:30:4", "start.x_m=-13,-11,-9,-7"])
    cases = build_cases(SOURCE, (), [parse_vary(v) for v in varies])
    walls: dict[int, float] = {}
    results: dict[int, list[dict[str, Any]]] = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            results[workers] = run_study(SOURCE, cases, Path(tmp), run_case, workers=workers)
            walls[workers] = time.perf_counter() - t0
    serial = results[1]
    case_times = [r["time_s"] for r in serial]
    solve_times = [r["plan"]["solve_time_s"] + r.get("solve_time_total_s", 0.0) for r in serial]
    outside = [1.0 - s / t for s, t in zip(solve_times, case_times, strict=True)]
    return {
        "cases": len(cases),
        "wall_1_worker_s": walls[1],
        "wall_2_workers_s": walls[2],
        "speedup_2_workers": walls[1] / walls[2],
        "identical_results": _content(results[1]) == _content(results[2]),
        "parked": sum(bool(r["parked"]) for r in serial),
        "case_time_median_s": statistics.median(case_times),
        "machinery_overhead_fraction": 1.0 - sum(case_times) / walls[1],
        "outside_solves_fraction_median": statistics.median(outside),
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 cases instead of 16")
    parser.add_argument("--json", type=Path, default=None, help="write the numbers as JSON")
    args = parser.parse_args(argv)
    numbers = measure(args.quick)
    print(f"study scaling, {numbers['cases']} cases of {SOURCE} (plan + track each)")
    print(f"  1 worker   {numbers['wall_1_worker_s']:8.1f} s")
    print(f"  2 workers  {numbers['wall_2_workers_s']:8.1f} s   speed-up "
          f"{numbers['speedup_2_workers']:.2f}x (target >= 1.8x)")
    print(f"  identical results on both: {numbers['identical_results']}; parked "
          f"{numbers['parked']}/{numbers['cases']}")
    print(f"  median case {numbers['case_time_median_s']:.1f} s; study machinery overhead "
          f"{100 * numbers['machinery_overhead_fraction']:.1f} % of the 1-worker wall time; "
          f"time outside solver calls {100 * numbers['outside_solves_fraction_median']:.1f} % "
          f"of a case (median)")
    if args.json:
        args.json.write_text(json.dumps(numbers, indent=2) + "\n")
    return numbers


if __name__ == "__main__":
    main()
