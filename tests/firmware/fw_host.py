"""ctypes binding of the host build of firmware/fapf (libfapf.so), for the tests."""

from __future__ import annotations

import ctypes as C
from pathlib import Path

MAX_WIRE = 73


class BoardInputs(C.Structure):
    _fields_ = [("enc_right", C.c_int32), ("enc_left", C.c_int32), ("ir_mv", C.c_uint16 * 5)]


class FlcShape(C.Structure):
    _fields_ = [("c3", C.c_float), ("r2", C.c_float), ("r1", C.c_float)]


class ApfObs(C.Structure):
    _fields_ = [
        ("x", C.c_float),
        ("y", C.c_float),
        ("theta", C.c_float),
        ("cos_theta", C.c_float),
        ("sin_theta", C.c_float),
        ("ir", C.c_uint16 * 5),  # mm
        ("goal_x", C.c_float),
        ("goal_y", C.c_float),
    ]


class ApfOut(C.Structure):
    _fields_ = [
        ("v", C.c_float),
        ("theta", C.c_float),
        ("force", C.c_float),
        ("obstacles", C.c_uint8),
    ]


class FapfOut(C.Structure):
    _fields_ = [("v", C.c_float), ("theta", C.c_float), ("risk", C.c_float)]


class HostLib:
    def __init__(self, path: Path) -> None:
        self.lib = lib = C.CDLL(str(path))
        lib.cobs_encode.restype = C.c_size_t
        lib.cobs_encode.argtypes = [C.c_char_p, C.c_size_t, C.c_void_p]
        lib.cobs_decode.argtypes = [C.c_char_p, C.c_size_t, C.c_void_p, C.c_size_t]
        lib.crc16.restype = C.c_uint16
        lib.crc16.argtypes = [C.c_uint16, C.c_char_p, C.c_size_t]
        lib.frame_encode.restype = C.c_size_t
        lib.frame_encode.argtypes = [
            C.c_uint8,
            C.c_uint8,
            C.c_uint16,
            C.c_uint16,
            C.c_char_p,
            C.c_uint8,
            C.c_void_p,
        ]
        lib.frame_parser_feed.argtypes = [C.c_void_p, C.c_uint8]
        lib.host_parser_set_key.argtypes = [C.c_void_p, C.c_uint16]
        lib.host_parser_size.restype = C.c_size_t
        lib.host_board_size.restype = C.c_size_t
        lib.params_name.restype = C.c_char_p
        lib.params_name.argtypes = [C.c_uint8]
        lib.params_bound.restype = C.c_float
        lib.params_bound.argtypes = [C.c_uint8, C.c_int]
        lib.ir_distance_mm.restype = C.c_uint16
        lib.ir_distance_mm.argtypes = [C.c_uint16]
        lib.board_init.argtypes = [C.c_void_p, C.c_uint32]
        lib.board_receive.argtypes = [C.c_void_p, C.c_uint8, C.c_uint32]
        lib.board_poll.argtypes = [C.c_void_p, C.c_uint32]
        lib.board_control_step.argtypes = [C.c_void_p, C.POINTER(BoardInputs), C.c_uint32]
        lib.board_tx_take.restype = C.c_size_t
        lib.board_tx_take.argtypes = [C.c_void_p, C.c_void_p, C.c_size_t]
        # FAPF-FC
        for name in ("host_flc_size", "host_apf_config_size", "host_fapf_size"):
            getattr(lib, name).restype = C.c_size_t
        lib.host_fuzzy_ctl_size.restype = C.c_size_t
        lib.flc_build.argtypes = [C.c_void_p, FlcShape, FlcShape, FlcShape, C.c_float]
        lib.flc_eval.restype = C.c_float
        lib.flc_eval.argtypes = [C.c_void_p, C.c_int16, C.c_int16]  # Q15
        for name in ("avoid_risk", "avoid_turn", "avoid_speed"):
            getattr(lib, name).restype = C.c_float
            getattr(lib, name).argtypes = [C.c_uint16, C.c_uint16]  # Q16
        lib.params_set.argtypes = [C.c_void_p, C.c_uint8, C.c_float]
        lib.apf_configure.argtypes = [C.c_void_p, C.c_void_p]
        lib.apf_plan.argtypes = [C.c_void_p, C.c_void_p, C.POINTER(ApfObs), C.POINTER(ApfOut)]
        lib.fapf_configure.argtypes = [C.c_void_p, C.c_void_p, C.c_float]
        lib.fapf_plan.argtypes = [C.c_void_p, C.c_void_p, C.POINTER(ApfObs), C.POINTER(FapfOut)]
        lib.fuzzy_ctl_build.argtypes = [C.c_void_p, C.c_void_p]
        lib.fuzzy_ctl_configure.argtypes = [C.c_void_p, C.c_void_p, C.c_float]
        lib.fuzzy_ctl_reset.argtypes = [C.c_void_p]
        lib.fuzzy_ctl_step.argtypes = [C.c_void_p, C.c_void_p, *[C.c_float] * 4, C.c_void_p]

    def crc16(self, data: bytes, crc: int = 0xFFFF) -> int:
        return self.lib.crc16(crc, data, len(data))

    def cobs_encode(self, data: bytes) -> bytes:
        out = C.create_string_buffer(len(data) + len(data) // 254 + 1)
        n = self.lib.cobs_encode(data, len(data), out)
        return out.raw[:n]

    def cobs_decode(self, data: bytes) -> bytes | None:
        out = C.create_string_buffer(max(len(data), 1))
        n = self.lib.cobs_decode(data, len(data), out, len(out))
        return None if n < 0 else out.raw[:n]

    def frame_encode(
        self, version: int, type_: int, seq: int, payload: bytes, key: int = 0
    ) -> bytes:
        out = C.create_string_buffer(MAX_WIRE)
        n = self.lib.frame_encode(version, type_, seq, key, payload, len(payload), out)
        return out.raw[:n]

    def param_names(self) -> list[str]:
        """The names of the board's parameter table, in index order."""
        names: list[str] = []
        while (name := self.lib.params_name(len(names))) is not None:
            names.append(name.decode())
        return names

    def params(self, **values: float) -> C.Array:
        """The board's parameter table: defaults, then `values` by name through params_set."""
        table = (C.c_float * 64)()
        self.lib.params_defaults(table)
        index = {name: i for i, name in enumerate(self.param_names())}
        for name, value in values.items():
            if self.lib.params_set(table, index[name], value) != 0:
                raise ValueError(f"params_set refused {name} = {value}")
        return table

    def parser(self, key: int = 0) -> Parser:
        return Parser(self.lib, key)

    def board(self, now_ms: int = 0) -> Board:
        return Board(self.lib, now_ms)


class Parser:
    """The C frame parser: feed bytes, get the valid frames and the counters."""

    def __init__(self, lib: C.CDLL, key: int) -> None:
        self.lib = lib
        self.state = C.create_string_buffer(lib.host_parser_size())
        lib.frame_parser_init(self.state)
        lib.host_parser_set_key(self.state, key)

    def feed(self, data: bytes) -> list[tuple[int, int, int, bytes]]:
        frames = []
        for byte in data:
            if self.lib.frame_parser_feed(self.state, byte) == 1:  # FRAME_OK
                out = C.create_string_buffer(5 + 64)
                self.lib.host_parser_frame(self.state, out)
                raw = out.raw
                frames.append((raw[0], raw[1], raw[2] | raw[3] << 8, raw[5 : 5 + raw[4]]))
        return frames

    def counts(self) -> dict[str, int]:
        out = (C.c_uint16 * 5)()
        self.lib.host_parser_counts(self.state, out)
        return dict(zip(("ok", "oversize", "cobs", "length", "crc"), out, strict=True))


class Board:
    """The C board logic driven from Python with explicit times."""

    def __init__(self, lib: C.CDLL, now_ms: int) -> None:
        self.lib = lib
        self.state = C.create_string_buffer(lib.host_board_size())
        lib.board_init(self.state, now_ms)

    def receive(self, data: bytes, now_ms: int) -> None:
        for byte in data:
            self.lib.board_receive(self.state, byte, now_ms)

    def poll(self, now_ms: int) -> None:
        self.lib.board_poll(self.state, now_ms)

    def step(self, now_ms: int, enc_right: int = 0, enc_left: int = 0, ir_mv=(0,) * 5) -> None:
        inputs = BoardInputs(enc_right, enc_left, (C.c_uint16 * 5)(*ir_mv))
        self.lib.board_control_step(self.state, C.byref(inputs), now_ms)

    def take(self) -> bytes:
        out = C.create_string_buffer(4096)
        n = self.lib.board_tx_take(self.state, out, len(out))
        return out.raw[:n]

    def outputs(self) -> tuple[int, int, int, int]:
        """pwm right, pwm left, mode, flags."""
        out = (C.c_int16 * 4)()
        self.lib.host_board_outputs(self.state, out)
        right, left, mode, flags = out
        return right, left, mode, flags
