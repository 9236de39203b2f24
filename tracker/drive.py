"""The state of one closed-loop run, shared by its phases: the plant, the controller, the
measurements, the online trailer-length estimate, the clock and the record of every step.

A phase (:mod:`tracker.phases`) drives by calling :meth:`Drive.apply` (one control step held
over ``dt``) and :meth:`Drive.brake`; the controller only ever sees
:attr:`Drive.x_meas`, the plant's measurement, never the true state.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from tracker.estimation import TrailerLengthEstimator
from tracker.monitor import SafetyMonitor
from tracker.reference import Reference
from tracker.replan import Replanner, ReplanRecord
from tracker.results import StepResult
from tracker.samples import RefWindow
from tracker.settings import TrackerSettings

__all__ = ["Controller", "Drive", "PlantLike", "Recorder"]


class Controller(Protocol):
    """What :func:`tracker.closed_loop.run` needs from a controller
    (:class:`~tracker.nmpc.NmpcTracker`)."""

    settings: TrackerSettings
    N: int
    dt: float

    def step(self, x_meas: Any, ref: RefWindow, phase: str, v_prev: float) -> StepResult: ...

    def reset(self) -> None: ...


class PlantLike(Protocol):
    """What :func:`tracker.closed_loop.run` needs from a plant (:class:`vehicle.simulate.Plant`)."""

    state: np.ndarray

    def step(self, u: Any, dt: float) -> np.ndarray: ...

    def measure(self) -> np.ndarray: ...

    def saturate(self, u: Any, dt: float) -> np.ndarray: ...


class Recorder:
    """Per sample (true and measured state, time) and per step (input, phase, solver) records."""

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
        self.speed_bound: list[float] = []
        """Per step, max |v| the plant's actuators applied (a delayed plant: older commands)."""
        self.substates: list[np.ndarray | None] = []
        """Per step, the plant's true states at equal spacing within it (None: not known)."""
        self.current_leg = 0

    def add(self, u: np.ndarray, phase: str, status: str, iterations: int, solve_time: float,
            fallback: bool, t: float, x_true: np.ndarray, x_meas: np.ndarray) -> None:
        """One control step and the sample it ends at."""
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


