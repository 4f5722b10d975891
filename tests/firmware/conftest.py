"""Builds the firmware pieces once per test session, into a temporary directory."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

FIRMWARE = Path(__file__).resolve().parents[2] / "firmware"
sys.path.insert(0, str(FIRMWARE / "sim"))  # emulated.py, the lockstep client of the harness


def make(build: Path, target: str) -> None:
    """Run one target of firmware/Makefile; fail the test with the compiler's output."""
    run = subprocess.run(
        ["make", "-C", str(FIRMWARE), target, f"BUILD={build}"], capture_output=True, text=True
    )
    if run.returncode != 0:
        pytest.fail(f"make {target} failed:\n{run.stdout[-3000:]}\n{run.stderr[-3000:]}")


@pytest.fixture(scope="session")
def build_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("firmware-build")


@pytest.fixture(scope="session")
def host_build(build_dir: Path) -> Path:
    make(build_dir, "host")
    return build_dir / "host"


@pytest.fixture(scope="session")
def elf(build_dir: Path) -> Path:
    make(build_dir, "elf")
    return build_dir / "mega" / "fapf_mega.elf"


@pytest.fixture(scope="session")
def harness(build_dir: Path) -> Path:
    make(build_dir, "sim")
    return build_dir / "sim" / "harness"


@pytest.fixture(scope="session")
def fw(host_build: Path):
    from fw_host import HostLib

    return HostLib(host_build / "libfapf.so")


@pytest.fixture()
def board(harness: Path, elf: Path):
    """A freshly booted emulated board, its boot announcement received."""
    from emulated import EmulatedBoard

    with EmulatedBoard(harness, elf) as b:
        b.boot()
        yield b
