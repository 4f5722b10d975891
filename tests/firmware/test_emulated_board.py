"""The exact firmware ELF on an emulated ATmega2560: handshake, safety and link robustness."""

from __future__ import annotations

import math
import random

import pytest
from emulated import distance_to_mv
from fapf_plugins.robots import serial_link as sl
from fapf_plugins.robots.serial_link import Flag, Mode, Msg, Nack


def of_type(replies, cls):
    return [r for r in replies if isinstance(r, cls)]


def start_driving(board, right=0.5, left=-0.5, watchdog_s=None):
    board.send(Msg.HELLO)
    if watchdog_s is not None:
        board.send(Msg.SET_PARAM, sl.set_param(sl.PARAM_INDEX["watchdog_s"], watchdog_s))
    board.send(Msg.START, sl.start(Mode.HOST))
    board.send(Msg.WHEEL_COMMAND, sl.wheel_command(right, left))
    board.run_ms(1)


def test_boot_announcement_and_handshake(board, fw):
    (boot,) = board.replies()
    params = len(fw.param_names())
    assert boot == sl.HelloReply(sl.PROTOCOL_VERSION, params, 50, sl.MAX_PAYLOAD, 0, 0, 0)
    nonces = []
    for _ in range(3):
        n = len(board.received)
        seq = board.send(Msg.HELLO)  # waits for the reply (16 bytes, 1.5 ms on the wire)
        assert board.replies(n) == [boot._replace(nonce=board.key, hello_seq=seq)]
        nonces.append(board.key)
    assert 0 not in nonces and len(set(nonces)) == 3  # a new nonce per connection


def test_version_mismatch_is_rejected_and_not_acted_on(board):
    n = len(board.received)
    hello = board.send(Msg.HELLO, version=1)
    start = board.send(Msg.START, sl.start(Mode.HOST), version=1)
    board.run_ms(60)
    replies = board.replies(n)
    assert of_type(replies, sl.NackReply) == [
        sl.NackReply(hello, Msg.HELLO, Nack.VERSION, sl.PROTOCOL_VERSION),
        sl.NackReply(start, Msg.START, Nack.VERSION, sl.PROTOCOL_VERSION),
    ]
    assert not of_type(replies, sl.HelloReply)
    t = board.telemetry()
    assert (t.mode, t.err_version, t.rx_ok) == (Mode.IDLE, 2, 2)


def test_wheel_command_sets_signed_pwm(board):
    start_driving(board, 0.5, -0.25)
    assert board.motors() == (128, -64)
    board.send(Msg.WHEEL_COMMAND, sl.wheel_command(-2.0, 1.0))  # clipped to [-1, 1]
    assert board.motors() == (-255, 255)


def test_heartbeat_watchdog_stops_motors_within_250_ms(board):
    start_driving(board)
    for _ in range(5):  # fed every 100 ms: keeps running
        board.run_ms(100)
        board.send(Msg.HEARTBEAT)
        assert board.motors() == (128, -128)
    last_frame_ms = board.ms
    board.run_ms(240)
    assert board.motors() == (128, -128)
    while board.motors() != (0, 0):
        board.run_ms(1)
    assert board.ms - last_frame_ms <= 251  # millis() ticks in steps of about 1 ms
    board.run_ms(50)
    t = board.telemetry()
    assert t.mode == Mode.IDLE and t.flags & Flag.WATCHDOG and (t.pwm_right, t.pwm_left) == (0, 0)


def test_watchdog_timeout_is_configurable(board):
    start_driving(board, watchdog_s=0.1)
    last_frame_ms = board.ms
    board.run_ms(90)
    assert board.motors() == (128, -128)
    while board.motors() != (0, 0):
        board.run_ms(1)
    assert board.ms - last_frame_ms <= 101


