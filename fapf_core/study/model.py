"""The study file: a TOML document validated by these pydantic models (plugin parameters excepted).

Plugin parameters are checked later, trial by trial, against each plugin's own `Params` model
(see `expand.py`), so one definition of each parameter serves the CLI, tuning and studies.

Layout (every table but ``[study]`` and ``[schemes.*]`` is optional)::

    [study]            name, description, scenarios, seeds | replicates, out
    [loop]             dt, stall_time, stall_progress
    [output]           trajectories (bool), trajectory_stride
    [executor]         name (inprocess | pool | dask | threads), workers, scheduler,
                       max_batch, timeout
    [params]           role.name = value, applied to every scheme (e.g. robot.ir_noise_std)
    [sweep]            grid = {role.name = [...]}, zip = [{...}], [sweep.sample]
    [sources.<name>]   settings of a scenario source (e.g. the BARN data path)
    [schemes.<label>]  planner, controller, robot, params_file, [params], [sweep], [tune]
"""

from __future__ import annotations

import re
from typing import Annotated, Any

from pydantic import Field, StrictBool, field_validator, model_validator

from ..limits import MAX_BATCH, MAX_SEED, MAX_TRIALS, MAX_WORKERS, MIN_DT
from ..tomlio import DataModel, Integer, Number

PositiveInt = Annotated[Integer, Field(ge=1)]
#: study names and scheme labels name files and folders: no path separators, no '..'
SAFE_NAME = r"^[A-Za-z0-9][A-Za-z0-9_+\-]*(\.[A-Za-z0-9_+\-]+)*$"
SAFE_HELP = "letters, digits, '_', '-', '+' and single inner dots, starting with a letter or digit"


def check_name(name: str) -> str:
    """A name that is safe as a file or folder name, else a ValueError saying what is allowed."""
    if not re.fullmatch(SAFE_NAME, name):
        raise ValueError(f"{name!r} is not a safe name: use {SAFE_HELP}")
    return name


