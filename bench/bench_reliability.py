"""Reliability figures (issue 17), each a count: SIGKILL rounds of `fapf study run` and how the
resumed table compares with an uninterrupted one; pool workers outliving a killed runner;
malformed study and scenario files refused; frames with bit errors through the C and Python
parsers; the replay cases of the emulated board. Prints Markdown.

    .venv/bin/python bench/bench_reliability.py [--rounds 20] [--orphan-rounds 3] [--files 200]
        [--frames 100000] [--seed 0]
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import datetime
import io
import math
import os
import platform
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import tomllib
import traceback
from pathlib import Path
from typing import Any
from xml.etree import ElementTree

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import tomli_w
from fapf_plugins.robots import serial_link as sl

from fapf_core.cli import main as fapf_main
from fapf_core.scenario import scenario_path
from fapf_core.study import RUN_COLUMNS

ROOT = Path(__file__).resolve().parents[1]
FAPF = str(Path(sys.executable).with_name("fapf"))
Row = tuple[str, str, str]  # what was tried, how many, what came of it

# ---------------------------------------------------------------- SIGKILL rounds

SCENARIO = """\
name = "{name}"
bounds = [-1.0, -2.0, 4.0, 2.0]
time_limit = 8.0
[start]
pose = [0.0, 0.0, 0.0]
[goal]
position = [2.5, 0.0]
tolerance = 0.2
[[circles]]
center = [1.5, {y}]
radius = 0.2
"""

STUDY = """\
[study]
name = "mini"
scenarios = ["a.toml", "b.toml"]
seeds = [0, 1]
[output]
trajectories = true
trajectory_stride = 4
[executor]
max_batch = 1
[params]
robot.ir_noise_std = 0.02
[sweep.grid]
robot.payload_mass = [0.0, 50.0]
[schemes.APF-PID]
planner = "apf"
controller = "pid"
[schemes.FAPF-FC]
planner = "mapf"
controller = "fuzzy"
"""
TRIALS = 16  # 2 schemes x 2 scenarios x 2 payloads x 2 seeds
WORKERS = 2
ORPHAN_LIMIT = 30.0  # s a worker may outlive its runner before the script stops it


def write_study(folder: Path) -> Path:
    """The 16-trial study, one trial per task so that a kill can land between any two commits."""
    folder.mkdir(parents=True)
    for name, y in (("a", 0.6), ("b", -0.5)):
        (folder / f"{name}.toml").write_text(SCENARIO.format(name=name, y=y))
    (folder / "study.toml").write_text(STUDY)
    return folder / "study.toml"


def study_run(path: Path) -> list[str]:
    """The command that runs (or resumes) the study on the process pool."""
    options = ["--executor", "pool", "--workers", str(WORKERS), "--quiet"]
    return [FAPF, "study", "run", str(path), *options]


def start(path: Path) -> subprocess.Popen:
    """The study run started in a process group of its own, its output discarded."""
    out = subprocess.DEVNULL
    return subprocess.Popen(study_run(path), start_new_session=True, stdout=out, stderr=out)


def run_whole(path: Path) -> None:
    """Run (or resume) the study to its end."""
    done = subprocess.run(study_run(path), capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{path}: exit {done.returncode}\n{done.stderr[-2000:]}")


def parts(path: Path) -> list[Path]:
    """The committed part files of the study's trial table."""
    return sorted((path.parent / "results" / "mini" / "trials").glob("part-*.parquet"))


def commit_gap(path: Path) -> float:
    """The mean time between two commits of the finished study's trial parts."""
    times = [part.stat().st_mtime for part in parts(path)]
    return (max(times) - min(times)) / (len(times) - 1)


def committed(path: Path) -> pd.DataFrame:
    """Every committed trial row, duplicates kept (`fapf_core.load_study` drops them)."""
    tables = [pq.read_table(part).to_pandas() for part in parts(path)]
    return pd.concat(tables, ignore_index=True) if tables else pd.DataFrame({"trial_id": []})


