"""Built-in optimisers: particle swarm (`pso`) and differential evolution (`de`), both ask/tell."""

from fapf_core.hookspecs import hookimpl

from .de import DE
from .pso import PSO


@hookimpl
def fapf_optimizers() -> list[type]:
    return [PSO, DE]
