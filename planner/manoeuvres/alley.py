"""The alley dock: forward past the stall to a cusp the optimiser chooses, then reverse into it,
with pull-ups when one cusp is not enough.

``plan(task, settings)`` with ``settings.manoeuvre == "alley-dock"`` comes here. The slot
defines the end (``task.goal_*`` is not used): the trailer axle on the slot's centre line at
the stop position (rear edge ``task.stop_margin_m`` before the back wall), the trailer heading
the slot's, |ψ| <= ``settings.end_hitch_deg``. The start is ``task.start_*`` at rest.

Fewest legs first (:func:`plan_alley`): 2 legs (forward, reverse), then 3 (reverse, forward,
reverse), then 4 (forward, reverse, forward, reverse: a pull-up), up to ``settings.max_legs``
(:func:`planner.ocp.alley_ocp.leg_directions`); the first certified manoeuvre is the result.
Before any solve, necessary conditions (:mod:`planner.certify.alley_necessary`: the start pose
clear, the parked rig clear, the trailer able to turn to the slot's heading) are checked; one that
fails is a proof, reported ``infeasible`` with its reason. For each number of legs:

1. In the task's canonical frame (:mod:`planner.manoeuvres.frame`: the slot's, reflected when
   the start is on the slot's right) with the start at the origin, a seed from the seed
   sources (below); today's
   is geometric (:mod:`planner.manoeuvres.alley_seed`): the way out of the slot driven
   forward, reversed, for the last leg; the Dubins path from the start to where it ends
   before it; straight back-and-forth legs for the extra cusps.
2. The OCP over all legs (:mod:`planner.ocp.alley_ocp`), each leg with the pieces (obstacles,
   boundary edges) that its seed's bodies come within :data:`PRUNE_M` of, keeping
   ``clearance + margin``.
3. The certificate (:mod:`planner.certify.alley`): each leg a certified G2 quintic chain in its
   direction (R >= R_min, that leg's sharpness), the trailer integrated through every cusp,
   hitch and clearance certified along the whole manoeuvre, the steering at each cusp
   against ``cusp_steering``, the end checked against the slot.
4. A shortfall tightens (blocking pieces added to every leg, else the margin raised by the
   clearance shortfall; curvature/sharpness margins shrunk; an end that the certified
   trailer misses by a little moves the OCP's end target against the miss, then refines the
   grid) and re-solves warm, a few rounds.
   What still fails goes to the next seed, then to one more leg; after the last, or once the
   plan's :data:`ITERATION_BUDGET` is spent, ``infeasible`` (or ``solver_failed``) with each
   number of legs' reason, never a silent success.

The stages (:mod:`planner.manoeuvres.alley_stages`) are functions from one frozen value
object to the next: seed → :func:`~planner.manoeuvres.alley_stages.attempt` (the bounds
around it) → :func:`~planner.manoeuvres.alley_stages.coarse` → ``warm_start`` →
:func:`~planner.manoeuvres.alley_stages.fine` → :func:`~planner.manoeuvres.alley_stages.certify`
→ :func:`~planner.manoeuvres.alley_stages.tighten` and re-solve → fewer legs
(:func:`_fewer_legs`). :func:`_fewest_legs` is the loop over numbers of legs and seeds.

Seed sources (the seam for a global search)
-------------------------------------------
Seeds come from an ordered tuple of *sources* (``plan_alley(..., sources=SEED_SOURCES)``).
A source is a callable ``source(setup, directions) -> Iterable[Seed]``: given the shared
:class:`~planner.manoeuvres.alley_stages.AlleySetup` (the task in the frame with the start
at the origin, the yard's pieces and half-planes, the stop position) and the legs'
directions for the number of legs being tried, it yields
:class:`planner.ocp.alley_ocp.Seed` objects (per leg the nodes (x, y, φ, z, ψ), inputs and
length, and the directions; any grid: a seed on another grid is resampled) — lazily, since
the loop stops at the first seed that solves. Sources are asked in order for every number of
legs; a source that decides the number of legs itself (a search) yields nothing for the other
counts. The sources are :func:`search_seeds` (the global search's path, first) and
:func:`hand_seeds` (the geometric seeds of :mod:`planner.manoeuvres.alley_seed`, one per shape
of :data:`SEED_SHAPES`), in :data:`SEED_SOURCES`.

Why one OCP over all legs: the cusp poses are the decisions that matter (where to stop, how
far the tractor has swung away, the trailer's angle there), and each is only good in view of
the legs after it, so all legs and cusps are solved together; the objective is the total
length plus the open-plane OCP's small ``∫(dκ/ds)² ds`` term. Boundary edges that support
the drivable area (the apron's wall and sides, the slot's back) are fixed half-planes, exact
there and cheaper than separating lines; the other edges (the dock face beside the stall row)
are segments with separating lines.

``PlanResult`` of an alley dock: ``legs`` in driving order (:class:`planner.curves.legs.Leg`),
``curve`` the first leg's chain, ``length_m`` the *total* of all legs,
``min_radius_m``/``max_sharpness_per_m2`` the certified worst over the legs, ``violations``
per leg (``forward.*``, ``reverse.*`` with one cusp; ``leg0.*``, ``leg1.*``, ... with
pull-ups) plus ``cusp_steering`` (the largest jump of κ0 at a cusp), ``end_position``,
``end_trailer_heading``, ``end_hitch``; ``lower_bound_length_m`` and ``length_ratio`` are NaN
(no Dubins bound for a manoeuvre with cusps).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from planner.certify.alley import END_POS_TOL_M, AlleyEnd, alley_end_errors
from planner.certify.alley_necessary import necessary_failure
from planner.manoeuvres.alley_chains import certify_solution
from planner.manoeuvres.alley_fewer import grouped_seed, kept_legs
from planner.manoeuvres.alley_report import (
    Tried,
    failed,
    invalid,
    result,
    success_reason,
    unreachable,
)
from planner.manoeuvres.alley_search import search_seed
from planner.manoeuvres.alley_seed import SEED_SHAPES, seed
from planner.manoeuvres.alley_stages import (
    ALLEY_INTERVALS,
    COARSE_INTERVALS,
    PRUNE_M,
    AlleySetup,
    Attempt,
    Warm,
    attempt,
    certify,
    coarse,
    fine,
    pieces_named,
    setup,
    tighten,
    warm_start,
)
from planner.manoeuvres.frame import TaskFrame
from planner.ocp.alley_ocp import AlleySolution, Seed, leg_directions
from planner.ocp.store import Problems
from planner.result import PlanResult, PlanStatus
from planner.search import SearchResult, SearchSettings, search_alley
from planner.settings import PlanSettings, PlanTask

__all__ = ["ALLEY_INTERVALS", "END_POS_TOL_M", "ITERATION_BUDGET", "PRUNE_M", "SEED_SOURCES",
           "AlleyEnd", "SeedSource", "alley_end_errors", "hand_seeds", "plan_alley",
           "solve_attempt"]

PER_LEG_PIECES = True
"""With one cusp each leg's OCP constrains the pieces near that leg's seed (False: every leg
the union, as with more cusps): the separating lines are most of the KKT system IPOPT
factorises each iteration."""
_ROUNDS = 4
_LOG = logging.getLogger(__name__)
"""Progress of a long plan (each number of legs tried) at INFO; silent unless a caller
attaches a handler (``semipark --progress``)."""

SeedSource = Callable[[AlleySetup, tuple[float, ...]], Iterable[Seed]]
"""``source(setup, directions)``: seeds for legs of these directions, best first."""


def hand_seeds(su: AlleySetup, directions: tuple[float, ...]) -> Iterator[Seed]:
    """The geometric seeds, one per shape of :data:`SEED_SHAPES` in order."""
    for turn_deg, line_m in SEED_SHAPES:
        yield seed(su.task, su.v, su.slot, su.offset, ALLEY_INTERVALS, su.stop, turn_deg,
                   line_m, directions)


SEARCH_NODES = 300
"""Expansions of the search (after its shot from the start into the docking funnel)."""
SEARCH_SETTINGS = SearchSettings(max_nodes=SEARCH_NODES)
"""The search's settings in a plan (``benchmarks/bench_yards.py --no-distance-map`` swaps
them)."""


def searched(su: AlleySetup) -> SearchResult | None:
    """The search's outcome for ``su`` (:mod:`planner.search`), run once per plan; None
    without a yard (nothing to search)."""
    if "search" in su.memo:
        return su.memo["search"]
    found = None
    if su.task.yard is not None and not su.task.yard.is_empty:
        found = search_alley(su.task, SEARCH_SETTINGS,
                             su.settings.max_legs - 1, su.problems.funnels)
    su.memo["search"] = found
    return found


def search_seeds(su: AlleySetup, directions: tuple[float, ...]) -> Iterator[Seed]:
    """The search's path as the seed, when it has legs of these directions
    (:mod:`planner.manoeuvres.alley_search`)."""
    found = searched(su)
    if found is None or not found.found or len(found.legs) != len(directions):
        return
    d0 = directions[0]
    t = su.task
    start = np.array([0.0, 0.0, t.start_heading_rad + (0.0 if d0 > 0 else math.pi),
                      d0 * t.start_curvature * t.min_radius_m, t.start_hitch_rad])
    sd = search_seed(found, su.offset, t.min_radius_m, ALLEY_INTERVALS, start, su.sigmas)[0]
    # the path keeps the clearance at its samples: its lines are separating axes already;
    # from the centroid lines IPOPT may still find another (local) answer where those fail
    yield replace(sd, source="search", separated=True)
    yield replace(sd, source="search")


SEED_SOURCES: tuple[SeedSource, ...] = (search_seeds, hand_seeds)
"""The seed sources, asked in order (module docstring). The search's path first: it gives the
optimiser the manoeuvre's shape (where the cusps are, which way round an obstacle); the hand
seeds are the fallback where the search found nothing or its seed did not certify
(``benchmarks/bench_search.py`` measures both orders). ``(hand_seeds, search_seeds)`` puts
the hand seeds first."""


def _leg_counts(su: AlleySetup, found: SearchResult | None) -> list[int]:
    """The numbers of legs in the order they are tried: the search path's first when the
    search (``found``: None when it is not a source) found one (its shape is the likeliest to
    certify), then the others fewest first."""
    counts = list(range(2, su.settings.max_legs + 1))
    if found is not None and found.found and len(found.legs) in counts:
        counts.remove(len(found.legs))
        counts.insert(0, len(found.legs))
    return counts


def plan_alley(task: PlanTask, problems: Problems,
               sources: tuple[SeedSource, ...] = SEED_SOURCES) -> PlanResult:
    """Plan and certify the alley dock for ``task`` with the fewest legs (module docstring);
    never raises. ``problems`` holds the settings and the OCPs it builds; ``sources`` give
    the seeds."""
    t0 = time.perf_counter()
    settings = problems.settings
    if task.vehicle is None or task.slot is None:
        return invalid(task, settings, "The alley dock needs the vehicle and the slot (the "
                       "slot defines the end).", t0)
    if abs(task.start_curvature) * task.min_radius_m > 1.0:
        return invalid(task, settings, f"The start curvature {task.start_curvature:g} 1/m is "
                       f"beyond 1/R_min = {1 / task.min_radius_m:g} 1/m.", t0)
    why = necessary_failure(task, settings)
    if why is not None:  # a proof: no number of legs can do it, so nothing is solved
        key = _key_to_change(why)
        return replace(invalid(task, settings, f"No alley dock is possible: {why} (a "
                               f"necessary condition, checked before any solve); change "
                               f"{key}.", t0),
                       status="infeasible", verdict="proven",
                       verdict_details={"necessary_condition": why, "key": key})
    if problems.certified is not None:
        again = _reused(task, settings, problems.certified, t0)
        if again is not None:
            return again
    return _fewest_legs(setup(task, settings, problems), sources, t0)


def _key_to_change(why: str) -> str:
    """The scenario key a failed necessary condition points at: the start pose, the slot
    (where the parked rig must fit), or the yard (the trailer's turn)."""
    if why.startswith("the start pose"):
        return "start"
    if why.startswith("the parked rig"):
        return "slot"
    return "yard"


def _fewest_legs(su: AlleySetup, sources: tuple[SeedSource, ...], t0: float) -> PlanResult:
    """The algorithm: 2 legs, then 3, ... up to ``max_legs``; for each, the seeds in turn
    until one solves; the first certified manoeuvre, with its idle legs dropped when that
    still certifies, is the result."""
    found = searched(su) if search_seeds in sources else None
    if found is not None and found.proven:  # the distance map's proof: nothing to solve
        return unreachable(su.world, su.settings, found, t0)
    tries: list[Tried] = []
    for legs in _leg_counts(su, found):
        _LOG.info("alley dock: trying %d legs (of at most %d), %.1f s so far", legs,
                  su.settings.max_legs, time.perf_counter() - t0)
        tried = _try_legs(su, leg_directions(legs), sources)
        tries.append(tried)
        if tried.certified:
            fewer = _fewer_legs(su, tried)
            iterations = sum(tr.iterations for tr in tries) + (fewer.iterations if fewer else 0)
            return _certified(su, fewer or tried, iterations, t0)
    return failed(su.world, su.settings, tries, sum(tr.iterations for tr in tries), t0, found)


def _certified(su: AlleySetup, tried: Tried, iterations: int, t0: float) -> PlanResult:
    assert tried.best is not None
    out, sol = tried.best
    status: PlanStatus = "solved" if sol.return_status == "Solve_Succeeded" else "acceptable"
    _keep(su.problems, CertifiedAlley(su.world, su.settings, sol, su.to_map))
    return result(su.world, su.settings, out, sol, status,
                  success_reason(out, su.world, su.settings), iterations, t0)


@dataclass(frozen=True)
class CertifiedAlley:
    """A manoeuvre a Planner certified: the task and settings it was certified for, the
    optimiser's solution it came from (the OCP's frame) and that frame in the task's."""

    task: PlanTask
    settings: PlanSettings
    solution: AlleySolution
    to_map: TaskFrame


REUSE_KEPT = 8
"""Certified manoeuvres a held Planner keeps for reuse (most recent first)."""


def _same_ends(a: PlanTask, b: PlanTask) -> bool:
    """Same start state and same end: what a certified manoeuvre fixes and its certificate
    on another task does not re-check (everything else — yard, clearance, hitch limit,
    R_min, sharpness — the certificate checks on the new task)."""
    return (a.start_xy == b.start_xy and a.start_heading_rad == b.start_heading_rad
            and a.start_hitch_rad == b.start_hitch_rad
            and a.start_curvature == b.start_curvature and a.slot == b.slot
            and a.stop_margin_m == b.stop_margin_m)


def _reused(task: PlanTask, settings: PlanSettings, certified: list[Any],
            t0: float) -> PlanResult | None:
    """A manoeuvre this Planner certified before that the certificates accept for ``task``
    too (a task that only relaxes — less clearance, a deeper apron, an obstacle gone, a
    looser hitch limit — always accepts it): monotone by construction."""
    assert task.vehicle is not None
    v = task.vehicle
    sig_f = task.sharpness_per_m2
    sigmas = {1.0: sig_f, -1.0: sig_f * v.forward_speed_mps / v.reverse_speed_mps}
    for kept in certified:
        if kept.settings != settings or not _same_ends(kept.task, task):
            continue
        out = certify_solution(kept.solution, task, settings, sigmas, kept.to_map)
        if not out.failed:
            sol = kept.solution
            status: PlanStatus = ("solved" if sol.return_status == "Solve_Succeeded"
                                  else "acceptable")
            res = result(task, settings, out, sol, status,
                         success_reason(out, task, settings), 0, t0)
            return replace(res, verdict_details={"reused": True})
    return None


def _keep(problems: Problems, certified: CertifiedAlley) -> None:
    if problems.certified is not None:
        kept = [certified, *problems.certified]
        problems.certified[:] = kept[:REUSE_KEPT]


ITERATION_BUDGET = 1100.0
"""IPOPT iterations one plan may spend over all its seeds, weighted by the problems' size
(:func:`planner.manoeuvres.alley_report.work`: one unit an iteration of the one-cusp OCP on
its first grid): once spent, no further solve is started and the plan ends with the
optimiser's verdict (``optimiser_failed``, never a proof). A seed that certifies takes a few
hundred; what keeps failing past this rarely certifies later, and a verdict in seconds is
worth more than one in minutes."""


def _spent(su: AlleySetup, more: float = 0.0) -> float:
    """The work this plan has spent on finished seeds (``more`` added first)."""
    su.memo["work"] = su.memo.get("work", 0.0) + more
    return float(su.memo["work"])


def _try_legs(su: AlleySetup, directions: tuple[float, ...], sources: tuple[SeedSource, ...]
              ) -> Tried:
    """Per source, its seeds for legs of ``directions`` until one solves (certified or not);
    the next source only when none certified (a source's fallback); no seed once the plan's
    :data:`ITERATION_BUDGET` is spent."""
    tried = Tried(len(directions))
    for src in sources:
        for sd in src(su, directions):
            if _spent(su) >= ITERATION_BUDGET:
                return replace(tried, stopped=True)
            one = _solve_seed(su, sd, Tried(len(directions)))
            _spent(su, one.work)
            tried = _merged(tried, one)
            if tried.certified:
                return tried
            if one.best is not None:
                break  # solved: tightening, not this source's next seed, is the issue
    return tried


def _merged(tried: Tried, one: Tried) -> Tried:
    """``tried`` with one more seed's attempt ``one``: its last solve, its iterations, and
    its solution as the best when it fails no more certificates."""
    out = replace(tried, seeds=tried.seeds + 1, iterations=tried.iterations + one.iterations,
                  work=tried.work + one.work, last=one.last or tried.last,
                  kept=one.kept or tried.kept, stopped=tried.stopped or one.stopped)
    return out.checked(*one.best) if one.best is not None else out


def _solve_seed(su: AlleySetup, sd: Seed, tried: Tried) -> Tried:
    """One seed: the coarse solve, then the rounds of fine solve, certify and tighten
    (:func:`_from_attempt`)."""
    # a pull-up's legs go far from their seeds (a few metres of back-and-forth become a leg
    # across the apron), so with more than one cusp every leg carries every leg's pieces
    return _from_attempt(su, attempt(su, sd, not PER_LEG_PIECES or len(sd.directions) > 2),
                         tried)


def _from_attempt(su: AlleySetup, at: Attempt, tried: Tried) -> Tried:
    """The coarse solve from the attempt's seed (unless it is a solution already), then the
    rounds (:func:`_rounds`)."""
    start = at.seed
    if COARSE_INTERVALS and not at.seed.solved:
        c = coarse(su, at)
        if c.seed is None:
            return tried.ran(c.sol, pieces_named(su, at.bounds))
        tried, start = tried.spent(c.sol), c.seed
    return _rounds(su, at, start, tried)


def _rounds(su: AlleySetup, at: Attempt, start: Seed, tried: Tried) -> Tried:
    """Solve, certify, tighten and solve again warm, a few rounds (module docstring)."""
    bounds, warm = at.bounds, None
    for _ in range(_ROUNDS):
        if _spent(su) + tried.work >= ITERATION_BUDGET:
            return replace(tried, stopped=True)
        warm = warm_start(su, at, bounds, start, warm)
        sol = fine(su, at, bounds, warm)
        tried = tried.ran(sol, pieces_named(su, bounds))
        if not sol.solver_success:
            return tried
        out = certify(su, sol)
        tried = tried.checked(out, sol)
        if not out.failed:
            return tried
        tight = tighten(su, bounds, out)
        grew = [len(c) for c in tight.bounds.chosen] != [len(c) for c in bounds.chosen]
        if not at.union and grew:
            # with pieces per leg (PER_LEG_PIECES) a leg the solve moved near a piece its
            # seed was far from went through it unconstrained, and its answer is no warm
            # start: the seed again, every leg keeping clear of every leg's pieces
            return _from_attempt(su, attempt(su, at.seed, True), tried)
        if not tight.again or (at.seed.source == "search"
                               and tight.bounds.intervals > bounds.intervals):
            # a search seed whose solution parts from its certified motion hands over to
            # the fallback seeds rather than to the costly finer grid
            return tried
        bounds, warm = tight.bounds, Warm(warm.ocp, warm.polys, sol.w)
    return tried


def _fewer_legs(su: AlleySetup, tried: Tried) -> Tried | None:
    """``tried``'s certified manoeuvre re-solved without its idle legs (:func:`kept_legs`),
    warm from what remains; None when it has none or that does not certify. Fewest legs
    first: fewer legs failed from their own seeds, and this solution may be a better one."""
    assert tried.best is not None
    sol = tried.best[1]
    groups = kept_legs(sol.lengths)
    if len(groups) == len(sol.lengths):
        return None
    fewer = _solve_seed(su, grouped_seed(sol, groups, ALLEY_INTERVALS), Tried(len(groups)))
    return fewer if fewer.certified else None


def solve_attempt(su: AlleySetup, at: Attempt) -> Tried:
    """The rounds of fine solve, certify, tighten from an attempt whose bounds the caller set
    (:mod:`planner.manoeuvres.alley_remaining`: a solved seed, so no coarse solve)."""
    return _rounds(su, at, at.seed, Tried(len(at.seed.directions)))

