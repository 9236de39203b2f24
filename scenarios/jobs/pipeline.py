"""The job end to end: scenario → plan → sampled reference → NMPC in closed loop → result.

Solvers are expensive to build and cheap to reuse, so each process keeps the NMPC trackers it
has built (keyed by vehicle and settings); the planner caches its NLPs itself. A study's
worker therefore builds each solver once and reuses it for every case it runs.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from planner import LegSamples, PlanResult, WarmLeg, plan, planner_for
from scenarios.io.plan_words import scenario_plan_json
from scenarios.spec.convert import (
    plan_settings,
    plan_task,
    plant,
    tracker_settings,
)
from scenarios.spec.loader import load
from scenarios.spec.sanity import ScenarioWarning
from scenarios.spec.schema import Scenario
from scenarios.spec.yard_build import build_yard, yard_slot
from tracker.closed_loop import TrackResult, run
from tracker.legs import Leg
from tracker.nmpc import NmpcTracker
from tracker.reference import Reference, SampledPath, Slot
from tracker.replan import REPLAN_ACCEPTED, Replanner, ReplanOutcome, ReplanRequest
from tracker.settings import TrackerSettings
from vehicle.params import VehicleParams

SAMPLE_DS_M = 0.05
"""Spacing of the planned path handed to the tracker."""


def plan_scenario(scenario: Scenario) -> PlanResult:
    """Plan the forward leg of ``scenario``."""
    return plan(plan_task(scenario), plan_settings(scenario))


def sampled_path(result: PlanResult, ds: float = SAMPLE_DS_M) -> SampledPath:
    """The planned curve as the arrays the tracker takes (s, x, y, heading, curvature)."""
    samples = result.sample(ds)
    return SampledPath(s=samples["s"], x=samples["x"], y=samples["y"],
                       heading=samples["heading"], curvature=samples["curvature"])


def slot_of(scenario: Scenario) -> Slot:
    """The scenario's target slot (the one :class:`vehicle.yard.Slot`)."""
    return yard_slot(scenario)


_TRACKERS: dict[str, NmpcTracker] = {}


def tracker_for(params: VehicleParams, settings: TrackerSettings) -> NmpcTracker:
    """The process's NMPC for this vehicle and these settings, built on first use."""
    key = repr((params, settings))  # settings hold a mapping proxy: key by value, not hash
    if key not in _TRACKERS:
        if len(_TRACKERS) >= 8:
            _TRACKERS.pop(next(iter(_TRACKERS)))
        _TRACKERS[key] = NmpcTracker(params, settings)
    return _TRACKERS[key]


def straighten_extension(result: PlanResult) -> float | None:
    """The plan's straighten extension beyond the curve's end [m] (None: no legs planned)."""
    if not result.legs or result.legs[0].direction != "forward":
        return None
    return max(0.0, float(result.legs[0].length_m) - float(result.length_m))


def tracker_legs(result: PlanResult,
                 lengths: tuple[float, float, float] | None = None) -> tuple[Leg, ...]:
    """The plan's legs as the tracker's data (samples in driving order, both headings);
    ``lengths``: the (L0, a, L1) they were planned for when not the scenario's vehicle (a
    re-plan for the estimated trailer), so the tracker takes the trailer path from them."""
    return tuple(Leg(direction=leg.direction, s=leg.samples.s_m, x=leg.samples.x_m,
                     y=leg.samples.y_m, tractor_heading=leg.samples.tractor_heading_rad,
                     trailer_heading=leg.samples.trailer_heading_rad,
                     curvature=leg.samples.curvature_per_m, lengths=lengths)
                 for leg in result.legs)


def legs_path(legs: tuple[Leg, ...]) -> SampledPath:
    """All legs end to end as one path (for figures): the tractor rear axle in driving order,
    heading its direction of travel (it turns by 180° at each cusp)."""
    paths = [leg.path() for leg in legs]
    s, parts = [paths[0].s - paths[0].s[0]], [paths[0]]
    for p in paths[1:]:  # each leg starts where the previous ended: drop the repeated cusp
        s.append(s[-1][-1] + p.s[1:] - p.s[0])
        parts.append(p)
    pick = [slice(None)] + [slice(1, None)] * (len(parts) - 1)
    return SampledPath(s=np.concatenate(s),
                       **{k: np.concatenate([getattr(p, k)[i] for p, i in zip(parts, pick,
                                                                              strict=True)])
                          for k in ("x", "y", "heading", "curvature")})


def drives_legs(scenario: Scenario) -> bool:
    """The tracker drives the plan's legs (the alley dock), not the paper's phases."""
    return bool(scenario.planner.manoeuvre == "alley-dock")


def track(scenario: Scenario, path: SampledPath, straighten_m: float | None = None,
          legs: tuple[Leg, ...] = ()) -> TrackResult:
    """Drive ``path``, straighten and reverse into the slot, in closed loop on the plant;
    with ``legs`` (the alley dock) drive those in turn instead (``path``: the first's).

    ``straighten_m`` is the plan's straighten extension (:func:`straighten_extension`); the
    yard, if the scenario has one, bounds the straighten phase and is measured against.
    """
    params = scenario.vehicle_params()
    settings = tracker_settings(scenario)
    reference = Reference(path, slot_of(scenario), params, settings, yard=build_yard(scenario),
                          straighten_m=straighten_m, legs=legs)
    controller = tracker_for(params, settings.for_legs() if legs else settings)
    replanner = (cusp_replanner(scenario) if legs and settings.replan == "cusps" else None)
    return run(reference, controller, plant(scenario), replanner=replanner)


