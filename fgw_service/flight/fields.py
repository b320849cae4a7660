"""Declared settings: each setting's type, default, bounds and help in one place (as ns-3
registers an attribute's default, help and range once), checked the same way however a setting
arrives.

A settings type is a frozen standard-library dataclass whose fields are annotated with pydantic's
``Field`` (``Annotated[float, Field(gt=0, description=...)]``). Built in Python, its
``__post_init__`` calls :func:`check_fields`, which validates every field against its annotation
and raises ``ValueError`` (``TypeError`` for a wrong type) whose message names the field; used
as a block of a scenario (``fgw_service.config``), pydantic reads the same annotations, so a YAML
key gets the same bounds and an error naming its key path.
"""

from __future__ import annotations

import dataclasses
import typing
from functools import cache
from typing import Annotated, Any

from pydantic import ConfigDict, Field, TypeAdapter, ValidationError

__all__ = ["Annotated", "Field", "Number", "check_fields", "field_annotation", "SETTINGS_CONFIG"]

#: how a setting's value is read: finite floats only
SETTINGS_CONFIG = ConfigDict(allow_inf_nan=False)

#: a number setting: an int or a float (never a bool or a string), stored as a float
Number = Annotated[float, Field(strict=True)]

# pydantic error types that mean "wrong type" rather than "bad value"
_TYPE_ERRORS = ("_type", "is_instance_of", "dataclass_exact_type", "model_type")


@cache
def _adapters(cls: type) -> tuple[tuple[str, TypeAdapter[Any]], ...]:
    hints = typing.get_type_hints(cls, include_extras=True)
    out = []
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        # a settings block inside a block validates itself (and pydantic forbids a config there)
        block = isinstance(hint, type) and dataclasses.is_dataclass(hint)
        out.append((f.name, TypeAdapter(hint, config=None if block else SETTINGS_CONFIG)))
    return tuple(out)


def check_fields(obj: object) -> None:
    """Validate (and normalise, e.g. a list to a tuple, an int to a float) every field of the
    settings dataclass ``obj`` against its annotation."""
    for name, adapter in _adapters(type(obj)):
        value = getattr(obj, name)
        try:
            checked = adapter.validate_python(value)
        except ValidationError as exc:
            err = exc.errors()[0]
            where = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in err["loc"])
            problem = err["msg"].replace("Input should be", "must be", 1)
            message = f"{name}{where}: {problem}, got {value!r}"
            if any(t in err["type"] for t in _TYPE_ERRORS):
                raise TypeError(message) from None
            raise ValueError(message) from None
        if checked is not value:
            object.__setattr__(obj, name, checked)


def field_annotation(cls: type, name: str) -> Any:
    """The annotation (type, bounds, help) of ``cls``'s field ``name`` with its default, to
    declare the same setting in another block (``Annotated[float, Field(...)]``)."""
    hints = typing.get_type_hints(cls, include_extras=True)
    default = next(f.default for f in dataclasses.fields(cls) if f.name == name)
    return Annotated[hints[name], Field(default=default)]
