"""Occupancy grids in the ROS ``map_server`` format (a YAML file beside a PGM/PNG image), read and written.

Reading follows map_server: a pixel's occupancy probability is ``p = (255 - v) / 255`` (``negate: 0``) or
``p = v / 255`` (``negate: 1``); in ``mode: trinary`` (the default) ``p > occupied_thresh`` is occupied
(100), ``p < free_thresh`` is free (0) and anything between is unknown (-1); ``mode: scale`` keeps the
in-between values as 0..100; ``mode: raw`` takes the pixel value itself. Writing follows map_saver:
occupied -> 0 (black), free -> 254, unknown -> 205, with ``occupied_thresh 0.65`` and ``free_thresh
0.196`` in the YAML, so a written map reads back to the same cells.

``values`` is ``int8[H, W]`` with row 0 at the *bottom* (y grows with the row index, as in the world);
the image's row 0 is its top, so reading and writing flip it. The cell ``(row, col)`` spans
``origin + (col, row) * resolution``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from PIL import Image, UnidentifiedImageError

from framework.errors import UserError

FREE, OCCUPIED, UNKNOWN = 0, 100, -1
_MODES = ("trinary", "scale", "raw")


@dataclass
class OccupancyGrid:
    """``values int8[H, W]`` (-1 unknown, 0 free .. 100 occupied), ``resolution`` m/cell, ``origin`` (x, y, yaw)."""

    values: np.ndarray
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = "grid"

    @property
    def shape(self) -> tuple[int, int]:
        return self.values.shape

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        h, w = self.values.shape
        x0, y0 = self.origin[0], self.origin[1]
        return (x0, y0, x0 + w * self.resolution, y0 + h * self.resolution)

    def blocked(self, unknown_blocked: bool = True) -> np.ndarray:
        """``bool[H, W]``: occupied cells (value >= 50), and unknown ones if ``unknown_blocked``."""
        out = self.values >= 50
        if unknown_blocked:
            out |= self.values < 0
        return out

    def wall_segments(self, unknown_blocked: bool = True) -> np.ndarray:
        """The boundary between blocked and open cells as merged straight segments ``[S, 4]`` (m).

        Outside the image counts as blocked, so a map needs no extra boundary walls.
        """
        blocked = np.pad(self.blocked(unknown_blocked), 1, constant_values=True)
        res, (x0, y0) = self.resolution, self.origin[:2]
        # horizontal edges: between padded rows j and j+1, i.e. at y = y0 + j * res, over columns c-1
        h_edges = blocked[1:, 1:-1] != blocked[:-1, 1:-1]  # [H+1, W]
        v_edges = blocked[1:-1, 1:] != blocked[1:-1, :-1]  # [H, W+1]
        out = []
        for line, start, stop in _runs(h_edges):
            out.append((x0 + start * res, y0 + line * res, x0 + stop * res, y0 + line * res))
        for line, start, stop in _runs(v_edges.T):
            out.append((x0 + line * res, y0 + start * res, x0 + line * res, y0 + stop * res))
        return np.array(out, dtype=np.float64).reshape(-1, 4)

    def cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(row, col)`` integer indices of points ``xy[..., 2]`` (m); may fall outside the grid."""
        col = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return row, col


