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

import math
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from tracker.estimation import TrailerLengthEstimator
from tracker.legs import LegPhase, leg_phase
from tracker.metrics import compute_metrics, thin_by_distance
from tracker.reference import PhaseReference, Reference, RefWindow
from tracker.results import (
    TRACK_STATUSES,
    StepResult,
    TrackingError,
    TrackResult,
    TrackStatus,
)
from tracker.retarget import RetargetedLeg
from tracker.settings import PHASES, TrackerSettings
from tracker.settle import settle_inputs
from vehicle.clearance import ClearanceReport, certify_trajectory_clearance
from vehicle.geometry import swept_envelope
from vehicle.kinematics import hitch_angle, trailer_axle

__all__ = ["STATUSES", "Controller", "PlantLike", "TrackResult", "TrackingError",
           "parked_checks", "run"]

SETTLE = "settle"
"""Phase label of the hitch-settling shuffle at the end of a manoeuvre with legs."""
_SETTLE_HOLD_STEPS = 5

STATUSES = TRACK_STATUSES
"""Possible :attr:`TrackResult.status` values (:data:`tracker.results.TRACK_STATUSES`)."""


class Controller(Protocol):
    """What :func:`run` needs from a controller (:class:`~tracker.nmpc.NmpcTracker`)."""

    settings: TrackerSettings
    N: int
    dt: float

    def step(self, x_meas: Any, ref: RefWindow, phase: str, v_prev: float) -> StepResult: ...

    def reset(self) -> None: ...


class PlantLike(Protocol):
    """What :func:`run` needs from a plant (:class:`vehicle.simulate.Plant`)."""

    state: np.ndarray

    def step(self, u: Any, dt: float) -> np.ndarray: ...

    def measure(self) -> np.ndarray: ...

    def saturate(self, u: Any, dt: float) -> np.ndarray: ...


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
    return checks


class _Recorder:
    def __init__(self, x_true: np.ndarray, x_meas: np.ndarray) -> None:
        self.t = [0.0]
        self.state = [x_true.copy()]
        self.measured = [x_meas.copy()]
        self.inputs: list[np.ndarray] = []
        self.phase: list[str] = []
        self.status: list[str] = []
        self.iterations: list[int] = []
        self.solve_time: list[float] = []
        self.fallback: list[bool] = []
        self.leg: list[int] = []
        self.current_leg = 0

    def add(self, u: np.ndarray, phase: str, status: str, iterations: int, solve_time: float,
            fallback: bool, t: float, x_true: np.ndarray, x_meas: np.ndarray) -> None:
        self.leg.append(self.current_leg)
        self.inputs.append(u.copy())
        self.phase.append(phase)
        self.status.append(status)
        self.iterations.append(iterations)
        self.solve_time.append(solve_time)
        self.fallback.append(fallback)
        self.t.append(t)
        self.state.append(x_true.copy())
        self.measured.append(x_meas.copy())


