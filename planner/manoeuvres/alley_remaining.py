"""The alley dock's remaining legs from a cusp: exactly the given directions, warm from the plan.

A truck standing still at a cusp of an alley dock has the legs after it still to drive (one
reverse leg after the one cusp of forward, reverse; forward, reverse after the first cusp of
reverse, forward, reverse). :func:`plan_remaining` re-plans those legs, and only those, from
``task.start_*`` (the measured pose and hitch, the curvature the truck sets off with) for
``task.vehicle`` (e.g. with the estimated trailer length):

1. The planned legs still to drive (their samples: position, both headings, steering
   curvature) become the OCP's :class:`~planner.ocp.alley_ocp.Seed` in the map's axes with
   the start at the origin (:func:`remaining_seed`): nodes (x, y, φ, z, ψ) at
   equal arc length, inputs from the change of z. Their directions must be the last legs of
   an alley dock (alternating, ending reversing:
   :func:`~planner.ocp.alley_ocp.remaining_directions`), else the task is ``invalid_task``.
2. The same stages as a whole plan (:func:`planner.manoeuvres.alley.solve_attempt`) but the
   coarse solve (the seed is a solution on the fine grid already: ``Seed.solved``): the fine
   OCP, the certificate (:func:`planner.certify.alley.certify_chains`: each
   leg a certified G2 chain, the trailer integrated from the start's hitch, hitch and
   clearance certified over the whole remaining motion, the end against the slot), tightening
   and re-solving. The OCP's own margins under the certified bounds are relieved
   (:func:`relieved`: the plan's remaining leg sits on them, which leaves a one-leg OCP with
   those bounds no interior), and a solve IPOPT finds infeasible is tried once more with the
   nodes keeping the clearance alone; the separating lines start with the bodies the
   clearance beyond them (:func:`planner.manoeuvres.alley_seed.best_lines`).
3. A normal :class:`~planner.result.PlanResult` with the remaining legs; ``success`` only when
   certified. No other number of legs is tried: a re-plan that needs more legs is a failure
   with its reason (the caller keeps the old legs).

The necessary conditions of a whole alley dock (:mod:`planner.certify.alley_necessary`) are
checked first, as there: the start pose short of the clearance is a proof that no remaining
legs certify.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from planner.certify.alley_necessary import necessary_failure
from planner.curves.legs import LegSamples
from planner.manoeuvres.alley import solve_attempt
from planner.manoeuvres.alley_report import Tried, invalid, result, success_reason
from planner.manoeuvres.alley_stages import (
    ALLEY_INTERVALS,
    INFEASIBLE,
    MARGIN_M,
    AlleySetup,
    Attempt,
    attempt,
    setup,
)
from planner.manoeuvres.frame import TaskFrame
from planner.ocp.alley_ocp import Seed, remaining_directions
from planner.ocp.store import Problems
from planner.result import PlanResult, PlanStatus
from planner.settings import PlanTask

__all__ = ["Z_REPLAN_MARGIN", "PlannedLeg", "WarmLeg", "plan_remaining", "relieved",
           "remaining_seed"]


class PlannedLeg(Protocol):
    """A planned leg as the warm start takes it (:class:`planner.curves.legs.Leg` is one)."""

    @property
    def direction(self) -> str: ...

    @property
    def samples(self) -> LegSamples: ...


@dataclass(frozen=True)
class WarmLeg:
    """A planned leg's direction and samples, without its curve (what a tracker holds)."""

    direction: str
    """``forward`` or ``reverse``."""
    samples: LegSamples
    """The tractor rear axle in driving order, both headings, the steering curvature."""


_SIGN = {"forward": 1.0, "reverse": -1.0}
_RELIEVED = ("from the planned legs, nor again with the nodes keeping the clearance alone (no "
             "margin over it)")
Z_REPLAN_MARGIN = 2e-5
"""How far under 1/R_min the re-plan's OCP keeps the curvature at its nodes (the whole plan
keeps ``alley_stages`` ' larger margin, and its arcs sit on that bound)."""
_Z_SEED = 0.99
"""|z| = |k|·R_min of the seed's nodes at most (the OCP's bound is just below 1)."""


