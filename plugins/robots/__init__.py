"""Built-in robots: the simulated differential drive."""

from fapf_core.hookspecs import hookimpl

from .sim import SimRobot


@hookimpl
def fapf_robots() -> list[type]:
    return [SimRobot]
