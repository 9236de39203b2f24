"""A safety monitor independent of the optimiser: stop before a predicted contact.

Each control step, before the NMPC's input is applied, the monitor rolls the shared model
(the dynamics of :mod:`vehicle.kinematics`, the controller's current lengths, and a known
steering lag and input delay) forward from the measured state: over the plan's inputs for
the whole horizon, and over each *stop candidate*, the first input followed by braking at the
acceleration limit to rest —

* ``held``: with the wheels held (a stop that needs no steering to go right);
* ``retrace``: steering as the horizon does at the same travelled distance (for the
  kinematic model the path depends only on the steering as a function of distance, so this
  stop stays on the horizon's path; the steering's angle and rate limits are kept, and where
  the lag lets it leave the path, the rolled model shows it).

Every motion is certified against the yard between samples
(:func:`vehicle.clearance.certify_trajectory_clearance`). A step is accepted when the horizon
and at least one stop candidate keep clear (certified at least ``margin_m`` from everything);
the clear candidate (the one keeping the most)
becomes the stop a later refused step drives, its whole input sequence, steering included.
A refused step ends the run ``stopped_for_clearance`` naming the obstacle.
The monitor uses no solver output but the inputs, so a wrong or failed solve cannot pass it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from vehicle.clearance import ClearanceReport, certify_trajectory_clearance
from vehicle.kinematics import NX, lagged_dynamics, rk4, rk4_step
from vehicle.params import VehicleParams
from vehicle.yard import Yard

__all__ = ["STOP_CANDIDATES", "MonitorVerdict", "SafetyMonitor"]

STOP_CANDIDATES = ("retrace", "held")
"""The stop candidates."""
SUBSTEPS = 4
"""Default samples per control step of the certified motions."""


@dataclass(frozen=True)
class MonitorVerdict:
    """A refused step: which motion would touch, and its certificate."""

    motion: str
    """'horizon' (the plan's inputs) or 'stop' (first input, then braking)."""
    report: ClearanceReport
    """The certified clearance of that motion (for 'stop': the candidate keeping the most)."""
    candidate: str = ""
    """For 'stop': the candidate of :attr:`report` (:data:`STOP_CANDIDATES`)."""

    def reason(self, t: float) -> str:
        """The run's reason text."""
        r = self.report
        when = "" if r.at is None else f" {r.at:.1f} s ahead"
        what = f"{self.motion} motion" + (f" (the {self.candidate} stop, the best candidate)"
                                          if self.candidate else "")
        return (f"safety monitor at t = {t:.1f} s: the predicted {what} of the "
                f"{r.body or 'body'} would come within {r.min_m:.3f} m (certified) of "
                f"{r.obstacle!r}{when}; truck braked to a stop")


@dataclass(frozen=True)
class _Rollout:
    """A motion of the model: its inputs, states and certificate."""

    inputs: np.ndarray
    states: np.ndarray
    commanded: np.ndarray
    report: ClearanceReport

    def keeps(self, margin_m: float) -> bool:
        """Certified at least ``margin_m`` from everything, and no contact."""
        return self.report.min_m >= margin_m and not self.report.contact


class SafetyMonitor:
    """Certify each step's predicted motion against ``yard``.

    Parameters
    ----------
    params
        The controller's vehicle (body outlines, steering limits).
    yard
        Obstacles and boundary.
    accel
        The braking deceleration [m/s²] (the acceleration limit).
    dt
        Control step [s].
    steer_lag_s
        The steering actuator's known time constant [s] (0: none).
    margin_m
        The clearance a predicted motion must keep [m]: room for what the model gets wrong
        (the estimated trailer length, measurement noise), since the monitor is sound only
        for its model.
    substeps
        Samples per control step at which each motion is rolled and certified. The inputs
        are held over a step, so these are samples of the same motion; the certificate's
        allowance between samples shrinks with their spacing (it is about half the farthest
        body point's travel between two samples).
    """

    def __init__(self, params: VehicleParams, yard: Yard, accel: float, dt: float,
                 steer_lag_s: float = 0.0, substeps: int = SUBSTEPS,
                 margin_m: float = 0.0) -> None:
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"SafetyMonitor substeps must be an integer >= 1, got {substeps!r}")
        self.params, self.yard, self.accel, self.dt = params, yard, float(accel), float(dt)
        self.steer_lag_s = float(steer_lag_s)
        self.substeps = substeps
        self.margin_m = float(margin_m)
        self.stop: np.ndarray = np.zeros((0, 2))
        """The last certified stop after its first input (what a refused step drives)."""
        self.stop_candidate = ""
        """Which candidate :attr:`stop` is ('' before the first accepted step)."""

    def check(self, x_meas: Any, inputs: np.ndarray, lengths: Any,
              pending: np.ndarray | None = None,
              commanded_steer: float | None = None) -> MonitorVerdict | None:
        """None when the horizon and at least one stop candidate keep clear; else the verdict.

        Parameters
        ----------
        x_meas
            The measured state (5,).
        inputs
            (N, 2) the plan's inputs; the first is the one about to be applied.
        lengths
            The controller's model lengths (L0, a, L1).
        pending
            (k, 2) commands still on their way to the actuators (an input delay of k
            steps), applied before every motion.
        commanded_steer
            With a steering lag: the angle the actuator is following now [rad] (None: the
            measured one).
        """
        L0, a, L1 = (float(v) for v in np.asarray(lengths, dtype=float).reshape(3))
        model = replace(self.params, tractor_wheelbase_m=L0, coupling_offset_m=a,
                        trailer_wheelbase_m=L1)
        x0 = np.asarray(x_meas, dtype=float).reshape(-1).copy()
        x0[4] = min(max(x0[4], -model.max_steer_rad), model.max_steer_rad)
        plan = np.asarray(inputs, dtype=float).reshape(-1, 2)
        before = np.zeros((0, 2)) if pending is None else np.asarray(pending).reshape(-1, 2)
        cmd = float(x0[4]) if commanded_steer is None else float(commanded_steer)
        horizon = self._certify(x0, cmd, np.vstack([before, plan]), model)
        if not horizon.keeps(self.margin_m):
            return MonitorVerdict("horizon", horizon.report)
        stops = {name: self._certify(x0, cmd, np.vstack([before, stop]), model)
                 for name, stop in self._stop_candidates(x0, cmd, before, plan, horizon,
                                                        model).items()}
        best = max(stops, key=lambda name: stops[name].report.min_m)
        if not stops[best].keeps(self.margin_m):
            return MonitorVerdict("stop", stops[best].report, best)
        self.stop = stops[best].inputs[len(before) + 1:]
        self.stop_candidate = best
        return None

    def _stop_candidates(self, x0: np.ndarray, cmd: float, before: np.ndarray,
                        plan: np.ndarray, horizon: _Rollout,
                        model: VehicleParams) -> dict[str, np.ndarray]:
        """Each candidate's inputs: the plan's first input, then braking to rest
        (:data:`STOP_CANDIDATES`; the commands still on their way are not part of them)."""
        speeds = self._braking_speeds(float(plan[0, 0]))
        held = np.column_stack([speeds, np.zeros(len(speeds))])
        held[0, 1] = plan[0, 1]
        retrace = self._retrace(x0, cmd, before, plan[0], speeds[1:], horizon, model)
        return {"retrace": retrace, "held": held}

    def _braking_speeds(self, v: float) -> np.ndarray:
        """v, then braking at the limit to rest, one speed per step."""
        speeds = [v]
        while abs(v) > 1e-9:
            v = math.copysign(max(0.0, abs(v) - self.accel * self.dt), v)
            speeds.append(v)
        return np.array(speeds)

    def _retrace(self, x0: np.ndarray, cmd: float, before: np.ndarray, first: np.ndarray,
                 speeds: np.ndarray, horizon: _Rollout, model: VehicleParams) -> np.ndarray:
        """The first input, then ``speeds`` with the steering rate that brings the angle
        (with a lag: the commanded angle) to the horizon's at the distance travelled by the
        end of each step, inside the angle and rate limits."""
        lengths = (model.tractor_wheelbase_m, model.coupling_offset_m,
                   model.trailer_wheelbase_m)
        dmax, rate, dt = model.max_steer_rad, model.max_steer_rate_radps, self.dt
        lagged = self.steer_lag_s > 0.0
        path_s, path_steer = _steering_by_distance(
            horizon.inputs, horizon.commanded if lagged else horizon.states[:, 4], dt)
        start = len(before) + 1
        states, cmds = self._roll(x0, cmd, np.vstack([before, first[None]]), lengths, self.substeps)
        now = float(cmds[-1]) if lagged else float(states[-1, 4])
        s = float(np.sum(np.abs(horizon.inputs[:start, 0]))) * dt
        out = [np.asarray(first, dtype=float)]
        for v in speeds:
            s += abs(float(v)) * dt
            target = min(max(float(np.interp(s, path_s, path_steer)), -dmax), dmax)
            u = np.array([float(v), min(max((target - now) / dt, -rate), rate)])
            out.append(u)
            now = _steered(now, float(u[1]), dt / self.substeps, self.substeps, dmax)
        return np.array(out)

    def _certify(self, x0: np.ndarray, cmd: float, inputs: np.ndarray,
                 model: VehicleParams) -> _Rollout:
        """Roll ``inputs`` from x0 and certify the motion's clearance between samples."""
        lengths = (model.tractor_wheelbase_m, model.coupling_offset_m,
                   model.trailer_wheelbase_m)
        n = self.substeps
        states, commanded = self._roll(x0, cmd, inputs, lengths, n)
        report = certify_trajectory_clearance(states, np.repeat(np.abs(inputs[:, 0]), n),
                                              self.dt / n, model, self.yard)
        return _Rollout(inputs, states[::n], commanded[::n], report)

    def _roll(self, x0: np.ndarray, commanded: float, inputs: np.ndarray,
              lengths: tuple[float, ...], substeps: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """The model's states from x0 under ``inputs``, each held over a step of
        ``substeps`` samples (steering kept inside its stop), and the commanded angle at
        each sample (what a lagging actuator follows)."""
        n = len(inputs) * substeps
        z0 = np.concatenate([x0, [commanded]])
        if n == 0:
            return z0[None, :NX].copy(), z0[NX:].copy()
        roll = _rollout(self.dt / substeps, self.steer_lag_s, self.params.max_steer_rad, n)
        z = np.asarray(roll(z0, np.repeat(inputs, substeps, axis=0).T, np.asarray(lengths)))
        z = np.hstack([z0[:, None], z]).T
        return z[:, :NX], z[:, NX]


@lru_cache(maxsize=64)
def _rollout(h: float, tau: float, dmax: float, n: int) -> ca.Function:
    """``(z0, U (2, n), lengths) -> Z (6, n)``: n samples of length h of the shared model,
    z = (state, commanded angle), each input held over its sample, the wheels (with a lag
    tau > 0: following the commanded angle) and the command kept inside ±dmax."""
    z, u, p = ca.SX.sym("z", NX + 1), ca.SX.sym("u", 2), ca.SX.sym("p", 3)
    if tau > 0.0:
        nxt = rk4(lambda w: lagged_dynamics(w, u, p, tau), z, h)
    else:
        x = rk4_step(z[:NX], u, p, h)
        nxt = ca.vertcat(x, x[4])
    clamp = ca.fmin(ca.fmax(nxt[4:], -dmax), dmax)
    step = ca.Function("monitor_sample", [z, u, p], [ca.vertcat(nxt[:4], clamp)])
    return step.mapaccum(n)


def _steered(angle: float, rate: float, h: float, samples: int, dmax: float) -> float:
    """The angle (or, with a lag, the command) after ``samples`` samples of length h at a
    held steering rate, as :meth:`SafetyMonitor._roll` integrates it: the model's δ̇ (the
    command's rate) is the input itself, so its RK4 stage slopes are all ``rate``."""
    for _ in range(samples):
        angle = min(max(rk4(lambda _: rate, angle, h), -dmax), dmax)
    return angle


def _steering_by_distance(inputs: np.ndarray, steer: np.ndarray,
                          dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(distance travelled, steering) at the samples of a motion, the distances strictly
    increasing (of samples at one distance, the first: standing still steers no path)."""
    s = np.concatenate([[0.0], np.cumsum(np.abs(inputs[:, 0]) * dt)])
    keep = np.concatenate([[True], np.diff(s) > 1e-12])
    return s[keep], np.asarray(steer)[keep]
