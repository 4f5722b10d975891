"""Time to expand 200 generated worlds of each family (`gen:<family>:0-199`), as a study does
when it loads; the best of three runs.  Prints a Markdown table.
Run: .venv/bin/python bench/bench_gen.py
"""

from __future__ import annotations

import time
from pathlib import Path

from fapf_plugins.scenarios.gen import FAMILIES

from fapf_core.study.sources import resolve_scenarios


def expand(family: str) -> float:
    """Seconds to resolve gen:<family>:0-199 into validated scenarios."""
    start = time.perf_counter()
    resolve_scenarios([f"gen:{family}:0-199"], {}, Path("."), "bench")
    return time.perf_counter() - start


def main() -> None:
    expand("trap")  # load the plugins first
    print("| family | 200 worlds (s) | per world (ms) |\n|---|---|---|")
    for family in FAMILIES:
        best = min(expand(family) for _ in range(3))
        print(f"| {family} | {best:.2f} | {1000 * best / 200:.1f} |")


if __name__ == "__main__":
    main()
