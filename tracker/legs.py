"""Legs of a manoeuvre with cusps (the alley dock), as the tracker drives them.

A :class:`Leg` is what the planner's leg samples become (no planner types here): the tractor
rear axle's path in driving order with both bodies' own headings and the steering curvature,
and the direction of travel. A :class:`LegPhase` is one leg time-indexed by a speed profile:

* a **forward** leg puts the tractor rear axle on the leg's samples (the NMPC's forward
  weights track it);
* a **reverse** leg also places the trailer axle on the plan's trailer path — the point the
  shared model's :func:`vehicle.kinematics.trailer_axle` gives for the planned state — with
  the planned trailer heading and hitch, which the reverse weights track (reversing is
  open-loop unstable: the trailer leads, the tractor follows).

The truck stops at each cusp; the next leg starts with a dwell in which it steers at rest to
that leg's start curvature (zero when the steering is continuous across the cusp).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from tracker.samples import RefWindow, SampledPath, SpeedProfile
from vehicle.kinematics import trailer_axle
from vehicle.params import VehicleParams

__all__ = ["LEG_DIRECTIONS", "Leg", "LegPhase", "LegSource", "leg_phase"]

LEG_DIRECTIONS = ("forward", "reverse")
"""Allowed :attr:`Leg.direction` values."""

_ARRAYS = ("s", "x", "y", "tractor_heading", "trailer_heading", "curvature")


@dataclass(frozen=True)
class Leg:
    """One leg: samples of the tractor rear axle in driving order.

    Headings are the bodies' own (on a reverse leg the tractor points against its travel);
    ``curvature`` is the steering curvature tan δ / L0 (positive: steering left).
    """

    direction: str
    """'forward' or 'reverse'."""
    s: np.ndarray
    """Distance driven along the leg, strictly increasing [m]."""
    x: np.ndarray
    """x of the tractor rear axle [m]."""
    y: np.ndarray
    """y of the tractor rear axle [m]."""
    tractor_heading: np.ndarray
    """θ0 [rad]."""
    trailer_heading: np.ndarray
    """θ1 [rad]."""
    curvature: np.ndarray
    """Steering curvature [1/m]."""
    lengths: tuple[float, float, float] | None = None
    """(L0, a, L1) the leg was planned for: its trailer headings follow the hitch ODE with
    these, so its trailer path is the trailer axle of these lengths (a re-plan at a cusp
    plans for the estimated trailer). None: the reference's model lengths."""

    def __post_init__(self) -> None:
        if self.direction not in LEG_DIRECTIONS:
            raise ValueError(f"Leg.direction must be one of {', '.join(map(repr, LEG_DIRECTIONS))}"
                             f"; got {self.direction!r}")
        arrays = {n: np.asarray(getattr(self, n), dtype=float).reshape(-1) for n in _ARRAYS}
        n = arrays["s"].size
        for name, arr in arrays.items():
            if arr.size != n or n < 2:
                raise ValueError(f"Leg.{name} has {arr.size} samples; s has {n} (>= 2 needed)")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"Leg.{name} must be finite")
        if np.any(np.diff(arrays["s"]) <= 0):
            raise ValueError("Leg.s must be strictly increasing")
        for name in ("tractor_heading", "trailer_heading"):
            arrays[name] = np.unwrap(arrays[name])
        # both headings on one branch, so that θ0 − θ1 is the hitch the reference asks for
        turns = round(float(arrays["tractor_heading"][0] - arrays["trailer_heading"][0])
                      / (2 * math.pi))
        arrays["tractor_heading"] = arrays["tractor_heading"] - 2 * math.pi * turns
        for name, arr in arrays.items():
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.lengths is not None:
            L0, a, L1 = (float(v) for v in np.asarray(self.lengths, dtype=float).reshape(3))
            if not (math.isfinite(a) and L0 > 0 and L1 > 0 and math.isfinite(L0 + L1)):
                raise ValueError(f"Leg.lengths must be (L0 > 0, a, L1 > 0), finite; got "
                                 f"{self.lengths!r}")
            object.__setattr__(self, "lengths", (L0, a, L1))

    def planned_for(self, default: tuple[float, float, float]) -> tuple[float, float, float]:
        """The lengths the leg was planned for: :attr:`lengths`, else ``default`` (the
        reference's model lengths)."""
        return default if self.lengths is None else self.lengths

    @property
    def sign(self) -> int:
        """+1 forward, −1 reverse."""
        return 1 if self.direction == "forward" else -1

    @property
    def length(self) -> float:
        """Distance driven [m]."""
        return float(self.s[-1] - self.s[0])

    def states(self, s: Any) -> np.ndarray:
        """Planned states (x, y, θ0, θ1, 0) at distances ``s`` (clamped, linear); the
        steering angle needs the wheelbase, so it is left 0 (see :meth:`LegPhase.window`)."""
        q = np.clip(np.asarray(s, dtype=float), self.s[0], self.s[-1])
        cols = [np.interp(q, self.s, getattr(self, n)) for n in _ARRAYS[1:5]]
        return np.stack([*cols, np.zeros_like(q)], axis=-1)

    def path(self) -> SampledPath:
        """The tractor rear axle's path with its direction of travel as heading (for
        cross-track errors and figures)."""
        travel = self.tractor_heading + (0.0 if self.sign > 0 else math.pi)
        return SampledPath(s=self.s, x=self.x, y=self.y, heading=travel,
                           curvature=self.sign * self.curvature)


