"""The mistakes a plugin author makes end in one line that says what to do (exit 2, no run folder).

(a) a wrong type, on the command line and inside a YAML option; (b) a local plugin file that fails to
import, and a run that then asks for its component; (c) an Optuna search over a key a variant mapping
(``runner.learners``) lacks. Where the line is not yet what it should be, a strict xfail records it.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import run_cli

BROKEN = (
    '"""Controller gpu_wander, which needs pycuda (not installed here)."""\n\nimport pycuda.autoinit  # noqa: F401\n'
)


def error_lines(result) -> list[str]:
    return [line for line in result.stderr.splitlines() if line.startswith("error:")]


def one_line(result, cwd: Path) -> str:
    """The run's one error line; it is the last line, exit 2, and no run folder was made."""
    errors = error_lines(result)
    assert result.returncode == 2 and len(errors) == 1, result
    assert result.stderr.strip().splitlines()[-1] == errors[0], result
    assert not list(cwd.glob("outputs/runs/*")), "a run folder was made before the error"
    return errors[0]


@pytest.fixture
def wide_mlp(tmp_path) -> Path:
    """A config folder with a controller option whose `hidden` has a wrong type."""
    option = tmp_path / "my_conf" / "controller" / "wide_mlp.yaml"
    option.parent.mkdir(parents=True)
    option.write_text("defaults:\n  - base_mlp\n  - _self_\nhidden: [10, wide]\n")
    return tmp_path


# ------------------------------------------------------------------------------------ (a) wrong types
@pytest.mark.parametrize("value", ["abc", "[10,wide]"])
def test_a_wrong_type_on_the_command_line_names_the_key(tmp_path, value):
    line = one_line(run_cli("experiment=demo", "controller=mlp", f"controller.hidden={value}", cwd=tmp_path), tmp_path)
    assert line.startswith("error: controller.hidden"), line


def test_a_wrong_type_in_a_yaml_option_is_one_line_naming_the_option(wide_mlp):
    line = one_line(
        run_cli("experiment=demo", "controller=wide_mlp", "hydra.searchpath=[file://my_conf]", cwd=wide_mlp), wide_mlp
    )
    assert "controller/wide_mlp" in line and "'wide'" in line, line


@pytest.mark.xfail(
    strict=True,
    reason="Hydra's composition error names the option's file and the value, not the "
    "key: 'In 'controller/wide_mlp': ValidationError raised while composing config: Value 'wide' ...'",
)
def test_a_wrong_type_in_a_yaml_option_names_the_key(wide_mlp):
    line = one_line(
        run_cli(
            "--cfg", "job", "experiment=demo", "controller=wide_mlp", "hydra.searchpath=[file://my_conf]", cwd=wide_mlp
        ),
        wide_mlp,
    )
    assert "controller.hidden" in line, line


# ------------------------------------------------------------------------------- (b) a broken plugin
@pytest.fixture
def broken(tmp_path) -> Path:
    (tmp_path / "broken_plugins").mkdir()
    (tmp_path / "broken_plugins" / "needs_gpu.py").write_text(BROKEN)
    return tmp_path


def test_a_plugin_that_fails_to_import_shows_its_error_in_the_runs_error_line(broken):
    result = run_cli(
        "experiment=demo",
        "controller.plugin=gpu_wander",
        "plugins.paths=[broken_plugins]",
        "runner.steps=5",
        cwd=broken,
    )
    line = one_line(result, broken)
    assert "unknown controller 'gpu_wander'" in line
    assert "needs_gpu.py (local folder) failed to load: ModuleNotFoundError: No module named 'pycuda'" in line
    assert "warning: plugin '" in result.stderr  # and the warning at load time, as before


def test_with_plugins_strict_the_import_error_is_the_error(broken):
    line = one_line(
        run_cli(
            "experiment=demo", "plugins.paths=[broken_plugins]", "plugins.strict=true", "runner.steps=5", cwd=broken
        ),
        broken,
    )
    assert "needs_gpu.py' from local folder failed to load: ModuleNotFoundError" in line


def test_the_registry_names_failed_plugins_in_its_unknown_component_error(broken):
    from framework.errors import UserError
    from framework.registry import load_registry

    with pytest.warns(UserWarning, match="failed to load"):
        registry = load_registry([broken / "broken_plugins"])
    with pytest.raises(
        UserError,
        match=r"unknown controller 'gpu_wander'.*needs_gpu.py \(local folder\) failed to "
        r"load: ModuleNotFoundError",
    ):
        registry.get("controller", "gpu_wander")


@pytest.mark.xfail(
    strict=True,
    reason="a group option base_<name> of a plugin that failed to load is 'no such "
    "option of controller' (the config loader's message), without the plugin's import error",
)
def test_a_base_option_of_a_plugin_that_failed_to_import_shows_its_error(broken):
    line = one_line(
        run_cli(
            "experiment=demo",
            "controller=base_gpu_wander",
            "plugins.paths=[broken_plugins]",
            "runner.steps=5",
            cwd=broken,
        ),
        broken,
    )
    assert "ModuleNotFoundError" in line, line


# --------------------------------------------------------------- (c) a key a variant mapping lacks
QUICK = ["runner.runs=1", "learner.generations=1", "learner.population=4", "task.steps=10", "runner.figure=false"]


def test_a_key_a_variant_mapping_lacks_is_one_line_in_a_run_and_a_basic_sweep(tmp_path):
    for args in (["--cfg", "job"], ["-m"]):
        result = run_cli(
            *args,
            "experiment=obstacle_avoidance_learners",
            "runner.learners.ga.mutation_probability=0.5,0.6"
            if args == ["-m"]
            else "runner.learners.ga.mutation_probability=0.5",
            *QUICK,
            cwd=tmp_path,
        )
        line = one_line(result, tmp_path)
        assert "runner.learners.ga.mutation_probability: no such key" in line and "+runner.learners.ga" in line, line


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="an Optuna trial's overrides are checked when the trial starts, and Hydra's "
    "own several-line message comes out ('Could not override ...', 'To append to your config use +...', "
    "'Key ... is not in struct', 'full_key:', 'object_type=dict'), after Hydra's DEBUG lines",
)
def test_an_optuna_search_over_a_key_a_variant_mapping_lacks_is_one_line(tmp_path):
    result = run_cli(
        "-m",
        "experiment=obstacle_avoidance_learners",
        "hydra/sweeper=optuna",
        "hydra.sweeper.n_trials=1",
        "objective=table.ga.mean",
        "runner.learners.ga.mutation_probability=interval(0.1,0.9)",
        *QUICK,
        cwd=tmp_path,
    )
    assert result.returncode == 2 and "mutation_probability" in result.stderr, result
    assert len(result.stderr.strip().splitlines()) == 1, result
