"""A scheme's ``[schemes.<label>.tune]`` stage, run before its trials.

`fapf study run` tunes `tune.params` of the scheme with `tune.optimizer` on `tune.scenarios`
(default: the study's) and `tune.seeds`, with the scheme's other parameters fixed, and writes
the best point atomically to ``<out>/tuned/<label>.toml`` (the `fapf tune` format, with its
provenance).  That file then feeds every trial of the scheme, so the tuned values appear in the
table and in the trial ids; a resumed run, `status` and `report` read it instead of tuning again.

Ctrl-C during a stage stops the study: the best point so far goes to
``<out>/tuned/<label>.interrupted.toml`` for inspection, never to the stage's file, so that the
next run tunes again instead of feeding every trial a half-finished search.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from ..build import load_params_file
from ..errors import ConfigError, PluginError
from ..registry import get_registry

if TYPE_CHECKING:
    from .executor import Executor
    from .expand import Study
    from .model import Scheme


TuningMode = Literal["run", "skip", "read"]
#: `tune`'s option names -> the stage's fields, for errors that name the study file
STAGE_FIELDS = {
    "--tune": "params",
    "--vary": "vary",
    "--seeds": "seeds",
    "--cap": "cap",
    "--weights": "weights",
}


@dataclass(frozen=True)
class StageRun:
    """How a stage that runs now runs: its rollouts on `executor` (None: in this process, else
    the caller opens and closes it), with a progress bar or not."""

    executor: Executor | None = None
    progress: bool = False


IN_PROCESS = StageRun()


class TuningInterrupted(KeyboardInterrupt):
    """Ctrl-C during scheme `label`'s tuning stage; its best so far is in `kept` (or None)."""

    def __init__(self, label: str, kept: Path | None) -> None:
        super().__init__(label, kept)
        self.label, self.kept = label, kept


def tuned_file(study: Study, label: str, out: str | Path | None) -> Path:
    """Where the tuning stage of scheme `label` keeps its result."""
    return study.out_dir(out) / "tuned" / f"{label}.toml"


def tuned_params(
    study: Study,
    label: str,
    scheme: Scheme,
    plugins: dict[str, str],
    fixed: dict[str, dict[str, Any]],
    *,
    out: str | Path | None,
    mode: TuningMode,
    run: StageRun = IN_PROCESS,
) -> dict[str, dict[str, Any]]:
    """The tuned parameters of a scheme (role -> values): from its file, or tuned now.

    mode "run" tunes when the file is missing (as `run` says); "skip" leaves the parameters
    untuned (to validate everything else before anything runs); "read" refuses a missing file.
    """
    _stage_scenarios(study, label, scheme)
    _stage_optimizer(study, label, scheme)
    path = tuned_file(study, label, out)
    if not path.exists():
        if mode == "skip":
            return {}
        if mode == "read":
            kept = _interrupted(path)
            state = f"was interrupted (its best so far: {kept})" if kept.exists() else "has not run"
            raise ConfigError(
                str(study.path),
                f"schemes.{label}.tune",
                f"the tuning stage {state}; {path} is missing: run `fapf study run` first",
            )
        _run_stage(study, label, scheme, plugins, fixed, path, run)
    return {role: table["params"] for role, table in load_params_file(path).items()}


def _interrupted(path: Path) -> Path:
    """Where an interrupted stage keeps its best so far, beside the stage's file `path`."""
    return path.with_suffix(".interrupted.toml")


def _stage_scenarios(study: Study, label: str, scheme: Scheme) -> list[str]:
    """The stage's scenario labels (default: all of the study's), checked to exist."""
    assert scheme.tune is not None
    names = [name for name, _ in study.scenarios]
    unknown = [s for s in scheme.tune.scenarios if s not in names]
    if unknown:
        raise ConfigError(
            str(study.path),
            f"schemes.{label}.tune.scenarios",
            f"{unknown[0]!r} is not one of the study's scenarios: {', '.join(names)}",
        )
    return scheme.tune.scenarios or names


def _stage_optimizer(study: Study, label: str, scheme: Scheme) -> Any:
    """The stage's optimiser class, checked to be installed."""
    assert scheme.tune is not None
    try:
        return get_registry().get("optimizer", scheme.tune.optimizer)
    except PluginError as exc:
        raise ConfigError(str(study.path), f"schemes.{label}.tune.optimizer", str(exc)) from None


def _run_stage(
    study: Study,
    label: str,
    scheme: Scheme,
    plugins: dict[str, str],
    fixed: dict[str, dict[str, Any]],
    path: Path,
    run: StageRun,
) -> None:
    from ..tune import tune, write_params  # the tuner pulls in the optimisers: import late

    stage = scheme.tune
    assert stage is not None
    scenarios = _stage_scenarios(study, label, scheme)
    by_label = dict(study.scenarios)
    optimizer = _stage_optimizer(study, label, scheme)
    size = stage.settings.get(
        optimizer.size_field, optimizer.Params.model_fields[optimizer.size_field].default
    )
    try:
        result = tune(
            [by_label[s] for s in scenarios],
            plugins,
            executor=run.executor,
            progress=run.progress and f"tune {label}",
            params=fixed,
            names=stage.params,
            seeds=stage.seeds,
            vary=stage.vary,
            optimizer=stage.optimizer,
            settings=stage.settings,
            iterations=max(1, stage.budget // int(size)),
            seed=stage.seed,
            cap=stage.cap,
            weights=stage.weights or None,
            command=f"fapf study run {study.path} (tuning stage of {label})",
        )
    except ConfigError as exc:  # tune names its own options: point at the study file instead
        field = STAGE_FIELDS.get(exc.source, exc.source)
        raise ConfigError(str(study.path), f"schemes.{label}.tune.{field}", exc.reason) from None
    except KeyboardInterrupt:  # before the first batch was scored: nothing to keep
        raise TuningInterrupted(label, None) from None
    interrupted = result.optimum.reason == "interrupted"
    target = _interrupted(path) if interrupted else path
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.with_name(f".tmp-{target.name}")
    write_params(result, partial)
    os.replace(partial, target)
    if interrupted:
        raise TuningInterrupted(label, target)
    _interrupted(path).unlink(missing_ok=True)  # an earlier, interrupted search: superseded