def fingerprints(table: pd.DataFrame) -> set[tuple[str, int]]:
    """(trial id, hash of its row without the columns that say how and when it ran)."""
    kept = table.drop(columns=[c for c in RUN_COLUMNS if c in table])
    hashes = pd.util.hash_pandas_object(kept[sorted(kept.columns)], index=False)
    return set(zip(table["trial_id"], hashes.tolist(), strict=True))


def compare(table: pd.DataFrame, reference: pd.DataFrame) -> np.ndarray:
    """Trials lost, duplicated, and changed (or unknown) against the uninterrupted table."""
    lost = len(set(reference["trial_id"]) - set(table["trial_id"]))
    duplicated = len(table) - table["trial_id"].nunique()
    changed = {trial for trial, _ in fingerprints(table) - fingerprints(reference)}
    return np.array([lost, duplicated, len(changed)])


def kill_round(folder: Path, after: int, delay: float) -> tuple[int, pd.DataFrame, int]:
    """SIGKILL the study's whole process group `delay` s after its `after`-th commit, then
    resume it: the trials committed at the kill, the resumed rows and stray `.tmp-*` files."""
    path = write_study(folder)
    proc = start(path)
    while len(parts(path)) < after and proc.poll() is None:
        time.sleep(0.01)
    time.sleep(delay)
    with contextlib.suppress(ProcessLookupError):  # it may have finished
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = committed(path)["trial_id"].nunique()
    run_whole(path)
    return done, committed(path), len(list((folder / "results").rglob(".tmp-*")))


def sigkill_rows(tmp: Path, rounds: int, rng: np.random.Generator) -> list[Row]:
    """Kills after a random number of commits (0 to 15) and a random part of the mean time
    between two commits of an uninterrupted run."""
    reference_path = write_study(tmp / "reference")
    run_whole(reference_path)
    gap = commit_gap(reference_path)
    reference = committed(reference_path)
    done, totals, stray = [], np.zeros(3, int), 0
    for i in range(rounds):
        trials, table, tmp_files = kill_round(
            tmp / f"kill-{i}", int(rng.integers(TRIALS)), rng.uniform(0, gap)
        )
        done.append(trials)
        totals += compare(table, reference)
        stray += tmp_files
    midway = sum(0 < d < TRIALS for d in done)
    tried = f"{rounds} rounds ({midway} killed midway: 1–{TRIALS - 1} of {TRIALS} trials committed)"
    lost, duplicated, changed = totals
    result = (
        f"{lost} trials lost, {duplicated} duplicated, {changed} changed; {stray} `.tmp-*` left"
    )
    what = f"SIGKILL of `fapf study run` and its {WORKERS} pool workers, then a resume"
    return [(what, tried, result)]


# ---------------------------------------------------------------- orphaned workers


def children(pid: int) -> list[int]:
    """The processes whose parent is `pid`, from /proc."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError):
            if int(stat.read_text().rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(stat.parent.name))
    return found


def running(pid: int) -> bool:
    """Alive and not a zombie (an exited orphan that its new parent has not reaped)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def orphan_round(folder: Path, delay: float) -> float | None:
    """SIGKILL the runner alone `delay` s after its pool started; how long its workers outlived
    it (None when the study ended first)."""
    proc = start(write_study(folder))
    deadline = time.monotonic() + 120
    while len(children(proc.pid)) < WORKERS and proc.poll() is None:
        if time.monotonic() > deadline:
            raise RuntimeError(f"{folder}: the pool did not start")
        time.sleep(0.05)
    time.sleep(delay)
    workers = children(proc.pid)
    if proc.poll() is not None or not workers:
        return None
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    killed = time.monotonic()
    while any(map(running, workers)) and time.monotonic() - killed < ORPHAN_LIMIT:
        time.sleep(0.05)
    outlived = time.monotonic() - killed
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)  # the workers, if they did not exit on their own
    return outlived


