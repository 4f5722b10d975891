"""The firmware ELF on an emulated ATmega2560, driven in lockstep from Python (see harness.c).

The board's UART0 is a real pseudo-terminal opened with pyserial; the harness's stdin/stdout is the
control channel for time, pins and analog inputs.  Nothing here depends on the host's speed: the
chip advances only in `run`, host bytes enter it at the cycle where they were written, and after
each `run` we have read exactly the bytes the board sent up to that cycle.
"""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from pathlib import Path

import serial
from fapf_plugins.robots import serial_link as sl

F_CPU = 16_000_000
CYCLES_PER_MS = F_CPU // 1000
# simavr's UART moves a byte in 11 bit times at the firmware's 117647 baud (115200 with U2X):
# about 1500 cycles, measured 1525 per byte in and 1496 out.
CYCLES_PER_BYTE = 1525
REACTION_CYCLES = 8000  # measured: the board acts on a frame about 5600 cycles after its last byte
MAX_CHUNK = 32  # host bytes per run: half the emulated UART's input FIFO

# GP2Y0A21 curve of firmware/fapf/ir.c as (mV, mm); distance_to_mv inverts it for the ADC inputs.
IR_CURVE = (
    (400, 800),
    (450, 700),
    (500, 600),
    (600, 500),
    (750, 400),
    (900, 300),
    (1300, 200),
    (1650, 150),
    (2300, 100),
)


def distance_to_mv(metres: float) -> int:
    """Sensor output voltage for an obstacle at this distance (clipped to 0.1..0.8 m)."""
    mm = min(max(metres * 1000.0, 100.0), 800.0)
    for (v0, d0), (v1, d1) in zip(IR_CURVE, IR_CURVE[1:], strict=False):
        if d1 <= mm <= d0:
            return round(v0 + (v1 - v0) * (d0 - mm) / (d0 - d1))
    raise AssertionError("unreachable: mm is clipped to the curve")


