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

Every number is checked on reading (``UserError`` naming the YAML or the image file): ``resolution``
a number of at least ``MIN_RESOLUTION`` m per cell that keeps the map within ``MAX_EXTENT_M`` (100 km)
a side; ``origin`` three finite numbers, x and y within 100 km, yaw 0 (rotated maps are not supported);
at most ``MAX_CELLS`` cells, read from the image's header (PGM/PNM and PNG) before any pixel is decoded.
Strings and booleans in place of numbers are refused. ``load_yaml`` and ``number`` are the YAML reader
and the number check that ``framework.world.arena`` uses too.
"""

from __future__ import annotations

import math
import numbers
import re
import reprlib
import struct
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from framework.errors import UserError
from framework.schema import available_memory

FREE, OCCUPIED, UNKNOWN = 0, 100, -1
_MODES = ("trinary", "scale", "raw")
MAX_EXTENT_M = 1e5  # 100 km: no coordinate, size or map side may exceed it
MIN_RESOLUTION = 1e-4  # m per cell (0.1 mm)
MAX_CELLS = 100_000_000  # cells of one map image (an 8-bit 10000 x 10000 image)
_MAX_HEADER = 1 << 16  # bytes of a PNM header (comments included) read before giving up


# ------------------------------------------------------------------------------------- shared checks
def short(value: Any) -> str:
    """A value's repr for a one-line message: at most ~60 characters, no newline."""
    r = reprlib.Repr()
    r.maxstring, r.maxother, r.maxlist, r.maxdict, r.maxlevel = 40, 40, 6, 4, 3
    return r.repr(value).replace("\n", "\\n")


def one_line(text: str) -> str:
    """``text`` with every line break escaped, for a ``UserError`` the CLI prints as one line."""
    return str(text).replace("\r", "\\r").replace("\n", "\\n")


def number(
    value: Any, what: str, source: str, low: float = -MAX_EXTENT_M, high: float = MAX_EXTENT_M, positive: bool = False
) -> float:
    """``value`` as a float within ``[low, high]`` (``(0, high]`` with ``positive``), else a ``UserError``.

    Booleans and strings are refused (``true`` is not 1, and ``"0.5"`` is a string in YAML).
    """
    lo = 0.0 if positive else low
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise UserError(one_line(f"{source}: {what} must be a number, got {short(value)}"))
    if isinstance(value, numbers.Integral):  # exact: a huge int would overflow float()
        ok = lo <= value <= high and not (positive and value == 0)
        value_f = float(value) if ok else math.nan
    else:
        value_f = float(value)
        ok = math.isfinite(value_f) and lo <= value_f <= high and not (positive and value_f == 0)
    if not ok:
        rule = (
            f"a positive finite number of at most {high:g}"
            if positive
            else f"a finite number between {low:g} and {high:g}"
        )
        raise UserError(one_line(f"{source}: {what} must be {rule}, got {short(value)}"))
    return value_f


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, reading ``1e300`` as a number as YAML 1.2 (and OmegaConf) do; PyYAML alone
    reads an exponent without a decimal point as a string."""


_Loader.yaml_implicit_resolvers = {
    k: [r for r in v if r[0] != "tag:yaml.org,2002:float"] for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
                    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                    |[-+]?\.(?:inf|Inf|INF)
                    |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def load_yaml(path: Path, what: str) -> Any:
    """The YAML document in ``path``; unreadable, non-text or malformed files are a ``UserError``."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise UserError(one_line(f"{path}: cannot read the {what}: {error.strerror or error}")) from None
    except UnicodeDecodeError as error:
        raise UserError(
            one_line(f"{path}: the {what} must be UTF-8 text ({error.reason} at byte {error.start})")
        ) from None
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        problem = getattr(error, "problem", None) or str(error).splitlines()[0]
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise UserError(one_line(f"{path}: not valid YAML: {problem}{at}")) from None
    except RecursionError:
        raise UserError(f"{path}: not valid YAML: nested too deeply") from None


# ------------------------------------------------------------------------------------------- the grid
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


# ------------------------------------------------------------------------------------------ reading
_PNM_CHANNELS = {b"P1": 1, b"P2": 1, b"P3": 3, b"P4": 1, b"P5": 1, b"P6": 3}


def _pnm_header(head: bytes, image_path: Path) -> tuple[int, int, int, int, bytes]:
    """``(width, height, maxval, raster offset, magic)`` of a PNM (PGM, PPM, PBM) header."""
    magic = head[:2]
    fields, pos, n_fields = [], 2, 2 if magic in (b"P1", b"P4") else 3
    while len(fields) < n_fields:
        while pos < len(head) and (head[pos : pos + 1].isspace() or head[pos : pos + 1] == b"#"):
            if head[pos : pos + 1] == b"#":
                end = head.find(b"\n", pos)
                pos = len(head) if end < 0 else end
            pos += 1
        start = pos
        while pos < len(head) and head[pos : pos + 1].isdigit():
            pos += 1
        if pos == start or pos >= len(head) or not (head[pos : pos + 1].isspace() or head[pos : pos + 1] == b"#"):
            what = ("width", "height", "maxval")[len(fields)]
            raise UserError(
                f"{image_path}: not a readable image (a {magic.decode()} header with a bad or missing "
                f"{what}; truncated or corrupt)"
            )
        fields.append(int(head[start:pos]))
    maxval = fields[2] if n_fields == 3 else 1
    return fields[0], fields[1], maxval, pos + 1, magic


