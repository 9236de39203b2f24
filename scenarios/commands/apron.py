"""``semipark apron``: the smallest apron depth at which this rig docks in this stall layout.

The yard designer's question. Each probe sets ``yard.apron_depth_m`` and plans the alley dock
(certified: radius, sharpness, hitch and clearance along the whole motion, by the planner);
the depth is bisected to :data:`TOLERANCE_M` between the shallowest apron the start pose fits
in (or ``--low-m``) and ``--limit-m``. The probes share one held :class:`planner.Planner`,
which certifies the manoeuvres it certified before on each new depth first: a plan for a
shallower apron is a plan for a deeper one, and often for a slightly shallower one too, so
such a probe costs a certificate instead of a plan and the bisection is monotone. Beside it: the
depth the paper manoeuvre needs (its certified plan at the limit depth, how far any body
reaches in front of the entrance line, plus the clearance) and the rule of thumb
2 × overall rig length + 2 m.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from planner import Planner, PlanResult, plan, planner_for
from planner.settings import Manoeuvre, PlanSettings, PlanTask
from scenarios.commands.arguments import add_output_arguments, add_scenario_arguments
from scenarios.io.outputs import check_writable_file, prepare_out_dir, write_json
from scenarios.io.progress import Progress, add_progress_argument, planner_progress
from scenarios.plots.plan import leg_states
from scenarios.spec.convert import plan_settings, plan_task
from scenarios.spec.errors import InputError
from scenarios.spec.loader import load
from scenarios.spec.schema import Scenario
from vehicle.geometry import tractor_corners, trailer_corners
from vehicle.params import VehicleParams

__all__ = ["TOLERANCE_M", "HeldPlanner", "Probe", "add_arguments", "bisect_depth", "paper_depth_m",
           "probe_depth", "rig_length_m", "run"]

TOLERANCE_M = 0.25
"""Bisection stops when the bracket is at most this wide [m]."""
DEFAULT_LIMIT_M = 60.0
"""Deepest apron tried unless ``--limit-m`` says otherwise [m]."""
PAPER_PROBE_DEPTH_M = 150.0
"""The paper manoeuvre is planned in an apron at least this deep (its reach is measured, so
the apron only must not get in its way)."""
PAPER_STOP_MARGIN_M = 1.3
"""Least stop margin of the paper probe: its straight reverse is certified with the
straightened trailer's heading tolerance, which a trailer stopping close to the back wall
cannot keep clear (as in ``paper-yard``); where it stops does not change its reach in front."""


@dataclasses.dataclass(frozen=True)
class Probe:
    """One apron depth tried: the plan's status, total length and leg count."""

    apron_depth_m: float
    status: str
    length_m: float | None
    legs: int
    result: PlanResult | None = dataclasses.field(default=None, repr=False)
    scenario: Scenario | None = dataclasses.field(default=None, repr=False)
    reason: str = ""

    @property
    def ok(self) -> bool:
        """A certified plan at this depth."""
        return self.status == "solved"

    def as_json(self) -> dict[str, Any]:
        """The JSON form: {apron_depth_m, status, length_m, legs}."""
        return {"apron_depth_m": self.apron_depth_m, "status": self.status,
                "length_m": self.length_m, "legs": self.legs}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the scenario, ``--set``, ``--json``, ``--out``, ``--limit-m``, ``--low-m`` and
    ``--progress``."""
    add_scenario_arguments(parser)
    add_output_arguments(parser, "write the result as JSON to PATH",
                         "directory for the figure of the manoeuvre at the minimum")
    parser.add_argument("--limit-m", type=float, default=DEFAULT_LIMIT_M, metavar="M",
                        help=f"deepest apron tried (default {DEFAULT_LIMIT_M:g} m)")
    parser.add_argument("--low-m", type=float, default=None, metavar="M",
                        help="shallowest apron assumed too shallow (default: where the start "
                             "pose just fits)")
    add_progress_argument(parser)


def rig_length_m(params: VehicleParams) -> float:
    """Overall length of the straight rig, tractor front to trailer rear [m]."""
    _, a, L1 = params.lengths
    axle = a - L1  # trailer axle behind the tractor rear axle (tractor frame)
    front = max(params.tractor.front_m, axle + params.trailer.front_m)
    rear = min(-params.tractor.rear_overhang_m, axle - params.trailer.rear_overhang_m)
    return float(front - rear)


def _reach_m(scenario: Scenario, states: np.ndarray) -> float:
    """How far any body point reaches in front of the slot's entrance line [m]."""
    params = scenario.vehicle_params()
    sl = scenario.slot
    d = np.array([math.cos(math.radians(sl.heading_deg)), math.sin(math.radians(sl.heading_deg))])
    pts = np.concatenate([tractor_corners(states, params), trailer_corners(states, params)])
    return float(np.max((pts[..., 0] - sl.x_m) * d[0] + (pts[..., 1] - sl.y_m) * d[1]))


