"""`fapf study report`: a Markdown report of a study with tables, figures and claim verdicts.

Tables follow the paper's Tables 5-8 (elapsed time and distance per scheme, scenario and
swept parameter such as the payload) plus success and collision rates.  Figures draw, per
scenario, the path of one representative trial per scheme (the first seed of the first
variation, as in Figs 13-21) and its velocity and azimuth series; trajectories come from the
study's trajectory table, or the trials are re-run (deterministic) when it was not recorded.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from ..plots import draw_world  # noqa: E402
from ..tomlio import read_toml  # noqa: E402
from ..world import World  # noqa: E402
from .claims import PAPER_SCENARIOS, check_claims  # noqa: E402
from .expand import Study  # noqa: E402
from .store import load_study, load_trajectories  # noqa: E402
from .trial import Trial  # noqa: E402
from .tuning import tuned_file  # noqa: E402
from .worker import BatchTask, _rollout  # noqa: E402

PAPER_SCHEMES = {"APF-PID", "FAPF-PID", "FAPF-FC"}
MAX_FIGURES = 12  # scenarios drawn; a 150-map benchmark gets its first few


def varied_columns(study: Study) -> list[str]:
    """The swept parameters (role.name), in the order the study file sweeps them."""
    keys: list[str] = []
    for trial in study.trials:
        keys += [k for k in trial.variation if k not in keys]
    return keys


def summary_table(table: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """Per group: runs, success and collision rates, mean time and distance (all and successful)."""
    ok = table[table["status"] == "ok"].copy()
    ok["success"] = ok["success"].astype(bool)
    ok["collided"] = ok["collisions"] > 0
    groups = ok.groupby(by, sort=False)
    out = pd.DataFrame(
        {
            "runs": groups.size(),
            "success %": 100 * groups["success"].mean(),
            "collision %": 100 * groups["collided"].mean(),
            "time (s)": groups["time"].mean(),
            "distance (m)": groups["distance"].mean(),
        }
    )
    good = ok[ok["success"]].groupby(by, sort=False)
    out["time, success (s)"] = good["time"].mean()
    out["distance, success (m)"] = good["distance"].mean()
    out["ends"] = groups["reason"].agg(
        lambda s: ", ".join(f"{k} {v}" for k, v in s.value_counts().items())
    )
    return out.reset_index()


def markdown(frame: pd.DataFrame) -> str:
    """A pipe table (no extra dependency), numbers to 2 decimals, blanks for missing, lists of
    numbers (swept values, stored as JSON) to 3 significant digits."""

    def cell(v: object) -> str:
        if isinstance(v, float):
            return "" if pd.isna(v) else f"{v:.2f}"
        if isinstance(v, str) and v.startswith("["):
            return _short_list(v)
        return str(v)

    head = "| " + " | ".join(map(str, frame.columns)) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join([head, rule, *body])


def _short_list(text: str) -> str:
    """A JSON list of numbers to 3 significant digits each; any other text as it is."""
    try:
        values = json.loads(text)
    except ValueError:
        return text
    if not isinstance(values, list) or not all(isinstance(x, (int, float)) for x in values):
        return text
    return "[" + ", ".join(f"{x:.3g}" for x in values) + "]"


def representatives(study: Study, table: pd.DataFrame) -> dict[str, list[Trial]]:
    """Per scenario, the first stored ok trial of each scheme (lowest trial index)."""
    done = set(table.loc[table["status"] == "ok", "trial_id"]) if len(table) else set()
    picks: dict[str, dict[str, Trial]] = {}
    for trial in study.trials:
        if trial.trial_id in done:
            picks.setdefault(trial.scenario_label, {}).setdefault(trial.scheme, trial)
    return {scenario: list(by_scheme.values()) for scenario, by_scheme in picks.items()}


def trajectories(study: Study, out: Path, trials: list[Trial], rerun: bool) -> pd.DataFrame:
    """Stored trajectories of `trials`; the missing ones re-run in this process when allowed."""
    ids = [t.trial_id for t in trials]
    frame = load_trajectories(out, ids)
    missing = [t for t in trials if frame.empty or t.trial_id not in set(frame["trial_id"])]
    if missing and rerun:
        loop = study.spec.loop.model_dump()
        task = BatchTask(tuple(missing), loop, True, study.spec.output.trajectory_stride, None)
        extra = [_rollout(task, (t,))[1][0] for t in missing]  # (rows, (trajectory, frames))
        frame = pd.concat([frame, *extra], ignore_index=True)
    return frame


def plot_scenario(label: str, trials: list[Trial], traj: pd.DataFrame, folder: Path) -> list[str]:
    """Paths of every scheme on one map, and their velocity and azimuth series."""
    scenario = trials[0].scenario
    fig, ax = plt.subplots(figsize=(6, 6), constrained_layout=True)
    draw_world(ax, World.from_scenario(scenario))
    fig2, (av, ath) = plt.subplots(2, 1, figsize=(8, 5), sharex=True, constrained_layout=True)
    for trial in trials:
        rows = traj[traj["trial_id"] == trial.trial_id]
        if rows.empty:
            continue
        (line,) = ax.plot(rows["x"], rows["y"], lw=1.5, label=trial.scheme)
        av.plot(rows["t"], rows["v"], color=line.get_color(), lw=1, label=trial.scheme)
        av.plot(rows["t"], rows["v_ref"], color=line.get_color(), lw=0.7, ls=":")
        ath.plot(rows["t"], rows["theta_odom"], color=line.get_color(), lw=1)
        ath.plot(rows["t"], rows["theta_ref"], color=line.get_color(), lw=0.7, ls=":")
    ax.plot(*scenario.start.pose[:2], "ko", label="start")
    ax.plot(*scenario.goal.position, "*", color="tab:red", ms=14, label="goal")
    ax.set_title(f"{label}: seed {trials[0].seed}, {_describe(trials[0])}")
    ax.legend(fontsize=8, loc="best")
    av.set_ylabel("velocity (m/s)")
    ath.set_ylabel("azimuth (rad)")
    ath.set_xlabel("time (s); dotted: reference")
    av.legend(fontsize=8)
    safe = label.replace(":", "_").replace("/", "_")
    names = [f"paths_{safe}.png", f"series_{safe}.png"]
    fig.savefig(folder / names[0], dpi=100)
    fig2.savefig(folder / names[1], dpi=100)
    plt.close(fig)
    plt.close(fig2)
    return names


def _in_study_order(study: Study, frame: pd.DataFrame) -> pd.DataFrame:
    """Rows ordered as the study file lists scenarios and schemes."""
    scenarios = {label: i for i, (label, _) in enumerate(study.scenarios)}
    schemes = {label: i for i, label in enumerate(study.spec.schemes)}
    key = frame["scenario"].map(scenarios) * len(schemes) + frame["scheme"].map(schemes)
    return frame.iloc[key.argsort(kind="stable")]


def _describe(trial: Trial) -> str:
    return ", ".join(f"{k} = {v}" for k, v in trial.variation.items()) or "default parameters"


def _claims_section(table: pd.DataFrame) -> list[str]:
    lines = ["## The paper's claims", "", "| claim | verdict | evidence |", "|---|---|---|"]
    for v in check_claims(table):
        lines.append(f"| {v.claim} | **{v.verdict}** | {v.evidence} |")
    return [*lines, ""]


def _tuned_files(study: Study, out: str | Path | None) -> dict[str, Path]:
    """Per scheme, the parameter file its tuned values came from (tuning stage or params_file)."""
    files = {}
    for label, scheme in study.spec.schemes.items():
        if scheme.tune is not None:
            files[label] = tuned_file(study, label, out)
        elif scheme.params_file:
            files[label] = study.path.parent / scheme.params_file
    return files


def _convergence_section(study: Study, out: str | Path | None, folder: Path) -> list[str]:
    """The PSO convergence of each scheme's tuned parameters, from the files' provenance."""
    from ..tune_plots import plot_convergence  # matplotlib-heavy: only when reporting

    lines = ["## Tuning convergence", ""]
    for label, path in _tuned_files(study, out).items():
        history = read_toml(path).get("provenance", {}).get("history", {}) if path.exists() else {}
        if not history.get("best"):
            continue
        name = f"convergence_{label}.png"
        pairs = list(zip(history["best"], history["mean"], strict=True))
        plot_convergence(pairs, folder / name, title=f"{label}: {path.name}")
        lines += [f"### {label}", "", f"From `{path}`.", "", f"![{label}]({name})", ""]
    if len(lines) == 2:
        lines += ["No scheme of this study has tuned parameters with a history.", ""]
    return lines


def write_report(study: Study, *, out: str | Path | None = None, rerun: bool = True) -> Path:
    """Write <out>/report/report.md and its figures; return the Markdown file's path."""
    root = study.out_dir(out)
    table = load_study(root) if root.exists() else pd.DataFrame()
    ids = {t.trial_id for t in study.trials}
    table = table[table["trial_id"].isin(ids)] if len(table) else table
    folder = root / "report"
    folder.mkdir(parents=True, exist_ok=True)
    lines = [f"# Study {study.name}", "", study.spec.study.description, ""]
    done = len(table)
    failed = int((table["status"] != "ok").sum()) if done else 0
    lines += [
        f"{len(study.trials)} trials: {done} done ({failed} failed), "
        f"{len(study.trials) - done} pending.",
        "",
    ]
    if not done:
        (folder / "report.md").write_text("\n".join(lines + ["Nothing has run yet."]) + "\n")
        return folder / "report.md"
    by = ["scenario", "scheme", *varied_columns(study)]
    lines += ["## Time, distance, success and collisions (cf. the paper's Tables 5-8)", ""]
    lines += [
        "Means over seeds; failed runs end early, so compare time and distance where",
        "success is 100 % or use the *success* columns.",
        "",
    ]
    lines += [markdown(_in_study_order(study, summary_table(table, by))), ""]
    for extra in _source_sections(study, table):
        lines += extra
    paper_rows = table["scenario"].isin(PAPER_SCENARIOS)
    if PAPER_SCHEMES & set(table.loc[paper_rows, "scheme"]):
        lines += _claims_section(table)
    lines += ["## Figures", ""]
    picks = list(representatives(study, table).items())
    if len(picks) > MAX_FIGURES:
        lines += [f"The first {MAX_FIGURES} of {len(picks)} scenarios.", ""]
    for label, trials in picks[:MAX_FIGURES]:
        traj = trajectories(study, root, trials, rerun)
        if traj.empty:
            lines += [f"### {label}", "", "No stored trajectories (re-run disabled).", ""]
            continue
        names = plot_scenario(label, trials, traj, folder)
        lines += [f"### {label}", "", *(f"![{label}]({n})" for n in names), ""]
    lines += _convergence_section(study, out, folder)
    lines += _versions(table)
    (folder / "report.md").write_text("\n".join(lines) + "\n")
    return folder / "report.md"


