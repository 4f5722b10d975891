"""Study storage: immutable Parquet part files, each written to a temp name and renamed.

Layout of a study's output folder::

    trials/part-<hash>.parquet        one row per trial (the table `load_study` returns)
    trajectories/part-<hash>.parquet  long format keyed by trial_id (when recorded)
    frames/part-<hash>.parquet        the robot's log keyed by trial_id and step (serial frames
                                      of a physical trial: time, direction, type, seq, fields)

A part is complete or absent: it is written under a hidden temporary name, flushed to disk
and renamed (atomic on POSIX), so a SIGKILL leaves at most a stray ``.tmp-<pid>-*`` file,
which readers ignore and the next run removes once that process is gone.  While a task runs,
``.running-<pid>.json`` names its trials: if the process dies with it (a plugin's crash or
os._exit in the runner itself), the next run says which trials were running.  Trajectory and
frame parts are committed before the trial part that refers to them, so every trial row found
has its trajectories and frames.  A trial counts as done once its row exists.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import uuid
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

#: leading columns in this order; all other columns follow alphabetically
LEADING = ("trial_id", "trial_index", "study", "scheme", "scenario", "seed", "status")
#: columns that depend on how and when a trial ran, not on what it computed
RUN_COLUMNS = ("wall_time", "batch_size", "worker", "finished_at")


def _parts(folder: Path) -> list[Path]:
    return sorted(folder.glob("part-*.parquet")) if folder.is_dir() else []


def rows_table(rows: list[dict]) -> pa.Table:
    """Rows (dicts, possibly with different keys) as one Arrow table; absent values are null."""
    keys = list(dict.fromkeys(k for row in rows for k in row))
    return pa.Table.from_pydict({k: [row.get(k) for row in rows] for k in keys})


def write_part(folder: Path, frame: pd.DataFrame | pa.Table, key: str) -> Path:
    """Write `frame` atomically as folder/part-<hash of key>.parquet."""
    folder.mkdir(parents=True, exist_ok=True)
    name = f"part-{hashlib.sha256(key.encode()).hexdigest()[:20]}.parquet"
    tmp = folder / f".tmp-{os.getpid()}-{uuid.uuid4().hex}.parquet"
    table = (
        frame if isinstance(frame, pa.Table) else pa.Table.from_pandas(frame, preserve_index=False)
    )
    with open(tmp, "wb") as fh:
        pq.write_table(table, fh, compression="zstd")
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, folder / name)
    dir_fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)
    return folder / name


class StudyStore:
    """The output folder of one study."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.trials_dir = self.root / "trials"
        self.traj_dir = self.root / "trajectories"
        self.frames_dir = self.root / "frames"

    def clear_stale(self) -> dict[str, str]:
        """Remove what dead processes left (temporary parts, running marks); the trials that
        were running when one died (trial id -> scheme / scenario / seed)."""
        died: dict[str, str] = {}
        for folder in (self.trials_dir, self.traj_dir, self.frames_dir):
            for tmp in folder.glob(".tmp-*") if folder.is_dir() else []:
                if not _alive(_pid_of(tmp.name)):
                    tmp.unlink(missing_ok=True)
        for mark in self.root.glob(".running-*.json") if self.root.is_dir() else []:
            if not _alive(_pid_of(mark.name)):
                with contextlib.suppress(ValueError):  # a mark cut short by the kill
                    died.update(json.loads(mark.read_text()))
                mark.unlink(missing_ok=True)
        return died

    def done_ids(self) -> set[str]:
        """Ids of every trial with a committed row."""
        ids: set[str] = set()
        for part in _parts(self.trials_dir):
            ids.update(pq.read_table(part, columns=["trial_id"]).column(0).to_pylist())
        return ids

    def commit(
        self,
        rows: list[dict],
        trajectories: pd.DataFrame | None,
        frames: pd.DataFrame | None = None,
    ) -> None:
        """Store one finished batch: trajectories and frames first, then the rows that mark it
        done."""
        key = ",".join(sorted(row["trial_id"] for row in rows))
        for folder, table in ((self.traj_dir, trajectories), (self.frames_dir, frames)):
            if table is not None and len(table):
                write_part(folder, table, key)
        write_part(self.trials_dir, rows_table(rows), key)


