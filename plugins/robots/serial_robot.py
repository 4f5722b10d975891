"""The physical robot: an Arduino Mega 2560 running firmware/fapf_mega, over a serial device.

Host mode: planner and controller run here; the board is sensors and actuators.  Each `act` sends
one WHEEL_COMMAND (signed PWM duty, right first) and waits for the telemetry that confirms it
(its `last host seq`), so the loop runs at the board's 50 ms control period and that command
feeds the board's watchdog.  Torque commands become duty u / tau_max, wheel speeds
omega * r / v_max (open loop: a DC motor's speed is about proportional to its duty).  Onboard
mode: the board runs FAPF-FC itself; the host sends goal, parameters (the body's tau_max and v_max,
and any tuned planner and controller values in `board_params`, by name) and START(ONBOARD), then a
HEARTBEAT per period, and logs telemetry; the commands `act` gets are not used.

Opening the port resets a Mega (DTR), so the host first waits up to `reset_wait` for the boot
HELLO_REPLY, then says HELLO (with retries), which opens a connection: the board's reply carries
its nonce, which keys the CRC of every later host frame, whose sequence numbers count up from the
HELLO's (a new HELLO before they run out).  An emergency stop latched on the board holds over new
connections: with `clear_estop` the host releases it after the handshake, else reset fails.  A
dropped link (a pyserial or OS error) or a board that stops answering is reopened up to
`reconnect_attempts` times; the new session resumes from the last odometry pose, so motion the
board did not count while it was away (it reboots) is lost to odometry.  Every wait has a
timeout; the error names the port, what timed out and the last frame.

A real robot has no ground truth: `truth()` is the odometry pose, collided False and clearance
NaN, unless a `truth_source` (an external tracker, or the PIL plant) is given.  Every frame of the
current episode is kept in `frames`; `episode_log()` is that log as a table keyed like the
trajectory.  With a `lockstep` (the emulated board, firmware/sim/pil.py) the board runs only while
the host waits, and every time and timeout here is board time.  Protocol: firmware/PROTOCOL.md.
"""

from __future__ import annotations

import contextlib
import json
import os
import stat
import time
from collections import deque
from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING, Any, ClassVar, Literal, Protocol

import numpy as np
import serial
from pydantic import field_validator, model_validator

from fapf_core.errors import ConfigError, FapfError
from fapf_core.interfaces import Command, Context, Observation, Robot, RobotSpec, Truth
from fapf_core.params import Directions, Params, param
from fapf_core.world import World

from . import serial_link as sl
from .sim import IR_ANGLES, PRESETS

if TYPE_CHECKING:
    import pandas as pd

LINK_ERRORS = (serial.SerialException, OSError)
RX_BUFFER = 64  # bytes: the board's UART receive buffer; never more than this in flight
MAX_SEQ = 0xFFFF  # a connection's last sequence number, kept for close()'s STOP
#: pyserial URL schemes a port may name. Others are refused: their handlers open files (spy://
#: writes a log to any path), sockets (socket://, rfc2217://) or load classes (alt://).
PORT_SCHEMES = ("loop",)


class SerialRobotError(FapfError):
    """The board or the link failed; the message names the port and the last frame received."""


class BoardTimeout(SerialRobotError, TimeoutError):
    """An expected frame did not arrive in time."""


class BoardRefused(SerialRobotError):
    """The board answered NACK, or reports a state the host must not drive through (ESTOP)."""


class LinkLost(SerialRobotError, ConnectionError):
    """The link dropped and every reconnect attempt failed."""


class Lockstep(Protocol):
    """An emulated board that runs only when asked (firmware/sim/pil.py); None on hardware."""

    def advance(self, written: int) -> tuple[float, int]:
        """Run one control period after the host wrote `written` bytes; return the seconds that
        passed and how many bytes the board sent, all readable on the port."""


