"""The phases of a closed-loop run, each owning its reference, its weights and its end test.

The paper's manoeuvre is :class:`ForwardPhase`, :class:`StraightenPhase`,
:class:`ReversePhase`; a manoeuvre with cusps (the alley dock) is a :class:`LegDrive` per leg
with a :class:`CuspStop` between two legs, and a :class:`SettlePhase` at the end. A phase
drives the shared :class:`~tracker.drive.Drive` and returns an :class:`Outcome` when the run
must end there (timeout, solver failures, not lined up), else None.

A tracked phase's loop: the reference window at phase time tau goes to the controller with
the phase's weights (:attr:`TrackedPhase.weights`, a key of
:class:`~tracker.settings.TrackerWeights`); the input is held over one step; the phase's end
test decides. The default end test: the reference has come to rest and so has the truck, or
the reference ended ``phase_timeout_s`` ago (then brake).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from tracker.drive import Drive
from tracker.legs import Leg, LegPhase, leg_phase
from tracker.reference import PhaseReference, Reference
from tracker.replan import (
    REPLAN_ACCEPTED,
    REPLAN_REFUSED,
    ReplanOutcome,
    ReplanRecord,
    ReplanRequest,
)
from tracker.results import TrackStatus
from tracker.retarget import RetargetedLeg
from tracker.samples import RefWindow
from tracker.settings import TrackerSettings
from tracker.settle import settle_inputs
from vehicle.kinematics import hitch_angle

__all__ = ["SETTLE", "CuspStop", "ForwardPhase", "LegDrive", "Outcome", "Phase",
           "PhaseRef", "ReversePhase", "SettlePhase", "StraightenPhase", "TrackedPhase",
           "phase_plan"]

SETTLE = "settle"
"""Phase label of the hitch-settling shuffle at the end of a manoeuvre with legs."""
SETTLE_HOLD_STEPS = 5
"""At-rest steps whose mean measured hitch decides the settling shuffle."""


@dataclass(frozen=True)
class Outcome:
    """Why a run ended inside a phase."""

    status: TrackStatus
    reason: str


class PhaseRef(Protocol):
    """A time-indexed reference a tracked phase drives (:class:`PhaseReference`,
    :class:`LegPhase`, :class:`RetargetedLeg`)."""

    @property
    def duration(self) -> float: ...

    def window(self, tau: float, n: int, dt: float) -> RefWindow: ...


class Phase(Protocol):
    """One phase of a run."""

    name: str
    """The phase's label in the records."""
    leg: int
    """The 0-based leg its steps belong to."""

    def drive(self, d: Drive) -> Outcome | None:
        """Drive the phase; an outcome when the run ends here."""
        ...


class TrackedPhase:
    """A phase the NMPC tracks; subclasses give :meth:`reference` (and may refine
    :meth:`after_step` and :meth:`finish`)."""

    name: str = "forward"
    weights: str = "forward"
    leg: int = 0

    def reference(self, d: Drive) -> PhaseRef:
        """The phase's reference, built from the measured state where it starts."""
        raise NotImplementedError

    def drive(self, d: Drive) -> Outcome | None:
        """Track the reference until the end test says so (:class:`Phase`)."""
        ref = self.reference(d)
        s, tau = d.settings, 0.0
        while True:
            if d.out_of_time():
                return Outcome("timeout", f"max_time_s={s.max_time_s} reached in phase "
                                          f"{self.name!r}")
            sr = d.controller.step(d.x_meas, ref.window(tau, d.N, d.dt), self.weights,
                                   d.v_prev)
            if sr.consecutive_failures >= s.max_consecutive_failures:
                reason = (f"{sr.consecutive_failures} consecutive solver failures in phase "
                          f"{self.name!r} at t={d.t:.1f} s (last status: {sr.status}); "
                          f"truck stopped")
                d.stop_for_clearance()  # no new solution: the stop the last check certified
                return Outcome("stopped_after_failures", reason)
            if d.monitor is not None and (verdict := d.monitor.check(
                    d.x_meas, sr.inputs, d.lengths, d.pending(),
                    d.actuator_steer())) is not None:
                d.stop_for_clearance()  # the stop the previous step certified
                return Outcome("stopped_for_clearance", verdict.reason(d.t))
            d.apply(sr.u, self.name, sr)
            tau += d.dt
            ref, done = self.after_step(d, ref, tau)
            if done:
                return self.finish(d, ref)

    def after_step(self, d: Drive, ref: Any, tau: float) -> tuple[Any, bool]:
        """The reference from now on and whether the phase has ended (the default end test)."""
        if tau >= ref.duration - 1e-9:
            at_rest = abs(d.v_prev) <= d.settings.standstill_mps
            if at_rest or tau >= ref.duration + d.settings.phase_timeout_s:
                if not at_rest:
                    d.brake()
                d.mark_end(self.name)
                return ref, True
        return ref, False

    def finish(self, d: Drive, ref: Any) -> Outcome | None:
        """After the end test: an outcome when the run cannot go on."""
        return None


