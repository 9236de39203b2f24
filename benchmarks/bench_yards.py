"""Generated alley-dock yards through one held Planner: success, times, verdicts, invariances.

Every yard of :func:`scenarios.yardgen.generate_yards` is planned as it is (``base``), with its
two seeded relaxations (``relax-<kind>``: clearance lowered, apron deeper, an obstacle
removed, the hitch limit raised) and its mirror image about the slot's centre line
(``mirror``); every ``--moved-every``-th yard also rotated about the slot's entrance and
translated by up to 1 km (``moved``). All variants of a yard go in turn through the same held
:class:`planner.Planner` of one worker process (each worker holds one, built once on the
bundled ``dock-alley`` before any timed plan). A plan that has not answered after
``--timeout`` seconds of CPU time (the same work however loaded the machine is) is recorded as
``timeout``; its worker is stopped and replaced.

Printed, and written under ``--out`` (``plans.jsonl`` as the plans finish, ``plans.csv``,
``violations.csv``, ``summary.json``; ``tracks.csv`` with ``--track``):

* the success rate (a certified plan) over all plans and over the ``base`` yards;
* percentiles (p50/p95/max) of the wall time of the plans and of the verdicts (no plan);
* the verdict counts by status and by reason;
* every invariance violation (``mirror``/``moved`` against ``base``: the verdict differs, or
  both planned and the total length differs by more than 0.5 %) and every monotonicity
  violation (``base`` planned and a relaxation did not, or it planned more than 0.5 % longer).

``--track K`` then drives K planned ``base`` yards in closed loop through the normal pipeline
(:func:`scenarios.run_scenario`) with the trailer 10 % longer or shorter (alternately) and
2 cm / 0.2° measurement noise, and reports contact, parked, stopped for clearance, not parked,
and the driven clearance against the yard's clearance minus the tracking allowance (its least
value over the parked cases). Each start is first checked with the *true* vehicle (the
mismatched trailer): a start that already overlaps the yard is ``start_overlaps``, not driven
and not counted as contact.

Times are wall times on a machine that may be shared: read them as loaded (the CPU time of
each plan is recorded beside it).

    python benchmarks/bench_yards.py [--yards N] [--seed S] [--track K] [--base-only]
        [--track-only] [--workers W]
        [--timeout S] [--moved-every M] [--no-distance-map] [--out DIR] [--json PATH]
        [--summarise]
        [--compare DIR]

``--summarise`` prints and writes the summary of the records already in ``--out`` (a run cut
short keeps every finished plan); ``--compare DIR`` adds how the verdicts and lengths moved
against another run (the same seed and yards).
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import math
import multiprocessing as mp
import os
import sys
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

import numpy as np

from scenarios.yardgen import GeneratedYard, generate_yards, variant

LENGTH_TOLERANCE = 0.005
"""Relative length difference counted as a violation (0.5 %)."""
TRACK_MISMATCH = (1.1, 0.9)
"""Trailer wheelbase scales of the tracked cases, alternately."""
TRACK_NOISE = {"position_m": 0.02, "heading_deg": 0.2}
"""Measurement noise of the tracked cases."""
DEFAULT_ALLOWANCE_M = 0.1
"""The tracking allowance when the tracker settings have none (``clearance_allowance_m``)."""
WALL_FACTOR = 20.0
"""A timed-out item's wall limit, in multiples of its CPU limit (a stuck worker stops too)."""


# ---------------------------------------------------------------- worker side (own process)

def _plan_record(held: list[Any], scenario: Any) -> dict[str, Any]:
    """Plan one variant with the worker's held Planner (made once, kept for every case)."""
    from planner import Planner
    from scenarios import plan_settings, plan_task

    settings, task = plan_settings(scenario), plan_task(scenario)
    if not held:
        held.append(Planner(settings))
    elif held[0].settings != settings:  # same built problems, other settings
        held[0] = held[0].with_settings(settings)
    wall, cpu = time.perf_counter(), time.process_time()
    result = held[0].plan(task)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    legs = result.legs
    return {**_search_record(held[0], task, settings), "status": result.status,
            "success": bool(result.success),
            "length_m": float(sum(leg.length_m for leg in legs)) if result.success else None,
            "legs": "".join("F" if leg.direction == "forward" else "R" for leg in legs),
            "clearance_m": (float(result.clearance_m)
                            if result.success and math.isfinite(result.clearance_m) else None),
            "reason": result.reason, "time_s": wall, "cpu_s": cpu}