def _leg_nodes(samples: LegSamples, d: float, n: int, radius: float) -> tuple[np.ndarray, float]:
    """Nodes (x, y, φ, z, ψ) at ``n`` + 1 equal steps of a leg's arc length, and its length;
    φ continuous (unwrapped), ψ in (−π, π]."""
    s = np.asarray(samples.s_m, dtype=float)
    grid = np.linspace(s[0], s[-1], n + 1)
    th0 = np.unwrap(np.asarray(samples.tractor_heading_rad, dtype=float))
    th1 = np.unwrap(np.asarray(samples.trailer_heading_rad, dtype=float))
    hitch = np.remainder(th0 - th1 + math.pi, 2 * math.pi) - math.pi
    # a plan's arcs at R_min put z on its bound: started there, IPOPT has no interior to
    # move in and crawls; a little inside, it converges in a few dozen iterations
    z = np.clip(d * np.asarray(samples.curvature_per_m, dtype=float) * radius,
                -_Z_SEED, _Z_SEED)
    cols = [samples.x_m, samples.y_m, th0 + (0.0 if d > 0 else math.pi), z, hitch]
    nodes = np.column_stack([np.interp(grid, s, np.asarray(c, dtype=float)) for c in cols])
    return nodes, float(s[-1] - s[0])


def _to_local(to_map: TaskFrame, x: np.ndarray) -> np.ndarray:
    """Nodes (x, y, φ, z, ψ) in the map moved into the OCP's frame (positions, travel
    heading; z and ψ change sign with a reflection)."""
    out = np.array(x, dtype=float)
    out[:, :2] = to_map.to_local(x[:, :2])
    out[:, 2] = to_map.heading_to_local(x[:, 2])
    out[:, 3:] = to_map.sign * x[:, 3:]
    return out


def remaining_seed(su: AlleySetup, legs: Sequence[PlannedLeg]) -> Seed:
    """The OCP's seed from planned legs (task frame) in the setup's OCP frame (start at the
    origin), on :data:`~planner.manoeuvres.alley_stages.ALLEY_INTERVALS` per leg.

    Each leg's travel heading is shifted by whole turns to continue the one before it (φ flips
    by π at a cusp) and, for the first, to start at the task's start heading, as the OCP's
    links and start node are written; the inputs are the change of z over each interval
    scaled by that leg's sharpness bound.
    """
    n, r = ALLEY_INTERVALS, su.task.min_radius_m
    directions = tuple(_SIGN[leg.direction] for leg in legs)
    phi = su.task.start_heading_rad + (0.0 if directions[0] > 0 else math.pi)
    nodes, inputs, lengths = [], [], []
    for leg, d in zip(legs, directions, strict=True):
        x, length = _leg_nodes(leg.samples, d, n, r)
        x = _to_local(su.to_map, x)
        x[:, 2] += 2 * math.pi * round((phi - x[0, 2]) / (2 * math.pi))
        h = max(length, 1e-9) / n
        inputs.append(np.diff(x[:, 3]) / r / h / su.sigmas[d])
        nodes.append(x)
        lengths.append(length)
        phi = float(x[-1, 2]) + math.pi
    return Seed(nodes, inputs, np.asarray(lengths), directions, "remaining", solved=True)


def _bad_legs(legs: Sequence[PlannedLeg]) -> str | None:
    """Why these legs are no warm start for the remaining legs of an alley dock (None: they
    are)."""
    if not legs:
        return "no remaining legs were given (at least the reverse leg into the stall remains)"
    names = [leg.direction for leg in legs]
    if any(name not in _SIGN for name in names):
        return f"leg directions must be 'forward' or 'reverse', got {names}"
    expected = ["forward" if d > 0 else "reverse" for d in remaining_directions(len(legs))]
    if names != expected:
        return (f"the remaining legs of an alley dock alternate and end reversing into the "
                f"stall: for {len(legs)} leg(s) {expected}, got {names}")
    short = [i for i, leg in enumerate(legs) if np.asarray(leg.samples.s_m).size < 2]
    if short:
        return f"leg(s) {short} have fewer than 2 samples"
    return None


