"""Runner ``localization``: thesis Table 2.1, the localization error of dead reckoning, Monte-Carlo
localization without and with landmarks, and an EKF, over runs along a route.

All ``runs`` are one batched world of ``runs`` episodes (one robot each), every episode with its own
filters. Each run starts at the arena's first start pose, moved by up to ``start_spread`` (m, rad) so
that the runs differ, turns on the spot for ``look_around`` steps (the camera sweeps the arena) and then
drives the route (``world.arena.route``, thesis Fig. 2.6, or ``route`` here) ``passes`` times, every other
one backwards, with the waypoint follower ``follow``, steered by the true pose (``steer_by: true``) so
that every estimator is judged on the same path; ``steer_by: <row>`` steers by that filter's estimate
instead, as the thesis robot did. Each step: the odometry sensor's increment goes to every filter's
``predict``, the other sensors' readings to its ``update``; dead reckoning is the odometry sensor's own
``estimate``.

Start protocols (``starts``): each localizer runs once per protocol, "unknown" resets it to the uniform
belief (``pose=None``; the thesis: "the localization algorithm was reset on each run, so that the robot
did not know its starting position"), "known" at the true start pose (tracking). A localizer's first
protocol is its row ``error_cm.<name>``, the one compared with the thesis; the others are
``error_cm.<name>_<protocol>_start``.

Mean error (metrics ``error_cm.<row>``, table.md): the distance between the true and the estimated
position, averaged over every step from step ``settle_steps`` until the run reaches its last waypoint,
over all runs (the first ``settle_steps`` are the global belief's convergence).

Figures: ``figures/particles.png`` (Fig. 2.3: the particle cloud of an unknown-start filter at the start
and ``cloud_steps`` later, in this arena and in an empty rectangle of the same size with IR bumpers
only, where the symmetry keeps the belief multimodal) and ``figures/trajectory.png`` (run 0: the true
path and every estimate).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np
from omegaconf import OmegaConf

from framework.build import component_field
from framework.errors import ConfigError, UserError
from framework.hookspecs import hookimpl
from framework.interfaces import Runner
from framework.schema import bounded

# Thesis Table 2.1, "Average of a localization error from 30 runs" (cm).
THESIS_CM = {"dead_reckoning": 4.9, "mcl_no_landmarks": 3.75, "mcl_landmarks": 1.43}
LOOK_AROUND = np.array([-0.3, 0.3])  # wheel commands (fractions of the top speed): turn left on the spot
LABELS = {
    "dead_reckoning": "Dead reckoning",
    "mcl_no_landmarks": "MCL (no landmarks)",
    "mcl_landmarks": "MCL (3 landmarks)",
    "ekf": "EKF (3 landmarks)",
}


def rows(starts: dict[str, list[str]]) -> dict[str, tuple[str, str]]:
    """Row name -> (localizer, start protocol): the first protocol keeps the localizer's name (the row
    compared with the thesis), the others are ``<name>_<protocol>_start``."""
    return {
        (name if i == 0 else f"{name}_{start}_start"): (name, start)
        for name, protocols in starts.items()
        for i, start in enumerate(protocols)
    }


@dataclass
class LocalizationConfig:
    runs: int = bounded(30, ge=1)  # thesis 2.5: "put into the arena 30 times"
    max_steps: int = bounded(3000, ge=1)  # a run that has not reached its last waypoint by then stops
    settle_steps: int = bounded(50, ge=0)  # steps before the error counts (the global belief's convergence)
    localizers: dict[str, Any] = component_field(
        "localizer",
        built=False,
        default_factory=lambda: {
            "mcl_no_landmarks": {"plugin": "mcl", "measurements": {"camera": None}},
            "mcl_landmarks": {"plugin": "mcl"},
            "ekf": {"plugin": "ekf"},
        },
    )
    # each localizer's start protocols, the first one the row compared with the thesis: "unknown" (reset
    # with the uniform belief, the thesis protocol) or "known" (reset at the true start pose: tracking)
    starts: dict[str, list[str]] = field(
        default_factory=lambda: {
            "mcl_no_landmarks": ["unknown", "known"],
            "mcl_landmarks": ["unknown", "known"],
            "ekf": ["known"],
        }
    )
    follow: dict[str, Any] = component_field(
        "layer", built=False, default_factory=lambda: {"plugin": "follow_waypoints"}
    )
    route: Optional[list[list[float]]] = None  # [[x, y], ...] m; None: the arena's route
    passes: int = bounded(1, ge=1)  # drives along the route, alternating direction (2: there and back)
    look_around: int = bounded(0, ge=0)  # steps turning on the spot at the start (the camera sweeps the arena)
    steer_by: str = "true"  # true: the true pose; or a row's name (see starts): its estimate
    start_spread: list[float] = bounded(factory=lambda: [0.02, 0.2], ge=0)  # m, rad around the start pose
    odometry: str = "odometry"  # the wheel-encoder sensor in robot.sensors
    cloud_steps: int = bounded(50, ge=0)  # Fig. 2.3: "the state of particle filter 50 steps later"
    figures: bool = True

    def __post_init__(self):
        localizers = [name for name, node in self.localizers.items() if node is not None]
        if not localizers:
            raise ConfigError("localizers: name at least one localizer ({name: {plugin: mcl}})")
        unknown = [n for n in self.starts if n not in localizers]
        if unknown:
            raise ConfigError(f"starts: {unknown} are not among runner.localizers ({', '.join(localizers)})")
        for name in localizers:
            protocols = list(self.starts.get(name) or ["unknown"])
            if not set(protocols) <= {"unknown", "known"} or len(set(protocols)) != len(protocols):
                raise ConfigError(
                    f"starts.{name}: a list of distinct 'unknown' (uniform belief) and 'known' "
                    f"(the true start pose), got {protocols}"
                )
        names = rows({name: list(self.starts.get(name) or ["unknown"]) for name in localizers})
        if self.steer_by != "true" and self.steer_by not in names:
            raise ConfigError(f"steer_by: 'true' or one of the rows {', '.join(names)}, got '{self.steer_by}'")
        if len(self.start_spread) != 2:
            raise ConfigError(f"start_spread: [metres, radians] >= 0, got {self.start_spread}")


class Localization(Runner):
    """Dead reckoning, MCL and EKF side by side on ``runs`` drives along a route."""

    metric_names = ("error_cm", "runs", "route_completed", "steps_mean", "settle_steps", "recoveries")

    def __init__(self, config: LocalizationConfig):
        c = self.config = config
        self.localizers = {name: node for name, node in c.localizers.items() if node is not None}
        self.starts = {name: list(c.starts.get(name) or ["unknown"]) for name in self.localizers}
        self.runs, self.max_steps, self.settle_steps, self.cloud_steps = (
            c.runs,
            c.max_steps,
            c.settle_steps,
            c.cloud_steps,
        )
        self.follow, self.route, self.passes, self.look_around = c.follow, c.route, c.passes, c.look_around
        self.steer_by, self.start_spread, self.odometry, self.figures = (
            c.steer_by,
            c.start_spread,
            c.odometry,
            c.figures,
        )

    def rows(self) -> dict[str, tuple[str, str]]:
        """Row name -> (localizer, start protocol) (``rows``)."""
        return rows(self.starts)

    # ---------------------------------------------------------------------------------------- setup
    def _route(self, world) -> np.ndarray:
        """The waypoints of ``passes`` drives along the route, every other one backwards."""
        route = np.asarray(self.route if self.route is not None else world.arena.route, dtype=np.float64)
        if route.ndim != 2 or route.shape[1] != 2 or len(route) == 0:
            raise UserError(
                f"runner 'localization': {world.arena.source} has no route; give world.arena.route or "
                "runner.route=[[x, y], ...] (m)"
            )
        legs = [route] + [(route[::-1] if k % 2 else route)[1:] for k in range(1, self.passes)]
        return np.concatenate(legs)

    def _starts(self, ctx, world) -> np.ndarray:
        if len(world.arena.start_poses) == 0 or np.isnan(world.arena.start_poses[0, 2]):
            raise UserError(f"runner 'localization': {world.arena.source} needs a start pose with a heading")
        rng = ctx.rng("runner.start")
        spread = np.array([self.start_spread[0], self.start_spread[0], self.start_spread[1]])
        poses = world.arena.start_poses[0] + spread * rng.uniform(-1, 1, (self.runs, 3))
        return poses[:, None, :]

    def _filters(self, ctx, world, robot) -> dict[str, list]:
        """Row name -> one filter per run, each reset by its row's start protocol."""
        filters, truth = {}, world.poses[:, 0]
        for row, (name, start) in self.rows().items():
            # one config path per row and run: build seeds each filter's generator from it, so they draw apart
            filters[row] = [
                ctx.build("localizer", self.localizers[name], f"runner.localizers.{row}[{b}]", world=world, robot=robot)
                for b in range(self.runs)
            ]
            for b, localizer in enumerate(filters[row]):
                localizer.reset(
                    ctx.rng(f"runner.localizers.{row}[{b}].run"), pose=truth[b].copy() if start == "known" else None
                )
        return filters

    # ------------------------------------------------------------------------------------------ run
    def run(self, ctx):
        cfg = ctx.cfg
        ctx.require("localization", "robot", "world")
        robot = ctx.build("robot", cfg.robot, where="robot")
        if self.odometry not in robot.sensors:
            raise ConfigError(
                f"runner.odometry: the robot has no sensor '{self.odometry}' (its sensors: {', '.join(robot.sensors)})"
            )
        world = ctx.build(
            "world",
            cfg.world,
            where="world",
            body=robot.body,
            n_envs=self.runs,
            n_robots=1,
            mounted_lights=robot.mounted_lights,
        )
        route, B = self._route(world), self.runs
        world.reset(ctx.rng("world"), self._starts(ctx, world))
        robot.reset(ctx.rng("robot"))
        filters = self._filters(ctx, world, robot)
        known = {row for row, (_, start) in self.rows().items() if start == "known"}
        followers = [ctx.build("layer", self.follow, "runner.follow", route=route) for _ in range(B)]
        odometry = robot.sensors[self.odometry]
        sensors = {n: s for n, s in robot.sensors.items() if n != self.odometry}
        names = ["dead_reckoning", *filters]
        error_sum, counted = {n: np.zeros(B) for n in names}, np.zeros(B)  # per run
        moving = np.ones(B, dtype=bool)
        steps = np.zeros(B, dtype=np.int64)
        cloud_name = next((n for n in filters if n not in known and hasattr(filters[n][0], "particles")), None)
        clouds, trace = [], {n: [] for n in ["true", *names]}
        started = time.perf_counter()
        increment = odometry.read(world)  # the first read starts dead reckoning at the true pose
        for t in ctx.progress(range(self.max_steps), total=self.max_steps, desc="localization"):
            readings = {n: s.read(world) for n, s in sensors.items()}
            truth = world.poses[:, 0]
            estimates = {"dead_reckoning": odometry.estimate[:, 0].copy()}
            for name, runs in filters.items():
                estimates[name] = np.zeros((B, 3))
                for b in range(B):
                    if t > 0 and moving[b]:
                        runs[b].predict(increment[b, 0])
                        runs[b].update({n: r[b, 0] for n, r in readings.items()})
                    estimates[name][b] = runs[b].estimate()[0]
            if t >= self.settle_steps:
                for name in names:
                    error_sum[name] += moving * np.hypot(*(estimates[name][:, :2] - truth[:, :2]).T)
                counted += moving
            for key, poses in [("true", truth), *estimates.items()]:
                trace[key].append(poses[0].copy())
            if cloud_name is not None and t in (0, self.cloud_steps):
                clouds.append(filters[cloud_name][0].particles.copy())
            steer = truth if self.steer_by == "true" else estimates[self.steer_by]
            commands = np.zeros((B, 1, 2))
            for b in np.flatnonzero(moving):
                command = LOOK_AROUND if t < self.look_around else followers[b].propose({"pose": steer[b]})
                if command is None:
                    moving[b] = False
                else:
                    commands[b, 0] = command
            if not moving.any():
                break
            steps += moving
            world.step(robot.wheel_speeds(commands * robot.body.max_wheel_speed, source="runner.follow"))
            increment = odometry.read(world)
        seconds = time.perf_counter() - started
        errors = {n: round(float(100.0 * error_sum[n].sum() / max(counted.sum(), 1)), 3) for n in names}
        # each run's mean error: a few runs whose global belief settled late can dominate a row's mean
        ctx.write_json(
            "runs.json", {n: np.round(100.0 * error_sum[n] / np.maximum(counted, 1), 3).tolist() for n in names}
        )
        metrics = {
            "error_cm": errors,
            "runs": B,
            "route_completed": int((~moving).sum()),
            "steps_mean": float(steps.mean()),
            "settle_steps": self.settle_steps,
            "recoveries": int(sum(getattr(f, "recoveries", 0) for runs in filters.values() for f in runs)),
        }
        ctx.write_json(
            "timings.json",
            {"seconds": seconds, "filter_updates_per_s": float(steps.sum()) * len(filters) / max(seconds, 1e-9)},
        )
        ctx.write_text("table.md", self.table(errors, metrics))
        if self.figures:
            ctx.save_figure(
                trajectory_figure(world.arena, {k: np.array(v) for k, v in trace.items()}), "figures/trajectory.png"
            )
            panels = [(world.arena, c, f"{cloud_name}: step {s}") for c, s in zip(clouds, (0, self.cloud_steps))]
            panels += self.symmetric_clouds(ctx, robot, world.arena.size)
            if panels:
                ctx.save_figure(particle_figure(panels), "figures/particles.png")
        return metrics

    def table(self, errors: dict[str, float], metrics: dict[str, Any]) -> str:
        rows = {"dead_reckoning": ("dead_reckoning", "known"), **self.rows()}
        lines = ["| Algorithm | start | thesis (cm) | ours (cm) |", "|---|---|---|---|"]
        for row, value in errors.items():
            name, start = rows[row]
            thesis = THESIS_CM.get(row, "")  # only beside the row compared with the thesis
            lines.append(f"| {LABELS.get(name, name)} | {start} | {thesis} | {value:.2f} |")
        compared = [n for n in THESIS_CM if n in errors]
        ordered = sorted(compared, key=errors.get) == sorted(compared, key=THESIS_CM.get)
        at_or_under = [LABELS[n] for n in compared if n != "dead_reckoning" and errors[n] <= THESIS_CM[n]]
        verdict = (
            f"Agreement: the thesis' ordering ({' > '.join(LABELS[n] for n in sorted(compared, key=THESIS_CM.get, reverse=True))}) "
            f"{'holds' if ordered else 'does NOT hold'} here; at or under the thesis' error: "
            f"{', '.join(at_or_under) or 'none'}. Dead reckoning's error depends on the odometry error model "
            "(the robot option) and the route's length, neither of which the thesis gives."
        )
        definition = (
            f"Mean error: the distance between the true and the estimated position, averaged over every step from "
            f"step {metrics['settle_steps']} until the run reached its last waypoint, over all {metrics['runs']} runs "
            f"({metrics['route_completed']} completed the route, {metrics['steps_mean']:.0f} steps on average, the "
            f"route driven {self.passes} time(s), every other one backwards). Start 'unknown': the filter was reset "
            f"to the uniform belief, the thesis' protocol (\"the localization algorithm was reset on each run, so that "
            f"the robot did not know its starting position\"); 'known': reset at the true start pose (tracking), as "
            f"dead reckoning is. The thesis' number sits beside the row compared with it."
        )
        return "\n".join(["# Localization error (thesis Table 2.1)", "", *lines, "", verdict, "", definition, ""])

    def symmetric_clouds(self, ctx, robot, size: tuple[float, float]) -> list:
        """Fig. 2.3 bottom: an IR-only global-start MCL in an empty rectangle, turning in front of a wall."""
        ir_only = next(
            (
                node
                for node in self.localizers.values()
                if node.get("plugin") == "mcl" and (node.get("measurements") or {}).get("camera", 1) is None
            ),
            None,
        )
        if ir_only is None or self.cloud_steps == 0:
            return []
        width, height = size
        node = OmegaConf.to_container(ctx.cfg.world, resolve=True)
        node.update(arena={"name": "empty rectangle", "size": [width, height]}, name="")
        world = ctx.build("world", node, "runner.symmetric_world", body=robot.body, n_envs=1, n_robots=1)
        world.reset(ctx.rng("runner.symmetric_world"), np.array([[[robot.body.radius + 0.01, height / 2, np.pi]]]))
        robot.reset(ctx.rng("runner.symmetric_robot"))
        localizer = ctx.build("localizer", ir_only, "runner.symmetric_localizer", world=world, robot=robot)
        localizer.reset(ctx.rng("runner.symmetric_localizer.run"))
        odometry = robot.sensors[self.odometry]
        sensors = {n: s for n, s in robot.sensors.items() if n != self.odometry}
        odometry.read(world)
        panels = [(world.arena, localizer.particles.copy(), "empty rectangle, IR only: step 0")]
        turn = np.array([[[-0.3, 0.3]]]) * robot.body.max_wheel_speed  # turn on the spot: the bumpers sweep the wall
        for _ in range(self.cloud_steps):
            world.step(robot.wheel_speeds(turn))
            localizer.predict(odometry.read(world)[0, 0])
            localizer.update({n: s.read(world)[0, 0] for n, s in sensors.items()})
        panels.append((world.arena, localizer.particles.copy(), f"empty rectangle, IR only: step {self.cloud_steps}"))
        return panels


