"""Shared fixtures: the vehicle, small paths, trackers built once per session."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from tracker.nmpc import NmpcTracker
from tracker.reference import PhaseReference, Reference, SampledPath, Slot
from tracker.results import BackendResult, StepResult
from tracker.settings import TrackerSettings
from vehicle.params import VehicleParams


def straight_path(x0: float, y0: float, heading_deg: float, length: float,
                  ds: float = 0.1) -> SampledPath:
    """A straight line of ``length`` metres from (x0, y0)."""
    h = math.radians(heading_deg)
    s = np.arange(0.0, length + ds / 2, ds)
    return SampledPath(s=s, x=x0 + s * math.cos(h), y=y0 + s * math.sin(h),
                       heading=np.full(s.size, h), curvature=np.zeros(s.size))


def start_state(path: SampledPath, lateral: float = 0.0) -> np.ndarray:
    """Truck at rest at the path start, lined up, ``lateral`` metres to the left."""
    h = float(path.heading[0])
    return np.array([path.x[0] - lateral * math.sin(h), path.y[0] + lateral * math.cos(h),
                     h, h, 0.0])


@pytest.fixture(scope="session")
def params() -> VehicleParams:
    return VehicleParams()


@pytest.fixture(scope="session")
def ipopt_tracker(params: VehicleParams) -> NmpcTracker:
    return NmpcTracker(params, TrackerSettings(solver="ipopt"))


@pytest.fixture(scope="session")
def rti_tracker(params: VehicleParams) -> NmpcTracker:
    return NmpcTracker(params, TrackerSettings(solver="rti"))


def drive_line(tracker: NmpcTracker, path: SampledPath, slot: Slot, n: int,
               fault: Callable[[int, np.ndarray], None] | None = None
               ) -> tuple[PhaseReference, list[StepResult], np.ndarray]:
    """``n`` forward steps of ``tracker`` along ``path`` from a state 0.1 m to its left, the
    measurement held; ``fault(k, measurement)`` may spoil step k's measurement (or the
    tracker's stored plan) just before it. Returns the phase, the steps and the state."""
    ref = Reference(path, slot, tracker.params, tracker.settings)
    x = np.array([float(path.x[0]), float(path.y[0]) + 0.1, 0.0, 0.0, 0.0])
    phase = ref.phase("forward", x)
    tracker.reset()
    out: list[StepResult] = []
    v = 0.0
    for k in range(n):
        meas = x.copy()
        if fault is not None:
            fault(k, meas)
        sr = tracker.step(meas, phase.window(k * tracker.dt, tracker.N, tracker.dt), "forward",
                          v)
        out.append(sr)
        v = float(sr.u[0])
    return phase, out, x


class DyingBackend:
    """``nmpc``'s backend until its ``after``-th solve, then a failure every step (the warm
    start returned as the iterate): how a run that the solver gives up on is made."""

    def __init__(self, nmpc: NmpcTracker, after: int = 30) -> None:
        self.nmpc, self.real, self.after, self.calls = nmpc, nmpc.backend, after, 0

    def solve(self, *args: object) -> BackendResult:
        self.calls += 1
        if self.calls >= self.after:
            guess = self.nmpc.formulation.warm_start(*args)
            return BackendResult(guess, False, "Infeasible_Problem_Detected", 7, guess)
        return self.real.solve(*args)

    def reset(self) -> None:
        self.real.reset()