def function_address(elf: Path, name: str) -> int:
    """Flash byte address of a function of the ELF (for `Harness.watch`)."""
    text = subprocess.run(["avr-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    return next(int(f[0], 16) for f in (ln.split() for ln in text.splitlines()) if f[-1] == name)


@dataclass(frozen=True)
class Received:
    cycle: int  # emulated cycle of the run after which the frame had arrived
    frame: sl.Frame


class Harness:
    """The harness process alone: the chip's time, pins and analog inputs, no UART reader.

    `pty` is the board's UART0; whoever opens it must read exactly the bytes each run reports.
    """

    def __init__(self, harness: Path, elf: Path) -> None:
        self.proc = subprocess.Popen(
            [str(harness), str(elf)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            stderr=subprocess.DEVNULL,
        )
        first = self._reply()
        if not first.startswith("pty "):
            raise RuntimeError(f"harness did not start: {first!r}")
        self.pty = first.split()[1]
        self.cycle = 0
        self.sent = 0  # bytes the board has sent since boot

    def close(self) -> None:
        if self.proc.poll() is None:
            self._command("quit", reply=False)
            self.proc.wait(timeout=5)

    def run_chip(self, cycles: int, announced: int = 0) -> int:
        """Hand the `announced` bytes just written to the pty to the UART, then emulate `cycles`;
        return how many bytes the board sent meanwhile."""
        reply = self._command(f"run {cycles} {announced}").split()
        if reply[0] != "ok":
            raise RuntimeError(f"harness: {' '.join(reply)}")
        before, self.cycle, self.sent = self.sent, int(reply[1]), int(reply[2])
        return self.sent - before

    @property
    def ms(self) -> float:
        return self.cycle / CYCLES_PER_MS

    # Pins.
    def set_adc(self, channel: int, millivolts: int) -> None:
        self._expect_ok(f"adc {channel} {millivolts}")

    def encoder_counts(self, right: int, left: int) -> None:
        """Counts each wheel turns during the next run (spread evenly over it)."""
        self._expect_ok(f"enc {right} {left}")

    def motors(self) -> tuple[int, int]:
        """Signed PWM (-255..255) on the right and left L298N channels, read from the registers."""
        _, right, left = self._command("motor").split()
        return int(right), int(left)

    def step_cycles(self) -> tuple[int, int, int]:
        """Control steps so far, cycles of the last one, and the maximum."""
        _, count, last, worst = self._command("step").split()
        return int(count), int(last), int(worst)

    def watch(self, address: int) -> None:
        """Time every call of the function at this flash byte address (see `call_cycles`)."""
        self._expect_ok(f"watch {address:x}")

    def call_cycles(self) -> tuple[int, int, int]:
        """Calls of the watched function so far, cycles of the last one, and the maximum."""
        _, count, last, worst = self._command("call").split()
        return int(count), int(last), int(worst)

    def _expect_ok(self, line: str) -> None:
        reply = self._command(line)
        if reply != "ok":
            raise RuntimeError(f"harness: {line!r} -> {reply!r}")

    def _command(self, line: str, reply: bool = True) -> str:
        assert self.proc.stdin is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        return self._reply() if reply else ""

    def _reply(self) -> str:
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"harness exited with {self.proc.wait()}")
        return line.strip()


class EmulatedBoard(Harness):
    """The harness with the board's UART opened by pyserial: frames in and out, decoded."""

    def __init__(self, harness: Path, elf: Path, timeout: float = 10.0) -> None:
        super().__init__(harness, elf)
        self.port = serial.Serial(self.pty, 115200, timeout=timeout)
        self.timeout = timeout
        self.received: list[Received] = []
        self.written: list[bytes] = []  # every write, for replays
        self.decoder = sl.FrameDecoder()
        self.key = 0  # the connection's nonce, adopted from the reply to each HELLO
        self._unannounced = 0
        self._seq = 0

    def close(self) -> None:
        super().close()
        self.port.close()

    def __enter__(self) -> EmulatedBoard:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # Time.
    def run(self, cycles: int) -> list[Received]:
        """Advance the chip; return the frames the board sent meanwhile."""
        sent = self.run_chip(cycles, self._unannounced)
        self._unannounced = 0
        data = self.port.read(sent)
        if len(data) != sent:
            raise TimeoutError(f"pty gave {len(data)} of {sent} board bytes")
        new = [Received(self.cycle, f) for f in self.decoder.feed(data)]
        self.received += new
        return new

    def run_ms(self, ms: float) -> list[Received]:
        return self.run(round(ms * CYCLES_PER_MS))

    def boot(self, limit_ms: float = 1000.0) -> Received:
        """Run until the board announces itself (setup builds the FLC tables: about 0.33 s)."""
        while self.ms < limit_ms:
            for r in self.run_ms(10):
                if r.frame.type == sl.Msg.HELLO_REPLY:
                    return r
        raise TimeoutError(f"no boot HELLO_REPLY within {limit_ms:g} ms")

    # Link.
    def write(self, data: bytes) -> list[Received]:
        """Send raw bytes and run until the board has read and acted on them (their wire time plus
        REACTION_CYCLES); return the frames received meanwhile."""
        got = []
        self.written.append(data)
        for i in range(0, len(data), MAX_CHUNK):
            chunk = data[i : i + MAX_CHUNK]
            self.port.write(chunk)
            self.port.flush()
            self._unannounced += len(chunk)
            got += self.run(len(chunk) * CYCLES_PER_BYTE + REACTION_CYCLES)
        return got

    def frame(self, msg: int, payload: bytes = b"", version: int = sl.PROTOCOL_VERSION) -> bytes:
        """The wire bytes of the next host frame of the connection (consumes a sequence number)."""
        wire = sl.encode_frame(sl.Frame(msg, self._seq, payload, version), self.key)
        self._seq += 1
        return wire

    def send(self, msg: int, payload: bytes = b"", version: int = sl.PROTOCOL_VERSION) -> int:
        """Send one frame; return its sequence number.  A HELLO waits for its reply and adopts
        the new connection's nonce, as a host does."""
        seq, since = self._seq, len(self.received)
        self.write(self.frame(msg, payload, version))
        if msg == sl.Msg.HELLO and version == sl.PROTOCOL_VERSION:
            self.key = self._hello_reply(seq, since).nonce
        return seq

    def _hello_reply(self, seq: int, since: int, limit_ms: float = 10.0) -> sl.HelloReply:
        end = self.ms + limit_ms
        while self.ms < end:
            for reply in self.replies(since):
                if isinstance(reply, sl.HelloReply) and reply.hello_seq == seq:
                    return reply
            self.run_ms(0.5)
        raise TimeoutError(f"no HELLO_REPLY to seq {seq} within {limit_ms:g} ms")

    def replies(self, since: int = 0) -> list:
        """Typed board messages received from index `since` on."""
        return [sl.parse_reply(r.frame) for r in self.received[since:]]

    def telemetry(self) -> sl.Telemetry:
        """The last telemetry frame received."""
        for r in reversed(self.received):
            if r.frame.type == sl.Msg.TELEMETRY:
                return sl.parse_reply(r.frame)  # type: ignore[return-value]
        raise LookupError("no telemetry yet")