class SerialRobotParams(Params):
    port: str = param("/dev/ttyACM0", description="serial device path (or loop:// for tests)")
    baud: int = param(115200, lo=1200, hi=2_000_000, unit="1/s", description="UART baud rate")
    timeout: float = param(0.5, lo=0.05, hi=30, unit="s", description="wait for a reply")
    reset_wait: float = param(3.0, lo=0, hi=30, unit="s", description="wait for boot announcement")
    hello_retries: int = param(3, lo=1, hi=20, description="HELLO attempts before giving up")
    reconnect_attempts: int = param(3, lo=0, hi=20, description="reopen tries after a lost link")
    mode: Literal["host", "onboard"] = param("host", description="who runs planner/controller")
    preset: Literal["deng", "rover5"] = param("rover5", description="fills unset body constants")
    wheel_radius: float = param(0.03, lo=0.005, hi=0.5, unit="m", description="wheel radius")
    half_track: float = param(0.095, lo=0.01, hi=1, unit="m", description="half wheel distance")
    tau_max: float = param(0.98, lo=0.01, hi=100, unit="N m", description="torque at full duty")
    v_max: float = param(0.28, lo=0.01, hi=10, unit="m/s", description="speed at full duty")
    footprint_radius: float = param(0.16, lo=0.01, hi=2, unit="m", description="body circle")
    encoder_cpr: float = param(1000 / 3, lo=1, hi=1e5, unit="1/rev", description="counts/rev")
    ir_angles: Directions = param(IR_ANGLES, unit="rad", description="S1..S5 directions")
    ir_range: float = param(0.8, lo=0.1, hi=10, unit="m", description="IR range (GP2Y0A21)")
    watchdog: float = param(0.25, lo=0.05, hi=5, unit="s", description="board stops motors after")
    velocity_filter: float = param(0.5, lo=0, hi=0.99, description="low-pass on v, omega")
    clear_estop: bool = param(False, description="release a latched ESTOP after the handshake")
    board_params: dict[str, float] = param({}, description="extra SET_PARAM values by name")

    @model_validator(mode="before")
    @classmethod
    def _fill_from_preset(cls, data: Any) -> Any:
        if isinstance(data, dict):
            body = PRESETS.get(data.get("preset", "rover5"), {})
            data = {**{k: v for k, v in body.items() if k in cls.model_fields}, **data}
        return data

    @field_validator("port")
    @classmethod
    def _device_or_allowed_url(cls, value: str) -> str:
        if "://" in value:
            scheme = value.split("://", 1)[0].lower()
            if scheme not in PORT_SCHEMES:
                allowed = ", ".join(f"{s}://" for s in PORT_SCHEMES)
                raise ValueError(
                    f"URL scheme {scheme + '://'!r} refused: pyserial's URL handlers open files"
                    " and sockets; give a serial device path such as /dev/ttyACM0, or"
                    f" {allowed}"
                )
        elif os.path.exists(value) and not stat.S_ISCHR(os.stat(value).st_mode):
            raise ValueError(f"{value!r} is not a serial device (a character device)")
        return value

    @field_validator("board_params")
    @classmethod
    def _known_board_params(cls, value: dict[str, float]) -> dict[str, float]:
        unknown = sorted(set(value) - set(sl.PARAM_INDEX))
        if unknown:
            raise ValueError(
                f"unknown board parameter {unknown[0]!r}; known: {', '.join(sl.PARAM_INDEX)}"
            )
        return value


