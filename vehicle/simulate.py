"""The plant: the shared kinematic model integrated accurately, with mismatch and sensor noise.

The plant stands in for TruckSim. It integrates with CasADi's CVODES (error-controlled, tight
tolerances), so its accuracy does not depend on any controller's discretisation.

Optionally closer to a real truck: an input delay (``input_delay_s``: each command reaches
the actuators that much later, as through a CAN loop; zero before the first one arrives) and
a first-order steering actuator (``steer_lag_s``: the wheels follow the commanded steering
angle, itself the integral of the commanded rate, with that time constant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from vehicle.kinematics import NU, NX, dynamics, lagged_dynamics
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


SUBSAMPLES = 4
"""True states a step reports at equal spacing (:attr:`Plant.last_substates`): CVODES stops at
each, so a certificate of the driven motion gets samples a quarter of a step apart."""
_GRID = [k / SUBSAMPLES for k in range(1, SUBSAMPLES + 1)]


def _build_integrator(rtol: float, atol: float) -> ca.Function:
    # Time is scaled to [0, 1] so the step length is a parameter: one integrator for every dt.
    x = ca.SX.sym("x", NX)
    u = ca.SX.sym("u", NU)
    lengths = ca.SX.sym("lengths", 3)
    dt = ca.SX.sym("dt")
    ode = dt * dynamics(x, u, lengths)
    return ca.integrator("plant", "cvodes", {"x": x, "p": ca.vertcat(u, lengths, dt), "ode": ode},
                         0.0, _GRID, {"abstol": atol, "reltol": rtol})


def _build_lagged(rtol: float, atol: float) -> ca.Function:
    # State (x, y, θ0, θ1, δ, δ_cmd): δ_cmd integrates the commanded rate, δ follows it.
    x = ca.SX.sym("x", NX + 1)
    u = ca.SX.sym("u", NU)
    lengths = ca.SX.sym("lengths", 3)
    dt, tau = ca.SX.sym("dt"), ca.SX.sym("tau")
    ode = dt * lagged_dynamics(x, u, lengths, tau)
    return ca.integrator("plant_lag", "cvodes",
                         {"x": x, "p": ca.vertcat(u, lengths, dt, tau), "ode": ode},
                         0.0, _GRID, {"abstol": atol, "reltol": rtol})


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
    steer_lag_s
        Time constant of the steering actuator [s] (0: the wheels steer as commanded).
    input_delay_s
        Delay of every command [s] (0: none).
    """

    def __init__(self, params: VehicleParams, x0: Any, mismatch: Mismatch | None = None,
                 noise: Noise | None = None, seed: int = 0, rtol: float = 1e-10,
                 atol: float = 1e-10, steer_lag_s: float = 0.0,
                 input_delay_s: float = 0.0) -> None:
        check_nonnegative("Plant", "steer_lag_s", steer_lag_s, strict=False)
        check_nonnegative("Plant", "input_delay_s", input_delay_s, strict=False)
        self.steer_lag_s, self.input_delay_s = float(steer_lag_s), float(input_delay_s)
        self.params = params
        self.mismatch = mismatch or Mismatch()
        self.noise = noise or Noise()
        self.true_params = self.mismatch.apply(params)
        self._lengths = self.true_params.lengths
        self._integrator = (_build_lagged(rtol, atol) if self.steer_lag_s > 0
                            else _build_integrator(rtol, atol))
        self._pending: list[tuple[float, np.ndarray]] = []  # (time it arrives, command)
        self._acting = np.zeros(NU)  # the command the actuators follow now
        self.last_speed_bound = 0.0
        """max |v| the actuators applied over the last step (with a delay: older commands)."""
        self.last_substates: np.ndarray | None = None
        """(SUBSAMPLES, 5) true states at equal spacing over the last step, its end last
        (None when a delayed command arrived within the step and split it unevenly)."""
        self._rng = np.random.default_rng(seed)
        x0 = np.asarray(x0, dtype=float).reshape(-1)
        if x0.size != NX or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be {NX} finite numbers, got {x0!r}")
        self.state = x0.copy()
        self.time = 0.0
        self._commanded_steer = float(x0[4])

    def saturate(self, u: Any, dt: float) -> np.ndarray:
        """The input the actuators deliver: steering rate and angle within their limits."""
        v, delta_dot = (float(c) for c in np.asarray(u, dtype=float).reshape(-1))
        rate = self.params.max_steer_rate_radps
        delta_dot = min(max(delta_dot, -rate), rate)
        dmax = self.params.max_steer_rad
        delta = self.state[4] if self.steer_lag_s == 0.0 else self._commanded_steer
        # Never let the wheels pass the stop: the rate that reaches it exactly at the step's end.
        delta_dot = min(max(delta_dot, (-dmax - delta) / dt), (dmax - delta) / dt)
        return np.array([v, delta_dot])

    def step(self, u: Any, dt: float) -> np.ndarray:
        """Hold ``u`` for ``dt`` seconds; return the new true state."""
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        if self.input_delay_s == 0.0 and self.steer_lag_s == 0.0:
            applied = self.saturate(u, dt)
            self.last_speed_bound = abs(float(applied[0]))
            self.last_substates = self._advance(applied, dt)
            self.time += dt
            return self.state.copy()
        end = self.time + dt
        self._pending.append((self.time + self.input_delay_s, np.asarray(u, dtype=float)))
        speeds = [abs(float(self._acting[0]))]
        pieces: list[np.ndarray] = []
        while self.time < end - 1e-12:
            while self._pending and self._pending[0][0] <= self.time + 1e-12:
                self._acting = self._pending.pop(0)[1]
            upto = min(end, self._pending[0][0]) if self._pending else end
            h = max(upto - self.time, 1e-12)
            applied = self.saturate(self._acting, h)
            speeds.append(abs(float(applied[0])))
            pieces.append(self._advance(applied, h))
            self.time = upto if upto > self.time else self.time + h
        self.last_speed_bound = max(speeds)
        self.last_substates = pieces[0] if len(pieces) == 1 else None
        return self.state.copy()

    def _advance(self, applied: np.ndarray, h: float) -> np.ndarray:
        """Integrate the held input ``applied`` over ``h`` seconds; the true states at
        :data:`SUBSAMPLES` equal steps of it, (SUBSAMPLES, 5), the end last."""
        if self.steer_lag_s == 0.0:
            p = np.concatenate([applied, self._lengths, [h]])
            grid = np.asarray(self._integrator(x0=self.state, p=p)["xf"]).T
            self.state = grid[-1].copy()
            return grid
        x = np.concatenate([self.state, [self._commanded_steer]])
        p = np.concatenate([applied, self._lengths, [h, self.steer_lag_s]])
        grid = np.asarray(self._integrator(x0=x, p=p)["xf"]).T
        self.state, self._commanded_steer = grid[-1, :NX].copy(), float(grid[-1, NX])
        return grid[:, :NX]

    def measure(self) -> np.ndarray:
        """The state as the sensors report it (true state plus seeded Gaussian noise)."""
        return self.state + self._rng.normal(0.0, 1.0, NX) * self.noise.sigma
