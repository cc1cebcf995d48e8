"""Numbers in arena and map files are checked on load; huge, truncated or corrupt images and YAML are one
clear UserError naming the file; a map is found beside its arena file, then as given, then in the
plugins' map folders."""

import struct
import zlib

import numpy as np
import pytest

from framework.errors import UserError
from framework.world.arena import load_arena
from framework.world.grid import MAX_CELLS, read_map
from tests.world.conftest import EPUCK_BODY, ROOT, make_world

PGM_2x2 = b"P5\n2 2\n255\n\xfe\xfe\xfe\x00"
LSE = ROOT / "plugins" / "worlds" / "maps" / "lse_arena.pgm"


def _error(call) -> str:
    with pytest.raises(UserError) as info:
        call()
    message = str(info.value)
    assert "\n" not in message, message
    return message


def _map(tmp_path, yaml_text: str, image: bytes = PGM_2x2, name: str = "m"):
    (tmp_path / f"{name}.pgm").write_bytes(image)
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"image: {name}.pgm\n" + yaml_text)
    return path


# ------------------------------------------------------------------------------------------------ maps
@pytest.mark.parametrize(
    "yaml_text, message",
    [
        ("resolution: 1e300\n", "resolution must be a positive finite number"),  # was a string float() took: NaN
        ("resolution: 1.0e300\n", "resolution must be a positive finite number"),
        ("resolution: .inf\n", "resolution must be a positive"),
        ("resolution: .nan\n", "resolution must be a positive"),
        ("resolution: 0\n", "resolution must be a positive"),
        ("resolution: -0.05\n", "resolution must be a positive"),
        ("resolution: 1e-300\n", "at least 0.0001"),
        ("resolution: true\n", "resolution must be a number, got True"),
        ("resolution: '0.05'\n", "resolution must be a number, got '0.05'"),
        ("resolution: 100000\n", "more than 100 km"),
        ("resolution: 0.05\norigin: [true, 0, 0]\n", "origin x must be a number"),
        ("resolution: 0.05\norigin: ['1', 0, 0]\n", "origin x must be a number"),
        ("resolution: 0.05\norigin: [0, .nan, 0]\n", "origin y must be a finite number"),
        ("resolution: 0.05\norigin: [1e300, 0, 0]\n", "origin x must be a finite number"),
        ("resolution: 0.05\norigin: [0, 0, 0.5]\n", "yaw 0.5 is not supported"),
        ("resolution: 0.05\norigin: [0, 0, 0, 0]\n", "origin must be [x, y, yaw]"),
        ("resolution: 0.05\nnegate: 0.7\n", "negate must be 0 or 1"),
        ("resolution: 0.05\nnegate: true\n", "negate must be 0 or 1"),
        ("resolution: 0.05\noccupied_thresh: '0.65'\n", "occupied_thresh must be a number"),
        ("resolution: 0.05\nfree_thresh: .nan\n", "free_thresh must be a finite number"),
        ("resolution: 0.05\nfree_thresh: 0.7\n", "free_thresh < occupied_thresh"),
        ("resolution: 0.05\nmode: [trinary]\n", "mode must be one of"),
    ],
)
def test_map_numbers_are_checked_and_name_the_map_file(tmp_path, yaml_text, message):
    path = _map(tmp_path, yaml_text)
    text = _error(lambda: read_map(path))
    assert text.startswith(f"{path}: ") and message in text, text


def test_a_bad_map_named_by_an_arena_or_a_world_names_the_map_file(tmp_path):
    _map(tmp_path, "resolution: 1e300\n")
    arena = tmp_path / "arena.yaml"
    arena.write_text("map: m.yaml\n")
    assert _error(lambda: load_arena(arena)).startswith(f"{tmp_path / 'm.yaml'}: ")
    text = _error(lambda: make_world("batched", {"map": str(tmp_path / "m.yaml")}, where="conf/world/x.yaml"))
    assert text.startswith(f"{tmp_path / 'm.yaml'}: ") and "conf/world" not in text


def test_a_huge_pgm_is_refused_from_its_header(tmp_path):
    """30000 x 30000 used to be Pillow's DecompressionBombError; the header alone says it is too large."""
    path = _map(tmp_path, "resolution: 0.05\n", b"P5\n# big\n30000 30000\n255\n" + b"\x00" * 64)
    text = _error(lambda: read_map(path))
    assert text.startswith(f"{tmp_path / 'm.pgm'}: ") and "30000 x 30000" in text and f"{MAX_CELLS:,}" in text


def test_a_huge_png_is_refused_from_its_header(tmp_path):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    png = (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", 20000, 20000, 8, 0, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(b"\x00" * 100))
        + chunk(b"IEND", b"")
    )
    (tmp_path / "m.png").write_bytes(png)
    path = tmp_path / "m.yaml"
    path.write_text("image: m.png\nresolution: 0.05\n")
    assert "20000 x 20000" in _error(lambda: read_map(path))