# ------------------------------------------------------------------------------------------- figures
def _axes(fig, arena, where):
    from plugins.worlds.render import draw_arena

    ax = fig.add_subplot(*where)
    draw_arena(ax, arena)
    return ax


def trajectory_figure(arena, traces: dict[str, np.ndarray]):
    """Run 0's true path and each estimate (``traces``: name -> poses [T, 3])."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 6.5))
    FigureCanvasAgg(fig)
    ax = _axes(fig, arena, (1, 1, 1))
    for name, poses in traces.items():
        style = {"color": "black", "linewidth": 2.0} if name == "true" else {"linewidth": 1.0}
        ax.plot(poses[:, 0], poses[:, 1], label=LABELS.get(name, name), **style)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title("run 0: true path and estimates")
    fig.tight_layout()
    return fig


def particle_figure(panels: list):
    """Particle clouds, one panel per ``(arena, particles [M, 3], title)``, two per row (Fig. 2.3)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = (len(panels) + 1) // 2
    fig = Figure(figsize=(11, 4.2 * rows))
    FigureCanvasAgg(fig)
    for i, (arena, particles, title) in enumerate(panels):
        ax = _axes(fig, arena, (rows, 2, i + 1))
        ax.plot(particles[:, 0], particles[:, 1], ".", markersize=1.5, color="tab:blue", alpha=0.5)
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


@hookimpl
def register_components(register):
    register(
        "runner",
        "localization",
        Localization,
        LocalizationConfig,
        "thesis Table 2.1: dead reckoning, MCL and EKF errors over runs along a route",
    )