class Drive:
    """One run in progress.

    Parameters
    ----------
    reference
        The manoeuvre's reference.
    controller
        The NMPC, reset.
    plant
        The simulated truck.
    replanner
        Re-plans the remaining legs at a cusp (None: never).
    """

    def __init__(self, reference: Reference, controller: Controller, plant: PlantLike,
                 replanner: Replanner | None = None) -> None:
        self.reference, self.controller, self.plant = reference, controller, plant
        self.replanner = replanner
        """Asked for new legs at each cusp (``replan: cusps``); None: never."""
        self.replans: list[ReplanRecord] = []
        """Every re-planning so far."""
        self.replanned = False
        """The reference's remaining legs were just replaced (the run rebuilds its phases)."""
        self.settings = controller.settings
        self.dt, self.N = controller.dt, controller.N
        set_yard = getattr(controller, "set_yard", None)
        if set_yard is not None:
            set_yard(reference.yard)
        set_delay = getattr(controller, "set_input_delay", None)
        if set_delay is not None:  # a known delay: the controller predicts over it
            set_delay(float(getattr(plant, "input_delay_s", 0.0)))
        self.rec = Recorder(plant.state, plant.measure())
        self.x_meas = self.rec.measured[0]
        # (a controller without set_model_lengths keeps its nominal model, and so do the
        # references, which must match it)
        self._set_lengths: Callable[[Any], None] | None = getattr(
            controller, "set_model_lengths", None)
        self.estimator = (TrailerLengthEstimator(reference.lengths, self.dt)
                          if self.settings.estimate_trailer_length
                          and self._set_lengths is not None else None)
        if self.estimator is not None:
            self.estimator.update(self.x_meas, 0.0)
        self.model_l1 = [reference.lengths[2]]
        """The model's trailer length from each sample on."""
        yard = reference.yard
        self.monitor = (SafetyMonitor(reference.params, yard, reference.accel_limit, self.dt,
                                      float(getattr(plant, "steer_lag_s", 0.0)),
                                      margin_m=self.settings.safety_margin_m)
                        if self.settings.safety_monitor and yard is not None
                        and not yard.is_empty else None)
        self.commanded_steer = float(self.x_meas[4])
        """The steering angle commanded so far (what a lagging actuator follows)."""
        """The safety monitor (None: off, or no yard)."""
        self.t, self.v_prev = 0.0, 0.0
        self.phase_end: dict[str, int] = {}
        """Sample index at which each finished phase ended (the last of a name)."""

    @property
    def lengths(self) -> tuple[float, float, float]:
        """The controller's model lengths (L0, a, L1) now (the estimate, else nominal)."""
        if self.estimator is None:
            return self.reference.lengths
        L0, a, L1 = (float(v) for v in self.estimator.lengths)
        return (L0, a, L1)

    def pending(self) -> np.ndarray:
        """(k, 2) the commands a delayed plant has not applied yet (the last k sent)."""
        delay = float(getattr(self.plant, "input_delay_s", 0.0))
        k = min(math.ceil(delay / self.dt - 1e-9), len(self.rec.inputs)) if delay > 0 else 0
        return np.array(self.rec.inputs[len(self.rec.inputs) - k:]).reshape(-1, 2)

    def out_of_time(self) -> bool:
        """The run's simulated time is up."""
        return self.t >= self.settings.max_time_s - 1e-9

    def mark_end(self, name: str) -> None:
        """Phase ``name`` ended at the current sample."""
        self.phase_end[name] = len(self.rec.t) - 1

    def apply(self, u: np.ndarray, label: str, sr: StepResult | None,
              open_loop: str = "braking") -> None:
        """Hold ``u`` (after the actuators' limits) over one step, measure, estimate, record;
        ``sr`` the solve that chose it (None: no solver ran, status ``open_loop``)."""
        applied = self.plant.saturate(u, self.dt)
        self.plant.step(applied, self.dt)
        dmax = self.reference.params.max_steer_rad
        self.commanded_steer = min(max(self.commanded_steer + float(applied[1]) * self.dt,
                                       -dmax), dmax)
        self.rec.speed_bound.append(float(getattr(self.plant, "last_speed_bound",
                                                  abs(float(applied[0])))))
        self.rec.substates.append(getattr(self.plant, "last_substates", None))
        self.t += self.dt
        self.v_prev = float(applied[0])
        self.x_meas = self.plant.measure()
        if self.estimator is not None and self._set_lengths is not None:
            self.estimator.update(self.x_meas, self.v_prev)
            self._set_lengths(self.estimator.lengths)
        self.model_l1.append(self.reference.lengths[2] if self.estimator is None
                             else float(self.estimator.lengths[2]))
        if sr is None:
            self.rec.add(applied, label, open_loop, 0, 0.0, False, self.t, self.plant.state,
                         self.x_meas)
        else:
            self.rec.add(applied, label, sr.status, sr.iterations, sr.solve_time_s,
                         sr.fallback, self.t, self.plant.state, self.x_meas)

    def actuator_steer(self) -> float:
        """The commanded angle the (lagging) actuator follows now: the commanded steering
        less the rates of the commands still on their way."""
        pending = self.pending()
        return self.commanded_steer - float(np.sum(pending[:, 1])) * self.dt

    def stop_for_clearance(self) -> None:
        """Drive the stop the monitor certified last (its inputs after the first: braking,
        steering as that candidate does), then brake on until at rest. Also the stop after
        too many solver failures: the last certified motion is the one known to keep clear."""
        stop = np.zeros((0, 2)) if self.monitor is None else self.monitor.stop
        for u in stop:
            if abs(self.v_prev) <= self.settings.standstill_mps or self.out_of_time():
                break
            self.apply(u, "braking", None)
        self.brake()

    def brake(self) -> None:
        """Decelerate at the limit with the wheels held, until at rest (or out of time)."""
        accel, s = self.reference.accel_limit, self.settings
        while abs(self.v_prev) > s.standstill_mps and self.t < s.max_time_s:
            v = math.copysign(max(0.0, abs(self.v_prev) - accel * self.dt), self.v_prev)
            self.apply(np.array([v, 0.0]), "braking", None)