def _pid_of(name: str) -> int:
    """The process id in a name such as .tmp-<pid>-<uuid>.parquet (0 if none)."""
    field = name.split("-")[1].split(".")[0] if "-" in name else ""
    return int(field) if field.isdigit() else 0


def _alive(pid: int) -> bool:
    """Whether process `pid` exists (0: an old unnamed file, gone)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    stat = Path(f"/proc/{pid}/stat")  # a killed worker may linger as a zombie: it is gone
    with contextlib.suppress(OSError, IndexError):
        return stat.read_text().rsplit(")", 1)[1].split()[0] != "Z"
    return True


@dataclass(frozen=True)
class Breadcrumb:
    """run_batch that marks its trials as running in the output folder while it runs."""

    root: Path

    def __call__(self, task: Any) -> Any:
        from .worker import run_batch

        mark = self.root / f".running-{os.getpid()}.json"
        trials = {
            t.trial_id: f"{t.scheme} / {t.scenario_label} / seed {t.seed}" for t in task.trials
        }
        try:
            mark.write_text(json.dumps(trials))
        except OSError:  # a remote worker without the output folder
            return run_batch(task)
        try:
            return run_batch(task)
        finally:
            mark.unlink(missing_ok=True)


def _read(parts: Iterable[Path], columns: Sequence[str] | None = None, filters=None) -> pa.Table:
    tables = [pq.read_table(p, columns=columns, filters=filters) for p in parts]
    tables = [t for t in tables if t.num_rows]
    if not tables:
        return pa.table({})
    return pa.concat_tables(tables, promote_options="permissive")


def _ordered(frame: pd.DataFrame) -> pd.DataFrame:
    lead = [c for c in LEADING if c in frame.columns]
    rest = sorted(c for c in frame.columns if c not in lead)
    frame = frame[lead + rest]
    if "trial_index" in frame.columns:
        frame = frame.sort_values(["trial_index", "trial_id"], kind="stable")
        frame = frame.drop_duplicates("trial_id", keep="first")
    return frame.reset_index(drop=True)


def output_dir(path: str | Path) -> Path:
    """An output folder as given, or the output folder of a study file."""
    path = Path(path)
    if path.suffix == ".toml":
        from .expand import read_study_file

        spec = read_study_file(path)
        return path.parent / (spec.study.out or f"results/{spec.study.name}")
    return path


def load_study(path: str | Path) -> pd.DataFrame:
    """The trial table (one row per trial) of a study output folder or study file."""
    store = StudyStore(output_dir(path))
    return _ordered(_read(_parts(store.trials_dir)).to_pandas())


def load_trajectories(path: str | Path, trial_ids: Sequence[str] | None = None) -> pd.DataFrame:
    """The long trajectory table of the given trials (all when None), sorted by trial and step."""
    return _load_keyed(StudyStore(output_dir(path)).traj_dir, trial_ids)


def load_frames(path: str | Path, trial_ids: Sequence[str] | None = None) -> pd.DataFrame:
    """The robot log (serial frames of physical trials) of the given trials (all when None),
    sorted by trial and step; join it to the trajectory on (trial_id, step)."""
    return _load_keyed(StudyStore(output_dir(path)).frames_dir, trial_ids)


def _load_keyed(folder: Path, trial_ids: Sequence[str] | None) -> pd.DataFrame:
    filters = None if trial_ids is None else [("trial_id", "in", list(trial_ids))]
    frame = _read(_parts(folder), filters=filters).to_pandas()
    if frame.empty:
        return frame
    return frame.sort_values(["trial_id", "step"], kind="stable").reset_index(drop=True)
