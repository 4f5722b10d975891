"""Discovery through real `fapf` entry points, including broken third-party distributions."""

import textwrap
import warnings

import pytest

from fapf_core.errors import PluginError, PluginWarning
from fapf_core.registry import Registry, get_registry


def test_builtins_come_from_the_fapf_distribution_entry_points():
    reg = get_registry()
    for kind, name in [
        ("planner", "apf"),
        ("planner", "mapf"),
        ("controller", "pid"),
        ("robot", "sim"),
    ]:
        info = reg.plugins[kind][name]
        assert info.distribution == "fapf"
        assert info.version


def test_unknown_name_lists_choices_with_suggestion():
    with pytest.raises(PluginError, match=r"did you mean 'mapf'"):
        get_registry().get("planner", "mapff")


def _fake_distribution(root, dist, module, source):
    """A real installed-distribution layout on sys.path: dist-info with an entry point."""
    info = root / f"{dist}-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[fapf]\nplugin = {module}\n")
    (root / f"{module}.py").write_text(textwrap.dedent(source))


def test_broken_plugins_warn_with_their_distribution_and_others_still_load(tmp_path, monkeypatch):
    _fake_distribution(tmp_path, "broken-import", "broken_import_mod", "import not_a_module\n")
    _fake_distribution(
        tmp_path,
        "bad-result",
        "bad_result_mod",
        """
        from fapf_core.hookspecs import hookimpl
        @hookimpl
        def fapf_planners():
            return [42]
    """,
    )
    _fake_distribution(
        tmp_path,
        "dupe-name",
        "dupe_name_mod",
        """
        from fapf_core.hookspecs import hookimpl
        from fapf_plugins.planners.apf import ModifiedAPF
        class Copy(ModifiedAPF):
            name = "mapf"
        @hookimpl
        def fapf_planners():
            return [Copy]
    """,
    )
    _fake_distribution(
        tmp_path,
        "raises-in-hook",
        "raises_mod",
        """
        from fapf_core.hookspecs import hookimpl
        @hookimpl
        def fapf_controllers():
            raise RuntimeError("boom")
    """,
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    reg = Registry()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        reg.load_entry_points()
    messages = [str(w.message) for w in caught if issubclass(w.category, PluginWarning)]
    for dist in ("broken-import", "bad-result", "dupe-name", "raises-in-hook"):
        assert any(repr(dist) in m for m in messages), (dist, messages)
    assert reg.plugins["planner"]["mapf"].distribution == "fapf"
    assert {"apf", "mapf"} <= set(reg.names("planner"))
    assert "pid" in reg.names("controller")


def test_fapf_plugins_env_restricts_autoload(tmp_path, monkeypatch):
    _fake_distribution(tmp_path, "broken-import", "broken_import_mod2", "import not_a_module\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    reg = Registry()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        reg.load_entry_points({"fapf"})
    assert "mapf" in reg.names("planner")


PLUGIN_AUTHOR_IMPORTS = [
    "fapf_core.interfaces",
    "fapf_core.params",
    "fapf_core.study.executor",
    "fapf_core.study.sources",
    "fapf_plugins.planners",
    "fapf_plugins.controllers",
    "fapf_plugins.optimizers",
    "fapf_plugins.robots",
    "fapf_plugins.executors",
    "fapf_plugins.scenarios",
]


@pytest.mark.parametrize("module", PLUGIN_AUTHOR_IMPORTS)
def test_each_base_and_builtin_plugin_module_imports_on_its_own(module):
    """What a plugin author imports first must import in a fresh interpreter (no import
    cycle that only works when the registry happened to be imported before)."""
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-c", f"import {module}"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