@pytest.mark.parametrize("cut", [3, 9, 14, 100, 2000, -1])
def test_a_truncated_pgm_names_the_image(tmp_path, cut):
    data = open(LSE, "rb").read()
    path = _map(tmp_path, "resolution: 0.05\n", data[:cut])
    text = _error(lambda: read_map(path))
    assert text.startswith(f"{tmp_path / 'm.pgm'}: ") and ("truncated" in text or "not a readable image" in text)


@pytest.mark.parametrize(
    "image",
    [
        b"",
        b"P5\n2 2\n0\n\x00\x00\x00\x00",
        b"P5\n0 0\n255\n",
        b"P5\n2 -2\n255\n",
        b"P5\n2 2\n99999\n\x00\x00\x00\x00",
        b"\x89PNG\r\n\x1a\n garbage",
        b"GIF89a" + b"\x00" * 10,
    ],
)
def test_corrupt_images_are_one_user_error(tmp_path, image):
    path = _map(tmp_path, "resolution: 0.05\n", image)
    assert str(tmp_path / "m.pgm") in _error(lambda: read_map(path))


@pytest.mark.parametrize(
    "text",
    [
        "image: m.pgm\nresolution: [0.05\n",
        "image: m.pgm\n  resolution: 0.05\n: :\n",
        b"\xff\xfe\x00bad".decode("latin-1"),
    ],
)
def test_corrupt_map_yaml_is_one_user_error(tmp_path, text):
    (tmp_path / "m.pgm").write_bytes(PGM_2x2)
    path = tmp_path / "m.yaml"
    path.write_bytes(text.encode("latin-1"))
    assert _error(lambda: read_map(path)).startswith(f"{path}: ")


# ---------------------------------------------------------------------------------------------- arenas
@pytest.mark.parametrize(
    "text, message",
    [
        ("size: [true, 1]\n", "size[0] (m) must be a number, got True"),
        ("size: [1, 1]\nwalls: [['a', 0, 1, 1]]\n", "walls[0][0] (m) must be a number, got 'a'"),
        ("size: [1e300, 1]\n", "size[0] (m) must be a positive finite number"),
        ("size: [10000000000000000000000000000000000000000000000000000000000000000000000000, 1]\n", "size[0]"),
        ("units: cm\nsize: [100000000, 1]\n", "size[0] (cm) must be a positive finite number of at most 1e+07"),
        ("size: [1, .nan]\n", "size[1] (m) must be a positive finite number"),
        ("size: [0.0001, 1]\n", "at least 1 mm"),
        ("size: [1, 1]\nwalls: 0\n", "'walls' must be a list"),
        ("size: [1, 1]\ncircles: [[0.5, 0.5, -0.1]]\n", "circles[0][2] (m) must be a positive"),
        ("size: [1, 1]\nmovables: [[0.5, 0.5, 0.1, 0]]\n", "movables[0][3] (kg) must be a positive"),
        ("size: [1, 1]\nstart_poses: [[0.5, 0.5, 1e308]]\n", "start_poses[0][2] (degrees)"),
        ("size: [1, 1]\nstart_poses: [[0.5, false, 0]]\n", "start_poses[0][1] (m) must be a number"),
        (
            "size: [1, 1]\nzones: [{center: [0.5, 0.5], radius: 0.1, floor: 'no'}]\n",
            "zones[0].floor must be true or false",
        ),
        ("size: [1, 1]\nzones: [{center: [0.5, .inf], radius: 0.1}]\n", "zones[0].center[1]"),
        ("size: [1, 1]\nlights: [{position: [0.5, 0.5], intensity: -1}]\n", "lights[0].intensity"),
        ("size: [1, 1]\nlights: [{position: [0.5, 0.5], colour: red}]\n", "lights[0]: unknown key(s) ['colour']"),
        ("size: [1, 1]\nlandmarks: [{position: [0.5, 0.5], size: 0}]\n", "landmarks[0].size (m) must be a positive"),
        ("size: [1, 1]\nboundary: 'no'\n", "boundary must be true or false"),
        ("units: [cm]\nsize: [1, 1]\n", "units must be one of"),
        ("map: 5\n", "map must be the path"),
    ],
)
def test_arena_numbers_are_checked_and_name_the_arena_file(tmp_path, text, message):
    path = tmp_path / "arena.yaml"
    path.write_text(text)
    error = _error(lambda: load_arena(path))
    assert error.startswith(f"{path}: ") and message in error, error


