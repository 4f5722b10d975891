"""Built-in robots: the simulated differential drive and the serial (Arduino Mega) robot."""

from fapf_core.hookspecs import hookimpl

from .serial_robot import SerialRobot
from .sim import SimRobot


@hookimpl
def fapf_robots() -> list[type]:
    return [SimRobot, SerialRobot]
