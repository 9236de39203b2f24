"""``Planner(settings).plan(task) -> PlanResult``, and the one-shot ``plan(task, settings)``.

The facade on top of the layers (docs/architecture.md): a :class:`Planner` owns the problems
it solves — the control-point NLPs (:mod:`planner.ocp.problem`), the arc-length OCP of the g2
leg (:mod:`planner.ocp.smooth_ocp`), the yard and alley-dock OCPs — each built on first use for
its shape and reused for every task (the task enters as parameters and bounds). It hands them
to the manoeuvres as :class:`planner.ocp.store.Problems` and dispatches: the forward leg alone
(:mod:`planner.manoeuvres.path`), the paper's manoeuvre as legs (:mod:`planner.manoeuvres.paper`)
or the alley dock (:mod:`planner.manoeuvres.alley`). :func:`plan` is the one-shot wrapper: it
keeps a small cache of Planners, one per set of build options (``max_iter``,
``solver_options``), so repeated calls, even with other weights or models, never rebuild a
problem.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Sequence
from typing import Any, TypeVar

from planner.manoeuvres.alley import plan_alley
from planner.manoeuvres.alley_remaining import PlannedLeg, plan_remaining
from planner.manoeuvres.paper import plan_manoeuvre
from planner.manoeuvres.path import forward_leg, guarded
from planner.manoeuvres.path import plan_path as plan_forward_leg
from planner.ocp.problem import PlanningProblem
from planner.ocp.smooth_ocp import SmoothOcp
from planner.ocp.store import Problems, SolverStore
from planner.result import PlanError, PlanResult
from planner.settings import PlanSettings, PlanTask

__all__ = ["PlanError", "PlanResult", "Planner", "clear_cache", "plan", "plan_path",
           "planner_for"]

T = TypeVar("T")


class Planner:
    """Plans tasks with fixed settings; owns (and reuses) every problem it builds.

    Parameters
    ----------
    settings
        How to plan (default :class:`~planner.settings.PlanSettings`).
    solvers
        Built problems to share (another Planner's :attr:`solvers`); a new store if None.

    Examples
    --------
    >>> planner = Planner(PlanSettings(model="hybrid", continuity="g2"))
    >>> result = planner.plan(PlanTask.paper(20))        # doctest: +SKIP
    >>> planner.built["SmoothOcp"]                       # doctest: +SKIP
    1
    """

    def __init__(self, settings: PlanSettings | None = None,
                 solvers: SolverStore | None = None, reuse: bool = True) -> None:
        self.settings = settings or PlanSettings()
        self.solvers = solvers if solvers is not None else SolverStore()
        self.reuse = reuse
        """Re-certify the alley docks this Planner certified on each new task with the same
        start and slot, and return one that holds (a task that only relaxes keeps its plan)."""
        self.search_funnels: dict[Any, Any] = {}
        """The search's docking funnels, per yard and vehicle (:mod:`planner.search`)."""
        self.certified_alleys: list[Any] = []
        """Those manoeuvres (:class:`planner.manoeuvres.alley.CertifiedAlley`), most recent
        first."""

    def __repr__(self) -> str:
        return f"Planner({self.settings!r}, built={dict(self.built)})"

    @property
    def built(self) -> Counter[str]:
        """How many problems of each class this Planner's store has built."""
        return self.solvers.built

    def with_settings(self, settings: PlanSettings) -> Planner:
        """A Planner with other settings that shares this one's built problems."""
        return Planner(settings, self.solvers, self.reuse)

    @property
    def problems(self) -> Problems:
        """This Planner's settings and built problems, as the manoeuvres are handed them."""
        return Problems(self.settings, self.solvers,
                        self.certified_alleys if self.reuse else None, self.search_funnels)

    def build(self, cls: type[T], *args: Any) -> T:
        """The ``cls(*args)`` this Planner built before with equal arguments, else a new one."""
        return self.solvers.get(cls, *args)

    def problem(self, grid_per_segment: int | None = None) -> PlanningProblem:
        """The control-point NLP of the settings' model and continuity."""
        return self.problems.problem(grid_per_segment)

    def smooth_ocp(self) -> SmoothOcp:
        """The arc-length OCP of the g2 leg."""
        return self.problems.smooth_ocp()

    def plan(self, task: PlanTask) -> PlanResult:
        """Plan ``task``; never raises on a bad task.

        Without ``task.vehicle`` and ``task.slot`` this is the forward leg alone
        (:meth:`plan_path`); with them the whole manoeuvre as legs, certified for the hitch
        limit and, in a yard, for clearance (:func:`planner.manoeuvres.paper.plan_manoeuvre`); the
        ``alley-dock`` manoeuvre ends in the slot (:func:`planner.manoeuvres.alley.plan_alley`),
        solved in the task's canonical frame (the slot's, mirror-canonical:
        :mod:`planner.manoeuvres.frame`) and certified in the task's own, so a translated,
        rotated or mirrored yard is the same problem.
        """
        return guarded(task, self.settings, lambda: self._dispatch(task))

    def _dispatch(self, task: PlanTask) -> PlanResult:
        if self.settings.manoeuvre == "alley-dock":
            return plan_alley(task, self.problems)
        if task.vehicle is None or task.slot is None:
            return forward_leg(task, self.problems)
        return plan_manoeuvre(task, self.problems)

    def plan_remaining(self, task: PlanTask, legs: Sequence[PlannedLeg]) -> PlanResult:
        """Re-plan the remaining legs of an alley dock from a cusp; never raises on a bad task.

        Exactly the directions of ``legs`` are planned, from ``task.start_*`` (the truck at
        rest at the cusp) for ``task.vehicle``, warm from ``legs`` (the planned legs still to
        drive: :class:`planner.Leg` or :class:`planner.WarmLeg`), through the whole plan's
        stages and certificates, with the problems this Planner built
        (:func:`planner.manoeuvres.alley_remaining.plan_remaining`).

        Returns
        -------
        PlanResult
            The new remaining legs, ``success`` only when certified; ``invalid_task`` when the
            settings are not the alley dock's or ``legs`` cannot be its remaining legs.
        """
        return guarded(task, self.settings, lambda: plan_remaining(task, legs, self.problems))

    def plan_path(self, task: PlanTask) -> PlanResult:
        """Plan the forward leg of ``task``; never raises on a bad task.

        The problem is solved in a frame whose origin is the start (map coordinates would
        otherwise scale the NLP badly: curvature terms are differences of large numbers),
        then the curve is moved back and certified again where it will be driven
        (:func:`planner.manoeuvres.path.forward_leg`).

        Returns
        -------
        PlanResult
            ``success`` only if the independent certificates passed; otherwise ``status`` and
            ``reason`` say why (:meth:`PlanResult.raise_for_status` turns it into an error).
        """
        return plan_forward_leg(task, self.problems)


# ------------------------------------------------------------------ the one-shot wrapper

_PLANNERS: dict[str, Planner] = {}
"""The one-shot wrapper's Planners, one per set of build options (most recent last)."""
_MAX_PLANNERS = 8


def _build_key(settings: PlanSettings) -> str:
    return json.dumps([settings.max_iter, dict(settings.solver_options)], sort_keys=True,
                      default=str)


def planner_for(settings: PlanSettings | None = None) -> Planner:
    """The cached Planner for ``settings`` (sharing problems with equal build options)."""
    settings = settings or PlanSettings()
    key = _build_key(settings)
    cached = _PLANNERS.pop(key, None)
    if cached is None:  # one-shot calls plan afresh: no reuse across calls
        cached = Planner(settings, reuse=False)
    elif cached.settings != settings:
        cached = cached.with_settings(settings)
    _PLANNERS[key] = cached
    while len(_PLANNERS) > _MAX_PLANNERS:
        _PLANNERS.pop(next(iter(_PLANNERS)))
    return cached


def plan(task: PlanTask, settings: PlanSettings | None = None) -> PlanResult:
    """Plan ``task`` with ``settings`` (one-shot :meth:`Planner.plan`); never raises on a bad
    task.

    Returns
    -------
    PlanResult
        ``success`` only if the independent certificates passed; see :class:`PlanResult`.
    """
    return planner_for(settings).plan(task)


def plan_path(task: PlanTask, settings: PlanSettings | None = None) -> PlanResult:
    """The forward leg alone (one-shot :meth:`Planner.plan_path`)."""
    return planner_for(settings).plan_path(task)


def clear_cache() -> None:
    """Forget the one-shot wrapper's Planners and what they built (tests; a worker process
    builds its own)."""
    _PLANNERS.clear()