def test_emergency_stop_latches_until_cleared_after_a_fresh_handshake(board):
    start_driving(board)
    n = len(board.received)
    estop = board.send(Msg.ESTOP)
    assert board.motors() == (0, 0)  # within the frame's own wire time
    start = board.send(Msg.START, sl.start(Mode.HOST))
    wheel = board.send(Msg.WHEEL_COMMAND, sl.wheel_command(1.0, 1.0))
    early = board.send(Msg.CLEAR_ESTOP, sl.clear_estop(board.key))  # same connection: refused
    board.run_ms(60)
    assert board.motors() == (0, 0)
    replies = board.replies(n)
    assert sl.Ack(estop, Msg.ESTOP) in replies
    assert of_type(replies, sl.NackReply) == [
        sl.NackReply(start, Msg.START, Nack.STATE, 0),
        sl.NackReply(wheel, Msg.WHEEL_COMMAND, Nack.STATE, 0),
        sl.NackReply(early, Msg.CLEAR_ESTOP, Nack.STATE, 0),
    ]
    assert board.telemetry().flags & Flag.ESTOP
    n = len(board.received)
    start_driving(board)  # a new connection alone does not release it
    (hello,) = of_type(board.replies(n), sl.HelloReply)
    assert hello.flags & Flag.ESTOP and board.motors() == (0, 0)
    n = len(board.received)
    old = board.key
    board.send(Msg.HELLO)
    wrong = board.send(Msg.CLEAR_ESTOP, sl.clear_estop(old))  # not this connection's nonce
    clear = board.send(Msg.CLEAR_ESTOP, sl.clear_estop(board.key))
    board.send(Msg.START, sl.start(Mode.HOST))
    board.send(Msg.WHEEL_COMMAND, sl.wheel_command(0.5, -0.5))
    assert board.motors() == (128, -128)
    replies = board.replies(n)
    assert sl.NackReply(wrong, Msg.CLEAR_ESTOP, Nack.BAD_VALUE, 0) in replies
    assert sl.Ack(clear, Msg.CLEAR_ESTOP) in replies


# Connections (PROTOCOL.md, "Connections"): frames are bound to the nonce of the HELLO_REPLY and
# their sequence numbers must increase, so captured, reordered and stale frames are not acted on.
def test_nothing_but_hello_is_accepted_before_a_connection(board):
    n = len(board.received)
    start = board.send(Msg.START, sl.start(Mode.HOST))
    wheel = board.send(Msg.WHEEL_COMMAND, sl.wheel_command(1.0, 1.0))
    board.run_ms(60)
    assert of_type(board.replies(n), sl.NackReply) == [
        sl.NackReply(start, Msg.START, Nack.STATE, 0),
        sl.NackReply(wheel, Msg.WHEEL_COMMAND, Nack.STATE, 0),
    ]
    assert board.motors() == (0, 0) and board.telemetry().mode == Mode.IDLE


def test_a_captured_session_replayed_later_drives_nothing(board):
    n = len(board.written)
    start_driving(board, 1.0, 1.0)  # HELLO, START, WHEEL_COMMAND
    capture = b"".join(board.written[n:])
    board.send(Msg.STOP)
    board.run_ms(60)
    before = board.telemetry()
    board.write(capture)  # its HELLO opens a new connection; the rest belongs to the old one
    board.run_ms(60)
    after = board.telemetry()
    assert board.motors() == (0, 0) and after.mode == Mode.IDLE
    assert after.err_crc - before.err_crc == 2 and after.err_rejected == before.err_rejected


def test_a_replayed_session_does_not_release_an_emergency_stop(board):
    """The operator's session released an ESTOP and drove; replayed after a new ESTOP, its
    HELLO + CLEAR_ESTOP + START + WHEEL_COMMAND leave the board stopped and latched."""
    board.send(Msg.ESTOP)
    n = len(board.written)
    board.send(Msg.HELLO)
    board.send(Msg.CLEAR_ESTOP, sl.clear_estop(board.key))
    board.send(Msg.START, sl.start(Mode.HOST))
    board.send(Msg.WHEEL_COMMAND, sl.wheel_command(1.0, 1.0))
    assert board.motors() == (255, 255)
    capture = b"".join(board.written[n:])
    board.send(Msg.ESTOP)
    board.write(capture)
    board.run_ms(60)
    t = board.telemetry()
    assert board.motors() == (0, 0) and t.mode == Mode.IDLE and t.flags & Flag.ESTOP