class ForwardPhase(TrackedPhase):
    """The paper's forward leg: the tractor rear axle along the planned path."""

    name = weights = "forward"
    leg = 0

    def reference(self, d: Drive) -> PhaseRef:
        """:meth:`Reference.phase` 'forward' from the measured state."""
        return d.reference.phase("forward", d.x_meas, _estimated(d))


class ReversePhase(TrackedPhase):
    """The paper's reverse leg: the trailer axle back along the slot line to the stop."""

    name = weights = "reverse"
    leg = 1

    def reference(self, d: Drive) -> PhaseRef:
        """:meth:`Reference.phase` 'reverse' from the measured state."""
        return d.reference.phase("reverse", d.x_meas, _estimated(d))


class StraightenPhase(TrackedPhase):
    """Forward along the slot line until the trailer is lined up: brake once it is, never
    past the room the yard leaves, and drive into the allowance beyond the plan's cusp
    when it is not lined up there; in a yard, not lined up at the end ends the run."""

    name = weights = "straighten"
    leg = 0

    def __init__(self) -> None:
        self.braked = False

    def reference(self, d: Drive) -> PhaseRef:
        """:meth:`Reference.phase` 'straighten' from the measured state."""
        self.braked = False
        return d.reference.phase("straighten", d.x_meas, _estimated(d))

    def after_step(self, d: Drive, ref: Any, tau: float) -> tuple[Any, bool]:
        """Lined up: brake; at the room's end: stop; at the cusp not lined up: drive on."""
        reference, s = d.reference, d.settings
        if not self.braked and _lined_up(d.x_meas, reference, s):
            ref, self.braked = ref.braked_at(tau, reference.accel), True
        if _at_room_end(d.x_meas, d.v_prev, reference, d.dt):
            d.brake()  # the controller may run ahead of its reference: never past the room
            self.braked = self.braked or _lined_up(d.x_meas, reference, s)
            d.mark_end(self.name)
            return ref, True
        if not self.braked and tau >= ref.duration - 1e-9:
            more = reference.straighten_more(ref)
            if more is not None:  # not yet lined up at the plan's cusp: use the allowance
                ref = more
        return super().after_step(d, ref, tau)

    def finish(self, d: Drive, ref: Any) -> Outcome | None:
        """In a yard the trailer must be lined up before reversing."""
        if not self.braked and d.reference.yard is not None:
            return Outcome("not_straightened", _straighten_shortfall(d.x_meas, d.reference, ref))
        return None


class LegDrive(TrackedPhase):
    """One leg of a manoeuvre with cusps; with an estimated trailer length its hitch,
    steering and tractor poses are re-shaped for it (:mod:`tracker.retarget`): the plan's
    trailer path stays the target."""

    def __init__(self, index: int, direction: str) -> None:
        self.leg, self.name, self.weights = index, direction, direction

    def reference(self, d: Drive) -> PhaseRef:
        """:func:`tracker.legs.leg_phase` from the measured state (re-shaped)."""
        leg: LegPhase = leg_phase(d.reference, self.leg, d.x_meas)
        estimator = d.estimator
        if estimator is None:
            return leg
        return RetargetedLeg(leg, lambda: estimator.lengths)


class CuspStop:
    """The stop at a cusp between two legs: the truck stands still (the leg before it ended
    at rest), re-plans the remaining legs when asked to (``replan: cusps``, with a
    re-planner), and the next leg steers at rest first."""

    name = "cusp"

    def __init__(self, next_leg: int) -> None:
        self.leg = next_leg

    def drive(self, d: Drive) -> Outcome | None:
        """Re-plan from the measured state (the truck stands still meanwhile)."""
        if d.settings.replan != "cusps" or d.replanner is None:
            return None
        reference = d.reference
        request = ReplanRequest(d.x_meas.copy(), d.lengths, d.t, self.leg,
                                reference.legs[self.leg:])
        try:
            out = d.replanner(request)
        except Exception as exc:  # a planner crash keeps the old legs, never ends the run
            out = ReplanOutcome("error", None, 0.0, f"the re-planner raised: {exc}")
        refusal = _refusal(out, request.remaining)
        accepted = refusal is None
        message = out.reason if accepted else f"old legs kept: {refusal}"
        if accepted and out.legs is not None:
            d.reference = reference.with_legs(reference.legs[:self.leg] + out.legs)
            d.replanned = True
        status = out.status if accepted or out.status != REPLAN_ACCEPTED else REPLAN_REFUSED
        d.replans.append(ReplanRecord(d.t, len(d.rec.inputs), f"cusp before leg {self.leg}",
                                      status, out.planning_time_s, accepted, message))
        return None


