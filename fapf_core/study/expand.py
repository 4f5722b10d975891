"""Read a study file and expand it into validated trials, before anything runs or is written.

Parameter precedence per role, lowest first: plugin defaults, the study's ``[params]``, the
scheme's ``params_file``, the scheme's ``[params]``, then the sweep values of the trial.
Every distinct parameter set is validated with the plugin's own model (`build_params`); an
error names the study file, the key path that set the value and the valid choices.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from ..build import ROLES, load_params_file
from ..errors import ConfigError, did_you_mean
from ..limits import MAX_TRIALS, check_steps
from ..params import build_params
from ..registry import get_registry
from ..scenario import Scenario
from ..tomlio import invalid, read_toml
from .model import Scheme, StudyFile, all_keys
from .sources import resolve_scenarios
from .sweep import variations
from .trial import Trial, trial_id
from .tuning import IN_PROCESS, StageRun, TuningMode, tuned_params

DEFAULT_PLUGINS = {"robot": "sim"}


@dataclass
class Study:
    """A validated study: its file, settings, scenarios and the full list of trials."""

    path: Path
    spec: StudyFile
    scenarios: list[tuple[str, Scenario]]
    trials: list[Trial] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.spec.study.name

    def out_dir(self, override: str | Path | None = None) -> Path:
        """--out (relative to the cwd), else [study] out (relative to the file), else results/."""
        if override:
            return Path(override)
        return self.path.parent / (self.spec.study.out or f"results/{self.name}")


def read_study_file(path: str | Path) -> StudyFile:
    """Parse and validate the TOML; errors name the file and the key path."""
    try:
        return StudyFile.model_validate(read_toml(path))
    except ValidationError as exc:
        raise invalid(exc, str(path), all_keys()) from None


def load_study(
    path: str | Path,
    *,
    out: str | Path | None = None,
    tuning: TuningMode = "read",
    run: StageRun = IN_PROCESS,
) -> Study:
    """Validate a study file completely and expand it into its trials.

    A scheme with a tuning stage takes its tuned parameters from the stage's file in the
    output folder (see `tuning.tuned_params` for the modes); `run` says how a stage that runs
    now runs.
    """
    path = Path(path)
    spec = read_study_file(path)
    file = str(path)
    _check_executor(spec, file)
    scenarios = resolve_scenarios(spec.study.scenarios, spec.sources, path.parent, file)
    for label, scenario in scenarios:
        too_long = check_steps(scenario.time_limit, spec.loop.dt)
        if too_long:
            raise ConfigError(file, "loop.dt", f"scenario {label}: {too_long}")
    study = Study(path, spec, scenarios)
    seen: dict[str, str] = {}
    for label, scheme in spec.schemes.items():
        for trial in _scheme_trials(study, label, scheme, out, tuning, run):
            where = f"{trial.scheme} / {trial.scenario_label} / seed {trial.seed}"
            if trial.trial_id in seen:
                raise ConfigError(
                    file,
                    f"schemes.{label}",
                    f"trial {where} is identical to {seen[trial.trial_id]}",
                )
            seen[trial.trial_id] = where
            study.trials.append(trial)
    return study


def _check_executor(spec: StudyFile, file: str) -> None:
    names = get_registry().names("executor")
    if spec.executor.name not in names:
        raise ConfigError(
            file,
            "executor.name",
            f"unknown executor {spec.executor.name!r}{did_you_mean(spec.executor.name, names)}; "
            f"installed: {', '.join(names)}",
        )


def _plugin_names(label: str, scheme: Scheme, from_file: dict, file: str) -> dict[str, str]:
    """The plugin of each role: the scheme's, else the params_file's, else the default."""
    names = {}
    for role in ROLES:
        key = f"schemes.{label}.{role}"
        filed = from_file.get(role, {}).get("name")
        name = getattr(scheme, role) or filed or DEFAULT_PLUGINS.get(role)
        installed = get_registry().names(role)
        if name is None:
            raise ConfigError(file, key, f"required; installed {role}s: {', '.join(installed)}")
        if name not in installed:
            raise ConfigError(
                file,
                key,
                f"unknown {role} {name!r}{did_you_mean(name, installed)}; "
                f"installed: {', '.join(installed)}",
            )
        if filed and filed != name:
            raise ConfigError(
                file, key, f"{name!r} differs from {filed!r} in params_file {scheme.params_file}"
            )
        names[role] = name
    return names


def _layer(target: dict, origin: dict, values: dict, where: str, file: str) -> None:
    """Merge role -> {name: value} into `target`, remembering which key path set each value."""
    for role, table in values.items():
        if role not in ROLES:
            known = f"{did_you_mean(role, ROLES)}; roles: {', '.join(ROLES)}"
            raise ConfigError(file, f"{where}.{role}", f"unknown role{known}")
        if not isinstance(table, dict):
            raise ConfigError(file, f"{where}.{role}", "expected a table of parameter = value")
        for name, value in table.items():
            target[role][name] = value
            origin[(role, name)] = f"{where}.{role}.{name}"


def _scheme_trials(
    study: Study,
    label: str,
    scheme: Scheme,
    out: str | Path | None,
    tuning: TuningMode,
    run: StageRun,
) -> list[Trial]:
    file, spec = str(study.path), study.spec
    from_file: dict[str, dict[str, Any]] = {}
    if scheme.params_file:
        try:
            from_file = load_params_file(study.path.parent / scheme.params_file)
        except ConfigError as exc:
            raise ConfigError(file, f"schemes.{label}.params_file", str(exc)) from None
    names = _plugin_names(label, scheme, from_file, file)
    base: dict[str, dict[str, Any]] = {role: {} for role in ROLES}
    origin: dict[tuple[str, str], str] = {}
    _layer(base, origin, spec.params, "params", file)
    file_params = {role: t["params"] for role, t in from_file.items()}
    _layer(base, origin, file_params, f"schemes.{label}.params_file", file)
    _layer(base, origin, scheme.params, f"schemes.{label}.params", file)
    if scheme.tune is not None:
        tuned = tuned_params(study, label, scheme, names, base, out=out, mode=tuning, run=run)
        _layer(base, origin, tuned, f"schemes.{label}.tune", file)
    trials: list[Trial] = []
    combos = variations(spec.sweep, scheme.sweep, label, file)
    count = len(study.trials) + len(combos) * len(study.scenarios) * len(spec.study.seed_list())
    if count > MAX_TRIALS:
        raise ConfigError(file, f"schemes.{label}", f"{count:,} trials; at most {MAX_TRIALS:,}")
    for variation, prefix in combos:
        values = {role: dict(base[role]) for role in ROLES}
        var_origin = dict(origin)
        for key, value in variation.items():
            role, _, name = key.partition(".")
            _layer(values, var_origin, {role: {name: value}}, prefix[key], file)
        resolved = _validate(names, values, var_origin, label, file)
        for scenario_label, scenario in study.scenarios:
            for seed in spec.study.seed_list():
                tid = trial_id(label, names, resolved, scenario, seed, spec.loop.model_dump())
                trials.append(
                    Trial(
                        tid,
                        len(study.trials) + len(trials),
                        label,
                        scenario_label,
                        scenario,
                        names,
                        resolved,
                        seed,
                        variation,
                    )
                )
    return trials


def _validate(
    names: dict[str, str], values: dict[str, dict], origin: dict, label: str, file: str
) -> dict[str, dict[str, Any]]:
    """Each role's parameters through its plugin's model; the full dump (defaults included)."""
    out = {}
    for role in ROLES:
        cls = get_registry().get(role, names[role])
        try:
            params = build_params(cls.Params, values[role], source=names[role])
        except ConfigError as exc:
            name = exc.field.split(".")[0]
            key = origin.get((role, name), f"schemes.{label} ({role} {names[role]})")
            raise ConfigError(file, key, f"{role} {names[role]!r}: {exc.reason}") from None
        out[role] = params.model_dump(mode="json")
    return out
