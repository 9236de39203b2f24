"""Study scaling: the same cases on 1 and 2 local workers, side by side in one run.

    python benchmarks/bench_study.py [--quick] [--json PATH]
    python benchmarks/bench_study.py --solvers rti,rti-c     # time per case, per solver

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

from scenarios.jobs.pipeline import run_case
from scenarios.jobs.study import build_cases, parse_vary, run_study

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


def solver_comparison(solvers: tuple[str, ...], quick: bool = False) -> dict[str, Any]:
    """The same cases tracked with each solver, on one worker, the solvers alternating case
    by case (machine load hits all alike): time per case and the share of a case spent
    outside the controller (plant integration, references, metrics, planning around its NLP)."""
    if "rti-c" in solvers:  # compile (or find in the cache) before any case is timed
        from scenarios.spec.convert import tracker_settings
        from scenarios.spec.loader import load
        from tracker.nmpc import NmpcTracker

        scenario = load(SOURCE, ("tracker.solver=rti-c",))
        NmpcTracker(scenario.vehicle_params(), tracker_settings(scenario))
    varies = (["start.heading_deg=0,30", "start.x_m=-12,-8"] if quick else
              ["start.heading_deg=0:30:4", "start.x_m=-13,-11,-9,-7"])
    varies.append("tracker.solver=" + ",".join(solvers))
    cases = build_cases(SOURCE, (), [parse_vary(v) for v in varies])
    with tempfile.TemporaryDirectory() as tmp:
        records = run_study(SOURCE, cases, Path(tmp), run_case, workers=1)
    out: dict[str, Any] = {"cases_per_solver": len(cases) // len(solvers), "solvers": {}}
    for solver in solvers:
        mine = [r for r in records if f"tracker.solver={solver}" in r["overrides"]]
        case_s = [r["time_s"] for r in mine]
        nmpc_s = [r.get("solve_time_total_s", 0.0) for r in mine]
        plan_s = [r["plan"]["solve_time_s"] for r in mine]
        out["solvers"][solver] = {
            "case_time_median_s": statistics.median(case_s),
            "case_time_mean_s": statistics.fmean(case_s),
            "nmpc_time_mean_s": statistics.fmean(nmpc_s),
            "outside_controller_fraction_median": statistics.median(
                [1.0 - n / t for n, t in zip(nmpc_s, case_s, strict=True)]),
            "outside_solvers_fraction_median": statistics.median(
                [1.0 - (n + q) / t for n, q, t in zip(nmpc_s, plan_s, case_s, strict=True)]),
            "parked": sum(bool(r["parked"]) for r in mine),
        }
    return out


def _print_comparison(numbers: dict[str, Any]) -> None:
    print(f"solvers side by side, {numbers['cases_per_solver']} cases each on 1 worker, "
          f"alternating")
    print(f"  {'solver':8s} {'case median s':>13s} {'case mean s':>11s} {'NMPC mean s':>11s} "
          f"{'outside NMPC':>12s} {'outside solvers':>15s} {'parked':>6s}")
    base = None
    for solver, r in numbers["solvers"].items():
        base = base or r["case_time_mean_s"]
        print(f"  {solver:8s} {r['case_time_median_s']:13.2f} {r['case_time_mean_s']:11.2f} "
              f"{r['nmpc_time_mean_s']:11.2f} {100 * r['outside_controller_fraction_median']:11.1f}"
              f"% {100 * r['outside_solvers_fraction_median']:14.1f}% {r['parked']:6d}   "
              f"({r['case_time_mean_s'] / base:.3f}x the first's time per case)")


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 cases instead of 16")
    parser.add_argument("--json", type=Path, default=None, help="write the numbers as JSON")
    parser.add_argument("--solvers", default=None, metavar="A,B",
                        help="instead: the same cases with each tracker solver, e.g. rti,rti-c")
    args = parser.parse_args(argv)
    if args.solvers:
        numbers = solver_comparison(tuple(args.solvers.split(",")), args.quick)
        _print_comparison(numbers)
        if args.json:
            args.json.write_text(json.dumps(numbers, indent=2) + "\n")
        return numbers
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
