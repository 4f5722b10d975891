"""Fuzzing the frame parsers: the C one under AddressSanitizer and UBSan, driven by hypothesis and
compared with the Python decoder, which is fuzzed on its own too."""

from __future__ import annotations

import math
import struct
import subprocess

import pytest
from fapf_plugins.robots import serial_link as sl
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

frames = st.builds(
    sl.Frame,
    st.integers(0, 255),
    st.integers(0, 0xFFFF),
    st.binary(max_size=sl.MAX_PAYLOAD),
    st.integers(0, 3),
)


@st.composite
def mutated(draw, valid) -> bytes:
    """A valid frame with a few bit flips, cuts, insertions or deletions."""
    wire = bytearray(draw(valid))
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(wire) - 1))
        op = draw(st.sampled_from(["flip", "cut", "insert", "delete"]))
        if op == "flip":
            wire[i] ^= 1 << draw(st.integers(0, 7))
        elif op == "cut":
            del wire[i:]
            wire.append(0)
        elif op == "insert":
            wire.insert(i, draw(st.integers(0, 255)))
        elif len(wire) > 1:
            del wire[i]
    return bytes(wire)


no_delimiter = st.binary(min_size=73, max_size=300).map(lambda b: b.replace(b"\0", b"\1"))


@st.composite
def streams(draw) -> tuple[int, bytes]:
    """A connection key and a stream of frames of that connection, of others (the key drawn
    again) and of none, mutated frames, garbage and delimiters."""
    key = draw(st.sampled_from([0, 1, 0xFFFF]) | st.integers(0, 0xFFFF))
    keyed = st.builds(sl.encode_frame, frames, st.just(key) | st.integers(0, 0xFFFF))
    parts = st.one_of(keyed, mutated(keyed), st.binary(max_size=120), no_delimiter, st.just(b"\0"))
    return key, b"".join(draw(st.lists(parts, max_size=8)))


@pytest.fixture(scope="module")
def fuzz_driver(host_build):
    proc = subprocess.Popen(
        [str(host_build / "fuzz_frames")],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={"ASAN_OPTIONS": "detect_leaks=0:abort_on_error=1"},
    )
    yield proc
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err.decode()[-3000:]


def run_c_parser(proc, key: int, data: bytes) -> tuple[list[sl.Frame], dict[str, int]]:
    proc.stdin.write(struct.pack("<HH", key, len(data)) + data)
    proc.stdin.flush()
    frames: list[sl.Frame] = []
    while True:
        line = proc.stdout.readline().decode()
        assert line, f"fuzz driver died: {proc.stderr.read().decode()[-3000:]}"
        kind, *f = line.split()
        if kind == "E":
            return frames, dict(
                zip(("ok", "oversize", "cobs", "length", "crc"), map(int, f), strict=True)
            )
        version, type_, seq = map(int, f[:3])
        frames.append(sl.Frame(type_, seq, bytes.fromhex(f[3] if len(f) > 3 else ""), version))


@settings(max_examples=1500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(streams())
def test_c_parser_under_asan_matches_python(fuzz_driver, stream):
    key, data = stream
    python = sl.FrameDecoder(key)
    assert run_c_parser(fuzz_driver, key, data) == (python.feed(data), python.counts)


@settings(max_examples=1000, deadline=None)
@given(streams())
def test_python_decoder_accepts_only_valid_frames_and_counts_the_rest(stream):
    key, data = stream
    decoder = sl.FrameDecoder(key)
    frames = decoder.feed(data)
    segments = [s for s in data.split(b"\0")[:-1] if s]  # complete, non-empty
    for frame in frames:
        assert sl.encode_frame(frame, key)[:-1] in segments  # only what was sent, intact, keyed
    c = decoder.counts
    oversize_segments = sum(len(s) > sl.MAX_ENCODED for s in segments)
    assert c["ok"] == len(frames)
    assert c["ok"] + c["cobs"] + c["length"] + c["crc"] + oversize_segments == len(segments)


def test_set_pose_with_a_far_off_heading_is_wrapped_and_answered(fw):
    """Found by the fuzzer: a SET_POSE of theta = -4.8e17 hung the board in wrap_angle (adding
    2 pi changes nothing at that size), and its main loop and watchdog with it."""
    board, decoder = fw.board(), sl.FrameDecoder()
    board.receive(sl.encode_frame(sl.Frame(sl.Msg.HELLO, 0)), now_ms=0)
    *_, hello = (sl.parse_reply(f) for f in decoder.feed(board.take()))
    for seq, theta in enumerate((-4.8e17, 3e38, 1e6, math.inf), start=1):
        frame = sl.Frame(sl.Msg.SET_POSE, seq, sl.set_pose(0.0, 0.0, theta))
        board.receive(sl.encode_frame(frame, hello.nonce), now_ms=seq)
        board.step(now_ms=50 * (seq + 1))
        replies = [sl.parse_reply(f) for f in decoder.feed(board.take())]
        assert sl.Ack(seq, sl.Msg.SET_POSE) in replies  # answered: the board did not hang
        (telemetry,) = [r for r in replies if isinstance(r, sl.Telemetry)]
        if math.isinf(theta):
            assert math.isnan(telemetry.theta)  # no heading, but no hang either
        else:
            assert abs(telemetry.theta) <= 3.1415927  # float32 pi