class Distribution(DataModel):
    """One random-sample axis: exactly one of uniform, log_uniform, integers, choice."""

    uniform: tuple[Number, Number] | None = None
    log_uniform: tuple[Number, Number] | None = None
    integers: tuple[Integer, Integer] | None = Field(default=None, description="inclusive bounds")
    choice: list[Any] | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> Distribution:
        given = [k for k in type(self).model_fields if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of uniform, log_uniform, integers, choice")
        lo_hi = self.uniform or self.log_uniform or self.integers
        if lo_hi is not None and not lo_hi[0] <= lo_hi[1]:
            raise ValueError("bounds must be [low, high] with low <= high")
        if self.log_uniform is not None and self.log_uniform[0] <= 0:
            raise ValueError("log_uniform needs positive bounds")
        if self.choice is not None and not self.choice:
            raise ValueError("choice needs at least one value")
        return self


class Sample(DataModel):
    """`n` random parameter sets drawn with `seed` (a numpy Generator, so reproducible)."""

    n: PositiveInt
    seed: Annotated[Integer, Field(ge=0, le=MAX_SEED)] = 0
    params: dict[str, Distribution]

    @model_validator(mode="before")
    @classmethod
    def _flatten(cls, data: Any) -> Any:
        """Accept dotted TOML keys (robot.mass = {...}) as well as quoted ones."""
        if isinstance(data, dict) and isinstance(data.get("params"), dict):
            from .sweep import flatten, is_distribution

            data = {**data, "params": flatten(data["params"], is_distribution)}
        return data


class Sweep(DataModel):
    """Parameter variations: the product of `grid` axes and `zip` groups, times the samples."""

    grid: dict[str, Any] = Field(default_factory=dict, description="role.name = [values]")
    zip: list[dict[str, Any]] = Field(default_factory=list, description="equal-length lists")
    sample: Sample | None = None


class Tune(DataModel):
    """A tuning stage whose best parameters feed this scheme's trials."""

    optimizer: str = "pso"
    params: list[str] = Field(description="role.name of the parameters to tune")
    scenarios: list[str] = Field(default_factory=list, description="default: the study's")
    budget: PositiveInt = Field(200, description="episodes per seed and scenario to spend")
    seeds: list[Integer] = Field(default_factory=lambda: [0], description="noise seeds to tune on")
    vary: dict[str, list[Any]] = Field(
        default_factory=dict, description="role.name -> values: tune over every combination"
    )
    seed: Integer = 0
    settings: dict[str, Any] = Field(default_factory=dict, description="optimizer Params")
    cap: Number | None = Field(
        None, ge=1.0, description="adaptive capping factor (fapf tune --cap); none: off"
    )
    weights: dict[str, float] = Field(
        default_factory=dict,
        description="term -> objective weight (fapf tune --weights); other terms: the defaults",
    )


class Scheme(DataModel):
    """A named combination of plugins (e.g. FAPF-FC = fapf planner + fuzzy controller)."""

    planner: str | None = None
    controller: str | None = None
    robot: str | None = None
    params_file: str | None = Field(default=None, description="as written by `fapf tune`")
    params: dict[str, dict[str, Any]] = Field(default_factory=dict)
    sweep: Sweep = Field(default_factory=Sweep)
    tune: Tune | None = None


class StudyInfo(DataModel):
    name: Annotated[str, Field(description="names the output folder")]
    description: str = ""
    scenarios: list[str] = Field(min_length=1)
    seeds: list[Annotated[Integer, Field(ge=0, le=MAX_SEED)]] | None = None
    replicates: Annotated[Integer, Field(ge=1, le=MAX_TRIALS)] | None = None
    out: str | None = Field(default=None, description="output folder, relative to the study file")

    _name = field_validator("name")(check_name)

    @model_validator(mode="after")
    def _seeds_or_replicates(self) -> StudyInfo:
        if self.seeds is not None and self.replicates is not None:
            raise ValueError("give either seeds or replicates, not both")
        if self.seeds is not None and len(set(self.seeds)) != len(self.seeds):
            raise ValueError("seeds must be distinct")
        return self

    def seed_list(self) -> list[int]:
        """The episode seeds: the given list, or 0..replicates-1 (default one seed, 0)."""
        if self.seeds is not None:
            return list(self.seeds)
        return list(range(self.replicates or 1))


class Loop(DataModel):
    dt: Annotated[Number, Field(ge=MIN_DT)] = 0.05
    stall_time: Annotated[Number, Field(gt=0)] = 20.0
    stall_progress: Annotated[Number, Field(ge=0)] = 0.25


class Output(DataModel):
    trajectories: StrictBool = Field(default=False, description="store the trajectory table")
    trajectory_stride: PositiveInt = Field(default=1, description="keep every n-th control period")


class ExecutorSettings(DataModel):
    name: str = "pool"
    workers: Annotated[Integer, Field(ge=0, le=MAX_WORKERS)] = Field(
        default=0, description="0: all cores"
    )
    scheduler: str | None = Field(default=None, description="tcp://host:port of a Dask scheduler")
    max_batch: Annotated[Integer, Field(ge=1, le=MAX_BATCH)] = Field(
        default=32, description="episodes per rollout (a task)"
    )
    timeout: Annotated[Number, Field(gt=0)] | None = Field(
        default=None, description="s per rollout"
    )


class StudyFile(DataModel):
    study: StudyInfo
    loop: Loop = Loop()
    output: Output = Output()
    executor: ExecutorSettings = ExecutorSettings()
    params: dict[str, dict[str, Any]] = Field(default_factory=dict)
    sweep: Sweep = Field(default_factory=Sweep)
    sources: dict[str, dict[str, Any]] = Field(default_factory=dict)
    schemes: dict[str, Scheme] = Field(min_length=1)

    @field_validator("schemes")
    @classmethod
    def _safe_labels(cls, schemes: dict[str, Scheme]) -> dict[str, Scheme]:
        for label in schemes:
            check_name(label)
        return schemes


def all_keys() -> set[str]:
    """Every key the models know, for "did you mean" on a misspelt one."""
    models = (StudyFile, StudyInfo, Loop, Output, ExecutorSettings, Sweep, Sample, Scheme, Tune)
    return {key for model in (*models, Distribution) for key in model.model_fields}
