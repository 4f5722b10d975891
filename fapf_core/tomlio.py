"""Reading and validating fapf's TOML data files, with errors that name the file and key."""

from __future__ import annotations

import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, ValidationError

from .errors import ConfigError, did_you_mean


def _not_a_boolean(value: Any) -> Any:
    if isinstance(value, bool):
        raise ValueError(f"expected a number, got the boolean {str(value).lower()}")
    return value


#: a number of a data file: pydantic alone would read `true` as 1
Number = Annotated[float, BeforeValidator(_not_a_boolean)]
Integer = Annotated[int, BeforeValidator(_not_a_boolean)]


class DataModel(BaseModel):
    """Base of the models of fapf's data files (scenarios, studies): unknown keys are refused,
    values are immutable and finite (a NaN radius would make an obstacle vanish)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def read_toml(path: str | Path) -> dict[str, Any]:
    """The parsed file; a missing file or bad TOML is a ConfigError naming the file."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(str(path), "", "file not found") from None
    except IsADirectoryError:
        raise ConfigError(str(path), "", "is a directory, expected a TOML file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), "", f"not valid TOML: {exc}") from None
    except RecursionError:
        raise ConfigError(str(path), "", "not valid TOML: nested too deeply") from None


def key_path(loc: tuple[int | str, ...]) -> str:
    """A pydantic error location as a TOML key path: ``circles[0].radius``."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def message(err: Any) -> str:
    """A pydantic error's text, without the "Value error, " our own validators' texts get."""
    if err["type"] == "value_error" and "error" in err.get("ctx", {}):
        return str(err["ctx"]["error"])
    return str(err["msg"])


def invalid(exc: ValidationError, source: str, known: Iterable[str]) -> ConfigError:
    """The first problem of a validation error, naming the file and key path.

    A misspelt key also makes its correct key "missing": the misspelling is reported first,
    with the closest of the `known` keys.
    """
    err = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")[0]
    reason = message(err)
    if err["type"] == "extra_forbidden":
        reason = f"unknown key{did_you_mean(str(err['loc'][-1]), known)}"
    elif err["type"] == "missing":
        reason = "required key is missing"
    return ConfigError(source, key_path(tuple(err["loc"])), reason)
