"""The NMPC tracker: a formulation and a solver backend, built once, warm-started each step.

The problem (model, cost, constraints, horizon, parameters) is
:class:`~tracker.formulation.Formulation`; the solver is a
:class:`~tracker.backends.Backend` chosen by ``TrackerSettings.solver`` (``ipopt``, ``rti``,
``rti-c``). Every control step only packs parameters (measured state, last speed, the
reference window, the phase's weights, the model's lengths) and picks the phase's bounds;
the backend solves from the previous plan shifted by one step. The tracker owns the plan and
what happens when a solve fails: the previous plan's next input (shifted once per failure in a
row), or braking without one.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from tracker.backends import CAPPED_APPLIED, Backend, make_backend
from tracker.formulation import N_INPUT_ERR, N_STATE_ERR, Formulation, as_lengths
from tracker.keep_clear import KeepClear
from tracker.results import BackendResult, StepResult
from tracker.samples import RefWindow
from tracker.settings import PHASES, TrackerSettings
from vehicle.kinematics import rk4_step
from vehicle.params import Limits, VehicleParams
from vehicle.yard import Yard

__all__ = ["CAPPED_APPLIED", "N_INPUT_ERR", "N_STATE_ERR", "NmpcTracker", "StepResult"]


class NmpcTracker:
    """NMPC path tracker for a tractor-semitrailer, built once.

    Parameters
    ----------
    params
        The controller's model of the vehicle (nominal lengths and limits).
    settings
        Horizon, step, solver, weights, limits.
    limits
        The resolved limits (default ``settings.limits(params)``), shared with the
        :class:`~tracker.reference.Reference`.
    """

    clock: Callable[[], float] = staticmethod(time.perf_counter)
    """The timer of each step's ``solve_time_s`` (wall time); a benchmark on a shared machine
    sets ``staticmethod(time.process_time)``, the process's CPU time."""

    def __init__(self, params: VehicleParams, settings: TrackerSettings | None = None,
                 limits: Limits | None = None) -> None:
        self.params = params
        self.settings = s = settings or TrackerSettings()
        self.limits = s.limits(params) if limits is None else limits
        """The limits kept."""
        self.formulation = Formulation(params, s, self.limits)
        """The optimal control problem."""
        self.backend: Backend = make_backend(self.formulation, s)
        """The solver backend; replace it (same protocol) to inject faults."""
        self.N, self.dt = self.formulation.N, self.formulation.dt
        self.lengths = tuple(float(v) for v in params.lengths)
        """The nominal (L0, a, L1)."""
        self.model_lengths = as_lengths(self.lengths)
        """The prediction model's (L0, a, L1) of the next step (:meth:`set_model_lengths`)."""
        self.max_hitch = self.limits.max_hitch_rad
        self.accel = self.limits.accel_mps2
        self.speed_limits = self.formulation.speed_limits
        self._ix, self._iu = self.formulation.ix, self.formulation.iu
        self._p = np.zeros(self.formulation.n_params)  # rewritten in full every step
        self._w: np.ndarray | None = None
        self._phase: str | None = None
        self._failures = 0
        self.n_solves = 0
        self.input_delay_s = 0.0
        """The known input delay the controller predicts over (:meth:`set_input_delay`)."""
        self._commands: list[np.ndarray] = []  # the last commands, newest last
        self.keep_clear: KeepClear | None = None
        """The separating lines of the yard driven in (:meth:`set_yard`); None: none."""

    # ------------------------------------------------------------------ views
    @property
    def constraint_groups(self) -> dict[str, slice]:
        """Rows of each named constraint group in g."""
        return self.formulation.constraint_groups

    @property
    def rti_functions(self) -> dict[str, ca.Function]:
        """'rti', 'rti-c': the step's Functions by role (interpreted), for C export."""
        return dict(getattr(self.backend, "functions", {}))

    @property
    def stored_plan(self) -> np.ndarray | None:
        """The last step's solution w (stages at ``formulation.ix`` / ``iu``) that the next step
        of the same phase shifts into its warm start; None after :meth:`reset` or a phase
        change. Writable in place: fault-injection tests poison it to check that a non-finite
        plan is dropped, never applied."""
        return self._w

    @property
    def library(self) -> Path | None:
        """'rti-c': the compiled library the step's Functions come from."""
        return getattr(self.backend, "library", None)

    # ------------------------------------------------------------------ stepping
    def reset(self) -> None:
        """Forget the warm start and the failure count; the model's lengths are nominal."""
        self._w, self._phase, self._failures = None, None, 0
        self.model_lengths = as_lengths(self.lengths)
        self._commands = []
        self.backend.reset()

    def set_input_delay(self, delay_s: float) -> None:
        """A known delay of every command [s]: each step first predicts the measured state
        over it with the commands still on their way, and plans from there."""
        if not (math.isfinite(delay_s) and delay_s >= 0.0):
            raise ValueError(f"input delay must be a finite number >= 0, got {delay_s!r}")
        self.input_delay_s = float(delay_s)
        self._commands = []

    def _initial_state(self, x_meas: Any) -> np.ndarray:
        """The plan's x_0: the measurement (its steering inside the stop: a noisy reading
        may pass it), predicted over a known input delay."""
        x0 = np.asarray(x_meas, dtype=float).reshape(-1).copy()
        dmax = self.limits.max_steer_rad
        x0[4] = min(max(x0[4], -dmax), dmax)
        if self.input_delay_s > 0.0:
            x0 = self._over_delay(x0)
            x0[4] = min(max(x0[4], -dmax), dmax)
        return x0

    def _over_delay(self, x0: np.ndarray) -> np.ndarray:
        """``x0`` predicted ``input_delay_s`` ahead under the commands sent in that time
        (command k steps back acts on [d − k dt, d − (k − 1) dt] from now)."""
        d, dt = self.input_delay_s, self.dt
        x = x0.copy()
        for k in range(len(self._commands), 0, -1):
            start, stop = max(0.0, d - k * dt), min(d, d - (k - 1) * dt)
            if stop - start > 1e-12:
                x = np.asarray(rk4_step(x, self._commands[-k], self.model_lengths,
                                        stop - start), dtype=float).reshape(-1)
        return x

    def set_yard(self, yard: Yard | None) -> None:
        """Keep ``yard.clearance_m − clearance_allowance_m`` from the yard's pieces from the
        next step on (None: the open plane; every line slot inactive)."""
        s = self.settings
        if yard is None or yard.is_empty or s.clearance_pieces == 0:
            self.keep_clear = None
            return
        keep = max(0.0, yard.clearance_m - s.clearance_allowance_m)
        between = ((self.dt, self.limits, s.clearance_step_travel)
                   if s.clearance_step_travel > 0.0 else None)
        self.keep_clear = KeepClear(self.params, yard, s.clearance_pieces, keep, between)

    def set_model_lengths(self, lengths: Any) -> None:
        """The prediction model's (L0, a, L1) from the next step on (e.g. an online estimate
        of the trailer's length); no rebuild: they are parameters of the formulation."""
        self.model_lengths = as_lengths(lengths)

    @property
    def consecutive_failures(self) -> int:
        """Failed solves in a row so far."""
        return self._failures

    def _pack(self, x0: np.ndarray, v_prev: float, ref: RefWindow, phase: str) -> np.ndarray:
        """The step's parameter vector, in a buffer reused by every step (valid until the
        next call)."""
        lines = travel = None
        if self.keep_clear is not None:
            lines, travel = self.keep_clear.rows(ref, self.model_lengths, self.predicted(phase))
        return self.formulation.pack(self._p, x0, v_prev, ref, phase, self.model_lengths,
                                     lines, travel)

    def predicted(self, phase: str) -> np.ndarray | None:
        """The states (N+1, 5) the stored plan predicts from this step on (shifted one step,
        its tail extended by holding the last input); None without a finite plan of
        ``phase``. The separating lines are taken on them."""
        if self._w is None or phase != self._phase or not np.all(np.isfinite(self._w)):
            return None
        states = self._w[self._ix]
        tail = np.asarray(rk4_step(states[-1], self._w[self._iu[-1]], self.model_lengths,
                                   self.dt), dtype=float).reshape(1, -1)
        return np.vstack([states[1:], tail])

    def step(self, x_meas: Any, ref: RefWindow, phase: str, v_prev: float) -> StepResult:
        """One control step.

        Parameters
        ----------
        x_meas
            The measured state (5,).
        ref
            The reference over the horizon (``horizon + 1`` stages).
        phase
            'forward', 'straighten' or 'reverse' (weights and speed direction).
        v_prev
            The speed applied over the previous step (for the acceleration bound).

        Returns
        -------
        StepResult
            The input to apply; on a failed solve, the previous plan's next input (fallback).
        """
        if phase not in PHASES:
            raise ValueError(f"phase must be one of {', '.join(map(repr, PHASES))}; got {phase!r}")
        if ref.speed.shape[0] != self.N:
            raise ValueError(f"reference window has {ref.speed.shape[0]} steps, the NMPC "
                             f"horizon is {self.N}")
        x0 = self._initial_state(x_meas)
        p = self._pack(x0, v_prev, ref, phase)
        lbx, ubx = self.formulation.bounds(phase)
        w_prev = None if self._w is None or phase != self._phase else self._w
        t0 = self.clock()
        result: BackendResult | None
        try:
            result = self.backend.solve(w_prev, p, lbx, ubx)
            success, status, iters = result.success, result.status, result.iterations
        except Exception as exc:  # a solver crash is a failed step, never a crashed loop
            result, success, status, iters = None, False, f"exception: {exc}", 0
        elapsed = self.clock() - t0
        self.n_solves += 1
        if result is not None and success and np.isfinite(result.w).all():
            self._failures = 0
            self._w, self._phase = result.w, phase
            w = result.w
            u = w[self._iu[0]].copy()
            fallback = False
        else:
            success = False
            w, u = self._fall_back(result, w_prev, p, lbx, ubx, phase, v_prev)
            fallback = True
        # The QP keeps the bounds to its tolerance; the truck keeps them exactly.
        u = np.clip(u, lbx[self._iu[0]], ubx[self._iu[0]])
        if self.input_delay_s > 0.0:
            self._commands = [*self._commands, u.copy()][-(math.ceil(
                self.input_delay_s / self.dt - 1e-9) + 1):]
        return StepResult(u=u, success=success, status=status, iterations=iters,
                          solve_time_s=elapsed, fallback=fallback,
                          consecutive_failures=self._failures,
                          states=w[self._ix], inputs=w[self._iu])  # (indexing copies)

    def _fall_back(self, result: BackendResult | None, w_prev: np.ndarray | None,
                   p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray, phase: str,
                   v_prev: float) -> tuple[np.ndarray, np.ndarray]:
        """The plan and input of a failed step.

        The previous plan, shifted by one more step per failure in a row, stays the warm
        start. A plan holding NaN/inf is no plan: it is dropped (and the backend's
        multipliers), so the next step starts cold instead of failing on it forever. Without
        a plan, brake at the acceleration limit with the wheels held.
        """
        self._failures += 1
        if self._w is not None and not np.all(np.isfinite(self._w)):
            self._w, self._phase = None, None
            self.backend.reset()
        if self._w is not None and phase == self._phase:
            self._w = self.formulation.shifted(self._w, p)
            return self._w, self._w[self._iu[0]].copy()
        guess = (result.guess if result is not None
                 else self.formulation.warm_start(w_prev, p, lbx, ubx))
        v = float(v_prev) if math.isfinite(v_prev) else 0.0
        u = np.array([math.copysign(max(0.0, abs(v) - self.accel * self.dt), v), 0.0])
        return guess.copy(), u

    def cost(self, w: np.ndarray, p: np.ndarray) -> float:
        """The NMPC objective at ``w`` (diagnostics)."""
        return float(self.formulation.cost(w, p))
