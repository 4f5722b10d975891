"""Processor in the loop: the serial robot plugin, over pyserial on the harness pty, drives the
exact firmware ELF on the emulated ATmega2560, which drives the simulated robot (sim/pil.py).

The plant uses the simulator's default "deng" body, for which the default PID gains and the paper's
scenarios are tuned, and the serial robot is configured with the same constants (it sends wheel
radius, half track and encoder resolution to the board), so host, board and plant describe one
robot.  The Rover-5 preset, driven by the same gains, is unstable even in pure simulation.
"""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pytest
from fapf_plugins.robots import serial_link as sl
from fapf_plugins.robots import serial_robot
from fapf_plugins.robots.serial_robot import BoardRefused, BoardTimeout, SerialRobot
from pil import PilPlant

from fapf_core.build import make
from fapf_core.episode import LoopSettings, run_episode
from fapf_core.errors import ConfigError, FapfError
from fapf_core.interfaces import Command
from fapf_core.registry import get_registry
from fapf_core.scenario import load_scenario, parse_scenario
from fapf_core.study import load_frames, load_trajectories
from fapf_core.study.store import StudyStore
from fapf_core.study.trial import Trial
from fapf_core.study.worker import BatchTask, episode_tables

BODY = {"preset": "deng"}
SHORT = {
    "name": "pil-short",
    "description": "a short run past one obstacle, with a turn",
    "bounds": [-2.0, -3.0, 6.0, 3.0],
    "time_limit": 16.0,
    "start": {"pose": [0.0, 0.0, 0.0]},
    "goal": {"position": [4.0, 0.4]},
    "circles": [{"center": [2.0, 0.1], "radius": 0.3}],
}


@pytest.fixture()
def pil(harness, elf, tmp_path):
    """pil(scenario) -> (plant, robot): a fresh board behind a pty symlink and a serial robot."""
    made = []

    def build(scenario, **robot_params):
        plant = PilPlant(harness, elf, scenario, BODY, tmp_path / "ttyPIL")
        cls = get_registry().get("robot", "serial")
        params = {"port": str(plant.port), **BODY, **robot_params}
        robot = cls(params, lockstep=plant, truth_source=plant.truth)
        made.append((plant, robot))
        return plant, robot

    yield build
    for plant, robot in made:
        robot.close()
        plant.close()


def episode(scenario, robot, **settings):
    planner = make("planner", "mapf", {"knowledge": "map"})
    return run_episode(
        scenario, robot, planner, make("controller", "pid"), LoopSettings(**settings)
    )


def test_host_mode_episode_of_a_paper_scenario_reaches_the_goal(pil):
    scenario = load_scenario("gnron")
    simulated = episode(scenario, make("robot", "sim", BODY)).metrics
    plant, robot = pil(scenario)
    result = episode(scenario, robot)
    m = result.metrics
    assert m["reason"][0] == "goal"
    assert abs(m["time"][0] - simulated["time"][0]) < 1.0  # same robot, same loop, same outcome
    assert m["collisions"][0] == 0 and m["odometry_error"][0] < 0.05
    for key in ("v_ref", "theta_ref", "command", "odom", "ir"):
        assert np.all(np.isfinite(result.trajectory[key])), key
    steps = int(result.end_step[0])
    frames = robot.episode_log()
    commands = frames[frames.type == "WHEEL_COMMAND"]
    assert len(commands) == steps and robot.unconfirmed == 0 and robot.reconnects == 0
    first = json.loads(commands.fields.iloc[0])
    sent = np.clip(result.trajectory["command"][0, 0] / 1.87, -1, 1)  # u / tau_max of "deng"
    assert [first["right"], first["left"]] == pytest.approx(sent, abs=1e-12)
    last = sl.Telemetry(**json.loads(frames[frames.type == "TELEMETRY"].fields.iloc[-1]))
    assert last.mode == sl.Mode.HOST and last.rx_ok == len(frames[frames.direction == "tx"])
    assert (last.err_cobs, last.err_crc, last.err_rejected, last.tx_dropped) == (0, 0, 0, 0)


def test_same_episode_twice_gives_identical_trajectories_and_frames(pil):
    """The conformance promise "same seed, same episode", through the emulated board."""
    scenario = parse_scenario({**SHORT, "time_limit": 6.0}, "test")  # past the obstacle
    runs = []
    for _ in range(2):
        plant, robot = pil(scenario)
        runs.append((episode(scenario, robot), robot.episode_log()))
    (a, frames_a), (b, frames_b) = runs
    assert a.end_step[0] == b.end_step[0] == 120
    for key in ("pose", "odom", "command", "ir", "velocity"):
        assert np.array_equal(a.trajectory[key], b.trajectory[key]), key
    assert frames_a.equals(frames_b)


