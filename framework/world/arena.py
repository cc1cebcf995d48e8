"""The static arena: walls, cylinders, zones, landmarks, lights and start poses, read from YAML.

An arena file (or the ``arena:`` mapping of a ``conf/world`` option) looks like::

    units: cm                 # cm or m (default m); every length below is in these units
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
    map: some_map.yaml        # instead of (or with) walls: a ROS map_server occupancy grid

Everything is stored in metres and radians. Every problem raises ``UserError`` naming the source.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from framework.errors import UserError

COLOURS = ("red", "green", "blue")
_KEYS = {"name", "note", "units", "size", "boundary", "walls", "boxes", "circles", "movables", "zones", "landmarks",
         "lights", "start_poses", "map", "unknown"}
_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
MAPS_DIR = Path(__file__).resolve().parents[2] / "plugins" / "worlds" / "maps"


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
    intensity); ``start_poses[P, 3]`` = (x, y, theta) with NaN theta for a random heading;
    ``bounds`` = (x_min, y_min, x_max, y_max)."""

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
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # solid rectangles (x, y, w, h)
    movables: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # pushable discs (x, y, r, kg)
    note: str = ""
    grid: Any = None  # the OccupancyGrid the walls came from, if any
    n_explicit_segments: int | None = None  # segments[:n] are drawn walls, the rest come from the grid
    unknown_blocked: bool = True            # grid cells of unknown occupancy count as walls

    @property
    def size(self) -> tuple[float, float]:
        x0, y0, x1, y1 = self.bounds
        return x1 - x0, y1 - y0


def _fail(source: str, message: str) -> UserError:
    return UserError(f"{source}: {message}")


def _numbers(value: Any, n: int | None, what: str, source: str, allow_null_last: bool = False) -> list[float]:
    if not isinstance(value, (list, tuple)) or (n is not None and len(value) != n):
        raise _fail(source, f"{what} must be a list of {n} numbers, got {value!r}")
    out = []
    for i, v in enumerate(value):
        if v is None and allow_null_last and i == len(value) - 1:
            out.append(math.nan)
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            raise _fail(source, f"{what} must hold finite numbers, got {value!r}")
        out.append(float(v))
    return out


def _rows(data: Mapping, key: str, n: int, source: str, scale: float, allow_null_last: bool = False) -> np.ndarray:
    items = data.get(key) or []
    if not isinstance(items, (list, tuple)):
        raise _fail(source, f"'{key}' must be a list, got {type(items).__name__}")
    rows = [_numbers(item, n, f"{key}[{i}]", source, allow_null_last) for i, item in enumerate(items)]
    return np.array(rows, dtype=np.float64).reshape(-1, n) * scale


def _box_walls(boxes: np.ndarray) -> np.ndarray:
    x, y, w, h = boxes.T
    corners = [(x, y), (x + w, y), (x + w, y + h), (x, y + h)]
    return np.concatenate(
        [np.stack([*corners[i], *corners[(i + 1) % 4]], axis=1) for i in range(4)], axis=0
    ) if len(boxes) else np.zeros((0, 4))


