"""Runner ``plan``: plan a path from the world's start pose to a goal and write what the planner computed.

Builds the robot and the world as ``simulate`` does (the world's start rule gives the start pose, its
arena or map is the grid) and the ``planner`` (default ``value_iteration``), plans to ``goal`` and writes

- ``grid.npy``: ``bool[H, W]``, true where the planner may not go (the grid it planned on, after the
  clearance; row 0 at the map's lower edge, as in the world);
- ``values.npy``: ``float64[H, W]`` cost-to-go in metres, inf where no goal can be reached;
- ``path.json``: ``{"points": [[x, y], ...], "length_m": ...}`` (m), the steepest descent from the start;
- ``figures/plan.png``: the map shaded by value, the path, the start and the goal (thesis Fig. 2.6 right,
  Fig. 2.9 right).

A goal outside the map, in an obstacle, or that cannot be reached from the start is a ``UserError`` (exit 2)
saying which. The planning time goes to ``timings.json``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from framework.errors import ConfigError, UserError
from framework.hookspecs import hookimpl
from framework.interfaces import Planner, Runner
from plugins.planners.value_iteration import path_length

#: The planner of a plan run whose config names none.
DEFAULT_PLANNER = {"plugin": "value_iteration"}


@dataclass
class PlanConfig:
    goal: Optional[list[float]] = None  # [x, y] m (the experiment's `goal=[x,y]`)
    figure: bool = True

    def __post_init__(self):
        if self.goal is None:
            raise ConfigError("goal: none given; give one in metres, e.g. `embodied experiment=plan goal=[0.85,0.15]`")
        goal = np.asarray(self.goal, dtype=np.float64)
        if goal.shape != (2,) or not np.isfinite(goal).all():
            raise ConfigError(f"goal: a point [x, y] in metres, got {list(self.goal)!r}")


def plan_figure(value_function, start: np.ndarray, goal: np.ndarray, path: np.ndarray, title: str):
    """The map shaded by cost-to-go (brighter is farther, as in the thesis), impassable and unreachable
    cells navy, the path, the start (blue) and the goal (red)."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    x0, y0, x1, y1 = value_function.geometry.bounds
    fig = Figure(figsize=(7.0, 7.0 * (y1 - y0) / max(x1 - x0, 1e-9) + 0.6))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    cmap = matplotlib.colormaps["gray"].with_extremes(bad="#2b3a67")  # navy, apart from the dark goal region
    values = np.ma.masked_invalid(value_function.values)
    image = ax.imshow(values, origin="lower", extent=(x0, x1, y0, y1), cmap=cmap, interpolation="nearest")
    fig.colorbar(image, ax=ax, label="cost-to-go (m)", shrink=0.8)
    ax.plot(path[:, 0], path[:, 1], color="tab:orange", lw=1.5, label=f"path ({path_length(path):.2f} m)")
    side = 2.0 * value_function.resolution
    for point, colour, label in ((start, "tab:blue", "start"), (goal, "tab:red", "goal")):
        ax.scatter([point[0]], [point[1]], marker="s", s=60, color=colour, edgecolors="white", label=label, zorder=3)
    ax.set_xlim(x0 - side, x1 + side)
    ax.set_ylim(y0 - side, y1 + side)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.legend(loc="best", fontsize="small")
    return fig


def unreachable_reason(value_function, start: np.ndarray) -> str:
    """Why no path leads from ``start`` to a goal, in words."""
    geometry = value_function.geometry
    row, col = geometry.cell_of(start)
    if not geometry.contains(row, col):
        return f"the start is outside the map {[round(b, 4) for b in geometry.bounds]}"
    if value_function.blocked[row, col]:
        return (
            "the start is in an obstacle or within the clearance of one, with no reachable cell within "
            "the clearance and two cells"
        )
    return "no passable cells connect them (walls, unknown cells or the clearance close every way)"


class PlanRunner(Runner):
    """Plan from the world's start pose to ``goal``; write the grid, the values, the path and a figure."""

    metric_names = (
        "arena",
        "grid",
        "resolution",
        "start",
        "goal",
        "path_length_m",
        "path_cells",
        "cost_to_go_m",
        "sweeps",
        "converged",
        "reachable_cells",
        "reachable_fraction",
    )

    def __init__(self, config: PlanConfig):
        self.config = config
        self.goal, self.figure = np.asarray(config.goal, dtype=np.float64), config.figure

    def setup(self, ctx) -> tuple[Any, Planner, np.ndarray]:
        """``(world, planner, start xy)``: the world reset by its start rule, with the robot's body."""
        cfg = ctx.cfg
        ctx.require("plan", "robot", "world")
        robot = ctx.build("robot", cfg.robot, where="robot")
        world = ctx.build("world", cfg.world, where="world", body=robot.body, n_envs=1, n_robots=1)
        node = cfg.get("planner") or DEFAULT_PLANNER
        planner = ctx.build("planner", node, where="planner")
        if not isinstance(planner, Planner):
            raise ConfigError(f"planner: '{node['plugin']}' is a {type(planner).__name__}, not a Planner")
        world.reset(ctx.rng("world"))
        return world, planner, np.asarray(world.poses[0, 0, :2], dtype=np.float64)

    def run(self, ctx) -> dict[str, Any]:
        world, planner, start = self.setup(ctx)
        started = time.perf_counter()
        value_function = planner.plan(world.arena, self.goal[None, :])
        seconds = time.perf_counter() - started
        path = value_function.path(start)
        start_text, goal_text = np.round(start, 4).tolist(), np.round(self.goal, 4).tolist()
        if len(path) == 0:
            raise UserError(
                f"goal {goal_text} is unreachable from the start {start_text}: "
                f"{unreachable_reason(value_function, start)}"
            )
        values = value_function.values
        ctx.write_npy("grid.npy", np.asarray(value_function.blocked, dtype=bool))
        ctx.write_npy("values.npy", np.asarray(values, dtype=np.float64))
        length = path_length(path)
        ctx.write_json("path.json", {"points": path.tolist(), "length_m": length})
        ctx.write_json("timings.json", {"plan_s": seconds})
        if self.figure:
            title = f"{world.arena.name}: {type(planner).__name__} ({value_function.sweeps} sweeps)"
            ctx.save_figure(plan_figure(value_function, start, self.goal, path, title), "figures/plan.png")
        passable = int((~value_function.blocked).sum())
        reachable = int(np.isfinite(values).sum())
        ctx.log(
            f"path of {length:.3f} m from {start_text} to {goal_text} ({len(path)} cells, "
            f"{value_function.sweeps} sweeps) -> {ctx.path('path.json')}"
        )
        return {
            "arena": world.arena.name,
            "grid": list(values.shape),
            "resolution": value_function.resolution,
            "start": start_text,
            "goal": goal_text,
            "path_length_m": length,
            "path_cells": len(path),
            "cost_to_go_m": float(values[value_function.entry_cell(start)]),
            "sweeps": value_function.sweeps,
            "converged": value_function.converged,
            "reachable_cells": reachable,
            "reachable_fraction": reachable / passable,
        }


@hookimpl
def register_components(register):
    register(
        "runner",
        "plan",
        PlanRunner,
        PlanConfig,
        "plan from the world's start pose to goal=[x,y]; writes grid.npy, values.npy, path.json, figures/plan.png",
    )