def _with_depth(source: str, overrides: tuple[str, ...], depth: float) -> Scenario:
    return load(source, (*overrides, f"yard.apron_depth_m={depth:.6f}"))


class HeldPlanner:
    """One :class:`planner.Planner` held across the probes (made on the first), which
    certifies the plans it certified before on each new task first, and how far each of
    those plans reaches in front of the entrance line.

    A plan reaching ``r`` m out cannot keep the clearance ``c`` from an apron wall closer
    than ``r + c`` (its sampled bodies would be too near), so when no plan held fits that
    way the probe is planned without certifying them first (they stay held for the next).
    """

    def __init__(self) -> None:
        self.planner: Planner | None = None
        self.reaches: list[float] = []

    def plan(self, task: PlanTask, settings: PlanSettings, scenario: Scenario) -> PlanResult:
        """Plan ``task`` (``scenario``'s, whose apron is the one probed)."""
        if self.planner is None:
            self.planner = Planner(settings, planner_for(settings).solvers)
        assert scenario.yard is not None and scenario.yard.apron_depth_m is not None
        room = scenario.yard.apron_depth_m - scenario.yard.clearance_m
        held = self.planner.certified_alleys
        if any(reach <= room for reach in self.reaches):
            result = self.planner.plan(task)
        else:
            saved = held[:]
            held.clear()
            result = self.planner.plan(task)
            held.extend(saved)
        if result.success and not result.verdict_details.get("reused") and result.legs:
            states = leg_states(result, scenario.vehicle.tractor_wheelbase_m)
            self.reaches.append(_reach_m(scenario, states))
        return result


def probe_depth(source: str, overrides: tuple[str, ...], depth: float, manoeuvre: Manoeuvre,
                held: HeldPlanner | None = None) -> Probe:
    """Plan ``manoeuvre`` with the apron at ``depth``; an apron the start does not fit in is a
    failed probe (status ``start_blocked``), not an input error. ``held``: the Planner kept
    across the probes (:class:`HeldPlanner`); None: one-shot."""
    try:
        scenario = _with_depth(source, overrides, depth)
    except InputError as exc:
        return Probe(depth, "start_blocked", None, 0, reason=str(exc))
    task, settings = _task(scenario, manoeuvre)
    result = plan(task, settings) if held is None else held.plan(task, settings, scenario)
    length = float(sum(leg.length_m for leg in result.legs)) if result.legs else None
    return Probe(depth, result.status, length if result.success else None,
                 len(result.legs) if result.success else 0, result, scenario, result.reason)


def _task(scenario: Scenario, manoeuvre: Manoeuvre) -> tuple[PlanTask, PlanSettings]:
    task = plan_task(scenario)
    if manoeuvre == "paper" and scenario.goal is None:
        task = dataclasses.replace(task, goal_xy=_paper_goal(scenario))
    return task, dataclasses.replace(plan_settings(scenario), manoeuvre=manoeuvre)


def _paper_goal(scenario: Scenario) -> tuple[float, float]:
    """A goal for the paper manoeuvre when the scenario has none (an alley-dock scenario): on
    the slot line, one R_min farther out than the start — where a quarter turn from a start
    parallel to the dock face meets the line."""
    sl, st = scenario.slot, scenario.start
    h = math.radians(sl.heading_deg)
    station = (st.x_m - sl.x_m) * math.cos(h) + (st.y_m - sl.y_m) * math.sin(h)
    out = station + scenario.planner.min_radius_m
    return sl.x_m + out * math.cos(h), sl.y_m + out * math.sin(h)


def bisect_depth(probe: Callable[[float], Probe], low: float, high: float,
                 tol: float = TOLERANCE_M) -> tuple[float | None, list[Probe]]:
    """The smallest working depth to within ``tol`` in (low, high], and every probe in order.

    ``high`` is probed first: when it fails, (None, [that probe]). ``low`` is taken as failing
    without a probe.
    """
    probes = [probe(high)]
    if not probes[-1].ok:
        return None, probes
    lo, hi = low, high
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        probes.append(probe(mid))
        lo, hi = (lo, mid) if probes[-1].ok else (mid, hi)
    return hi, probes


def paper_depth_m(source: str, overrides: tuple[str, ...], limit: float) -> tuple[float | None,
                                                                                  Probe]:
    """Apron the paper manoeuvre needs: its certified plan (legs: forward with straightening,
    straight reverse) in an apron of max(limit, :data:`PAPER_PROBE_DEPTH_M`), its farthest
    body point in front of the entrance line plus the yard's clearance (stopping at least
    :data:`PAPER_STOP_MARGIN_M` before the back wall). None when it does not plan. Without a
    goal in the scenario the forward leg ends on the slot line one R_min beyond the start's
    station."""
    margin = max(load(source, overrides).tracker.stop_margin_m, PAPER_STOP_MARGIN_M)
    pr = probe_depth(source, (*overrides, f"tracker.stop_margin_m={margin}"),
                max(limit, PAPER_PROBE_DEPTH_M), "paper")
    if not pr.ok or pr.result is None or pr.scenario is None or not pr.result.legs:
        return None, pr
    scenario = pr.scenario
    assert scenario.yard is not None
    states = leg_states(pr.result, scenario.vehicle.tractor_wheelbase_m)
    return _reach_m(scenario, states) + scenario.yard.clearance_m, pr