@dataclass(frozen=True)
class LegPhase:
    """One leg as a time-indexed reference (the interface of
    :class:`tracker.reference.PhaseReference` that the closed loop uses)."""

    leg: Leg
    """The leg."""
    index: int
    """0-based position of the leg in the manoeuvre."""
    profile: SpeedProfile
    """Distance over phase time (a dwell first: steering at rest)."""
    lengths: tuple[float, float, float]
    """(L0, a, L1) of the controller's model."""
    end: dict[str, float] = field(default_factory=dict)
    """Where the tractor rear axle ends: {'x', 'y', 'heading'}."""

    @property
    def phase(self) -> str:
        """'forward' or 'reverse' (selects the NMPC's weights and speed bounds)."""
        return self.leg.direction

    @property
    def direction(self) -> int:
        """+1 forward, −1 reverse."""
        return self.leg.sign

    @property
    def duration(self) -> float:
        """Phase time at which the reference comes to rest [s]."""
        return self.profile.duration

    def window(self, tau: float, n: int, dt: float) -> RefWindow:
        """The reference at phase times tau + k dt, k = 0..n."""
        dist, _ = self.profile.at(tau + dt * np.arange(n + 1))
        st = self.leg.states(self.leg.s[0] + dist)
        kappa = np.interp(self.leg.s[0] + dist, self.leg.s, self.leg.curvature)
        axle = trailer_axle(st, self.lengths)
        return RefWindow(tractor=st[:, :3].copy(),
                         trailer=np.column_stack([axle, st[:, 3]]),
                         hitch=st[:, 2] - st[:, 3],
                         steer=np.arctan(self.lengths[0] * kappa),
                         speed=self.direction * np.diff(dist) / dt)


class LegSource(Protocol):
    """What :func:`leg_phase` reads of a reference (:class:`tracker.reference.Reference`)."""

    @property
    def legs(self) -> tuple[Leg, ...]: ...

    @property
    def lengths(self) -> tuple[float, float, float]: ...

    @property
    def params(self) -> VehicleParams: ...

    @property
    def forward_speed(self) -> float: ...

    @property
    def reverse_speed(self) -> float: ...

    @property
    def accel(self) -> float: ...


def leg_phase(reference: LegSource, index: int, state: Any) -> LegPhase:
    """Leg ``index`` of ``reference.legs`` starting from the (measured) ``state`` at rest.

    The dwell steers at rest from the measured steering angle to the leg's start curvature
    at half the rate limit; then the truck drives the leg's length at the direction's speed.
    The phase's lengths are those the leg was planned for (:meth:`Leg.planned_for`), so its
    trailer path is the plan's.
    """
    leg = reference.legs[index]
    lengths = leg.planned_for(reference.lengths)
    st = np.asarray(state, dtype=float).reshape(-1)
    L0 = lengths[0]
    rate = reference.params.max_steer_rate_radps
    dwell = abs(math.atan(L0 * float(leg.curvature[0])) - st[4]) / (0.5 * rate)
    speed = reference.forward_speed if leg.sign > 0 else reference.reverse_speed
    profile = SpeedProfile.trapezoid(leg.length, speed, reference.accel, dwell)
    end = {"x": float(leg.x[-1]), "y": float(leg.y[-1]),
           "heading": float(leg.tractor_heading[-1])}
    return LegPhase(leg, index, profile, lengths, end)