def test_a_physical_trial_stores_every_frame_in_the_study_tables(pil, tmp_path):
    """The study worker keeps the serial robot's frame log beside the trajectory, keyed by trial,
    so physical trials land in the same tables as simulated ones (joined on trial_id, step)."""
    scenario = parse_scenario({**SHORT, "time_limit": 3.0}, "test")
    plant, robot = pil(scenario)
    result = episode(scenario, robot, record=True)
    trial = Trial("pil-0", 0, "pil", "short", scenario, {}, {}, 0, {})
    task = BatchTask((trial,), {}, record=True, stride=1, timeout=None)
    traj, frames = episode_tables(result, (trial,), task)
    StudyStore(tmp_path).commit([{"trial_id": "pil-0", "status": "ok"}], traj, frames)
    stored = load_frames(tmp_path)
    assert len(stored) == len(robot.episode_log()) > 2 * int(result.end_step[0])
    assert set(stored.trial_id) == {"pil-0"}
    assert set(stored.type) >= {"HELLO", "START", "TELEMETRY", "WHEEL_COMMAND"}
    joined = stored[stored.type == "WHEEL_COMMAND"].merge(
        load_trajectories(tmp_path), on=["trial_id", "step"], validate="one_to_one"
    )
    sent = [json.loads(f)["right"] for f in joined.fields]
    assert sent == pytest.approx(np.clip(joined["u_right"] / 1.87, -1, 1), abs=1e-12)


def test_reconnects_after_the_link_drops_and_drives_on(pil):
    scenario = parse_scenario(SHORT, "test")
    plant, robot = pil(scenario)
    plant.drop_link_after(100)  # mid-course, while turning at about 0.3 m/s
    result = episode(scenario, robot)
    assert plant.boots == 2 and robot.reconnects == 1
    frames = robot.episode_log()
    boot = frames[(frames.type == "HELLO_REPLY") & (frames.step >= 0)].index[0]  # the new board
    dropped_at = frames.step[boot]
    after = frames[frames.index > boot]
    assert list(after[after.direction == "tx"].type[:7]) == [
        "HELLO",
        *["SET_PARAM"] * 4,
        "SET_POSE",
        "START",
    ]
    assert (after.type == "WHEEL_COMMAND").sum() > 100  # it drove on under control
    odom = result.trajectory["odom"][:, 0, :2]
    pose = json.loads(after[after.type == "SET_POSE"].fields.iloc[0])
    assert [pose["x"], pose["y"]] == pytest.approx(odom[dropped_at], abs=1e-6)  # picked up there
    goal = np.asarray(SHORT["goal"]["position"])
    end = int(result.end_step[0]) - 1
    assert np.linalg.norm(odom[end] - goal) < 0.15  # where its odometry puts the goal
    # The motion the board did not see while it rebooted is lost to odometry (documented).
    assert result.metrics["odometry_error"][0] < 0.5


def test_host_slower_than_the_watchdog_gets_a_new_session(pil):
    plant, robot = pil(parse_scenario(SHORT, "test"))
    robot.reset(parse_scenario(SHORT, "test"), 0.05)
    push = Command(np.array([[1.0, 1.0]]), "torque")
    robot.act(push)
    plant.stall(8)  # 0.4 s without a frame: the board stops the motors, mode IDLE
    robot.act(push)
    assert robot.restarts == 1
    robot.act(push)
    last = next(f["fields"] for f in reversed(robot.frames) if f["type"] == "TELEMETRY")
    assert last["mode"] == sl.Mode.HOST and last["pwm_right"] == round(255 / 1.87)
    assert [f["type"] for f in robot.frames if f["direction"] == "tx"].count("HELLO") == 2


def test_a_latched_emergency_stop_needs_clear_estop_in_a_new_episode(pil):
    scenario = parse_scenario(SHORT, "test")
    push = Command(np.array([[1.0, 1.0]]), "torque")
    for clear in (False, True):
        plant, robot = pil(scenario, clear_estop=clear)
        robot.reset(scenario, 0.05)
        robot.act(push)
        robot.link.send(sl.Msg.ESTOP)  # an operator's emergency stop
        with pytest.raises(BoardRefused, match="emergency stop latched"):
            robot.act(push)
        if not clear:
            with pytest.raises(BoardRefused, match="set robot.clear_estop = true"):
                robot.reset(scenario, 0.05)
            continue
        robot.reset(scenario, 0.05)
        robot.act(push)
        sent = [f["type"] for f in robot.frames if f["direction"] == "tx"]
        assert sent[:2] == ["HELLO", "CLEAR_ESTOP"]
        last = next(f["fields"] for f in reversed(robot.frames) if f["type"] == "TELEMETRY")
        assert last["mode"] == sl.Mode.HOST and not last["flags"] & sl.Flag.ESTOP