def orphan_rows(tmp: Path, rounds: int, rng: np.random.Generator) -> list[Row]:
    """Kills of the runner alone, within 2 s of its pool's start."""
    outlived = [orphan_round(tmp / f"orphan-{i}", rng.uniform(0, 2)) for i in range(rounds)]
    measured = [s for s in outlived if s is not None]
    late = sum(s > 5 for s in measured)
    ended = rounds - len(measured)
    tried = f"{len(measured)} rounds" + (f" ({ended} more ended before the kill)" if ended else "")
    worst = f"{max(measured):.1f} s" if measured else "-"
    result = f"workers outlived it by {worst} at most; {late} by more than 5 s"
    return [("SIGKILL of the runner alone (its workers orphaned)", tried, result)]


# ---------------------------------------------------------------- malformed inputs

BAD_NUMBERS = [math.nan, math.inf, -math.inf, "x", {"a": 1}, [[1.0]], True]
BAD_TEXTS = [1, 2.5, {"a": 1}, [["a"]], True]
BAD_BOOLS = ["yes", 2, 0.5, {"a": 1}]


def places(data: Any) -> list[tuple[Any, Any]]:
    """Where a mutation can go: (table, None) for an unknown key, (container, key) for a value."""
    if isinstance(data, dict):
        found, items = [(data, None)], list(data.items())
    else:
        found, items = [], list(enumerate(data))
    for key, value in items:
        found += places(value) if isinstance(value, dict | list) else [(data, key)]
    return found


def bad_values(value: Any) -> list[Any]:
    """Values that no field taking one like `value` accepts."""
    if isinstance(value, bool):
        return BAD_BOOLS
    return BAD_TEXTS if isinstance(value, str) else BAD_NUMBERS


def mutated(valid: dict, rng: np.random.Generator) -> dict:
    """The file with an unknown key added to a table or one value replaced by a bad one."""
    data = copy.deepcopy(valid)
    spots = places(data)
    container, key = spots[rng.integers(len(spots))]
    if key is None:
        container["zzz_unknown"] = 1
    else:
        bad = bad_values(container[key])
        container[key] = bad[rng.integers(len(bad))]
    return data


def remove(path: Path) -> None:
    """Delete a file or a folder if it is there."""
    if path.is_dir():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


def refused(argv: list[str], path: Path, written: Path) -> tuple[bool, float]:
    """Run the command in-process: refused as the contract says (exit 2, the file named, no
    traceback, nothing written)? And its wall time."""
    err = io.StringIO()
    began = time.perf_counter()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = fapf_main(argv)
        except Exception:  # counted: the contract says no traceback
            err.write(traceback.format_exc())
            code = 1
    seconds = time.perf_counter() - began
    text = err.getvalue()
    named = f"{path}: " in text and "Traceback" not in text
    return code == 2 and named and not written.exists(), seconds


def refusals(
    valid: Path, argv: list[str], written: Path, count: int, rng: np.random.Generator
) -> tuple[int, float]:
    """Mutate `valid` `count` times into broken.toml beside it (which argv names) and run argv
    on each: how many were refused by contract, and the slowest."""
    data = tomllib.loads(valid.read_text())
    broken = valid.with_name("broken.toml")
    good, slowest = 0, 0.0
    for _ in range(count):
        broken.write_text(tomli_w.dumps(mutated(data, rng)))
        ok, seconds = refused([*argv, str(broken)], broken, written)
        good, slowest = good + ok, max(slowest, seconds)
        remove(written)  # in case the file was accepted
    return good, slowest


def malformed_rows(tmp: Path, count: int, rng: np.random.Generator) -> list[Row]:
    """Study files run with `fapf study run`, scenario files with `fapf run --trajectory`."""
    study = write_study(tmp / "malformed-study")
    scenario = tmp / "malformed-scenario" / "valid.toml"
    scenario.parent.mkdir()
    scenario.write_text(scenario_path("static_moving").read_text())
    out = scenario.with_name("out.parquet")
    with contextlib.redirect_stdout(io.StringIO()):
        fapf_main(["plugins", "--brief"])  # load the plugins outside the timed calls
    rows = []
    for kind, (valid, argv, written) in {
        "study": (study, ["study", "run"], study.with_name("results")),
        "scenario": (scenario, ["run", "--trajectory", str(out)], out),
    }.items():
        good, slowest = refusals(valid, argv, written, count, rng)
        result = f"{good} refused (exit 2, file named, no traceback, nothing written); "
        rows.append((f"malformed {kind} files", str(count), result + f"slowest {slowest:.2f} s"))
    return rows


