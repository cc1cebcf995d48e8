"""Navigate with the hybrid agent's motion layer (thesis 2.6, Figs. 2.8-2.10): localize from an unknown
start, then drive to each goal in turn down the planner's value function, the reactive layer avoiding
what comes too close.

Each step: the odometry increment moves the belief (``localizer.predict``), the robot's sensor readings
weigh it (``localizer.update``), and the agent acts on the estimate. Until the belief is localized (its
position standard deviation, the square root of the larger eigenvalue of the x-y covariance, below
``localized_std``) the ``localize_layers`` drive (a wandering obstacle avoider: motion makes a laser
scan informative); after that the ``layers`` (avoidance over ``follow_plan`` over ``halt``) drive to the
goals. The run ends when the last goal is reached or after ``steps``.

Metrics: ``goals_reached``, ``localized`` and ``localized_after_s`` (simulated seconds), the localization
error (m) mean over the steps after localization and at the end, ``path_length_m`` (true distance
driven), ``collisions`` (steps in contact with a wall), ``back_offs`` (times ``BackOff`` reversed the
robot). Figures: the map with the value function of the last goal, the true and estimated
trajectories, the particles at the end (Fig. 2.9 right, 2.10), and the particle cloud at the start and
at localization.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from framework.build import component_field
from framework.errors import ConfigError
from framework.hookspecs import hookimpl
from framework.interfaces import Runner
from framework.schema import bounded
from plugins.navigation import LASER_AVOIDANCE, NavigationStack, one_robot, particles


@dataclass
class NavigateConfig:
    goals: list[Any] = field(default_factory=list)  # [[x, y], ...] m, visited in order; empty: the arena's route
    steps: int = bounded(3000, ge=1)  # the step budget of the whole run
    known_start: bool = False  # true: the localizer starts at the true pose (tracking, not global)
    localized_std: float = bounded(0.25, gt=0)  # m: the belief counts as localized below this position std
    sensors: list[str] = field(default_factory=lambda: ["laser"])  # readings handed to localizer.update
    layers: list[Any] = component_field(
        "layer",
        built=False,
        default_factory=lambda: [dict(LASER_AVOIDANCE), {"plugin": "follow_plan"}, {"plugin": "halt"}],
    )
    localize_layers: list[Any] = component_field(
        "layer", built=False, default_factory=lambda: [{**LASER_AVOIDANCE, "threshold": 0.0}]
    )
    back_off_distance: float = bounded(
        0.1, gt=0
    )  # m ahead of the bumper: the laser sees this close -> reverse (BackOff)
    back_off_steps: int = bounded(8, ge=0)  # steps of reversing (0: no back-off)
    figure: bool = True

    def __post_init__(self):
        goal_points(self.goals)
        for name in ("layers", "localize_layers"):
            if not getattr(self, name):
                raise ConfigError(
                    f"{name}: an agent needs at least one layer, e.g. [{{plugin: follow_plan}}, {{plugin: halt}}]"
                )


def goal_points(goals) -> np.ndarray | None:
    """``float[G, 2]`` of ``goals`` (None when empty), or ``ConfigError("goals: ...")``."""
    if not len(goals):
        return None
    try:
        points = np.asarray(goals, dtype=np.float64).reshape(-1, 2)
    except (TypeError, ValueError):
        points = None
    if points is None or not np.isfinite(points).all():
        raise ConfigError(f"goals: a list of [x, y] points (m), got {goals!r}")
    return points


class Navigate(Runner):
    """Localize, then drive to goals with the planner and the reactive layer (thesis 2.6)."""

    metric_names = (
        "goals",
        "goals_reached",
        "localized",
        "localized_after_steps",
        "localized_after_s",
        "localization_error_m_mean",
        "localization_error_m_final",
        "path_length_m",
        "collisions",
        "back_offs",
        "steps",
    )

    def __init__(self, config: NavigateConfig):
        c = self.config = config
        self.back_off_distance, self.back_off_steps = float(c.back_off_distance), int(c.back_off_steps)
        self.goals = goal_points(c.goals)
        self.steps, self.known_start, self.localized_std = int(c.steps), bool(c.known_start), float(c.localized_std)
        self.sensors, self.layers, self.localize_layers = list(c.sensors), list(c.layers), list(c.localize_layers)
        self.figure = c.figure

    def setup(self, ctx) -> tuple[NavigationStack, np.ndarray]:
        robot, world = one_robot(ctx, "navigate", self.sensors)
        nav = NavigationStack.build(
            ctx,
            robot,
            world,
            sensors=self.sensors,
            layers=self.layers,
            localize_layers=self.localize_layers,
            back_off_distance=self.back_off_distance,
            back_off_steps=self.back_off_steps,
        )
        goals = self.goals if self.goals is not None else world.arena.route
        if len(goals) == 0:
            raise ConfigError("runner.goals: give goals [[x, y], ...] (m); the world's arena has no route either")
        return nav, goals

    def run(self, ctx):
        nav, goals = self.setup(ctx)
        world = nav.world
        nav.reset(ctx, known_start=self.known_start)
        clouds = {"start": particles(nav.localizer)}
        errors, crashes = [], 0
        localized_at, goal_index, value_functions = None, 0, []
        for t in ctx.progress(range(self.steps), total=self.steps, desc="navigate"):
            nav.sense()
            if localized_at is None and nav.std < self.localized_std:
                localized_at = t
                clouds["localized"] = particles(nav.localizer)
                value_functions.append(nav.go_to(goals[goal_index : goal_index + 1]))
            if localized_at is not None and nav.arrived():
                goal_index += 1
                if goal_index == len(goals):
                    break
                value_functions.append(nav.go_to(goals[goal_index : goal_index + 1]))
            crashes += int(nav.step(localized=localized_at is not None))
            if localized_at is not None:
                truth, estimate = nav.trajectory.true[-1], nav.trajectory.estimate[-1]
                errors.append(float(np.hypot(*(truth[:2] - estimate[:2]))))
        truth, estimates = np.array(nav.trajectory.true), np.array(nav.trajectory.estimate)
        clouds["end"] = particles(nav.localizer)
        dt = float(getattr(world, "dt", 0.0))
        metrics = {
            "goals": len(goals),
            "goals_reached": int(goal_index),
            "localized": localized_at is not None,
            "localized_after_steps": localized_at,
            "localized_after_s": None if localized_at is None else round(localized_at * dt, 3),
            "localization_error_m_mean": float(np.mean(errors)) if errors else None,
            "localization_error_m_final": float(np.hypot(*(truth[-1][:2] - estimates[-1][:2]))),
            "path_length_m": float(np.hypot(*np.diff(truth[:, :2], axis=0).T).sum()),
            "collisions": crashes,
            "back_offs": nav.back_offs,
            "steps": len(truth) - 1,
        }
        ctx.write_json("trajectory.json", {"true": truth.round(4).tolist(), "estimate": estimates.round(4).tolist()})
        if self.figure:
            ctx.save_figure(
                self._figure(world, truth, estimates, clouds, goals, value_functions, metrics), "figures/navigation.png"
            )
            from plugins.worlds.replay import save_trajectories

            save_trajectories(
                ctx,
                world.arena,
                {"true pose": truth, "estimate": estimates},
                dt=float(world.dt),
                radius=world.body.radius,
                title=f"{world.arena.name}: navigation",
                markers={"goals": goals},
            )
        return {k: v for k, v in metrics.items() if v is not None}

    @staticmethod
    def _figure(world, truth, estimates, clouds, goals, value_functions, metrics):
        from plugins.worlds.render import trajectory_figure

        fig = trajectory_figure(
            world.arena,
            truth[:, None, :],
            world.body.radius,
            title=(
                f"{world.arena.name}: {metrics['goals_reached']}/{metrics['goals']} goals, "
                + (
                    f"error {metrics['localization_error_m_mean']:.2f} m"
                    if metrics["localization_error_m_mean"] is not None
                    else "never localized"
                )
                + f", {metrics['collisions']} collisions"
            ),
        )
        ax = fig.axes[0]
        if value_functions:
            values = value_functions[-1]
            shown = np.where(np.isfinite(values.values), values.values, np.nan)
            x0, y0 = values.origin[:2]
            h, w = shown.shape
            image = ax.imshow(
                shown,
                origin="lower",
                cmap="viridis",
                alpha=0.45,
                interpolation="nearest",
                extent=(x0, x0 + w * values.resolution, y0, y0 + h * values.resolution),
            )
            fig.colorbar(image, ax=ax, shrink=0.8, label="cost-to-go to the last goal (m of path, occupancy-weighted)")
        ax.plot(estimates[:, 0], estimates[:, 1], color="tab:red", linewidth=0.8, linestyle="--", label="estimate")
        for label, colour in (("start", "0.5"), ("end", "tab:red")):
            if clouds.get(label) is not None:
                ax.plot(*clouds[label].T, ",", color=colour, alpha=0.5)
        ax.plot(goals[:, 0], goals[:, 1], "o", color="gold", markeredgecolor="black", markersize=8, label="goals")
        ax.legend(loc="upper right", fontsize=7)
        return fig


@hookimpl
def register_components(register):
    register("runner", "navigate", Navigate, NavigateConfig)
