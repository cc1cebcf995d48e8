"""``trajectories.npz``: the poses a run's robots drove, kept so that its report can replay them.

An ``.npz`` archive read with ``allow_pickle=False``: ``header`` (UTF-8 JSON as ``uint8``: ``title``,
``dt`` (seconds a step), ``radius`` (the robot's, metres), ``extent`` ``[x0, y0, x1, y1]`` of the
background in metres, the ``tracks`` and ``markers`` labels in member order), ``background`` (a PNG of
the arena or map, as ``uint8``, spanning ``extent``), ``track<i>`` (``float32[T, R, 3]``: x, y, heading
of R robots over T steps; the tracks of one file share T) and ``marker<i>`` (``float32[N, 2]``: fixed
places such as wastes or goals). The runner's side, which draws the background, is
``plugins.worlds.replay.save_trajectories``.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from framework.errors import UserError

FILE = "trajectories.npz"


@dataclass
class Trajectories:
    title: str
    dt: float
    radius: float
    extent: tuple[float, float, float, float]
    background: bytes  # PNG
    tracks: dict[str, np.ndarray]  # label -> float32[T, R, 3]
    markers: dict[str, np.ndarray] = field(default_factory=dict)  # label -> float32[N, 2]

    @property
    def steps(self) -> int:
        return len(next(iter(self.tracks.values())))


def encode(trajectories: Trajectories) -> bytes:
    """The archive's bytes; a ``ValueError`` for tracks that are not ``[T, R, 3]`` of one length T."""
    tracks = {label: np.asarray(poses, dtype=np.float32) for label, poses in trajectories.tracks.items()}
    tracks = {label: poses[:, None, :] if poses.ndim == 2 else poses for label, poses in tracks.items()}
    if not tracks or any(p.ndim != 3 or p.shape[2] != 3 for p in tracks.values()):
        raise ValueError(
            f"trajectories: tracks must be [T, R, 3] poses, got {[list(p.shape) for p in tracks.values()]}"
        )
    if len({len(p) for p in tracks.values()}) != 1:
        raise ValueError(f"trajectories: the tracks differ in length ({[len(p) for p in tracks.values()]})")
    markers = {label: np.asarray(xy, dtype=np.float32).reshape(-1, 2) for label, xy in trajectories.markers.items()}
    header = {
        "title": trajectories.title,
        "dt": float(trajectories.dt),
        "radius": float(trajectories.radius),
        "extent": [float(v) for v in trajectories.extent],
        "tracks": list(tracks),
        "markers": list(markers),
    }
    members = {
        "header": np.frombuffer(json.dumps(header, allow_nan=False).encode(), np.uint8),
        "background": np.frombuffer(trajectories.background, np.uint8),
        **{f"track{i}": poses for i, poses in enumerate(tracks.values())},
        **{f"marker{i}": xy for i, xy in enumerate(markers.values())},
    }
    buffer = io.BytesIO()
    np.savez_compressed(buffer, allow_pickle=False, **members)
    return buffer.getvalue()


def read(path: str | Path) -> Trajectories:
    """The trajectories in ``path``, or a one-line ``UserError`` naming it."""
    try:
        with np.load(Path(path), allow_pickle=False) as archive:
            header = json.loads(archive["header"].tobytes().decode())
            return Trajectories(
                title=str(header["title"]),
                dt=float(header["dt"]),
                radius=float(header["radius"]),
                extent=tuple(float(v) for v in header["extent"]),
                background=archive["background"].tobytes(),
                tracks={label: archive[f"track{i}"] for i, label in enumerate(header["tracks"])},
                markers={label: archive[f"marker{i}"] for i, label in enumerate(header["markers"])},
            )
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise UserError(f"{path}: not a trajectories file ({type(error).__name__}: {error})") from None
