"""The waste-collection robot (thesis section 2.6, chapter 3): all three layers on a Pioneer-2 in a building.

The robot localizes with MCL on its laser (``localizer``, weighing scans against the map only), the task
planner (``task_planner``, any ``TaskPlanner``) orders the wastes and collectors over geodesic distances on
the map (one value-iteration field per target, ``plugins.waste.geodesic``), the motion planner's field
drives it to each target (``follow_plan``) and the reactive layer avoids what is not on the map (the
world's ``boxes``). A waste is picked up when the robot believes it has reached it (and counts as
collected only if it truly is within ``pickup_radius``); at a collector the load is emptied.

Anytime and replanning. The robot sets out on the task planner's first plan (the greedy one, at once).
From then on, whenever it commits to a target, a background solve of ``plan_time_limit`` seconds plans
what follows that target (``plugins.waste.anytime``) while the robot drives there; on arrival the robot
takes that plan if it is better than the rest of the one it follows. Plans switch only at targets, to
the finished solve's plan, so a seeded run repeats (``deterministic: false`` takes the best found so far
instead). When a waste appears (``arrivals``: ``[t_s]`` somewhere random or ``[t_s, x, y]``) the robot
replans at once from its estimated position and load, within ``replan_time_limit`` seconds. A load
enters the routing instance as phantom wastes it must take first (``plugins.waste.geodesic``).

Obstacles not on the map. The reactive layer steers round them, but the field it hands back to still runs
through them: a box across the path ahead makes the robot back off, return and back off again. So, with
``discover_obstacles``, when at least ``discovery_min_hits`` laser end points that the map does not explain
(``plugins.waste.obstacles``) lie within the planner's clearance of the next ``discovery_range`` m of the
path, or when ``stuck_back_offs`` back-offs happened within ``stuck_radius`` of each other, the robot burns
those hits into its own copy of the map, recomputes the field it follows and every target's geodesic field
on it (inflated by the planner's clearance like any wall), and replans the task order from its estimated
position and load (a ``grid_updates`` and a ``replans``). Hits close to a target are never burnt (the
target's field starts in its cell), nor hits that would cut a target off the robot or each other (more
likely a mapped wall seen from a wrong pose). Discovery pauses while the belief's position std exceeds
``discovery_margin``: seen from a pose that uncertain, a mapped wall is no evidence of a new obstacle.

Beyond the thesis (its future work): with ``uncertainty_bound`` set (m), when the belief's position
standard deviation grows past it, the robot inserts a re-localization move: it drives towards the
nearest place where a scan fixes the position best (``plugins.waste.localizability``) until the
deviation is below half the bound, then replans from there (from an estimate no target can be reached
from, a lost robot's, it goes on re-localizing). ``null``: uncertainty-blind.

A controlled source of that uncertainty: ``dark_zones`` (rectangles ``[x, y, w, h]``, m) are parts of the
building where the laser gives the localizer nothing (``plugins.waste.localizability.DarkZones``): while
the robot truly is in one, its scans are withheld from the localizer, which then only predicts with the
odometry (the map's walls still bound the particles), so the belief spreads with the motion model and
drifts with the encoders' errors (``robot.sensors.odometry``). The reactive layer and obstacle discovery
still get every scan. No re-localization place lies in a zone.

Metrics (``metrics.json``): ``wastes_total``, ``wastes_collected``, ``failed_pickups`` (believed reached,
truly farther than ``pickup_radius``), ``capacity``, ``max_load``, ``collisions_with_map`` (steps touching
a mapped wall) and ``collisions`` (any), ``replans``, ``plan_switches``, ``relocalizations``,
``back_offs``, ``grid_updates`` and ``obstacle_cells`` (cells burnt in),
``dark_zone_time_s`` (time truly in a dark zone;
with ``dark_zones`` only), ``distance_m`` (true path), ``planned_cost_m`` (the first plan's geodesic cost),
``localization_error_m_mean`` (after localizing), ``completed``, and with ``mapper`` the map's
``mapping_precision`` and ``mapping_recall`` (its occupied cells against the map file's wall surfaces, within
one cell: ``plugins.mapping.occupancy.agreement``) and the tour's ``mapping_*``. Wall-clock times (replan latencies, waits
for a background solve) go to ``timings.json``; ``mission.json`` holds the targets, the visits, the arrivals,
the re-localization moves and the trajectories (true, estimated, the belief's position std). Figures:
``figures/waste_collection.png`` (map, dark zones, true and estimated trajectories, particles, wastes,
collectors, the route driven: Fig. 2.10's map panel), ``figures/waste_collection.gif`` and
``trajectories.npz`` (true and estimated poses, for the report's replay).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np
from omegaconf import OmegaConf

from framework.build import component_field
from framework.errors import ConfigError, UserError
from framework.hookspecs import hookimpl
from framework.interfaces import Runner
from framework.routing import check_plan
from framework.schema import bounded
from framework.world.arena import load_arena
from framework.world.grid import write_map
from plugins.agents.stack import build_agent
from plugins.mapping.occupancy import agreement, true_grid
from plugins.navigation import LASER_AVOIDANCE, NavigationStack, back_off_for, one_robot, particles
from plugins.navigation.stack import Discovery, plan_follower
from plugins.navigation.tour import guided_tour
from plugins.task_planners.runs import build_planner, planner_metrics
from plugins.waste.anytime import BackgroundSolve
from plugins.waste.geodesic import GeodesicFields, state_instance
from plugins.waste.known_map import map_of, map_view, map_world
from plugins.waste.localizability import DarkZones, relocalization_spots

WHERE = "runner 'waste_collection'"


def points(value, what: str) -> np.ndarray:
    """``float[N, 2]`` of a list of ``[x, y]`` points, or ``ConfigError("<what>: ...")``."""
    array = np.asarray(value if len(value) else np.zeros((0, 2)), dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 2 or not np.isfinite(array).all():
        raise ConfigError(f"{what}: a list of [x, y] points (m), got {value!r}")
    return array


def arrival(entry) -> tuple[float, np.ndarray | None]:
    """``(t_s, [x, y] or None)`` of an ``arrivals`` entry, or ``ConfigError("arrivals: ...")``."""
    values = list(entry) if isinstance(entry, (list, tuple)) or hasattr(entry, "__len__") else [entry]
    if (
        len(values) not in (1, 3)
        or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)
        or values[0] < 0
    ):
        raise ConfigError(f"arrivals: each entry is [t_s] or [t_s, x, y] with t_s >= 0, got {entry!r}")
    return float(values[0]), None if len(values) == 1 else np.array(values[1:], dtype=np.float64)


@dataclass
class WasteCollectionConfig:
    wastes: list[Any] = field(default_factory=list)  # [[x, y], ...] m; empty: n_wastes random free places
    n_wastes: int = bounded(6, ge=0)
    collectors: list[Any] = field(default_factory=list)  # [[x, y], ...] m; empty: n_collectors random
    n_collectors: int = bounded(2, ge=0)
    capacity: int = bounded(2, ge=1)  # wastes the robot holds at most (thesis 3.1's cap)
    placement_radius: float = bounded(15.0, gt=0)  # m: random targets lie within this geodesic distance of the start
    arrivals: list[Any] = field(default_factory=list)  # wastes appearing: [t_s] (random place) or [t_s, x, y]
    steps: int = bounded(6000, ge=1)  # step budget of the run (world.dt each)
    pickup_radius: float = bounded(0.5, gt=0)  # m: a pickup counts only if the true position is this close
    plan_time_limit: float = bounded(1.0, ge=0)  # s: each background solve of what follows the current target
    replan_time_limit: float = bounded(0.5, ge=0)  # s: a replan after an event, while the robot waits
    deterministic: bool = True  # switch to a background plan only once its solve has finished
    known_start: bool = False  # true: the localizer starts around the true pose (localizer.init_sigma)
    localized_std: float = bounded(0.3, gt=0)  # m: the mission starts once the belief's position std is below this
    uncertainty_bound: float | None = bounded(None, gt=0)  # m: insert a re-localization move above it; null: blind
    spot_spacing: float = bounded(1.0, gt=0)  # m: lattice of candidate re-localization places
    relocalization_patience: float = bounded(60.0, gt=0)  # s: a re-localization move that has not brought the std
    # under half the bound by then is given up (a jam); the robot replans and goes on until the std was under it
    spot_share: float = bounded(0.1, gt=0, le=1)  # the best share of them by scan information
    dark_zones: list[Any] = field(default_factory=list)  # [[x, y, w, h], ...] m: no laser update for the localizer
    sensors: list[str] = field(default_factory=lambda: ["laser"])
    layers: list[Any] = component_field(
        "layer",
        built=False,
        default_factory=lambda: [dict(LASER_AVOIDANCE), {"plugin": "follow_plan", "reach": 0.3}, {"plugin": "halt"}],
    )
    localize_layers: list[Any] = component_field(
        "layer", built=False, default_factory=lambda: [{**LASER_AVOIDANCE, "threshold": 0.0}]
    )
    back_off_distance: float = bounded(
        0.1, gt=0
    )  # m ahead of the bumper: reverse when the laser sees this close (plugins.navigation.BackOff)
    back_off_steps: int = bounded(8, ge=0)  # steps of reversing (0: no back-off)
    discover_obstacles: bool = True  # burn laser hits the map does not explain into the planning grid, replan
    discovery_range: float = bounded(
        2.0, gt=0
    )  # m: hits this close count, and the planned path this far ahead is checked
    discovery_margin: float = bounded(
        0.2, ge=0
    )  # m: a hit this close to a mapped wall is that wall (localization error, noise)
    discovery_min_hits: int = bounded(3, ge=1)  # unexplained beams near the path that make it blocked (fewer: noise)
    stuck_back_offs: int = bounded(
        3, ge=0
    )  # this many back-offs within stuck_radius burn what the laser sees (0: never)
    stuck_radius: float = bounded(0.5, gt=0)  # m
    mapper: Optional[Any] = component_field("mapper", default=None)  # maps the building first; None: the map file
    tour: list[Any] = field(default_factory=list)  # [[x, y], ...] m: the places the mapping tour's guide leads to
    tour_steps: int = bounded(5000, ge=1)  # step budget of the mapping tour
    map_every: int = bounded(2, ge=1)  # the tour integrates a scan every this many steps
    figure: bool = True
    gif_frames: int = bounded(60, ge=0)  # frames of the GIF (0: none)

    def __post_init__(self):
        if (len(self.wastes) or self.n_wastes) < 1 or (len(self.collectors) or self.n_collectors) < 1:
            raise ConfigError(
                "n_wastes: at least one waste and one collector (wastes/n_wastes, collectors/n_collectors)"
            )
        points(self.wastes, "wastes")
        points(self.collectors, "collectors")
        for entry in self.arrivals:
            arrival(entry)
        DarkZones(self.dark_zones, "dark_zones")
        if self.mapper is not None and not len(points(self.tour, "tour")):
            raise ConfigError(
                "tour: the mapping tour needs places ([[x, y], ...] m), or mapper: null to plan on the map file"
            )


class Mission:
    """The task layer's state: what is left, what is carried, which target comes next and what follows."""

    def __init__(self, fields: GeodesicFields, wastes: dict, collectors: dict, cap: int):
        self.fields, self.wastes, self.collectors, self.cap = fields, wastes, collectors, cap
        self.load, self.target, self.rest = 0, None, []  # rest: the plan after the target

    def instance(self, xy, load: int, wastes: dict, name: str):
        return state_instance(self.fields, xy, load, wastes, self.collectors, self.cap, name)

    def after_target(self) -> tuple[np.ndarray, int, dict]:
        """Position, load and wastes left once the current target is reached."""
        xy = self.position(self.target)
        if self.target in self.wastes:
            return xy, self.load + 1, {k: v for k, v in self.wastes.items() if k != self.target}
        return xy, 0, dict(self.wastes)

    def position(self, name: str) -> np.ndarray:
        return np.asarray(self.wastes.get(name, self.collectors.get(name)), dtype=np.float64)

    def done(self) -> bool:
        return not self.wastes and self.load == 0