def _runs(edges: np.ndarray):
    """``(line, start, stop)`` for each maximal run of True along axis 1 of ``edges[L, M]``."""
    padded = np.zeros((edges.shape[0], edges.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = edges
    d = np.diff(padded, axis=1)
    lines_s, starts = np.nonzero(d == 1)
    lines_e, stops = np.nonzero(d == -1)
    # nonzero returns row-major order, so the k-th start and the k-th stop belong to the same run
    assert np.array_equal(lines_s, lines_e)
    return zip(lines_s.tolist(), starts.tolist(), stops.tolist())


def _load_yaml(path: Path) -> dict:
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise UserError(f"{path}: cannot read map: {error.strerror}") from None
    except UnicodeDecodeError as error:
        raise UserError(f"{path}: a map_server YAML must be text ({error})") from None
    except yaml.YAMLError as error:
        raise UserError(f"{path}: not valid YAML: {str(error).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: a map_server YAML must be a mapping with image, resolution, origin")
    return data


def read_map(path: str | Path) -> OccupancyGrid:
    """Read a map_server YAML and its image; every problem is a ``UserError`` naming the file."""
    path = Path(path)
    data = _load_yaml(path)
    missing = [k for k in ("image", "resolution") if k not in data]
    if missing:
        raise UserError(f"{path}: missing key(s) {', '.join(missing)} (map_server needs image and resolution)")
    try:
        resolution = float(data["resolution"])
        origin = [float(v) for v in data.get("origin", [0.0, 0.0, 0.0])]
        negate = int(data.get("negate", 0))
        occupied_thresh = float(data.get("occupied_thresh", 0.65))
        free_thresh = float(data.get("free_thresh", 0.196))
    except (TypeError, ValueError) as error:
        raise UserError(f"{path}: bad value: {error}") from None
    mode = str(data.get("mode", "trinary"))
    if not (resolution > 0 and math.isfinite(resolution)):
        raise UserError(f"{path}: resolution must be a positive number of metres per pixel, got {data['resolution']!r}")
    if len(origin) != 3:
        raise UserError(f"{path}: origin must be [x, y, yaw], got {data.get('origin')!r}")
    if mode not in _MODES:
        raise UserError(f"{path}: mode must be one of {', '.join(_MODES)}, got '{mode}'")
    if negate not in (0, 1):
        raise UserError(f"{path}: negate must be 0 or 1, got {negate}")
    if not 0 <= free_thresh < occupied_thresh <= 1:
        raise UserError(f"{path}: need 0 <= free_thresh < occupied_thresh <= 1, got {free_thresh}, {occupied_thresh}")
    image_path = Path(str(data["image"]))
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    try:
        with Image.open(image_path) as image:
            alpha = np.asarray(image.getchannel("A")) if image.mode in ("LA", "RGBA") else None
            pixels = np.asarray(image.convert("L"), dtype=np.float64)
    except FileNotFoundError:
        raise UserError(f"{path}: image '{data['image']}' not found (looked for {image_path})") from None
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as error:
        raise UserError(f"{image_path}: not a readable image ({error})") from None
    if pixels.size == 0:
        raise UserError(f"{image_path}: empty image")
    if mode == "raw":
        values = np.clip(pixels, -1, 100).astype(np.int8)
    else:
        p = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
        values = np.full(pixels.shape, UNKNOWN, dtype=np.int8)
        values[p > occupied_thresh] = OCCUPIED
        values[p < free_thresh] = FREE
        if mode == "scale":
            mid = (p >= free_thresh) & (p <= occupied_thresh)
            values[mid] = np.round(99 * (p[mid] - free_thresh) / (occupied_thresh - free_thresh)).astype(np.int8)
        if alpha is not None:
            values[alpha < 255] = UNKNOWN
    return OccupancyGrid(np.flipud(values).copy(), resolution, tuple(origin), source=str(path))


def write_map(grid: OccupancyGrid, yaml_path: str | Path) -> Path:
    """Write ``grid`` as map_saver does (trinary PGM + YAML); returns the YAML path."""
    yaml_path = Path(yaml_path)
    yaml_path.parent.mkdir(parents=True, exist_ok=True)
    image_path = yaml_path.with_suffix(".pgm")
    pixels = np.full(grid.values.shape, 205, dtype=np.uint8)
    pixels[grid.values >= 65] = 0
    pixels[(grid.values >= 0) & (grid.values <= 19)] = 254
    Image.fromarray(np.flipud(pixels)).save(image_path)
    meta = {
        "image": image_path.name, "mode": "trinary", "resolution": float(grid.resolution),
        "origin": [float(v) for v in grid.origin], "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196,
    }
    yaml_path.write_text(yaml.safe_dump(meta, sort_keys=False))
    return yaml_path


def rasterize(arena, resolution: float) -> OccupancyGrid:
    """An occupancy grid of an arena: a cell is occupied where a wall or cylinder passes through it."""
    from framework.world.geometry import StaticGeometry

    x0, y0, x1, y1 = arena.bounds
    w, h = int(math.ceil((x1 - x0) / resolution)), int(math.ceil((y1 - y0) / resolution))
    cols, rows = np.meshgrid(np.arange(w), np.arange(h))
    centres = np.stack([x0 + (cols + 0.5) * resolution, y0 + (rows + 0.5) * resolution], axis=-1).reshape(-1, 2)
    near = StaticGeometry(arena).clearance(centres) < resolution * math.sqrt(0.5)
    values = np.where(near.reshape(h, w), OCCUPIED, FREE).astype(np.int8)
    return OccupancyGrid(values, resolution, (x0, y0, 0.0), source=f"{arena.source} (rasterised)")
