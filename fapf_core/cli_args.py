"""Argument types and output-path checks of the command line: a bad value is refused by name
before anything runs, and nothing is written."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from .errors import ConfigError
from .limits import MAX_BATCH, MAX_SEED, MIN_DT

#: what each output option can write, by file extension
OUTPUTS = {
    "plot": (".png", ".pdf", ".svg"),
    "animate": (".gif", ".mp4"),
    "trajectory": (".parquet",),
    "frames": (".parquet",),
    "metrics": (".csv", ".parquet"),
}


def _integer(text: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number ({what})") from None


def seed(text: str) -> int:
    """An episode seed: 0 .. 2^63 - 1."""
    value = _integer(text, "a seed")
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"{text} is not a seed in [0, 2^63 - 1]")
    return value


def batch(text: str) -> int:
    """An episode count: 1 .. MAX_BATCH."""
    value = _integer(text, "a number of episodes")
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text}: run at least 1 episode")
    if value > MAX_BATCH:
        raise argparse.ArgumentTypeError(f"{text}: at most {MAX_BATCH} episodes in one batch")
    return value


def period(text: str) -> float:
    """A control period in seconds: finite, at least MIN_DT."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text}: the control period must be a finite number")
    if value < MIN_DT:
        raise argparse.ArgumentTypeError(f"{text}: the control period is at least {MIN_DT:g} s")
    return value


def check_outputs(options: dict[str, str | None]) -> None:
    """Refuse output paths that cannot be written: unknown extension, missing folder, a folder,
    or two options writing one file; before the episode runs, so nothing is half-written."""
    seen: dict[Path, str] = {}
    for option, value in options.items():
        if value is None:
            continue
        path, flag = Path(value), f"--{option}"
        allowed = OUTPUTS[option]
        if path.suffix.lower() not in allowed:
            raise ConfigError(flag, value, f"unknown file type; write {', '.join(allowed)}")
        if path.is_dir():
            raise ConfigError(flag, value, "is a folder; give a file name")
        if not path.parent.is_dir():
            raise ConfigError(flag, value, f"folder {path.parent} does not exist")
        if path.resolve() in seen:
            raise ConfigError(flag, value, f"also written by {seen[path.resolve()]}")
        seen[path.resolve()] = flag
