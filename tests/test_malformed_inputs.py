"""Malformed study and scenario files, generated: each is refused with exit 2, a message that
names the file and a key, no traceback and nothing written, and no hang (HANG_GUARD is a guard
against loops that never end, not a speed figure: the refusals take milliseconds)."""

from __future__ import annotations

import copy
import math
import time
import tomllib
from typing import Any

import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_study import write_study

from fapf_core.cli import main
from fapf_core.errors import ConfigError
from fapf_core.scenario import load_scenario, scenario_path

#: values that no field of a study or scenario file accepts in place of a number, a text or a
#: boolean (a table or a list where a number goes, NaN and inf, text where a number goes...)
BAD_NUMBERS = [math.nan, math.inf, -math.inf, "x", {"a": 1}, [[1.0]], True]
BAD_TEXTS = [1, 2.5, {"a": 1}, [["a"]], True]
BAD_BOOLS = ["yes", 2, 0.5, {"a": 1}]
HANG_GUARD = 10.0  # s


def _leaves(data: Any, path: tuple = ()) -> list[tuple]:
    """Paths to every table (for an unknown key) and every scalar (to replace)."""
    found: list[tuple] = []
    if isinstance(data, dict):
        found.append(path)
        for key, value in data.items():
            found.extend(_leaves(value, (*path, key)))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            found.extend(_leaves(value, (*path, i)))
    else:
        found.append(path)
    return found


def _get(data: Any, path: tuple) -> Any:
    for part in path:
        data = data[part]
    return data


def _mutated(data: dict, draw: Any) -> dict:
    out = copy.deepcopy(data)
    path = draw(st.sampled_from(_leaves(out)))
    target = _get(out, path)
    if isinstance(target, dict):
        target["zzz_unknown"] = 1
        return out
    if isinstance(target, bool):
        bad = BAD_BOOLS
    elif isinstance(target, (int, float)):
        bad = BAD_NUMBERS
    else:
        bad = BAD_TEXTS
    _get(out, path[:-1])[path[-1]] = draw(st.sampled_from(bad))
    return out


@st.composite
def broken(draw: Any, valid: dict) -> dict:
    return _mutated(valid, draw)


FAST = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def test_malformed_study_files_are_refused_by_name(tmp_path_factory):
    folder = tmp_path_factory.mktemp("study")
    valid = tomllib.loads(write_study(folder).read_text())
    _run(["plugins", "--brief"])  # load the plugins once, outside the guarded calls

    @FAST
    @given(broken(valid))
    def check(data: dict) -> None:
        path = folder / "broken.toml"
        path.write_text(tomli_w.dumps(data))
        start = time.perf_counter()
        code, err = _run(["study", "run", str(path)])
        assert code == 2, (err, data)
        assert f"{path}: " in err and "Traceback" not in err, err
        assert time.perf_counter() - start < HANG_GUARD
        assert not (folder / "results").exists()

    check()


def test_malformed_scenario_files_are_refused_by_name(tmp_path_factory):
    folder = tmp_path_factory.mktemp("scenario")
    valid = tomllib.loads(scenario_path("static_moving").read_text())

    @FAST
    @given(broken(valid))
    def check(data: dict) -> None:
        path = folder / "broken.toml"
        path.write_text(tomli_w.dumps(data))
        start = time.perf_counter()
        try:
            load_scenario(path)
        except ConfigError as exc:
            assert exc.source == str(path)
            assert exc.field or "lies" in exc.reason, exc
        else:
            raise AssertionError(f"accepted: {data}")
        assert time.perf_counter() - start < HANG_GUARD

    check()


def _run(argv: list[str]) -> tuple[int, str]:
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(argv)
    return code, err.getvalue()