def plan_remaining(task: PlanTask, legs: Sequence[PlannedLeg], problems: Problems
                   ) -> PlanResult:
    """Plan and certify exactly the remaining legs of an alley dock (module docstring).

    Parameters
    ----------
    task
        The alley-dock task with the start at the cusp (at rest: pose, hitch, the curvature
        the truck sets off with) and the vehicle to certify for; the slot defines the end.
    legs
        The planned legs still to drive, in driving order (the warm start; their directions
        are the directions planned).
    problems
        The settings and the built problems (the full plan's, so nothing is rebuilt).

    Returns
    -------
    PlanResult
        ``legs`` the new remaining legs, ``success`` only when certified; ``invalid_task`` for
        a task or warm start that cannot be the remaining legs of an alley dock.
    """
    t0 = time.perf_counter()
    settings = problems.settings
    if settings.manoeuvre != "alley-dock":
        return invalid(task, settings, f"Remaining legs are planned for the alley dock only "
                       f"(manoeuvre {settings.manoeuvre!r}).", t0)
    if task.vehicle is None or task.slot is None:
        return invalid(task, settings, "The remaining legs need the vehicle and the slot (the "
                       "slot defines the end).", t0)
    why = _bad_legs(legs)
    if why is None and abs(task.start_curvature) * task.min_radius_m > 1.0:
        why = (f"The start curvature {task.start_curvature:g} 1/m is beyond 1/R_min = "
               f"{1 / task.min_radius_m:g} 1/m.")
    if why is not None:
        return invalid(task, settings, f"No remaining legs planned: {why}.", t0)
    why = necessary_failure(task, settings)
    if why is not None:
        return replace(invalid(task, settings, f"No remaining legs are possible: {why} (a "
                               f"necessary condition, checked before any solve).", t0),
                       status="infeasible")
    # in the map's axes: from a solved warm start on the curvature bound, whether IPOPT
    # succeeds depends on how the problem is written down (the order of its constraints), and
    # a re-plan is warm from the plan's own legs, which are in the map
    su = setup(task, settings, problems, frame_free=False)
    seed = remaining_seed(su, legs)
    tried = solve_attempt(su, relieved(su, seed, MARGIN_M))
    if tried.best is None and tried.infeasible:
        again = solve_attempt(su, relieved(su, seed, 0.0))
        tried = replace(again, iterations=tried.iterations + again.iterations)
        return _report(su, tried, t0, _RELIEVED)
    return _report(su, tried, t0)


def relieved(su: AlleySetup, seed: Seed, margin: float) -> Attempt:
    """The attempt from the planned legs with the OCP's own margins under the certified bounds
    relieved: the curvature up to ``1 − Z_REPLAN_MARGIN`` (times 1/R_min), the clearance plus
    ``margin`` at the nodes.

    Why: the whole plan is length-optimal, so its remaining leg turns at the OCP's curvature
    bound and keeps exactly clearance + margin where it passes the stall's neighbours; from
    its own cusp the one-leg OCP with those bounds has (nearly) only the planned leg itself as
    a feasible point, and whether IPOPT finds it turns on the last bits of the plan. The
    certificates are unchanged (R >= R_min, the clearance along the whole motion); a chain
    that overshoots is tightened and re-solved as in a whole plan. Every leg carries every
    leg's pieces (a re-plan stays near the planned legs), so no restart drops these bounds.
    """
    at = attempt(su, seed, union=True)
    return replace(at, bounds=replace(at.bounds, margin=margin, z_max=1.0 - Z_REPLAN_MARGIN))


def _report(su: AlleySetup, tried: Tried, t0: float, how: str = "from the planned legs"
            ) -> PlanResult:
    """The remaining legs' result: certified, certified short, or why nothing solved."""
    task, settings = su.world, su.settings
    if tried.best is not None:
        out, sol = tried.best
        if not out.failed:
            status: PlanStatus = ("solved" if sol.return_status == "Solve_Succeeded"
                                  else "acceptable")
            return result(task, settings, out, sol, status,
                          "Remaining legs from the cusp. " + success_reason(out, task, settings),
                          tried.iterations, t0)
        return result(task, settings, out, sol, "infeasible",
                      f"The remaining legs from the cusp are not certified: certificates "
                      f"failed: {', '.join(out.failed)}.", tried.iterations, t0)
    last = tried.last
    status_ipopt = last.return_status if last is not None else "not_solved"
    infeasible = status_ipopt in INFEASIBLE
    text = (f"The remaining legs from the cusp did not solve {how} "
            f"({status_ipopt}; constraints kept from {', '.join(tried.kept) or 'nothing'}): "
            + ("IPOPT finds them locally infeasible (a local solver's verdict, not a proof)."
               if infeasible else "the OCP stopped without a solution."))
    return replace(invalid(task, settings, text, t0),
                   status="infeasible" if infeasible else "solver_failed",
                   return_status=status_ipopt, iterations=tried.iterations)
