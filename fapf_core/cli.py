"""The `fapf` command line: a thin layer over the library; bad input exits with status 2."""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from typing import Any

from . import __version__, cli_args
from .build import ROLES, load_params_file, make, parse_overrides
from .episode import LoopSettings, run_episode
from .errors import ConfigError, FapfError
from .interfaces import Robot
from .jit import announce_compiling
from .limits import MAX_SEED, check_steps
from .params import Params, describe
from .registry import BASES, get_registry
from .scenario import Scenario, builtin_scenarios, load_scenario

EXIT_USAGE = 2
OUTPUT_OPTIONS = ("plot", "animate", "trajectory", "frames")


def _fmt_bound(value: Any) -> str:
    return "-" if value is None else f"{value:g}"


def _param_rows(model: type[Params], prefix: str = "") -> list[str]:
    """One line per declared parameter; a nested table (a field typed by another Params model,
    e.g. [sources.gen.crossing]) as a heading line, then its parameters as `table.name`."""
    rows = []
    for s in describe(model):
        name = prefix + s.name
        if isinstance(s.default, Params):
            rows.append(f"    [{name}]  {s.description}")
            rows.extend(_param_rows(type(s.default), f"{name}."))
            continue
        unit = f" {s.unit}" if s.unit else ""
        tune = " tunable" if s.tunable else ""
        rows.append(
            f"    {name:<18} = {s.default!r:<10} [{_fmt_bound(s.lo)}, "
            f"{_fmt_bound(s.hi)}]{unit}{tune}  {s.description}"
        )
    return rows


def cmd_plugins(args: argparse.Namespace) -> int:
    """List every registered plugin with its origin, summary and parameters."""
    for info in sorted(get_registry().all(), key=lambda i: (i.kind, i.name)):
        if args.kind and info.kind != args.kind:
            continue
        print(f"{info.kind:<15} {info.name:<12} {info.distribution} {info.version}  {info.summary}")
        if not args.brief:
            print("\n".join(_param_rows(info.cls.Params)))
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    """Run the conformance check on a distribution's plugins or on one: 1 if any fails."""
    from .conformance import plugin_problems, select_plugins

    plugins, spec = select_plugins(args.target)
    failed = 0
    for info in plugins:
        problems = plugin_problems(info.kind, info.cls, spec=spec)
        failed += bool(problems)
        verdict = "FAIL" if problems else "pass"
        print(f"{verdict}  {info.kind}.{info.name}  ({info.distribution} {info.version})")
        for problem in problems:
            print(f"      - {problem}")
    print(f"{len(plugins) - failed} of {len(plugins)} plugins pass the conformance check")
    return 1 if failed else 0


def cmd_scenarios(args: argparse.Namespace) -> int:
    """List the built-in scenarios, then the scenario sources with their settings."""
    for name in builtin_scenarios():
        sc = load_scenario(name)
        print(f"{name:<15} {sc.description}")
    print("\nscenario sources: references `source:spec`, settings in a study's [sources.<name>]")
    for name in get_registry().names("scenario_source"):
        cls = get_registry().get("scenario_source", name)
        print(f"{name:<15} {cls.summary}")
        print("\n".join(_param_rows(cls.Params)))
    return 0


