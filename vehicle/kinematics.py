"""The one kinematic model of the tractor-semitrailer, shared by planner, tracker and plant.

State ``x = (x, y, θ0, θ1, δ)``: tractor rear-axle centre, tractor and trailer headings, front
steering angle. Input ``u = (v, δ̇)``: tractor rear-axle speed and steering rate. Parameters
``p = (L0, a, L1)``: tractor wheelbase, coupling offset ahead of the rear axle, kingpin to
trailer axle::

    ẋ = v cos θ0,   ẏ = v sin θ0,   ω0 = θ̇0 = v tan δ / L0,
    θ̇1 = (v sin(θ0 − θ1) + a ω0 cos(θ0 − θ1)) / L1,   δ̇ = u2.

Every function is written with CasADi operations, which accept Python floats as well as
SX/MX symbols, so the same source serves the NLP, the NMPC and the plant.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, Literal

import casadi as ca
import numpy as np

from vehicle.params import VehicleParams

NX = 5
NU = 2
STATE_NAMES = ("x", "y", "theta0", "theta1", "delta")
INPUT_NAMES = ("v", "delta_dot")

_CasadiTypes = (ca.SX, ca.MX, ca.DM)


def _is_symbolic(*values: Any) -> bool:
    return any(isinstance(v, _CasadiTypes) for v in values)


def _unpack(vector: Any, n: int) -> list[Any]:
    if isinstance(vector, _CasadiTypes):
        return [vector[i] for i in range(n)]
    flat = np.asarray(vector, dtype=float).reshape(-1)
    if flat.size != n:
        raise ValueError(f"expected a vector of length {n}, got {flat.size}")
    return [float(v) for v in flat]


def _pack(items: list[Any], symbolic: bool) -> Any:
    if symbolic:
        return ca.vertcat(*items)
    return np.array([float(v) for v in items])


def dynamics(x: Any, u: Any, lengths: Any) -> Any:
    """Time derivative of the state.

    Parameters
    ----------
    x, u, lengths
        State (5), input (2) and (L0, a, L1): floats/numpy or CasADi SX/MX/DM.

    Returns
    -------
    numpy.ndarray of shape (5,) for numeric arguments, a CasADi 5x1 column otherwise.
    """
    symbolic = _is_symbolic(x, u, lengths)
    _, _, th0, th1, delta = _unpack(x, NX)
    v, delta_dot = _unpack(u, NU)
    L0, a, L1 = _unpack(lengths, 3)
    omega0 = v * ca.tan(delta) / L0
    psi = th0 - th1
    omega1 = (v * ca.sin(psi) + a * omega0 * ca.cos(psi)) / L1
    return _pack([v * ca.cos(th0), v * ca.sin(th0), omega0, omega1, delta_dot], symbolic)


def lagged_dynamics(z: Any, u: Any, lengths: Any, tau: Any) -> Any:
    """Time derivative of the state with a first-order steering actuator.

    ``z = (x, y, θ0, θ1, δ, δ_cmd)``: the commanded angle δ_cmd integrates the input's rate
    u2 and the wheels follow it, δ̇ = (δ_cmd − δ) / tau. CasADi SX/MX only (the plant, the
    safety monitor).
    """
    rate = (z[NX] - z[4]) / tau
    return ca.vertcat(dynamics(z[:NX], ca.vertcat(u[0], rate), lengths), u[1])


def rk4(f: Callable[[Any], Any], x: Any, h: float) -> Any:
    """One explicit RK4 step of length h of the autonomous ODE ẋ = f(x)."""
    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def rk4_step(x: Any, u: Any, lengths: Any, dt: float, substeps: int = 1) -> Any:
    """One explicit RK4 step of length ``dt`` (split into ``substeps``), input held constant."""
    h = dt / substeps
    symbolic = _is_symbolic(x, u, lengths)
    xk: Any = x if symbolic else np.asarray(x, dtype=float).reshape(-1)
    for _ in range(substeps):
        xk = rk4(lambda w: dynamics(w, u, lengths), xk, h)
    return xk


def _symbols(sym: Literal["SX", "MX"]) -> tuple[Any, Any, Any]:
    if sym == "SX":
        return ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("p", 3)
    if sym == "MX":
        return ca.MX.sym("x", NX), ca.MX.sym("u", NU), ca.MX.sym("p", 3)
    raise ValueError(f"sym must be 'SX' or 'MX', got {sym!r}")


def dynamics_function(params: VehicleParams | None = None,
                      sym: Literal["SX", "MX"] = "SX") -> ca.Function:
    """``f(x, u) -> xdot`` for fixed ``params``, or ``f(x, u, p) -> xdot`` when params is None."""
    x, u, p = _symbols(sym)
    if params is None:
        return ca.Function("f", [x, u, p], [dynamics(x, u, p)], ["x", "u", "p"], ["xdot"])
    return ca.Function("f", [x, u], [dynamics(x, u, ca.DM(params.lengths))], ["x", "u"], ["xdot"])


def step_function(params: VehicleParams | None, dt: float, substeps: int = 1,
                  sym: Literal["SX", "MX"] = "SX") -> ca.Function:
    """``F(x, u) -> x_next``: RK4 over ``dt`` (``F(x, u, p)`` when params is None)."""
    if not dt > 0 or not math.isfinite(dt):
        raise ValueError(f"dt must be a finite number > 0, got {dt!r}")
    if substeps < 1:
        raise ValueError(f"substeps must be >= 1, got {substeps!r}")
    x, u, p = _symbols(sym)
    if params is None:
        return ca.Function("F", [x, u, p], [rk4_step(x, u, p, dt, substeps)],
                           ["x", "u", "p"], ["x_next"])
    return ca.Function("F", [x, u], [rk4_step(x, u, ca.DM(params.lengths), dt, substeps)],
                       ["x", "u"], ["x_next"])


def hitch_angle(state: Any) -> Any:
    """ψ = θ0 − θ1 (positive when the tractor is turned left of the trailer)."""
    if _is_symbolic(state):
        return state[2] - state[3]
    s = np.asarray(state, dtype=float)
    return s[..., 2] - s[..., 3]


def coupling_point(state: Any, lengths: Sequence[float] | np.ndarray) -> np.ndarray:
    """Kingpin position(s) for state(s) of shape (5,) or (N, 5)."""
    s = np.asarray(state, dtype=float)
    a = float(lengths[1])
    return np.stack([s[..., 0] + a * np.cos(s[..., 2]), s[..., 1] + a * np.sin(s[..., 2])], axis=-1)


def trailer_axle(state: Any, lengths: Sequence[float] | np.ndarray) -> np.ndarray:
    """Trailer axle centre(s) for state(s) of shape (5,) or (N, 5)."""
    s = np.asarray(state, dtype=float)
    L1 = float(lengths[2])
    kp = coupling_point(s, lengths)
    return np.stack([kp[..., 0] - L1 * np.cos(s[..., 3]),
                     kp[..., 1] - L1 * np.sin(s[..., 3])], axis=-1)


def steady_state_hitch(radius: float, lengths: Sequence[float] | np.ndarray) -> float:
    """Hitch angle on a steady left circle of the tractor rear axle with radius ``radius``.

    Steady state means θ̇1 = ω0, i.e. R sin ψ + a cos ψ = L1, whose solution is
    ψ = asin(L1 / √(R² + a²)) − atan2(a, R).
    """
    a, L1 = float(lengths[1]), float(lengths[2])
    hyp = math.hypot(radius, a)
    if L1 > hyp:
        raise ValueError(f"no steady state: trailer wheelbase {L1} exceeds √(R² + a²) = {hyp:.3f}")
    return math.asin(L1 / hyp) - math.atan2(a, radius)


def trailer_heading_slope(theta0: Any, theta1: Any, kappa: Any, direction: Any,
                          lengths: Any) -> Any:
    """dθ1/ds along the tractor rear-axle path: the hitch ODE in arc length.

    Dividing the time model by |v| gives, with ``direction`` d = +1 (forward) or −1
    (reverse) and κ0 the steering curvature tan δ / L0 (the vehicle's own sense)::

        dθ1/ds = d · (sin(θ0 − θ1) + a κ0 cos(θ0 − θ1)) / L1

    Floats/numpy or CasADi symbols alike (the planner integrates the trailer with it); numpy
    arrays in give a numpy array out, element-wise (the search integrates every primitive of
    a node at once).
    """
    a, L1 = _unpack(lengths, 3)[1:]
    psi = theta0 - theta1
    if _is_symbolic(theta0, theta1, kappa, direction, a, L1):
        return direction * (ca.sin(psi) + a * kappa * ca.cos(psi)) / L1
    return direction * (np.sin(psi) + a * np.asarray(kappa) * np.cos(psi)) / L1
