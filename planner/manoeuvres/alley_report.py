"""What an alley dock reports: the result of a certified manoeuvre, and why none was found.

:class:`Tried` records what one number of legs gave (the best solution certified or not, the
last solve, the pieces kept, the iterations, the seeds tried); :func:`result` and
:func:`failed` turn the tries into the :class:`~planner.result.PlanResult` (module docstring
of :mod:`planner.manoeuvres.alley`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any

from planner.certify.alley import Outcome
from planner.manoeuvres.alley_stages import INFEASIBLE
from planner.ocp.alley_ocp import AlleySolution
from planner.result import PlanResult, PlanStatus
from planner.search import SearchResult
from planner.settings import PlanSettings, PlanTask

__all__ = ["WORK_NODES", "Tried", "failed", "invalid", "result", "success_reason",
           "unreachable", "work"]


@dataclass(frozen=True)
class Tried:
    """What one number of legs gave: the best certified-or-not solution, the last solve."""

    legs: int
    best: tuple[Outcome, AlleySolution] | None = None
    last: AlleySolution | None = None
    kept: tuple[str, ...] = ()
    """The pieces the last solve constrained."""
    iterations: int = 0
    work: float = 0.0
    """The iterations weighted by their problems' size (:func:`work`)."""
    seeds: int = 0
    """How many seeds were tried."""
    stopped: bool = False
    """Seeds were left untried: the plan's optimiser budget was spent
    (:data:`planner.manoeuvres.alley.ITERATION_BUDGET`)."""

    @property
    def certified(self) -> bool:
        return self.best is not None and not self.best[0].failed

    @property
    def infeasible(self) -> bool:
        """IPOPT's last verdict was infeasible (a local solver's, not a proof)."""
        return self.last is not None and self.last.return_status in INFEASIBLE

    def ran(self, sol: AlleySolution, kept: tuple[str, ...]) -> Tried:
        """With ``sol`` as the last solve (its iterations counted), ``kept`` its pieces."""
        return replace(self.spent(sol), last=sol, kept=kept)

    def spent(self, sol: AlleySolution) -> Tried:
        """With ``sol``'s iterations and work counted."""
        return replace(self, iterations=self.iterations + sol.iterations,
                       work=self.work + work(sol))

    def checked(self, out: Outcome, sol: AlleySolution) -> Tried:
        """With ``sol`` as the best when it fails no more certificates than the best so far."""
        if self.best is None or len(out.failed) <= len(self.best[0].failed):
            return replace(self, best=(out, sol))
        return self


WORK_NODES = 48
"""Nodes (legs × intervals) of the problem whose iterations count one unit of :func:`work`:
the one-cusp OCP on its first grid."""


def work(sol: AlleySolution) -> float:
    """``sol``'s IPOPT iterations weighted by its number of nodes over :data:`WORK_NODES` (an
    iteration's cost grows with the nodes): a deterministic measure of the time spent."""
    nodes = sum(x.shape[0] - 1 for x in sol.nodes)
    return sol.iterations * nodes / WORK_NODES


def invalid(task: PlanTask, settings: PlanSettings, reason: str, t0: float) -> PlanResult:
    nan = math.nan
    return PlanResult(success=False, status="invalid_task", return_status="not_solved",
                      reason=reason, model=settings.model, continuity=settings.continuity,
                      iterations=0, solve_time_s=time.perf_counter() - t0, curve=None,
                      length_m=nan, min_radius_m=nan, start_heading_deg=nan, end_heading_deg=nan,
                      lower_bound_length_m=nan, length_ratio=nan, max_sharpness_per_m2=nan)


