"""The whole paper reproduction, tuning included: `studies/paper_tuned.toml` from scratch.

Runs what `fapf study run studies/paper_tuned.toml` runs, into a temporary output folder: the
three tuning stages (PSO on APF-PID's gains, FAPF-PID's PIDs, FAPF-FC's fuzzy controllers), then
the 360 trials, on one process pool.  Prints a Markdown table of each stage's time (from its
tuned file's provenance), the trials' time and the total; target <= 2 minutes on 2 cores.
Then the same 360 trials with the shipped parameters (`studies/paper.toml`) for comparison.

    .venv/bin/python bench/bench_paper.py [--workers 2] [--executor pool]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from fapf_core.study.expand import Study, load_study
from fapf_core.study.runner import make_executor, run_study
from fapf_core.study.tuning import StageRun, tuned_file
from fapf_core.tomlio import read_toml

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def run(file: Path, out: Path, executor: str, workers: int) -> tuple[float, float, Study]:
    """(seconds tuning, seconds running the trials, the study) of a study run from scratch;
    every trial must succeed in running (reaching the goal or not)."""
    checked = load_study(file, out=out, tuning="skip")
    with make_executor(checked, executor, workers, None) as runner:
        start = time.perf_counter()
        study = load_study(file, out=out, tuning="run", run=StageRun(runner))
        tuned = time.perf_counter()
        summary = run_study(study, out=out, executor=runner, progress=False)
        done = time.perf_counter()
    assert summary.ran == len(study.trials) and not summary.failed, summary
    return tuned - start, done - tuned, study


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--executor", default="pool")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        file = STUDIES / "paper_tuned.toml"
        tuning, trials, study = run(file, Path(tmp) / "tuned", args.executor, args.workers)
        stages = {
            label: read_toml(tuned_file(study, label, Path(tmp) / "tuned"))["provenance"]
            for label in study.spec.schemes
        }
        _, shipped, _ = run(STUDIES / "paper.toml", Path(tmp) / "shipped", args.executor, 2)
    print(f"studies/paper_tuned.toml from scratch, {args.executor} of {args.workers} workers\n")
    print("| part | episodes | wall time |\n|---|---:|---:|")
    for label, provenance in stages.items():
        budget = provenance["budget"]
        print(f"| tuning stage {label} | {budget['episodes']:,} | {budget['elapsed_s']:.1f} s |")
    print(f"| all tuning stages (with loading the study) | | {tuning:.1f} s |")
    print(f"| the 360 trials | 360 | {trials:.1f} s |")
    print(f"| **total** (target <= 120 s) | | **{tuning + trials:.1f} s** |")
    print(f"\nthe 360 trials of studies/paper.toml (shipped parameters): {shipped:.1f} s")
    print(f"load average during the run: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
