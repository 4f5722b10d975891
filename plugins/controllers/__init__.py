"""Built-in motion controllers."""

from fapf_core.hookspecs import hookimpl

from .fuzzy import FuzzyController
from .pid import PIDController


@hookimpl
def fapf_controllers() -> list[type]:
    return [PIDController, FuzzyController]
