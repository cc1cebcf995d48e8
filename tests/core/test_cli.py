"""The `embodied` command end to end: runs, previews, sweeps, failures, resume, and bad input."""

import pytest

from tests.conftest import read_json


def test_run_writes_manifest_status_and_metrics(cli, toy_args, tmp_path):
    out = tmp_path / "run"
    result = cli(*toy_args, "seed=3", f"hydra.run.dir={out}")
    assert result.returncode == 0, result
    assert read_json(out / "status.json")["status"] == "COMPLETED"
    manifest = read_json(out / "manifest.json")
    assert manifest["seed"] == 3 and manifest["packages"]["hydra-core"].startswith("1.3")
    assert {"name", "platform", "cpus"} <= set(manifest["host"])
    assert read_json(out / "metrics.json")["seed"] == 3
    assert not list(out.glob(".*.tmp")), "a temporary file was left behind"


def test_same_config_and_seed_give_identical_metrics(cli, toy_args, tmp_path):
    for name in ("a", "b"):
        assert cli(*toy_args, "seed=5", f"hydra.run.dir={tmp_path / name}").returncode == 0
    assert (tmp_path / "a" / "metrics.json").read_bytes() == (tmp_path / "b" / "metrics.json").read_bytes()
    assert cli(*toy_args, "seed=6", f"hydra.run.dir={tmp_path / 'c'}").returncode == 0
    assert read_json(tmp_path / "a" / "metrics.json") != read_json(tmp_path / "c" / "metrics.json")


def test_cfg_job_previews_without_running(cli, toy_args, tmp_path):
    result = cli(
        "--cfg",
        "job",
        *toy_args,
        "controller=oscillator",
        "controller.frequency=2.0",
        f"hydra.run.dir={tmp_path / 'p'}",
    )
    assert result.returncode == 0, result
    assert "frequency: 2.0" in result.stdout and "plugin: oscillator" in result.stdout
    assert not (tmp_path / "p").exists()


def test_external_plugin_is_selectable_with_its_options(cli, toy_args, tmp_path):
    out = tmp_path / "run"
    result = cli(*toy_args, "controller=oscillator", "controller.frequency=2.0", f"hydra.run.dir={out}")
    assert result.returncode == 0, result
    controller = read_json(out / "metrics.json")["controller"]
    assert controller["class"] == "Oscillator" and controller["frequency"] == 2.0
    assert controller["n_params"] == 4  # a phase and an offset per output, of the runner's two
    refused = cli(*toy_args, "controller=oscillator", "+controller.n_outputs=3", f"hydra.run.dir={tmp_path / 'r'}")
    assert refused.returncode == 2 and "unknown parameter 'n_outputs'" in refused.stderr  # the runner's, not a setting


def test_plugins_command_lists_components_with_parameters(cli):
    result = cli("plugins", "--kind", "controller")
    assert result.returncode == 0, result
    assert "oscillator  [embodied-hello]" in result.stdout
    assert "frequency: float = 0.5" in result.stdout


@pytest.mark.parametrize(
    "overrides, message",
    [
        (["+runner.plugin=tyo"], "unknown runner 'tyo'.*Did you mean 'toy'"),
        (["+runner.plugin=toy", "+runner.steps=many"], "runner.*steps"),
        (["+runner.plugin=toy", "+runner.stpes=3"], "unknown parameter 'stpes'.*Did you mean 'steps'"),
        (["+runner.plugin=toy", "sed=3"], "sed: no such key. Did you mean 'seed'"),
        (["+runner.plugin=toy", "controller=nonexistent"], "nonexistent"),
        (["+runner.plugin=toy", "seed=abc"], "seed"),
    ],
    ids=["unknown-plugin", "wrong-type", "unknown-key", "unknown-root-key", "unknown-group-option", "bad-seed"],
)
def test_bad_input_is_one_clear_message_and_exit_2(cli, tmp_path, overrides, message):
    import re

    from tests.conftest import FIXTURE_PLUGINS

    result = cli(f"plugins.paths=[{FIXTURE_PLUGINS}]", *overrides, f"hydra.run.dir={tmp_path / 'r'}")
    assert result.returncode == 2, result
    assert re.search(message, result.stderr), result
    assert "Traceback" not in result.stderr


def test_missing_plugin_folder_is_bad_input(cli, tmp_path):
    result = cli(f"plugins.paths=[{tmp_path / 'nowhere'}]", "+runner.plugin=toy", f"hydra.run.dir={tmp_path / 'r'}")
    assert result.returncode == 2 and "is not a folder" in result.stderr, result


def test_user_error_inside_a_run_exits_2_without_traceback(cli, toy_args, tmp_path):
    out = tmp_path / "r"
    result = cli(*toy_args, "+runner.user_error_on_seed=0", f"hydra.run.dir={out}")
    assert result.returncode == 2 and "toy user error" in result.stderr and "Traceback" not in result.stderr, result
    assert read_json(out / "status.json")["status"] == "FAILED"


