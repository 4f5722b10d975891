"""The one place for fapf's exception and warning types, with "did you mean" help."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class FapfError(Exception):
    """Base class of every error fapf raises on purpose."""


class ConfigError(FapfError, ValueError):
    """Bad input data: names the source (file or plugin), the field and what was expected."""

    def __init__(self, source: str, field: str, reason: str) -> None:
        self.source, self.field, self.reason = source, field, reason
        where = f"{source}: {field}" if field else source
        super().__init__(f"{where}: {reason}")


class PluginError(FapfError, LookupError):
    """A plugin could not be found or does not satisfy its interface."""


class PluginWarning(UserWarning):
    """A third-party plugin was skipped; the message names its distribution."""


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """Return ' (did you mean 'x'?)' for the closest choice, or '' when nothing is close."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def unknown_name(kind: str, word: str, choices: Iterable[str]) -> PluginError:
    """Build the error for an unknown plugin name, listing what exists."""
    names = sorted(choices)
    return PluginError(
        f"unknown {kind} {word!r}{did_you_mean(word, names)}; available: {', '.join(names)}"
    )
