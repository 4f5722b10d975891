"""Built-in planners: classical APF, modified (Ge-Cui) APF, FAPF (modified APF + fuzzy layer)."""

from fapf_core.hookspecs import hookimpl

from .apf import ClassicalAPF, ModifiedAPF
from .fapf import FAPF


@hookimpl
def fapf_planners() -> list[type]:
    return [ClassicalAPF, ModifiedAPF, FAPF]