def _roles(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    """Plugin name and parameters per role, from --params files then --set overrides."""
    chosen = {"robot": args.robot, "planner": args.planner, "controller": args.controller}
    roles = {role: {"name": chosen[role], "params": {}} for role in ROLES}
    for path in args.params or []:
        for role, table in load_params_file(path).items():
            if table["name"] and chosen[role] is None:
                roles[role]["name"] = table["name"]
            roles[role]["params"].update(table["params"])
    for role, values in parse_overrides(args.set or []).items():
        roles[role]["params"].update(values)
    defaults = {"robot": "sim", "planner": "mapf", "controller": "pid"}
    for role in ROLES:
        roles[role]["name"] = roles[role]["name"] or defaults[role]
    return roles


def _one_scenario(ref: str) -> Scenario:
    """The scenario `fapf run` was given: a name, a file or one `source:index` reference."""
    from .study.sources import load_scenarios

    found = load_scenarios(ref, "SCENARIO")
    if len(found) != 1:
        raise ConfigError("SCENARIO", ref, f"names {len(found)} scenarios; give one, e.g. barn:12")
    return found[0]


def cmd_run(args: argparse.Namespace) -> int:
    """Run one episode (or --batch copies with consecutive seeds) and print its metrics."""
    cli_args.check_outputs({key: getattr(args, key) for key in OUTPUT_OPTIONS})
    scenario = _one_scenario(args.scenario)
    too_long = check_steps(scenario.time_limit, args.dt)
    if too_long:
        raise ConfigError("--dt", str(args.dt), f"scenario {scenario.name}: {too_long}")
    roles = _roles(args)
    seeds = [args.seed + i for i in range(args.batch)]
    if seeds[-1] > MAX_SEED:
        raise ConfigError("--seed", str(args.seed), f"seed + batch - 1 exceeds {MAX_SEED}")
    plugins = {
        role: make(kind, roles[role]["name"], [roles[role]["params"]] * args.batch, seed=seeds)
        for role, kind in (("robot", "robot"), ("planner", "planner"), ("controller", "controller"))
    }
    if args.frames and type(plugins["robot"]).episode_log is Robot.episode_log:
        raise FapfError(f"--frames: robot {roles['robot']['name']!r} keeps no frame log")
    record = bool(args.plot or args.animate or args.trajectory)
    result = run_episode(
        scenario,
        plugins["robot"],
        plugins["planner"],
        plugins["controller"],
        LoopSettings(dt=args.dt, record=record),
    )
    frame = result.metrics_frame()
    print(
        f"scenario {scenario.name}: robot {roles['robot']['name']}, planner "
        f"{roles['planner']['name']}, controller {roles['controller']['name']}"
    )
    print(frame.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    if args.plot:
        from .plots import plot_episode

        plot_episode(result, args.plot)
        print(f"wrote {args.plot}")
    if args.animate:
        from .plots import animate_episode

        animate_episode(result, args.animate)
        print(f"wrote {args.animate}")
    if args.trajectory:
        result.trajectory_frame().to_parquet(args.trajectory)
        print(f"wrote {args.trajectory}")
    if args.frames:
        result.robot_log.to_parquet(args.frames)
        print(f"wrote {args.frames}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fapf", description=__doc__)
    parser.add_argument("--version", action="version", version=f"fapf {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("plugins", help="list installed plugins and their parameters")
    p.add_argument("--kind", choices=sorted(BASES))
    p.add_argument("--brief", action="store_true", help="one line per plugin")
    p.set_defaults(func=cmd_plugins)

    p = sub.add_parser("check", help="run the conformance check on installed plugins")
    p.add_argument(
        "target",
        metavar="DIST_OR_NAME",
        help="a distribution (all its plugins: fapf-vortex), KIND.NAME (planner.fapf), a name "
        "only one plugin has (vortex), or a scenario source with a reference (barn:0-2)",
    )
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("scenarios", help="list the built-in scenarios and scenario sources")
    p.set_defaults(func=cmd_scenarios)

    p = sub.add_parser("run", help="run one episode and print its metrics")
    p.add_argument(
        "scenario",
        help="scenario TOML file, built-in name (see `fapf scenarios`) or source reference, "
        "e.g. barn:12",
    )
    p.add_argument("--planner", help="planner plugin name (default mapf)")
    p.add_argument("--controller", help="controller plugin name (default pid)")
    p.add_argument("--robot", help="robot plugin name (default sim)")
    p.add_argument(
        "--set",
        action="append",
        metavar="ROLE.NAME=VALUE",
        help="override a parameter, e.g. --set planner.zeta=2 (repeatable)",
    )
    p.add_argument(
        "--params",
        action="append",
        metavar="FILE",
        help="parameter file as written by `fapf tune` (repeatable)",
    )
    p.add_argument("--seed", type=cli_args.seed, default=0, help="episode seed (sensor noise)")
    p.add_argument(
        "--batch", type=cli_args.batch, default=1, help="episodes with seeds seed, seed+1, ..."
    )
    p.add_argument("--dt", type=cli_args.period, default=0.05, help="control period, s")
    p.add_argument("--plot", metavar="PNG", help="write the map and time-series figure")
    p.add_argument("--animate", metavar="GIF", help="write an animation")
    p.add_argument("--trajectory", metavar="PARQUET", help="write the trajectory table")
    p.add_argument(
        "--frames", metavar="PARQUET", help="write the robot's frame log (the serial robot's)"
    )
    p.set_defaults(func=cmd_run)

    from .study.cli import register as register_study
    from .tune_cli import register as register_tune

    register_tune(sub)
    register_study(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if sys.stderr.isatty():  # a person waits: say so when kernels compile (not in pipes)
        announce_compiling(sys.stderr)
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        try:
            return int(args.func(args))
        except (FapfError, ValueError) as exc:
            print(f"fapf: error: {exc}", file=sys.stderr)
            return EXIT_USAGE


def _show_warning(message: Warning | str, *_: Any, **__: Any) -> None:
    """A warning as a command prints it: one line, without the source line that raised it."""
    print(f"fapf: warning: {message}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