def test_crash_inside_a_run_is_recorded_with_its_traceback(cli, toy_args, tmp_path):
    out = tmp_path / "r"
    result = cli(*toy_args, "+runner.fail_on_seed=0", f"hydra.run.dir={out}")
    assert result.returncode == 1 and "toy failure on seed 0" in result.stderr and "Traceback" not in result.stderr, (
        result
    )
    status = read_json(out / "status.json")
    assert status["status"] == "FAILED" and "RuntimeError" in status["error"] and "Traceback" in status["traceback"]
    full = cli(*toy_args, "+runner.fail_on_seed=0", f"hydra.run.dir={out}", env={"HYDRA_FULL_ERROR": "1"})
    assert "Traceback" in full.stderr


@pytest.mark.parametrize("launcher", ["basic", "joblib"])
def test_sweep_with_a_failing_job_finishes_the_others_and_summarises(cli, toy_args, tmp_path, launcher):
    sweep = tmp_path / "sweep"
    result = cli(
        "-m",
        *toy_args,
        "+runner.fail_on_seed=2",
        "seed=range(4)",
        f"hydra.sweep.dir={sweep}",
        f"hydra/launcher={launcher}",
    )
    assert result.returncode == 1, result
    assert "job 2: error: RuntimeError: toy failure on seed 2" in result.stderr
    statuses = [read_json(sweep / str(i) / "status.json")["status"] for i in range(4)]
    assert statuses == ["COMPLETED", "COMPLETED", "FAILED", "COMPLETED"]
    summary = (sweep / "summary.csv").read_text().splitlines()
    assert len(summary) == 5 and "FAILED" in summary[3] and "toy failure" in summary[3]
    assert "3 of 4 jobs completed" in (sweep / "summary.md").read_text()


def test_sweep_declared_in_an_experiment_file_runs_every_job(cli, tmp_path):
    from tests.conftest import FIXTURE_CONF, FIXTURE_PLUGINS

    sweep = tmp_path / "sweep"
    result = cli(
        "-m",
        f"hydra.searchpath=[file://{FIXTURE_CONF}]",
        f"plugins.paths=[{FIXTURE_PLUGINS}]",
        "experiment=toy_sweep",
        f"hydra.sweep.dir={sweep}",
    )
    assert result.returncode == 0, result
    assert [read_json(sweep / str(i) / "metrics.json")["seed"] for i in range(2)] == [7, 8]
    assert "2 of 2 jobs completed" in (sweep / "summary.md").read_text()
    import shutil

    shutil.rmtree(sweep / "1")  # resume needs the sweep's own search path to find the experiment again
    resumed = cli("resume", str(sweep))
    assert resumed.returncode == 0 and read_json(sweep / "1" / "metrics.json")["seed"] == 8, resumed


@pytest.mark.campaign  # a kill, race or resume campaign: make test-campaign (make test stays under 10 minutes)
def test_resume_reruns_only_failed_and_missing_jobs(cli, toy_args, tmp_path):
    sweep, marker = tmp_path / "sweep", tmp_path / "fail-"
    (tmp_path / "fail-1").touch()
    result = cli("-m", *toy_args, f"+runner.fail_marker={marker}", "seed=range(3)", f"hydra.sweep.dir={sweep}")
    assert result.returncode == 1, result
    kept = (sweep / "0" / "metrics.json").stat().st_mtime_ns
    first_job2 = (sweep / "2" / "metrics.json").read_bytes()
    import shutil

    shutil.rmtree(sweep / "2")  # a job that never ran
    still_failing = cli("resume", str(sweep))
    assert still_failing.returncode == 1, still_failing
    assert (sweep / "2" / "metrics.json").read_bytes() == first_job2
    (tmp_path / "fail-1").unlink()
    result = cli("resume", str(sweep))
    assert result.returncode == 0, result
    assert "resuming 1 job(s)" in result.stderr
    assert (sweep / "0" / "metrics.json").stat().st_mtime_ns == kept, "a completed job was rerun"
    assert "3 of 3 jobs completed" in (sweep / "summary.md").read_text()


def test_resume_of_a_folder_that_is_no_sweep(cli, tmp_path):
    result = cli("resume", str(tmp_path))
    assert result.returncode == 2 and "is neither a sweep folder" in result.stderr, result


def test_plugin_failing_at_import_is_a_warning_and_the_run_goes_on(cli, tmp_path):
    from tests.conftest import FIXTURE_PLUGINS

    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "needs_gpu.py").write_text("import a_package_that_is_not_installed\n")
    args = [f"plugins.paths=[{FIXTURE_PLUGINS},{broken}]", "+runner.plugin=toy"]
    result = cli(*args, f"hydra.run.dir={tmp_path / 'r'}")
    assert result.returncode == 0, result
    assert (
        "warning: plugin '" in result.stderr
        and "needs_gpu.py' from local folder failed to load: ModuleNotFoundError" in result.stderr
    )
    strict = cli(*args, "plugins.strict=true", f"hydra.run.dir={tmp_path / 's'}")
    assert strict.returncode == 2 and "plugins.strict=true" in strict.stderr and "Traceback" not in strict.stderr, (
        strict
    )


def test_no_experiment_lists_the_experiments(cli, tmp_path):
    result = cli(f"hydra.run.dir={tmp_path / 'r'}")
    assert result.returncode == 2, result
    assert "nothing to run: choose an experiment" in result.stderr and "Traceback" not in result.stderr
