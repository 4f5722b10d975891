"""Built-in optimisers."""

from fapf_core.hookspecs import hookimpl


@hookimpl
def fapf_optimizers() -> list[type]:
    return []
