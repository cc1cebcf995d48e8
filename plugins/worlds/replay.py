"""The one way a runner keeps the poses its robots drove: ``trajectories.npz`` (``framework.trajectories``),
with the arena drawn as its background, which ``embodied report`` replays over a time slider."""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from framework import trajectories
from framework.results import ResultFolder, atomic_write_bytes
from framework.world.arena import Arena

BACKGROUND_PIXELS = 1000  # along the arena's longer side


def arena_png(arena: Arena, zone_centres: np.ndarray | None = None) -> bytes:
    """The arena as ``plugins.worlds.render.draw_arena`` draws it, edge to edge over ``arena.bounds``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from plugins.worlds.render import draw_arena

    w, h = arena.size
    scale = BACKGROUND_PIXELS / max(w, h) / 100
    fig = Figure(figsize=(max(w * scale, 0.5), max(h * scale, 0.5)), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    draw_arena(ax, arena, zone_centres)
    ax.set_axis_off()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    return buffer.getvalue()


def save_trajectories(
    folder: ResultFolder,
    arena: Arena,
    tracks: Mapping[str, np.ndarray],
    *,
    dt: float,
    radius: float,
    title: str,
    markers: Mapping[str, np.ndarray] | None = None,
    zone_centres: np.ndarray | None = None,
    name: str = trajectories.FILE,
) -> Path:
    """Write ``name`` into the run folder, atomically: ``tracks`` (label -> ``[T, 3]`` or ``[T, R, 3]``
    poses, one T for all) over ``arena``, with fixed ``markers`` (label -> ``[N, 2]``)."""
    data = trajectories.Trajectories(
        title=title,
        dt=dt,
        radius=radius,
        extent=tuple(arena.bounds),
        background=arena_png(arena, zone_centres),
        tracks=dict(tracks),
        markers=dict(markers or {}),
    )
    return atomic_write_bytes(folder.path(name), trajectories.encode(data))
