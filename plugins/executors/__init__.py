"""Built-in executors for study trials."""

from fapf_core.hookspecs import hookimpl


@hookimpl
def fapf_executors() -> list[type]:
    return []
