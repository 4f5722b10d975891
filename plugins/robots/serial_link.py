"""Codec of the board's serial protocol, byte-identical to firmware/fapf (see firmware/PROTOCOL.md).

A frame on the wire is COBS(header | payload | CRC-16) followed by a 0x00 delimiter.  The header is
version u8, type u8, seq u16, payload length u8; every multi-byte field is little-endian, the CRC
(CRC-16/CCITT-FALSE over header and payload) too.  The CRC of a host frame starts from
0xFFFF ^ key, the key being the nonce of its connection (HELLO, which opens one, and the board's
frames: key 0), so a frame of another connection fails its check.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from enum import IntEnum, IntFlag
from typing import NamedTuple

PROTOCOL_VERSION = 2
HEADER_LEN = 5
CRC_LEN = 2
MAX_PAYLOAD = 64
MAX_ENCODED = HEADER_LEN + MAX_PAYLOAD + CRC_LEN + 1  # stuffed bytes between two delimiters
CRC_INIT = 0xFFFF


class Msg(IntEnum):
    HELLO = 0x01
    HEARTBEAT = 0x02
    WHEEL_COMMAND = 0x03
    SET_GOAL = 0x04
    SET_PARAM = 0x05
    START = 0x06
    STOP = 0x07
    ESTOP = 0x08
    SET_POSE = 0x09
    CLEAR_ESTOP = 0x0A
    HELLO_REPLY = 0x81
    TELEMETRY = 0x82
    ACK = 0x83
    NACK = 0x84


class Nack(IntEnum):
    VERSION = 1
    UNKNOWN_TYPE = 2
    BAD_LENGTH = 3
    BAD_VALUE = 4
    STATE = 5
    UNSUPPORTED = 6
    SEQUENCE = 7  # seq not above the last accepted of the connection: replayed or reordered


class Mode(IntEnum):
    IDLE = 0
    HOST = 1
    ONBOARD = 2


class Flag(IntFlag):
    ESTOP = 0x01
    WATCHDOG = 0x02
    GOAL_SET = 0x04


class ParamInfo(NamedTuple):
    name: str
    default: float
    lo: float
    hi: float


#: The board's SET_PARAM table, in index order (firmware/fapf/params.def).
PARAMS: tuple[ParamInfo, ...] = (
    ParamInfo("watchdog_s", 0.25, 0.05, 5.0),
    ParamInfo("wheel_radius_m", 0.03, 0.005, 0.5),
    ParamInfo("half_track_m", 0.095, 0.01, 1.0),
    ParamInfo("counts_per_rev", 333.3333, 1.0, 100000.0),
    ParamInfo("max_duty", 1.0, 0.0, 1.0),
    ParamInfo("tau_max_nm", 0.98, 0.01, 100.0),
    ParamInfo("v_max_mps", 0.28, 0.01, 10.0),
    ParamInfo("velocity_filter", 0.5, 0.0, 0.99),
    ParamInfo("zeta", 2.0, 0.05, 10.0),
    ParamInfo("eta", 0.3, 0.01, 10.0),
    ParamInfo("d0", 1.5, 0.1, 5.0),
    ParamInfo("speed_gain", 1.0, 0.01, 10.0),
    ParamInfo("n", 2.0, 0.5, 4.0),
    ParamInfo("d_star", 2.0, 0.1, 20.0),
    ParamInfo("avoid_range", 1.5, 0.2, 5.0),
    ParamInfo("trigger_risk", 0.5, 0.0, 1.0),
    ParamInfo("stuck_ratio", 0.25, 0.0, 1.0),
    ParamInfo("release_risk", 0.2, 0.0, 1.0),
    ParamInfo("turn_rate", 1.0, 0.1, 5.0),
    ParamInfo("leave_margin", 0.3, 0.0, 5.0),
    ParamInfo("velocity_k_e", 2.0, 0.01, 20.0),
    ParamInfo("velocity_k_de", 0.1, 0.0, 5.0),
    ParamInfo("velocity_k_u", 2.0, 0.01, 10.0),
    ParamInfo("azimuth_k_e", 1.5, 0.01, 20.0),
    ParamInfo("azimuth_k_de", 1.0, 0.0, 5.0),
    ParamInfo("azimuth_k_u", 2.0, 0.01, 10.0),
    ParamInfo("velocity_e_c3", 1.0, 0.4, 1.0),
    ParamInfo("velocity_e_r2", 0.6666667, 0.2, 0.9),
    ParamInfo("velocity_e_r1", 0.5, 0.2, 0.9),
    ParamInfo("velocity_de_c3", 1.0, 0.4, 1.0),
    ParamInfo("velocity_de_r2", 0.6666667, 0.2, 0.9),
    ParamInfo("velocity_de_r1", 0.5, 0.2, 0.9),
    ParamInfo("velocity_u_c3", 1.0, 0.4, 1.0),
    ParamInfo("velocity_u_r2", 0.6666667, 0.2, 0.9),
    ParamInfo("velocity_u_r1", 0.5, 0.2, 0.9),
    ParamInfo("azimuth_e_c3", 1.0, 0.4, 1.0),
    ParamInfo("azimuth_e_r2", 0.6666667, 0.2, 0.9),
    ParamInfo("azimuth_e_r1", 0.5, 0.2, 0.9),
    ParamInfo("azimuth_de_c3", 1.0, 0.4, 1.0),
    ParamInfo("azimuth_de_r2", 0.6666667, 0.2, 0.9),
    ParamInfo("azimuth_de_r1", 0.5, 0.2, 0.9),
    ParamInfo("azimuth_u_c3", 1.0, 0.4, 1.0),
    ParamInfo("azimuth_u_r2", 0.6666667, 0.2, 0.9),
    ParamInfo("azimuth_u_r1", 0.5, 0.2, 0.9),
    ParamInfo("steepness", 4.0, 1.0, 20.0),
    ParamInfo("accel_max_mps2", 0.0, 0.0, 1000.0),  # 0: unknown, no braking limit on board
    ParamInfo("brake_fraction", 0.5, 0.0, 1.0),
    ParamInfo("stop_distance", 0.05, 0.0, 1.0),
)
PARAM_INDEX = {p.name: i for i, p in enumerate(PARAMS)}


def crc16(data: bytes, crc: int = CRC_INIT) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final XOR), its register
    carried on from `crc`."""
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def cobs_encode(data: bytes) -> bytes:
    """Stuff out every zero byte (the delimiter is not added)."""
    out = bytearray([0])
    code_at, code = 0, 1
    for byte in data:
        if byte:
            out.append(byte)
            code += 1
        if byte == 0 or code == 0xFF:
            out[code_at] = code
            code_at, code = len(out), 1
            out.append(0)
    out[code_at] = code
    return bytes(out)


