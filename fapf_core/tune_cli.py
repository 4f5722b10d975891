"""`fapf tune`: the command-line face of `fapf_core.tune.tune` (thin: parse, call, report)."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from . import cli_args
from .build import parse_overrides, parse_value
from .errors import ConfigError

EXIT_INTERRUPTED = 130


def register(sub: Any) -> None:
    """Add the `tune` subparser to the `fapf` command's subparsers."""
    p = sub.add_parser("tune", help="tune plugin parameters with an optimiser (PSO by default)")
    p.add_argument("--planner", help="planner plugin name (default mapf)")
    p.add_argument("--controller", help="controller plugin name (default pid)")
    p.add_argument("--robot", help="robot plugin name (default sim)")
    p.add_argument(
        "--scenario",
        action="append",
        required=True,
        metavar="NAME",
        help="scenario to tune on: built-in name, TOML file or source reference such as "
        "barn:0-9 (repeatable)",
    )
    p.add_argument("--seeds", default="0", metavar="LIST", help="episode seeds, e.g. 0,1,2")
    p.add_argument(
        "--vary",
        action="append",
        metavar="ROLE.NAME=[V,...]",
        help="tune over several values of a fixed parameter, e.g. robot.payload_mass=[0,50]",
    )
    p.add_argument(
        "--tune",
        action="append",
        metavar="ROLE[.NAME],...",
        help="parameters to tune: ROLE for its declared tunables, ROLE.NAME for any bounded "
        "number (default: every tunable planner and controller parameter)",
    )
    p.add_argument("--optimizer", default="pso", help="optimiser plugin name (default pso)")
    p.add_argument("--iterations", type=int, help="optimiser iterations (its default otherwise)")
    p.add_argument("--seed", type=cli_args.seed, default=0, help="optimiser seed (default 0)")
    p.add_argument(
        "--executor",
        help="run the rollouts on an executor plugin, e.g. pool (default: in this process; "
        "dask with --scheduler)",
    )
    p.add_argument("--workers", type=int, default=0, help="executor workers (0: every core)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask cluster, tcp://...")
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="fix a parameter (ROLE.NAME=VALUE) or set the optimiser (optimizer.NAME=VALUE)",
    )
    p.add_argument("--params", action="append", metavar="FILE", help="base parameter file")
    p.add_argument("--weights", metavar="TERM=W,...", help="objective weights, e.g. time=0.01")
    p.add_argument("--out", required=True, metavar="TOML", help="parameter file to write")
    p.add_argument("--plot", metavar="PNG", help="write the convergence curve")
    p.add_argument(
        "--plot-memberships", metavar="PNG", help="fuzzy controller: MFs before and after tuning"
    )
    p.add_argument(
        "--cap",
        type=float,
        metavar="FACTOR",
        help="adaptive capping: stop episodes at FACTOR x the fastest arrival so far, e.g. 2 "
        "(default: run each to the scenario's time limit)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_tune)


def _seeds(text: str) -> list[int]:
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise ConfigError("--seeds", text, "expected integers separated by commas") from None
    if not seeds or min(seeds) < 0:
        raise ConfigError("--seeds", text, "expected one or more seeds >= 0, e.g. 0,1,2")
    return seeds


def _vary(items: list[str]) -> dict[str, Any]:
    """--vary items -> {'role.name': values} (the values are checked by `tune`)."""
    parsed = parse_overrides(items, option="--vary")
    return {f"{role}.{name}": v for role, values in parsed.items() for name, v in values.items()}


def _split_set(items: list[str]) -> tuple[list[str], dict[str, Any]]:
    """--set items -> (ROLE.NAME=VALUE items, optimiser settings)."""
    roles, settings = [], {}
    for item in items:
        key, sep, value = item.partition("=")
        if key.strip().startswith("optimizer."):
            if not sep:
                raise ConfigError("--set", item, "expected optimizer.NAME=VALUE")
            settings[key.strip().removeprefix("optimizer.")] = parse_value(value.strip())
        else:
            roles.append(item)
    parse_overrides(roles)  # refuse malformed items before anything runs
    return roles, settings


def _check_outputs(args: argparse.Namespace) -> None:
    for option in ("out", "plot", "plot_memberships"):
        path = getattr(args, option)
        if path and not Path(path).resolve().parent.is_dir():
            flag = "--" + option.replace("_", "-")
            raise ConfigError(flag, path, "its folder does not exist")


def cmd_tune(args: argparse.Namespace) -> int:
    """Tune, write the parameter file (and plots), print before/after."""
    from .cli import _roles
    from .study.executor import open_executor
    from .tune import prepare

    if args.iterations is not None and args.iterations < 1:
        raise ConfigError("--iterations", str(args.iterations), "must be >= 1")
    _check_outputs(args)
    role_sets, settings = _split_set(args.set or [])
    roles = _roles(argparse.Namespace(**{**vars(args), "set": role_sets}))
    if args.plot_memberships and roles["controller"]["name"] != "fuzzy":
        raise ConfigError("--plot-memberships", "", "needs --controller fuzzy")
    job = prepare(  # every argument checked before an executor (perhaps a cluster) starts
        args.scenario,
        {role: table["name"] for role, table in roles.items()},
        params={role: table["params"] for role, table in roles.items()},
        names=[n for item in args.tune or [] for n in item.split(",") if n.strip()] or None,
        seeds=_seeds(args.seeds),
        vary=_vary(args.vary or []),
        optimizer=args.optimizer,
        settings=settings,
        iterations=args.iterations,
        seed=args.seed,
        weights=args.weights or None,
        cap=args.cap,
    )
    executor = args.executor or ("dask" if args.scheduler else "inprocess")
    try:
        with open_executor(executor, args.workers, args.scheduler) as runner:
            result = job.run(
                executor=runner,
                out=args.out,
                progress=not args.no_progress,
                command=shlex.join(["fapf", "tune", *_argv(args)]),
            )
    except KeyboardInterrupt:
        print("fapf: interrupted before the first iteration was scored; nothing written")
        return EXIT_INTERRUPTED
    _report(result, args)
    return 0


def _argv(args: argparse.Namespace) -> list[str]:
    """The options as given, rebuilt from the parsed namespace (for the provenance)."""
    out: list[str] = []
    for key, value in vars(args).items():
        if key in ("func", "command") or value in (None, False, []):
            continue
        flag = "--" + key.replace("_", "-")
        for item in value if isinstance(value, list) else [value]:
            out += [flag] if item is True else [flag, str(item)]
    return out


def _report(result: Any, args: argparse.Namespace) -> None:
    o, before, after = result.optimum, result.baseline, result.best
    print(f"{o.reason}: {o.iterations} iterations, {o.evaluations} evaluations")
    for label, row in (("base", before), ("tuned", after)):
        cells = ", ".join(f"{k} {v:.4g}" for k, v in row.items())
        print(f"{label:<6} {cells}")
    print(f"wrote {args.out}")
    if args.plot:
        from .tune_plots import plot_convergence

        print(f"wrote {plot_convergence(o.history, args.plot)}")
    if args.plot_memberships:
        from .tune_plots import plot_membership_change

        tuned = result.params["controller"]
        base = {**tuned, **result.start.get("controller", {})}
        path = plot_membership_change(base, tuned, args.plot_memberships)
        print(f"wrote {path}")
    sys.stdout.flush()
