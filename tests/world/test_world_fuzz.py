"""Fuzzing the arena and map loaders (fixed seeds, a few dozen cases, a few seconds): random truncation,
wrong types, extreme numbers, strings and booleans in place of numbers, corrupt PGM headers. Every outcome
is a valid Arena (or grid) or a ``UserError`` with a one-line message; any other exception, and any numpy
overflow warning, fails the case. Then the same through the ``embodied`` command, end to end."""

import copy
import math
import random
import warnings

import numpy as np
import pytest
import yaml

from framework.errors import UserError
from framework.world.arena import Arena, load_arena
from framework.world.grid import MAX_EXTENT_M, OccupancyGrid, read_map
from tests.conftest import run_cli
from tests.world.conftest import ROOT, SMALL, make_world, world_node

LSE_PGM = (ROOT / "plugins" / "worlds" / "maps" / "lse_arena.pgm").read_bytes()
LSE_YAML = {
    "image": "m.pgm",
    "resolution": 0.05,
    "origin": [0.0, 0.0, 0.0],
    "negate": 0,
    "occupied_thresh": 0.65,
    "free_thresh": 0.196,
    "mode": "trinary",
}
BAD = [
    1e308,
    -1e308,
    math.nan,
    math.inf,
    -math.inf,
    0,
    0.0,
    -1,
    -0.5,
    10**400,
    1e-300,
    5e-324,
    "a",
    "1e300",
    "",
    "nan",
    True,
    False,
    None,
    [],
    {},
    [1, 2],
    {"x": 1},
    "m.yaml",
    2**63,
]
PNM_FIELDS = [b"0", b"-1", b"1", b"65536", b"99999999", b"30000", b"abc", b"1e3", b"", b"#", b"80 60 255"]
ARENAS = [
    SMALL,
    lambda: world_node("epuck_test_maze")["arena"],
    lambda: world_node("wall_cylinder_arena")["arena"],
    {
        "map": "m.yaml",
        "unknown": "free",
        "units": "m",
        "start_poses": [[2.0, 1.0, None]],
        "zones": [{"name": "r", "radius": 0.2, "random": True}],
    },
]


def _paths(node, here=()):
    """Every position in a nested structure (leaves and containers)."""
    yield here
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, here + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, here + (i,))


def _get(node, path):
    for key in path:
        node = node[key]
    return node


def _replace(node, path, value):
    if not path:
        return value
    parent = node
    for key in path[:-1]:
        parent = parent[key]
    parent[path[-1]] = value
    return node


def _mutated(base, rng: random.Random, n: int) -> str:
    """YAML text of ``base`` with ``n`` positions replaced (by a bad value, or a number that may well be
    fine), then perhaps truncated or with a character inserted."""
    node = copy.deepcopy(base)
    for _ in range(n):
        paths = list(_paths(node))[1:] or [()]
        if rng.random() < 0.6:
            node = _replace(node, rng.choice(paths), copy.deepcopy(rng.choice(BAD)))
        else:
            numbers = [
                p for p in paths if isinstance(_get(node, p), (int, float)) and not isinstance(_get(node, p), bool)
            ]
            if numbers:
                node = _replace(node, rng.choice(numbers), rng.choice([0, 1, rng.uniform(-5, 200), rng.randint(1, 90)]))
    text = yaml.safe_dump(node, sort_keys=False)
    kind = rng.random()
    if kind < 0.25:
        text = text[: rng.randrange(len(text) + 1)]
    elif kind < 0.4:
        i = rng.randrange(len(text) + 1)
        text = (
            text[:i] + rng.choice([":", "[", "]", "{", "- ", "\t", "'", "&a", "*a", "!!python/none", "\x00"]) + text[i:]
        )
    return text


def _mutated_pgm(rng: random.Random) -> bytes:
    data = LSE_PGM
    kind = rng.random()
    if kind < 0.3:
        return data[: rng.randrange(len(data) + 1)]
    if kind < 0.7:  # one header field (width, height, maxval: tokens after the comment line) replaced
        head, rest = data[:60], data[60:]
        tokens = head.split(b"\n")
        i = rng.randrange(len(tokens))
        fields = tokens[i].split(b" ")
        fields[rng.randrange(len(fields))] = rng.choice(PNM_FIELDS)
        tokens[i] = b" ".join(fields)
        return b"\n".join(tokens) + rest
    if kind < 0.85:
        i = rng.randrange(60)
        return data[:i] + bytes([rng.randrange(256)]) + data[i + 1 :]
    return data


