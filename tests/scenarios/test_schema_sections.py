"""The scenario sections are generated from the dataclasses they configure: same keys, same
defaults, and every range bound one the dataclass itself enforces."""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest
from pydantic import BaseModel

from planner.settings import PlanSettings, PlanTask
from scenarios import InputError, load
from scenarios.spec import schema
from scenarios.spec.sections import section_model
from tracker.settings import TrackerSettings
from vehicle.params import BodyOutline, VehicleParams
from vehicle.simulate import Mismatch, Noise
from vehicle.yard import Slot

SECTIONS = [
    (schema.VehicleSpec, VehicleParams(), ()),
    (schema.MismatchSpec, Mismatch(), ()),
    (schema.NoiseSpec, Noise(), ()),
    # the planner section adds the task's keys (R_min and the like), fields of PlanTask
    (schema.PlannerSpec, PlanSettings(), tuple(f.name for f in dataclasses.fields(PlanTask))),
    (schema.TrackerSpec, TrackerSettings(), ()),
]


def _pairs(model: BaseModel, instance: Any, skip: tuple[str, ...] = (),
           prefix: str = "") -> list[tuple[str, Any, Any]]:
    """(dotted key, schema default, dataclass default) for every leaf field."""
    out = []
    for name, value in model:
        if name in skip:
            continue
        expected = getattr(instance, name)
        if isinstance(value, BaseModel):
            out += _pairs(value, expected, prefix=f"{prefix}{name}.")
        else:
            out.append((f"{prefix}{name}", value, expected))
    return out


@pytest.mark.parametrize(("spec", "instance", "extra"), SECTIONS,
                         ids=lambda v: getattr(v, "__name__", ""))
def test_every_schema_field_is_a_dataclass_field_with_its_default(spec, instance, extra):
    section = spec()
    keys = list(type(section).model_fields)
    own = [f.name for f in dataclasses.fields(instance)]
    assert [k for k in keys if k in own] == own, "every dataclass field, in its order"
    others = [k for k in keys if k not in own]
    assert all(k in extra for k in others), f"keys no dataclass owns: {others}"
    pairs = _pairs(section, instance, tuple(others))
    assert len(pairs) >= len(own)
    for key, got, expected in pairs:
        if isinstance(expected, float | int | str | bool | type(None)):
            assert got == expected, key
        else:  # a mapping (solver options): same items
            assert dict(got) == dict(expected), key


def test_the_slot_section_has_the_slot_dataclass_fields_all_required():
    assert list(schema.SlotSpec.model_fields) == [f.name for f in dataclasses.fields(Slot)]
    assert all(f.is_required() for f in schema.SlotSpec.model_fields.values())


def test_the_planner_radius_default_is_the_task_default():
    assert schema.PlannerSpec().min_radius_m == PlanTask.paper().min_radius_m


def test_changing_a_dataclass_default_changes_the_schema_default():
    @dataclasses.dataclass(frozen=True)
    class Steerier(VehicleParams):
        max_steer_deg: float = 30.0

    @dataclasses.dataclass(frozen=True)
    class Noisier(Noise):
        position_m: float = 0.07

    assert section_model(Steerier).model_validate({}).max_steer_deg == 30.0
    assert section_model(Noisier).model_validate({}).position_m == 0.07
    assert section_model(VehicleParams).model_validate({}).max_steer_deg == 35.0


def _violations(bound: dict[str, float]) -> list[float]:
    """Values just outside a pydantic bound."""
    out = []
    if "gt" in bound:
        out.append(bound["gt"])
    if "ge" in bound:
        out.append(bound["ge"] - 1e-9)
    if "lt" in bound:
        out.append(bound["lt"])
    return out


def _build(cls: type, dotted: str, value: float) -> None:
    head, _, rest = dotted.partition(".")
    if rest:  # a nested outline: rebuild it with the value
        base = VehicleParams()
        body = getattr(base, head)
        cls(**{head: BodyOutline(**{**dataclasses.asdict(body), rest: value})})
    else:
        cls(**{head: value})


BOUNDS = ([(VehicleParams, k, b) for k, b in schema.VEHICLE_BOUNDS.items()]
          + [(Slot, k, b) for k, b in schema.SLOT_BOUNDS.items()]
          + [(Mismatch, k, b) for k, b in schema.MISMATCH_BOUNDS.items()]
          + [(Noise, k, b) for k, b in schema.NOISE_BOUNDS.items()])


@pytest.mark.parametrize(("cls", "key", "bound"), BOUNDS,
                         ids=[f"{c.__name__}.{k}" for c, k, _ in BOUNDS])
def test_every_schema_bound_is_one_the_dataclass_enforces(cls, key, bound):
    for value in _violations(bound):
        with pytest.raises(ValueError, match=key.rpartition(".")[2]):
            _build(cls, key, value)


def test_bounds_must_name_fields_of_the_dataclass():
    with pytest.raises(TypeError, match="no field of it"):
        section_model(Noise, bounds={"position": {"ge": 0}})


def test_a_missing_slot_key_is_named():
    with pytest.raises(InputError, match=r"slot\.depth_m: required key is missing"):
        load("paper-perpendicular", ["slot={'x_m': 0, 'y_m': 0, 'heading_deg': 90, "
                                     "'width_m': 3.6}"])


def test_the_noise_bound_is_reported_with_its_key():
    with pytest.raises(InputError, match=r"plant\.noise\.heading_deg: .*greater than or equal"):
        load("paper-perpendicular", ["plant.noise.heading_deg=-0.5"])