# ---------------------------------------------------------------- frames fuzzed

FIRMWARE = ROOT / "firmware"
COUNTS = ("ok", "oversize", "cobs", "length", "crc")
Parsed = tuple[list[sl.Frame], dict[str, int]]


def build(out: Path, *targets: str) -> str | None:
    """Make firmware targets into `out`; None, or the last line of the error."""
    args = ["make", "-C", str(FIRMWARE), *targets, f"BUILD={out}"]
    try:
        done = subprocess.run(args, capture_output=True, text=True)
    except OSError as exc:
        return str(exc)
    return None if done.returncode == 0 else (done.stderr.strip().splitlines() or ["?"])[-1]


def random_frame(rng: np.random.Generator) -> tuple[int, sl.Frame]:
    """A connection key and a random frame of that connection."""
    payload = rng.bytes(int(rng.integers(sl.MAX_PAYLOAD + 1)))
    frame = sl.Frame(int(rng.integers(256)), int(rng.integers(0x10000)), payload)
    return int(rng.integers(0x10000)), frame


def flip_bits(wire: bytes, errors: int, rng: np.random.Generator) -> bytes:
    """The frame with `errors` distinct bits flipped before its final delimiter."""
    body = bytearray(wire[:-1])
    for bit in rng.choice(8 * len(body), errors, replace=False):  # none: the frame intact
        body[bit // 8] ^= 1 << (bit % 8)
    return bytes(body) + b"\0"


def c_parser(driver: Path, records: list[tuple[int, bytes]]) -> tuple[list[Parsed], int]:
    """Each record through firmware/host/fuzz_frames (a fresh parser per record, one long-lived
    board behind them): the frames and counts per record, and the driver's exit status."""
    data = b"".join(struct.pack("<HH", key, len(wire)) + wire for key, wire in records)
    env = {"ASAN_OPTIONS": "detect_leaks=0:abort_on_error=1"}
    done = subprocess.run([str(driver)], input=data, capture_output=True, env=env)
    parsed: list[Parsed] = []
    frames: list[sl.Frame] = []
    for line in done.stdout.decode().splitlines():
        kind, *f = line.split()
        if kind == "F":
            payload = bytes.fromhex(f[3] if len(f) > 3 else "")
            frames.append(sl.Frame(int(f[1]), int(f[2]), payload, int(f[0])))
        else:
            parsed.append((frames, dict(zip(COUNTS, map(int, f), strict=True))))
            frames = []
    missing = len(records) - len(parsed)  # not answered: the driver crashed
    return parsed + [([], {})] * missing, done.returncode


def python_parser(key: int, wire: bytes) -> Parsed:
    """The frames and counters of a fresh Python decoder fed one record."""
    decoder = sl.FrameDecoder(key)
    return decoder.feed(wire), decoder.counts


def fuzz(driver: Path, count: int, rng: np.random.Generator) -> dict[str, int]:
    """`count` random frames with 1-3 bit errors, then `count // 10` intact ones (the control),
    through both parsers: frames accepted, records on which the parsers agree, driver status."""
    errors = [int(e) for e in rng.integers(1, 4, count)] + [0] * (count // 10)
    sent = [random_frame(rng) for _ in errors]
    records = [
        (key, flip_bits(sl.encode_frame(frame, key), e, rng))
        for (key, frame), e in zip(sent, errors, strict=True)
    ]
    parsed, status = c_parser(driver, records)
    python = [python_parser(key, wire) for key, wire in records]
    cases = list(zip(errors, sent, parsed, python, strict=True))
    return {
        "c": sum(len(c[0]) for e, _, c, _ in cases if e),
        "python": sum(len(py[0]) for e, _, _, py in cases if e),
        "intact": sum(c[0] == [frame] for e, (_, frame), c, _ in cases if not e),
        "agree": sum(c == py for _, _, c, py in cases),
        "status": status,
        **{f"{e} bits": errors.count(e) for e in (1, 2, 3)},
    }


def frame_rows(tmp: Path, count: int, rng: np.random.Generator) -> list[Row]:
    """The fuzz driver built with `make host` (gcc, ASan + UBSan) into `tmp`."""
    what = "frames with 1–3 bit errors: C parser (ASan + UBSan, a board behind it), Python's"
    if error := build(tmp / "fw", "host"):
        return [(what, "0", f"skipped: `make host` failed ({error})")]
    n = fuzz(tmp / "fw" / "host" / "fuzz_frames", count, rng)
    by = " / ".join(f"{n[f'{e} bits']:,}" for e in (1, 2, 3))
    total = count + count // 10
    return [
        (
            what,
            f"{count:,} ({by} with 1 / 2 / 3)",
            f"{n['c']} accepted by C, {n['python']} by Python",
        ),
        ("the same, intact (control)", f"{count // 10:,}", f"{n['intact']:,} accepted by C"),
        (
            "C and Python agree (frames, counters)",
            f"{total:,}",
            f"{n['agree']:,}; exit {n['status']}",
        ),
    ]


# ---------------------------------------------------------------- replay cases

REPLAY = (
    "nothing_but_hello or replayed or earlier_connection or reordered or only_fresh"
    " or emergency_stop_latches"
)


def replay_rows(tmp: Path) -> tuple[list[Row], str]:
    """The connection tests of tests/firmware/test_emulated_board.py, run with pytest; the
    table's row and the names of the cases that passed."""
    what = "replay cases on the emulated ATmega2560 (`tests/firmware/test_emulated_board.py`)"
    if not shutil.which("avr-gcc") or not Path("/usr/include/simavr").is_dir():
        return [(what, "0", "skipped: the AVR toolchain (avr-gcc, simavr) is missing")], ""
    report = tmp / "replay.xml"
    test = ROOT / "tests" / "firmware" / "test_emulated_board.py"
    args = [sys.executable, "-m", "pytest", str(test), "-q", "-p", "no:cacheprovider", "-k", REPLAY]
    done = subprocess.run([*args, f"--junitxml={report}"], capture_output=True, text=True)
    if not report.exists():
        return [(what, "0", f"pytest did not run: {done.stdout.strip()[-200:]}")], ""
    cases = list(ElementTree.parse(report).getroot().iter("testcase"))
    passed = [str(c.get("name")).removeprefix("test_") for c in cases if not len(c)]  # no failure
    return [(what, str(len(cases)), f"{len(passed)} passed")], "; ".join(passed)


# ---------------------------------------------------------------- the report


def machine() -> str:
    """The date, the machine and its load when the script started."""
    load = os.getloadavg()[0]
    return (
        f"{datetime.date.today()}, {platform.system()} {platform.machine()}, "
        f"{os.cpu_count()} cores, load average {load:.1f} at the start, "
        f"Python {platform.python_version()}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=20, help="SIGKILL rounds of the group")
    parser.add_argument("--orphan-rounds", type=int, default=3, help="of the runner alone")
    parser.add_argument("--files", type=int, default=200, help="malformed files of each kind")
    parser.add_argument("--frames", type=int, default=100_000, help="frames with bit errors")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    began, header = time.perf_counter(), machine()
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        rows = [
            *sigkill_rows(tmp, args.rounds, rng),
            *orphan_rows(tmp, args.orphan_rounds, rng),
            *malformed_rows(tmp, args.files, rng),
            *frame_rows(tmp, args.frames, rng),
        ]
        replay, cases = replay_rows(tmp)
    print(f"Reliability ({header}; seed {args.seed})\n")
    print("| check | tried | result |")
    print("|---|---|---|")
    for row in rows + replay:
        print("| " + " | ".join(row) + " |")
    if cases:
        print(f"\nReplay cases passed: {cases}.")
    print(f"\n{time.perf_counter() - began:.0f} s in all")


if __name__ == "__main__":
    main()
