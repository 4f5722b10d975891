"""Trials per second for 1000 short trials: in-process vs process pool vs Dask LocalCluster.

Each trial is an episode of about 17 s (340 control periods) of the modified APF + PID on a small
scenario; the 1000 trials differ in seed and attractive gain, so they batch into rollouts of
`--max-batch` episodes.  Every executor runs the same tasks; the table they write is the same.
Run: .venv/bin/python bench/bench_study.py [--workers 2] [--max-batch 25]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from fapf_core.study import load_study_file, run_study

SCENARIO = """\
name = "bench"
bounds = [-1.0, -3.0, 9.0, 3.0]
time_limit = 20.0
[start]
pose = [0.0, 0.0, 0.0]
[goal]
position = [8.0, 0.0]
[[circles]]
center = [4.0, 0.5]
radius = 0.3
"""

STUDY = """\
[study]
name = "bench"
scenarios = ["bench.toml"]
replicates = 50
[executor]
max_batch = {max_batch}
[params]
robot.ir_noise_std = 0.02
[sweep.grid]
planner.zeta = {zetas}
[schemes.MAPF-PID]
planner = "mapf"
controller = "pid"
"""


def run(folder: Path, executor: str, workers: int, max_batch: int) -> tuple[float, int]:
    (folder / "bench.toml").write_text(SCENARIO)
    zetas = [round(1.0 + 0.05 * i, 2) for i in range(20)]  # 20 gains x 50 seeds = 1000
    (folder / "study.toml").write_text(STUDY.format(max_batch=max_batch, zetas=zetas))
    study = load_study_file(folder / "study.toml")
    start = time.perf_counter()
    summary = run_study(study, executor=executor, workers=workers, progress=False)
    return time.perf_counter() - start, summary.ran


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--max-batch", type=int, default=25)
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for executor in ("inprocess", "pool", "dask"):
            folder = Path(tmp) / executor
            folder.mkdir()
            seconds, trials = run(folder, executor, args.workers, args.max_batch)
            rows.append((executor, trials, seconds))
    base = rows[0][1] / rows[0][2]
    print(f"1000 trials of ~17 s episodes, rollouts of {args.max_batch}, {args.workers} workers\n")
    print("| executor | workers | trials | wall time (s) | trials/s | speed-up |")
    print("|---|---|---|---|---|---|")
    for executor, trials, seconds in rows:
        workers = 1 if executor == "inprocess" else args.workers
        rate = trials / seconds
        cells = (executor, workers, trials, f"{seconds:.2f}", f"{rate:.1f}", f"{rate / base:.2f}x")
        print("| " + " | ".join(map(str, cells)) + " |")


if __name__ == "__main__":
    main()