def _check_input(source: str, scenario: Scenario, args: argparse.Namespace) -> None:
    yard = scenario.yard
    if yard is None or yard.apron_depth_m is None:
        raise InputError(f"{source}: yard.apron_depth_m: semipark apron varies the apron depth, "
                         f"but the scenario has no yard apron; allowed: a yard: section with "
                         f"apron_depth_m and apron_half_width_m (not boundary)")
    for name in ("limit_m", "low_m"):
        value = getattr(args, name)
        if value is not None and (not math.isfinite(value) or value <= 0):
            raise InputError(f"--{name.replace('_', '-')} must be a finite depth > 0 m, "
                             f"got {value}")
    if args.low_m is not None and args.low_m >= args.limit_m:
        raise InputError(f"--low-m ({args.low_m}) must be below --limit-m ({args.limit_m})")


def _default_low(scenario: Scenario) -> float:
    """The shallowest apron the start pose fits in (its bodies plus the clearance)."""
    assert scenario.yard is not None
    s = scenario.start
    th0 = math.radians(s.heading_deg)
    start = np.array([[s.x_m, s.y_m, th0, th0 - math.radians(s.hitch_deg), 0.0]])
    return max(TOLERANCE_M, _reach_m(scenario, start) + scenario.yard.clearance_m)


def run(args: argparse.Namespace) -> int:
    """Bisect the apron depth; exit 0 with a minimum, 1 when none up to the limit works."""
    from scenarios.plots.plan import write_plan_figures

    source, overrides = args.scenario, tuple(args.overrides)
    scenario = load(source, overrides)
    _check_input(source, scenario, args)
    out = prepare_out_dir(args.out)
    json_path = check_writable_file(args.json) if args.json else None
    limit = float(args.limit_m)
    low = _default_low(scenario) if args.low_m is None else float(args.low_m)
    low = min(low, limit - TOLERANCE_M)

    progress = Progress(args.progress)
    held = HeldPlanner()

    def probe(depth: float) -> Probe:
        progress.step(f"apron: planning the alley dock at {depth:.3f} m")
        pr = probe_depth(source, overrides, depth, "alley-dock", held)
        length = "-" if pr.length_m is None else f"{pr.length_m:.2f} m"
        again = (isinstance(pr.result, PlanResult)
                 and pr.result.verdict_details.get("reused") is True)
        note = "  (a plan certified before, certified again here)" if again else ""
        print(f"  apron {depth:7.3f} m: {pr.status:15s} {length:>9s}  legs {pr.legs}{note}")
        return pr

    print(f"alley dock: bisecting the apron depth in ({low:.2f}, {limit:.2f}] m to "
          f"{TOLERANCE_M} m")
    with planner_progress(args.progress):
        minimum, probes = bisect_depth(probe, low, limit)
        progress.step("apron: planning the paper manoeuvre for comparison")
        paper, paper_probe = paper_depth_m(source, overrides, limit)
    rig = rig_length_m(scenario.vehicle_params())
    summary = {"min_apron_depth_m": minimum, "paper_apron_depth_m": paper,
               "rule_of_thumb_m": 2.0 * rig + 2.0, "rig_length_m": rig,
               "probes": [p.as_json() for p in probes]}
    _print_summary(summary, limit, probes[-1] if minimum is None else None, paper_probe)
    written: list[Path] = []
    if minimum is not None:
        best = next(p for p in probes if p.ok and p.apron_depth_m == minimum)
        assert best.result is not None and best.scenario is not None
        task, settings = _task(best.scenario, "alley-dock")
        written += write_plan_figures(out, best.result, task, settings, best.scenario)
    if json_path is not None:
        written.append(write_json(json_path, summary))
    if written:
        print("wrote " + ", ".join(str(w) for w in written))
    return 0 if minimum is not None else 1


def _print_summary(summary: dict[str, Any], limit: float, failed: Probe | None,
                   paper_probe: Probe) -> None:
    minimum, paper = summary["min_apron_depth_m"], summary["paper_apron_depth_m"]
    if minimum is None:
        assert failed is not None
        print(f"no apron depth up to the limit {limit:g} m docks with the alley dock: "
              f"{failed.status}: {failed.reason}")
    else:
        print(f"alley dock minimum apron  {minimum:.2f} m (to {TOLERANCE_M} m)")
    if paper is None:
        print(f"paper manoeuvre           does not plan at {paper_probe.apron_depth_m:g} m: "
              f"{paper_probe.status}: {paper_probe.reason}")
    else:
        print(f"paper manoeuvre needs     {paper:.2f} m (farthest body + clearance)")
    print(f"rule of thumb             {summary['rule_of_thumb_m']:.2f} m "
          f"(2 × rig {summary['rig_length_m']:.2f} m + 2 m)")
