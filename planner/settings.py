"""What to plan (:class:`PlanTask`) and how (:class:`PlanSettings`): frozen, validated dataclasses.

The scenario YAML's ``planner:`` section maps one to one onto :class:`PlanSettings`
(``model, continuity, weights{length, heading, smoothness}, starts, grid_per_segment,
max_iter, solver_options, ...``); ``min_radius_m``, ``max_sharpness_per_m2`` and the poses go
into :class:`PlanTask` because they describe the problem, not the method. The
conversion lives in ``scenarios`` (the planner never imports it).

Malformed values (wrong types, NaN, unknown names) raise :class:`ValueError` listing what is
allowed. A well-formed task that no curve can meet is *not* an error here: :func:`planner.plan`
returns an infeasible status with the reason.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any, Literal, get_args

from vehicle.params import VehicleParams
from vehicle.yard import Slot, Yard

__all__ = [
    "CONTINUITIES",
    "CUSP_STEERINGS",
    "MANOEUVRES",
    "MODELS",
    "Continuity",
    "CuspSteering",
    "Manoeuvre",
    "Model",
    "PlanSettings",
    "PlanTask",
    "Weights",
]

Model = Literal["quadratic", "cubic", "bspline", "hybrid"]
Continuity = Literal["g1", "g2"]
Manoeuvre = Literal["paper", "alley-dock"]
CuspSteering = Literal["at-rest", "continuous"]
MODELS: tuple[str, ...] = get_args(Model)
CONTINUITIES: tuple[str, ...] = get_args(Continuity)
MANOEUVRES: tuple[str, ...] = get_args(Manoeuvre)
CUSP_STEERINGS: tuple[str, ...] = get_args(CuspSteering)


def _finite(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _xy(name: str, value: Any) -> tuple[float, float]:
    try:
        seq = list(value)
    except TypeError:
        raise ValueError(f"{name} must be a pair (x, y) in metres, got {value!r}") from None
    if len(seq) != 2:
        raise ValueError(f"{name} must be a pair (x, y) in metres, got {value!r}")
    return _finite(f"{name}[0]", seq[0]), _finite(f"{name}[1]", seq[1])


@dataclass(frozen=True)
class PlanTask:
    """The forward leg to plan: start pose to goal pose with a turning-radius limit.

    Headings are radians, counter-clockwise from +x. The path is the trajectory of the tractor's
    rear-axle centre.
    """

    start_xy: tuple[float, float]
    """Start position (m)."""
    start_heading_rad: float
    """Start heading (rad); the path leaves the start exactly along it."""
    goal_xy: tuple[float, float]
    """Goal position (m), in front of the slot on its centre line."""
    goal_heading_rad: float
    """Goal heading (rad), the slot's centre-line direction."""
    heading_tolerance_rad: float = 0.0
    """Allowed end-heading deviation (rad, >= 0); 0 means exactly the goal heading."""
    start_curvature: float = 0.0
    """Signed path curvature at the start (1/m) = tan(δ0)/L0; used by ``continuity="g2"``."""
    min_radius_m: float = 15.0
    """Minimum turning radius R_min (m); the certified radius must not be below it."""
    max_sharpness_per_m2: float | None = None
    """Bound σ_max on ``|dκ/ds|`` (1/m²) for ``continuity="g2"``; None: the steering-rate limit
    of the task's vehicle at its forward speed, δ̇_max / (L0·v)
    (:attr:`VehicleParams.max_sharpness_per_m2`), or of the default truck without a vehicle.
    Read it through :attr:`sharpness_per_m2`."""
    vehicle: VehicleParams | None = None
    """The rig (lengths, bodies, hitch limit). With ``slot`` it makes :func:`planner.plan`
    return the manoeuvre's legs with certified clearance and hitch; None: the path only."""
    start_hitch_rad: float = 0.0
    """Hitch angle ψ = θ0 − θ1 at the start (rad): where the trailer integration begins."""
    yard: Yard | None = None
    """Obstacles, boundary and clearance to keep (None or empty: the open plane)."""
    slot: Slot | None = None
    """The slot the manoeuvre ends in (the reverse leg's stop position is inside it)."""
    stop_margin_m: float = 0.5
    """The trailer's rear edge stops this far before the slot's back wall (m, >= 0)."""
    straighten_hitch_deg: float = 1.0
    """The forward leg drives on along the goal line until |ψ| is at most this (deg, > 0):
    the trailer then counts as straight for the reverse leg."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_xy", _xy("start_xy", self.start_xy))
        object.__setattr__(self, "goal_xy", _xy("goal_xy", self.goal_xy))
        for name in ("start_heading_rad", "goal_heading_rad", "heading_tolerance_rad",
                     "start_curvature", "min_radius_m", "start_hitch_rad", "stop_margin_m",
                     "straighten_hitch_deg"):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        for name, kind in (("vehicle", VehicleParams), ("yard", Yard), ("slot", Slot)):
            value = getattr(self, name)
            if value is not None and not isinstance(value, kind):
                raise ValueError(f"{name} must be a {kind.__name__} or None, got {value!r}")
        if self.stop_margin_m < 0.0:
            raise ValueError(f"stop_margin_m must be >= 0, got {self.stop_margin_m}")
        if not 0.0 < self.straighten_hitch_deg < 90.0:
            raise ValueError(
                f"straighten_hitch_deg must be in (0, 90), got {self.straighten_hitch_deg}")
        if self.heading_tolerance_rad < 0.0:
            raise ValueError(
                f"heading_tolerance_rad must be >= 0, got {self.heading_tolerance_rad}"
            )
        if self.min_radius_m <= 0.0:
            raise ValueError(f"min_radius_m must be > 0, got {self.min_radius_m}")
        if self.max_sharpness_per_m2 is not None:
            v = _finite("max_sharpness_per_m2", self.max_sharpness_per_m2)
            if v <= 0.0:
                raise ValueError(f"max_sharpness_per_m2 must be > 0 or None, got {v}")
            object.__setattr__(self, "max_sharpness_per_m2", v)

    @property
    def sharpness_per_m2(self) -> float:
        """The sharpness bound σ_max in force (1/m²): the field, else the vehicle's limit."""
        if self.max_sharpness_per_m2 is not None:
            return self.max_sharpness_per_m2
        return float((self.vehicle or VehicleParams()).max_sharpness_per_m2)

    def pinned(self, **changes: Any) -> PlanTask:
        """A copy with ``changes`` whose sharpness bound stays the one in force here.

        Planners drop the vehicle, yard and slot from the tasks they solve in a local frame;
        pinning keeps those tasks at this task's σ_max rather than the default truck's.
        """
        return replace(self, max_sharpness_per_m2=self.sharpness_per_m2, **changes)

    @property
    def has_yard(self) -> bool:
        """True when there is something to keep clear of."""
        return self.yard is not None and not self.yard.is_empty

    @classmethod
    def from_degrees(
        cls,
        start_xy: Sequence[float],
        start_heading_deg: float,
        goal_xy: Sequence[float],
        goal_heading_deg: float,
        heading_tolerance_deg: float = 0.0,
        start_curvature: float = 0.0,
        min_radius_m: float = 15.0,
        max_sharpness_per_m2: float | None = None,
    ) -> PlanTask:
        """Build a task with headings in degrees."""
        return cls(
            start_xy=(start_xy[0], start_xy[1]),
            start_heading_rad=math.radians(start_heading_deg),
            goal_xy=(goal_xy[0], goal_xy[1]),
            goal_heading_rad=math.radians(goal_heading_deg),
            heading_tolerance_rad=math.radians(heading_tolerance_deg),
            start_curvature=start_curvature,
            min_radius_m=min_radius_m,
            max_sharpness_per_m2=max_sharpness_per_m2,
        )

    @classmethod
    def paper(cls, start_heading_deg: float = 0.0, heading_tolerance_deg: float = 0.0,
              min_radius_m: float = 15.0,
              max_sharpness_per_m2: float | None = None) -> PlanTask:
        """The paper's leg: (-10, 10) at the given heading to (0, 50) at 90°."""
        return cls.from_degrees((-10.0, 10.0), start_heading_deg, (0.0, 50.0), 90.0,
                                heading_tolerance_deg, 0.0, min_radius_m,
                                max_sharpness_per_m2)


