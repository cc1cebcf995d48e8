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

Mapped first (``mapper``): as the thesis' robot, the runner first builds the arena's occupancy grid from random
walks at the true poses (``plugins.mapping.walk``, experiment ``map_localization_arena``'s walk: the same
``map.yaml``), and the filters weigh readings against that map and the arena's landmarks; every row runs on the
true arena too (``error_cm_true_map``, table.md's last column). ``tuned`` names the parameters chosen until a
thesis number appeared; table.md lists them.

Figures: ``figures/particles.png`` (Fig. 2.3: the particle cloud of an unknown-start filter at the start
and ``cloud_steps`` later, with the true pose, in this arena and in an empty rectangle of the same size with IR bumpers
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
from framework.world.grid import read_map, write_map
from plugins.mapping.occupancy import agreement, true_grid
from plugins.mapping.walk import random_walk
from plugins.tasks.loop import SensorimotorLoop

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
    # Mapped first (thesis 2.5: "As a first step, E-puck robot was guided to map the environment"): map_episodes
    # random walks of map_controller from random starts, map_steps each, the robot's map_sensor integrated by
    # the mapper at the true poses with map_motor_noise on the wheels (experiment map_localization_arena's
    # walk); the filters then weigh readings against that map (its walls, the arena's landmarks), and each
    # localizer row runs on the true arena too. None: the true arena only.
    mapper: Optional[Any] = component_field("mapper", default=None)
    map_controller: Any = component_field("controller", built=False, default_factory=lambda: {"plugin": "braitenberg"})
    map_sensor: str = "ir"
    map_steps: int = bounded(4000, ge=1)
    map_episodes: int = bounded(8, ge=1)
    map_motor_noise: float = bounded(0.05, ge=0, lt=1)
    # parameter -> what it was tuned to (table.md lists them: a number tuned until the thesis' appeared is no
    # reproduction of it)
    tuned: dict[str, str] = field(default_factory=dict)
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

    metric_names = (
        "error_cm",
        "error_cm_true_map",
        "mapping_*",
        "runs",
        "route_completed",
        "steps_mean",
        "settle_steps",
        "recoveries",
    )

    def __init__(self, config: LocalizationConfig, *, mapper=None):
        c = self.config = config
        self.mapper, self.tuned = mapper, dict(c.tuned)
        self.map_controller, self.map_sensor, self.map_steps = c.map_controller, c.map_sensor, c.map_steps
        self.map_episodes, self.map_motor_noise = c.map_episodes, float(c.map_motor_noise)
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

    def variants(self, maps: list[str]) -> dict[str, tuple[str, str, str]]:
        """Filter name -> (row, start protocol, map): every row on each of ``maps``; the first map's keep the
        row's name (the column compared with the thesis), the others' are ``<row>_<map>``."""
        return {
            (row if i == 0 else f"{row}_{label}"): (row, start, label)
            for i, label in enumerate(maps)
            for row, (_, start) in self.rows().items()
        }

    def _filters(self, ctx, maps: dict, robot, truth: np.ndarray) -> dict[str, list]:
        """Filter name (``variants``) -> one filter per run on its map's world, reset by its start protocol."""
        filters = {}
        for key, (row, start, label) in self.variants(list(maps)).items():
            # one config path per row, map and run: build seeds each filter's generator from it, so they draw apart
            # (the true arena's keep the paths they had before maps were built, and so their numbers)
            paths = [
                f"runner.localizers.{row}[{b}]" + ("" if label == "true_map" else f".{label}") for b in range(self.runs)
            ]
            node = self.localizers[self.rows()[row][0]]
            filters[key] = [ctx.build("localizer", node, path, world=maps[label], robot=robot) for path in paths]
            for b, localizer in enumerate(filters[key]):
                localizer.reset(ctx.rng(f"{paths[b]}.run"), pose=truth[b].copy() if start == "known" else None)
        return filters

    def build_map(self, ctx, world) -> tuple[Any, dict[str, Any]]:
        """The mapping walk (``plugins.mapping.walk``, the ``mapper`` fields): writes ``map.yaml`` + ``map.pgm``;
        the world of that map with ``world``'s landmarks, which the filters weigh readings against, and the
        map's agreement with the arena (within one cell)."""
        cfg = ctx.cfg
        robot_node = {**OmegaConf.to_container(cfg.robot, resolve=True), "motor_noise": self.map_motor_noise}
        walker = ctx.build("robot", robot_node, where="robot")
        if self.map_sensor not in walker.sensors:
            raise ConfigError(
                f"runner.map_sensor: the robot has no sensor '{self.map_sensor}'; it has {list(walker.sensors)}"
            )
        world_node = {**OmegaConf.to_container(cfg.world, resolve=True), "start": "random"}
        walks = ctx.build(
            "world",
            world_node,
            where="world",
            body=walker.body,
            n_envs=self.map_episodes,
            n_robots=1,
            mounted_lights=walker.mounted_lights,
        )
        loop = SensorimotorLoop(walker, [self.map_sensor], [], [], where="runner")
        controller = ctx.build(
            "controller", self.map_controller, where="runner.map_controller", n_inputs=loop.n_inputs, n_outputs=2
        )
        random_walk(
            ctx,
            walker,
            walks,
            controller,
            loop,
            self.mapper,
            self.map_sensor,
            self.map_steps,
            1,
            "runner.map_controller",
        )
        path = write_map(self.mapper.occupancy_grid(), ctx.path("map.yaml"))
        built = read_map(path)
        truth = true_grid(world.arena, built.resolution)
        scores = agreement(built, truth) if truth is not None else {}
        arena = world.arena
        landmarks = [
            {"position": [float(x), float(y)], "size": float(size), "colour": colour}
            for (x, y, size), colour in zip(arena.landmarks, arena.landmark_colours)
        ]
        mapped_node = {
            **world_node,
            "arena": {"map": str(path), "name": "built map", "units": "m", "landmarks": landmarks},
        }
        mapped = ctx.build("world", mapped_node, where="runner.mapper", body=walker.body, n_envs=1, n_robots=1)
        return mapped, {
            "mapping_precision": scores.get("precision_1cell"),
            "mapping_recall": scores.get("recall_1cell"),
            "mapping_cells_known": scores.get("cells_known"),
        }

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
        maps, mapping = {"true_map": world}, {}
        if self.mapper is not None:
            mapped, mapping = self.build_map(ctx, world)
            maps = {"built_map": mapped, **maps}
        world.reset(ctx.rng("world"), self._starts(ctx, world))
        robot.reset(ctx.rng("robot"))
        filters, variants = self._filters(ctx, maps, robot, world.poses[:, 0]), self.variants(list(maps))
        known = {key for key, (_, start, _) in variants.items() if start == "known"}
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
                clouds.append((filters[cloud_name][0].particles.copy(), truth[0].copy()))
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
        first = next(iter(maps))
        metrics = {
            "error_cm": {n: e for n, e in errors.items() if n == "dead_reckoning" or variants[n][2] == first},
            **(
                {"error_cm_true_map": {row: errors[n] for n, (row, _, label) in variants.items() if label != first}}
                if len(maps) > 1
                else {}
            ),
            **mapping,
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
        ctx.write_text("table.md", self.table(metrics))
        if self.figures:
            shown = {"true": "true path", "dead_reckoning": LABELS["dead_reckoning"]}
            for key, (row, start, label) in variants.items():
                if label == first:  # the column compared with the thesis
                    shown[key] = f"{LABELS.get(self.rows()[row][0], row)}, {start} start"
            ctx.save_figure(
                trajectory_figure(world.arena, {shown[k]: np.array(trace[k]) for k in shown}), "figures/trajectory.png"
            )
            from plugins.worlds.replay import save_trajectories

            save_trajectories(
                ctx,
                world.arena,
                {shown[k]: np.array(trace[k]) for k in shown},
                dt=float(world.dt),
                radius=robot.body.radius,
                title=f"{world.arena.name}: localization, run 0",
            )
            cloud_label = shown.get(cloud_name, "")
            panels = [
                (world.arena, c, pose, f"{cloud_label}: step {s}")
                for (c, pose), s in zip(clouds, (0, self.cloud_steps))
            ]
            panels += self.symmetric_clouds(ctx, robot, world.arena.size)
            if panels:
                ctx.save_figure(particle_figure(panels), "figures/particles.png")
        return metrics

    def table(self, metrics: dict[str, Any]) -> str:
        errors, true_map = metrics["error_cm"], metrics.get("error_cm_true_map")
        rows = {"dead_reckoning": ("dead_reckoning", "known"), **self.rows()}
        if true_map is None:
            lines = ["| Algorithm | start | thesis (cm) | ours (cm) |", "|---|---|---|---|"]
        else:
            lines = [
                "| Algorithm | start | thesis (cm) | ours, on the built map (cm) | ours, on the true arena (cm) |",
                "|---|---|---|---|---|",
            ]
        for row, value in errors.items():
            name, start = rows[row]
            thesis = THESIS_CM.get(row, "")  # only beside the row compared with the thesis
            other = "" if true_map is None else f" {true_map.get(row, value):.2f} |"  # dead reckoning needs no map
            lines.append(f"| {LABELS.get(name, name)} | {start} | {thesis} | {value:.2f} |{other}")
        compared = [n for n in THESIS_CM if n in errors]
        ordered = sorted(compared, key=errors.get) == sorted(compared, key=THESIS_CM.get)
        at_or_under = [LABELS[n] for n in compared if n != "dead_reckoning" and errors[n] <= THESIS_CM[n]]
        verdict = (
            f"The thesis' ordering ({' > '.join(LABELS[n] for n in sorted(compared, key=THESIS_CM.get, reverse=True))}) "
            f"{'holds' if ordered else 'does NOT hold'} here{' on the built map' if true_map is not None else ''}; "
            f"at or under the thesis' error: {', '.join(at_or_under) or 'none'}."
        )
        if "dead_reckoning" in errors:
            verdict += (
                f" Dead reckoning's {errors['dead_reckoning']:.2f} cm against the thesis' 4.9 is no reproduction: the "
                "thesis gives neither its odometry errors nor its route's length, and"
                + (
                    " ours were chosen to give 4.9 cm (tuned parameters, below)."
                    if self.tuned
                    else " ours are assumed."
                )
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
        parts = ["# Localization error (thesis Table 2.1)", "", *lines, "", verdict, "", definition, ""]
        if true_map is not None:
            precision, recall = metrics.get("mapping_precision"), metrics.get("mapping_recall")
            parts += [
                "Built map: as the thesis' robot (\"As a first step, E-puck robot was guided to map the environment, "
                f'producing the occupancy grid"), ours mapped the arena first ({self.map_episodes} random walks of '
                f"{self.map_steps} steps, {self.map_sensor} at the true poses: map.yaml, "
                + (
                    f"{precision:.3f} of its occupied cells within one cell of a wall, {recall:.3f} of the walls' cells "
                    "within one cell of an occupied one"
                    if precision is not None
                    else "no agreement measured"
                )
                + "); the filters weigh the readings against its walls and the arena's landmarks. The last column is "
                "the same filters on the arena's own walls.",
                "",
            ]
        if self.tuned:
            parts += [
                "Tuned until a thesis number appeared (these rows reproduce nothing of the thesis' through them):",
                "",
                *(f"- `{key}`: {why}" for key, why in self.tuned.items()),
                "",
            ]
        return "\n".join(parts)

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
        panels = [
            (world.arena, localizer.particles.copy(), world.poses[0, 0].copy(), "empty rectangle, IR only: step 0")
        ]
        turn = np.array([[[-0.3, 0.3]]]) * robot.body.max_wheel_speed  # turn on the spot: the bumpers sweep the wall
        for _ in range(self.cloud_steps):
            world.step(robot.wheel_speeds(turn))
            localizer.predict(odometry.read(world)[0, 0])
            localizer.update({n: s.read(world)[0, 0] for n, s in sensors.items()})
        panels.append(
            (
                world.arena,
                localizer.particles.copy(),
                world.poses[0, 0].copy(),
                f"empty rectangle, IR only: step {self.cloud_steps}",
            )
        )
        return panels


# ------------------------------------------------------------------------------------------- figures
def _axes(fig, arena, where):
    from plugins.worlds.render import draw_arena

    ax = fig.add_subplot(*where)
    draw_arena(ax, arena)
    return ax


def trajectory_figure(arena, traces: dict[str, np.ndarray]):
    """Run 0's true path and each estimate (``traces``: legend label -> poses [T, 3], the true path first),
    the legend beside the arena so that it hides no landmark."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 5.5))
    FigureCanvasAgg(fig)
    ax = _axes(fig, arena, (1, 1, 1))
    for i, (label, poses) in enumerate(traces.items()):
        style = {"color": "black", "linewidth": 2.0} if i == 0 else {"linewidth": 1.0}
        ax.plot(poses[:, 0], poses[:, 1], label=label, **style)
    for (x, y, _), colour in zip(arena.landmarks, arena.landmark_colours):
        ax.plot([], [], "s", color=colour, label=f"{colour} landmark")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    ax.set_title("run 0: true path and estimates")
    fig.tight_layout()
    return fig


def particle_figure(panels: list):
    """Particle clouds, one panel per ``(arena, particles [M, 3], true pose [3], title)``, two per row (Fig. 2.3)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = (len(panels) + 1) // 2
    fig = Figure(figsize=(11, 4.2 * rows))
    FigureCanvasAgg(fig)
    for i, (arena, particles, pose, title) in enumerate(panels):
        ax = _axes(fig, arena, (rows, 2, i + 1))
        ax.plot(particles[:, 0], particles[:, 1], ".", markersize=1.5, color="tab:blue", alpha=0.5, label="particles")
        length = 0.06 * max(arena.size)
        ax.annotate(
            "",
            xy=(pose[0] + length * np.cos(pose[2]), pose[1] + length * np.sin(pose[2])),
            xytext=(pose[0], pose[1]),
            arrowprops={"arrowstyle": "->", "color": "tab:red", "lw": 1.5},
        )
        ax.plot(pose[0], pose[1], "o", color="tab:red", markersize=5, label="true pose")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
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
