"""`fapf study run|status|report`: thin commands over the study library."""

from __future__ import annotations

import argparse
import faulthandler
import sys
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import ConfigError
from .expand import load_study
from .runner import make_executor, run_study
from .store import load_study as load_table
from .tuning import StageRun, TuningInterrupted

EXIT_INTERRUPTED = 130


def cmd_run(args: argparse.Namespace) -> int:
    """Validate the whole study, then run its tuning stages and its pending trials on one
    executor."""
    if args.out and Path(args.out).exists() and not Path(args.out).is_dir():
        raise ConfigError("--out", args.out, "is a file; give a folder for the study's results")
    checked = load_study(args.file, out=args.out, tuning="skip")  # every error before any run
    if sys.__stderr__ is not None:  # a plugin's segfault prints where it happened, not "-11"
        faulthandler.enable(sys.__stderr__)
    try:
        executor = make_executor(
            checked, args.executor, args.workers, args.scheduler, args.allow_scheduler_from_file
        )
        with executor as runner:
            run = StageRun(runner, progress=not args.quiet)
            study = load_study(args.file, out=args.out, tuning="run", run=run)
            summary = run_study(study, out=args.out, executor=runner, progress=not args.quiet)
    except TuningInterrupted as stop:
        kept = f"its best so far is in {stop.kept} (not used)" if stop.kept else "nothing kept"
        print(f"interrupted in the tuning stage of {stop.label}: {kept}; run again to tune again")
        return EXIT_INTERRUPTED
    print(
        f"{study.name}: {summary.total} trials, {summary.skipped} already done, "
        f"{summary.ran} run now ({summary.failed} failed) -> {summary.out}"
    )
    if summary.interrupted:
        print("interrupted: finished trials are stored; run the same command again to resume")
        return EXIT_INTERRUPTED
    return 0


def status_frame(study: Any, table: pd.DataFrame) -> pd.DataFrame:
    """done / failed / pending counts per scheme, for the trials of the current study file."""
    wanted = pd.DataFrame(
        {"trial_id": [t.trial_id for t in study.trials], "scheme": [t.scheme for t in study.trials]}
    )
    status = table.set_index("trial_id")["status"] if len(table) else pd.Series(dtype=object)
    wanted["state"] = wanted["trial_id"].map(status).astype(object).fillna("pending")
    counts = wanted.groupby(["scheme", "state"]).size().unstack(fill_value=0)
    for col in ("ok", "error", "timeout", "pending"):
        if col not in counts:
            counts[col] = 0
    counts = counts[["ok", "error", "timeout", "pending"]].rename(columns={"ok": "done"})
    counts.loc["total"] = counts.sum()
    return counts


def cmd_status(args: argparse.Namespace) -> int:
    study = load_study(args.file, out=args.out)
    out = study.out_dir(args.out)
    table = load_table(out) if out.exists() else pd.DataFrame()
    counts = status_frame(study, table)
    print(f"{study.name}: {out}")
    print(counts.to_string())
    ids = {t.trial_id for t in study.trials}
    stale = int((~table["trial_id"].isin(ids)).sum()) if len(table) else 0
    if stale:
        print(f"{stale} stored rows belong to no trial of the current study file (ignored)")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from .report import write_report

    study = load_study(args.file, out=args.out)
    path = write_report(study, out=args.out, rerun=not args.no_rerun)
    print(f"wrote {path}")
    return 0


def register(sub: Any) -> None:
    """Add the `study` command and its subcommands to the fapf parser."""
    parser = sub.add_parser("study", help="run, inspect and report studies (sweeps of trials)")
    commands = parser.add_subparsers(dest="study_command", required=True)

    p = commands.add_parser("run", help="run the pending trials of a study file")
    p.add_argument("file", help="study TOML file")
    p.add_argument("--executor", help="executor plugin: inprocess, pool (default), dask, threads")
    p.add_argument("--workers", type=int, help="worker count (default: all cores)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="existing Dask scheduler")
    p.add_argument(
        "--allow-scheduler-from-file",
        action="store_true",
        help="connect to the study file's [executor] scheduler (refused without this flag)",
    )
    p.add_argument("--out", help="output folder (default: [study] out, beside the file)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_run)

    p = commands.add_parser("status", help="done, failed and pending trials of a study")
    p.add_argument("file", help="study TOML file")
    p.add_argument("--out", help="output folder, if not the study's default")
    p.set_defaults(func=cmd_status)

    p = commands.add_parser("report", help="write the Markdown report with tables and figures")
    p.add_argument("file", help="study TOML file")
    p.add_argument("--out", help="output folder, if not the study's default")
    p.add_argument(
        "--no-rerun", action="store_true", help="draw paths only from stored trajectories"
    )
    p.set_defaults(func=cmd_report)
