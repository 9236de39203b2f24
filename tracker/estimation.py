"""Online estimate of the trailer's length L1 (kingpin to trailer axle) from measurements.

The hitch dynamics of the shared model (:mod:`vehicle.kinematics`) are linear in 1/L1::

    dθ1/dt = φ / L1,   φ = v (sin ψ + a κ0 cos ψ),   ψ = θ0 − θ1,   κ0 = tan δ / L0.

Differentiating a noisy heading amplifies its noise, so the regression is on integrated
quantities: over a sliding window of ``window_steps`` control steps the measured change of
the trailer heading, Δθ1, against the integral of φ (trapezoidal, with the speed applied
over each step and the measured hitch and steering). Scalar recursive least squares on
1/L1 with exponential forgetting; a window enters only when it is excited enough (the
predicted change |∫φ dt| / L1 is well above the heading noise), and the estimate is kept
in a physically plausible range around the nominal length. A prior at the nominal value,
worth a few windows, fades with the forgetting, so without excitation the estimate stays
nominal.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np

from vehicle.kinematics import hitch_angle


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class TrailerLengthEstimator:
    """Recursive least squares on 1/L1 from measured headings, hitch and steering.

    Parameters
    ----------
    lengths
        The nominal (L0, a, L1) [m]; L0 and a are taken as known.
    dt
        Control step [s] (the speed input is held over each step).
    window_steps
        Steps per regression window (integration filters the heading noise). The heading
        noise enters a window's Δθ1 only at its two ends, so a longer window raises the
        signal against it: the stop in the stall is only as good as the estimate (an error
        in L1 moves the trailer axle by as much), and on a gently curved reverse leg short
        windows leave the estimate centimetres off.
    forgetting
        Exponential forgetting factor per accepted window, in (0, 1].
    min_heading_change_rad
        Excitation gate: a window enters only when the change of θ1 it predicts at the
        nominal length is at least this.
    bounds
        The estimate's range as factors of the nominal L1.
    prior_windows
        Weight of the nominal value, in windows of the gate's excitation.
    resolution_m
        :attr:`lengths` gives L1 rounded to this: a converged estimate then leaves the
        model (and its warm start) alone from step to step, and one that has not moved off
        the nominal length gives the nominal model exactly.
    """

    def __init__(self, lengths: Any, dt: float, window_steps: int = 40,
                 forgetting: float = 0.995, min_heading_change_rad: float = 0.03,
                 bounds: tuple[float, float] = (0.75, 1.35), prior_windows: float = 3.0,
                 resolution_m: float = 0.01) -> None:
        L0, a, L1 = (float(v) for v in np.asarray(lengths, dtype=float).reshape(3))
        if not (L0 > 0 and L1 > 0 and dt > 0 and window_steps >= 1 and 0 < forgetting <= 1
                and 0 < bounds[0] <= 1 <= bounds[1] and prior_windows > 0 and resolution_m > 0):
            raise ValueError("TrailerLengthEstimator: lengths, dt, window_steps, forgetting, "
                             "bounds, prior_windows or resolution_m out of range")
        self.L0, self.a, self.nominal = L0, a, L1
        self.dt, self.window = dt, window_steps
        self.forgetting = forgetting
        self.min_excitation = min_heading_change_rad * L1  # in units of ∫φ dt [m rad]
        self.bounds = (bounds[0] * L1, bounds[1] * L1)
        self._prior = prior_windows * self.min_excitation ** 2
        self.resolution = resolution_m
        self.reset()

    def reset(self) -> None:
        """Back to the nominal length, no history."""
        self._sxx = self._prior
        self._sxy = self._prior / self.nominal
        self._phi: float | None = None  # φ at the last measurement (per unit speed: g)
        self._last: np.ndarray | None = None
        self._dtheta: deque[float] = deque(maxlen=self.window)
        self._integral: deque[float] = deque(maxlen=self.window)
        self.windows_used = 0
        """Windows that passed the excitation gate so far."""

    @property
    def trailer_length(self) -> float:
        """The current estimate of L1 [m], within :attr:`bounds`."""
        inv = self._sxy / self._sxx
        lo, hi = self.bounds
        # 1/L1 at or below 1/hi (zero or negative included) is the longest plausible trailer
        return hi if not inv > 1.0 / hi else max(lo, 1.0 / inv)

    @property
    def lengths(self) -> np.ndarray:
        """(L0, a, L1) with the estimated L1 to :attr:`resolution` (nominal + whole steps)."""
        steps = round((self.trailer_length - self.nominal) / self.resolution)
        return np.array([self.L0, self.a, self.nominal + steps * self.resolution])

    def _g(self, x: np.ndarray) -> float:
        """φ / v at a measurement: sin ψ + a κ0 cos ψ."""
        psi = float(hitch_angle(x))
        kappa0 = math.tan(float(x[4])) / self.L0
        return math.sin(psi) + self.a * kappa0 * math.cos(psi)

    def update(self, x_meas: Any, v: float) -> float:
        """Add the measurement after a step driven at speed ``v``; the estimate of L1.

        The first call (or the first after :meth:`reset`) only records the measurement.
        Non-finite measurements or speeds are skipped (the window restarts).
        """
        x = np.asarray(x_meas, dtype=float).reshape(-1)
        if not (np.all(np.isfinite(x)) and math.isfinite(v)):
            self._last = None
            self._dtheta.clear()
            self._integral.clear()
            return self.trailer_length
        g = self._g(x)
        if self._last is not None and self._phi is not None:
            self._dtheta.append(_wrap(float(x[3] - self._last[3])))
            self._integral.append(0.5 * v * (self._phi + g) * self.dt)
            if len(self._dtheta) == self.window:
                self._regress(sum(self._integral), sum(self._dtheta))
        self._last, self._phi = x, g
        return self.trailer_length

    def _regress(self, phi_integral: float, dtheta: float) -> None:
        if abs(phi_integral) < self.min_excitation:
            return
        lam = self.forgetting
        self._sxx = lam * self._sxx + phi_integral ** 2
        self._sxy = lam * self._sxy + phi_integral * dtheta
        self.windows_used += 1
