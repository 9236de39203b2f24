"""The scenario file format: pydantic models, strict, frozen, units in the key names.

Every section forbids unknown keys, numbers must be finite, and a value's type is not coerced
(a quoted "10" is not a number). Cross-field rules (a radius the steering cannot drive, a goal
on top of the start) are checked in :func:`check_consistency` after the fields themselves.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field

from planner.settings import PlanSettings
from scenarios.sections import section_model
from scenarios.yard_spec import YardSpec
from tracker.settings import TrackerSettings
from vehicle.params import BodyOutline, VehicleParams


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False,
                              use_attribute_docstrings=True)


class BodySpec(_Section):
    length_m: float = Field(gt=0)
    """Overall length, bumper to bumper."""
    width_m: float = Field(gt=0)
    """Overall width."""
    rear_overhang_m: float = Field(ge=0)
    """Reference axle (tractor: rear axle; trailer: its axle) back to the rear edge."""


_DEFAULT = VehicleParams()


class VehicleSpec(_Section):
    tractor_wheelbase_m: float = Field(_DEFAULT.tractor_wheelbase_m, gt=0)
    """L0, front axle to rear axle of the tractor."""
    coupling_offset_m: float = _DEFAULT.coupling_offset_m
    """a, fifth wheel ahead of the tractor rear axle (negative: behind)."""
    trailer_wheelbase_m: float = Field(_DEFAULT.trailer_wheelbase_m, gt=0)
    """L1, kingpin to trailer axle."""
    max_steer_deg: float = Field(_DEFAULT.max_steer_deg, gt=0, lt=90)
    """Steering limit |δ|."""
    max_steer_rate_deg_s: float = Field(_DEFAULT.max_steer_rate_deg_s, gt=0)
    """Steering-rate limit |δ̇|."""
    max_hitch_deg: float = Field(_DEFAULT.max_hitch_deg, gt=0, lt=90)
    """Hitch-angle limit |θ0 − θ1|."""
    forward_speed_kmh: float = Field(_DEFAULT.forward_speed_kmh, gt=0)
    """Speed on the forward leg."""
    reverse_speed_kmh: float = Field(_DEFAULT.reverse_speed_kmh, gt=0)
    """Speed reversing into the slot."""
    max_accel_mps2: float = Field(_DEFAULT.max_accel_mps2, gt=0)
    """Acceleration and braking limit."""
    tractor: BodySpec = BodySpec(**vars(_DEFAULT.tractor))
    """Tractor outline, from its rear axle."""
    trailer: BodySpec = BodySpec(**vars(_DEFAULT.trailer))
    """Trailer outline, from its axle."""

    def to_params(self) -> VehicleParams:
        values: dict[str, Any] = self.model_dump(exclude={"tractor", "trailer"})
        return VehicleParams(**values, tractor=BodyOutline(**self.tractor.model_dump()),
                             trailer=BodyOutline(**self.trailer.model_dump()))


class StartSpec(_Section):
    x_m: float
    """Tractor rear-axle centre, x."""
    y_m: float
    """Tractor rear-axle centre, y."""
    heading_deg: float
    """Tractor heading, counter-clockwise from +x."""
    hitch_deg: float = 0.0
    """Initial hitch angle θ0 − θ1."""
    steer_deg: float = 0.0
    """Initial steering angle (sets the path's start curvature)."""


class GoalSpec(_Section):
    x_m: float
    """Tractor rear-axle centre at the end of the forward leg, x."""
    y_m: float
    """Same, y."""
    heading_deg: float
    """Heading at the end of the forward leg (along the slot's centre line)."""
    heading_tolerance_deg: float = Field(5.0, ge=0, lt=90)
    """Allowed end-heading error of the planned path."""


class SlotSpec(_Section):
    x_m: float
    """Entrance centre, x."""
    y_m: float
    """Entrance centre, y."""
    heading_deg: float
    """Direction pointing out of the slot."""
    width_m: float = Field(gt=0)
    """Wall to wall."""
    depth_m: float = Field(gt=0)
    """Entrance to back wall."""


# The planner's and tracker's sections mirror their settings dataclasses (one source of truth
# for names, types and defaults); R_min and the sharpness bound belong to the task, so the
# planner section adds them (None: the scenario vehicle's steering-rate limit).
_PlannerSection: Any = section_model(
    PlanSettings, extra_fields={
        "min_radius_m": (Annotated[float, Field(gt=0)], 15.0),
        "max_sharpness_per_m2": (Annotated[float, Field(gt=0)] | None, None)},
    name="PlannerSection")
_TrackerSection: Any = section_model(TrackerSettings, name="TrackerSection")


class PlannerSpec(_PlannerSection):
    """Planner settings: :class:`planner.settings.PlanSettings`'s fields, ``min_radius_m`` and
    ``max_sharpness_per_m2`` (the task's, :class:`planner.settings.PlanTask`)."""


class TrackerSpec(_TrackerSection):
    """Tracker settings: the fields of :class:`tracker.settings.TrackerSettings`."""


class MismatchSpec(_Section):
    tractor_wheelbase_scale: float = Field(1.0, gt=0)
    """True L0 over the model's."""
    coupling_offset_scale: float = Field(1.0, gt=0)
    """True a over the model's."""
    trailer_wheelbase_scale: float = Field(1.0, gt=0)
    """True L1 over the model's."""


class NoiseSpec(_Section):
    position_m: float = Field(0.0, ge=0)
    """Standard deviation on x, y."""
    heading_deg: float = Field(0.0, ge=0)
    """Standard deviation on both headings."""
    steer_deg: float = Field(0.0, ge=0)
    """Standard deviation on the steering angle."""


class PlantSpec(_Section):
    mismatch: MismatchSpec = MismatchSpec()
    """True vehicle versus the controller's model."""
    noise: NoiseSpec = NoiseSpec()
    """Measurement noise."""
    seed: int = Field(0, ge=0)
    """Seed of the noise generator."""


class Scenario(_Section):
    name: str = Field(min_length=1)
    """Short identifier."""
    description: str = ""
    """What the scenario is for."""
    vehicle: VehicleSpec = VehicleSpec()
    """The truck."""
    start: StartSpec
    """Where the forward leg starts."""
    goal: GoalSpec | None = None
    """Where the forward leg ends: in front of the slot, on its centre line (required by the
    ``paper`` manoeuvre; not allowed with ``alley-dock``, where the slot defines the end)."""
    slot: SlotSpec
    """The parking slot."""
    planner: PlannerSpec = PlannerSpec()
    """Path planner settings."""
    tracker: TrackerSpec = TrackerSpec()
    """NMPC tracker settings."""
    plant: PlantSpec = PlantSpec()
    """Simulated truck: mismatch and noise."""
    yard: YardSpec | None = None
    """Obstacles, the apron or boundary, stalls; none: the open plane."""

    def vehicle_params(self) -> VehicleParams:
        return self.vehicle.to_params()


def check_consistency(scenario: Scenario) -> list[tuple[str, str]]:
    """Cross-field problems as (dotted key, message) pairs; empty when consistent."""
    problems: list[tuple[str, str]] = []
    v = scenario.vehicle
    if v.trailer.rear_overhang_m >= v.trailer.length_m:
        problems.append(("vehicle.trailer.rear_overhang_m",
                         f"must be shorter than vehicle.trailer.length_m = {v.trailer.length_m}"))
    if v.tractor.rear_overhang_m >= v.tractor.length_m:
        problems.append(("vehicle.tractor.rear_overhang_m",
                         f"must be shorter than vehicle.tractor.length_m = {v.tractor.length_m}"))
    if abs(v.coupling_offset_m) >= v.trailer_wheelbase_m:
        problems.append(("vehicle.coupling_offset_m",
                         f"|a| must be below vehicle.trailer_wheelbase_m = "
                         f"{v.trailer_wheelbase_m}"))
    r_steer = v.tractor_wheelbase_m / math.tan(math.radians(v.max_steer_deg))
    if scenario.planner.min_radius_m < r_steer:
        problems.append(("planner.min_radius_m",
                         f"{scenario.planner.min_radius_m} m is tighter than the steering limit "
                         f"allows; allowed: >= {r_steer:.3f} m (L0 / tan(max_steer_deg))"))
    if abs(scenario.start.steer_deg) > v.max_steer_deg:
        problems.append(("start.steer_deg", f"allowed: |value| <= vehicle.max_steer_deg = "
                                            f"{v.max_steer_deg}"))
    if abs(scenario.start.hitch_deg) > v.max_hitch_deg:
        problems.append(("start.hitch_deg", f"allowed: |value| <= vehicle.max_hitch_deg = "
                                            f"{v.max_hitch_deg}"))
    problems.extend(_goal_problems(scenario))
    widest = max(v.tractor.width_m, v.trailer.width_m)
    if scenario.slot.width_m <= widest:
        problems.append(("slot.width_m", f"{scenario.slot.width_m} m does not fit the vehicle; "
                                         f"allowed: > {widest} m (the widest body)"))
    return problems


def _goal_problems(scenario: Scenario) -> list[tuple[str, str]]:
    """The goal is the paper manoeuvre's; the alley dock ends where the slot says."""
    manoeuvre = scenario.planner.manoeuvre
    goal = scenario.goal
    if manoeuvre == "alley-dock":
        if goal is not None:
            return [("goal", "not allowed with planner.manoeuvre = 'alley-dock' (the slot "
                             "defines the end); remove goal, or use planner.manoeuvre = 'paper'")]
        return []
    if goal is None:
        return [("goal", f"required key is missing (planner.manoeuvre = {manoeuvre!r} drives "
                         f"to a goal; allowed without a goal: planner.manoeuvre = 'alley-dock')")]
    if math.hypot(goal.x_m - scenario.start.x_m, goal.y_m - scenario.start.y_m) < 1e-6:
        return [("goal", "the goal is the start position; allowed: a goal at least "
                         "1e-6 m away from start")]
    return []