class SettlePhase:
    """The shuffle that settles the hitch in the stall (:mod:`tracker.settle`), open loop,
    when the mean of a few at-rest measurements exceeds ``settle_hitch_deg``."""

    name = SETTLE

    def __init__(self, last_leg: int) -> None:
        self.leg = last_leg

    def drive(self, d: Drive) -> Outcome | None:
        """Hold, judge the hitch, shuffle when needed."""
        lengths = d.lengths  # the model's, as the truck came to rest
        start = len(d.rec.measured)
        for _ in range(SETTLE_HOLD_STEPS):
            d.apply(np.zeros(2), "reverse", None, "hold")
        for u in self._inputs(d, np.array(d.rec.measured[start:]), lengths):
            d.apply(u, SETTLE, None, "open-loop")
        return None

    @staticmethod
    def _inputs(d: Drive, at_rest: np.ndarray,
                lengths: tuple[float, float, float]) -> list[np.ndarray]:
        s, reference = d.settings, d.reference
        hitch = float(np.mean(hitch_angle(at_rest)))
        if abs(math.degrees(hitch)) <= s.settle_hitch_deg:
            return []
        p = reference.params
        return settle_inputs(hitch, float(np.mean(at_rest[:, 4])), s.settle_distance_m,
                             lengths, p.max_steer_rad, 0.5 * p.max_steer_rate_radps,
                             reference.reverse_speed, reference.accel, d.dt)


def _refusal(out: ReplanOutcome, remaining: tuple[Leg, ...]) -> str | None:
    """Why new legs are not driven (None: they are). A re-plan may not add legs or change
    the direction the truck sets off in from the cusp: each cusp would otherwise re-plan a
    pull-up and the truck could shuffle for ever."""
    if out.status != REPLAN_ACCEPTED or not out.legs:
        return out.reason
    if out.legs[-1].direction != "reverse":
        return "the new legs do not end reversing into the slot"
    if len(out.legs) > len(remaining) or out.legs[0].direction != remaining[0].direction:
        return (f"the new plan ({len(out.legs)} legs, first {out.legs[0].direction}) would "
                f"add legs to the {len(remaining)} left (first {remaining[0].direction})")
    return None


_PAPER_PHASES = {"forward": ForwardPhase, "straighten": StraightenPhase,
                 "reverse": ReversePhase}


def phase_plan(reference: Reference, phases: Sequence[str], settings: TrackerSettings,
               first_leg: int = 0) -> list[Phase]:
    """The phases to drive, in order: the reference's legs from ``first_leg`` on (with the
    cusp stops and the hitch settle), else the paper's phases named by ``phases``."""
    if not reference.legs:
        return [_PAPER_PHASES[name]() for name in phases]
    plan: list[Phase] = []
    for i in range(first_leg, len(reference.legs)):
        if i > first_leg:
            plan.append(CuspStop(i))
        plan.append(LegDrive(i, reference.legs[i].direction))
    if settings.settle_hitch_deg > 0:
        plan.append(SettlePhase(len(reference.legs) - 1))
    return plan


def _estimated(d: Drive) -> tuple[float, float, float] | None:
    """The estimated lengths for the paper's slot-line phases (None: nominal)."""
    return None if d.estimator is None else d.lengths


def _at_room_end(x_meas: np.ndarray, v: float, reference: Reference, dt: float) -> bool:
    """Braking at the limit from now on would end at (or past) the end of the yard's room."""
    if reference.yard is None or not math.isfinite(reference.straighten_limit_station):
        return False
    reach = abs(v) * dt + v * v / (2.0 * reference.accel_limit)
    station = float(reference.slot.station(x_meas[:2]))
    return v > 0.0 and station + reach >= reference.straighten_limit_station


def _straighten_shortfall(x_meas: np.ndarray, reference: Reference, ref: PhaseReference) -> str:
    limit = reference.settings.straighten_hitch_deg
    hitch = math.degrees(float(hitch_angle(x_meas)))
    err = math.degrees((x_meas[3] - reference.slot.heading_rad + math.pi) % (2 * math.pi)
                       - math.pi)
    planned = ("" if reference.straighten_m is None
               else f"plan {reference.straighten_m:.1f} m + allowance "
                    f"{reference.settings.straighten_allowance_m:g} m, ")
    driven = float(reference.slot.station(x_meas[:2])) - ref.station0
    return (f"the trailer did not line up inside the yard: after {driven:.2f} m "
            f"of straightening ({planned}room {reference.straighten_room_m:.2f} m before an "
            f"obstacle or the boundary) |hitch| is {abs(hitch):.2f}° and the trailer heading "
            f"error {abs(err):.2f}°, allowed < straighten_hitch_deg = {limit:g}°; truck "
            f"stopped before reversing")


def _lined_up(x_meas: np.ndarray, reference: Reference, settings: TrackerSettings) -> bool:
    """Straightening may end: |hitch| and the trailer's heading error both small."""
    limit = math.radians(settings.straighten_hitch_deg)
    heading_err = (x_meas[3] - reference.slot.heading_rad + math.pi) % (2 * math.pi) - math.pi
    return abs(float(hitch_angle(x_meas))) <= limit and abs(heading_err) <= limit
