"""A first plan in a fresh process: cold cache, warm cache, no cache, and a held Planner.

``semipark plan SCENARIO`` is run as a new process four ways, interleaved over ``--repeat``
rounds so that the machine's load affects each alike:

* ``empty``: a fresh cache directory (the problems are built and stored);
* ``warm``: the cache the first run filled (the problems are loaded);
* ``uncached``: ``SEMIPARK_NO_PLAN_CACHE=1`` (built in the process, as without a cache);

and, in this process, a held :class:`planner.Planner` planning the same task repeatedly
(``held``, its first plan not counted; without reuse, so that each is a plan). Each gets its
median wall time and CPU time (user + system of the child); the ratios to ``held`` and the
warm/uncached ratio are printed. Every run's plan summary (JSON, without its timing) must
equal the uncached run's: the cache changes no result.

The children write and read their bytecode in a cache of their own (``PYTHONPYCACHEPREFIX``
in the temporary directory, filled by one run before the rounds, whatever
``PYTHONDONTWRITEBYTECODE`` says here): an installed package has its ``.pyc`` files, and
compiling every module from source would be counted otherwise.

    python benchmarks/bench_cold.py [--scenario dock-alley] [--repeat 3] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

_TIMING_KEYS = ("solve_time_s",)


def _strip(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in summary.items() if k not in _TIMING_KEYS}


def _cli(scenario: str, env: dict[str, str], out: Path) -> tuple[float, float, dict[str, Any]]:
    """One ``semipark plan`` process: wall s, CPU s, its summary."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "scenarios.cli", "plan", scenario, "--out",
                    str(out), "--json", str(out / "plan.json")], check=True, env=env,
                   stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, json.loads((out / "plan.json").read_text())


def _held(scenario: str, repeat: int) -> tuple[list[float], list[float], dict[str, Any]]:
    from planner import Planner
    from scenarios import load
    from scenarios.io import plan_words
    from scenarios.spec.convert import plan_settings, plan_task

    sc = load(scenario)
    task, settings = plan_task(sc), plan_settings(sc)
    # no reuse: a held Planner would otherwise answer the same task again by certifying its
    # earlier plan (iterations 0), which is not what a first plan in a process does
    held = Planner(settings, reuse=False)
    held.plan(task)  # the first plan builds; not counted
    walls, cpus, summary = [], [], {}
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        result = held.plan(task)
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
        summary = plan_words.plan_json(result, *plan_words.limits(sc))  # as the CLI writes
    return walls, cpus, summary


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="dock-alley")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    times: dict[str, dict[str, list[float]]] = {
        k: {"wall": [], "cpu": []} for k in ("empty", "warm", "uncached", "held")}
    summaries: dict[str, list[dict[str, Any]]] = {k: [] for k in times}
    with tempfile.TemporaryDirectory() as tmp:
        base = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        base.update(PYTHONPATH=str(Path(__file__).resolve().parent.parent),
                    PYTHONPYCACHEPREFIX=str(Path(tmp) / "pycache"))
        _cli(args.scenario, {**base, "SEMIPARK_CACHE_DIR": str(Path(tmp) / "warmup")},
             Path(tmp) / "warmup-out")  # fills the bytecode cache
        for r in range(args.repeat):
            cache = Path(tmp) / f"cache{r}"
            runs = (("empty", {"SEMIPARK_CACHE_DIR": str(cache)}),
                    ("warm", {"SEMIPARK_CACHE_DIR": str(cache)}),
                    ("uncached", {"SEMIPARK_CACHE_DIR": str(cache),
                                  "SEMIPARK_NO_PLAN_CACHE": "1"}))
            for kind, extra in runs:
                out = Path(tmp) / f"{kind}{r}"
                wall, cpu, summary = _cli(args.scenario, {**base, **extra}, out)
                times[kind]["wall"].append(wall)
                times[kind]["cpu"].append(cpu)
                summaries[kind].append(_strip(summary))
        os.environ["SEMIPARK_CACHE_DIR"] = str(Path(tmp) / "held")
        walls, cpus, held = _held(args.scenario, max(args.repeat, 3))
        times["held"] = {"wall": walls, "cpu": cpus}
        summaries["held"].append(_strip(held))
    reference = summaries["uncached"][0]
    same = {k: all(s == reference for s in v) for k, v in summaries.items()}
    med = {k: {m: statistics.median(v[m]) for m in ("wall", "cpu")} for k, v in times.items()}
    print(f"semipark plan {args.scenario}: medians of {args.repeat} interleaved rounds "
          f"(loaded machine: compare the ratios)")
    print(f"{'run':<10}{'wall s':>9}{'cpu s':>9}{'wall/held':>11}{'cpu/held':>10}  same result")
    for k, m in med.items():
        print(f"{k:<10}{m['wall']:>9.2f}{m['cpu']:>9.2f}{m['wall'] / med['held']['wall']:>11.1f}"
              f"{m['cpu'] / med['held']['cpu']:>10.1f}  {same[k]}")
    print(f"warm / uncached: wall {med['warm']['wall'] / med['uncached']['wall']:.2f}, "
          f"cpu {med['warm']['cpu'] / med['uncached']['cpu']:.2f}")
    if args.json is not None:
        args.json.write_text(json.dumps({"scenario": args.scenario, "medians": med,
                                         "same_result": same, "times": times}, indent=2))
    if not all(same.values()):
        raise SystemExit("a run's plan differs from the uncached run's")


if __name__ == "__main__":
    main()
