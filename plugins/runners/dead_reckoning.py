"""Runner ``dead_reckoning``: open-loop squares and the drift of wheel odometry (thesis 2.3, Fig. 2.2).

The thesis ordered an E-puck to make ten 30 cm squares and filmed how far the real path drifted from
the one its encoders reported ("odometry errors are caused mostly by rotation movement"). Here the
robot drives a scripted command sequence: ``side`` metres forward, 90 degrees on the spot (to the
``turn`` side), four times a square, ``squares`` times, at ``speed`` (a fraction of the motors'
maximum). The world moves the robot exactly as commanded (the true path, squares of exactly ``side``,
unless the robot has ``motor_noise``), while the robot's odometry sensor (``plugins.sensors.odometry``:
the dead-reckoning equations of section 2.3 with its error terms) estimates the pose from the wheel
encoders, starting at the true pose. The two paths differ the way the thesis' filmed and reported ones
do, with the roles swapped: here the truth is the square and the estimate drifts.

Each segment takes a whole number of steps, its wheel speed scaled down so that the segment ends
exactly at its length or angle. Writes ``figures/dead_reckoning.png`` (true vs dead-reckoned path of
episode 0, like Fig. 2.2 right) and metrics: the position (cm) and heading (deg) error at the end and
after each square, averaged over the ``n_envs`` episodes (they differ only by the odometry's random error).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from framework.errors import ConfigError, UserError
from framework.hookspecs import hookimpl
from framework.interfaces import Runner
from framework.schema import bounded

TURNS = {"left": 1.0, "right": -1.0}


@dataclass
class DeadReckoningConfig:
    squares: int = bounded(10, ge=1)  # thesis Fig. 2.2: ten squares
    side: float = bounded(0.30, gt=0)  # m; thesis Fig. 2.2: 30 cm
    speed: float = bounded(0.5, gt=0, le=1)  # fraction of the maximum wheel speed
    turn: str = "left"  # left (counter-clockwise squares) or right
    odometry: str = "odometry"  # the robot's odometry sensor
    n_envs: int = bounded(1, ge=1)  # episodes side by side (each draws its own odometry noise)
    figure: bool = True

    def __post_init__(self):
        if self.turn not in TURNS:
            raise ConfigError(f"turn: '{self.turn}' is not one of {', '.join(TURNS)}")


def square_script(side: float, axle: float, speed: float, dt: float, turn: float) -> list[tuple[int, float, float]]:
    """One square as ``(steps, left, right)`` wheel-surface speeds (m/s): forward ``side``, then a quarter
    turn on the spot, four times; each segment a whole number of steps of at most ``speed`` m/s."""
    arc = axle / 2 * math.pi / 2  # each wheel's travel in a quarter turn on the spot
    n_side, n_turn = math.ceil(side / (speed * dt)), math.ceil(arc / (speed * dt))
    v, w = side / (n_side * dt), arc / (n_turn * dt)
    return [(n_side, v, v), (n_turn, -turn * w, turn * w)] * 4


class DeadReckoning(Runner):
    """Scripted squares; the true path (world) against the dead-reckoned one (odometry)."""

    metric_names = (
        "squares",
        "side_m",
        "episodes",
        "steps",
        "path_length_m",
        "final_position_error_cm",
        "final_heading_error_deg",
        "max_position_error_cm",
        "position_error_after_square_cm",
        "heading_error_after_square_deg",
    )

    def __init__(self, config: DeadReckoningConfig):
        c = self.config = config
        self.squares, self.side, self.speed, self.turn = c.squares, float(c.side), float(c.speed), c.turn
        self.odometry, self.n_envs, self.figure = c.odometry, c.n_envs, c.figure

    def run(self, ctx):
        cfg = ctx.cfg
        ctx.require("dead_reckoning", "robot", "world")
        robot = ctx.build("robot", cfg.robot, where="robot")
        if self.odometry not in robot.sensors:
            raise ConfigError(
                f"runner.odometry: the robot has no sensor '{self.odometry}'; it has {list(robot.sensors)} "
                "(+robot.sensors.odometry={plugin: odometry})"
            )
        odometry = robot.sensors[self.odometry]
        world = ctx.build(
            "world",
            cfg.world,
            where="world",
            body=robot.body,
            n_envs=self.n_envs,
            n_robots=1,
            mounted_lights=robot.mounted_lights,
        )
        body = robot.body
        script = square_script(
            self.side, body.axle, self.speed * body.max_wheel_speed * body.metres_per_unit, world.dt, TURNS[self.turn]
        )
        world.reset(ctx.rng("world"))
        robot.reset(ctx.rng("robot"))
        odometry.read(world)  # starts the estimate at the true pose
        truth, estimate, square_ends = [world.poses[:, 0].copy()], [odometry.estimate[:, 0].copy()], []
        for _ in range(self.squares):
            for n, left, right in script:
                commands = np.tile([left / body.metres_per_unit, right / body.metres_per_unit], (self.n_envs, 1, 1))
                for _ in range(n):
                    speeds = robot.wheel_speeds(commands, source="runner 'dead_reckoning'")
                    if np.asarray(world.step(speeds)).any():
                        raise UserError(
                            f"runner 'dead_reckoning': the squares hit a wall of {world.arena.source} at "
                            f"{np.round(world.poses[:, 0, :2], 3).tolist()}; start where there is room "
                            f"for {self.side:g} m squares (world.arena.start_poses)"
                        )
                    odometry.read(world)
                    truth.append(world.poses[:, 0].copy())
                    estimate.append(odometry.estimate[:, 0].copy())
            square_ends.append(len(truth) - 1)
        truth, estimate = np.stack(truth), np.stack(estimate)  # [T + 1, B, 3]
        position_cm = 100 * np.hypot(*(estimate[..., :2] - truth[..., :2]).transpose(2, 0, 1))  # [T + 1, B]
        heading_deg = np.degrees(np.abs((estimate[..., 2] - truth[..., 2] + np.pi) % (2 * np.pi) - np.pi))
        metrics = {
            "squares": self.squares,
            "side_m": self.side,
            "episodes": self.n_envs,
            "steps": len(truth) - 1,
            "path_length_m": float(np.hypot(*np.diff(truth[:, 0, :2], axis=0).T).sum()),
            "final_position_error_cm": float(position_cm[-1].mean()),
            "final_heading_error_deg": float(heading_deg[-1].mean()),
            "max_position_error_cm": float(position_cm.max(axis=0).mean()),
            "position_error_after_square_cm": position_cm[square_ends].mean(axis=1).round(4).tolist(),
            "heading_error_after_square_deg": heading_deg[square_ends].mean(axis=1).round(4).tolist(),
        }
        ctx.write_json(
            "trajectories.json", {"truth": truth[:, 0].round(6).tolist(), "estimate": estimate[:, 0].round(6).tolist()}
        )
        if self.figure:
            ctx.save_figure(
                self._figure(world.arena, truth[:, 0], estimate[:, 0], metrics), "figures/dead_reckoning.png"
            )
            from plugins.worlds.replay import save_trajectories

            save_trajectories(
                ctx,
                world.arena,
                {"true pose": truth[:, 0], "dead reckoning": estimate[:, 0]},
                dt=float(world.dt),
                radius=body.radius,
                title=f"{world.arena.name}: dead reckoning, episode 0",
            )
        return metrics

    def _figure(self, arena, truth: np.ndarray, estimate: np.ndarray, metrics: dict):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from plugins.worlds.render import draw_arena

        fig = Figure(figsize=(6.5, 6))
        FigureCanvasAgg(fig)
        ax = fig.subplots()
        draw_arena(ax, arena)
        ax.plot(truth[:, 0], truth[:, 1], color="black", linewidth=1.2, label="true path")
        ax.plot(estimate[:, 0], estimate[:, 1], color="tab:red", linewidth=0.8, label="dead reckoning")
        ax.plot(*truth[0, :2], marker="o", color="black")
        paths = np.concatenate([truth[:, :2], estimate[:, :2]])  # a drifting estimate may leave the arena
        x0, y0, x1, y1 = arena.bounds
        ax.set_xlim(min(x0, paths[:, 0].min() - 0.02), max(x1, paths[:, 0].max() + 0.02))
        ax.set_ylim(min(y0, paths[:, 1].min() - 0.02), max(y1, paths[:, 1].max() + 0.02))
        ax.legend(loc="upper right", fontsize=8)
        ax.set_title(
            f"{self.squares} squares of {100 * self.side:g} cm: final error "
            f"{metrics['final_position_error_cm']:.1f} cm, {metrics['final_heading_error_deg']:.1f} deg",
            fontsize=9,
        )
        return fig


@hookimpl
def register_components(register):
    register(
        "runner",
        "dead_reckoning",
        DeadReckoning,
        DeadReckoningConfig,
        "open-loop squares with wheel odometry: true vs dead-reckoned path (thesis 2.3, Fig. 2.2)",
    )
