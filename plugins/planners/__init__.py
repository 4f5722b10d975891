"""Built-in planners: classical APF, modified (Ge-Cui) APF."""

from fapf_core.hookspecs import hookimpl

from .apf import ClassicalAPF, ModifiedAPF


@hookimpl
def fapf_planners() -> list[type]:
    return [ClassicalAPF, ModifiedAPF]