def _search_record(planner: Any, task: Any, settings: Any) -> dict[str, Any]:
    """The plan's search alone, after the plan (its funnel and map already held): status,
    expansions, CPU seconds (not part of the plan's time)."""
    from planner.manoeuvres import alley
    from planner.search import search_alley

    if task.yard is None or task.slot is None:
        return {}
    cpu = time.process_time()
    found = search_alley(task, alley.SEARCH_SETTINGS, settings.max_legs - 1,
                         planner.search_funnels)
    return {"search_status": found.status + (" proven" if found.proven else ""),
            "search_expanded": found.expanded, "search_cpu_s": time.process_time() - cpu}


def start_clearance(scenario: Any) -> float:
    """Signed distance of the *true* vehicle (the plant's lengths: the mismatched trailer) at
    the start to the scenario's yard (+inf without one): a start that overlaps already is not
    the closed loop's contact."""
    from scenarios import plant
    from scenarios.spec.yard_build import build_yard
    from vehicle.distance import yard_signed_distances

    yard = build_yard(scenario)
    if yard is None or yard.is_empty:
        return math.inf
    truck = plant(scenario)
    return float(yard_signed_distances(truck.state[None, :], truck.true_params, yard).min())


def _track_record(mapping: dict[str, Any]) -> dict[str, Any]:
    """Plan and drive one case through the normal pipeline; the driven clearance's verdicts.
    A start where the true vehicle already overlaps the yard is recorded as
    ``start_overlaps`` (not driven), never as contact."""
    from scenarios import load_mapping, run_scenario

    scenario = load_mapping(mapping, mapping["name"])
    t0 = time.perf_counter()
    allowance = float(getattr(scenario.tracker, "clearance_allowance_m", DEFAULT_ALLOWANCE_M))
    need = scenario.yard.clearance_m - allowance if scenario.yard is not None else math.nan
    at_start = start_clearance(scenario)
    if at_start < 0.0:
        return {"status": "start_overlaps", "parked": False, "contact": None,
                "driven_clearance_m": None, "required_clearance_m": need,
                "start_clearance_m": at_start, "clearance_kept": None, "nearest": None,
                "failed_checks": [],
                "reason": f"the true vehicle (trailer x{_trailer_scale(mapping):g}) overlaps the "
                          f"yard at the start by {-at_start:.3f} m: not driven",
                "time_s": time.perf_counter() - t0}
    outcome = run_scenario(scenario)
    report = outcome.tracking.clearance if outcome.tracking is not None else None
    driven = float(report.min_m) if report is not None else math.nan
    checks = outcome.tracking.checks if outcome.tracking is not None else {}
    return {"status": outcome.status, "parked": outcome.parked,
            "contact": bool(report.contact) if report is not None else None,
            "driven_clearance_m": driven if math.isfinite(driven) else None,
            "required_clearance_m": need,
            "start_clearance_m": at_start if math.isfinite(at_start) else None,
            "clearance_kept": bool(driven >= need) if report is not None else None,
            "nearest": report.obstacle if report is not None else None,
            "failed_checks": sorted(k for k, ok in checks.items() if not ok),
            "reason": outcome.reason, "time_s": time.perf_counter() - t0}


def _trailer_scale(mapping: dict[str, Any]) -> float:
    plant = mapping.get("plant") or {}
    return float((plant.get("mismatch") or {}).get("trailer_wheelbase_scale", 1.0))


def _run_job(held: list[Any], kind: str, mapping: dict[str, Any]) -> dict[str, Any]:
    from scenarios import load_mapping

    try:
        if kind == "plan":
            return _plan_record(held, load_mapping(mapping, mapping["name"]))
        return _track_record(mapping)
    except Exception as exc:  # a crash is a finding: record it, keep the worker
        return {"status": "crashed", "success": False,
                "reason": f"{type(exc).__name__}: {exc}", "time_s": None}


