"""The static arena: walls, cylinders, zones, landmarks, lights and start poses, read from YAML.

An arena file (or the ``arena:`` mapping of a ``conf/world`` option) looks like::

    units: cm                 # cm, mm or m (default m); every length below is in these units
    size: [100, 60]           # the rectangle [0, W] x [0, H]; its four walls are added (boundary: true)
    walls: [[x1, y1, x2, y2], ...]        # wall segments
    boxes: [[x, y, w, h], ...]            # solid rectangles, added as four walls each
    circles: [[x, y, r], ...]             # cylinders (static)
    movables: [[x, y, r, mass_kg], ...]   # discs the robots can push (box2d engine only)
    zones:                                # areas the experiment asks about (reward zones, home areas)
      - {name: z1, center: [x, y], radius: r}        # a disc, or
      - {name: z2, rect: [x0, y0, x1, y1]}           # an axis-aligned rectangle; either may add
                                                     #   floor: true (painted: the ground sensor sees it)
      - {name: z3, radius: r, random: true}          # centre drawn anew in every episode (discs only)
    landmarks: [{position: [x, y], size: 5, colour: red}, ...]
    lights: [{position: [x, y], intensity: 1.0, height: 3}, ...]
    start_poses: [[x, y, theta_deg or null], ...]    # null: a random heading
    route: [[x, y], ...]      # waypoints an experiment drives along (e.g. the planned path of Fig. 2.6)
    map: some_map.yaml        # instead of (or with) walls: a ROS map_server occupancy grid
    unknown: occupied         # with a map: its unknown cells are walls (occupied) or free space (free)

Everything is stored in metres and radians. Every number is checked: a real number (``true`` and
``"1"`` are not numbers), finite, lengths within 100 km (``MAX_EXTENT_M``), sizes and radii positive,
light intensities and masses non-negative / positive. Every problem raises ``UserError`` in one line
naming the arena's source: its file when it came from one, else the ``where`` the caller gives.

Where a ``map:`` is found (the first existing file wins; the error lists every folder tried):

1. relative to the folder of the arena file that names it (an arena given as a mapping has none);
2. as given: absolute, or relative to the current directory;
3. in ``maps_dirs``, folders a world plugin passes to ``load_arena`` (the built-in engines pass
   ``plugins/worlds/maps``, through their ``ArenaWorld.maps_dirs``); the core knows no folder of its own.

A map_server YAML (one with ``image:``) is itself an arena: its walls, no start poses.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from framework.errors import UserError
from framework.world.grid import MAX_EXTENT_M, load_yaml, number, one_line, short

COLOURS = ("red", "green", "blue")
_KEYS = {
    "name",
    "note",
    "units",
    "size",
    "boundary",
    "walls",
    "boxes",
    "circles",
    "movables",
    "zones",
    "landmarks",
    "lights",
    "start_poses",
    "route",
    "map",
    "unknown",
}
_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
MIN_SIZE_M = 1e-3  # an arena side of less than 1 mm is a typo
MAX_MASS_KG = 1e6
MAX_INTENSITY = 1e6


@dataclass(frozen=True)
class Zone:
    """A disc (``radius`` > 0) or an axis-aligned rectangle ``rect = (x0, y0, x1, y1)`` (m)."""

    name: str
    center: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.0
    rect: tuple[float, float, float, float] | None = None
    floor: bool = False
    random: bool = False


@dataclass
class Arena:
    """Static geometry in metres. ``segments[S, 4]`` = (x1, y1, x2, y2); ``circles[C, 3]`` = (x, y, r);
    ``landmarks[L, 3]`` = (x, y, size) with ``landmark_colours[L]``; ``lights[Q, 4]`` = (x, y, height,
    intensity); ``start_poses[P, 3]`` = (x, y, theta) with NaN theta for a random heading; ``route[N, 2]`` =
    waypoints (x, y); ``bounds`` = (x_min, y_min, x_max, y_max)."""

    name: str
    source: str
    bounds: tuple[float, float, float, float]
    segments: np.ndarray
    circles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    zones: list[Zone] = field(default_factory=list)
    landmarks: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    landmark_colours: list[str] = field(default_factory=list)
    lights: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    start_poses: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    route: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # waypoints (x, y)
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # solid rectangles (x, y, w, h)
    movables: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # pushable discs (x, y, r, kg)
    note: str = ""
    grid: Any = None  # the OccupancyGrid the walls came from, if any
    n_explicit_segments: int | None = None  # segments[:n] are drawn walls, the rest come from the grid
    unknown_blocked: bool = True  # grid cells of unknown occupancy count as walls

    @property
    def size(self) -> tuple[float, float]:
        x0, y0, x1, y1 = self.bounds
        return x1 - x0, y1 - y0


def _fail(source: str, message: str) -> UserError:
    return UserError(one_line(f"{source}: {message}"))


def _is_list(value: Any) -> bool:
    return isinstance(value, Sequence) and not isinstance(value, (str, bytes))


def _is_file(path: Path) -> bool:
    try:
        return path.is_file()
    except (OSError, ValueError):  # a name too long, or with a NUL byte
        return False


class _Reader:
    """The checks of one arena mapping: ``source`` names it, ``scale`` turns its units into metres."""

    def __init__(self, source: str, scale: float = 1.0, units: str = "m"):
        self.source, self.scale, self.units = source, scale, units

    def length(self, value: Any, what: str, positive: bool = False) -> float:
        """A length in the arena's units -> metres, within 100 km."""
        limit = MAX_EXTENT_M / self.scale
        return number(value, f"{what} ({self.units})", self.source, -limit, limit, positive) * self.scale

    def seq(self, value: Any, n: int, what: str) -> Sequence:
        if not _is_list(value) or len(value) != n:
            raise _fail(self.source, f"{what} must be a list of {n} numbers, got {short(value)}")
        return value

    def point(self, value: Any, what: str) -> tuple[float, float]:
        x, y = self.seq(value, 2, what)
        return self.length(x, f"{what}[0]"), self.length(y, f"{what}[1]")

    def items(self, data: Mapping, key: str) -> list:
        items = data.get(key)
        if items is None:
            return []
        if not _is_list(items):
            raise _fail(self.source, f"'{key}' must be a list, got {type(items).__name__}")
        return list(items)

    def rows(self, data: Mapping, key: str, kinds: str) -> np.ndarray:
        """Rows of ``len(kinds)`` numbers: ``l`` a length, ``p`` a positive length, ``m`` a mass (kg),
        ``a`` a heading in degrees or null (random)."""
        out = []
        for i, item in enumerate(self.items(data, key)):
            row = self.seq(item, len(kinds), f"{key}[{i}]")
            values = []
            for j, (kind, v) in enumerate(zip(kinds, row)):
                what = f"{key}[{i}][{j}]"
                if kind == "a":
                    values.append(
                        math.nan if v is None else math.radians(number(v, f"{what} (degrees)", self.source, -1e6, 1e6))
                    )
                elif kind == "m":
                    values.append(number(v, f"{what} (kg)", self.source, high=MAX_MASS_KG, positive=True))
                else:
                    values.append(self.length(v, what, positive=kind == "p"))
            out.append(values)
        return np.array(out, dtype=np.float64).reshape(-1, len(kinds))

    def flag(self, mapping: Mapping, key: str, default: bool, what: str) -> bool:
        value = mapping.get(key, default)
        if not isinstance(value, bool):
            raise _fail(self.source, f"{what} must be true or false, got {short(value)}")
        return value

    def text(self, mapping: Mapping, key: str, default: str, what: str) -> str:
        value = mapping.get(key)
        if value is None:
            return default
        if isinstance(value, (Mapping, list, tuple)):
            raise _fail(self.source, f"{what} must be a string, got {short(value)}")
        return str(value)

    def keys(self, mapping: Mapping, allowed: set[str], what: str) -> None:
        unknown = set(map(str, mapping)) - allowed
        if unknown:
            raise _fail(self.source, f"{what}: unknown key(s) {sorted(unknown)}; keys: {', '.join(sorted(allowed))}")


