"""The plugin guide's sections "A sensor" and "A robot" run as written, and the guide's compass (a sensor
from a local plugin folder) mounts on each of the three robots by config alone."""

import re
from pathlib import Path

import pytest

from tests.conftest import ROOT, read_json, run_cli

GUIDE = ROOT / "docs" / "writing-a-plugin.md"
SECTIONS = ("## A sensor", "## A robot")


def section(title: str) -> str:
    text = GUIDE.read_text()
    start = text.index(f"\n{title}\n")
    end = text.find("\n## ", start + len(title) + 2)
    return text[start:] if end < 0 else text[start:end]


def blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


def write_files(folder: Path) -> list[Path]:
    """Every ``# file:`` block of the two sections, written under ``folder``."""
    written = []
    for title in SECTIONS:
        for block in blocks(section(title), "python"):
            target = re.match(r"# file: (\S+)\n", block)
            assert target, f"{title}: every python block names its file"
            path = folder / target.group(1)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(block)
            written.append(path)
    return written


def test_guide_sensor_and_robot_code_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    files = write_files(tmp_path)
    assert {p.name for p in files} == {"compass.py", "test_compass.py", "tiny.py", "test_tiny.py"}
    ran = []
    for path in files:
        if path.name.startswith("test_"):
            scope = {"__name__": path.stem}
            exec(compile(path.read_text(), str(path), "exec"), scope)
            for name, test in scope.items():
                if name.startswith("test_") and callable(test):
                    test()
                    ran.append(name)
    assert ran == ["test_compass_mounts_on_every_robot", "test_tiny_carries_any_sensor"]


# experiment, overrides that keep the controller's inputs as they are plus the compass's
EXPERIMENTS = {
    "epuck": ("demo", []),
    "khepera": ("khepera_test_arena_braitenberg", []),
    "pioneer2": ("building_braitenberg", ["runner.inputs=null", "runner.preprocess=[]"]),  # no laser sectors
}


def test_guide_command_is_the_one_tested():
    commands = [
        line.removeprefix("$ embodied ").split()
        for block in blocks(section("## A sensor"), "console")
        for line in block.splitlines()
        if line.startswith("$ embodied")
    ]
    assert commands == [
        [
            "experiment=demo",
            "plugins.paths=[my_plugins]",
            "+robot.sensors.compass={plugin:compass}",
            "runner.steps=5",
            "runner.figure=false",
        ]
    ]


@pytest.mark.parametrize("robot", sorted(EXPERIMENTS))
def test_local_compass_on_every_robot_by_config_alone(tmp_path, robot):
    write_files(tmp_path)
    experiment, extra = EXPERIMENTS[robot]
    common = [f"experiment={experiment}", "plugins.paths=[my_plugins]", "runner.steps=5", "runner.figure=false", *extra]
    with_compass = run_cli(*common, "+robot.sensors.compass={plugin:compass}", "hydra.run.dir=with", cwd=tmp_path)
    assert with_compass.returncode == 0, with_compass
    # the experiment's own inputs (IR, camera or laser, and so on) plus the compass's spec: 2 channels
    without = {"epuck": 8 + 6 + 3, "khepera": 8 + 8 + 1, "pioneer2": 180 + 3}[robot]
    assert read_json(tmp_path / "with" / "metrics.json")["controller_inputs"] == without + 2
    config = (tmp_path / "with" / ".hydra" / "config.yaml").read_text()
    assert f"plugin: {robot}" in config and "plugin: compass" in config
