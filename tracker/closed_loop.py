"""The closed loop: NMPC on measured states, the plant integrating the truth, phases (or the
plan's legs) in turn.

Each control step the controller gets the plant's *measurement* (never the true state), the
reference window of the current phase and the speed it applied last; the returned input is
held over the step (zero-order hold). Phases end when their reference has come to rest and
the truck has stopped. Whether the truck is parked is decided afterwards by independent
checks of the final true state (:func:`parked_checks`), not by the solver; in a yard also by
the certified clearance of the whole driven motion (no contact at any time). With
``estimate_trailer_length`` the trailer's length is estimated from the measurements as the
loop runs (:mod:`tracker.estimation`) and given to the controller's model and references.
A manoeuvre with legs ends standing still for a few steps; when the mean measured hitch
there exceeds ``settle_hitch_deg`` the truck settles it with a short shuffle
(:mod:`tracker.settle`) before the final state is judged.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from tracker.drive import Controller, Drive, PlantLike
from tracker.metrics import compute_metrics, thin_by_distance
from tracker.phases import SETTLE, Outcome, Phase, phase_plan
from tracker.reference import Reference
from tracker.replan import Replanner
from tracker.results import TRACK_STATUSES, TrackingError, TrackResult, TrackStatus
from tracker.settings import PHASES, TrackerSettings
from vehicle.clearance import ClearanceReport, certify_trajectory_clearance
from vehicle.geometry import swept_envelope
from vehicle.kinematics import hitch_angle, trailer_axle

__all__ = ["SETTLE", "STATUSES", "Controller", "PlantLike", "TrackResult", "TrackingError",
           "parked_checks", "required_clearance", "run"]

STATUSES = TRACK_STATUSES
"""Possible :attr:`TrackResult.status` values (:data:`tracker.results.TRACK_STATUSES`)."""


def parked_checks(final_state: np.ndarray, reference: Reference, clearance: float,
                  settings: TrackerSettings, yard_clearance: ClearanceReport | None = None,
                  true_lengths: Any = None) -> dict[str, bool]:
    """The independent "parked" checks of the final true state against the tolerances.

    The trailer axle is placed with ``true_lengths`` (L0, a, L1) — the real vehicle's, which
    the controller may not know (model mismatch) — so a trailer longer than the model stops
    where it really is; None: the model's lengths.

    With a yard, ``no_contact`` also requires that the driven motion never touched an
    obstacle or left the boundary (certified between samples, not only at them). A reference
    with legs (the alley dock) swings the trailer into the slot across the lines that extend
    its side walls into the apron, so there the yard's obstacles alone judge contact: the
    swept envelope's clearance to the slot's side walls is a check only without a yard.
    """
    tol = settings.tolerances
    slot = reference.slot
    axle = trailer_axle(final_state, reference.lengths if true_lengths is None else true_lengths)
    heading_err = (final_state[3] - slot.heading_rad + math.pi) % (2 * math.pi) - math.pi
    stop_err = float(slot.station(axle)) - reference.stop_station
    checks = {
        "lateral": abs(float(slot.lateral(axle))) <= tol.lateral_m,
        "heading": abs(math.degrees(heading_err)) <= tol.heading_deg,
        "stop": abs(stop_err) <= tol.stop_m,
        "hitch": abs(math.degrees(float(hitch_angle(final_state)))) <= tol.hitch_deg,
    }
    if not (reference.legs and yard_clearance is not None):
        checks["clearance"] = math.isnan(clearance) or clearance > tol.clearance_m
    if yard_clearance is not None:
        checks["no_contact"] = not yard_clearance.contact
        checks["clearance_kept"] = bool(yard_clearance.min_m >= required_clearance(reference))
    return checks


def required_clearance(reference: Reference) -> float:
    """What the driven clearance must keep: ``yard.clearance_m − clearance_allowance_m``
    (NaN without a yard)."""
    if reference.yard is None:
        return math.nan
    return reference.yard.clearance_m - reference.settings.clearance_allowance_m


def run(reference: Reference, controller: Controller, plant: PlantLike,
        phases: tuple[str, ...] = PHASES, envelope: bool = True,
        replanner: Replanner | None = None) -> TrackResult:
    """Drive the manoeuvre in closed loop: its phases in turn (:mod:`tracker.phases`).

    Parameters
    ----------
    reference
        Path, slot and speed profiles (:class:`~tracker.reference.Reference`).
    controller
        The NMPC (built once; reused across runs after :meth:`reset`).
    plant
        The simulated truck; the controller sees only ``plant.measure()``.
    phases
        The phases to drive, in order (default all three; e.g. ``("forward",)`` for the
        forward leg alone). Ignored when the reference has legs: then every leg is driven.
    envelope
        Compute the swept envelope and its clearance to the slot walls.
    replanner
        With legs and ``replan: cusps``: asked for new remaining legs at each cusp
        (:mod:`tracker.replan`); None: the plan is driven as planned.

    Returns
    -------
    TrackResult
        Never raises on solver failure; see :attr:`TrackResult.status`.
    """
    for name in phases:
        if name not in PHASES:
            raise ValueError(f"phases must be drawn from {', '.join(map(repr, PHASES))}; "
                             f"got {name!r}")
    _check_matching(reference, controller)
    plan = phase_plan(reference, phases, controller.settings)
    controller.reset()
    drive = Drive(reference, controller, plant, replanner)
    outcome: Outcome | None = None
    j = 0
    while j < len(plan):
        phase = plan[j]
        drive.rec.current_leg = phase.leg
        outcome = phase.drive(drive)
        if outcome is not None:
            break
        if drive.replanned:  # new remaining legs: the phases from the next leg on anew
            drive.replanned = False
            plan = [*plan[:j + 1], *phase_plan(drive.reference, phases, drive.settings,
                                               first_leg=phase.leg)]
        j += 1
    return _result(drive, plan, phases, outcome, envelope)


def _result(d: Drive, plan: list[Phase], phases: tuple[str, ...], outcome: Outcome | None,
            envelope: bool) -> TrackResult:
    """The run's record, metrics, independent checks and verdict."""
    rec, reference = d.rec, d.reference
    states = np.array(rec.state)
    true_lengths = getattr(d.plant, "true_params", reference.params).lengths
    env = None
    if envelope:
        idx = thin_by_distance(states, reference.lengths)
        env = swept_envelope(states[idx], reference.params)
    inputs = np.array(rec.inputs).reshape(-1, 2)
    phase_arr = np.array(rec.phase, dtype=object).astype(str)
    metrics = compute_metrics(np.array(rec.t), states, inputs, phase_arr,
                              np.array(rec.solve_time), np.array(rec.fallback, dtype=bool),
                              reference, d.phase_end, env, true_lengths)
    if reference.legs and reference.yard is not None:  # the wall check does not apply there
        metrics = dataclasses.replace(metrics, min_wall_clearance_m=math.nan)
    yard_clearance = _driven_clearance(states, rec.substates, np.array(rec.speed_bound), d.dt,
                                       reference, d.plant)
    checks = parked_checks(states[-1], reference, metrics.min_wall_clearance_m, d.settings,
                           yard_clearance, true_lengths)
    parked = all(checks.values()) and "reverse" in d.phase_end
    drives_reverse = any(phase.name == "reverse" for phase in plan)
    status, reason = _verdict(outcome, drives_reverse, phases, parked, checks, yard_clearance)
    return TrackResult(t=np.array(rec.t), state=states, measured=np.array(rec.measured),
                       inputs=inputs, phase=phase_arr,
                       step_status=np.array(rec.status, dtype=object).astype(str),
                       iterations=np.array(rec.iterations, dtype=int),
                       solve_time_s=np.array(rec.solve_time),
                       fallback=np.array(rec.fallback, dtype=bool), phase_end=d.phase_end,
                       metrics=metrics, status=status, reason=reason, parked=parked,
                       checks=checks, envelope=env, clearance=yard_clearance,
                       straighten_room_m=reference.straighten_room_m,
                       leg=np.array(rec.leg, dtype=int),
                       model_trailer_length_m=np.array(d.model_l1),
                       yard_clearance_m=(math.nan if reference.yard is None
                                         else reference.yard.clearance_m),
                       clearance_required_m=required_clearance(reference),
                       replans=tuple(d.replans))


