"""The BARN study (`studies/barn.toml`: 3 schemes x 150 environments x 5 and 9 IR rays = 900
trials) from scratch, timed; target <= 60 s on 2 cores.  Prints a Markdown table with the
outcome rates, so that a faster run can be checked to give the same study.  `--environments`
runs a part of it (e.g. 0-14: 90 trials) for a quick figure.

Needs the BARN data: FAPF_DATA=/path/to/data (holding barn/), e.g.
    FAPF_DATA=/work/shared/data .venv/bin/python bench/bench_barn.py [--workers 2]
        [--executor pool] [--environments 0-149]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from fapf_core.study import load_study_file, run_study
from fapf_core.study.store import load_study as load_table

STUDY = Path(__file__).resolve().parents[1] / "studies" / "barn.toml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--executor", default="pool")
    ap.add_argument("--environments", default="0-149", help="BARN environments, e.g. 0-14")
    args = ap.parse_args()
    if not os.environ.get("FAPF_DATA"):
        raise SystemExit("set FAPF_DATA to the folder that holds barn/ (see the docstring)")
    with tempfile.TemporaryDirectory() as out:
        file = Path(out) / "barn.toml"
        text = STUDY.read_text().replace('"barn:0-149"', f'"barn:{args.environments}"')
        file.write_text(text)
        study = load_study_file(file)
        start = time.perf_counter()
        summary = run_study(
            study,
            out=Path(out) / "results",
            executor=args.executor,
            workers=args.workers,
            progress=False,
        )
        wall = time.perf_counter() - start
        table = load_table(Path(out) / "results")
    print(
        f"studies/barn.toml (environments {args.environments}) from scratch, {args.executor} of "
        f"{args.workers} workers\n"
    )
    print("| measure | value |\n|---|---|")
    print(f"| trials run (failed) | {summary.ran} ({summary.failed}) |")
    print(f"| **wall time** (target <= 60 s) | **{wall:.1f} s** |")
    print(f"| trials / s | {summary.ran / wall:.1f} |")
    rates = table.groupby("scheme")["reason"].value_counts(normalize=True).unstack(fill_value=0)
    print("\n| scheme | " + " | ".join(rates.columns) + " |\n|---|" + "---:|" * len(rates.columns))
    for scheme, row in rates.iterrows():
        print(f"| {scheme} | " + " | ".join(f"{v:.3f}" for v in row) + " |")
    print(f"\nload average during the run: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