def test_an_arena_mapping_from_a_config_is_checked_too():
    """Hydra reads 1e300 as a number (PyYAML alone reads it as a string): a mapping gets the same checks."""
    assert "size[0]" in _error(lambda: load_arena({"size": [1e300, 1.0]}, where="conf/world/x.yaml: arena"))
    assert "start_poses[0][0]" in _error(lambda: load_arena({"size": [1, 1], "start_poses": [[np.inf, 0, 0]]}))
    assert "lights[0].intensity" in _error(
        lambda: load_arena({"size": [1, 1], "lights": [{"position": [0, 0], "intensity": np.float64(-2)}]})
    )


def test_plain_exponents_are_numbers_in_arena_and_map_files(tmp_path):
    path = tmp_path / "arena.yaml"
    path.write_text("size: [1e0, 6e-1]\nstart_poses: [[2E-1, 3e-1, 9e1]]\n")
    arena = load_arena(path)
    assert np.allclose(arena.size, (1.0, 0.6)) and np.allclose(arena.start_poses, [[0.2, 0.3, np.pi / 2]])
    assert read_map(_map(tmp_path, "resolution: 5e-2\n")).resolution == 0.05


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("dt", float("inf"), "dt must be a finite number"),
        ("dt", 0.0, "dt must be"),
        ("clearance", -0.01, "clearance must be"),
        ("light_intensity", float("nan"), "light_intensity must be"),
    ],
)
def test_world_numbers_are_checked(key, value, message):
    assert message in _error(lambda: make_world("batched", **{key: value}))


# ------------------------------------------------------------------------------------------ map search
def _copy_lse(folder, name="lse_arena"):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.pgm").write_bytes(open(LSE, "rb").read())
    (folder / f"{name}.yaml").write_text(f"image: {name}.pgm\nresolution: 0.1\n")  # 8 x 6 m, not 4 x 3
    return folder / f"{name}.yaml"


def test_a_map_is_found_beside_its_arena_file_first(tmp_path, monkeypatch):
    _copy_lse(tmp_path / "mine")
    arena = tmp_path / "mine" / "arena.yaml"
    arena.write_text("map: lse_arena.yaml\n")
    monkeypatch.chdir(tmp_path)
    _copy_lse(tmp_path, "lse_arena")  # also in the current directory, at 0.1 m as well: change it
    (tmp_path / "lse_arena.yaml").write_text("image: lse_arena.pgm\nresolution: 0.2\n")
    assert np.allclose(load_arena(arena).size, (8.0, 6.0))  # beside the file
    assert np.allclose(load_arena({"map": "lse_arena.yaml"}).size, (16.0, 12.0))  # a mapping: the cwd
    world = make_world("batched", str(arena), start="random")
    assert np.allclose(world.arena.size, (8.0, 6.0))


def test_the_plugins_map_folder_is_searched_last_and_the_core_knows_none(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = _error(lambda: load_arena({"map": "lse_arena.yaml"}, where="here"))
    assert text.startswith("here: map 'lse_arena.yaml' not found (looked in .)"), text
    world = make_world("batched", {"map": "lse_arena.yaml"}, start="random")  # the engines add plugins/worlds/maps
    assert np.allclose(world.arena.size, (4.0, 3.0))
    text = _error(lambda: make_world("batched", {"map": "nowhere.yaml"}))
    assert "looked in ., " in text and "plugins/worlds/maps" in text
    assert np.allclose(
        load_arena({"map": "m.yaml"}, maps_dirs=[_copy_lse(tmp_path / "d", "m").parent]).size, (8.0, 6.0)
    )


def test_a_valid_map_still_works_as_a_world(tmp_path):
    world = make_world("batched", str(_copy_lse(tmp_path)), n_envs=3, start="random", clearance=0.05)
    for seed in range(3):
        world.reset(np.random.default_rng(seed))
        assert np.isfinite(world.poses).all()
        assert (world.geometry.clearance(world.poses[..., :2]) >= EPUCK_BODY.radius).all()


# ------------------------------------------------------------------------------------- the world node
@pytest.mark.parametrize(
    "key, value, message",
    [
        ("dt", 0.0, "must be > 0, got 0.0"),
        ("clearance", -0.01, "must be >= 0, got -0.01"),
        ("scale", 0.0, "must be > 0, got 0.0"),
        ("light_intensity", -1.0, "must be >= 0, got -1.0"),
        ("collision", "bounce", "one of stop, slide, got 'bounce'"),
        ("start", "anywhere", "one of listed, choice, random, got 'anywhere'"),
        ("light_height", float("nan"), "must be >= -1000.0, got nan"),
    ],
)
def test_world_values_are_checked_with_the_config(registry, key, value, message):
    """Refused by the world's schema when the config is checked, before any world is built, naming the key."""
    from framework.build import resolve
    from framework.errors import ConfigError
    from tests.world.conftest import world_node

    node = {**world_node("epuck_training_maze"), "plugin": "batched", key: value}
    with pytest.raises(ConfigError) as error:
        resolve("world", node, registry)
    assert str(error.value) == f"world.{key}: {message} (world 'batched')"
