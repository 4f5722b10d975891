"""The serial robot's port: a serial device path, or a URL scheme from an allow-list (loop://).

pyserial's other URL handlers open files and sockets: `spy://loop://?file=PATH` truncated an
existing file when a study named it (issue 17).
"""

from __future__ import annotations

import os

import pytest

from fapf_core.build import make
from fapf_core.errors import ConfigError

STUDY = """
[study]
name = "probe"
scenarios = ["fig13a"]
out = "out"

[schemes.a]
planner = "apf"
controller = "pid"
robot = "serial"

[schemes.a.params]
robot.port = "{port}"
"""


@pytest.fixture()
def victim(tmp_path):
    path = tmp_path / "victim.txt"
    path.write_text("precious\n")
    return path


@pytest.mark.parametrize(
    "url",
    [
        "spy://loop://?file={victim}",
        "SPY://loop://?file={victim}",
        "socket://localhost:7777",
        "rfc2217://localhost:7777",
        "alt:///dev/ttyS0?class=PosixPollSerial",
        "hwgrep://.*",
    ],
)
def test_a_url_outside_the_allow_list_is_refused_naming_the_field(url, victim):
    with pytest.raises(ConfigError, match="port.*URL scheme .* refused: pyserial's URL handlers"):
        make("robot", "serial", {"port": url.format(victim=victim)})
    assert victim.read_text() == "precious\n"


def test_a_study_naming_a_spy_url_is_refused_before_anything_runs(cli, tmp_path, victim):
    study = tmp_path / "s.toml"
    study.write_text(STUDY.format(port=f"spy://loop://?file={victim}"))
    before = victim.stat()
    out = cli("study", "run", str(study), cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert "schemes.a.params.robot.port" in out.stderr and "'spy://' refused" in out.stderr
    assert "Traceback" not in out.stderr
    assert victim.read_text() == "precious\n" and victim.stat().st_mtime_ns == before.st_mtime_ns
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml", "victim.txt"]  # no out/


def test_a_regular_file_is_not_a_serial_device(victim):
    with pytest.raises(ConfigError, match="port.*is not a serial device"):
        make("robot", "serial", {"port": str(victim)})
    assert victim.read_text() == "precious\n"


def test_device_paths_and_loop_urls_are_accepted(tmp_path):
    master, slave = os.openpty()
    try:
        for port in (os.ttyname(slave), "/dev/ttyACM7", "loop://", "LOOP://?logging=debug"):
            assert make("robot", "serial", {"port": port}).cfg.port == port
    finally:
        os.close(master)
        os.close(slave)