def result(task: PlanTask, settings: PlanSettings, out: Outcome, sol: AlleySolution,
           status: PlanStatus, reason: str, iterations: int, t0: float) -> PlanResult:
    legs = tuple(tr.leg for tr in out.traces)
    nan = math.nan
    return PlanResult(
        success=not out.failed, status=status, return_status=sol.return_status, reason=reason,
        model=settings.model, continuity=settings.continuity, iterations=iterations,
        solve_time_s=time.perf_counter() - t0, curve=out.curves[0],
        length_m=float(sum(leg.length_m for leg in legs)), min_radius_m=out.radius,
        start_heading_deg=math.degrees(task.start_heading_rad),
        end_heading_deg=math.degrees(float(out.traces[-1].states[-1, 2])),
        lower_bound_length_m=nan, length_ratio=nan,
        max_sharpness_per_m2=max(out.sharpness), violations=dict(out.violations),
        dubins_word="alley-dock", legs=legs, clearance_m=out.cert.clearance_m,
        clearance_by_obstacle_m=dict(out.cert.by_obstacle_m),
        max_hitch_deg=math.degrees(out.cert.max_hitch_rad))


def _cusps(legs: int) -> str:
    return "one cusp" if legs == 2 else f"{legs - 1} cusps"


def success_reason(out: Outcome, task: PlanTask, settings: PlanSettings) -> str:
    legs = out.traces
    rate = {d: max([r for r, tr in zip(out.sharpness, legs, strict=True)
                    if tr.leg.direction == d], default=0.0) for d in ("forward", "reverse")}
    text = (f"Alley dock with {_cusps(len(legs))}: "
            + ", ".join(f"{tr.leg.direction} {tr.leg.length_m:.2f} m" for tr in legs)
            + f" (total {sum(tr.leg.length_m for tr in legs):.2f} m); tractor rear-axle paths "
            f"are certified G2 quintic chains, R >= {out.radius:.2f} m (R_min "
            f"{task.min_radius_m:g} m), |dκ/ds| <= {rate['forward']:.4f} / "
            f"{rate['reverse']:.4f} 1/m² forward / reverse; certified |hitch| <= "
            f"{math.degrees(out.cert.max_hitch_rad):.2f}°")
    if task.yard is not None:
        text += (f", certified clearance >= {out.cert.clearance_m:.3f} m "
                 f"(required {task.yard.clearance_m:g} m)")
    return text + f"; cusp steering {settings.cusp_steering}."


def _why(tried: Tried, task: PlanTask) -> str:
    """Why ``tried`` gave no certified manoeuvre (one clause, in the user's terms: the
    solver's statuses go into the verdict's details)."""
    head = f"{_cusps(tried.legs)}: "
    if tried.best is not None:
        out, parts = tried.best[0], []
        if task.yard is not None and "clearance" in out.failed:
            names = ", ".join(out.cert.blocking(task)) or "?"
            parts.append(f"blocked by {names}: the best certified clearance reached is "
                         f"{out.cert.clearance_m:.3f} m < the required {task.yard.clearance_m:g} m")
        rest = [k for k in out.failed if k != "clearance"]
        if rest:
            parts.append("certificates failed: " + ", ".join(rest))
        return head + "; ".join(parts)
    if tried.seeds == 0 and tried.stopped:
        return head + "not tried (the optimiser's budget for this plan was spent)"
    if tried.seeds == 0:
        return head + "nothing was tried (no starting shape for these legs)"
    kept = ", ".join(tried.kept) or "nothing"
    if tried.infeasible:
        return head + f"no manoeuvre found that keeps the clearance from {kept}"
    return head + f"the optimiser stopped without a manoeuvre (keeping clear of {kept})"


def _attempts(tries: list[Tried]) -> list[dict[str, Any]]:
    """Per number of legs what the optimiser did (the verdict's details)."""
    return [{"legs": tr.legs, "seeds": tr.seeds,
             "solver_status": tr.last.return_status if tr.last is not None else "not_solved",
             "certified_short": tr.best is not None, "constrained": list(tr.kept),
             "iterations": tr.iterations, "stopped": tr.stopped} for tr in tries]