def _check(call):
    """Run a loader: a valid result, or a UserError in one line; anything else fails."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # an overflow or NaN warning means a number got through
        try:
            return call()
        except UserError as error:
            message = str(error)
            assert message and "\n" not in message and "\r" not in message, repr(message)
            return None


def _valid_arena(arena):
    assert isinstance(arena, Arena)
    x0, y0, x1, y1 = arena.bounds
    assert all(math.isfinite(v) and abs(v) <= 2 * MAX_EXTENT_M for v in arena.bounds) and x1 > x0 and y1 > y0
    for a in (
        arena.segments,
        arena.circles,
        arena.landmarks,
        arena.lights,
        arena.boxes,
        arena.movables,
        arena.start_poses[:, :2],
    ):
        assert np.isfinite(a).all() and (np.abs(a) <= 2 * MAX_EXTENT_M).all()
    for z in arena.zones:
        assert math.isfinite(z.radius) and all(map(math.isfinite, z.center))
    # a loaded arena also makes a world whose start poses are finite (or the world says why not)
    world = _check(
        lambda: make_world(
            "batched", arena, n_envs=2, start="random" if not len(arena.start_poses) else "listed", clearance=0.0
        )
    )
    if world is not None:
        _check(lambda: world.reset(np.random.default_rng(0)))
        assert np.isfinite(world.poses).all()


def _valid_grid(grid):
    assert isinstance(grid, OccupancyGrid)
    assert grid.values.dtype == np.int8 and grid.values.min() >= -1 and grid.values.max() <= 100
    assert math.isfinite(grid.resolution) and grid.resolution > 0 and all(map(math.isfinite, grid.bounds))


def _arena_base(i):
    base = ARENAS[i % len(ARENAS)]
    return base() if callable(base) else base


@pytest.mark.parametrize("case", range(32))
def test_fuzz_arena_files(tmp_path, case):
    rng = random.Random(1000 + case)
    (tmp_path / "m.pgm").write_bytes(LSE_PGM)
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(LSE_YAML))
    path = tmp_path / "arena.yaml"
    path.write_text(_mutated(_arena_base(case), rng, rng.randint(0, 3)), encoding="utf-8")
    arena = _check(lambda: load_arena(path))
    if arena is not None:
        _valid_arena(arena)


@pytest.mark.parametrize("case", range(32))
def test_fuzz_map_files(tmp_path, case):
    rng = random.Random(2000 + case)
    (tmp_path / "m.pgm").write_bytes(_mutated_pgm(rng) if rng.random() < 0.6 else LSE_PGM)
    (tmp_path / "m.yaml").write_text(_mutated(LSE_YAML, rng, rng.randint(0, 2)), encoding="utf-8")
    grid = _check(lambda: read_map(tmp_path / "m.yaml"))
    if grid is not None:
        _valid_grid(grid)
    path = tmp_path / "arena.yaml"  # the same map named by an arena file
    path.write_text("map: m.yaml\nstart_poses: [[2.0, 1.0, null]]\n")
    arena = _check(lambda: load_arena(path))
    if arena is not None:
        _valid_arena(arena)


def test_fuzz_produces_both_outcomes(tmp_path):
    """The fuzz cases are not all rejected (nor all accepted): both branches above are exercised."""
    outcomes = []
    for case in range(32):
        rng = random.Random(1000 + case)
        path = tmp_path / f"a{case}.yaml"
        (tmp_path / "m.pgm").write_bytes(LSE_PGM)
        (tmp_path / "m.yaml").write_text(yaml.safe_dump(LSE_YAML))
        path.write_text(_mutated(_arena_base(case), rng, rng.randint(0, 3)), encoding="utf-8")
        outcomes.append(_check(lambda: load_arena(path)) is not None)
    assert 2 <= sum(outcomes) <= 30, outcomes


# ----------------------------------------------------------------------------------------- end to end
CLI = ["experiment=lse_arena_braitenberg", "runner.steps=5", "runner.figure=false"]


def _cli(tmp_path, arena):
    return run_cli(*CLI, f"world.arena={arena}", f"hydra.run.dir={tmp_path / 'run'}")


@pytest.mark.parametrize(
    "yaml_text, image, shown",
    [
        ("image: m.pgm\nresolution: 1e300\n", LSE_PGM, "m.yaml: resolution"),  # was a run with NaN distances
        ("image: m.pgm\nresolution: 0.05\n", b"P5\n30000 30000\n255\n", "m.pgm: a 30000 x 30000 image"),
        ("image: m.pgm\nresolution: 0.05\n", LSE_PGM[:1000], "m.pgm: truncated image"),
    ],
)
def test_cli_bad_map_is_exit_2_and_one_line(tmp_path, yaml_text, image, shown):
    (tmp_path / "m.pgm").write_bytes(image)
    (tmp_path / "m.yaml").write_text(yaml_text)
    result = _cli(tmp_path, tmp_path / "m.yaml")
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode == 2 and len(lines) == 1, result
    assert lines[0].startswith(f"error: {tmp_path}") and shown in lines[0], result


def test_cli_good_map_runs(tmp_path):
    (tmp_path / "m.pgm").write_bytes(LSE_PGM)
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(LSE_YAML))
    result = _cli(tmp_path, tmp_path / "m.yaml")
    assert result.returncode == 0, result
    assert (tmp_path / "run" / "metrics.json").is_file()