def _worker(conn: Connection, distance_map: bool = True) -> None:
    """A worker process: one held Planner, warmed up on the bundled dock (not timed), then
    jobs ``(kind, [(key, mapping), ...])`` answered one ``("done", key, record)`` each.
    ``distance_map`` False: the search without its distance map (``--no-distance-map``)."""
    from dataclasses import replace

    from planner.manoeuvres import alley
    from scenarios import load

    alley.SEARCH_SETTINGS = replace(alley.SEARCH_SETTINGS, distance_map=distance_map)

    held: list[Any] = []
    _plan_record(held, load("dock-alley"))
    conn.send(("ready", None, None))
    while True:
        job = conn.recv()
        if job is None:
            return
        kind, items = job
        for key, mapping in items:
            conn.send(("done", key, _run_job(held, kind, mapping)))


# ---------------------------------------------------------------- the pool (this process)

Item = tuple[tuple[str, str], dict[str, Any]]
"""((yard, variant), scenario mapping)."""
Job = tuple[str, list[Item]]
"""(kind "plan" or "track", its items, answered in turn by one worker)."""


def _cpu_seconds(pid: int) -> float | None:
    """CPU time (user + system, all threads) of a process so far; None without ``/proc``."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@dataclass
class _Worker:
    proc: Any
    conn: Connection
    since: float
    ready: bool = False
    job: Job | None = None
    cpu_since: float | None = None

    def mark(self) -> None:
        """An item starts now: its time limits count from here."""
        self.since = time.perf_counter()
        self.cpu_since = _cpu_seconds(self.proc.pid)

    def used(self) -> float:
        """CPU seconds of the current item (wall seconds where CPU time cannot be read)."""
        now = _cpu_seconds(self.proc.pid)
        if now is None or self.cpu_since is None:
            return time.perf_counter() - self.since
        return now - self.cpu_since


@dataclass
class _Pool:
    """Worker processes that each hold one Planner; a job's items run in turn in one worker,
    each within its kind's limit of CPU seconds, and of :data:`WALL_FACTOR` times as many wall
    seconds (else it is recorded as ``timeout`` and the worker is replaced; the job's other
    items go to the next free worker). CPU time, because on a shared machine a worker gets a
    varying share of a core: the limit is then the same amount of work in every run."""

    size: int
    timeouts: dict[str, float]
    warm_up_s: float = 900.0
    distance_map: bool = True
    workers: list[_Worker] = field(default_factory=list)

    def _spawn(self) -> _Worker:
        ctx = mp.get_context("spawn")
        mine, theirs = ctx.Pipe()
        proc = ctx.Process(target=_worker, args=(theirs, self.distance_map), daemon=True)
        proc.start()
        theirs.close()
        return _Worker(proc, mine, time.perf_counter())

    def _replace(self, w: _Worker) -> None:
        w.proc.kill()
        w.proc.join()
        self.workers[self.workers.index(w)] = self._spawn()

    def _fail_item(self, w: _Worker, queue: list[Job], status: str, reason: str,
                   on_record: Callable[[tuple[str, str], dict[str, Any]], None]) -> None:
        assert w.job is not None
        kind, items = w.job
        on_record(items[0][0], {"status": status, "success": False, "reason": reason,
                                "time_s": time.perf_counter() - w.since, "cpu_s": w.used()})
        if items[1:]:
            queue.insert(0, (kind, items[1:]))
        self._replace(w)

    def _receive(self, w: _Worker, on_record: Callable[..., None]) -> None:
        what, key, record = w.conn.recv()
        w.mark()
        if what == "ready":
            w.ready = True
            return
        assert w.job is not None
        on_record(key, record)
        rest = w.job[1][1:]
        w.job = (w.job[0], rest) if rest else None

    def run(self, jobs: Sequence[Job],
            on_record: Callable[[tuple[str, str], dict[str, Any]], None]) -> None:
        """Run every job; ``on_record((yard, variant), record)`` as each item finishes."""
        queue = list(jobs)
        if not self.workers:
            self.workers = [self._spawn() for _ in range(self.size)]
        while queue or any(w.job for w in self.workers):
            for w in self.workers:
                if w.ready and w.job is None and queue:
                    w.job = queue.pop(0)
                    w.mark()
                    w.conn.send(w.job)
            for conn in wait([w.conn for w in self.workers], timeout=1.0):
                w = next(w for w in self.workers if w.conn is conn)
                try:
                    self._receive(w, on_record)
                except (EOFError, OSError):  # the worker died (a solver crashed it)
                    if w.job is None:
                        raise RuntimeError("a worker died while warming up") from None
                    self._fail_item(w, queue, "crashed", "the worker process died", on_record)
            self._check_deadlines(queue, on_record)

    def _check_deadlines(self, queue: list[Job], on_record: Callable[..., None]) -> None:
        now = time.perf_counter()
        for w in list(self.workers):
            limit = self.timeouts[w.job[0]] if w.job is not None else math.inf
            if w.used() > limit or now - w.since > WALL_FACTOR * limit:
                self._fail_item(w, queue, "timeout", f"no answer in {limit:g} s of CPU time",
                                on_record)
            elif not w.ready and now - w.since > self.warm_up_s:
                raise RuntimeError(f"a worker did not warm up in {self.warm_up_s:g} s")

    def close(self) -> None:
        for w in self.workers:
            with contextlib.suppress(OSError):
                w.conn.send(None)
            w.proc.join(timeout=10)
            if w.proc.is_alive():
                w.proc.kill()
                w.proc.join()
        self.workers = []


# ---------------------------------------------------------------- the cases and the analysis

def plan_jobs(yards: Sequence[GeneratedYard], moved_every: int,
              base_only: bool = False) -> list[Job]:
    """One job per yard: ``base``, its two relaxations, ``mirror`` (and ``moved``); only
    ``base`` with ``base_only``."""
    jobs = []
    for y in yards:
        names = ["base"] if base_only else ["base", *(f"relax-{r}" for r in y.relaxations),
                                            "mirror"]
        if moved_every > 0 and y.index % moved_every == 0 and not base_only:
            names.append("moved")
        jobs.append(("plan", [((y.name, n), variant(y, n)) for n in names]))
    return jobs


def track_jobs(yards: Sequence[GeneratedYard], planned: Sequence[str], count: int) -> list[Job]:
    """``count`` planned base yards with the trailer ±10 % and noise, one job each."""
    jobs = []
    chosen = [y for y in yards if y.name in planned][:count]
    for i, y in enumerate(chosen):
        mapping = variant(y, "base")
        scale = TRACK_MISMATCH[i % len(TRACK_MISMATCH)]
        mapping["plant"] = {"mismatch": {"trailer_wheelbase_scale": scale},
                            "noise": dict(TRACK_NOISE), "seed": y.index}
        mapping["name"] = f"{y.name}-track"
        jobs.append(("track", [((y.name, f"track-trailer-x{scale:g}"), mapping)]))
    return jobs


def verdict(record: dict[str, Any]) -> str:
    """``planned`` for a certified plan, else the status (``infeasible``, ``timeout``, ...)."""
    return "planned" if record.get("success") else str(record["status"])


def _relative(a: float, b: float) -> float:
    return (a - b) / b


def violations(records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Invariance (``mirror``, ``moved``, ``translate``, ``rotate`` against ``base``) and
    monotonicity (``relax-*`` against ``base``) violations."""
    by_yard: dict[str, dict[str, dict[str, Any]]] = {}
    for r in records:
        by_yard.setdefault(r["yard"], {})[r["variant"]] = r
    out = []
    for yard, runs in by_yard.items():
        base = runs.get("base")
        if base is None:
            continue
        for name, r in runs.items():
            problem = _violation(name, base, r)
            if problem:
                out.append({"yard": yard, "variant": name, "violation": problem,
                            "base": verdict(base), "variant_verdict": verdict(r),
                            "base_length_m": base.get("length_m"),
                            "variant_length_m": r.get("length_m"),
                            "base_time_s": base.get("time_s"), "variant_time_s": r.get("time_s")})
    return out


