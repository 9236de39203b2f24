"""Settings of the tracker: frozen dataclasses, validated on construction.

The scenario YAML's ``tracker:`` section maps one-to-one onto :class:`TrackerSettings`
(nested sections onto the nested dataclasses). Every error names the field and, where the
value comes from a fixed set, lists the allowed values.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import Any

from vehicle.params import Limits, VehicleParams

SOLVERS = ("ipopt", "rti", "rti-c")
"""Allowed values of :attr:`TrackerSettings.solver`."""
QP_SOLVERS = ("qrqp", "osqp")
"""Allowed values of :attr:`TrackerSettings.qp_solver`."""
PHASES = ("forward", "straighten", "reverse")
"""The manoeuvre's phases, in order."""
REPLAN = ("cusps", "never")
"""Allowed values of :attr:`TrackerSettings.replan`."""


def _finite(owner: str, name: str, value: Any, *, minimum: float | None = None,
            strict: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{owner}.{name} must be a finite number, got {value!r}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        op = ">" if strict else ">="
        raise ValueError(f"{owner}.{name} must be {op} {minimum}, got {value!r}")


def _check_all(obj: Any, *, strict_positive: tuple[str, ...] = ()) -> None:
    """Every float field finite and >= 0 (> 0 for ``strict_positive``)."""
    owner = type(obj).__name__
    for f in fields(obj):
        value = getattr(obj, f.name)
        if f.type in ("float", float):
            _finite(owner, f.name, value, minimum=0.0, strict=f.name in strict_positive)


@dataclass(frozen=True)
class StateWeights:
    """Weights on the tracking errors of one stage (SI units: metres, radians).

    Longitudinal and lateral errors are measured in the frame of the reference pose, so a
    truck lagging behind a time-indexed reference is not steered off the path to catch up.
    """

    longitudinal: float = 0.0
    """Tractor rear axle: error along the reference heading [1/m²]."""
    lateral: float = 0.0
    """Tractor rear axle: error across the reference heading (cross-track) [1/m²]."""
    heading: float = 0.0
    """Tractor heading error θ0 − θ0_ref [1/rad²]."""
    trailer_longitudinal: float = 0.0
    """Trailer axle: error along the reference trailer heading [1/m²]."""
    trailer_lateral: float = 0.0
    """Trailer axle: error across the reference trailer heading [1/m²]."""
    trailer_heading: float = 0.0
    """Trailer heading error θ1 − θ1_ref [1/rad²]."""
    hitch: float = 0.0
    """Hitch angle error ψ − ψ_ref [1/rad²] (ψ_ref = 0 on straight references)."""
    steer: float = 0.0
    """Steering error δ − δ_ref [1/rad²] (δ_ref = atan(L0 κ) of the reference curvature)."""

    def __post_init__(self) -> None:
        _check_all(self)

    def as_tuple(self) -> tuple[float, ...]:
        """The weights in the order the NMPC stacks its residuals."""
        return tuple(float(getattr(self, f.name)) for f in fields(self))


@dataclass(frozen=True)
class InputWeights:
    """Weights on the inputs of one stage."""

    speed: float = 0.0
    """Speed error v − v_ref [s²/m²]."""
    steer_rate: float = 0.0
    """Steering rate δ̇ [s²/rad²]."""
    accel: float = 0.0
    """Speed change between consecutive steps, (v_k − v_{k−1}) / dt [s⁴/m²]."""

    def __post_init__(self) -> None:
        _check_all(self)

    def as_tuple(self) -> tuple[float, ...]:
        """The weights in the order the NMPC stacks its residuals."""
        return tuple(float(getattr(self, f.name)) for f in fields(self))


@dataclass(frozen=True)
class PhaseWeights:
    """The paper's four weights for one phase: path (Q_p, R_p) and terminal (Q_t, R_t)."""

    Q_p: StateWeights
    """Stage weights on the tracking errors, every step of the horizon."""
    R_p: InputWeights
    """Stage weights on the inputs, every step of the horizon."""
    Q_t: StateWeights
    """Terminal weights on the tracking errors at the end of the horizon."""
    R_t: InputWeights
    """Weights on the last input of the horizon (added to R_p there): asks for a steady end."""


def _forward_weights() -> PhaseWeights:
    return PhaseWeights(
        Q_p=StateWeights(longitudinal=2.0, lateral=200.0, heading=200.0, steer=5.0),
        R_p=InputWeights(speed=1.0, steer_rate=1.0, accel=0.1),
        Q_t=StateWeights(longitudinal=20.0, lateral=2000.0, heading=2000.0, steer=50.0),
        R_t=InputWeights(speed=10.0, steer_rate=1.0),
    )


def _straighten_weights() -> PhaseWeights:
    return PhaseWeights(
        Q_p=StateWeights(longitudinal=2.0, lateral=100.0, heading=100.0, trailer_lateral=20.0,
                         trailer_heading=50.0, hitch=20.0, steer=5.0),
        R_p=InputWeights(speed=1.0, steer_rate=1.0, accel=0.1),
        Q_t=StateWeights(longitudinal=20.0, lateral=1000.0, heading=1000.0,
                         trailer_lateral=200.0, trailer_heading=500.0, hitch=200.0, steer=50.0),
        R_t=InputWeights(speed=10.0, steer_rate=1.0),
    )


def _reverse_weights() -> PhaseWeights:
    # Reversing, the trailer leads and is open-loop unstable: weigh the trailer axle's
    # lateral offset and heading, keep the hitch small, and let the tractor follow.
    return PhaseWeights(
        Q_p=StateWeights(longitudinal=0.0, lateral=1.0, heading=0.0, trailer_longitudinal=2.0,
                         trailer_lateral=200.0, trailer_heading=400.0, hitch=20.0, steer=2.0),
        R_p=InputWeights(speed=1.0, steer_rate=1.0, accel=0.1),
        Q_t=StateWeights(lateral=10.0, trailer_longitudinal=20.0, trailer_lateral=2000.0,
                         trailer_heading=4000.0, hitch=200.0, steer=20.0),
        R_t=InputWeights(speed=10.0, steer_rate=1.0),
    )


def _reverse_leg_weights() -> PhaseWeights:
    # A curved reverse leg: the planned hitch is the model's; a trailer of another length
    # needs another hitch on the same trailer path, so along the horizon only the trailer's
    # pose is weighed and the model picks the hitch; the terminal weights (the reverse
    # phase's) still ask for the planned hitch and steering at the horizon's end. The leg
    # ends in the stall on a turn (the plan straightens the trailer only in its last
    # metres), and the trailer heading at rest is held to a tolerance (0.6°) far tighter,
    # as a share of the weight, than the lateral one (0.1 m): at the reverse phase's
    # terminal weights the horizon's end traded heading for lateral offset and the trailer
    # turned on past the slot line while the hitch came back to zero.
    rev = _reverse_weights()
    return PhaseWeights(Q_p=dataclasses.replace(rev.Q_p, hitch=0.0, steer=0.0), R_p=rev.R_p,
                        Q_t=dataclasses.replace(rev.Q_t, trailer_heading=40000.0),
                        R_t=rev.R_t)


@dataclass(frozen=True)
class TrackerWeights:
    """Weights per phase of the manoeuvre."""

    forward: PhaseWeights = field(default_factory=_forward_weights)
    """Forward leg: the tractor rear axle follows the planned path."""
    straighten: PhaseWeights = field(default_factory=_straighten_weights)
    """Straightening: the tractor drives on along the slot line, the trailer lines up."""
    reverse: PhaseWeights = field(default_factory=_reverse_weights)
    """Reverse: the trailer axle follows the slot line into the slot."""
    reverse_leg: PhaseWeights = field(default_factory=_reverse_leg_weights)
    """Reverse legs of a manoeuvre with cusps (the alley dock): the trailer axle follows
    the plan's curved trailer path (:meth:`TrackerSettings.for_legs`)."""

    def for_phase(self, phase: str) -> PhaseWeights:
        """The weights of ``phase`` (one of :data:`PHASES`)."""
        if phase not in PHASES:
            raise ValueError(f"phase must be one of {', '.join(map(repr, PHASES))}; "
                             f"got {phase!r}")
        weights: PhaseWeights = getattr(self, phase)
        return weights


@dataclass(frozen=True)
class ParkTolerances:
    """Independent acceptance checks of the final true state ("parked")."""

    lateral_m: float = 0.10
    """|Lateral offset of the trailer axle from the slot centre line|."""
    heading_deg: float = 0.6
    """|Trailer heading − slot heading|."""
    stop_m: float = 0.10
    """|Distance of the trailer's rear edge from the stop position|."""
    hitch_deg: float = 2.0
    """|Hitch angle| (tractor lined up with the trailer)."""
    clearance_m: float = 0.0
    """Minimum clearance of the swept envelope to the slot's side walls (0: no contact)."""

    def __post_init__(self) -> None:
        _check_all(self, strict_positive=("lateral_m", "heading_deg", "stop_m", "hitch_deg"))


@dataclass(frozen=True)
class TrackerSettings:
    """Everything the tracker needs beyond the vehicle and the reference path.

    ``None`` for a speed or acceleration means "take it from the vehicle parameters".
    """

    dt_s: float = 0.1
    """Control step [s]: the NMPC's discretisation and the zero-order hold of the loop."""
    horizon: int = 30
    """Number of NMPC steps in the prediction horizon."""
    solver: str = "ipopt"
    """'ipopt' (solve each step to convergence), 'rti' (real-time iteration: one
    Gauss-Newton SQP step per control step, QP solved by :attr:`qp_solver`) or 'rti-c'
    (the same step compiled from generated C; needs a C compiler, qp_solver 'qrqp')."""
    qp_solver: str = "qrqp"
    """QP solver of the 'rti' solver: 'qrqp' (active set) or 'osqp' (ADMM)."""
    rti_warmup_iterations: int = 20
    """'rti': SQP iterations at the first step and at each phase start (no warm start there)."""
    rk4_substeps: int = 1
    """RK4 substeps per control step in the NMPC's prediction model."""
    weights: TrackerWeights = field(default_factory=TrackerWeights)
    """Q_p, R_p, Q_t, R_t per phase."""
    forward_speed_kmh: float | None = None
    """Speed limit of the forward leg and of straightening, kept in closed loop (None: the
    vehicle's)."""
    reverse_speed_kmh: float | None = None
    """Speed limit of the reverse leg, kept in closed loop (None: the vehicle's)."""
    accel_mps2: float | None = None
    """Acceleration limit of the NMPC's speed input (None: the vehicle's max_accel_mps2)."""
    reference_accel_fraction: float = 0.6
    """The reference speed profile accelerates at this fraction of the limit, leaving the
    controller room to correct."""
    speed_margin: float = 0.0
    """The reference cruises at the speed limit / (1 + speed_margin), so the NMPC may go this
    fraction faster than the reference to catch up, never faster than the limit."""
    max_hitch_deg: float | None = None
    """Hard hitch-angle limit of the NMPC (None: the vehicle's max_hitch_deg)."""
    straighten_hitch_deg: float = 1.0
    """Straightening ends (the truck brakes to a stop) once |hitch| and the trailer's
    heading error to the slot line are both below this."""
    straighten_max_distance_m: float = 30.0
    """Straightening ends after at most this distance along the slot line (0: no straighten)."""
    straighten_allowance_m: float = 3.0
    """With a planned straighten extension: straightening ends at most this far beyond the
    plan's cusp (and never closer to the yard's obstacles or boundary than its clearance)."""
    stop_margin_m: float = 0.5
    """The trailer's rear edge stops this far before the slot's back wall (depth − margin)."""
    phase_timeout_s: float = 15.0
    """A phase whose reference has ended is closed after this long even if not at rest."""
    max_time_s: float = 400.0
    """The whole run ends (status 'timeout') after this simulated time."""
    max_consecutive_failures: int = 5
    """After this many failed solves in a row the truck brakes to a stop and the run ends."""
    standstill_mps: float = 0.01
    """Speed below which the truck counts as stopped (phase changes need a stop)."""
    settle_hitch_deg: float = 1.5
    """A manoeuvre with legs that ends in the stall with |hitch| above this (the mean of a
    few at-rest measurements) settles it before the stop counts: forward
    ``settle_distance_m`` steered to straighten the tractor, then back as far, straight
    (:mod:`tracker.settle`); 0: never. Below ``tolerances.hitch_deg``."""
    settle_distance_m: float = 1.0
    """How far the hitch-settling shuffle drives forward, then back [m]."""
    estimate_trailer_length: bool = True
    """Estimate the trailer's length (kingpin to axle) online from the measured headings,
    hitch and steering (:class:`tracker.estimation.TrailerLengthEstimator`) and give it to
    the NMPC's model and to the references' trailer geometry (the slot-line phases; legs
    keep the plan's trailer path with the hitch and tractor re-shaped for it). A trailer of
    the nominal length leaves the model nominal; false: the nominal length throughout."""
    clearance_allowance_m: float = 0.1
    """The NMPC keeps ``yard.clearance_m`` minus this tracking allowance from every obstacle
    and the drivable area's edge (separating lines along the horizon, softened); the
    parked check ``clearance_kept`` asks the driven clearance for as much [m]."""
    clearance_pieces: int = 2
    """Separating lines per body and horizon stage: the nearest pieces of the yard (0: the
    NMPC keeps no distance)."""
    clearance_step_travel: float = 0.75
    """Share f in [0, 1] of the motion between the NMPC's stages its rows allow for: each
    stage's rows also ask for f times half the farthest body point's travel over a step
    (from the speed, a decision, and the curvature and hitch the step can reach;
    :mod:`tracker.keep_clear`). 1: the predicted motion keeps the distance everywhere
    between the stages (the interval bound); 1/4: what the driven check, certified at a
    quarter step, subtracts; 0: the rows hold at the stages only."""
    clearance_penalty: float = 1000.0
    """Price of a metre of clearance given up in the NMPC's cost (the slack's exact ℓ1
    penalty; large enough that the distance is kept whenever it can be)."""
    clearance_terminal_factor: float = 3.0
    """The horizon's last stage prices a metre given up at this multiple of
    clearance_penalty (>= 1): the terminal weights, an order above the stage weights, would
    otherwise outbid the penalty there and the plan's end run into an obstacle."""
    safety_monitor: bool = True
    """Each step certify the clearance of the predicted horizon (the plan's inputs on the
    model, from the measured state) and of a stop braked from the next state; when either
    would come within safety_margin_m, brake to a stop and end with status
    'stopped_for_clearance'."""
    safety_margin_m: float = 0.05
    """The certified clearance the safety monitor asks of each predicted motion [m]: room
    for what its model gets wrong (the estimated trailer length, measurement noise), as the
    prediction is exact only for the model."""
    replan: str = "cusps"
    """'cusps': at each cusp of a manoeuvre with legs, standing still, re-plan the
    remaining legs from the measured state with the estimated trailer length (when the run
    is given a re-planner); 'never': drive the plan as planned."""
    tolerances: ParkTolerances = field(default_factory=ParkTolerances)
    """The independent 'parked' checks of the final state."""
    solver_options: Mapping[str, Any] = field(default_factory=dict)
    """Passed to the solver: IPOPT options as ``{"ipopt.tol": ...}`` or plain IPOPT names
    (prefixed for you); for 'rti', options of the QP solver."""

    def __post_init__(self) -> None:
        owner = "TrackerSettings"
        _finite(owner, "dt_s", self.dt_s, minimum=0.0, strict=True)
        for name, lo in (("horizon", 2), ("rti_warmup_iterations", 1), ("rk4_substeps", 1),
                         ("max_consecutive_failures", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < lo:
                raise ValueError(f"{owner}.{name} must be an integer >= {lo}, got {value!r}")
        if self.solver not in SOLVERS:
            raise ValueError(f"{owner}.solver must be one of {', '.join(map(repr, SOLVERS))}; "
                             f"got {self.solver!r}")
        if self.qp_solver not in QP_SOLVERS:
            raise ValueError(f"{owner}.qp_solver must be one of "
                             f"{', '.join(map(repr, QP_SOLVERS))}; got {self.qp_solver!r}")
        if self.solver == "rti-c" and self.qp_solver != "qrqp":
            # CasADi generates C for qrqp, not for OSQP.
            raise ValueError(f"{owner}.qp_solver must be 'qrqp' with solver 'rti-c' "
                             f"(the QP solver compiled to C); got {self.qp_solver!r}")
        for name in ("forward_speed_kmh", "reverse_speed_kmh", "accel_mps2", "max_hitch_deg"):
            value = getattr(self, name)
            if value is not None:
                _finite(owner, name, value, minimum=0.0, strict=True)
        if self.max_hitch_deg is not None and self.max_hitch_deg >= 90.0:
            raise ValueError(f"{owner}.max_hitch_deg must be < 90, got {self.max_hitch_deg!r}")
        _finite(owner, "reference_accel_fraction", self.reference_accel_fraction,
                minimum=0.0, strict=True)
        if self.reference_accel_fraction > 1.0:
            raise ValueError(f"{owner}.reference_accel_fraction must be in (0, 1], "
                             f"got {self.reference_accel_fraction!r}")
        for name in ("speed_margin", "straighten_max_distance_m", "straighten_allowance_m",
                     "stop_margin_m"):
            _finite(owner, name, getattr(self, name), minimum=0.0)
        for name in ("straighten_hitch_deg", "phase_timeout_s", "max_time_s", "standstill_mps"):
            _finite(owner, name, getattr(self, name), minimum=0.0, strict=True)
        _finite(owner, "settle_hitch_deg", self.settle_hitch_deg, minimum=0.0)
        self._check_clearance_keys(owner)
        _finite(owner, "settle_distance_m", self.settle_distance_m, minimum=0.0, strict=True)
        if not isinstance(self.estimate_trailer_length, bool):
            raise ValueError(f"{owner}.estimate_trailer_length must be true or false, "
                             f"got {self.estimate_trailer_length!r}")
        for name, cls in (("weights", TrackerWeights), ("tolerances", ParkTolerances)):
            if not isinstance(getattr(self, name), cls):
                raise ValueError(f"{owner}.{name} must be a {cls.__name__}, "
                                 f"got {type(getattr(self, name)).__name__}")
        if self.settle_hitch_deg >= self.tolerances.hitch_deg:
            raise ValueError(f"{owner}.settle_hitch_deg must be below tolerances.hitch_deg = "
                             f"{self.tolerances.hitch_deg}, got {self.settle_hitch_deg!r}")
        if not isinstance(self.solver_options, Mapping):
            raise ValueError(f"{owner}.solver_options must be a mapping, "
                             f"got {type(self.solver_options).__name__}")
        # Frozen means frozen: a read-only copy, so callers cannot mutate it afterwards.
        object.__setattr__(self, "solver_options", MappingProxyType(dict(self.solver_options)))

    def _check_clearance_keys(self, owner: str) -> None:
        _finite(owner, "clearance_allowance_m", self.clearance_allowance_m, minimum=0.0)
        _finite(owner, "clearance_penalty", self.clearance_penalty, minimum=0.0, strict=True)
        _finite(owner, "safety_margin_m", self.safety_margin_m, minimum=0.0)
        n = self.clearance_pieces
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ValueError(f"{owner}.clearance_pieces must be an integer >= 0, got {n!r}")
        _finite(owner, "clearance_step_travel", self.clearance_step_travel, minimum=0.0)
        _finite(owner, "clearance_terminal_factor", self.clearance_terminal_factor,
                minimum=1.0)
        if self.clearance_step_travel > 1.0:
            raise ValueError(f"{owner}.clearance_step_travel must be in [0, 1], "
                             f"got {self.clearance_step_travel!r}")
        if not isinstance(self.safety_monitor, bool):
            raise ValueError(f"{owner}.safety_monitor must be true or false, "
                             f"got {self.safety_monitor!r}")
        if self.replan not in REPLAN:
            raise ValueError(f"{owner}.replan must be one of {', '.join(map(repr, REPLAN))}; "
                             f"got {self.replan!r}")

    def limits(self, params: VehicleParams) -> Limits:
        """The limits the tracker keeps for vehicle ``params``: its own overrides of the
        speeds, the acceleration and the hitch, resolved once (:meth:`Limits.resolve`)."""
        return Limits.resolve(params, forward_speed_kmh=self.forward_speed_kmh,
                              reverse_speed_kmh=self.reverse_speed_kmh,
                              accel_mps2=self.accel_mps2, max_hitch_deg=self.max_hitch_deg)

    def speed_limits_mps(self, params: VehicleParams) -> tuple[float, float]:
        """(forward, reverse) speed limits [m/s] for vehicle ``params`` (from :meth:`limits`)."""
        lim = self.limits(params)
        return lim.forward_speed_mps, lim.reverse_speed_mps

    def for_legs(self) -> TrackerSettings:
        """The controller's settings for a manoeuvre driven as legs: its reverse phase
        weighted by :attr:`TrackerWeights.reverse_leg` (the paper's phases keep theirs)."""
        w = self.weights
        return dataclasses.replace(self, weights=dataclasses.replace(w, reverse=w.reverse_leg))

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the top-level fields (the keys of the YAML ``tracker:`` section)."""
        return tuple(f.name for f in fields(cls))
