"""The README runs as written: every ``embodied`` command in it (its code blocks and its inline code) is run
here, from a fresh folder, at the experiment's reduced budget (the chapter tables' last column, or
``OTHER_BUDGETS`` for the experiments outside those tables), and must exit 0.

A command gets its experiment's budget appended (a key the command sets itself is left as it is), a
sweep at most ``SWEEP_CAP`` jobs or trials of the ones it names, and placeholders the folders made before
it: ``outputs/sweeps/<time>_demo`` and ``outputs/runs/<time>_demo`` the last demo sweep and run,
``<run folder>`` (``<run or sweep folder>``) the last run, ``<run dir>/map.yaml`` a map built by ``map_localization_arena`` at its
reduced budget, ``<dir>`` an empty plugin folder. The commands for Ray or SLURM (``CLUSTER``) need the
``[ray]`` extra or a cluster and are run by ``make ray-test`` and ``make cluster-test``.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from tests.conftest import ROOT, run_cli

README = ROOT / "README.md"
# Commands for Ray or SLURM need the [ray] extra or a cluster: make ray-test and make cluster-test run them.
CLUSTER = ("hydra/launcher=ray", "runner.workers=ray", "hydra/launcher=slurm")
# The experiments outside the README's chapter tables (demos, the navigation systems, infomax).
OTHER_BUDGETS = {
    "demo": ["runner.steps=100"],
    "building_braitenberg": ["runner.steps=50"],
    "collective_braitenberg": ["runner.steps=100"],
    "epuck_test_maze_braitenberg": ["runner.steps=100"],
    "khepera_exploration_braitenberg": ["runner.steps=100"],
    "khepera_test_arena_braitenberg": ["runner.steps=100"],
    "localization_braitenberg": ["runner.steps=100"],
    "lse_arena_braitenberg": ["runner.steps=100"],
    "wall_cylinder_braitenberg": ["runner.steps=100"],
    "waste_collection": ["runner.n_wastes=1", "runner.n_collectors=1", "runner.steps=600", "runner.gif_frames=0"],
    "waste_collection_uncertainty": ["runner.n_wastes=1", "runner.n_collectors=1", "runner.steps=600", "seed=0"],
    "infomax_head": [
        "runner.rooms=4",
        "runner.steps=20",
        "runner.tiny_rooms=2",
        "runner.tiny_steps=10",
        "runner.gif_frames=0",
        "runner.policies.learned.iterations=2",
    ],
    "infomax_sweep": ["runner.rooms=4", "runner.steps=20", "runner.policies.learned.iterations=2"],
}
SWEEP_CAP = {"hydra.sweeper.n_trials": "2"}


def chapter_budgets() -> dict[str, list[str]]:
    """Experiment -> its reduced budget, from every README table whose last column is 'a reduced budget'."""
    found: dict[str, list[str]] = {}
    for table in re.findall(r"(?m)(?:^\|.*\|\n)+", README.read_text()):
        rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in table.strip().splitlines()]
        if rows[0][-1] != "a reduced budget":
            continue
        for row in rows[2:]:
            overrides = [o for code in re.findall(r"`([^`]+)`", row[-1]) for o in shlex.split(code)]
            for experiment in re.findall(r"`([^`]+)`", row[0]):
                assert experiment not in found, f"README: two budgets for {experiment}"
                found[experiment] = overrides
    return found


def budgets() -> dict[str, list[str]]:
    chapters = chapter_budgets()
    both = set(chapters) & set(OTHER_BUDGETS)
    assert not both, f"budgets given twice (README and OTHER_BUDGETS): {sorted(both)}"
    return {**chapters, **OTHER_BUDGETS}


def commands() -> list[str]:
    """Every ``embodied`` command of the README (what follows ``embodied``), in order. A bare subcommand
    (the prose's `embodied resume`) names it and is not a command."""
    found = []
    for kind, lines in _pieces(README.read_text()):
        for line in lines:
            line = line.split(" #")[0].strip() if kind == "block" else line
            if line.startswith("embodied ") and line.split()[1:] != ["resume"]:
                found.append(line[len("embodied ") :])
    return found


def _pieces(text: str):
    """(``"block"``, its lines with continuations joined) per code block, (``"inline"``, [code]) per inline
    code span starting with ``embodied``, in the order they appear."""
    pieces = []
    for block, inline in re.findall(r"(?ms)^```\w*\n(.*?)^```|`(embodied [^`]+)`", text):
        if block:
            pieces.append(("block", re.sub(r"\\\n\s*", " ", block).splitlines()))
        else:
            pieces.append(("inline", [" ".join(inline.split())]))
    return pieces


def _experiment(command: str) -> str | None:
    found = re.search(r"(?:^| )experiment=(\S+)", command)
    return found.group(1) if found else None


def prepared(command: str, made: dict[str, Path]) -> list[str]:
    """The command's words with its placeholders filled and its budget appended."""
    for placeholder, path in made.items():
        command = command.replace(placeholder, str(path))
    assert not re.search(r"<[^<>]+>", command), f"README: {command!r} has a placeholder the test does not fill"
    words = shlex.split(command)
    given = {w.split("=", 1)[0].lstrip("+~") for w in words if "=" in w}
    capped = [f"{key}={SWEEP_CAP[key]}" if key in SWEEP_CAP else w for w in words for key in [w.split("=", 1)[0]]]
    experiment = _experiment(command)
    extra = [o for o in (budgets().get(experiment, []) if experiment else []) if o.split("=", 1)[0] not in given]
    return capped + extra


def newest(folder: Path) -> Path | None:
    found = sorted(folder.glob("*"), key=lambda p: p.stat().st_mtime) if folder.is_dir() else []
    return found[-1] if found else None


def test_every_command_has_what_it_needs():
    listed = commands()
    assert "experiment=waste_collection" in listed and len(listed) >= 15, listed
    for command in listed:
        experiment = _experiment(command)
        assert experiment is None or experiment in budgets(), f"README runs {experiment}, which has no budget"
    assert "compass" not in README.read_text(), "the compass sensor exists only in the plugin guide"


@pytest.mark.campaign
def test_every_command_of_the_readme_runs(tmp_path):
    runs, sweeps = tmp_path / "outputs" / "runs", tmp_path / "outputs" / "sweeps"
    result = run_cli("experiment=map_localization_arena", *budgets()["map_localization_arena"], cwd=tmp_path)
    assert result.returncode == 0, result
    (tmp_path / "dir").mkdir()
    # The README's commands are typed in the project folder: their relative paths (instance=conf/instances/...)
    # resolve as they do there.
    (tmp_path / "conf").mkdir()
    (tmp_path / "conf" / "instances").symlink_to(ROOT / "conf" / "instances")
    made = {"<run dir>": newest(runs), "<dir>": tmp_path / "dir"}
    for command in commands():
        if any(word in command for word in CLUSTER):
            continue
        args = prepared(command, made)
        result = run_cli(*args, cwd=tmp_path, timeout=900)
        assert result.returncode == 0, (args, result)
        made["<run folder>"] = made["<run or sweep folder>"] = newest(runs)
        if _experiment(command) == "demo":
            made["outputs/sweeps/<time>_demo" if command.startswith("-m") else "outputs/runs/<time>_demo"] = (
                newest(sweeps) if command.startswith("-m") else newest(runs)
            )