def _violation(name: str, base: dict[str, Any], r: dict[str, Any]) -> str:
    both = verdict(base) == verdict(r) == "planned"
    if name.startswith("relax-"):
        if verdict(base) == "planned" and verdict(r) != "planned":
            return "monotonicity: the relaxation did not plan"
        if both and _relative(r["length_m"], base["length_m"]) > LENGTH_TOLERANCE:
            return (f"monotonicity: the relaxation is "
                    f"{100 * _relative(r['length_m'], base['length_m']):.2f} % longer")
        return ""
    if name == "base" or name.startswith("track"):
        return ""
    if verdict(base) != verdict(r):
        return "invariance: the verdict differs"
    if both and abs(_relative(r["length_m"], base["length_m"])) > LENGTH_TOLERANCE:
        return (f"invariance: the length differs by "
                f"{100 * _relative(r['length_m'], base['length_m']):+.2f} %")
    return ""


def percentiles(values: Sequence[float]) -> dict[str, float | int | None]:
    """n, p50, p95 and max of ``values`` (None when empty)."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"n": 0, "p50": None, "p95": None, "max": None}
    return {"n": int(v.size), "p50": float(np.percentile(v, 50)),
            "p95": float(np.percentile(v, 95)), "max": float(v.max())}


def summary(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Success rates, time percentiles, verdict counts and reasons, violations."""
    plans = [r for r in records if not r["variant"].startswith("track")]
    base = [r for r in plans if r["variant"] == "base"]
    planned = [r for r in plans if verdict(r) == "planned"]
    answered = [r for r in plans if verdict(r) not in ("planned", "timeout", "crashed")]
    found = violations(plans)
    return {
        "plans": len(plans), "yards": len(base),
        "success_rate": len(planned) / len(plans) if plans else None,
        "base_success_rate": (sum(verdict(r) == "planned" for r in base) / len(base)
                              if base else None),
        "plan_time_s": percentiles([r["time_s"] for r in planned]),
        "verdict_time_s": percentiles([r["time_s"] for r in answered]),
        "plan_cpu_s": percentiles([r.get("cpu_s") for r in planned]),
        "verdict_cpu_s": percentiles([r.get("cpu_s") for r in answered]),
        "cpu_over_wall": (sum(r.get("cpu_s") or 0.0 for r in planned + answered)
                          / max(1e-9, sum(r["time_s"] for r in planned + answered))),
        "verdicts": dict(Counter(verdict(r) for r in plans).most_common()),
        "reasons": dict(Counter(_short(r["reason"]) for r in plans
                                if verdict(r) != "planned").most_common()),
        "invariance_violations": sum(v["violation"].startswith("invariance") for v in found),
        "monotonicity_violations": sum(v["violation"].startswith("monoton") for v in found),
        "violations": found,
    }


