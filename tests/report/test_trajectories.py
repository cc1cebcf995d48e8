"""``trajectories.npz``: what ``save_trajectories`` writes is what ``read`` gives back, with the arena drawn
edge to edge as its background; malformed tracks and files are refused in one line."""

import io

import numpy as np
import pytest
from PIL import Image

from framework import trajectories
from framework.errors import UserError
from framework.results import ResultFolder


def _arena():
    from framework.world.arena import arena_from_mapping

    return arena_from_mapping({"name": "box", "size": [1.0, 0.5], "boxes": [[0.4, 0.0, 0.05, 0.3]]})


def test_saved_trajectories_read_back_as_float32_over_the_arena(tmp_path):
    from plugins.worlds.replay import save_trajectories

    folder = ResultFolder()
    folder.dir = tmp_path
    truth = np.random.default_rng(0).uniform(0, 0.5, (40, 3))
    swarm = np.random.default_rng(1).uniform(0, 0.5, (40, 2, 3))
    path = save_trajectories(
        folder,
        _arena(),
        {"truth": truth, "swarm": swarm},
        dt=0.032,
        radius=0.035,
        title="box",
        markers={"goals": [[0.1, 0.2], [0.8, 0.4]]},
    )
    assert path == tmp_path / trajectories.FILE and not list(tmp_path.glob(".*.tmp"))
    data = trajectories.read(path)
    assert (data.title, data.dt, data.radius, data.extent) == ("box", 0.032, 0.035, (0.0, 0.0, 1.0, 0.5))
    assert list(data.tracks) == ["truth", "swarm"] and data.steps == 40
    assert data.tracks["truth"].dtype == np.float32 and data.tracks["truth"].shape == (40, 1, 3)
    np.testing.assert_array_equal(data.tracks["swarm"], swarm.astype(np.float32))
    np.testing.assert_array_equal(data.markers["goals"], np.float32([[0.1, 0.2], [0.8, 0.4]]))
    width, height = Image.open(io.BytesIO(data.background)).size
    assert width == 1000 and height == 500  # the arena's 2:1, edge to edge


def test_tracks_of_other_lengths_or_shapes_are_refused():
    base = dict(title="t", dt=0.1, radius=0.1, extent=(0, 0, 1, 1), background=b"")
    with pytest.raises(ValueError, match="differ in length"):
        trajectories.encode(trajectories.Trajectories(tracks={"a": np.zeros((3, 3)), "b": np.zeros((4, 3))}, **base))
    with pytest.raises(ValueError, match=r"\[T, R, 3\]"):
        trajectories.encode(trajectories.Trajectories(tracks={"a": np.zeros((5, 2))}, **base))


def test_a_file_that_is_not_one_is_one_line(tmp_path):
    path = tmp_path / trajectories.FILE
    path.write_bytes(b"not an archive")
    with pytest.raises(UserError, match=f"^{path}: not a trajectories file"):
        trajectories.read(path)