def _evidence(found: SearchResult | None) -> tuple[str, str, dict[str, Any]]:
    """The search's verdict on a task the optimiser could not certify: (verdict, clause,
    details). Exhausted: no path at its resolution (evidence, not a proof); found: the
    optimiser failed on a path that exists; undecided within its budget (or not run):
    optimiser failed, with no clause."""
    if found is None:
        return "optimiser_failed", "", {"status": "not_run"}
    details: dict[str, Any] = {"status": found.status, "expanded": found.expanded,
                               "resolution": found.resolution, "max_cusps": found.max_cusps,
                               "time_s": found.time_s}
    if found.status == "exhausted":
        return "search_exhausted", (
            f"a search finds no collision-free path with <= {found.max_cusps} cusps at "
            f"{found.resolution} resolution in the drivable area (evidence, not a proof)"), details
    if found.found:
        details.update(clearance_m=found.clearance_m, length_m=found.length_m,
                       cusps=found.cusps)
        return "optimiser_failed", (
            f"a search found a collision-free path ({_cusps(len(found.legs))}, "
            f"{found.length_m:.1f} m, clearance {found.clearance_m:.3f} m) that the optimiser "
            f"could not certify"), details
    return "optimiser_failed", "", details


def failed(task: PlanTask, settings: PlanSettings, tries: list[Tried], iterations: int,
           t0: float, found: SearchResult | None = None) -> PlanResult:
    """Nothing certified with up to max_legs legs: the status, every attempt's reason and the
    verdict (``found``: the search's outcome, the evidence on whether a path exists)."""
    head = f"No certified alley dock with up to {settings.max_legs} legs ("
    head += "; ".join(_why(tr, task) for tr in tries) + ")"
    verdict, clause, search = _evidence(found)
    details = {"attempts": _attempts(tries), "search": search}
    tail = f"; {clause}." if clause else "."
    solved = [tr for tr in tries if tr.best is not None]
    if solved:  # the fewest legs that solved, certified short
        out, sol = solved[0].best  # type: ignore[misc]
        res = result(task, settings, out, sol, "infeasible", head + tail, iterations, t0)
        return replace(res, verdict=verdict, verdict_details=details)
    ran = [tr for tr in tries if tr.seeds]
    if clause:
        text = head + tail
    elif ran and all(tr.infeasible for tr in ran):
        text = head + ("; every attempt was locally infeasible: the apron is likely too "
                       "shallow for this start (not a proof).")
    else:
        text = head + "; no attempt converged (this does not show that none exists)."
    res = invalid(task, settings, text, t0)
    last = tries[-1].last
    infeasible = any(tr.infeasible for tr in tries) or verdict == "search_exhausted"
    return replace(res, status="infeasible" if infeasible else "solver_failed",
                   return_status=last.return_status if last is not None else "not_solved",
                   iterations=iterations, verdict=verdict, verdict_details=details)


def unreachable(task: PlanTask, settings: PlanSettings, found: SearchResult,
                t0: float) -> PlanResult:
    """The search's distance map proves the dock out of reach (:attr:`SearchResult.proven`):
    a ``proven`` verdict, before any solve."""
    m = found.details
    why = (f"the tractor's rear axle cannot get from the start to the docked position while "
           f"keeping {m['inflation_m']:.2f} m (the least distance from its rear axle to its "
           f"outline plus the clearance) from every obstacle and the boundary")
    text = (f"No alley dock is possible: {why} (a necessary condition, on a "
            f"{m['cell_m']:g} m grid whose error counts in the dock's favour); change start "
            f"or yard.")
    details = {"necessary_condition": why, "key": "start",
               "search": {"status": found.status, "proven": True, "time_s": found.time_s,
                          **{k: float(v) for k, v in m.items()}}}
    return replace(invalid(task, settings, text, t0), status="infeasible", verdict="proven",
                   verdict_details=details)