def _source_sections(study: Study, table: pd.DataFrame) -> list[list[str]]:
    """Extra tables from scenario sources with their own score (e.g. the BARN score), one
    summary per combination of the swept values (the source summarises per scheme)."""
    from ..registry import get_registry

    swept = varied_columns(study)
    sections = []
    for name in get_registry().names("scenario_source"):
        cls = get_registry().get("scenario_source", name)
        summary = getattr(cls, "summarise", None)
        rows = table[table["scenario"].str.startswith(f"{name}:")]
        if summary is None or not len(rows):
            continue
        settings = cls.Params(**study.spec.sources.get(name, {}))
        parts = rows.groupby(swept, sort=False) if swept else [((), rows)]
        frames = []
        for values, part in parts:  # values: a tuple, one per swept column
            frame = summary(part, settings, study.path.parent)
            for i, (column, value) in enumerate(zip(swept, values, strict=True)):
                frame.insert(1 + i, column, value)
            frames.append(frame)
        merged = pd.concat(frames, ignore_index=True)
        sections.append([f"## {name} benchmark", "", markdown(merged), ""])
    return sections


def _versions(table: pd.DataFrame) -> list[str]:
    cols = [c for c in table.columns if c.endswith("_version")]
    seen = table[cols].drop_duplicates().to_dict("records")
    return ["## Versions", "", *(", ".join(f"{k} {v}" for k, v in r.items()) for r in seen), ""]