class _Link:
    """One pyserial connection: framed sends, waits with a timeout, and the log of every frame."""

    def __init__(self, p: SerialRobotParams, lockstep: Lockstep | None) -> None:
        self.url, self.baud, self.lockstep = p.port, p.baud, lockstep
        self.port: Any = None
        self.frames: list[dict[str, Any]] = []
        self.step = -1  # the episode step frames belong to, set by the robot
        self.clock = 0.0  # s: board time in lockstep, host time otherwise
        self._t0 = time.monotonic()
        self._seq = 0
        self.key = 0  # the connection's nonce, from its HELLO_REPLY
        self._written = 0
        self._last_rx: dict[str, Any] | None = None
        self.pending: deque[Any] = deque()  # decoded board messages no wait has taken yet
        self.latest: sl.Telemetry | None = None

    def open(self) -> None:
        try:
            self.port = serial.serial_for_url(
                self.url, self.baud, timeout=5.0 if self.lockstep else 0.02, write_timeout=1.0
            )
        except LINK_ERRORS as exc:
            raise SerialRobotError(f"serial robot: cannot open {self.url!r}: {exc}") from None
        self.decoder = sl.FrameDecoder()
        self.pending.clear()
        self._written = 0

    def close(self) -> None:
        if self.port is not None:
            with contextlib.suppress(*LINK_ERRORS):
                self.port.close()
            self.port = None

    def new_connection(self) -> None:
        """Forget the connection: the next HELLO has sequence number 0."""
        self._seq, self.key = 0, 0

    @property
    def exhausted(self) -> bool:
        """Every sequence number of the connection is used but the last (for a STOP)."""
        return self._seq >= MAX_SEQ

    def send(self, msg: sl.Msg, payload: bytes = b"", **fields: Any) -> int:
        """Write one frame of the connection; return its sequence number."""
        seq, self._seq = self._seq, self._seq + 1
        wire = sl.encode_frame(sl.Frame(msg, seq, payload), self.key)
        self.port.write(wire)
        self._written += len(wire)
        self._log("tx", msg.name, seq, fields)
        return seq

    def wait(self, what: str, accept: Callable[[Any], bool], timeout: float) -> Any:
        """Return the first board message that passes `accept`, dropping those before it."""
        start = self.clock
        while True:
            while self.pending:
                reply = self.pending.popleft()
                if accept(reply):
                    return reply
            if self.clock - start > timeout:
                raise BoardTimeout(
                    f"serial robot on {self.url!r}: no {what} within {timeout:g} s;"
                    f" last frame received: {self._describe_last()}"
                )
            for frame in self.decoder.feed(self._read()):
                reply = self._decode(frame)
                if reply is not None:
                    self.pending.append(reply)

    def _read(self) -> bytes:
        if self.lockstep is None:
            data: bytes = self.port.read(max(1, self.port.in_waiting))
            self.clock = time.monotonic() - self._t0
            return data
        seconds, count = self.lockstep.advance(self._written)
        self._written, self.clock = 0, self.clock + seconds
        if not count:
            _ = self.port.in_waiting  # raises OSError once the link is gone (a hung-up tty)
            return b""
        data = self.port.read(count)
        if len(data) != count:
            raise serial.SerialException(f"{self.url}: read {len(data)} of {count} board bytes")
        return data

    def _decode(self, frame: sl.Frame) -> Any:
        try:
            reply = sl.parse_reply(frame)
            name, fields = sl.Msg(frame.type).name, reply._asdict()
        except ValueError as exc:  # a valid frame of a type or size this host does not know
            reply, name, fields = None, f"0x{frame.type:02x}", {"error": str(exc)}
        self._last_rx = self._log("rx", name, frame.seq, fields)
        if isinstance(reply, sl.Telemetry):
            self.latest = reply
        return reply

    def _log(self, direction: str, name: str, seq: int, fields: dict[str, Any]) -> dict[str, Any]:
        row = dict(
            time_s=self.clock,
            step=self.step,
            direction=direction,
            type=name,
            seq=seq,
            fields=fields,
        )
        self.frames.append(row)
        return row

    def _describe_last(self) -> str:
        if self._last_rx is None:
            return "none yet"
        r = self._last_rx
        return f"{r['type']} seq {r['seq']} at {r['time_s']:.3f} s (now {self.clock:.3f} s)"