def test_a_connection_out_of_sequence_numbers_is_replaced_by_a_new_one(pil, monkeypatch):
    """Sequence numbers must increase within a connection (16 bits, about 54 minutes of
    frames); before they run out the host opens a new one and drives on."""
    monkeypatch.setattr(serial_robot, "MAX_SEQ", 40)
    scenario = parse_scenario(SHORT, "test")
    plant, robot = pil(scenario)
    robot.reset(scenario, 0.05)
    push = Command(np.array([[1.0, 1.0]]), "torque")
    for _ in range(80):
        robot.act(push)
    sent = [f for f in robot.frames if f["direction"] == "tx"]
    assert robot.restarts == 2 and [f["type"] for f in sent].count("HELLO") == 3
    assert max(f["seq"] for f in sent) < 40 and robot.unconfirmed == 0
    last = next(f["fields"] for f in reversed(robot.frames) if f["type"] == "TELEMETRY")
    assert last["mode"] == sl.Mode.HOST and last["pwm_right"] == round(255 / 1.87)
    assert (last["err_crc"], last["err_rejected"]) == (0, 0)


def test_onboard_mode_episode_of_a_paper_scenario_reaches_the_goal(pil):
    """The board runs FAPF-FC itself; the host only sends goal, parameters and heartbeats.

    The board's IR range is the GP2Y0A21's 0.8 m, so the avoidance range is set to it (with
    1.5 m the capped readings keep the risk above release_risk and avoidance never ends)."""
    scenario = load_scenario("gnron")
    tuned = {"avoid_range": 0.8}
    plant, robot = pil(scenario, mode="onboard", board_params=tuned)
    planner = make("planner", "fapf", tuned)  # runs here too, its reference is not sent
    result = run_episode(scenario, robot, planner, make("controller", "fuzzy"), LoopSettings())
    m = result.metrics
    assert m["reason"][0] == "goal" and m["collisions"][0] == 0
    frames = robot.episode_log()
    sent = frames[frames.direction == "tx"]
    assert "WHEEL_COMMAND" not in set(sent.type)
    assert (sent.type == "HEARTBEAT").sum() == int(result.end_step[0])
    fields = [json.loads(f) for f in sent[sent.type == "SET_PARAM"].fields]
    params = {f["name"]: f["value"] for f in fields}
    assert (params["tau_max_nm"], params["v_max_mps"], params["avoid_range"]) == (1.87, 0.5, 0.8)
    steps = frames[(frames.type == "TELEMETRY") & (frames.step >= 0)]
    telemetry = [sl.Telemetry(**json.loads(f)) for f in steps.fields]
    assert all(t.mode == sl.Mode.ONBOARD for t in telemetry)
    assert max(abs(t.pwm_right) + abs(t.pwm_left) for t in telemetry) > 100  # the board drove
    assert robot.restarts == 0 and robot.unconfirmed == 0
    assert (telemetry[-1].err_crc, telemetry[-1].err_rejected, telemetry[-1].tx_dropped) == (
        0,
        0,
        0,
    )


def test_a_silent_board_fails_with_port_last_frame_and_what_timed_out():
    master, slave = os.openpty()  # a real pty with nobody behind it
    port = os.ttyname(slave)
    robot = SerialRobot({"port": port, "reset_wait": 0.2, "timeout": 0.2, "hello_retries": 2})
    start = time.monotonic()
    try:
        with pytest.raises(BoardTimeout) as info:
            robot.reset(parse_scenario(SHORT, "test"), 0.05)
    finally:
        robot.close()
        os.close(master)
        os.close(slave)
    assert time.monotonic() - start < 3.0
    message = str(info.value)
    assert port in message and "no HELLO_REPLY within 0.2 s" in message
    assert "last frame received: none" in message and "2 HELLO attempts" in message
    assert isinstance(info.value, FapfError)
    assert [f["type"] for f in robot.frames] == ["HELLO", "HELLO", "STOP"]  # STOP: close()


def test_a_missing_port_fails_clearly():
    robot = SerialRobot({"port": "/dev/no-such-tty"})
    with pytest.raises(FapfError, match="cannot open '/dev/no-such-tty'"):
        robot.reset(parse_scenario(SHORT, "test"), 0.05)


def test_a_batch_of_two_is_refused():
    with pytest.raises(ConfigError, match="one physical robot runs one episode at a time"):
        make("robot", "serial", [{}, {}])


def test_unknown_board_parameter_is_refused():
    with pytest.raises(ConfigError, match="unknown board parameter 'gain'"):
        make("robot", "serial", {"board_params": {"gain": 1.0}})