def _image_size(image_path: Path) -> tuple[int, int] | None:
    """``(width, height)`` from a PNM or PNG header, checking a binary PNM's raster length; None for
    other formats (Pillow reads their headers)."""
    with open(image_path, "rb") as f:
        head = f.read(_MAX_HEADER)
    if head[:2] in _PNM_CHANNELS:
        width, height, maxval, offset, magic = _pnm_header(head, image_path)
        if not 1 <= maxval <= 65535:
            raise UserError(f"{image_path}: not a readable image (maxval {maxval} is not within 1..65535)")
        if width * height > MAX_CELLS:
            return width, height  # too large: the caller says so, without looking at the pixels
        if magic in (b"P4", b"P5", b"P6"):
            row = (width + 7) // 8 if magic == b"P4" else width * _PNM_CHANNELS[magic] * (1 if maxval < 256 else 2)
            need, have = row * height, image_path.stat().st_size - offset
            if have < need:
                raise UserError(
                    f"{image_path}: truncated image: {width} x {height} pixels need {need:,} bytes "
                    f"of pixels, the file has {max(have, 0):,}"
                )
        return width, height
    if head[:8] == b"\x89PNG\r\n\x1a\n" and len(head) >= 24 and head[12:16] == b"IHDR":
        return struct.unpack(">II", head[16:24])
    return None


def _too_large(image_path: Path, width: int, height: int) -> UserError:
    return UserError(
        f"{image_path}: a {width} x {height} image ({width * height:,} cells) is larger than a map "
        f"may be ({MAX_CELLS:,} cells); crop it or use a coarser resolution"
    )


def _read_pixels(image_path: Path, yaml_path: Path, image_name: Any) -> tuple[np.ndarray, np.ndarray | None]:
    """``(uint8[H, W] grey pixels, alpha or None)``: the header is checked before anything is decoded."""
    from PIL import Image

    if not image_path.is_file():
        raise UserError(one_line(f"{yaml_path}: image {short(image_name)} not found (looked for {image_path})"))
    try:
        size = _image_size(image_path)
    except OSError as error:
        raise UserError(one_line(f"{image_path}: cannot read the image: {error.strerror or error}")) from None
    if size is not None and size[0] * size[1] > MAX_CELLS:
        raise _too_large(image_path, *size)
    try:
        with warnings.catch_warnings():  # the size is checked above (or right below); Pillow need not warn
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(image_path) as image:
                if image.width * image.height > MAX_CELLS:
                    raise _too_large(image_path, image.width, image.height)
                alpha = np.asarray(image.getchannel("A")) if image.mode in ("LA", "RGBA", "PA") else None
                pixels = np.asarray(image.convert("L"), dtype=np.uint8)
    except UserError:
        raise
    except Image.DecompressionBombError:
        raise UserError(f"{image_path}: the image is larger than a map may be ({MAX_CELLS:,} cells)") from None
    except MemoryError:
        raise UserError(f"{image_path}: not enough memory to decode the image") from None
    except Exception as error:  # Pillow raises many kinds (OSError, SyntaxError, ValueError, EOFError...) on bad files
        raise UserError(one_line(f"{image_path}: not a readable image ({error})")) from None
    if pixels.ndim != 2 or pixels.size == 0:
        raise UserError(f"{image_path}: empty image")
    return pixels, alpha