class SerialRobot(Robot):
    """The Arduino Mega robot of the paper, through firmware/PROTOCOL.md; one episode at a time."""

    name = "serial"
    summary = "Arduino Mega 2560 robot over a serial device: host or on-board control"
    Params = SerialRobotParams
    requires_hardware: ClassVar[bool] = True  # needs a board (or the PIL plant) on `port`

    def __init__(
        self,
        params: Any = None,
        *,
        seed: Any = 0,
        truth_source: Callable[[], Truth] | None = None,
        lockstep: Lockstep | None = None,
    ) -> None:
        super().__init__(params, seed=seed)
        if self.batch != 1:
            raise ConfigError(
                self.name,
                "batch",
                f"one physical robot runs one episode at a time;"
                f" got {self.batch} parameter sets, run them one after another",
            )
        self.cfg: SerialRobotParams = self.params[0]  # type: ignore[assignment]
        self.truth_source = truth_source
        self.link = _Link(self.cfg, lockstep)
        self.mode = sl.Mode.HOST if self.cfg.mode == "host" else sl.Mode.ONBOARD
        self.reconnects = 0  # link reopened after a drop or a silent board
        self.restarts = 0  # session restarted: the board's watchdog stopped it, or it rebooted
        self.unconfirmed = 0  # commands no telemetry confirmed within two periods
        self._clock0: float | None = None  # link clock at the episode's first telemetry
        self._counts: tuple[int, int] | None = None  # encoder counts of the last telemetry used
        self._t_ms = 0

    @property
    def frames(self) -> list[dict[str, Any]]:
        """Every frame of this episode: time_s (host clock), step, direction, type, seq, fields.

        Step k holds the frames of `act` k: its command and the telemetry that becomes the
        observation of step k + 1; step -1 is the session opened by `reset`."""
        return self.link.frames

    def episode_log(self) -> pd.DataFrame:
        """The frame log as a table keyed like the trajectory (episode 0, step); `fields` is the
        decoded payload as JSON, so that the table stores as Parquet."""
        import pandas as pd  # imported when a log is asked for: fapf starts faster

        rows = [{**r, "fields": json.dumps(r["fields"])} for r in self.frames]
        cols = ["time_s", "step", "direction", "type", "seq", "fields"]
        return pd.DataFrame(rows, columns=cols).assign(episode=0)[["episode", *cols]]

    # The Robot interface.
    def reset(self, scenario: Any, dt: float) -> Context:
        c = self.cfg
        self.world, self.dt = World.from_scenario(scenario), dt
        tau, v, r, b, radius = (
            np.array([x])
            for x in (c.tau_max, c.v_max, c.wheel_radius, c.half_track, c.footprint_radius)
        )
        self.spec = RobotSpec(tau, v, r, b, radius, "torque")
        self.link.step, self.link.frames = -1, []
        self._clock0, self._velocity = None, np.zeros(2)
        self._session(tuple(scenario.start.pose))
        return Context(world=self.world, spec=self.spec, dt=dt, batch=1)

    def sense(self) -> Observation:
        tel, c = self._tel, self.cfg
        ir = np.minimum(np.array([tel.ir_mm], float) / 1000.0, c.ir_range)
        return Observation(
            np.array([self._t]),
            np.array([[tel.x, tel.y, tel.theta]]),
            self._velocity[None].copy(),
            ir,
            np.array([c.ir_angles]),
            np.array([c.ir_range]),
            np.broadcast_to(self.world.goal_at(self._t), (1, 2)).copy(),
        )

    def act(self, command: Command) -> None:
        duty = self._duty(command)
        self.link.step += 1
        try:
            self._exchange(duty)
        except (*LINK_ERRORS, BoardTimeout) as exc:
            self._reconnect(exc)
            self._exchange(duty)

    def truth(self) -> Truth:
        """The external truth if given; else odometry, collided False, clearance NaN (unknown)."""
        if self.truth_source is not None:
            return self.truth_source()
        return Truth(self._pose()[None], np.array([False]), np.array([np.nan]))

    def close(self) -> None:
        """Stop the motors (best effort) and release the port."""
        if self.link.port is not None:
            with contextlib.suppress(*LINK_ERRORS):
                self.link.send(sl.Msg.STOP)
        self.link.close()

    # Sessions and steps.
    def _session(self, pose: tuple[float, ...]) -> None:
        """Open the port if needed, handshake, configure and start; wait for its first telemetry."""
        fresh = self.link.port is None
        if fresh:
            self.link.open()
        hello = self._handshake(boot_wait=fresh)
        if hello.period_ms != round(self.dt * 1000):
            raise ConfigError(
                self.name,
                "dt",
                f"the loop period {self.dt:g} s differs from the"
                f" board's control period of {hello.period_ms} ms",
            )
        c = self.cfg
        commands = [self._release(hello)] if hello.flags & sl.Flag.ESTOP else []
        values = dict(
            watchdog_s=c.watchdog,
            wheel_radius_m=c.wheel_radius,
            half_track_m=c.half_track,
            counts_per_rev=c.encoder_cpr,
        )
        if self.mode == sl.Mode.ONBOARD:  # the body constants FAPF-FC on board needs
            values |= dict(tau_max_nm=c.tau_max, v_max_mps=c.v_max)
        values |= c.board_params
        self._commands(
            commands
            + [
                (sl.Msg.SET_PARAM, sl.set_param(sl.PARAM_INDEX[k], v), dict(name=k, value=v))
                for k, v in values.items()
            ]
        )
        x, y, theta = pose
        start: list[Any] = [
            (sl.Msg.SET_POSE, sl.set_pose(x, y, theta), dict(x=x, y=y, theta=theta))
        ]
        if self.mode == sl.Mode.ONBOARD:
            gx, gy = (float(v) for v in self.world.goal_at(0.0))
            start.append((sl.Msg.SET_GOAL, sl.set_goal(gx, gy), dict(x=gx, y=gy)))
        self._commands([*start, (sl.Msg.START, sl.start(self.mode), dict(mode=self.mode.name))])
        self._counts = None
        self.link.wait("TELEMETRY after START", self._started, c.timeout)
        self._use(self.link.latest)  # type: ignore[arg-type]

    def _release(self, hello: sl.HelloReply) -> tuple[sl.Msg, bytes, dict[str, Any]]:
        """The CLEAR_ESTOP for a board that reports an emergency stop, if the user allows it."""
        if not self.cfg.clear_estop:
            raise BoardRefused(
                f"serial robot on {self.cfg.port!r}: emergency stop latched on the board;"
                " set robot.clear_estop = true to release it after the handshake"
            )
        return sl.Msg.CLEAR_ESTOP, sl.clear_estop(hello.nonce), dict(nonce=hello.nonce)

    def _started(self, reply: Any) -> bool:
        return isinstance(reply, sl.Telemetry) and reply.mode == self.mode

    def _handshake(self, boot_wait: bool) -> sl.HelloReply:
        """Wait out the board's reset (it announces itself at boot), then HELLO with retries."""
        c, link = self.cfg, self.link
        if boot_wait and c.reset_wait > 0:
            # a board that did not reset (no auto-reset circuit) says nothing
            with contextlib.suppress(BoardTimeout):
                link.wait("boot HELLO_REPLY", lambda r: isinstance(r, sl.HelloReply), c.reset_wait)
        link.new_connection()
        for _ in range(c.hello_retries):
            seq = link.send(sl.Msg.HELLO)
            try:
                reply = link.wait("HELLO_REPLY", partial(_answers_hello, seq=seq), c.timeout)
            except BoardTimeout as exc:
                last = exc
                continue
            version = reply.detail if isinstance(reply, sl.NackReply) else reply.version
            if isinstance(reply, sl.NackReply) or version != sl.PROTOCOL_VERSION:
                raise SerialRobotError(
                    f"serial robot on {c.port!r}: the board speaks protocol"
                    f" version {version}, this host {sl.PROTOCOL_VERSION};"
                    " flash the firmware of this checkout"
                )
            link.key = reply.nonce
            return reply
        raise BoardTimeout(f"{last}; gave up after {c.hello_retries} HELLO attempts")

    def _commands(self, commands: list[tuple[sl.Msg, bytes, dict[str, Any]]]) -> None:
        """Send commands, at most RX_BUFFER bytes in flight, and wait for each ACK; a NACK raises
        BoardRefused naming the command."""
        while commands:
            size = np.cumsum([_wire_bound(payload) for _, payload, _ in commands])
            n = max(1, int(np.sum(size <= RX_BUFFER)))
            batch, commands = commands[:n], commands[n:]
            seqs = [self.link.send(msg, payload, **fields) for msg, payload, fields in batch]
            for seq, (msg, _, fields) in zip(seqs, batch, strict=True):
                what = f"ACK of {msg.name} seq {seq}"
                reply = self.link.wait(what, partial(_answers, seq=seq), self.cfg.timeout)
                if isinstance(reply, sl.NackReply):
                    raise BoardRefused(self._refusal(msg, fields, reply))

    def _refusal(self, msg: sl.Msg, fields: dict[str, Any], nack: sl.NackReply) -> str:
        code = sl.Nack(nack.code).name if nack.code in set(sl.Nack) else str(nack.code)
        return (
            f"serial robot on {self.cfg.port!r}: the board refused {msg.name} {fields}: NACK"
            f" {code}, detail {nack.detail}"
        )

    def _exchange(self, duty: np.ndarray) -> None:
        """One control period: command (or heartbeat), then the telemetry that confirms it."""
        if self.link.exhausted:  # a new connection, with sequence numbers from 0
            self.restarts += 1
            self._session(tuple(self._pose()))
        self.link.pending.clear()  # older than the command: sense() already used the latest
        if self.mode == sl.Mode.HOST:
            right, left = (float(v) for v in duty)
            payload = sl.wheel_command(right, left)
            seq = self.link.send(sl.Msg.WHEEL_COMMAND, payload, right=right, left=left)
        else:
            seq = self.link.send(sl.Msg.HEARTBEAT)
        seen = 0

        def confirms(reply: Any) -> bool:
            nonlocal seen
            seen += isinstance(reply, sl.Telemetry)
            return isinstance(reply, sl.Telemetry) and (reply.last_rx_seq == seq or seen >= 2)

        confirmed = self.link.wait(f"TELEMETRY confirming seq {seq}", confirms, self.cfg.timeout)
        self.unconfirmed += confirmed.last_rx_seq != seq
        tel = self.link.latest
        assert tel is not None
        if tel.flags & sl.Flag.ESTOP:
            raise BoardRefused(
                f"serial robot on {self.cfg.port!r}: emergency stop latched on the"
                " board; it holds until robot.clear_estop = true releases it in a new episode"
            )
        self._use(tel)
        if tel.mode != self.mode:  # the watchdog stopped it, or the board rebooted
            self.restarts += 1
            self._session(tuple(self._pose()))

    def _reconnect(self, cause: Exception) -> None:
        """Reopen the port and start a new session from the last odometry pose."""
        last: Exception = cause
        for _ in range(self.cfg.reconnect_attempts):
            self.reconnects += 1
            self.link.close()
            try:
                self._session(tuple(self._pose()))
                return
            except (*LINK_ERRORS, SerialRobotError) as exc:
                last = exc
                if self.link.lockstep is None:
                    time.sleep(self.cfg.timeout)
        raise LinkLost(
            f"serial robot on {self.cfg.port!r}: link lost ({cause}); "
            f"{self.cfg.reconnect_attempts} reconnect attempts failed, last: {last}"
        )

    def _use(self, tel: sl.Telemetry) -> None:
        """Adopt a telemetry frame: time, and v, omega from the encoder counts (low-passed)."""
        if self._clock0 is None:
            self._clock0 = self.link.clock
        if self._counts is not None and tel.t_ms != self._t_ms:
            c = self.cfg
            seconds = ((tel.t_ms - self._t_ms) & 0xFFFFFFFF) / 1000.0
            per_count = 2 * np.pi * c.wheel_radius / c.encoder_cpr
            right = (tel.enc_right - self._counts[0]) * per_count
            left = (tel.enc_left - self._counts[1]) * per_count
            raw = np.array([right + left, (right - left) / c.half_track]) / (2 * seconds)
            a = c.velocity_filter
            self._velocity = a * self._velocity + (1 - a) * raw
        self._counts, self._t_ms, self._tel = (tel.enc_right, tel.enc_left), tel.t_ms, tel
        self._t = self.link.clock - self._clock0

    def _duty(self, command: Command) -> np.ndarray:
        """Signed PWM duty per wheel: torque / tau_max, or wheel speed over the full-duty speed."""
        values = np.asarray(command.values, float).reshape(-1)
        if command.kind == "torque":
            duty = values / self.cfg.tau_max
        else:
            duty = values * self.cfg.wheel_radius / self.cfg.v_max
        return np.clip(np.nan_to_num(duty), -1.0, 1.0)

    def _pose(self) -> np.ndarray:
        return np.array([self._tel.x, self._tel.y, self._tel.theta])


def _answers_hello(reply: Any, seq: int) -> bool:
    """The reply to this HELLO (a late one to an earlier attempt has another nonce)."""
    if isinstance(reply, sl.HelloReply):
        return reply.nonce != 0 and reply.hello_seq == seq
    return isinstance(reply, sl.NackReply) and (reply.type, reply.seq) == (sl.Msg.HELLO, seq)


def _wire_bound(payload: bytes) -> int:
    """Most bytes a frame with this payload takes on the wire (COBS adds one per 254, plus 0x00)."""
    raw = sl.HEADER_LEN + len(payload) + sl.CRC_LEN
    return raw + raw // 254 + 2


def _answers(reply: Any, seq: int) -> bool:
    return isinstance(reply, (sl.Ack, sl.NackReply)) and reply.seq == seq
