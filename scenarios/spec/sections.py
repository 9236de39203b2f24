"""Scenario sections generated from the planner's and tracker's own settings dataclasses.

The dataclasses are the single source of truth for names, types and defaults; this module
derives a strict pydantic model from each (unknown keys, wrong types and NaN are rejected
with the dotted key), merges a partial YAML section onto the defaults (so setting one weight
keeps the others), and runs the dataclass's own range checks as part of validation.
"""

from __future__ import annotations

import dataclasses
import re
import typing
from collections.abc import Mapping
from typing import Any

from pydantic import BaseModel, ConfigDict, create_model, model_validator
from pydantic_core import PydanticCustomError

_CONFIG = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


def _deep_merge(base: Mapping[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    merged = dict(base)
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = _deep_merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def _plain(value: Any) -> Any:
    """A dataclass default as plain data (dicts, lists, scalars)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value


_DATACLASS_MESSAGE = re.compile(r"^(\w+)\.(\w+) (.*)$", re.DOTALL)


class SettingsSection(BaseModel):
    """Base of generated sections: knows its dataclass and builds it."""

    model_config = _CONFIG
    _dataclass: typing.ClassVar[type]

    def to_settings(self, **overrides: Any) -> Any:
        """The settings dataclass (nested sections become nested dataclasses)."""
        own = {f.name for f in dataclasses.fields(self._dataclass)}
        values = {}
        for name in type(self).model_fields:
            if name not in own:
                continue
            value = getattr(self, name)
            values[name] = value.to_settings() if isinstance(value, SettingsSection) else value
        values.update(overrides)
        return self._dataclass(**values)


def section_model(cls: type, default: Any = None, *, exclude: tuple[str, ...] = (),
                  extra_fields: Mapping[str, tuple[Any, Any]] | None = None,
                  name: str | None = None) -> type[SettingsSection]:
    """A strict pydantic model mirroring dataclass ``cls`` with defaults from ``default``.

    Parameters
    ----------
    cls
        The settings dataclass.
    default
        An instance supplying defaults (``cls()`` when omitted; nested dataclasses without
        defaults of their own take them from here).
    exclude
        Dataclass fields not exposed in the YAML section.
    extra_fields
        Additional YAML keys ``name: (type, default)`` that are not part of ``cls``.
    """
    default = cls() if default is None else default
    hints = typing.get_type_hints(cls)
    fields: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name in exclude:
            continue
        value = getattr(default, f.name)
        kind = hints[f.name]
        if dataclasses.is_dataclass(kind):
            sub = section_model(typing.cast(type, kind), value,
                                name=f"{name or cls.__name__}_{f.name}")
            fields[f.name] = (sub, sub.model_validate(_plain(value)))
        elif typing.get_origin(kind) is Mapping or kind is Mapping:
            fields[f.name] = (dict[str, Any], dict(value))
        else:
            fields[f.name] = (kind, value)
    for key, spec in (extra_fields or {}).items():
        fields[key] = spec
    defaults = {k: _plain(v[1]) if not isinstance(v[1], BaseModel) else v[1].model_dump()
                for k, v in fields.items()}
    skip = set(exclude) | set(extra_fields or {})

    def merge_defaults(data: Any) -> Any:
        # A partial section overrides single values; everything else keeps its default.
        return _deep_merge(defaults, data) if isinstance(data, Mapping) else data

    def run_dataclass_checks(self: SettingsSection) -> SettingsSection:
        values = {k: (v.to_settings() if isinstance(v, SettingsSection) else v)
                  for k, v in ((k, getattr(self, k)) for k in type(self).model_fields)
                  if k not in skip}
        try:
            cls(**{**{k: getattr(default, k) for k in exclude}, **values})
        except ValueError as exc:
            field, text = _split_message(str(exc))
            raise PydanticCustomError("settings_check", "{text}",
                                      {"text": text, "field": field}) from None
        return self

    validators: dict[str, Any] = {
        "merge_defaults": model_validator(mode="before")(merge_defaults),
        "run_dataclass_checks": model_validator(mode="after")(run_dataclass_checks),
    }
    model = create_model(name or f"{cls.__name__}Section", __base__=SettingsSection,
                         __validators__=validators, **fields)
    model._dataclass = cls
    return typing.cast(type[SettingsSection], model)


def _split_message(message: str) -> tuple[str, str]:
    """'TrackerSettings.solver must be ...' → ('solver', 'must be ...'); ('', message) else."""
    match = _DATACLASS_MESSAGE.match(message)
    return (match.group(2), match.group(3)) if match else ("", message)
