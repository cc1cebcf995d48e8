"""The registry: built-in, entry-point and local-folder plugins; errors that name what went wrong."""

import textwrap
import warnings

import pytest

from framework.errors import PluginError, UserError
from framework.registry import PluginLoadWarning, load_registry
from tests.conftest import FIXTURE_PLUGINS


def write_plugin(folder, name, body):
    path = folder / f"{name}.py"
    path.write_text(textwrap.dedent(body))
    return path


def test_local_folder_plugins_are_registered_with_schema_and_description():
    registry = load_registry([FIXTURE_PLUGINS])
    component = registry.get("runner", "toy")
    assert component.description.startswith("Sums seeded random numbers")
    assert ("steps", "int", 10) in component.parameters()
    assert component.distribution.startswith("local")


def test_unknown_name_lists_choices_and_suggests_the_closest():
    registry = load_registry([FIXTURE_PLUGINS])
    with pytest.raises(UserError, match=r"unknown runner 'tyo'.*available: .*toy.*Did you mean 'toy'\?"):
        registry.get("runner", "tyo")


def test_unknown_kind_is_reported_with_the_kinds():
    registry = load_registry([FIXTURE_PLUGINS])
    with pytest.raises(UserError, match=r"no component kind 'controler'.*Did you mean 'controller'"):
        registry.get("controler", "x")


def test_duplicate_name_is_an_error_naming_both_modules(tmp_path):
    body = """
        from framework.hookspecs import hookimpl
        from framework.interfaces import Runner

        class Again(Runner):
            '''A second runner called toy.'''
            def run(self, ctx):
                return {}

        @hookimpl
        def register_components(register):
            register("runner", "toy", Again)
    """
    write_plugin(tmp_path, "again", body)
    with pytest.raises(PluginError, match=r"duplicate runner 'toy'.*toy.*again"):
        load_registry([FIXTURE_PLUGINS, tmp_path])


def test_plugin_failing_at_import_warns_and_the_rest_load(tmp_path):
    write_plugin(tmp_path, "broken", "raise ImportError('needs a package that is not installed')\n")
    with pytest.warns(PluginLoadWarning, match=r"plugin '.*broken.py' from local folder failed to load: ImportError"):
        registry = load_registry([FIXTURE_PLUGINS, tmp_path])
    assert registry.get("runner", "toy")
    assert registry.failed and "needs a package" in registry.failed[0][2]


def test_strict_mode_makes_an_import_failure_an_error(tmp_path):
    write_plugin(tmp_path, "broken", "raise ImportError('boom')\n")
    with pytest.raises(PluginError, match="broken.py.*boom.*strict"):
        load_registry([tmp_path], strict=True)


def test_missing_plugin_folder_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match="is not a folder"):
        load_registry([tmp_path / "nowhere"])


def test_entry_point_plugin_is_discovered():
    registry = load_registry()
    component = registry.get("controller", "oscillator")
    assert component.distribution == "embodied-hello"
    assert component.module == "embodied_hello.plugin"


def test_env_switches_select_and_disable_entry_points(monkeypatch):
    monkeypatch.setenv("EMBODIED_DISABLE_PLUGINS", "hello")
    assert "oscillator" not in load_registry().names("controller")
    monkeypatch.delenv("EMBODIED_DISABLE_PLUGINS")
    monkeypatch.setenv("EMBODIED_LOAD_PLUGINS", "")
    assert "oscillator" not in load_registry().names("controller")
    monkeypatch.setenv("EMBODIED_LOAD_PLUGINS", "hello")
    assert "oscillator" in load_registry().names("controller")


def test_trace_switch_prints_hook_calls(monkeypatch, capsys):
    monkeypatch.setenv("EMBODIED_TRACE_PLUGINS", "1")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        load_registry([FIXTURE_PLUGINS])
    assert "register_components" in capsys.readouterr().err


def test_builtins_are_entry_points_of_the_projects_own_distribution(monkeypatch):
    registry = load_registry()
    world = registry.get("world", "batched")
    assert world.distribution == "embodied-agents" and world.module.startswith("plugins.worlds")
    monkeypatch.setenv("EMBODIED_LOAD_PLUGINS", "hello")  # selects other distributions' plugins only
    assert "batched" in load_registry().names("world")
    monkeypatch.setenv("EMBODIED_DISABLE_PLUGINS", "worlds")  # pluggy's blocking, built-ins included
    assert "batched" not in load_registry().names("world")


def test_the_core_imports_no_concrete_plugin():
    import ast

    from tests.conftest import ROOT

    offenders = []
    for path in (ROOT / "framework").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            offenders += [f"{path.relative_to(ROOT)}: {n}" for n in names if n == "plugins" or n.startswith("plugins.")]
    assert not offenders, offenders