@dataclass(frozen=True)
class Weights:
    """Objective weights: ``J = length·L + heading·Δψ² + smoothness·∫(dκ/ds)² ds``.

    ``L`` in m, ``Δψ`` the end-heading deviation in rad, ``∫(dκ/ds)² ds`` in 1/m³ (inside the
    pieces). Length dominates by default; the others break ties and keep curvature gentle.
    """

    length: float = 1.0
    """Weight of the path length (per m)."""
    heading: float = 10.0
    """Weight of the squared end-heading deviation (per rad²); matters when the tolerance > 0."""
    smoothness: float = 1.0
    """Weight of the curvature-rate integral ∫(dκ/ds)² ds (per 1/m³)."""

    def __post_init__(self) -> None:
        for name in ("length", "heading", "smoothness"):
            v = _finite(f"weights.{name}", getattr(self, name))
            if v < 0.0:
                raise ValueError(f"weights.{name} must be >= 0, got {v}")
            object.__setattr__(self, name, v)
        if self.length == 0.0:
            raise ValueError("weights.length must be > 0 (the planner minimises length)")


@dataclass(frozen=True)
class PlanSettings:
    """How to plan: the curve model, its continuity, the objective and the solver."""

    model: Model = "hybrid"
    """Curve family: one of ``quadratic, cubic, bspline, hybrid``."""
    continuity: Continuity = "g2"
    """``g1``: tangent-continuous (curvature may jump; the paper's hybrid, eqs. 14–15).
    ``g2``: curvature-continuous, start curvature = the task's, end curvature 0, and
    ``|dκ/ds|`` within the task's :attr:`PlanTask.sharpness_per_m2`."""
    weights: Weights = field(default_factory=Weights)
    """Objective weights (see :class:`Weights`)."""
    starts: int = 2
    """Number of starts (>= 1). hybrid/g2: the smooth optimal-control problem is solved from
    this many Dubins words, shortest first (a word no shorter than the best objective so
    far is deferred; the rest are tried only if none certifies).
    Other models: the NLP starts from the shortest Dubins path, the next word, then seeded
    perturbations of the first."""
    grid_per_segment: int = 24
    """Grid points per polynomial piece where the NLP constrains curvature, speed and
    sharpness (the certificate then checks the whole curve). hybrid/g2 uses the smooth
    optimal-control problem instead and needs the NLP only as a fallback."""
    max_iter: int = 500
    """IPOPT iteration limit per solve."""
    seed: int = 0
    """Seed of the random multi-starts (deterministic)."""
    solver_options: Mapping[str, Any] = field(default_factory=dict)
    """Extra options passed through to ``nlpsol('ipopt')``, e.g. ``{"ipopt.tol": 1e-9}``."""
    manoeuvre: Manoeuvre = "paper"
    """``paper``: the forward leg to the goal, then straight back (the paper's manoeuvre).
    ``alley-dock``: forward to a cusp the optimiser chooses, then reverse with the trailer
    turning into the slot (the slot defines the end; the goal is not used)."""
    max_legs: int = 4
    """Most legs of an ``alley-dock`` manoeuvre (>= 2: forward and reverse)."""
    end_hitch_deg: float = 1.0
    """``alley-dock``: the hitch |ψ| at the end is at most this (deg, in (0, 90))."""
    cusp_steering: CuspSteering = "at-rest"
    """At a cusp the truck stands still: ``at-rest`` lets it steer there (the curvature may
    jump), ``continuous`` keeps the steering curvature continuous across the cusp."""

    def __post_init__(self) -> None:
        self._check_manoeuvre()
        if self.model not in MODELS:
            raise ValueError(f"unknown model {self.model!r}; allowed: {', '.join(MODELS)}")
        if self.continuity not in CONTINUITIES:
            raise ValueError(
                f"unknown continuity {self.continuity!r}; allowed: {', '.join(CONTINUITIES)}"
            )
        if isinstance(self.weights, Mapping):
            allowed = ("length", "heading", "smoothness")
            unknown = sorted(set(self.weights) - set(allowed))
            if unknown:
                raise ValueError(f"unknown weights {unknown}; allowed: {', '.join(allowed)}")
            object.__setattr__(self, "weights", Weights(**self.weights))
        elif not isinstance(self.weights, Weights):
            raise ValueError(f"weights must be a Weights or a mapping, got {self.weights!r}")
        for name, low in (("starts", 1), ("grid_per_segment", 4), ("max_iter", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise ValueError(f"seed must be an integer, got {self.seed!r}")
        if not isinstance(self.solver_options, Mapping):
            raise ValueError(f"solver_options must be a mapping, got {self.solver_options!r}")
        # frozen all the way down: a read-only copy, so a cached problem's key cannot change
        object.__setattr__(self, "solver_options", MappingProxyType(dict(self.solver_options)))

    def _check_manoeuvre(self) -> None:
        if self.manoeuvre not in MANOEUVRES:
            raise ValueError(f"unknown manoeuvre {self.manoeuvre!r}; allowed: "
                             f"{', '.join(MANOEUVRES)}")
        if self.cusp_steering not in CUSP_STEERINGS:
            raise ValueError(f"unknown cusp_steering {self.cusp_steering!r}; allowed: "
                             f"{', '.join(CUSP_STEERINGS)}")
        v = self.max_legs
        if isinstance(v, bool) or not isinstance(v, int) or v < 2:
            raise ValueError(f"max_legs must be an integer >= 2 (a forward and a reverse "
                             f"leg), got {v!r}")
        hitch = _finite("end_hitch_deg", self.end_hitch_deg)
        if not 0.0 < hitch < 90.0:
            raise ValueError(f"end_hitch_deg must be in (0, 90), got {hitch}")
        object.__setattr__(self, "end_hitch_deg", hitch)