def test_a_session_replayed_on_the_next_boot_drives_nothing(board, harness, elf):
    """The nonce's salt is stirred from the arrival times of the bytes before the first HELLO
    (in microseconds), so a replay at another moment after a reboot meets another nonce."""
    from emulated import EmulatedBoard

    n = len(board.written)
    start_driving(board, 1.0, 1.0)
    capture = b"".join(board.written[n:])
    with EmulatedBoard(harness, elf) as rebooted:
        rebooted.boot()
        rebooted.run_ms(7.3)
        rebooted.write(capture)
        rebooted.run_ms(60)
        assert rebooted.motors() == (0, 0) and rebooted.telemetry().err_crc == 2


def test_frames_of_an_earlier_connection_are_refused_after_a_new_hello(board):
    start_driving(board, 0.5, -0.5)
    old = board.key
    captured = [board.frame(m, p) for m, p in ((Msg.HEARTBEAT, b""), (Msg.ESTOP, b""))]
    start_driving(board, 0.25, 0.25)  # a new connection
    ahead = [  # sequence numbers ahead of the new connection's do not help either
        sl.encode_frame(sl.Frame(Msg.WHEEL_COMMAND, 60000, sl.wheel_command(1.0, 1.0)), old),
        sl.encode_frame(sl.Frame(Msg.STOP, 60001), old),
    ]
    board.run_ms(60)
    before, n = board.telemetry(), len(board.received)
    for wire in captured + ahead:
        board.write(wire)
        assert board.motors() == (64, 64)
    board.run_ms(60)
    after = board.telemetry()
    assert of_type(board.replies(n), sl.Ack) + of_type(board.replies(n), sl.NackReply) == []
    assert after.err_crc - before.err_crc == 4 and after.rx_ok == before.rx_ok
    assert not after.flags & Flag.ESTOP and after.mode == Mode.HOST


def test_reordered_and_repeated_frames_are_refused(board):
    start_driving(board, 0.0, 0.0)
    slow, fast, faster, fastest = (
        board.frame(Msg.WHEEL_COMMAND, sl.wheel_command(d, d)) for d in (0.25, 0.5, 0.75, 1.0)
    )
    n = len(board.received)
    board.write(slow)
    board.write(fast)
    assert board.motors() == (128, 128)
    board.write(slow)  # repeated
    board.write(fastest)
    board.write(faster)  # overtaken
    assert board.motors() == (255, 255)
    board.run_ms(1)
    seq = lambda wire: sl.FrameDecoder(board.key).feed(wire)[0].seq  # noqa: E731
    assert of_type(board.replies(n), sl.NackReply) == [
        sl.NackReply(seq(slow), Msg.WHEEL_COMMAND, Nack.SEQUENCE, 0),
        sl.NackReply(seq(faster), Msg.WHEEL_COMMAND, Nack.SEQUENCE, 0),
    ]


@pytest.mark.parametrize("feed", ["unknown type", "repeated heartbeat", "earlier connection"])
def test_only_fresh_frames_of_the_connection_feed_the_watchdog(board, feed):
    board.send(Msg.HELLO)
    earlier = board.frame(Msg.HEARTBEAT)
    start_driving(board)
    heartbeat = board.frame(Msg.HEARTBEAT)
    board.write(heartbeat)
    last_valid_ms = board.ms
    stale = {
        "unknown type": lambda: board.frame(0x42),  # CRC-valid, this connection, a fresh seq
        "repeated heartbeat": lambda: heartbeat,
        "earlier connection": lambda: earlier,
    }[feed]
    for _ in range(2):
        board.run_ms(100)
        board.write(stale())
    while board.motors() != (0, 0):
        board.run_ms(1)
    assert board.ms - last_valid_ms <= 251
    board.run_ms(50)
    assert board.telemetry().flags & Flag.WATCHDOG


