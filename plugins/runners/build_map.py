"""Runner ``build_map``: drive a robot around (a random walk) and build an occupancy grid from one of its
range sensors at the true poses (thesis 2.2: a guided robot, known poses, no SLAM; Figs. 2.6 left, 2.8, 2.9 left).

The ``controller`` drives ``n_envs`` episodes side by side (with ``world.start=random`` each starts
somewhere else, so one map gathers several walks and covers the arena sooner); every ``map_every``
steps the reading of the robot's sensor ``sensor`` in every episode goes into the ``mapper``. Writes:

- ``map.yaml`` + ``map.pgm``: the built map in the ROS map_server format, loadable as a world
  (``world.arena.map=<run dir>/map.yaml``); with ``clearance`` > 0 also ``map_clearance.yaml/.pgm``,
  the map with that side clearance to every obstacle (Fig. 2.9 left);
- ``figures/map.png`` (and ``figures/map_clearance.png``): the occupancy probabilities, unknown grey;
- ``metrics.json``: cells known, occupied and free, and the agreement with the arena's true grid
  (``plugins.mapping.occupancy.true_grid``: the walls rasterised, or a map arena's wall surfaces):
  precision and recall of the occupied cells within one cell, the share of free cells that are truly free.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from framework.build import component_field
from framework.errors import ConfigError
from framework.hookspecs import hookimpl
from framework.interfaces import Preprocessor, Runner
from framework.schema import bounded
from framework.world.grid import write_map
from plugins.mapping.occupancy import OccupancyMapper, agreement, true_grid, with_clearance
from plugins.mapping.walk import random_walk
from plugins.tasks.loop import SensorimotorLoop


@dataclass
class BuildMapConfig:
    steps: int = bounded(3000, ge=1)  # world steps of every episode
    n_envs: int = bounded(8, ge=1)  # random walks integrated into the one map
    sensor: str = "ir"  # the robot's range sensor the map is built from
    map_every: int = bounded(1, ge=1)  # integrate a reading every this many steps
    clearance: float = bounded(0.0, ge=0)  # m of side clearance in map_clearance.yaml (0: not written)
    inputs: Optional[list[str]] = None  # robot sensors the controller sees (None: all, in order)
    preprocess: list[Any] = component_field("preprocessor", default_factory=list)
    mapper: Any = component_field("mapper", default_factory=lambda: {"plugin": "occupancy"})
    figure: bool = True


class BuildMap(Runner):
    """A controller's random walk in ``n_envs`` episodes, its sensor readings integrated into one map."""

    metric_names = (
        "arena",
        "sensor",
        "steps",
        "episodes",
        "resolution",
        "cells",
        "distance_m",
        "cells_known",
        "cells_occupied",
        "cells_free",
        "cells_truly_occupied",
        "precision_1cell",
        "recall_1cell",
        "free_correct",
        "clearance_m",
        "cells_occupied_with_clearance",
    )

    def __init__(self, config: BuildMapConfig, *, preprocess: list[Preprocessor], mapper: OccupancyMapper):
        c = self.config = config
        self.steps, self.n_envs, self.sensor, self.map_every = c.steps, c.n_envs, c.sensor, c.map_every
        self.clearance, self.inputs, self.preprocess = float(c.clearance), c.inputs, list(preprocess)
        self.mapper, self.figure = mapper, c.figure

    def run(self, ctx):
        cfg = ctx.cfg
        ctx.require("build_map", "robot", "world", "controller")
        robot = ctx.build("robot", cfg.robot, where="robot")
        if self.sensor not in robot.sensors:
            raise ConfigError(f"runner.sensor: the robot has no sensor '{self.sensor}'; it has {list(robot.sensors)}")
        world = ctx.build(
            "world",
            cfg.world,
            where="world",
            body=robot.body,
            n_envs=self.n_envs,
            n_robots=1,
            mounted_lights=robot.mounted_lights,
        )
        loop = SensorimotorLoop(robot, self.inputs, self.preprocess, [], where="runner")
        controller = ctx.build("controller", cfg.controller, where="controller", n_inputs=loop.n_inputs, n_outputs=2)
        started = time.perf_counter()
        trajectory = random_walk(
            ctx,
            robot,
            world,
            controller,
            loop,
            self.mapper,
            self.sensor,
            self.steps,
            self.map_every,
            f"controller '{cfg.controller.get('plugin')}'",
        )
        seconds = time.perf_counter() - started

        built = self.mapper.occupancy_grid()
        write_map(built, ctx.path("map.yaml"))
        truth = true_grid(world.arena, built.resolution)
        if truth is None:
            ctx.log(
                f"build_map: {world.arena.source} is a map of another resolution than the mapper's "
                f"{built.resolution:g} m; no agreement metrics"
            )
        metrics = {
            "arena": world.arena.name,
            "sensor": self.sensor,
            "steps": self.steps,
            "episodes": self.n_envs,
            "resolution": built.resolution,
            "cells": int(built.values.size),
            "distance_m": float(np.linalg.norm(np.diff(trajectory, axis=0), axis=-1).sum()),
            **(agreement(built, truth) if truth is not None else {}),
        }
        grids = {"map": built}
        if self.clearance > 0:
            grids["map_clearance"] = with_clearance(built, self.clearance)
            write_map(grids["map_clearance"], ctx.path("map_clearance.yaml"))
            metrics["clearance_m"] = self.clearance
            metrics["cells_occupied_with_clearance"] = int((grids["map_clearance"].values >= 65).sum())
        ctx.write_json(
            "timings.json", {"seconds": seconds, "steps_per_s": self.steps * self.n_envs / max(seconds, 1e-9)}
        )
        if self.figure:
            for name, grid in grids.items():
                title = (
                    f"{world.arena.name}: {name.replace('_', ' ')} from {self.sensor} "
                    f"({self.n_envs} x {self.steps} steps)"
                )
                # about two pixels a cell, so that a one-cell wall of a large map still shows
                dpi = int(np.clip(2 * grid.shape[1] / 7, 100, 300))
                ctx.save_figure(
                    map_figure(grid, trajectory if name == "map" else None, title), f"figures/{name}.png", dpi=dpi
                )
        return metrics


def map_figure(grid, trajectory: np.ndarray | None, title: str):
    """The map's occupancy probabilities (black occupied, white free, grey unknown), optionally with the
    walks ``trajectory [T, B, 2]`` that built it."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    x0, y0, x1, y1 = grid.bounds
    w, h = x1 - x0, y1 - y0
    fig = Figure(figsize=(7, max(2.5, 7 * h / w)) if w >= h else (max(3, 7 * w / h) + 1, 7))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    shade = np.where(grid.values < 0, 0.5, 1.0 - grid.values / 100.0)
    ax.imshow(shade, origin="lower", cmap="gray", vmin=0, vmax=1, interpolation="nearest", extent=(x0, x1, y0, y1))
    if trajectory is not None:
        for b in range(trajectory.shape[1]):
            ax.plot(trajectory[:, b, 0], trajectory[:, b, 1], linewidth=0.4, alpha=0.6)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=9)
    return fig


@hookimpl
def register_components(register):
    register(
        "runner",
        "build_map",
        BuildMap,
        BuildMapConfig,
        "occupancy-grid mapping at known poses from a random walk (thesis 2.2, Figs. 2.6 left, 2.8, 2.9 left)",
    )