def read_map(path: str | Path) -> OccupancyGrid:
    """Read a map_server YAML and its image; every problem is a ``UserError`` naming the file."""
    path = Path(path)
    data = load_yaml(path, "map")
    if not isinstance(data, dict):
        raise UserError(f"{path}: a map_server YAML must be a mapping with image, resolution, origin")
    missing = [k for k in ("image", "resolution") if k not in data]
    if missing:
        raise UserError(f"{path}: missing key(s) {', '.join(missing)} (map_server needs image and resolution)")
    src = str(path)
    resolution = number(data["resolution"], "resolution", src, positive=True)
    if resolution < MIN_RESOLUTION:
        raise UserError(
            f"{path}: resolution must be a positive number of metres per pixel of at least "
            f"{MIN_RESOLUTION:g}, got {short(data['resolution'])}"
        )
    origin = data.get("origin", [0.0, 0.0, 0.0])
    if not isinstance(origin, (list, tuple)) or len(origin) != 3:
        raise UserError(one_line(f"{path}: origin must be [x, y, yaw], got {short(origin)}"))
    origin = (
        number(origin[0], "origin x", src),
        number(origin[1], "origin y", src),
        number(origin[2], "origin yaw", src, -1e3, 1e3),
    )
    if origin[2] != 0.0:
        raise UserError(f"{path}: origin yaw {origin[2]:g} is not supported (only unrotated maps, yaw 0)")
    negate = data.get("negate", 0)
    if isinstance(negate, bool) or negate not in (0, 1):
        raise UserError(one_line(f"{path}: negate must be 0 or 1, got {short(negate)}"))
    occupied_thresh = number(data.get("occupied_thresh", 0.65), "occupied_thresh", src, 0.0, 1.0)
    free_thresh = number(data.get("free_thresh", 0.196), "free_thresh", src, 0.0, 1.0)
    mode = data.get("mode", "trinary")
    if mode not in _MODES:
        raise UserError(one_line(f"{path}: mode must be one of {', '.join(_MODES)}, got {short(mode)}"))
    if not free_thresh < occupied_thresh:
        raise UserError(f"{path}: need 0 <= free_thresh < occupied_thresh <= 1, got {free_thresh}, {occupied_thresh}")
    image = data["image"]
    if not isinstance(image, str) or not image.strip():
        raise UserError(one_line(f"{path}: image must be the image file's name, got {short(image)}"))
    image_path = Path(image)
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    pixels, alpha = _read_pixels(image_path, path, image)
    h, w = pixels.shape
    if max(w, h) * resolution > MAX_EXTENT_M:
        raise UserError(
            f"{path}: resolution {resolution:g} m makes the {w} x {h} map {w * resolution:g} x "
            f"{h * resolution:g} m, more than {MAX_EXTENT_M / 1000:g} km a side"
        )
    # One lookup table over the 256 grey levels: the same cells as thresholding every pixel in float64.
    v = np.arange(256, dtype=np.float64)
    if mode == "raw":
        table = np.clip(v, -1, 100).astype(np.int8)
    else:
        p = v / 255.0 if negate else (255.0 - v) / 255.0
        table = np.full(256, UNKNOWN, dtype=np.int8)
        table[p > occupied_thresh] = OCCUPIED
        table[p < free_thresh] = FREE
        if mode == "scale":
            mid = (p >= free_thresh) & (p <= occupied_thresh)
            table[mid] = np.round(99 * (p[mid] - free_thresh) / (occupied_thresh - free_thresh)).astype(np.int8)
    values = table[pixels]
    if alpha is not None and mode != "raw":
        values[alpha < 255] = UNKNOWN
    return OccupancyGrid(np.flipud(values).copy(), resolution, origin, source=src)


def write_map(grid: OccupancyGrid, yaml_path: str | Path) -> Path:
    """Write ``grid`` as map_saver does (trinary PGM + YAML); returns the YAML path."""
    from PIL import Image

    yaml_path = Path(yaml_path)
    yaml_path.parent.mkdir(parents=True, exist_ok=True)
    image_path = yaml_path.with_suffix(".pgm")
    pixels = np.full(grid.values.shape, 205, dtype=np.uint8)
    pixels[grid.values >= 65] = 0
    pixels[(grid.values >= 0) & (grid.values <= 19)] = 254
    Image.fromarray(np.flipud(pixels)).save(image_path)
    meta = {
        "image": image_path.name,
        "mode": "trinary",
        "resolution": float(grid.resolution),
        "origin": [float(v) for v in grid.origin],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    yaml_path.write_text(yaml.safe_dump(meta, sort_keys=False))
    return yaml_path


# The cell centres (2 float64), the meshgrid's two int64 index arrays, the clearances and the int8 values.
RASTER_BYTES_PER_CELL = 2 * 8 + 2 * 8 + 8 + 1


def rasterize(arena, resolution: float) -> OccupancyGrid:
    """An occupancy grid of an arena: a cell is occupied where a wall or cylinder passes through it."""
    from framework.world.geometry import StaticGeometry

    x0, y0, x1, y1 = arena.bounds
    w, h = int(math.ceil((x1 - x0) / resolution)), int(math.ceil((y1 - y0) / resolution))
    need, have = w * h * RASTER_BYTES_PER_CELL, available_memory()
    if need > have / 2:  # refused before numpy's MemoryError (or the OOM killer)
        raise UserError(
            f"{arena.source}: its {x1 - x0:g} x {y1 - y0:g} m at {resolution:g} m cells is a {w} x {h} "
            f"grid, about {need / 2**30:.1f} GiB to rasterise, more than half the {have / 2**30:.1f} GiB "
            "available; give a smaller arena (world.arena.size) or a coarser resolution"
        )
    cols, rows = np.meshgrid(np.arange(w), np.arange(h))
    centres = np.stack([x0 + (cols + 0.5) * resolution, y0 + (rows + 0.5) * resolution], axis=-1).reshape(-1, 2)
    near = StaticGeometry(arena).clearance(centres) < resolution * math.sqrt(0.5)
    values = np.where(near.reshape(h, w), OCCUPIED, FREE).astype(np.int8)
    return OccupancyGrid(values, resolution, (x0, y0, 0.0), source=f"{arena.source} (rasterised)")
