"""A scheme's ``[schemes.<label>.tune]`` stage, run before its trials.

`fapf study run` tunes `tune.params` of the scheme with `tune.optimizer` on `tune.scenarios`
(default: the study's) and `tune.seeds`, with the scheme's other parameters fixed, and writes
the best point atomically to ``<out>/tuned/<label>.toml`` (the `fapf tune` format, with its
provenance).  That file then feeds every trial of the scheme, so the tuned values appear in the
table and in the trial ids; a resumed run, `status` and `report` read it instead of tuning again.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from ..build import load_params_file
from ..errors import ConfigError
from ..registry import get_registry

if TYPE_CHECKING:
    from .expand import Study
    from .model import Scheme


TuningMode = Literal["run", "skip", "read"]
#: `tune`'s option names -> the stage's fields, for errors that name the study file
STAGE_FIELDS = {"--tune": "params", "--vary": "vary", "--seeds": "seeds"}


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
) -> dict[str, dict[str, Any]]:
    """The tuned parameters of a scheme (role -> values): from its file, or tuned now.

    mode "run" tunes when the file is missing; "skip" leaves the parameters untuned (to
    validate everything else before anything runs); "read" refuses a missing file.
    """
    _stage_scenarios(study, label, scheme)
    path = tuned_file(study, label, out)
    if not path.exists():
        if mode == "skip":
            return {}
        if mode == "read":
            raise ConfigError(
                str(study.path),
                f"schemes.{label}.tune",
                f"the tuning stage has not run yet ({path} is missing); run `fapf study run` first",
            )
        _run_stage(study, label, scheme, plugins, fixed, path)
    return {role: table["params"] for role, table in load_params_file(path).items()}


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


def _run_stage(
    study: Study,
    label: str,
    scheme: Scheme,
    plugins: dict[str, str],
    fixed: dict[str, dict[str, Any]],
    path: Path,
) -> None:
    from ..tune import tune, write_params  # the tuner pulls in the optimisers: import late

    stage = scheme.tune
    assert stage is not None
    scenarios = _stage_scenarios(study, label, scheme)
    by_label = dict(study.scenarios)
    optimizer = get_registry().get("optimizer", stage.optimizer)
    size = stage.settings.get(
        optimizer.size_field, optimizer.Params.model_fields[optimizer.size_field].default
    )
    try:
        result = tune(
            [by_label[s] for s in scenarios],
            plugins,
            params=fixed,
            names=stage.params,
            seeds=stage.seeds,
            vary=stage.vary,
            optimizer=stage.optimizer,
            settings=stage.settings,
            iterations=max(1, stage.budget // int(size)),
            seed=stage.seed,
            cap=stage.cap,
            command=f"fapf study run {study.path} (tuning stage of {label})",
        )
    except ConfigError as exc:  # tune names its own options: point at the study file instead
        field = STAGE_FIELDS.get(exc.source, exc.source)
        raise ConfigError(str(study.path), f"schemes.{label}.tune.{field}", exc.reason) from None
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".tmp-{path.name}")
    write_params(result, partial)
    os.replace(partial, path)
