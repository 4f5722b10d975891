"""Firmware benchmark on the emulated ATmega2560 (16 MHz): cycles per control step from simavr's
cycle counter, and flash/RAM headroom of the ELF. Prints Markdown.

Two figures per onboard scenario: the navigation step the issue sets the 32,000-cycle target for,
`nav_step` (modified APF + fuzzy avoidance + both FLCs + the wheel mix, timed by the harness from
its entry to its return), and the whole control period's work (the time pin D13 is high: reading
the encoders, odometry, the navigation step, the motors and the telemetry frame).

Scenarios: host mode (wheel commands); onboard mode (FAPF-FC) with obstacles close enough for the
avoidance layer to take over; onboard mode in APF mode, five obstacles within d0 but past the
avoidance inputs' Far (avoid_range 0.8 m) and repelling too weakly (eta 0.01) for the APF to be
stuck, so every step computes the force from all five rays, its heading and speed.

    .venv/bin/python bench/bench_firmware.py [--seconds 5]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

FIRMWARE = Path(__file__).resolve().parents[1] / "firmware"
sys.path.insert(0, str(FIRMWARE / "sim"))

from emulated import F_CPU, EmulatedBoard, distance_to_mv, function_address  # noqa: E402
from fapf_plugins.robots import serial_link as sl  # noqa: E402

FLASH, SRAM = 248 * 1024, 8 * 1024  # Mega 2560 without the 8 KB bootloader section


def build(out: Path) -> None:
    for target in ("elf", "sim"):
        subprocess.run(
            ["make", "-C", str(FIRMWARE), target, f"BUILD={out}"], check=True, capture_output=True
        )


def sizes(elf: Path) -> tuple[int, int]:
    text = subprocess.run(
        ["avr-size", "-A", str(elf)], capture_output=True, text=True, check=True
    ).stdout
    s = {
        f[0]: int(f[1])
        for f in (ln.split() for ln in text.splitlines())
        if len(f) == 3 and f[0].startswith(".")
    }
    return s[".text"] + s[".data"], s[".data"] + s[".bss"]


NEAR = (0.3, 0.5, 0.7, 0.2, 0.4)  # m, S1..S5
SCENARIOS: dict[str, tuple[sl.Mode, tuple[float, ...], dict[str, float]]] = {
    "host mode": (sl.Mode.HOST, NEAR, {}),
    "onboard mode, avoiding": (sl.Mode.ONBOARD, NEAR, {}),
    "onboard mode, APF": (sl.Mode.ONBOARD, (0.75,) * 5, {"avoid_range": 0.8, "eta": 0.01}),
}


Cycles = tuple[int, int, int]  # steps measured, cycles of the last one, worst


def control_steps(
    harness: Path,
    elf: Path,
    seconds: float,
    scenario: tuple[sl.Mode, tuple[float, ...], dict[str, float]],
) -> tuple[Cycles, Cycles]:
    """Drive with moving wheels and obstacles in view (host mode: wheel commands; onboard mode:
    FAPF-FC, heartbeats); return the D13 control steps and the nav_step calls."""
    mode, distances, params = scenario
    with EmulatedBoard(harness, elf) as board:
        board.watch(function_address(elf, "nav_step"))
        board.boot()
        for ch, d in enumerate(distances):
            board.set_adc(ch, distance_to_mv(d))
        board.send(sl.Msg.HELLO)
        for name, value in params.items():
            board.send(sl.Msg.SET_PARAM, sl.set_param(sl.PARAM_INDEX[name], value))
        board.send(sl.Msg.SET_GOAL, sl.set_goal(3.0, 1.0))
        board.send(sl.Msg.START, sl.start(mode))
        board.run_ms(100)  # past the first step (its FLC tables are built at START)
        count0, _, _ = board.step_cycles()
        calls0, _, _ = board.call_cycles()
        for _ in range(int(seconds * 10)):
            if mode == sl.Mode.HOST:
                board.send(sl.Msg.WHEEL_COMMAND, sl.wheel_command(0.6, 0.4))
            else:
                board.send(sl.Msg.HEARTBEAT)
            board.encoder_counts(15, 10)
            board.run_ms(100)
        count, last, worst = board.step_cycles()
        calls, call_last, call_worst = board.call_cycles()
        assert board.telemetry().mode == mode, "the board left the mode (watchdog?)"
    return (count - count0, last, worst), (calls - calls0, call_last, call_worst)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="emulated seconds to run")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        build(out)
        elf = out / "mega" / "fapf_mega.elf"
        flash, ram = sizes(elf)
        runs = {
            name: control_steps(out / "sim" / "harness", elf, args.seconds, scenario)
            for name, scenario in SCENARIOS.items()
        }
    period = 50 * F_CPU // 1000
    print("| firmware on the emulated ATmega2560 (16 MHz) | value |")
    print("|---|---|")
    for name, (steps, nav) in runs.items():
        rows = [("control period's work (D13 high)", steps)]
        if nav[0]:
            rows.insert(0, ("navigation step (nav_step; target <= 32,000)", nav))
        for label, (count, last, worst) in rows:
            print(f"| {name}, {label}: measured | {count} in {args.seconds:g} s emulated |")
            print(f"| {name}, {label}: cycles (last) | {last} |")
            print(
                f"| {name}, {label}: cycles (worst) | {worst} ({worst / F_CPU * 1e3:.2f} ms, "
                f"{100 * worst / period:.1f} % of the 50 ms period) |"
            )
    print(
        f"| flash | {flash} B of {FLASH} B ({100 * flash / FLASH:.1f} %), "
        f"headroom {FLASH - flash} B |"
    )
    print(
        f"| static RAM (.data + .bss) | {ram} B of {SRAM} B ({100 * ram / SRAM:.1f} %), "
        f"headroom {SRAM - ram} B for the stack |"
    )


if __name__ == "__main__":
    main()
