"""The plant: the shared kinematic model integrated accurately, with mismatch and sensor noise.

The plant stands in for TruckSim. It integrates with CasADi's CVODES (error-controlled, tight
tolerances), so its accuracy does not depend on any controller's discretisation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from vehicle.kinematics import NU, NX, dynamics
from vehicle.params import VehicleParams, check_nonnegative


@dataclass(frozen=True)
class Mismatch:
    """Scale factors between the true vehicle and the model the controller uses."""

    tractor_wheelbase_scale: float = 1.0
    """True L0 = scale × nominal L0."""
    coupling_offset_scale: float = 1.0
    """True a = scale × nominal a."""
    trailer_wheelbase_scale: float = 1.0
    """True L1 = scale × nominal L1."""

    def __post_init__(self) -> None:
        for name in ("tractor_wheelbase_scale", "coupling_offset_scale", "trailer_wheelbase_scale"):
            check_nonnegative("Mismatch", name, getattr(self, name), strict=True)

    def apply(self, params: VehicleParams) -> VehicleParams:
        return params.scaled(self.tractor_wheelbase_scale, self.coupling_offset_scale,
                             self.trailer_wheelbase_scale)


@dataclass(frozen=True)
class Noise:
    """Standard deviations of zero-mean Gaussian measurement noise."""

    position_m: float = 0.0
    """On x and y of the tractor rear axle."""
    heading_deg: float = 0.0
    """On both headings θ0 and θ1."""
    steer_deg: float = 0.0
    """On the measured steering angle."""

    def __post_init__(self) -> None:
        for name in ("position_m", "heading_deg", "steer_deg"):
            check_nonnegative("Noise", name, getattr(self, name), strict=False)

    @property
    def sigma(self) -> np.ndarray:
        h = math.radians(self.heading_deg)
        return np.array([self.position_m, self.position_m, h, h, math.radians(self.steer_deg)])


def _build_integrator(rtol: float, atol: float) -> ca.Function:
    # Time is scaled to [0, 1] so the step length is a parameter: one integrator for every dt.
    x = ca.SX.sym("x", NX)
    u = ca.SX.sym("u", NU)
    lengths = ca.SX.sym("lengths", 3)
    dt = ca.SX.sym("dt")
    ode = dt * dynamics(x, u, lengths)
    return ca.integrator("plant", "cvodes", {"x": x, "p": ca.vertcat(u, lengths, dt), "ode": ode},
                         0.0, 1.0, {"abstol": atol, "reltol": rtol})


class Plant:
    """The simulated truck.

    Parameters
    ----------
    params
        Nominal vehicle (the controller's model).
    x0
        Initial true state (5,).
    mismatch
        Scale factors turning the nominal lengths into the true ones.
    noise
        Measurement noise of :meth:`measure`.
    seed
        Seed of the noise generator (same seed, same measurements).
    """

    def __init__(self, params: VehicleParams, x0: Any, mismatch: Mismatch | None = None,
                 noise: Noise | None = None, seed: int = 0, rtol: float = 1e-10,
                 atol: float = 1e-10) -> None:
        self.params = params
        self.mismatch = mismatch or Mismatch()
        self.noise = noise or Noise()
        self.true_params = self.mismatch.apply(params)
        self._lengths = self.true_params.lengths
        self._integrator = _build_integrator(rtol, atol)
        self._rng = np.random.default_rng(seed)
        x0 = np.asarray(x0, dtype=float).reshape(-1)
        if x0.size != NX or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be {NX} finite numbers, got {x0!r}")
        self.state = x0.copy()
        self.time = 0.0

    def saturate(self, u: Any, dt: float) -> np.ndarray:
        """The input the actuators deliver: steering rate and angle within their limits."""
        v, delta_dot = (float(c) for c in np.asarray(u, dtype=float).reshape(-1))
        rate = self.params.max_steer_rate_radps
        delta_dot = min(max(delta_dot, -rate), rate)
        dmax = self.params.max_steer_rad
        delta = self.state[4]
        # Never let the wheels pass the stop: the rate that reaches it exactly at the step's end.
        delta_dot = min(max(delta_dot, (-dmax - delta) / dt), (dmax - delta) / dt)
        return np.array([v, delta_dot])

    def step(self, u: Any, dt: float) -> np.ndarray:
        """Hold ``u`` for ``dt`` seconds; return the new true state."""
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        applied = self.saturate(u, dt)
        p = np.concatenate([applied, self._lengths, [dt]])
        self.state = np.asarray(self._integrator(x0=self.state, p=p)["xf"]).reshape(-1)
        self.time += dt
        return self.state.copy()

    def measure(self) -> np.ndarray:
        """The state as the sensors report it (true state plus seeded Gaussian noise)."""
        return self.state + self._rng.normal(0.0, 1.0, NX) * self.noise.sigma
