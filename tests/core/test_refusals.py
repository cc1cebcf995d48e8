"""Bad input refused in one line that names the config key, and before the work it would spoil
(issue 21, point 13): a waste in a wall, an impossible ``runner.dp_sizes``, an arena given both a
``map`` and a ``size``."""

import pytest

from framework.errors import UserError
from framework.world.arena import arena_from_mapping
from tests.conftest import run_cli

WILLOW_WALL = [19.725, 23.625]  # inside a wall of plugins/worlds/maps/willow-full-0.05.yaml


def one_error_line(stderr: str) -> str:
    lines = [line for line in stderr.strip().splitlines() if not line.startswith("warning: ")]
    assert len(lines) == 1, stderr
    return lines[0]


@pytest.mark.slow
def test_a_waste_in_a_wall_names_its_config_entry(tmp_path):
    result = run_cli(
        "experiment=waste_collection",
        f"runner.wastes=[{WILLOW_WALL}]".replace(" ", ""),
        f"hydra.run.dir={tmp_path}/run",
        cwd=tmp_path,
    )
    assert result.returncode == 2, result
    line = one_error_line(result.stderr)
    assert line.startswith("error: runner.wastes[0]: goal [19.725, 23.625] is in an obstacle"), line


def test_impossible_dp_sizes_are_refused_before_the_comparison_runs(tmp_path):
    result = run_cli(
        "experiment=infomax_head", "runner.dp_sizes=[[3,1,1],[0,0,0]]", f"hydra.run.dir={tmp_path}/run", cwd=tmp_path
    )
    assert result.returncode == 2, result
    line = one_error_line(result.stderr)
    assert line.startswith("error: runner.dp_sizes[1]=[0, 0, 0]: locations: must be >= 2, got 0"), line
    assert "mean entropy" not in result.stderr  # no policy was fitted nor run


@pytest.mark.parametrize("map_value", ["some_map.yaml", ""])
def test_an_arena_with_both_a_map_and_a_size_is_refused(map_value):
    with pytest.raises(UserError) as error:
        arena_from_mapping({"size": [10, 5], "map": map_value}, source="world: arena")
    message = str(error.value)
    assert "'map'" in message and "'size'" in message and "\n" not in message, message


def test_the_map_and_size_refusal_through_the_cli(tmp_path):
    result = run_cli(
        "experiment=demo",
        "runner.steps=1",
        "+world.arena.map=willow-full-0.05.yaml",
        f"hydra.run.dir={tmp_path}/run",
        cwd=tmp_path,
    )
    assert result.returncode == 2, result
    line = one_error_line(result.stderr)
    assert "both 'map'" in line and "'size' ([100, 60])" in line, line


def test_an_arena_too_large_to_rasterise_is_refused_before_allocating():
    """world.arena.size=[1e7, 1e7] (in an arena of cm) used to end in a MemoryError, exit 1."""
    from framework.world.arena import arena_from_mapping
    from framework.world.grid import rasterize

    arena = arena_from_mapping({"size": [1e5, 1e5]}, source="world: arena")  # the largest size it takes, in m
    with pytest.raises(UserError) as error:
        rasterize(arena, 0.01)
    message = str(error.value)
    assert message.startswith("world: arena: its 100000 x 100000 m at 0.01 m cells is a 10000000 x 10000000 grid")
    assert "world.arena.size" in message and "\n" not in message
