"""The README documents every hook and every command-line option a user can reach."""

import argparse

from fapf_testing import ROOT

from fapf_core import hookspecs
from fapf_core.cli import build_parser

README = (ROOT / "README.md").read_text()


def _options(parser: argparse.ArgumentParser, path: str = "fapf"):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield f"{path} {name}", None
                yield from _options(sub, f"{path} {name}")
        elif action.option_strings and action.dest not in ("help", "version"):
            yield path, max(action.option_strings, key=len)


def test_every_hook_is_documented():
    for hook in hookspecs.KINDS:
        assert f"`{hook}`" in README, hook


def test_every_cli_command_and_option_is_documented():
    missing = []
    for command, option in _options(build_parser()):
        if option is None:
            if f"`{command}" not in README:
                missing.append(command)
        elif option not in README:
            missing.append(f"{command} {option}")
    assert not missing, f"undocumented in README.md: {missing}"