def _short(reason: str) -> str:
    """A reason without its numbers, so equal kinds of verdict count together."""
    words = []
    for word in str(reason).split():
        words.append("#" if any(ch.isdigit() for ch in word) else word)
    return " ".join(words)[:160]


def track_summary(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Contact, parked, and the driven clearance against clearance − allowance."""
    tracks = [r for r in records if r["variant"].startswith("track")]
    parked = [r for r in tracks if r.get("parked")]
    kept = [r["driven_clearance_m"] for r in parked if r.get("driven_clearance_m") is not None]
    return {"cases": len(tracks), "parked": len(parked),
            "driven": sum(r.get("contact") is not None for r in tracks),
            "contact": sum(bool(r.get("contact")) for r in tracks),
            "start_overlaps": sum(r["status"] == "start_overlaps" for r in tracks),
            "stopped_for_clearance": sum(r["status"] == "stopped_for_clearance"
                                         for r in tracks),
            "not_parked": sum(r["status"] == "not_parked" for r in tracks),
            "parked_below_required_clearance": sum(r.get("clearance_kept") is False
                                                   for r in parked),
            "parked_min_driven_clearance_m": min(kept) if kept else None,
            "statuses": dict(Counter(str(r["status"]) for r in tracks).most_common()),
            "driven_clearance_m": percentiles([r.get("driven_clearance_m") for r in tracks])}


_COLUMNS = ("yard", "variant", "status", "success", "length_m", "legs", "clearance_m", "time_s",
            "cpu_s", "stall_width_m", "apron_depth_m", "neighbours", "posts", "start_kind",
            "start_side", "reason")
_TRACK_COLUMNS = ("yard", "variant", "status", "parked", "contact", "driven_clearance_m",
                  "required_clearance_m", "start_clearance_m", "clearance_kept", "nearest",
                  "failed_checks", "time_s", "reason")


def _write_csv(path: Path, rows: Sequence[dict[str, Any]], columns: Sequence[str]) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns), extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: row.get(k) for k in columns})


def _fmt(p: dict[str, Any]) -> str:
    if not p["n"]:
        return "n 0"
    return f"n {p['n']}, p50 {p['p50']:.2f} s, p95 {p['p95']:.2f} s, max {p['max']:.2f} s"


def print_summary(s: dict[str, Any], t: dict[str, Any] | None) -> None:
    """The summary as text."""
    print(f"\n{s['yards']} yards, {s['plans']} plans (one held Planner per worker)")
    print(f"success rate: {100 * (s['success_rate'] or 0):.1f} % of plans, "
          f"{100 * (s['base_success_rate'] or 0):.1f} % of base yards")
    print(f"plans:    wall {_fmt(s['plan_time_s'])}; CPU {_fmt(s['plan_cpu_s'])}")
    print(f"verdicts: wall {_fmt(s['verdict_time_s'])}; CPU {_fmt(s['verdict_cpu_s'])} "
          f"(timeouts and crashes not included)")
    print(f"CPU / wall over the timed plans: {s['cpu_over_wall']:.2f} (below 1: a loaded machine)")
    print("verdicts: " + ", ".join(f"{k} {v}" for k, v in s["verdicts"].items()))
    for reason, n in s["reasons"].items():
        print(f"  {n:4d} x {reason}")
    print(f"invariance violations: {s['invariance_violations']}, "
          f"monotonicity violations: {s['monotonicity_violations']}")
    for v in s["violations"]:
        lengths = f"{v['base_length_m'] or float('nan'):.2f} m vs " \
                  f"{v['variant_length_m'] or float('nan'):.2f} m"
        print(f"  {v['yard']} {v['variant']:<16s} {v['violation']}: base {v['base']}, "
              f"variant {v['variant_verdict']} ({lengths}; "
              f"{v['base_time_s'] or float('nan'):.1f} s vs "
              f"{v['variant_time_s'] or float('nan'):.1f} s)")
    if t is not None:
        print(f"\ntracked {t['cases']} (trailer ±10 %, 2 cm / 0.2° noise), driven "
              f"{t.get('driven', t['cases'])}: parked {t['parked']}, "
              f"contact {t['contact']}, parked below clearance − allowance "
              f"{t['parked_below_required_clearance']}; driven clearance "
              f"{_fmt(t['driven_clearance_m']).replace(' s', ' m')}")
        least = t.get("parked_min_driven_clearance_m")
        print(f"  start overlaps (true vehicle) {t.get('start_overlaps', 0)}, stopped for "
              f"clearance {t.get('stopped_for_clearance', 0)}, not parked "
              f"{t.get('not_parked', 0)}; least driven clearance of a parked case "
              + ("—" if least is None else f"{least:.3f} m"))
        print("  statuses: " + ", ".join(f"{k} {v}" for k, v in t["statuses"].items()))


def read_records(path: Path) -> list[dict[str, Any]]:
    """The records of a (possibly unfinished) run's ``plans.jsonl``; a torn last line is
    skipped."""
    records = []
    for line in path.read_text().splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return records


def compare(before: Sequence[dict[str, Any]],
            after: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Verdicts and lengths of the same (yard, variant) in two runs (e.g. before and after a
    planner change): how many kept, gained or lost a plan, and the length ratios where both
    planned (``one_cusp_longer``: after > 0.5 % longer where before was one cusp, ``FR``)."""
    old = {(r["yard"], r["variant"]): r for r in before}
    pairs = [(old[(r["yard"], r["variant"])], r) for r in after
             if (r["yard"], r["variant"]) in old]
    both = [(a, b) for a, b in pairs if verdict(a) == verdict(b) == "planned"]
    ratios = [b["length_m"] / a["length_m"] for a, b in both]
    return {"pairs": len(pairs), "both_planned": len(both),
            "gained": sum(verdict(a) != "planned" == verdict(b) for a, b in pairs),
            "lost": sum(verdict(a) == "planned" != verdict(b) for a, b in pairs),
            "length_ratio": percentiles(ratios),
            "length_ratio_min": min(ratios) if ratios else None,
            "one_cusp_longer": [f"{b['yard']} {b['variant']}" for a, b in both
                                if a.get("legs") == "FR"
                                and b["length_m"] > a["length_m"] * (1 + LENGTH_TOLERANCE)]}


def run(args: argparse.Namespace) -> tuple[list[dict[str, Any]], dict[str, Any],
                                           dict[str, Any] | None]:
    """Generate, plan (and track), streaming each record to ``plans.jsonl``."""
    args.out.mkdir(parents=True, exist_ok=True)
    yards = generate_yards(args.yards, args.seed)
    features = {y.name: y.features for y in yards}
    records: list[dict[str, Any]] = []
    stream = (args.out / "plans.jsonl").open("w")

    def keep(key: tuple[str, str], record: dict[str, Any]) -> None:
        row = {"yard": key[0], "variant": key[1], **features[key[0]], **record}
        records.append(row)
        stream.write(json.dumps(row) + "\n")
        stream.flush()
        print(f"{key[0]} {key[1]:<18s} {verdict(row):<12s} "
              f"{row.get('length_m') or float('nan'):7.2f} m {row.get('time_s') or 0:7.2f} s",
              flush=True)

    pool = _Pool(args.workers, {"plan": args.timeout, "track": args.track_timeout},
                 distance_map=not args.no_distance_map)
    try:
        if args.track_only:  # each tracked case plans its yard itself
            planned = [y.name for y in yards]
        else:
            pool.run(plan_jobs(yards, args.moved_every, args.base_only), keep)
            planned = [r["yard"] for r in records if r["variant"] == "base" and r["success"]]
        if args.track:
            pool.run(track_jobs(yards, planned, args.track), keep)
    finally:
        pool.close()
        stream.close()
    return records, summary(records), track_summary(records) if args.track else None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--yards", type=int, default=100, help="generated yards (default 100)")
    ap.add_argument("--seed", type=int, default=0, help="the yard set's seed")
    ap.add_argument("--track", type=int, default=0, metavar="K",
                    help="also drive K planned base yards in closed loop")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (one Planner each)")
    ap.add_argument("--timeout", type=float, default=180.0,
                    help="CPU seconds a plan may take (then: timeout)")
    ap.add_argument("--track-timeout", type=float, default=900.0,
                    help="CPU seconds a tracked case may take")
    ap.add_argument("--moved-every", type=int, default=4,
                    help="every M-th yard also rotated and translated (0: none)")
    ap.add_argument("--base-only", action="store_true",
                    help="plan only the base yards (no relaxations, mirror, moved): to "
                         "choose the --track cases sooner")
    ap.add_argument("--track-only", action="store_true",
                    help="no plan stage: track the first K base yards (each case plans its "
                         "yard; one that does not plan is counted, not driven)")
    ap.add_argument("--no-distance-map", action="store_true",
                    help="plan with the search's heuristic without its distance map")
    ap.add_argument("--out", type=Path, default=Path("out/bench_yards"), help="result directory")
    ap.add_argument("--json", type=Path, help="also write the summary here (for run_all)")
    ap.add_argument("--summarise", action="store_true",
                    help="plan nothing: summarise the records already in --out/plans.jsonl")
    ap.add_argument("--compare", type=Path, metavar="DIR",
                    help="also compare with another run's DIR/plans.jsonl (e.g. 'before')")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    if args.summarise:
        records = read_records(args.out / "plans.jsonl")
        s = summary(records)
        t = track_summary(records) if any(r["variant"].startswith("track")
                                          for r in records) else None
    else:
        records, s, t = run(args)
    s["wall_s"] = time.perf_counter() - t0
    if args.compare:
        s["compare"] = compare(read_records(args.compare / "plans.jsonl"), records)
    s["args"] = {k: str(v) for k, v in vars(args).items()}
    _write_csv(args.out / "plans.csv", [r for r in records if r["variant"] in
                                         ("base", "mirror", "moved")
                                         or r["variant"].startswith("relax")], _COLUMNS)
    _write_csv(args.out / "violations.csv", s["violations"],
               ("yard", "variant", "violation", "base", "variant_verdict", "base_length_m",
                "variant_length_m", "base_time_s", "variant_time_s"))
    if t is not None:
        _write_csv(args.out / "tracks.csv", [r for r in records
                                             if r["variant"].startswith("track")], _TRACK_COLUMNS)
    numbers = {**s, "tracking": t}
    (args.out / "summary.json").write_text(json.dumps(numbers, indent=2))
    if args.json:
        args.json.write_text(json.dumps(numbers, indent=2))
    print_summary(s, t)
    if args.compare:
        c = s["compare"]
        print(f"\nagainst {args.compare}: {c['pairs']} same cases, {c['both_planned']} planned "
              f"in both, {c['gained']} gained a plan, {c['lost']} lost one; length after / "
              f"before {_fmt(c['length_ratio']).replace(' s', '')}, min "
              f"{c['length_ratio_min']}; one-cusp plans now > 0.5 % longer: "
              f"{', '.join(c['one_cusp_longer']) or 'none'}")
    print(f"\nwall {s['wall_s']:.0f} s; results in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