def _verdict(outcome: Outcome | None, drives_reverse: bool, phases: tuple[str, ...],
             parked: bool, checks: dict[str, bool],
             yard_clearance: ClearanceReport | None) -> tuple[TrackStatus, str]:
    """The run's status and reason: how a phase ended it, else what the checks say."""
    if outcome is not None:
        return outcome.status, outcome.reason
    if not drives_reverse:
        return "not_parked", f"phases {phases} driven; the reverse leg was not part of the run"
    if parked:
        return "parked", "all checks passed"
    failed = [k for k, ok in checks.items() if not ok]
    reason = f"failed checks: {', '.join(failed)}"
    if yard_clearance is not None and yard_clearance.contact:
        reason += f" ({_contact_text(yard_clearance)})"
    return "not_parked", reason


def _check_matching(reference: Reference, controller: Controller) -> None:
    """The reference's speed profiles and the controller's bounds must keep the same limits,
    and both must model the same vehicle: they are built separately, so say when they differ."""
    limits = getattr(controller, "limits", None)
    if limits is not None and limits != reference.limits:
        raise ValueError(f"the reference keeps {reference.limits} but the controller "
                         f"{limits}: build both from the same TrackerSettings and vehicle, or "
                         f"pass Reference(..., limits=controller.limits)")
    params = getattr(controller, "params", None)
    if params is not None and not np.array_equal(params.lengths, reference.params.lengths):
        raise ValueError(f"the reference's vehicle lengths {reference.params.lengths} differ "
                         f"from the controller's {params.lengths}: use one VehicleParams")


def _driven_clearance(states: np.ndarray, substates: list[np.ndarray | None],
                      speeds: np.ndarray, dt: float, reference: Reference,
                      plant: PlantLike) -> ClearanceReport | None:
    """Certified clearance of the true motion to the yard, with the true vehicle's bodies
    (``speeds``: per step the largest |v| the plant applied), at the plant's samples within
    each step when it reports them for every step (the allowance between samples shrinks
    with their spacing), else at the steps."""
    if reference.yard is None:
        return None
    params = getattr(plant, "true_params", reference.params)
    fine = [s for s in substates if s is not None]
    if fine and len(fine) == len(speeds) and len({len(s) for s in fine}) == 1:
        k = len(fine[0])
        states = np.vstack([states[:1], *fine])
        speeds, dt = np.repeat(speeds, k), dt / k
    return certify_trajectory_clearance(states, speeds, dt, params, reference.yard)


def _contact_text(report: ClearanceReport) -> str:
    where = "" if report.at is None else f" at t = {report.at:.1f} s"
    return (f"the driven {report.body or 'body'} came within {report.min_m:.3f} m (certified) "
            f"of {report.obstacle!r}{where}: contact cannot be ruled out")
