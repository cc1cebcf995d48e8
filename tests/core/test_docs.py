"""The plugin guide (docs/writing-a-plugin.md) runs as written.

Every ``# file:`` block of the guide is written into a working folder laid out as the guide says
(``my_plugins/``, ``my_conf/``, ``tests/``, ``arenas/``, ``my-plugins/``); its ``tests/test_*.py`` files
are run; every ``$ embodied`` line of a ``console`` block is run from that folder, and the lines below
it (if any) must appear in its output, in order (``...`` skips lines, ``<...>`` stands for any text,
whitespace is not significant). A trailing ``# exit N`` is the exit code the command must end with
(default 0); ``# Ctrl-C while job N runs`` sends SIGINT once job N of the sweep has started.
``<project>`` in a command stands for the project's folder.

The sections "A sensor" and "A robot" are run by tests/world/test_mount_docs.py.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from tests.conftest import ROOT, read_json, run_cli

GUIDE = ROOT / "docs" / "writing-a-plugin.md"
RUN_ELSEWHERE = ("A sensor", "A robot")  # tests/world/test_mount_docs.py
FILE = re.compile(r"\A(?:# @package \S+\n)?# file: (\S+)\n")


def sections() -> dict[str, str]:
    """Section title (without ``## ``) -> its text."""
    parts = re.split(r"^## (.+)$", GUIDE.read_text(), flags=re.M)
    return {title.strip(): body for title, body in zip(parts[1::2], parts[2::2])}


def blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", text, flags=re.S | re.M)


def write_files(folder: Path) -> dict[str, Path]:
    """Every ``# file:`` block of the guide (python, yaml, toml), written under ``folder``."""
    written = {}
    for language in ("python", "yaml", "toml"):
        for block in blocks(GUIDE.read_text(), language):
            target = FILE.match(block)
            if target:
                path = folder / target.group(1)
                assert target.group(1) not in written, f"two blocks write {target.group(1)}"
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(block)
                written[target.group(1)] = path
    return written


@dataclass
class Command:
    line: str
    args: list[str]
    exit: int = 0
    interrupt_job: int | None = None
    shows: list[str] = field(default_factory=list)


def commands(title: str) -> list[Command]:
    found: list[Command] = []
    for block in blocks(sections()[title], "console"):
        for line in block.splitlines():
            if line.startswith("$ "):
                words = shlex.split(line[2:], comments=True)
                assert words[0] == "embodied", line
                comment = line.split("#", 1)[1] if "#" in line else ""
                code = re.search(r"exit (\d+)", comment)
                job = re.search(r"Ctrl-C while job (\d+) runs", comment)
                found.append(
                    Command(line, words[1:], int(code.group(1)) if code else 0, int(job.group(1)) if job else None)
                )
            elif found:
                found[-1].shows.append(line)
    return found


def assert_shows(expected: list[str], output: str) -> None:
    """Each expected line (``...`` skipped) matches a line of ``output``, in order."""
    lines = [" ".join(line.split()) for line in output.splitlines()]
    at = 0
    for want in expected:
        if want.strip() == "...":
            continue
        pattern = ".+".join(re.escape(" ".join(part.split())) for part in re.split(r"<[^<>]+>", want))
        while at < len(lines) and not re.fullmatch(pattern, lines[at]):
            at += 1
        assert at < len(lines), f"the guide shows {want!r}; the command printed:\n{output}"
        at += 1


def new_folders(cwd: Path, before: set[Path], kind: str) -> list[Path]:
    return sorted(set((cwd / "outputs" / kind).glob("*")) - before)


def folders(cwd: Path, kind: str) -> set[Path]:
    return set((cwd / "outputs" / kind).glob("*"))


def run(command: Command, cwd: Path, env: dict | None = None):
    """Run one guide command; return (result, new run folders, new sweep folders)."""
    runs, sweeps = folders(cwd, "runs"), folders(cwd, "sweeps")
    result = run_cli(*(arg.replace("<project>", str(ROOT)) for arg in command.args), cwd=cwd, env=env)
    assert result.returncode == command.exit, (command.line, result)
    assert_shows(command.shows, result.stdout + result.stderr)
    return result, new_folders(cwd, runs, "runs"), new_folders(cwd, sweeps, "sweeps")


def run_guide_tests(folder: Path, monkeypatch, titles: list[str]) -> list[str]:
    """Execute the ``tests/test_*.py`` blocks of these sections, from ``folder``; the tests that ran."""
    monkeypatch.chdir(folder)
    ran = []
    for title in titles:
        for block in blocks(sections()[title], "python"):
            target = FILE.match(block)
            assert target, f"{title}: every python block names its file"
            if not Path(target.group(1)).name.startswith("test_"):
                continue
            scope = {"__name__": Path(target.group(1)).stem}
            exec(compile(block, str(folder / target.group(1)), "exec"), scope)
            for name, test in list(scope.items()):
                if name.startswith("test_") and callable(test):
                    test()
                    ran.append(name)
    return ran


@pytest.fixture
def guide(tmp_path) -> Path:
    write_files(tmp_path)
    return tmp_path


# ------------------------------------------------------------------------------------------ the guide
def test_every_command_and_block_is_run_here_or_in_the_mount_docs():
    tested_here = {
        "A controller",
        "The config convention",
        "Seeds",
        "An arena",
        "A runner",
        "A task",
        "A layer",
        "A learner",
        "A localizer",
        "A motion planner",
        "A task planner",
        "A world",
        "A mapper",
        "Conformance checks",
        "Shipping config groups",
        "Exit codes and errors",
        "The mistakes a plugin author makes",
    }
    for title, text in sections().items():
        if title in RUN_ELSEWHERE:
            continue
        assert title in tested_here, f"section {title!r} is not run by this test"
        for block in blocks(text, "python"):
            assert FILE.match(block), f"{title}: a python block that names no file is never run"
    assert {c.line for t in tested_here for c in commands(t)}  # the parser found the commands


def test_the_guides_own_tests_pass(guide, monkeypatch):
    ran = run_guide_tests(
        guide,
        monkeypatch,
        [
            "Seeds",
            "An arena",
            "A task",
            "A layer",
            "A learner",
            "A localizer",
            "A motion planner",
            "A task planner",
            "A world",
            "A mapper",
            "Conformance checks",
        ],
    )
    assert ran == [
        "test_the_random_turns_follow_the_seed",
        "test_a_component_that_draws_needs_a_seed",
        "test_the_lab_in_metres",
        "test_a_map_is_found_in_the_engines_map_folder",
        "test_the_dock_task_meets_the_task_contract",
        "test_standing_still_in_the_dock_earns_one_per_step",
        "test_go_home_under_obstacle_avoidance_reaches_home_without_a_crash",
        "test_the_hill_climber_meets_the_learner_contract",
        "test_odometry_only_meets_the_localizer_contract",
        "test_dijkstra_meets_the_planner_contract_and_agrees_with_value_iteration",
        "test_restarts_meets_the_task_planner_contract_and_beats_greedy",
        "test_boxes_meets_the_world_contract_and_follows_the_seed",
        "test_the_counting_mapper_sees_the_wall_in_front",
        "test_wander_meets_the_controller_contract",
        "test_random_turns_for_the_whole_batch_make_rows_depend_on_each_other",
        "test_the_compass_meets_the_sensor_contract_on_two_robots",
    ]


@pytest.mark.campaign  # a long end-to-end run: make test-campaign (make test stays under 10 minutes)
def test_a_controller_and_the_config_convention(guide):
    listing, cfg, typo, demo = commands("A controller") + commands("The config convention")
    assert listing.args[0] == "plugins" and "--cfg" in cfg.args and "--cfg" in typo.args
    run(listing, guide)
    result, _, _ = run(cfg, guide)
    assert OmegaConf.create(result.stdout)["noise"] == 0.1
    result, runs, _ = run(typo, guide)
    assert result.stdout == "" and len(result.stderr.strip().splitlines()) == 1 and not runs  # nothing ran
    _, runs, _ = run(demo, guide)
    assert [r.name.split("_", 2)[-1] for r in runs] == ["demo"]
    assert (runs[0] / "figures" / "trajectory.png").exists()
    assert read_json(runs[0] / "metrics.json")["steps"] == 100
    assert "plugin: wander" in (runs[0] / ".hydra" / "config.yaml").read_text()
    # the same typo as a new key (+): refused by the schema check before the run starts
    added = [a for a in demo.args if not a.startswith("controller.")] + ["+controller.gian=2"]
    result = run_cli(*added, cwd=guide)
    assert result.returncode == 2 and "Did you mean 'gain'" in result.stderr, result
    assert len(folders(guide, "runs")) == 1


def test_an_arena(guide):
    (command,) = commands("An arena")
    _, runs, _ = run(command, guide)
    metrics = read_json(runs[0] / "metrics.json")
    assert metrics["arena"] == "lab" and metrics["zones"] == ["dock", "goal"] and metrics["steps"] == 20


def test_a_task_evolved_by_config(guide):
    (command,) = commands("A task")
    _, runs, _ = run(command, guide)
    metrics = read_json(runs[0] / "metrics.json")
    assert metrics["runs"] == 1 and metrics["generations"] == [3]
    assert 0 <= metrics["fitness_best_mean"] <= 2 * 50  # 2 trials x 50 steps, at most 1 each
    assert (runs[0] / "run0" / "best_params.npy").is_file() and (runs[0] / "table.md").is_file()


@pytest.mark.campaign  # a long end-to-end run: make test-campaign (make test stays under 10 minutes)
def test_a_runner_run_a_sweep_and_an_optuna_search(guide):
    single, sweep, optuna = commands("A runner")
    _, runs, _ = run(single, guide)
    assert read_json(runs[0] / "metrics.json")["steps"] == 50
    assert 0 < read_json(runs[0] / "metrics.json")["coverage"] <= 1
    assert len(read_json(runs[0] / "coverage.json")["per_episode"]) == 4
    assert (runs[0] / "figures" / "coverage.png").exists()

    _, _, (folder,) = run(sweep, guide)
    assert folder.name.endswith("_coverage")
    assert [read_json(folder / str(i) / "manifest.json")["seed"] for i in range(2)] == [1, 2]
    assert "2 of 2 jobs completed" in (folder / "summary.md").read_text()
    report = (folder / "coverage.md").read_text().splitlines()  # report_sweep
    assert len(report) == 2 + 2 and all("seed=" in line for line in report[2:])

    _, _, (folder,) = run(optuna, guide)
    best = OmegaConf.load(folder / "optimization_results.yaml")
    found = [read_json(folder / str(i) / "metrics.json")["coverage"] for i in range(2)]
    assert best.best_value == max(found) and 0 <= best.best_params["controller.noise"] <= 0.5
    # an Optuna sweep is a sweep like the others: multirun.yaml, the best job named, the runner's report
    assert (folder / "multirun.yaml").is_file() and (folder / "coverage.md").is_file()
    assert "Best coverage" in (folder / "summary.md").read_text()


# ------------------------------------------------------------------------------------------ the roles
@pytest.mark.slow
def test_a_learner_swapped_into_experiment_1(guide):
    (command,) = commands("A learner")
    _, runs, _ = run(command, guide)
    config = OmegaConf.load(runs[0] / ".hydra" / "config.yaml")
    assert config.learner.plugin == "hill_climb" and config.controller.plugin == "rbf"  # experiment 1's controller
    assert read_json(runs[0] / "metrics.json")["generations"] == [3]
    assert (runs[0] / "checkpoints" / "run0.npz").is_file()  # its state_dict, stored without pickles


@pytest.mark.campaign  # a long end-to-end run: make test-campaign (make test stays under 10 minutes)
@pytest.mark.slow
def test_a_localizer_added_to_table_2_1(guide):
    (command,) = commands("A localizer")
    _, runs, _ = run(command, guide)
    errors = read_json(runs[0] / "metrics.json")["error_cm"]
    assert {"dead_reckoning", "odometry_only", "mcl_landmarks"} <= set(errors)
    assert 0 <= errors["odometry_only"] < 100
    assert "| odometry_only | known |" in (runs[0] / "table.md").read_text()


@pytest.mark.campaign  # a long end-to-end run: make test-campaign (make test stays under 10 minutes)
@pytest.mark.slow
def test_a_motion_planner_in_plan(guide):
    dijkstra, reference = commands("A motion planner")
    _, (mine,), _ = run(dijkstra, guide)
    _, (theirs,), _ = run(reference, guide)
    assert OmegaConf.load(mine / ".hydra" / "config.yaml").planner.plugin == "dijkstra"
    mine, theirs = read_json(mine / "metrics.json"), read_json(theirs / "metrics.json")
    assert mine["sweeps"] == 1 and mine["path_length_m"] == pytest.approx(theirs["path_length_m"])


def test_a_task_planner_in_route(guide):
    (command,) = commands("A task planner")
    _, runs, _ = run(command, guide)
    metrics = read_json(runs[0] / "metrics.json")
    assert (metrics["planner"], metrics["planner_family"], metrics["instance"]) == ("restarts", "heuristic", "w7_c3")
    assert read_json(runs[0] / "plan.json")["cost"] <= metrics["greedy_cost"]


def test_a_world_by_config(guide):
    (command,) = commands("A world")
    _, runs, _ = run(command, guide)
    metrics = read_json(runs[0] / "metrics.json")
    assert metrics["arena"] == "boxes_3" and metrics["steps"] == 20


def test_a_mapper_in_build_map(guide):
    (command,) = commands("A mapper")
    _, runs, _ = run(command, guide)
    metrics = read_json(runs[0] / "metrics.json")
    assert OmegaConf.load(runs[0] / ".hydra" / "config.yaml").runner.mapper.plugin == "counting"
    assert metrics["resolution"] == 0.01 and metrics["cells_occupied"] > 0 and metrics["free_correct"] > 0.9
    assert (runs[0] / "map.yaml").is_file()


def test_the_mistakes_a_plugin_author_makes_are_one_line(guide):
    wrong_type, broken, optuna = commands("The mistakes a plugin author makes")
    lines = {}
    for name, command in (("wrong_type", wrong_type), ("broken", broken)):
        result, runs, _ = run(command, guide)
        errors = [line for line in result.stderr.splitlines() if line.startswith("error:")]
        assert len(errors) == 1 and result.stderr.strip().splitlines()[-1] == errors[0] and not runs, result
        lines[name] = errors[0]
    assert lines["wrong_type"].startswith("error: controller.hidden: ")
    assert (
        "needs_gpu.py (local folder) failed to load: ModuleNotFoundError: No module named 'pycuda'" in lines["broken"]
    )


@pytest.mark.campaign  # a long end-to-end run: make test-campaign (make test stays under 10 minutes)
@pytest.mark.slow
def test_an_optuna_search_over_a_key_a_variant_mapping_lacks(guide):
    *_, optuna = commands("The mistakes a plugin author makes")
    _, _, (folder,) = run(optuna, guide)
    best = OmegaConf.load(folder / "optimization_results.yaml")
    assert 0.1 <= best.best_params["+runner.learners.ga.mutation_probability"] <= 0.9


# ------------------------------------------------------------------------------------------ packaged
@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The guide's package, built from its folders as "Shipping config groups" says and installed into
    a folder of its own; and a working folder with nothing of the guide in it."""
    root = tmp_path_factory.mktemp("package")
    files = write_files(root)
    package = root / "my-plugins" / "my_plugins"
    shutil.copytree(root / "my_plugins", package)
    shutil.copytree(root / "my_conf", package / "conf")
    for folder in (package, package / "conf"):
        (folder / "__init__.py").write_text("")
    assert "my-plugins/pyproject.toml" in files
    site = root / "site"
    if importlib.util.find_spec("setuptools") is not None:  # offline: the build backend must be here already
        pip = subprocess.run(
            [
                sys.executable,
                "-m",
                "pip",
                "install",
                "--quiet",
                "--no-deps",
                "--no-build-isolation",
                "--no-index",
                "--target",
                str(site),
                str(root / "my-plugins"),
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert pip.returncode == 0, pip.stderr
    else:  # what pip would install: the package and a dist-info with the pyproject's entry points
        project = tomllib.loads(files["my-plugins/pyproject.toml"].read_text())["project"]
        shutil.copytree(package, site / "my_plugins")
        info = site / f"{project['name'].replace('-', '_')}-{project['version']}.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(
            f"Metadata-Version: 2.1\nName: {project['name']}\nVersion: {project['version']}\n"
        )
        (info / "entry_points.txt").write_text(
            "".join(
                f"[{group}]\n" + "".join(f"{name} = {value}\n" for name, value in points.items()) + "\n"
                for group, points in project["entry-points"].items()
            )
        )
    user = root / "user"
    user.mkdir()
    return user, {"PYTHONPATH": str(site)}


@pytest.mark.campaign  # a long end-to-end run: make test-campaign (make test stays under 10 minutes)
def test_shipping_config_groups(installed):
    user, env = installed
    searchpath, tiny_room, oscillator = commands("Shipping config groups")
    run(searchpath, user, env)
    _, runs, _ = run(tiny_room, user, env)
    config = OmegaConf.load(runs[0] / ".hydra" / "config.yaml")
    assert (config.robot.plugin, config.world.name, config.controller.plugin, config.runner.plugin) == (
        "tiny",
        "room",
        "wander",
        "coverage",
    )
    assert read_json(runs[0] / "metrics.json")["steps"] == 50
    run(oscillator, user)  # examples/embodied-hello, installed with the project
    listing = run_cli("plugins", "--kind", "robot", cwd=user, env=env)
    assert "tiny  [my-plugins]" in listing.stdout, listing


def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # a background job's children inherit SIGINT ignored


@pytest.mark.campaign  # a long end-to-end run: make test-campaign (make test stays under 10 minutes)
def test_exit_codes_and_resume(installed):
    user, env = installed
    bad_value, run_value, bug, interrupted, resume = commands("Exit codes and errors")
    result, runs, _ = run(bad_value, user, env)
    assert not runs and len(result.stderr.strip().splitlines()) == 1  # the schema's range: before any folder
    _, runs, _ = run(run_value, user, env)
    assert read_json(runs[0] / "status.json")["user_error"] is True
    _, runs, _ = run(bug, user, env)
    status = read_json(runs[0] / "status.json")
    assert status["status"] == "FAILED" and "ComponentError" in status["traceback"]

    assert interrupted.interrupt_job == 1 and interrupted.exit == 130
    process = subprocess.Popen(
        [sys.executable, "-m", "framework.cli", *interrupted.args],
        cwd=user,
        env={**os.environ, "EMBODIED_NO_PROGRESS": "1", **env},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,
    )
    try:
        deadline = time.monotonic() + 120
        while not list(user.glob("outputs/sweeps/*_tiny_room/1/status.json")):
            assert process.poll() is None and time.monotonic() < deadline, process.communicate()
            time.sleep(0.02)
        # at once: job 1's 3000 steps took under the 0.5 s this test once slept on a quiet machine (CI saw it
        # COMPLETED); a signal at any moment of a job is handled (tests/core/test_resume.py)
        assert process.poll() is None, "the sweep ended before it was interrupted"
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 130, err
    (sweep,) = user.glob("outputs/sweeps/*_tiny_room")
    assert [read_json(sweep / str(i) / "status.json")["status"] for i in range(2)] == ["COMPLETED", "INTERRUPTED"]
    kept = (sweep / "0" / "metrics.json").stat().st_mtime_ns

    assert "outputs/sweeps/<time>_tiny_room" in resume.args
    resume.args = [str(sweep.relative_to(user)) if a == "outputs/sweeps/<time>_tiny_room" else a for a in resume.args]
    result, _, _ = run(resume, user, env)
    assert "resuming 1 job(s)" in result.stderr
    assert "2 of 2 jobs completed" in (sweep / "summary.md").read_text()
    assert (sweep / "0" / "metrics.json").stat().st_mtime_ns == kept
    assert read_json(sweep / "1" / "metrics.json")["steps"] == 3000