def cobs_decode(data: bytes) -> bytes | None:
    """Undo cobs_encode; None when the stuffing is malformed."""
    out = bytearray()
    i = 0
    while i < len(data):
        code = data[i]
        i += 1
        block = data[i : i + code - 1]
        if code == 0 or len(block) != code - 1 or 0 in block:
            return None
        out += block
        i += code - 1
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


@dataclass(frozen=True)
class Frame:
    type: int
    seq: int
    payload: bytes = b""
    version: int = PROTOCOL_VERSION


def _crc_start(type_: int, key: int) -> int:
    """Where a frame's CRC starts: its connection's key folded in (HELLO always has key 0)."""
    return CRC_INIT ^ (0 if type_ == Msg.HELLO else key)


def encode_frame(frame: Frame, key: int = 0) -> bytes:
    """The wire bytes of a frame of the connection `key` (0: none), delimiter included."""
    if len(frame.payload) > MAX_PAYLOAD:
        raise ValueError(f"payload of {len(frame.payload)} bytes exceeds {MAX_PAYLOAD}")
    raw = struct.pack("<BBHB", frame.version, frame.type, frame.seq, len(frame.payload))
    raw += frame.payload
    crc = crc16(raw, _crc_start(frame.type, key))
    return cobs_encode(raw + struct.pack("<H", crc)) + b"\x00"


