"""Processor in the loop, host control: the emulated board in lockstep with the simulated robot.

Each `advance` is one control period of the world.  The host's bytes enter the emulated UART at its
start; once the board has acted on them (wire time + reaction), the PWM duty is read from the timer
registers and applied as wheel torque duty * tau_max to `fapf_plugins.robots.sim.SimRobot`, whose
dynamics, encoders and IR rays are reused as they are.  The wheel's encoder counts of that period
are then pulsed into the pins, spread evenly over the rest of it, the IR distances of the pose at
its start are set as GP2Y0A21 voltages on A0..A4, and the chip runs to the end of the period.

Periods end OFFSET_MS after the board's 50 ms control tick, when its telemetry (68 bytes, about
7 ms on the wire) has been sent after a host-mode control step (2.5 ms; the board's clock starts
about 1 ms after the chip, once its RAM is initialised), so a host that answers each telemetry at
once is modelled as answering within the same millisecond, and its command applies well before
the next tick.  An on-board FAPF-FC step takes about 10 ms, so in onboard mode the telemetry
lands in the next period and each heartbeat exchange of the serial robot spans two periods.

Everything advances by cycle counts, so an episode is the same whatever the host's speed.  The
board's UART is a pty behind the symlink `port`; `drop_link_after(step)` pulls the cable there: the
harness exits (its pty hangs up, as a USB-powered board that loses its cable) and a freshly booted
board appears behind the same symlink, as it would after a reconnect.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from emulated import CYCLES_PER_BYTE, F_CPU, REACTION_CYCLES, Harness, distance_to_mv
from fapf_plugins.robots.sim import SimRobot

from fapf_core.interfaces import Command, Truth

OFFSET_MS = 12
MAX_INPUT = 64  # bytes per period: the emulated UART's input FIFO


class PilPlant:
    """Couples the emulated board to SimRobot; a `Lockstep` for SerialRobot, and its truth."""

    def __init__(
        self,
        harness: Path,
        elf: Path,
        scenario: Any,
        robot_params: dict[str, Any],
        port: Path,
        dt: float = 0.05,
    ) -> None:
        self.harness, self.elf, self.port, self.dt = harness, elf, Path(port), dt
        self.sim = SimRobot(robot_params)
        self.sim.reset(scenario, dt)
        if self.sim.model != "dynamic":
            raise ValueError("pil: the board drives torques; use SimRobot's dynamic model")
        self.period = round(dt * F_CPU)
        self.steps = 0
        self.drops: set[int] = set()
        self.boots = 0
        self._unread = 0
        self._boot()

    def drop_link_after(self, step: int) -> None:
        """Pull the cable at the end of period `step` (counted from 1)."""
        self.drops.add(step)

    def truth(self) -> Truth:
        return self.sim.truth()

    def advance(self, written: int) -> tuple[float, int]:
        """One control period, after the host wrote `written` bytes to the port; return dt and the
        bytes the board sent that the host has not been told of yet."""
        if not 0 <= written <= MAX_INPUT:
            raise ValueError(f"pil: {written} host bytes in one period, at most {MAX_INPUT} fit")
        sent, self._unread = self._unread + self._period(written), 0
        if self.steps in self.drops:
            self.chip.close()
            self._boot()
            return self.dt, 0  # the last period's bytes went down with the cable
        return self.dt, sent

    def stall(self, periods: int) -> None:
        """The host is busy elsewhere for `periods` control periods: the board runs on alone; what
        it sends meanwhile is announced by the next `advance`."""
        for _ in range(periods):
            self._unread += self._period(0)

    def _period(self, written: int) -> int:
        sent = self.chip.run_chip(written * CYCLES_PER_BYTE + REACTION_CYCLES, written)
        self._physics()
        sent += self.chip.run_chip(self._period_end - self.chip.cycle)
        self._period_end += self.period
        self.steps += 1
        return sent

    def close(self) -> None:
        self.chip.close()
        self.port.unlink(missing_ok=True)

    def _boot(self) -> None:
        """A new harness process (a board at power-on) behind the `port` symlink."""
        self.chip = Harness(self.harness, self.elf)
        self._period_end = round(OFFSET_MS * F_CPU / 1000) + self.period
        self.boots += 1
        tmp = self.port.with_name(self.port.name + ".new")
        tmp.unlink(missing_ok=True)
        os.symlink(self.chip.pty, tmp)
        os.replace(tmp, self.port)

    def _physics(self) -> None:
        """The world's period: duty -> torque -> SimRobot; encoder counts and IR to the pins."""
        sim = self.sim
        for channel, metres in enumerate(sim.sense().ir[0]):
            self.chip.set_adc(channel, distance_to_mv(float(metres)))
        before = sim.counts[0].copy()
        duty = np.array([self.chip.motors()], float) / 255.0
        sim.act(Command(duty * sim.p.tau_max[:, None], "torque"))
        right, left = (int(n) for n in sim.counts[0] - before)
        self.chip.encoder_counts(right, left)