def _box_walls(boxes: np.ndarray) -> np.ndarray:
    x, y, w, h = boxes.T
    corners = [(x, y), (x + w, y), (x + w, y + h), (x, y + h)]
    return (
        np.concatenate([np.stack([*corners[i], *corners[(i + 1) % 4]], axis=1) for i in range(4)], axis=0)
        if len(boxes)
        else np.zeros((0, 4))
    )


def rectangle_walls(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """The four walls ``[4, 4]`` of a rectangle."""
    return np.array([[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]], dtype=np.float64)


def _zones(data: Mapping, rd: _Reader) -> list[Zone]:
    zones = []
    for i, z in enumerate(rd.items(data, "zones")):
        what = f"zones[{i}]"
        if not isinstance(z, Mapping):
            raise _fail(rd.source, f"{what} must be a mapping with center+radius or rect")
        rd.keys(z, {"name", "center", "radius", "rect", "floor", "random"}, what)
        name = rd.text(z, "name", f"zone{i}", f"{what}.name")
        floor, random = rd.flag(z, "floor", False, f"{what}.floor"), rd.flag(z, "random", False, f"{what}.random")
        if "rect" in z:
            x0, y0, x1, y1 = (
                rd.length(v, f"{what}.rect[{j}]") for j, v in enumerate(rd.seq(z["rect"], 4, f"{what}.rect"))
            )
            if x1 <= x0 or y1 <= y0:
                raise _fail(rd.source, f"{what}.rect must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0")
            if random:
                raise _fail(rd.source, f"{what}: only disc zones can be random")
            zones.append(Zone(name, ((x0 + x1) / 2, (y0 + y1) / 2), 0.0, (x0, y0, x1, y1), floor, False))
        elif "radius" in z:
            radius = rd.length(z["radius"], f"{what}.radius", positive=True)
            center = z.get("center", [0.0, 0.0] if random else None)
            if center is None:
                raise _fail(rd.source, f"{what} needs a center (or random: true)")
            zones.append(Zone(name, rd.point(center, f"{what}.center"), radius, None, floor, random))
        else:
            raise _fail(rd.source, f"{what} needs center+radius or rect")
    names = [z.name for z in zones]
    if len(set(names)) != len(names):
        raise _fail(rd.source, f"zone names must be unique, got {short(names)}")
    return zones


def _landmarks(data: Mapping, rd: _Reader) -> tuple[np.ndarray, list[str]]:
    rows, colours = [], []
    for i, lm in enumerate(rd.items(data, "landmarks")):
        what = f"landmarks[{i}]"
        if not isinstance(lm, Mapping) or "position" not in lm:
            raise _fail(rd.source, f"{what} must be a mapping with position, size, colour")
        rd.keys(lm, {"position", "size", "colour", "color"}, what)
        x, y = rd.point(lm["position"], f"{what}.position")
        size = rd.length(lm.get("size", 0.05 / rd.scale), f"{what}.size", positive=True)  # default 5 cm
        colour = lm.get("colour", lm.get("color", "red"))
        if colour not in COLOURS:
            raise _fail(rd.source, f"{what}.colour {short(colour)} is not one of {', '.join(COLOURS)}")
        rows.append([x, y, size])
        colours.append(colour)
    return np.array(rows, dtype=np.float64).reshape(-1, 3), colours


def _lights(data: Mapping, rd: _Reader) -> np.ndarray:
    rows = []
    for i, lt in enumerate(rd.items(data, "lights")):
        what = f"lights[{i}]"
        if not isinstance(lt, Mapping) or "position" not in lt:
            raise _fail(rd.source, f"{what} must be a mapping with position (and intensity, height)")
        rd.keys(lt, {"position", "intensity", "height"}, what)
        x, y = rd.point(lt["position"], f"{what}.position")
        height = rd.length(lt.get("height", 0.0), f"{what}.height")
        intensity = number(lt.get("intensity", 1.0), f"{what}.intensity", rd.source, 0.0, MAX_INTENSITY)
        rows.append([x, y, height, intensity])
    return np.array(rows, dtype=np.float64).reshape(-1, 4)


def _resolve_map(value: Any, base: Path | None, maps_dirs: Sequence[str | os.PathLike], source: str) -> Path:
    """The map file ``value`` names: beside the arena file, as given, then in ``maps_dirs`` (module docstring)."""
    if not isinstance(value, (str, os.PathLike)) or not str(value).strip():
        raise _fail(source, f"map must be the path of a map_server YAML file, got {short(value)}")
    name = Path(value)
    if name.is_absolute():
        candidates = [name]
    else:
        candidates = ([base / name] if base is not None else []) + [name] + [Path(d) / name for d in maps_dirs]
    for path in candidates:
        if _is_file(path):
            return path
    folders = ", ".join(dict.fromkeys(str(c.parent) for c in candidates))
    raise _fail(source, f"map {short(str(value))} not found (looked in {folders})")


def arena_from_mapping(
    data: Any, source: str = "arena", base: Path | None = None, maps_dirs: Sequence[str | os.PathLike] = ()
) -> Arena:
    """Validate an arena mapping (see the module docstring); ``source`` names it in every error, ``base`` is
    the folder of the file it came from, ``maps_dirs`` are the plugins' map folders."""
    if not isinstance(data, Mapping):
        raise _fail(source, f"an arena must be a mapping of {', '.join(sorted(_KEYS))}; got {type(data).__name__}")
    rd = _Reader(source)
    unknown = set(map(str, data)) - _KEYS
    if unknown:
        raise _fail(source, f"unknown key(s) {sorted(unknown)}; arena keys: {', '.join(sorted(_KEYS))}")
    units = data.get("units", "m")
    if not isinstance(units, str) or units not in _UNITS:
        raise _fail(source, f"units must be one of {', '.join(_UNITS)}, got {short(units)}")
    rd = _Reader(source, _UNITS[units], units)
    grid = None
    boxes = rd.rows(data, "boxes", "llpp")
    walls = [rd.rows(data, "walls", "llll"), _box_walls(boxes)]
    unknown_blocked = True
    if data.get("map") is not None and data.get("size") is not None:  # the map's extent would silently win
        raise _fail(
            source,
            f"both 'map' ({short(str(data['map']))}) and 'size' ({short(data['size'])}) are given: "
            "a map sets the arena's extent, so give one of map and size",
        )
    if data.get("map") is not None:
        from framework.world.grid import read_map

        grid = read_map(_resolve_map(data["map"], base, maps_dirs, source))
        unknown_mode = data.get("unknown", "occupied")
        if unknown_mode not in ("occupied", "free"):
            raise _fail(source, f"unknown must be 'occupied' or 'free', got {short(unknown_mode)}")
        unknown_blocked = unknown_mode == "occupied"
        bounds = grid.bounds
    elif "size" in data:
        w, h = (rd.length(v, f"size[{i}]", positive=True) for i, v in enumerate(rd.seq(data["size"], 2, "size")))
        if min(w, h) < MIN_SIZE_M:
            raise _fail(source, f"size must be at least {MIN_SIZE_M * 1000:g} mm a side, got {short(data['size'])}")
        bounds = (0.0, 0.0, w, h)
    else:
        raise _fail(source, "an arena needs a 'size' [width, height] or a 'map'")
    if rd.flag(data, "boundary", grid is None, "boundary"):
        walls.append(rectangle_walls(*bounds))
    n_explicit = sum(len(w) for w in walls)
    if grid is not None:  # the map's walls go last, so ray casting can use the grid for them
        walls.append(grid.wall_segments(unknown_blocked=unknown_blocked))
    segments = np.concatenate(walls, axis=0)
    degenerate = np.hypot(segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1]) <= 0
    if degenerate.any():
        raise _fail(source, f"wall {int(np.argmax(degenerate))} has zero length")
    circles = rd.rows(data, "circles", "llp")
    movables = rd.rows(data, "movables", "llpm")
    starts = rd.rows(data, "start_poses", "lla")
    route = rd.rows(data, "route", "ll")
    landmarks, colours = _landmarks(data, rd)
    arena = Arena(
        name=rd.text(data, "name", Path(source).stem, "name"),
        source=source,
        bounds=tuple(float(b) for b in bounds),
        segments=segments,
        circles=circles,
        zones=_zones(data, rd),
        landmarks=landmarks,
        landmark_colours=colours,
        lights=_lights(data, rd),
        start_poses=starts,
        route=route,
        boxes=boxes,
        movables=movables,
        note=rd.text(data, "note", "", "note"),
        grid=grid,
        n_explicit_segments=n_explicit,
        unknown_blocked=grid is None or unknown_blocked,
    )
    x0, y0, x1, y1 = arena.bounds
    for what, points in (("start pose", starts), ("route point", route)):
        outside = (points[:, 0] < x0) | (points[:, 0] > x1) | (points[:, 1] < y0) | (points[:, 1] > y1)
        if outside.any():
            raise _fail(
                source,
                f"{what} {int(np.argmax(outside))} {points[np.argmax(outside)].round(3).tolist()} "
                f"is outside the arena {list(arena.bounds)}",
            )
    return arena


def load_arena(spec: Any, where: str = "arena", maps_dirs: Sequence[str | os.PathLike] = ()) -> Arena:
    """An arena from a mapping, an arena YAML file, or a ROS map_server YAML file (one with ``image:``).

    ``where`` names a mapping in errors (a file names itself); ``maps_dirs`` are the folders of maps that
    plugins contribute, searched last (see the module docstring).
    """
    if isinstance(spec, Mapping):
        return arena_from_mapping(spec, source=where, maps_dirs=maps_dirs)
    if not isinstance(spec, (str, os.PathLike)) or not str(spec).strip():
        raise UserError(
            one_line(f"{where}: an arena is a mapping or the path of an arena YAML file, got {short(spec)}")
        )
    path = Path(spec)
    if not _is_file(path):
        raise UserError(one_line(f"{where}: arena file '{spec}' not found"))
    data = load_yaml(path, "arena file")
    if isinstance(data, Mapping) and "image" in data:
        return arena_from_mapping({"map": str(path), "name": path.stem}, source=str(path))
    return arena_from_mapping(data, source=str(path), base=path.parent, maps_dirs=maps_dirs)
