"""fapf_core.jit: its scalar helpers agree with numpy; kernels are cached on disk, in the user's
cache folder where the installed package cannot be written, and the process that has to compile
them says so, once."""

import math
import os
import shutil
import subprocess
import sys

import numpy as np
from fapf_testing import ROOT

from fapf_core.jit import COMPILE_SECONDS, maximum, minimum

VALUES = [-math.inf, -2.5, -0.0, 0.0, 1e-300, 3.0, math.inf, math.nan]


def test_minimum_and_maximum_are_numpys_including_nan_and_infinities():
    for a in VALUES:
        for b in VALUES:
            np.testing.assert_equal(minimum(a, b), np.minimum(a, b), err_msg=f"{a}, {b}")
            np.testing.assert_equal(maximum(a, b), np.maximum(a, b), err_msg=f"{a}, {b}")


# A fresh process that compiles (or loads) one kernel of the package it imports.
PROGRAM = """
import sys
from fapf_core import jit
jit.announce_compiling(sys.stderr)
assert jit.wrap(4.0) == jit.wrap.py_func(4.0)
print(jit.__file__)
print(sum(jit.wrap.stats.cache_hits.values()))
"""


def test_a_read_only_install_caches_its_kernels_in_the_user_folder(tmp_path):
    """A copy of the package where no `__pycache__` folder can be made beside the modules (a
    file of that name stands in for a read-only folder, which root could still write): the
    first process compiles, says so on stderr and writes the cache to $XDG_CACHE_HOME/numba;
    the second loads it from there, silently."""
    package = tmp_path / "site" / "fapf_core"
    shutil.copytree(ROOT / "fapf_core", package, ignore=shutil.ignore_patterns("__pycache__"))
    (package / "__pycache__").write_text("")
    cache = tmp_path / "cache"
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site"), "XDG_CACHE_HOME": str(cache)}
    env.pop("NUMBA_CACHE_DIR", None)

    def run() -> tuple[list[str], str]:
        done = subprocess.run(
            [sys.executable, "-c", PROGRAM], env=env, cwd=tmp_path, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr
        return done.stdout.split(), done.stderr

    (imported, hits), said = run()
    assert imported == str(package / "jit.py") and hits == "0"
    assert said == f"fapf: compiling kernels (first run after install, about {COMPILE_SECONDS} s)\n"
    written = {p.suffix for p in (cache / "numba").rglob("jit.wrap-*")}
    assert written == {".nbi", ".nbc"} and (package / "__pycache__").is_file()
    (_, hits), said = run()
    assert hits == "1" and said == ""
