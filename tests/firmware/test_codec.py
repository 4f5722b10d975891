"""The C protocol code (host build) and the Python codec agree byte for byte."""

from __future__ import annotations

import math

from fapf_plugins.robots import serial_link as sl
from hypothesis import given, settings
from hypothesis import strategies as st

payloads = st.binary(max_size=sl.MAX_PAYLOAD)
frames = st.builds(
    sl.Frame, st.integers(0, 255), st.integers(0, 0xFFFF), payloads, st.integers(0, 255)
)
keys = st.integers(0, 0xFFFF)


def test_crc16_is_ccitt_false(fw):
    assert fw.crc16(b"123456789") == sl.crc16(b"123456789") == 0x29B1


@given(st.binary(max_size=600))
def test_cobs_round_trip_matches(fw, data):
    encoded = sl.cobs_encode(data)
    assert fw.cobs_encode(data) == encoded
    assert 0 not in encoded
    assert sl.cobs_decode(encoded) == fw.cobs_decode(encoded) == data


@given(st.binary(max_size=300))
def test_cobs_decoders_agree_on_any_input(fw, data):
    assert fw.cobs_decode(data) == sl.cobs_decode(data)


@given(st.binary(max_size=600), keys)
def test_crc_matches(fw, data, crc):
    assert fw.crc16(data, crc) == sl.crc16(data, crc)


@given(frames, keys)
def test_frame_encoding_is_identical(fw, frame, key):
    wire = sl.encode_frame(frame, key)
    assert fw.frame_encode(frame.version, frame.type, frame.seq, frame.payload, key) == wire
    assert wire.endswith(b"\x00") and 0 not in wire[:-1]


@settings(max_examples=50)
@given(st.lists(frames, max_size=8), keys)
def test_each_side_parses_the_others_stream(fw, frame_list, key):
    stream = b"".join(fw.frame_encode(f.version, f.type, f.seq, f.payload, key) for f in frame_list)
    parser = fw.parser(key)
    assert parser.feed(b"".join(sl.encode_frame(f, key) for f in frame_list)) == [
        (f.version, f.type, f.seq, f.payload) for f in frame_list
    ]
    assert sl.FrameDecoder(key).feed(stream) == frame_list
    assert parser.counts()["ok"] == len(frame_list)


@given(frames, keys, keys)
def test_a_frame_of_another_connection_always_fails_its_crc(fw, frame, key, other):
    """The nonce is 16 bits and CRC-16 catches every difference within 16 bits, so a frame keyed
    for one connection never passes the check of another; HELLO, which opens one, has key 0."""
    wire = sl.encode_frame(frame, key)
    parser, decoder = fw.parser(other), sl.FrameDecoder(other)
    passes = key == other or frame.type == sl.Msg.HELLO
    assert len(parser.feed(wire)) == len(decoder.feed(wire)) == passes
    assert parser.counts()["crc"] == decoder.counts["crc"] == (not passes)


def test_oversize_payload_is_refused(fw):
    assert fw.frame_encode(1, 2, 3, bytes(sl.MAX_PAYLOAD + 1)) == b""


def test_param_table_matches_the_firmware(fw):
    for i, p in enumerate(sl.PARAMS):
        assert fw.lib.params_name(i).decode() == p.name
        for which, value in enumerate((p.default, p.lo, p.hi)):
            assert math.isclose(fw.lib.params_bound(i, which), value, rel_tol=1e-6)


def test_param_table_has_every_firmware_parameter(fw):
    assert [p.name for p in sl.PARAMS] == fw.param_names()


def test_ir_curve_is_monotone_and_clipped(fw):
    distances = [fw.lib.ir_distance_mm(mv) for mv in range(0, 5001, 5)]
    assert distances[0] == 800 and distances[-1] == 100
    assert all(a >= b for a, b in zip(distances, distances[1:], strict=False))
    assert fw.lib.ir_distance_mm(400) == 800 and fw.lib.ir_distance_mm(2300) == 100