def corruptions(wire: bytes, rng: random.Random) -> list[bytes]:
    """Broken versions of one frame: bit flips, truncations, garbage, oversize."""
    body = wire[:-1]
    out: list[bytes] = []
    while len(out) < 12:
        flipped = bytearray(body)
        flipped[rng.randrange(len(body))] ^= 1 << rng.randrange(8)
        if 0 not in flipped:  # a flip to 0x00 would be a delimiter, i.e. a truncation
            out.append(bytes(flipped) + b"\x00")
    out += [body[:cut] + b"\x00" for cut in (1, 3, len(body) // 2, len(body) - 1)]
    out.append(body[:4] + body[5:] + b"\x00")  # a byte lost in the middle
    out += [
        bytes(rng.randrange(1, 256) for _ in range(rng.randrange(1, 40))) + b"\x00"
        for _ in range(6)
    ]
    out.append(bytes(rng.randrange(1, 256) for _ in range(200)) + b"\x00")
    out.append(body * 5 + b"\x00")  # valid frames run together past 72 bytes without a delimiter
    return out


def test_corrupted_frames_are_rejected_counted_and_never_acted_on(board):
    start_driving(board, 0.0, 0.0, watchdog_s=5.0)
    board.run_ms(60)
    before = board.telemetry()
    bad = corruptions(board.frame(Msg.WHEEL_COMMAND, sl.wheel_command(1.0, 1.0)), random.Random(6))
    for wire in bad:
        board.write(wire)
        assert board.motors() == (0, 0)
    board.run_ms(60)
    after = board.telemetry()
    errors = lambda t: t.err_oversize + t.err_cobs + t.err_length + t.err_crc  # noqa: E731
    assert errors(after) - errors(before) == len(bad)
    assert after.rx_ok == before.rx_ok
    assert after.err_oversize - before.err_oversize == 2
    assert after.err_crc > before.err_crc and after.err_cobs > before.err_cobs
    board.send(Msg.WHEEL_COMMAND, sl.wheel_command(1.0, 1.0))  # the parser is back in step
    board.run_ms(3)  # in case a control step (2.5 ms) delayed it
    assert board.motors() == (255, 255)


def test_telemetry_reports_ir_encoders_and_odometry(board):
    distances = (0.15, 0.25, 0.35, 0.5, 0.7)
    for ch, d in enumerate(distances):
        board.set_adc(ch, distance_to_mv(d))
    board.encoder_counts(100, 100)
    board.run_ms(100)
    board.encoder_counts(50, -50)
    board.run_ms(100)
    board.run_ms(60)
    t = board.telemetry()
    assert all(abs(mm - d * 1000) <= 10 for mm, d in zip(t.ir_mm, distances, strict=True))
    assert (t.enc_right, t.enc_left) == (150, 50)
    metres_per_count = 2 * math.pi * 0.03 / (1000 / 3)
    assert math.isclose(t.x, 100 * metres_per_count, rel_tol=1e-3)
    assert math.isclose(t.theta, 100 * metres_per_count / 0.19, rel_tol=1e-3)


def test_lockstep_is_deterministic(harness, elf):
    from emulated import EmulatedBoard

    def session():
        with EmulatedBoard(harness, elf) as b:
            b.boot()
            start_driving(b, 0.3, 0.2)
            b.encoder_counts(7, 5)
            b.run_ms(120)
            b.send(Msg.HEARTBEAT)
            b.run_ms(60)
            return b.received

    assert session() == session()


def test_the_navigation_step_is_timed_inside_each_control_step(harness, elf):
    """The harness's call timer, which bench/bench_firmware.py reads: on board, one nav_step
    call per control step, each shorter than the D13 step around it."""
    from emulated import EmulatedBoard, function_address

    with EmulatedBoard(harness, elf) as board:
        board.watch(function_address(elf, "nav_step"))
        board.boot()
        board.send(sl.Msg.HELLO)
        board.send(sl.Msg.SET_GOAL, sl.set_goal(3.0, 1.0))
        board.send(sl.Msg.START, sl.start(sl.Mode.ONBOARD))
        for _ in range(6):
            board.send(sl.Msg.HEARTBEAT)
            board.run_ms(100)
        steps, step_last, _ = board.step_cycles()
        calls, call_last, _ = board.call_cycles()
    assert calls == steps >= 5  # the control steps of the session (50 ms periods)
    assert 0 < call_last < step_last