def cusp_replanner(scenario: Scenario) -> Replanner:
    """Re-plans a scenario's remaining legs at a cusp: exactly the legs left, from the measured
    state, for the vehicle with the estimated trailer length, warm from the planned legs, by
    the process's held planner (the one that made the plan: :func:`planner.planner_for` of the
    scenario's settings, so no problem is rebuilt; :meth:`planner.Planner.plan_remaining`);
    only certified legs come back accepted.

    The start curvature is the measured one with ``cusp_steering: continuous``; with
    ``at-rest`` the truck may steer standing still, so the next leg keeps its planned start
    curvature (the tracker steers to it at rest)."""
    base = plan_task(scenario)
    settings = plan_settings(scenario)
    params = scenario.vehicle_params()

    def replan(request: ReplanRequest) -> ReplanOutcome:
        x, y, th0, th1, delta = (float(v) for v in request.state)
        vehicle = dataclasses.replace(params, trailer_wheelbase_m=request.lengths[2])
        curvature = (math.tan(delta) / vehicle.tractor_wheelbase_m
                     if settings.cusp_steering == "continuous"
                     else float(request.remaining[0].curvature[0]))
        task = dataclasses.replace(
            base, start_xy=(x, y), start_heading_rad=th0, start_hitch_rad=th0 - th1,
            start_curvature=curvature, vehicle=vehicle)
        t0 = time.perf_counter()
        result = planner_for(settings).plan_remaining(task, warm_legs(request.remaining))
        elapsed = time.perf_counter() - t0
        if not result.success:
            return ReplanOutcome(result.status, None, elapsed, result.reason)
        return ReplanOutcome(REPLAN_ACCEPTED, tracker_legs(result, _lengths_of(vehicle)),
                             elapsed,
                             f"{len(result.legs)} leg(s) from the cusp, certified for trailer "
                             f"length {request.lengths[2]:.2f} m")

    return replan


def _lengths_of(params: VehicleParams) -> tuple[float, float, float]:
    """(L0, a, L1) of ``params`` as floats."""
    L0, a, L1 = (float(v) for v in params.lengths)
    return (L0, a, L1)


def warm_legs(legs: tuple[Leg, ...]) -> tuple[WarmLeg, ...]:
    """The tracker's legs as the planner's warm start (:class:`planner.WarmLeg`)."""
    return tuple(WarmLeg(leg.direction, LegSamples(
        s_m=leg.s, x_m=leg.x, y_m=leg.y, tractor_heading_rad=leg.tractor_heading,
        trailer_heading_rad=leg.trailer_heading, curvature_per_m=leg.curvature))
        for leg in legs)


@dataclass(frozen=True)
class CaseOutcome:
    """One scenario planned and (if the plan succeeded) tracked."""

    scenario: Scenario
    plan: PlanResult
    path: SampledPath | None
    """The planned path the figures draw (with legs: all of them end to end)."""
    tracking: TrackResult | None
    plan_time_s: float
    track_time_s: float

    @property
    def status(self) -> str:
        if not self.plan.success:
            return f"plan_{self.plan.status}"
        assert self.tracking is not None
        return self.tracking.status

    @property
    def parked(self) -> bool:
        return self.tracking is not None and bool(self.tracking.parked)

    @property
    def reason(self) -> str:
        if not self.plan.success:
            return f"planning failed: {self.plan.reason}"
        assert self.tracking is not None
        return self.tracking.reason


def run_scenario(scenario: Scenario) -> CaseOutcome:
    """Plan, then track when the plan is verified."""
    t0 = time.perf_counter()
    result = plan_scenario(scenario)
    t1 = time.perf_counter()
    if not result.success:
        return CaseOutcome(scenario, result, None, None, t1 - t0, 0.0)
    if drives_legs(scenario):
        legs = tracker_legs(result)
        tracking = track(scenario, legs[0].path(), None, legs)
        path = legs_path(legs)
    else:
        path = sampled_path(result)
        tracking = track(scenario, path, straighten_extension(result))
    return CaseOutcome(scenario, result, path, tracking, t1 - t0, time.perf_counter() - t1)


def run_case(source: str, overrides: tuple[str, ...]) -> dict[str, Any]:
    """A study case: load, plan, track; a JSON-ready record (what results.jsonl holds)."""

    t0 = time.perf_counter()
    with warnings.catch_warnings():  # build_cases loaded every case and warned once already
        warnings.simplefilter("ignore", ScenarioWarning)
        scenario = load(source, overrides)
    outcome = run_scenario(scenario)
    record: dict[str, Any] = {
        "status": outcome.status,
        "parked": outcome.parked,
        "reason": outcome.reason,
        "plan": scenario_plan_json(outcome.plan, outcome.scenario),
        "tracking": outcome.tracking.to_json_dict() if outcome.tracking else None,
        "plan_time_s": outcome.plan_time_s,
        "track_time_s": outcome.track_time_s,
        "time_s": time.perf_counter() - t0,
    }
    if outcome.tracking is not None:
        record["solve_time_total_s"] = float(np.sum(outcome.tracking.solve_time_s))
    return record
