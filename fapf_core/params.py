"""Plugin parameters: declared once as a pydantic model, used for validation, listing and tuning."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator

from .errors import ConfigError, did_you_mean
from .tomlio import message

#: sensor directions relative to the heading (rad), one or more, each in [-pi, pi]
Directions = Annotated[
    tuple[Annotated[float, Field(ge=-np.pi, le=np.pi)], ...], Field(min_length=1)
]


class Params(BaseModel):
    """Base of every plugin's parameter model: unknown keys are refused, values are immutable,
    numbers are finite and a boolean is not taken for a number (pydantic would read true as 1)."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False
    )

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_for_number(cls, value: Any, info: ValidationInfo) -> Any:
        annotation = cls.model_fields[info.field_name].annotation if info.field_name else None
        if isinstance(value, bool) and annotation in (int, float):
            raise ValueError(f"expected a number, got the boolean {str(value).lower()}")
        return value


def param(
    default: Any,
    *,
    lo: float | None = None,
    hi: float | None = None,
    unit: str = "",
    tunable: bool = False,
    description: str,
) -> Any:
    """Declare one parameter: default, bounds [lo, hi], SI unit, and whether PSO may tune it."""
    if tunable and (lo is None or hi is None):
        raise ValueError(f"tunable parameter needs both bounds: {description}")
    return Field(
        default,
        ge=lo,
        le=hi,
        description=description,
        json_schema_extra={"unit": unit, "tunable": tunable, "lo": lo, "hi": hi},
    )


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter as the CLI lists it and the optimiser searches it."""

    name: str
    default: Any
    lo: float | None
    hi: float | None
    unit: str
    tunable: bool
    description: str


def describe(model: type[Params]) -> list[ParamSpec]:
    """List the declared parameters of a model, in declaration order."""
    specs = []
    for name, field in model.model_fields.items():
        extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
        specs.append(
            ParamSpec(
                name=name,
                default=field.default,
                lo=extra.get("lo"),  # type: ignore[arg-type]
                hi=extra.get("hi"),  # type: ignore[arg-type]
                unit=str(extra.get("unit", "")),
                tunable=bool(extra.get("tunable", False)),
                description=field.description or "",
            )
        )
    return specs


def _table(model: type[Params], loc: Sequence[Any], values: Any) -> tuple[type[Params], Any]:
    """The nested parameter table (a field typed by another Params model) that `loc` points
    into, and its values: so errors in e.g. [sources.gen.crossing] name that table's keys."""
    for part in loc:
        field = model.model_fields.get(str(part))
        inner = field.annotation if field is not None else None
        if not (isinstance(inner, type) and issubclass(inner, Params)):
            break
        model = inner
        values = values.get(str(part), {}) if isinstance(values, Mapping) else {}
    return model, values


def _explain(model: type[Params], err: dict[str, Any], values: Mapping[str, Any]) -> str:
    loc = [str(part) for part in err["loc"]]
    name = ".".join(loc) or "(root)"
    model, values = _table(model, loc[:-1], values)
    if err["type"] == "extra_forbidden":
        return (
            f"unknown parameter {name!r}{did_you_mean(loc[-1], model.model_fields)}; "
            f"known: {', '.join(model.model_fields)}"
        )
    spec = {s.name: s for s in describe(model)}.get(loc[-1]) if loc else None
    range_error = err["type"] in {"greater_than_equal", "less_than_equal"}
    if spec is not None and (spec.lo, spec.hi) != (None, None) and range_error:
        unit = f" {spec.unit}" if spec.unit else ""
        return (
            f"parameter {name!r} = {values.get(spec.name)!r} is outside the allowed range "
            f"[{spec.lo}, {spec.hi}]{unit}"
        )
    return f"parameter {name!r}: {message(err)}"


def build_params(model: type[Params], values: Mapping[str, Any] | None, *, source: str) -> Params:
    """Validate `values` against `model`; refuse unknown or out-of-range ones naming `source`."""
    values = dict(values or {})
    try:
        return model.model_validate(values)
    except ValidationError as exc:
        first = exc.errors()[0]
        field = ".".join(str(p) for p in first["loc"])
        raise ConfigError(source, field, _explain(model, dict(first), values)) from None


def searchable(spec: ParamSpec) -> bool:
    """Whether an optimiser can search the parameter: a number with both bounds."""
    number = isinstance(spec.default, (int, float)) and not isinstance(spec.default, bool)
    return number and spec.lo is not None and spec.hi is not None


def tunable_specs(model: type[Params], names: Sequence[str] | None = None) -> list[ParamSpec]:
    """The parameters to search: every one declared tunable, or the `names` given.

    Declaring a parameter tunable puts it in the default set; naming one searches it whether
    declared tunable or not, as long as it is a number with both bounds (its box).
    """
    specs = {s.name: s for s in describe(model)}
    tunable = ", ".join(name for name, s in specs.items() if s.tunable) or "none"
    if names is None:
        return [s for s in specs.values() if s.tunable]
    for name in names:
        if name not in specs:
            known = did_you_mean(name, specs)
            reason = f"unknown parameter {name!r}{known}; tunable: {tunable}"
            raise ConfigError(model.__name__, name, reason)
        if not searchable(specs[name]):
            reason = f"{name!r} is not a number with both bounds (lo, hi) to search between"
            raise ConfigError(model.__name__, name, f"{reason}; tunable: {tunable}")
    return [specs[n] for n in names]


def stack(params: Sequence[Params]) -> SimpleNamespace:
    """Stack B parameter models field by field into arrays with a leading batch axis."""
    if not params:
        raise ValueError("need at least one parameter set")
    fields = type(params[0]).model_fields
    return SimpleNamespace(
        **{name: np.asarray([getattr(p, name) for p in params]) for name in fields}
    )


def coerce_params(model: type[Params], params: Any, *, source: str) -> list[Params]:
    """Accept None, one model, one mapping, or a sequence of them; return B validated models."""
    if params is None:
        return [model()]
    if isinstance(params, (Params, Mapping)):
        params = [params]
    out = []
    for item in params:
        if isinstance(item, model):
            out.append(item)
        elif isinstance(item, Mapping):
            out.append(build_params(model, item, source=source))
        else:
            raise ConfigError(source, "", f"expected {model.__name__} or a mapping, got {item!r}")
    if not out:
        raise ConfigError(source, "", "need at least one parameter set")
    return out
