"""The search front end (planner.search) beside the hand seeds, with a held Planner.

For each scenario, in one run and side by side: a held Planner (``reuse=False``, so every plan
is made afresh; its built solvers and the search's funnel are kept) plans the task
``--repeats`` times with the search's path as the first seed source
(``planner.manoeuvres.alley.search_seeds`` before ``hand_seeds``) and with the hand seeds
alone; it prints the
status, the length, the legs, the median wall time of each and their ratio. Then the search
alone, with its distance map and without (status, expansions, time of each, side by side, with
a funnel cache as a held Planner has: the first call builds the funnel and the map, the
repeats are timed), and a held Planner's reuse: the task planned once, then
relaxed (clearance 0.05 m lower), the relaxed
plan's time and whether it reused the certified one. Timings on a shared machine are loaded:
compare the ratios.

    python benchmarks/bench_search.py [--scenarios NAME ...] [--repeats K] [--json PATH]
        [--max-nodes N] [--no-distance-map] [--set KEY=VALUE ...]

``--max-nodes`` is the search-alone rows' budget (default the plan's), ``--no-distance-map``
plans without the map, ``--set`` overrides scenario keys (as ``semipark plan --set``).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from planner import Planner
from planner.manoeuvres import alley
from planner.search import search_alley
from scenarios import load, plan_settings, plan_task


def _timed(planner: Planner, task: Any, repeats: int, sources: tuple) -> tuple[Any, float]:
    times, res = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = alley.plan_alley(task, planner.problems, sources)
        times.append(time.perf_counter() - t0)
    return res, statistics.median(times)


def _search_alone(task: Any, max_legs: int, max_nodes: int, repeats: int
                  ) -> dict[str, Any]:
    """The search with and without its distance map, side by side (median of ``repeats``
    calls after one that builds the funnel and the map)."""
    out: dict[str, Any] = {}
    for label, on in (("map", True), ("no_map", False)):
        cfg = replace(alley.SEARCH_SETTINGS, max_nodes=max_nodes, distance_map=on)
        cache: dict[Any, Any] = {}
        t0 = time.perf_counter()
        found = search_alley(task, cfg, max_legs - 1, cache)
        first = time.perf_counter() - t0
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            found = search_alley(task, cfg, max_legs - 1, cache)
            times.append(time.perf_counter() - t0)
        out[label] = {"status": found.status + (" proven" if found.proven else ""),
                      "expanded": found.expanded, "legs": len(found.legs),
                      "length_m": found.length_m, "cost": found.cost,
                      "heuristic_start_m": found.heuristic_start_m,
                      "clearance_m": found.clearance_m, "first_s": first,
                      "time_s": statistics.median(times)}
    m, n = out["map"], out["no_map"]
    out["expanded_ratio"] = m["expanded"] / n["expanded"] if n["expanded"] else math.nan
    out["time_ratio"] = m["time_s"] / n["time_s"]
    return out


def _side_by_side(name: str, repeats: int, max_nodes: int,
                  overrides: list[str]) -> dict[str, Any]:
    sc = load(name, tuple(overrides))
    task, settings = plan_task(sc), plan_settings(sc)
    row: dict[str, Any] = {"scenario": name, "set": overrides}
    for label, sources in (("search", (alley.search_seeds, alley.hand_seeds)),
                           ("hand", (alley.hand_seeds,))):
        planner = Planner(settings, reuse=False)
        alley.plan_alley(task, planner.problems, sources)  # builds the solvers: not timed
        res, median = _timed(planner, task, repeats, sources)
        row[label] = {"status": res.status, "length_m": res.length_m, "legs": len(res.legs),
                      "median_s": median, "iterations": res.iterations}
    row["ratio_search_over_hand"] = row["search"]["median_s"] / row["hand"]["median_s"]
    row["search_alone"] = _search_alone(task, settings.max_legs, max_nodes, repeats)
    held = Planner(settings)
    strict = held.plan(task)
    assert task.yard is not None
    relaxed = replace(task, yard=replace(task.yard, clearance_m=task.yard.clearance_m - 0.05))
    t0 = time.perf_counter()
    again = held.plan(relaxed)
    row["reuse"] = {"strict": strict.status, "relaxed": again.status,
                    "reused": bool(again.verdict_details.get("reused")),
                    "length_change": again.length_m / strict.length_m - 1.0,
                    "time_s": time.perf_counter() - t0}
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=["dock-alley", "dock-alley-pullup"])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--max-nodes", type=int, default=alley.SEARCH_NODES,
                        help="the search-alone rows' expansion budget")
    parser.add_argument("--no-distance-map", action="store_true",
                        help="plan with the search's heuristic without its distance map")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scenario key (repeatable)")
    args = parser.parse_args()
    if args.no_distance_map:
        alley.SEARCH_SETTINGS = replace(alley.SEARCH_SETTINGS, distance_map=False)
    rows = [_side_by_side(name, args.repeats, args.max_nodes, args.set)
            for name in args.scenarios]
    for r in rows:
        s, h = r["search"], r["hand"]
        print(f"{r['scenario']}: search-seeded {s['status']} {s['length_m']:.2f} m "
              f"{s['legs']} legs {s['median_s']:.2f} s | hand seeds {h['status']} "
              f"{h['length_m']:.2f} m {h['legs']} legs {h['median_s']:.2f} s | ratio "
              f"{r['ratio_search_over_hand']:.2f}")
        a = r["search_alone"]
        for label in ("map", "no_map"):
            x = a[label]
            print(f"  search alone, {label.replace('_', ' ')}: {x['status']}, {x['expanded']} "
                  f"expansions, {x['legs']} legs, {x['length_m']:.2f} m, h(start) "
                  f"{x['heuristic_start_m']:.2f} m, {x['time_s']:.2f} s (first "
                  f"{x['first_s']:.2f} s)")
        print(f"  map / no map: expansions {a['expanded_ratio']:.2f}, time "
              f"{a['time_ratio']:.2f}")
        u = r["reuse"]
        print(f"  held reuse: relaxed {u['relaxed']}, reused {u['reused']}, length change "
              f"{100 * u['length_change']:+.3f} %, {u['time_s']:.2f} s")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=2, default=float))


if __name__ == "__main__":
    main()