class WasteCollection(Runner):
    """Collect every waste with localization, task planning, motion planning and avoidance (module docstring)."""

    metric_names = (
        "wastes_total",
        "wastes_collected",
        "failed_pickups",
        "completed",
        "capacity",
        "max_load",
        "collisions_with_map",
        "collisions",
        "replans",
        "plan_switches",
        "relocalizations",
        "relocalizations_given_up",
        "back_offs",
        "grid_updates",
        "obstacle_cells",
        "dark_zone_time_s",
        "distance_m",
        "planned_cost_m",
        "localization_error_m_mean",
        "localized_after_s",
        "time_s",
        "uncertainty_aware",
        "mapping_*",
        "planner",
        "planner_family",
        "planner_formulation",
        "planner_backend",
        "planner_exact",
    )

    def __init__(self, config: WasteCollectionConfig, *, rng: np.random.Generator, mapper=None):
        c = self.config = config
        self.wastes, self.collectors = points(c.wastes, "wastes"), points(c.collectors, "collectors")
        self.n_wastes, self.n_collectors = c.n_wastes, c.n_collectors
        self.back_off_distance, self.back_off_steps = float(c.back_off_distance), c.back_off_steps
        self.discover_obstacles, self.discovery_range = c.discover_obstacles, float(c.discovery_range)
        self.discovery_margin, self.discovery_min_hits = float(c.discovery_margin), c.discovery_min_hits
        self.stuck_back_offs, self.stuck_radius = c.stuck_back_offs, float(c.stuck_radius)
        self.arrivals = sorted((arrival(a) for a in c.arrivals), key=lambda a: a[0])
        self.capacity, self.placement_radius, self.steps = c.capacity, float(c.placement_radius), c.steps
        self.pickup_radius, self.plan_time_limit = float(c.pickup_radius), float(c.plan_time_limit)
        self.replan_time_limit, self.deterministic = float(c.replan_time_limit), c.deterministic
        self.known_start, self.localized_std = c.known_start, float(c.localized_std)
        self.uncertainty_bound = c.uncertainty_bound
        self.spot_spacing, self.spot_share = float(c.spot_spacing), float(c.spot_share)
        self.relocalization_patience = float(c.relocalization_patience)
        self.dark_zones = DarkZones(c.dark_zones, "runner.dark_zones")
        self.sensors, self.layers, self.localize_layers = list(c.sensors), list(c.layers), list(c.localize_layers)
        self.figure, self.gif_frames = c.figure, c.gif_frames
        self.mapper, self.tour, self.tour_steps, self.map_every = (
            mapper,
            points(c.tour, "tour"),
            c.tour_steps,
            c.map_every,
        )
        self.rng = rng  # random placement of the targets

    # ---------------------------------------------------------------------------------------- set-up
    def place(self, fields: GeodesicFields, start_xy, n: int, taken: list) -> np.ndarray:
        """``n`` random places reachable within ``placement_radius`` of the start, 1 m from each other."""
        start_field = fields.fields["start"]
        x0, y0, x1, y1 = fields.grid.bounds
        out = []
        for _ in range(20000):
            if len(out) == n:
                return np.array(out).reshape(-1, 2)
            p = self.rng.uniform((x0, y0), (x1, y1))
            if (
                np.isfinite(start_field.value_at(p))
                and start_field.value_at(p) <= self.placement_radius
                and all(np.hypot(*(p - q)) >= 1.0 for q in [*taken, *out])
            ):
                out.append(p)
        raise UserError(
            f"{WHERE}: found no {n} free places within {self.placement_radius:g} m of the start on the "
            "map; give runner.wastes/collectors or a larger placement_radius"
        )

    def run(self, ctx) -> dict[str, Any]:
        robot, world = one_robot(ctx, "waste_collection", self.sensors)
        mapping, mapping_s = {}, None
        if self.mapper is None:
            known = map_world(world, "world.arena")  # what the localizer and the map checks see: the map only
        else:
            built, mapping, mapping_s = self.map_building(ctx, robot, world)
            known = map_view(built, world.robot_radius, "map.yaml")
        the_map = known.arena.grid
        discovery = (
            Discovery(
                self.discovery_range,
                self.discovery_margin,
                self.discovery_min_hits,
                self.stuck_back_offs,
                self.stuck_radius,
            )
            if self.discover_obstacles
            else None
        )
        nav = NavigationStack.build(
            ctx,
            robot,
            world,
            sensors=self.sensors,
            layers=self.layers,
            localize_layers=self.localize_layers,
            back_off_distance=self.back_off_distance,
            back_off_steps=self.back_off_steps,
            localizer_world=known,
            grid=the_map,
            mapped=known.geometry,
            discovery=discovery,
        )
        task_planner = build_planner(ctx)
        true_start = nav.reset(ctx, known_start=self.known_start)

        fields = GeodesicFields(nav.planner, the_map)
        fields.add("start", true_start[:2])
        wastes = self.wastes if len(self.wastes) else self.place(fields, true_start[:2], self.n_wastes, [])
        collectors = (
            self.collectors
            if len(self.collectors)
            else self.place(fields, true_start[:2], self.n_collectors, list(wastes))
        )
        targets = {**{f"w{i}": p for i, p in enumerate(wastes)}, **{f"c{j}": p for j, p in enumerate(collectors)}}
        for name, xy in ctx.progress(targets.items(), total=len(targets), desc="geodesic fields"):
            try:
                fields.add(name, xy)
            except UserError as error:  # name the config entry, not the planner's "goal [x, y]"
                given = len(self.wastes) if name[0] == "w" else len(self.collectors)
                key = f"runner.{'wastes' if name[0] == 'w' else 'collectors'}[{name[1:]}]" if given else name
                raise UserError(f"{key}: {error}") from None
        run = Collection(self, nav, task_planner, fields, targets, true_start[:2], known.geometry)

        dt = float(world.dt)
        errors, localized_at, clouds = [], None, {}
        for t in ctx.progress(range(self.steps), total=self.steps, desc="waste collection"):
            dark = bool(self.dark_zones.contains(nav.true_pose[:2]))
            run.counts["dark_steps"] += dark
            nav.sense(withhold=("laser",) if dark else ())  # in a dark zone the localizer gets no scan
            if localized_at is None and nav.std < self.localized_std:
                localized_at = t
                clouds["localized"] = particles(nav.localizer)
                run.set_out()
            if localized_at is not None and run.step(t * dt):
                break
            if nav.step(localized=localized_at is not None):
                run.counts["collisions"] += 1
                run.counts["collisions_with_map"] += int(self._touches_map(known, nav.true_pose, world.robot_radius))
            if localized_at is not None:
                truth, estimate = nav.trajectory.true[-1], nav.trajectory.estimate[-1]
                errors.append(float(np.hypot(*(truth[:2] - estimate[:2]))))
        run.finish()
        truth, estimates = np.array(nav.trajectory.true), np.array(nav.trajectory.estimate)
        clouds["end"] = particles(nav.localizer)
        counts = run.counts
        metrics = {
            "wastes_total": len([k for k in targets if k[0] == "w"]),
            "wastes_collected": counts["collected"],
            "failed_pickups": counts["failed_pickups"],
            "completed": run.mission.done(),
            "capacity": self.capacity,
            "max_load": counts["max_load"],
            "collisions_with_map": counts["collisions_with_map"],
            "collisions": counts["collisions"],
            "replans": counts["replans"],
            "plan_switches": counts["plan_switches"],
            "relocalizations": counts["relocalizations"],
            "relocalizations_given_up": counts["relocalizations_given_up"],
            "back_offs": nav.back_offs,
            "grid_updates": nav.grid_updates,
            "obstacle_cells": nav.obstacle_cells,
            "dark_zone_time_s": round(counts["dark_steps"] * dt, 3) if len(self.dark_zones.boxes) else None,
            "distance_m": float(np.hypot(*np.diff(truth[:, :2], axis=0).T).sum()),
            "planned_cost_m": run.planned_cost,
            "localization_error_m_mean": float(np.mean(errors)) if errors else None,
            "localized_after_s": None if localized_at is None else round(localized_at * dt, 3),
            "time_s": round((len(truth) - 1) * dt, 3),
            "uncertainty_aware": self.uncertainty_bound is not None,
            **mapping,
            **planner_metrics(task_planner),
        }
        timing = run.timing
        latencies = timing["replan_latency_s"]
        ctx.write_json(
            "timings.json",
            {
                **timing,
                "mapping_s": mapping_s,
                "replan_latency_s_max": max(latencies) if latencies else None,
                "plan_wait_s_max": max(timing["plan_wait_s"], default=None),
            },
        )
        ctx.write_json(
            "mission.json",
            {
                "targets": {k: np.asarray(v).round(3).tolist() for k, v in targets.items()},
                "visits": run.visits,
                "arrivals": run.arrival_log,
                "relocalizations": run.relocalization_log,
                "trajectory": {
                    "true": truth.round(3).tolist(),
                    "estimate": estimates.round(3).tolist(),
                    "position_std": np.round(nav.trajectory.std, 3).tolist(),
                },
            },
        )
        if self.figure:
            ctx.save_figure(
                self._figure(
                    world,
                    known.arena,
                    self.dark_zones,
                    truth,
                    estimates,
                    clouds,
                    targets,
                    run.visits,
                    run.spots,
                    nav.obstacles_found(),
                    metrics,
                ),
                "figures/waste_collection.png",
            )
            from plugins.worlds.replay import save_trajectories

            save_trajectories(
                ctx,
                world.arena,
                {"true pose": truth, "estimate": estimates},
                dt=float(world.dt),
                radius=world.robot_radius,
                title=f"{world.arena.name}: waste collection",
                markers={
                    "wastes": [p for k, p in targets.items() if k[0] == "w"],
                    "collectors": [p for k, p in targets.items() if k[0] == "c"],
                },
            )
        if self.gif_frames > 0:
            from plugins.worlds.render import episode_gif

            episode_gif(
                known.arena,
                truth[:, None, :],
                world.robot_radius,
                ctx.path("figures/waste_collection.gif"),
                every=max(1, len(truth) // self.gif_frames),
                fps=8,
                overlay=gif_overlay(world.arena.boxes, targets, run, dt, self.capacity),
            )
        return {k: v for k, v in metrics.items() if v is not None}

    def map_building(self, ctx, robot, world) -> tuple[Any, dict, float]:
        """The mapping tour (``plugins.navigation.tour``) through the building as it was mapped: the world without
        what the run draws over its map (boxes, walls, circles, set down afterwards). Writes ``map.yaml`` +
        ``map.pgm``; returns them loaded as an arena (as a later run loads them: ``world.arena=<run dir>/map.yaml``),
        the tour's metrics and its wall-clock seconds."""
        cfg = ctx.cfg
        if "laser" not in robot.sensors:
            raise ConfigError(f"runner.mapper: the tour maps with the robot's laser; it has {list(robot.sensors)}")
        true_map = map_of(world.arena, "world.arena")
        node = OmegaConf.to_container(cfg.world, resolve=True)
        if isinstance(node.get("arena"), dict):
            node["arena"] = {k: v for k, v in node["arena"].items() if k not in ("boxes", "walls", "circles")}
        building = ctx.build(
            "world",
            node,
            "runner.tour_world",
            body=robot.body,
            n_envs=1,
            n_robots=1,
            mounted_lights=robot.mounted_lights,
        )
        planner = ctx.build("planner", cfg.planner, where="planner")  # the guide's: it knows the building's map
        checked = None
        for key, listed in (("wastes", self.wastes), ("collectors", self.collectors)):
            for i, xy in enumerate(listed):  # a listed target in a wall is refused before the tour, not after it
                try:
                    goal = xy[None, :]
                    checked = (
                        planner.plan(true_map, goal, budget=0)
                        if checked is None
                        else planner.replan(checked, true_map, goal, budget=0)
                    )
                except UserError as error:
                    raise UserError(f"runner.{key}[{i}]: {error}") from None
        agent = build_agent(ctx, self.layers, "runner.layers", robot=robot, planner=planner, grid=true_map)
        building.reset(ctx.rng("world"))  # the mission's start pose: the tour ends there
        robot.reset(ctx.rng("runner.tour_robot"))
        self.mapper.start(world.arena.bounds, robot.sensors["laser"])
        started = time.perf_counter()
        tour = guided_tour(
            robot,
            building,
            agent,
            plan_follower(agent),
            self.mapper,
            "laser",
            [*self.tour, building.poses[0, 0, :2].copy()],  # back to the start, whose surroundings it then sees
            self.tour_steps,
            self.map_every,
            lambda steps: ctx.progress(steps, total=self.tour_steps, desc="mapping tour"),
            back_off_for(robot, building, self.back_off_distance, self.back_off_steps),
        )
        arena = load_arena(str(write_map(tour.grid, ctx.path("map.yaml"))))
        truth = true_grid(world.arena, arena.grid.resolution)
        if truth is None:
            ctx.log(f"mapping: {world.arena.source} has another resolution than the mapper's; no mapping precision")
        scores = agreement(arena.grid, truth) if truth is not None else {}
        metrics = dict(
            mapping_precision=scores.get("precision_1cell"),
            mapping_recall=scores.get("recall_1cell"),
            mapping_places_reached=tour.places_reached,
            mapping_places=len(self.tour) + 1,
            mapping_places_given_up=tour.given_up,
            mapping_time_s=round(tour.steps * float(building.dt), 3),
            mapping_distance_m=float(np.hypot(*np.diff(tour.path, axis=0).T).sum()),
        )
        return arena, metrics, time.perf_counter() - started

    @staticmethod
    def _touches_map(known, pose, radius: float) -> bool:
        return bool(known.geometry.clearance(pose[None, :2])[0] < radius)

    @staticmethod
    def _figure(world, mapped, dark_zones, truth, estimates, clouds, targets, visits, spots, found, metrics):
        """Fig. 2.10's map panel: the robot's map (``mapped``: the one it built, or the map file), the boxes
        it was not told of, the driven path, the estimate, what it found and burnt in, and the targets."""
        from matplotlib.patches import Rectangle

        from plugins.worlds.render import ROBOT_COLOURS, trajectory_figure

        fig = trajectory_figure(
            mapped,
            truth[:, None, :],
            world.robot_radius,
            title=(
                f"{world.arena.name}: {metrics['wastes_collected']}/{metrics['wastes_total']} wastes, cap "
                f"{metrics['capacity']}, {metrics['distance_m']:.0f} m, {metrics['replans']} replans"
            ),
        )
        ax = fig.axes[0]
        ax.plot([], [], color=ROBOT_COLOURS[0], linewidth=1.0, label="path driven (true)")
        ax.plot(*truth[0, :2], "o", color=ROBOT_COLOURS[0], markerfacecolor="none", markersize=7, label="start")
        draw_boxes(ax, world.arena.boxes)
        for i, (x, y, w, h) in enumerate(dark_zones.boxes):
            ax.add_patch(Rectangle((x, y), w, h, color="tab:blue", alpha=0.2, label=None if i else "dark zones"))
        ax.plot(estimates[:, 0], estimates[:, 1], color="tab:red", linewidth=0.8, linestyle="--", label="estimate")
        if clouds.get("end") is not None:
            ax.plot(*clouds["end"].T, ",", color="tab:red", alpha=0.5)
        if len(spots):
            ax.plot(spots[:, 0], spots[:, 1], "+", color="tab:green", markersize=4, label="re-localization places")
        if len(found):
            ax.plot(found[:, 0], found[:, 1], "s", color="tab:orange", markersize=2, label="obstacles found, burnt in")
        order = [targets[v["target"]] for v in visits]
        if order:
            route = np.array([truth[0, :2], *order])
            ax.plot(route[:, 0], route[:, 1], ":", color="tab:purple", linewidth=1.0, label="visiting order")
        draw_targets(ax, targets)
        ax.legend(loc="upper right", fontsize=6)
        return fig

    @classmethod
    def report_sweep(cls, sweep) -> None:
        """``comparison.md``: uncertainty-aware against blind, mean over the seeds of each."""
        groups: dict[str, list[dict]] = {}
        for row in sweep.rows:
            if row["status"] == "COMPLETED":
                key = "aware" if row["metrics"].get("uncertainty_aware") else "blind"
                groups.setdefault(key, []).append(row["metrics"])
        columns = (
            "wastes_collected",
            "wastes_total",
            "failed_pickups",
            "completed",
            "distance_m",
            "localization_error_m_mean",
            "relocalizations",
            "relocalizations_given_up",
            "collisions",
            "dark_zone_time_s",
            "time_s",
        )
        lines = [
            "# Uncertainty-aware against uncertainty-blind task planning",
            "",
            "Means over the completed jobs (seeds) of each variant.",
            "",
            "| variant | jobs | " + " | ".join(columns) + " |",
            "|---|---|" + "---|" * len(columns),
        ]
        for key, rows in sorted(groups.items()):
            means = [np.mean([float(r[c]) for r in rows if r.get(c) is not None] or [np.nan]) for c in columns]
            lines.append(f"| {key} | {len(rows)} | " + " | ".join(f"{m:.3g}" for m in means) + " |")
        lines += _per_seed(sweep.rows)
        sweep.write_text("comparison.md", "\n".join(lines) + "\n")


def _per_seed(rows: list[dict]) -> list[str]:
    """comparison.md's per-seed table: the wastes collected by the aware and the blind robot on each seed
    (where both completed), and on how many seeds the aware one did at least as well."""
    collected: dict[str, dict[str, int]] = {}
    for row in rows:
        if row["status"] == "COMPLETED":
            variant = "aware" if row["metrics"].get("uncertainty_aware") else "blind"
            seed = str(row["overrides"].get("seed", "-"))
            collected.setdefault(seed, {})[variant] = row["metrics"]["wastes_collected"]
    both = {seed: v for seed, v in collected.items() if {"aware", "blind"} <= set(v)}
    if not both:
        return []
    lines = ["", "Wastes collected per seed:", "", "| seed | aware | blind |", "|---|---|---|"]
    lines += [f"| {seed} | {v['aware']} | {v['blind']} |" for seed, v in sorted(both.items())]
    kept = sum(v["aware"] >= v["blind"] for v in both.values())
    return [*lines, "", f"The aware robot collected at least as many as the blind one on {kept} of {len(both)} seeds."]


def draw_boxes(ax, boxes: np.ndarray) -> None:
    """The world's boxes (not on the robot's map), outlined."""
    from matplotlib.patches import Rectangle

    for i, (x, y, w, h) in enumerate(boxes):
        label = None if i else "boxes (not on the map)"
        ax.add_patch(Rectangle((x, y), w, h, fill=False, ec="black", linewidth=1.0, label=label))


def draw_targets(ax, targets: dict) -> dict:
    """Wastes (red) and collectors (gold) on ``ax``; the wastes' markers by name."""
    from matplotlib.patches import Rectangle

    markers = {}
    for name, (x, y) in targets.items():
        if name[0] == "w":
            markers[name] = ax.plot(x, y, "o", color="red", markeredgecolor="black", markersize=6)[0]
        else:
            ax.add_patch(Rectangle((x - 0.4, y - 0.4), 0.8, 0.8, color="gold", ec="black"))
    ax.plot([], [], "o", color="red", markeredgecolor="black", markersize=6, label="wastes")
    ax.plot([], [], "s", color="gold", markeredgecolor="black", label="collectors")
    return markers


def gif_overlay(boxes: np.ndarray, targets: dict, run: Collection, dt: float, capacity: int):
    """``episode_gif``'s overlay: the boxes and targets, each waste from its arrival until its pickup, and a
    caption with the time, the load and the wastes picked up so far."""

    def overlay(ax):
        draw_boxes(ax, boxes)
        markers = draw_targets(ax, targets)
        ax.legend(loc="upper right", fontsize=6)
        caption = ax.set_title("")
        appear = {a["waste"]: a["t_s"] for a in run.arrival_log}
        visits = [(v["t_s"], v["target"], v["load"]) for v in run.visits]

        def update(t: int) -> None:
            now = t * dt
            done = [v for v in visits if v[0] <= now]
            for name, marker in markers.items():
                marker.set_visible(appear.get(name, 0.0) <= now and not any(v[1] == name for v in done))
            load = done[-1][2] if done else 0
            picked = sum(1 for v in done if v[1][0] == "w")
            caption.set_text(f"t = {now:.0f} s, load {load}/{capacity}, {picked}/{len(markers)} wastes picked up")

        return update

    return overlay


class Collection:
    """One run's mission on top of its navigation stack: the task layer's state (``Mission``), the plan followed
    and the one being solved in the background, re-localization moves, and what the run counts and logs."""

    def __init__(
        self,
        runner: WasteCollection,
        nav: NavigationStack,
        task_planner,
        fields: GeodesicFields,
        targets: dict,
        start_xy: np.ndarray,
        mapped,
    ):
        self.runner, self.nav, self.task_planner, self.fields = runner, nav, task_planner, fields
        self.targets, self.start_xy = targets, start_xy
        self.mission = Mission(
            fields,
            {k: v for k, v in targets.items() if k[0] == "w"},
            {k: v for k, v in targets.items() if k[0] == "c"},
            runner.capacity,
        )
        self.counts = dict(
            replans=0,
            plan_switches=0,
            relocalizations=0,
            relocalizations_given_up=0,
            failed_pickups=0,
            collected=0,
            max_load=0,
            collisions=0,
            collisions_with_map=0,
            dark_steps=0,
        )
        self.timing = dict(replan_latency_s=[], plan_wait_s=[], first_plan_s=None)
        self.background: tuple | None = None  # (StateInstance, BackgroundSolve) of what follows the target
        self.planned_cost = None
        self.arrivals, self.arrival_log = list(runner.arrivals), []
        self.visits, self.relocalization_log = [], []
        self.relocalizing = False
        self.relocalizing_since, self.gave_up = 0.0, False  # gave_up: no new move until the std was under the bound
        self.replan_pending = None  # the waste whose arrival still awaits its replan
        self.spots = np.zeros((0, 2))
        if runner.uncertainty_bound is not None:
            self.spots = relocalization_spots(
                mapped,
                lambda p: self.passable(p) & ~runner.dark_zones.contains(p),
                runner.spot_spacing,
                runner.spot_share,
            )

    def passable(self, points) -> np.ndarray:
        """Whether the robot can drive to each point on its planning grid now (the start's field is recomputed
        with every grid update)."""
        start_field = self.fields.fields["start"]
        return np.isfinite([start_field.value_at(q) for q in points]).reshape(-1)

    # ------------------------------------------------------------------------------------------ plans
    def set_out(self) -> None:
        """Localized: set out on the task planner's first plan (the greedy one, at once)."""
        mission = self.mission
        started = time.perf_counter()
        first = mission.instance(self.nav.pose[:2], 0, mission.wastes, "start")
        plan = self.task_planner.solve(first.instance, 0.0)
        check_plan(first.instance, plan)
        self.timing["first_plan_s"] = time.perf_counter() - started
        self.planned_cost = first.real_cost(plan.route)
        self.commit(first.remainder(plan.route))

    def commit(self, plan_remainder: list[str]) -> None:
        """Head for the plan's first target; start planning what follows it in the background."""
        mission = self.mission
        mission.target, mission.rest = plan_remainder[0], list(plan_remainder[1:])
        self.nav.go_to(mission.position(mission.target)[None, :])
        xy, load, left = mission.after_target()
        self.background = None
        if left or load:
            state = mission.instance(xy, load, left, f"after-{mission.target}")
            self.background = (state, BackgroundSolve(self.task_planner, state.instance, self.runner.plan_time_limit))

    def replan(self, xy, why: str) -> None:
        """Plan from here at once within replan_time_limit (an event), then commit to its first target."""
        mission = self.mission
        started = time.perf_counter()
        state = mission.instance(xy, mission.load, mission.wastes, f"replan-{why}")
        plan = self.task_planner.solve(state.instance, self.runner.replan_time_limit)
        check_plan(state.instance, plan)
        self.timing["replan_latency_s"].append(time.perf_counter() - started)
        self.counts["replans"] += 1
        self.commit(state.remainder(plan.route))

    # ------------------------------------------------------------------------------------ one step
    def step(self, t_s: float) -> bool:
        """The mission's part of a step once localized (before the robot acts); True when every waste is delivered."""
        mission = self.mission
        self.take_arrivals(t_s)
        if self.replan_pending is not None and not self.relocalizing:
            self.retry_replan()
        self.watch_uncertainty(t_s)
        if not self.relocalizing and mission.target is not None:
            self.discover()
        if not self.relocalizing and mission.target is not None and self.nav.arrived():
            return self.at_target(t_s)
        return False

    def take_arrivals(self, t_s: float) -> None:
        """Wastes that appeared by ``t_s``: add them and replan at once."""
        while self.arrivals and self.arrivals[0][0] <= t_s:
            _, at = self.arrivals.pop(0)
            name = f"w{len(self.targets)}"
            at = (
                at
                if at is not None
                else self.runner.place(self.fields, self.start_xy, 1, list(self.targets.values()))[0]
            )
            self.targets[name] = self.mission.wastes[name] = at
            self.fields.add(name, at)
            self.arrival_log.append({"t_s": round(t_s, 3), "waste": name, "at": at.round(3).tolist()})
            self.replan_pending = name
            self.retry_replan()

    def retry_replan(self) -> None:
        """Replan for the waste that appeared; from an estimate no target is reachable from (drifted into a
        wall) it stays pending, retried every step and at the next target, while the robot goes on."""
        try:
            self.replan(self.nav.pose[:2], self.replan_pending)
            self.replan_pending = None
        except UserError:
            pass

    def watch_uncertainty(self, t_s: float) -> None:
        """Past ``uncertainty_bound``: drive to a re-localization place until the std is below half the bound;
        a move that has not done so in ``relocalization_patience`` s is given up (the robot replans and goes
        on), and the next one waits until the std has been under the bound again."""
        bound, nav = self.runner.uncertainty_bound, self.nav
        std = nav.std
        if bound is not None and std <= bound:
            self.gave_up = False
        if bound is not None and not self.relocalizing and not self.gave_up and std > bound:
            self.relocalizing, self.relocalizing_since = True, t_s
            self.counts["relocalizations"] += 1
            self.relocalization_log.append(
                {"t_s": round(t_s, 3), "at": nav.pose[:2].round(3).tolist(), "std": round(std, 3)}
            )
            nav.go_to(self.spots[self.passable(self.spots)])
        elif self.relocalizing and (std < bound / 2 or nav.arrived()):
            try:
                self.replan(nav.pose[:2], "relocalized")
                self.relocalizing = False
            except UserError:  # the estimate lies where no target is reachable from (lost): go on re-localizing
                nav.go_to(self.spots[self.passable(self.spots)])
        elif self.relocalizing and t_s - self.relocalizing_since > self.runner.relocalization_patience:
            try:
                self.replan(nav.pose[:2], "relocalization-given-up")
                self.relocalizing, self.gave_up = False, True
                self.counts["relocalizations_given_up"] += 1
                self.relocalization_log[-1]["given_up_t_s"] = round(t_s, 3)
            except UserError:  # lost: no target is reachable from the estimate; keep moving to a place
                self.relocalizing_since = t_s

    def discover(self) -> None:
        """What the laser sees off the map blocks the path ahead, or the robot is stuck: burn it into the grid,
        recompute every target's field on it and replan from here (``plugins.navigation.map_updates``)."""
        keep = {"start": self.start_xy, **self.mission.wastes, **self.mission.collectors}
        hits = self.nav.obstacles_in_the_way(np.array(list(keep.values())))
        if len(hits) == 0:
            return

        def replan(grid) -> None:
            self.fields.rebuild(grid, keep)
            try:
                self.replan(self.nav.pose[:2], "blocked")
            except UserError:  # a target unreachable from the estimated pose (a lost robot): keep the old grid
                self.fields.rebuild(self.nav.planning_map, keep)
                raise

        self.nav.add_obstacles(hits, replan)

    def at_target(self, t_s: float) -> bool:
        """Pick up or empty here, then go on: the better of the rest of the plan and the background one."""
        mission = self.mission
        self.arrive(t_s)
        if mission.done():
            return True
        if self.replan_pending is not None:  # plan from the target reached, which lies on the map
            self.replan(mission.position(mission.target), self.replan_pending)
            self.replan_pending = None
            return False
        remainder = mission.rest
        if self.background is not None:
            state, solve = self.background
            plan, waited = solve.result(wait=self.runner.deterministic)
            self.timing["plan_wait_s"].append(waited)
            if plan is not None:
                check_plan(state.instance, plan)
                better = state.remainder(plan.route)
                if state.real_cost(plan.route) < state.real_cost(state.route_of(remainder)) - 1e-9:
                    remainder = better
                    self.counts["plan_switches"] += 1
        self.commit(remainder)
        return False

    def arrive(self, t_s: float) -> None:
        """Pick up or empty at the current target; a pickup counts only where the robot truly is."""
        mission, counts = self.mission, self.counts
        name = mission.target
        at = mission.position(name)
        if name in mission.wastes:
            mission.load += 1
            if mission.load > mission.cap:  # the plans are checked: this is a bug, never a result
                raise AssertionError(f"load {mission.load} exceeds the capacity {mission.cap} at {name}")
            counts["max_load"] = max(counts["max_load"], mission.load)
            truly = float(np.hypot(*(self.nav.true_pose[:2] - at)))
            if truly <= self.runner.pickup_radius:
                counts["collected"] += 1
            else:
                counts["failed_pickups"] += 1
            del mission.wastes[name]
        else:
            mission.load = 0
        self.visits.append({"target": name, "t_s": round(t_s, 3), "load": mission.load})

    def finish(self) -> None:
        if self.background is not None and not self.mission.done():
            self.background[1].result(wait=True)  # no thread outlives the run


@hookimpl
def register_components(register):
    register(
        "runner",
        "waste_collection",
        WasteCollection,
        WasteCollectionConfig,
        "the waste-collection robot: MCL, anytime task planning over geodesic distances, value iteration, avoidance",
    )