@dataclass
class FrameDecoder:
    """Incremental receiver with the firmware's rules and counters (firmware/fapf/frame.c),
    checking frames against the connection `key` (0 for the board's frames)."""

    key: int = 0
    counts: dict[str, int] = field(
        default_factory=lambda: dict(ok=0, oversize=0, cobs=0, length=0, crc=0)
    )
    _buf: bytearray = field(default_factory=bytearray)
    _dropping: bool = False

    def feed(self, data: bytes) -> list[Frame]:
        """Consume bytes; return the valid frames they completed."""
        frames = []
        for byte in data:
            frame = self._feed_byte(byte)
            if frame is not None:
                frames.append(frame)
        return frames

    def _feed_byte(self, byte: int) -> Frame | None:
        if byte == 0:
            buf, dropping = bytes(self._buf), self._dropping
            self._buf.clear()
            self._dropping = False
            return None if dropping or not buf else self._finish(buf)
        if self._dropping:
            return None
        if len(self._buf) == MAX_ENCODED:
            self._buf.clear()
            self._dropping = True
            self.counts["oversize"] += 1
            return None
        self._buf.append(byte)
        return None

    def _finish(self, stuffed: bytes) -> Frame | None:
        raw = cobs_decode(stuffed)
        if raw is None:
            self.counts["cobs"] += 1
            return None
        if len(raw) < HEADER_LEN + CRC_LEN or raw[4] != len(raw) - HEADER_LEN - CRC_LEN:
            self.counts["length"] += 1
            return None
        if crc16(raw[:-CRC_LEN], _crc_start(raw[1], self.key)) != struct.unpack("<H", raw[-2:])[0]:
            self.counts["crc"] += 1
            return None
        self.counts["ok"] += 1
        version, type_, seq, _ = struct.unpack("<BBHB", raw[:HEADER_LEN])
        return Frame(type_, seq, raw[HEADER_LEN:-CRC_LEN], version)


# Payloads, host to board.
def wheel_command(right: float, left: float) -> bytes:
    """Signed PWM duty per wheel in [-1, 1], right first."""
    return struct.pack("<ff", right, left)


def set_goal(x: float, y: float) -> bytes:
    return struct.pack("<ff", x, y)


def set_param(index: int, value: float) -> bytes:
    return struct.pack("<Bf", index, value)


def start(mode: Mode) -> bytes:
    return struct.pack("<B", mode)


def set_pose(x: float, y: float, theta: float) -> bytes:
    return struct.pack("<fff", x, y, theta)


def clear_estop(nonce: int) -> bytes:
    """Releases the ESTOP latch; `nonce` is the connection's (a HELLO after the ESTOP)."""
    return struct.pack("<H", nonce)


# Payloads, board to host.
class HelloReply(NamedTuple):
    version: int
    param_count: int
    period_ms: int
    max_payload: int
    nonce: int  # the connection's key; 0 in the boot announcement (no connection)
    hello_seq: int  # seq of the HELLO answered
    flags: int  # Flag: the state the connection starts in


class Ack(NamedTuple):
    seq: int
    type: int


class NackReply(NamedTuple):
    seq: int
    type: int
    code: int
    detail: int


class Telemetry(NamedTuple):
    t_ms: int
    enc_right: int
    enc_left: int
    x: float
    y: float
    theta: float
    ir_mm: tuple[int, int, int, int, int]
    pwm_right: int  # applied PWM, -255..255
    pwm_left: int
    mode: int
    flags: int
    last_rx_seq: int
    rx_ok: int
    err_oversize: int
    err_cobs: int
    err_length: int
    err_crc: int
    err_version: int
    err_rejected: int
    tx_dropped: int


_TELEMETRY = struct.Struct("<Iii3f5H2h2B9H")
_REPLIES: dict[Msg, tuple[struct.Struct, type[HelloReply | Ack | NackReply]]] = {
    Msg.HELLO_REPLY: (struct.Struct("<BBHBHHB"), HelloReply),
    Msg.ACK: (struct.Struct("<HB"), Ack),
    Msg.NACK: (struct.Struct("<HBBB"), NackReply),
}


def parse_reply(frame: Frame) -> Telemetry | HelloReply | Ack | NackReply:
    """The typed content of a board frame; ValueError for unknown types or wrong sizes."""
    if frame.type == Msg.TELEMETRY:
        f = _unpack(_TELEMETRY, frame)
        return Telemetry._make((*f[:6], f[6:11], *f[11:]))
    if frame.type in _REPLIES:
        layout, cls = _REPLIES[Msg(frame.type)]
        return cls._make(_unpack(layout, frame))
    raise ValueError(f"not a board message: type 0x{frame.type:02x}")


def _unpack(layout: struct.Struct, frame: Frame) -> tuple:
    if len(frame.payload) != layout.size:
        raise ValueError(f"type 0x{frame.type:02x}: {len(frame.payload)} bytes, want {layout.size}")
    return layout.unpack(frame.payload)
