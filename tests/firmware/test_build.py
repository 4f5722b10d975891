"""The AVR build: the exact ELF the emulator runs fits the ATmega2560 with headroom."""

from __future__ import annotations

import subprocess

FLASH = 256 * 1024 - 8 * 1024  # minus the Mega's 8 KB bootloader section
SRAM = 8 * 1024


def sizes(elf) -> dict[str, int]:
    out = subprocess.run(["avr-size", "-A", str(elf)], capture_output=True, text=True, check=True)
    rows = (line.split() for line in out.stdout.splitlines())
    return {f[0]: int(f[1]) for f in rows if len(f) == 3 and f[0].startswith(".")}


def test_elf_fits_with_headroom(elf):
    s = sizes(elf)
    flash, ram = s[".text"] + s[".data"], s[".data"] + s[".bss"]
    assert flash < FLASH // 4
    assert ram < SRAM // 2  # the rest is stack; 1.5 KB of it are the two FLCs' tables