def run(reference: Reference, controller: Controller, plant: PlantLike,
        phases: tuple[str, ...] = PHASES, envelope: bool = True) -> TrackResult:
    """Drive the manoeuvre in closed loop.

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
    stages = _stages(reference, phases)
    s = controller.settings
    dt, N = controller.dt, controller.N
    controller.reset()
    accel = reference.accel_limit
    rec = _Recorder(plant.state, plant.measure())
    x_meas = rec.measured[0]
    # (a controller without set_model_lengths keeps its nominal model, and so do the
    # references, which must match it)
    set_lengths = getattr(controller, "set_model_lengths", None)
    estimator = (TrailerLengthEstimator(reference.lengths, dt)
                 if s.estimate_trailer_length and set_lengths is not None else None)
    if estimator is not None:
        estimator.update(x_meas, 0.0)
    model_l1 = [reference.lengths[2]]
    t, v_prev = 0.0, 0.0
    phase_end: dict[str, int] = {}
    status: TrackStatus | None = None
    reason = ""

    def apply(u: np.ndarray, label: str, sr: StepResult | None,
              open_loop: str = "braking") -> None:
        nonlocal t, v_prev, x_meas
        applied = plant.saturate(u, dt)
        plant.step(applied, dt)
        t += dt
        v_prev = float(applied[0])
        x_meas = plant.measure()
        if estimator is not None:
            estimator.update(x_meas, v_prev)
            set_lengths(estimator.lengths)  # type: ignore[misc]
        model_l1.append(reference.lengths[2] if estimator is None
                        else float(estimator.lengths[2]))
        if sr is None:
            rec.add(applied, label, open_loop, 0, 0.0, False, t, plant.state, x_meas)
        else:
            rec.add(applied, label, sr.status, sr.iterations, sr.solve_time_s, sr.fallback, t,
                    plant.state, x_meas)

    def brake() -> None:
        # Decelerate at the limit with the wheels held, until at rest (or out of time).
        while abs(v_prev) > s.standstill_mps and t < s.max_time_s:
            v = math.copysign(max(0.0, abs(v_prev) - accel * dt), v_prev)
            apply(np.array([v, 0.0]), "braking", None)

    for name, leg_index in stages:
        rec.current_leg = leg_index
        ref = _stage_reference(reference, name, leg_index, x_meas, estimator)
        tau, braked = 0.0, False
        while True:
            if t >= s.max_time_s - 1e-9:
                status = "timeout"
                reason = f"max_time_s={s.max_time_s} reached in phase {name!r}"
                break
            window = ref.window(tau, N, dt)
            sr = controller.step(x_meas, window, name, v_prev)
            if sr.consecutive_failures >= s.max_consecutive_failures:
                status = "stopped_after_failures"
                reason = (f"{sr.consecutive_failures} consecutive solver failures in phase "
                          f"{name!r} at t={t:.1f} s (last status: {sr.status}); truck stopped")
                brake()
                break
            apply(sr.u, name, sr)
            tau += dt
            if isinstance(ref, PhaseReference) and name == "straighten" and not braked \
                    and _lined_up(x_meas, reference, s):
                ref, braked = ref.braked_at(tau, reference.accel), True
            if name == "straighten" and _at_room_end(x_meas, v_prev, reference, dt):
                brake()  # the controller may run ahead of its reference: never past the room
                braked = braked or _lined_up(x_meas, reference, s)
                phase_end[name] = len(rec.t) - 1
                break
            more = (reference.straighten_more(ref) if isinstance(ref, PhaseReference)
                    and name == "straighten" and not braked and tau >= ref.duration - 1e-9
                    else None)
            if more is not None:  # not yet lined up at the plan's cusp: use the allowance
                ref = more
            if tau >= ref.duration - 1e-9:
                at_rest = abs(v_prev) <= s.standstill_mps
                if at_rest or tau >= ref.duration + s.phase_timeout_s:
                    if not at_rest:
                        brake()
                    phase_end[name] = len(rec.t) - 1
                    break
        if (not status and isinstance(ref, PhaseReference) and name == "straighten"
                and not braked and reference.yard is not None):
            status, reason = "not_straightened", _straighten_shortfall(x_meas, reference, ref)
        if status:
            break
    if not status and reference.legs and stages[-1][0] == "reverse" and s.settle_hitch_deg > 0:
        lengths = reference.lengths if estimator is None else tuple(estimator.lengths)
        for u in _settle_hitch(rec, lengths, reference, s, dt,
                               lambda: apply(np.zeros(2), "reverse", None, "hold")):
            apply(u, SETTLE, None, "open-loop")
    states = np.array(rec.state)
    true_lengths = getattr(plant, "true_params", reference.params).lengths
    env = None
    if envelope:
        idx = thin_by_distance(states, reference.lengths)
        env = swept_envelope(states[idx], reference.params)
    inputs = np.array(rec.inputs).reshape(-1, 2)
    phase_arr = np.array(rec.phase, dtype=object).astype(str)
    metrics = compute_metrics(np.array(rec.t), states, inputs, phase_arr,
                              np.array(rec.solve_time), np.array(rec.fallback, dtype=bool),
                              reference, phase_end, env, true_lengths)
    yard_clearance = _driven_clearance(states, inputs, dt, reference, plant)
    checks = parked_checks(states[-1], reference, metrics.min_wall_clearance_m, s,
                           yard_clearance, true_lengths)
    parked = all(checks.values()) and "reverse" in phase_end
    if not status:
        if "reverse" not in [name for name, _ in stages]:
            status = "not_parked"
            reason = f"phases {phases} driven; the reverse leg was not part of the run"
        elif parked:
            status, reason = "parked", "all checks passed"
        else:
            failed = [k for k, ok in checks.items() if not ok]
            status, reason = "not_parked", f"failed checks: {', '.join(failed)}"
            if yard_clearance is not None and yard_clearance.contact:
                reason += f" ({_contact_text(yard_clearance)})"
    return TrackResult(t=np.array(rec.t), state=states, measured=np.array(rec.measured),
                       inputs=inputs, phase=phase_arr,
                       step_status=np.array(rec.status, dtype=object).astype(str),
                       iterations=np.array(rec.iterations, dtype=int),
                       solve_time_s=np.array(rec.solve_time),
                       fallback=np.array(rec.fallback, dtype=bool), phase_end=phase_end,
                       metrics=metrics, status=status, reason=reason, parked=parked,
                       checks=checks, envelope=env, clearance=yard_clearance,
                       straighten_room_m=reference.straighten_room_m,
                       leg=np.array(rec.leg, dtype=int),
                       model_trailer_length_m=np.array(model_l1))


def _stage_reference(reference: Reference, name: str, leg_index: int, x_meas: np.ndarray,
                     estimator: TrailerLengthEstimator | None,
                     ) -> PhaseReference | LegPhase | RetargetedLeg:
    """The reference of one stage. With an estimated trailer length the paper's slot-line
    phases place the trailer with it, and a leg's hitch, steering and tractor poses are
    re-shaped for it: the plan's trailer path stays the target, so a trailer longer than
    planned still reaches the cusp on its planned pose (and the stall along its planned
    path)."""
    if not reference.legs:
        lengths = None if estimator is None else tuple(estimator.lengths)
        return reference.phase(name, x_meas, lengths)
    leg = leg_phase(reference, leg_index, x_meas)
    if estimator is None:
        return leg
    return RetargetedLeg(leg, lambda: estimator.lengths)


def _settle_hitch(rec: _Recorder, lengths: Sequence[float], reference: Reference,
                  s: TrackerSettings, dt: float, hold: Callable[[], None]) -> list[np.ndarray]:
    """The shuffle that settles the hitch in the stall, or nothing when it is settled.

    The truck first stands still for a few steps (``hold``); the hitch it judges is the mean
    of those at-rest measurements, so one noisy sample neither starts nor shapes the shuffle.
    """
    start = len(rec.measured)
    for _ in range(_SETTLE_HOLD_STEPS):
        hold()
    at_rest = np.array(rec.measured[start:])
    hitch = float(np.mean(hitch_angle(at_rest)))
    if abs(math.degrees(hitch)) <= s.settle_hitch_deg:
        return []
    p = reference.params
    return settle_inputs(hitch, float(np.mean(at_rest[:, 4])), s.settle_distance_m, lengths,
                         p.max_steer_rad, 0.5 * p.max_steer_rate_radps,
                         reference.reverse_speed, reference.accel, dt)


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


def _stages(reference: Reference, phases: tuple[str, ...]) -> list[tuple[str, int]]:
    """(phase name, leg index) to drive in order: the reference's legs, else the phases
    (the paper's forward leg includes straightening; reverse is its second leg)."""
    if reference.legs:
        return [(leg.direction, i) for i, leg in enumerate(reference.legs)]
    return [(name, 1 if name == "reverse" else 0) for name in phases]


def _driven_clearance(states: np.ndarray, inputs: np.ndarray, dt: float, reference: Reference,
                      plant: PlantLike) -> ClearanceReport | None:
    """Certified clearance of the true motion to the yard, with the true vehicle's bodies."""
    if reference.yard is None:
        return None
    params = getattr(plant, "true_params", reference.params)
    speeds = inputs[:, 0] if inputs.size else np.zeros(0)
    return certify_trajectory_clearance(states, speeds, dt, params, reference.yard)


def _at_room_end(x_meas: np.ndarray, v: float, reference: Reference, dt: float) -> bool:
    """Braking at the limit from now on would end at (or past) the end of the yard's room."""
    if reference.yard is None or not math.isfinite(reference.straighten_limit_station):
        return False
    reach = abs(v) * dt + v * v / (2.0 * reference.accel_limit)
    station = float(reference.slot.station(x_meas[:2]))
    return v > 0.0 and station + reach >= reference.straighten_limit_station


def _contact_text(report: ClearanceReport) -> str:
    where = "" if report.at is None else f" at t = {report.at:.1f} s"
    return (f"the driven {report.body or 'body'} came within {report.min_m:.3f} m (certified) "
            f"of {report.obstacle!r}{where}: contact cannot be ruled out")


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