def rectangle_walls(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """The four walls ``[4, 4]`` of a rectangle."""
    return np.array([[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]], dtype=np.float64)


def _zones(data: Mapping, source: str, scale: float) -> list[Zone]:
    items = data.get("zones") or []
    if not isinstance(items, (list, tuple)):
        raise _fail(source, "'zones' must be a list")
    zones = []
    for i, z in enumerate(items):
        if not isinstance(z, Mapping):
            raise _fail(source, f"zones[{i}] must be a mapping with center+radius or rect")
        unknown = set(z) - {"name", "center", "radius", "rect", "floor", "random"}
        if unknown:
            raise _fail(source, f"zones[{i}]: unknown key(s) {sorted(unknown)}")
        name = str(z.get("name", f"zone{i}"))
        floor, random = bool(z.get("floor", False)), bool(z.get("random", False))
        if "rect" in z:
            x0, y0, x1, y1 = (v * scale for v in _numbers(z["rect"], 4, f"zones[{i}].rect", source))
            if x1 <= x0 or y1 <= y0:
                raise _fail(source, f"zones[{i}].rect must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0")
            if random:
                raise _fail(source, f"zones[{i}]: only disc zones can be random")
            zones.append(Zone(name, ((x0 + x1) / 2, (y0 + y1) / 2), 0.0, (x0, y0, x1, y1), floor, False))
        elif "radius" in z:
            radius = _numbers([z["radius"]], 1, f"zones[{i}].radius", source)[0] * scale
            if radius <= 0:
                raise _fail(source, f"zones[{i}].radius must be positive")
            center = z.get("center", [0.0, 0.0] if random else None)
            if center is None:
                raise _fail(source, f"zones[{i}] needs a center (or random: true)")
            cx, cy = (v * scale for v in _numbers(center, 2, f"zones[{i}].center", source))
            zones.append(Zone(name, (cx, cy), radius, None, floor, random))
        else:
            raise _fail(source, f"zones[{i}] needs center+radius or rect")
    names = [z.name for z in zones]
    if len(set(names)) != len(names):
        raise _fail(source, f"zone names must be unique, got {names}")
    return zones


def _items(data: Mapping, key: str, source: str) -> list:
    items = data.get(key) or []
    if not isinstance(items, (list, tuple)):
        raise _fail(source, f"'{key}' must be a list, got {type(items).__name__}")
    return list(items)


def _landmarks(data: Mapping, source: str, scale: float) -> tuple[np.ndarray, list[str]]:
    rows, colours = [], []
    for i, lm in enumerate(_items(data, "landmarks", source)):
        if not isinstance(lm, Mapping) or "position" not in lm:
            raise _fail(source, f"landmarks[{i}] must be a mapping with position, size, colour")
        x, y = _numbers(lm["position"], 2, f"landmarks[{i}].position", source)
        size = _numbers([lm.get("size", 5.0 if scale == 0.01 else 0.05 / scale)], 1, f"landmarks[{i}].size", source)[0]
        colour = str(lm.get("colour", lm.get("color", "red")))
        if colour not in COLOURS:
            raise _fail(source, f"landmarks[{i}].colour '{colour}' is not one of {', '.join(COLOURS)}")
        rows.append([x * scale, y * scale, size * scale])
        colours.append(colour)
    return np.array(rows, dtype=np.float64).reshape(-1, 3), colours


def _lights(data: Mapping, source: str, scale: float) -> np.ndarray:
    rows = []
    for i, lt in enumerate(_items(data, "lights", source)):
        if not isinstance(lt, Mapping) or "position" not in lt:
            raise _fail(source, f"lights[{i}] must be a mapping with position (and intensity, height)")
        x, y = _numbers(lt["position"], 2, f"lights[{i}].position", source)
        height = _numbers([lt.get("height", 0.0)], 1, f"lights[{i}].height", source)[0]
        intensity = _numbers([lt.get("intensity", 1.0)], 1, f"lights[{i}].intensity", source)[0]
        rows.append([x * scale, y * scale, height * scale, intensity])
    return np.array(rows, dtype=np.float64).reshape(-1, 4)


def _resolve_map(value: Any, base: Path | None, source: str) -> Path:
    candidates = [Path(str(value))]
    if base is not None:
        candidates.append(base / str(value))
    candidates.append(MAPS_DIR / str(value))
    for path in candidates:
        if path.is_file():
            return path
    raise _fail(source, f"map '{value}' not found (looked in {', '.join(str(c.parent) for c in candidates)})")


def arena_from_mapping(data: Any, source: str = "arena", base: Path | None = None) -> Arena:
    """Validate an arena mapping (see the module docstring); ``source`` names it in every error."""
    if not isinstance(data, Mapping):
        raise _fail(source, f"an arena must be a mapping of {', '.join(sorted(_KEYS))}; got {type(data).__name__}")
    unknown = set(data) - _KEYS
    if unknown:
        raise _fail(source, f"unknown key(s) {sorted(unknown)}; arena keys: {', '.join(sorted(_KEYS))}")
    units = str(data.get("units", "m"))
    if units not in _UNITS:
        raise _fail(source, f"units must be one of {', '.join(_UNITS)}, got '{units}'")
    scale = _UNITS[units]
    grid = None
    boxes = _rows(data, "boxes", 4, source, scale)
    if (boxes[:, 2:] <= 0).any():
        raise _fail(source, "boxes need a positive width and height")
    walls = [_rows(data, "walls", 4, source, scale), _box_walls(boxes)]
    if data.get("map") is not None:
        from framework.world.grid import read_map

        grid = read_map(_resolve_map(data["map"], base, source))
        unknown_mode = str(data.get("unknown", "occupied"))
        if unknown_mode not in ("occupied", "free"):
            raise _fail(source, f"unknown must be 'occupied' or 'free', got '{unknown_mode}'")
        unknown_blocked = unknown_mode == "occupied"
        bounds = grid.bounds
    elif "size" in data:
        w, h = (v * scale for v in _numbers(data["size"], 2, "size", source))
        if w <= 0 or h <= 0:
            raise _fail(source, f"size must be positive, got {data['size']!r}")
        bounds = (0.0, 0.0, w, h)
    else:
        raise _fail(source, "an arena needs a 'size' [width, height] or a 'map'")
    if data.get("boundary", grid is None):
        walls.append(rectangle_walls(*bounds))
    n_explicit = sum(len(w) for w in walls)
    if grid is not None:  # the map's walls go last, so ray casting can use the grid for them
        walls.append(grid.wall_segments(unknown_blocked=unknown_blocked))
    segments = np.concatenate(walls, axis=0)
    degenerate = np.hypot(segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1]) <= 0
    if degenerate.any():
        raise _fail(source, f"wall {int(np.argmax(degenerate))} has zero length")
    circles = _rows(data, "circles", 3, source, scale)
    movables = _rows(data, "movables", 4, source, 1.0)
    movables[:, :3] *= scale
    if (movables[:, 2:] <= 0).any():
        raise _fail(source, "movables need a positive radius and mass")
    if (circles[:, 2] <= 0).any():
        raise _fail(source, "circles need a positive radius")
    starts = _rows(data, "start_poses", 3, source, 1.0, allow_null_last=True)
    starts[:, :2] *= scale
    starts[:, 2] = np.deg2rad(starts[:, 2])
    landmarks, colours = _landmarks(data, source, scale)
    arena = Arena(
        name=str(data.get("name", Path(source).stem)), source=source, bounds=tuple(float(b) for b in bounds),
        segments=segments, circles=circles, zones=_zones(data, source, scale), landmarks=landmarks,
        landmark_colours=colours, lights=_lights(data, source, scale), start_poses=starts,
        boxes=boxes, movables=movables, note=str(data.get("note", "")), grid=grid, n_explicit_segments=n_explicit,
        unknown_blocked=grid is None or unknown_blocked,
    )
    x0, y0, x1, y1 = arena.bounds
    outside = (starts[:, 0] < x0) | (starts[:, 0] > x1) | (starts[:, 1] < y0) | (starts[:, 1] > y1)
    if outside.any():
        raise _fail(source, f"start pose {int(np.argmax(outside))} {starts[np.argmax(outside)].round(3).tolist()} "
                            f"is outside the arena {list(arena.bounds)}")
    return arena


def load_arena(spec: Any, where: str = "arena") -> Arena:
    """An arena from a mapping, an arena YAML file, or a ROS map_server YAML file (one with ``image:``)."""
    if isinstance(spec, Mapping):
        return arena_from_mapping(spec, source=where)
    path = Path(str(spec))
    if not path.is_file():
        raise UserError(f"{where}: arena file '{spec}' not found")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise UserError(f"{path}: not valid YAML: {str(error).splitlines()[0]}") from None
    except (OSError, UnicodeDecodeError) as error:
        raise UserError(f"{path}: cannot read the arena file as YAML text ({error})") from None
    if isinstance(data, Mapping) and "image" in data:
        return arena_from_mapping({"map": str(path), "name": path.stem}, source=str(path))
    return arena_from_mapping(data, source=str(path), base=path.parent)
