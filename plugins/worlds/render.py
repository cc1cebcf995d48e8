"""Pictures of arenas and episodes: a PNG of the arena with trajectories (like the thesis' Fig. 1.9 and
1.14) and an animated GIF of an episode.

Figures are ``matplotlib.figure.Figure`` objects drawn on an Agg canvas, without pyplot: nothing here
chooses or changes matplotlib's backend, and matplotlib is imported only when a picture is drawn.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from framework.world.arena import Arena

ROBOT_COLOURS = ("tab:blue", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive")


def draw_arena(ax, arena: Arena, zone_centres: np.ndarray | None = None) -> None:
    """Walls, cylinders, zones (dashed; floor zones filled), landmarks and lights on ``ax`` (metres)."""
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle, Rectangle

    x0, y0, x1, y1 = arena.bounds
    if arena.grid is not None:
        g = arena.grid
        shade = np.where(g.values < 0, 0.8, np.where(g.values >= 50, 0.0, 1.0))
        ax.imshow(
            shade,
            origin="lower",
            cmap="gray",
            vmin=0,
            vmax=1,
            interpolation="nearest",
            extent=(g.bounds[0], g.bounds[2], g.bounds[1], g.bounds[3]),
        )
    # with a map, its own walls are the image; the drawn walls (segments[:n_explicit_segments]) still show
    segs = arena.segments if arena.grid is None else arena.segments[: arena.n_explicit_segments or 0]
    ax.add_collection(LineCollection(segs.reshape(-1, 2, 2), colors="black", linewidths=2.0))
    for x, y, w, h in arena.boxes:
        ax.add_patch(Rectangle((x, y), w, h, color="0.4"))
    for x, y, r in arena.circles:
        ax.add_patch(Circle((x, y), r, color="0.3"))
    for x, y, r, _ in arena.movables:  # where they start
        ax.add_patch(Circle((x, y), r, color="tab:red", alpha=0.5))
    for z, zone in enumerate(arena.zones):
        style = dict(
            fill=zone.floor,
            alpha=0.25 if zone.floor else 0.9,
            color="tab:green",
            linestyle="-" if zone.floor else "--",
            linewidth=1.2,
        )
        if zone.rect is not None:
            zx0, zy0, zx1, zy1 = zone.rect
            ax.add_patch(Rectangle((zx0, zy0), zx1 - zx0, zy1 - zy0, **style))
        else:
            c = zone.center if zone_centres is None else zone_centres[z]
            ax.add_patch(Circle(tuple(c), zone.radius, **style))
    for (x, y, s), colour in zip(arena.landmarks, arena.landmark_colours):
        ax.add_patch(Rectangle((x - s / 2, y - s / 2), s, s, color=colour))
    for x, y, _, _ in arena.lights:
        ax.plot(x, y, marker="*", color="gold", markersize=14, markeredgecolor="black")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _figure(arena: Arena, zone_centres=None):
    """A new figure (with its own Agg canvas, outside pyplot) showing the arena, and its axes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    w, h = arena.size
    fig = Figure(figsize=(7, max(2.5, 7 * h / w)) if w >= h else (max(3, 7 * w / h) + 1, 7))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    draw_arena(ax, arena, zone_centres)
    return fig, ax


def trajectory_figure(
    arena: Arena,
    trajectory: np.ndarray,
    radius: float,
    zone_centres=None,
    crashes: np.ndarray | None = None,
    title: str | None = None,
    bulbs=(),
):
    """The arena with each robot's path: start as an outline, end filled with its heading, crashes as red
    crosses, a star on the robots carrying a light bulb (``bulbs``). ``trajectory [T, R, 3]`` poses of one
    episode; ``crashes [T, R]``. Returns a ``matplotlib.figure.Figure`` (save it with ``savefig``)."""
    from matplotlib.patches import Circle

    fig, ax = _figure(arena, zone_centres)
    for r in range(trajectory.shape[1]):
        colour = ROBOT_COLOURS[r % len(ROBOT_COLOURS)]
        ax.plot(trajectory[:, r, 0], trajectory[:, r, 1], color=colour, linewidth=1.0)
        ax.add_patch(Circle(tuple(trajectory[0, r, :2]), radius, fill=False, color=colour, linewidth=1.0))
        end = trajectory[-1, r]
        ax.add_patch(Circle(tuple(end[:2]), radius, color=colour, alpha=0.6))
        ax.plot(
            [end[0], end[0] + radius * np.cos(end[2])],
            [end[1], end[1] + radius * np.sin(end[2])],
            color="black",
            linewidth=1.0,
        )
        if crashes is not None and crashes[:, r].any():
            hit = trajectory[crashes[:, r], r]
            ax.plot(hit[:, 0], hit[:, 1], "x", color="red", markersize=4)
        if r in bulbs:
            ax.plot(end[0], end[1], marker="*", color="gold", markersize=12, markeredgecolor="black")
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig


def episode_gif(
    arena: Arena,
    trajectory: np.ndarray,
    radius: float,
    path: str | Path,
    every: int = 4,
    fps: int = 15,
    zone_centres=None,
    bulbs=(),
    overlay=None,
) -> Path:
    """An animated GIF of one episode (``trajectory [T, R, 3]``), one frame per ``every`` steps; written
    atomically. ``overlay(ax)``, if given, draws what else the run shows and returns ``update(t)``, called
    before frame ``t`` is drawn (a caption, targets that come and go)."""
    from matplotlib.patches import Circle
    from PIL import Image

    fig, ax = _figure(arena, zone_centres)
    R = trajectory.shape[1]
    colours = [ROBOT_COLOURS[r % len(ROBOT_COLOURS)] for r in range(R)]
    for r in range(R):
        ax.add_patch(Circle(tuple(trajectory[0, r, :2]), radius, fill=False, color=colours[r], linewidth=1.0))
    lines = [ax.plot([], [], color=colours[r], linewidth=1.0)[0] for r in range(R)]
    heads = [ax.plot([], [], color="black", linewidth=1.0)[0] for r in range(R)]
    stars = {r: ax.plot([], [], marker="*", color="gold", markersize=12, markeredgecolor="black")[0] for r in bulbs}
    bodies = [ax.add_patch(Circle((0, 0), radius, color=colours[r], alpha=0.8)) for r in range(R)]
    update = overlay(ax) if overlay is not None else None
    frames = []
    steps = list(range(0, len(trajectory), max(1, every)))
    if steps[-1] != len(trajectory) - 1:  # always end on the last pose, once
        steps.append(len(trajectory) - 1)
    for t in steps:
        for r in range(R):
            x, y, th = trajectory[t, r]
            lines[r].set_data(trajectory[: t + 1, r, 0], trajectory[: t + 1, r, 1])
            heads[r].set_data([x, x + radius * np.cos(th)], [y, y + radius * np.sin(th)])
            bodies[r].center = (x, y)
            if r in stars:
                stars[r].set_data([x], [y])
        if update is not None:
            update(t)
        fig.canvas.draw()
        frames.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3]).quantize(colors=64))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)
    tmp.replace(path)
    return path
