"""Routing instances as files and as generated (thesis 3.3): the JSON loader and the instance generator.

An instance file is JSON::

    {"name": str, "arena": [w, h], "start": [x, y], "wastes": [[x, y], ...],
     "collectors": [[x, y], ...], "cap": int, "distances": [[...], ...]  # optional}

Loading validates every number before anything is sized by it: a file above ``MAX_FILE_BYTES``
(20 MB) is refused unread; counts above ``MAX_WASTES`` / ``MAX_COLLECTORS`` before their points are
converted; coordinates must be numbers (not strings or booleans) with ``|x| <= MAX_COORDINATE``
(1e6 m) and a given matrix finite entries in ``[0, MAX_DISTANCE]``, so that no route length can
overflow; ``cap`` an integer in ``[1, MAX_CAP]``. Every refusal is a one-line ``UserError`` naming
the file. The instance itself (``RoutingInstance``) is the contract, in ``framework.routing``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from framework.errors import UserError
from framework.routing import RoutingInstance

#: Largest instance file read (bytes): a bigger one is refused before it is parsed.
MAX_FILE_BYTES = 20 * 1024 * 1024
#: Largest coordinate magnitude (m): distances stay far below float64 overflow, route sums too.
MAX_COORDINATE = 1e6
#: Largest entry of a given distance matrix (m).
MAX_DISTANCE = 1e9
#: Most wastes and collectors an instance may have: the distance matrix is float64 [1+K+L, 1+K+L].
MAX_WASTES = 2000
MAX_COLLECTORS = 500
#: Largest useful capacity is K; a cap beyond this is refused as absurd rather than clipped.
MAX_CAP = 10**6


def _show(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters: messages stay one short line whatever the input."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _is_number(value: Any) -> bool:
    """A JSON number: int or float, not bool (``True`` is an int in Python) and not a string."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def _coordinate(value: Any, what: str, source: str) -> float:
    if not _is_number(value):
        raise UserError(f"{source}: {what} must be a number, got {type(value).__name__} {_show(value)}")
    try:
        x = float(value)
    except OverflowError:  # a JSON integer with hundreds of digits
        x = math.inf
    if not math.isfinite(x):
        raise UserError(f"{source}: {what} has a non-finite coordinate {_show(value)}")
    if abs(x) > MAX_COORDINATE:
        raise UserError(f"{source}: {what} = {x:.3g} is outside the sane range |x| <= {MAX_COORDINATE:g} m")
    return x


def _point(value: Any, what: str, source: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:  # "12" would otherwise unpack into (1, 2)
        raise UserError(f"{source}: {what} must be a pair of numbers [x, y], got {_show(value)}")
    return (_coordinate(value[0], f"{what}[0]", source), _coordinate(value[1], f"{what}[1]", source))


def _points(value: Any, what: str, source: str, limit: int) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, (list, tuple)):
        raise UserError(f"{source}: '{what}' must be a list of [x, y] points, got {_show(value)}")
    if len(value) > limit:  # before anything is allocated for them
        raise UserError(f"{source}: {len(value)} {what}, more than the {limit} an instance may have")
    return tuple(_point(p, f"{what}[{i}]", source) for i, p in enumerate(value))


def _count(value: Any, what: str, source: str, low: int, high: int) -> int:
    """An integer in ``[low, high]`` (an integral float such as ``3.0`` counts; a bool does not)."""
    if (
        not _is_number(value)
        or (isinstance(value, (float, np.floating)) and not math.isfinite(value))
        or int(value) != value
    ):
        raise UserError(f"{source}: '{what}' must be an integer, got {_show(value)}")
    if not low <= value <= high:
        raise UserError(
            f"{source}: '{what}' must be at least {low}"
            f"{' (the robot carries at least one waste)' if what == 'cap' else ''} and at most "
            f"{high}, got {_show(value)}"
        )
    return int(value)


def _distances(value: Any, n: int, counts: str, source: str) -> np.ndarray:
    """A given ``n x n`` matrix: every entry a finite number in ``[0, MAX_DISTANCE]``."""
    shape_hint = f"expected {n}x{n} ({counts} in that order)"
    if not isinstance(value, (list, tuple)):
        raise UserError(f"{source}: 'distances' must be a {n}x{n} matrix of numbers, got {_show(value)}")
    rows = [len(r) if isinstance(r, (list, tuple)) else None for r in value]
    if len(value) != n or any(r != n for r in rows):
        bad = next((r for r in rows if r != n), None) if len(value) == n else None
        found = f"{len(value)}x{bad if bad is not None else (rows[0] if rows and rows[0] is not None else '?')}"
        raise UserError(f"{source}: 'distances' has shape {found}, {shape_hint}")
    for i, row in enumerate(value):
        for j, entry in enumerate(row):
            if not _is_number(entry):
                raise UserError(
                    f"{source}: 'distances'[{i}][{j}] must be a number, got {type(entry).__name__} {_show(entry)}"
                )
    try:
        distance = np.array(value, dtype=np.float64)
    except OverflowError:
        raise UserError(f"{source}: 'distances' has an entry too large for a float") from None
    if not np.isfinite(distance).all():
        raise UserError(f"{source}: 'distances' has NaN or infinite entries")
    if (distance < 0).any():
        i, j = np.argwhere(distance < 0)[0]
        raise UserError(f"{source}: 'distances' has a negative entry {distance[i, j]:.6g} at [{i}][{j}]")
    if (distance > MAX_DISTANCE).any():
        i, j = np.argwhere(distance > MAX_DISTANCE)[0]
        raise UserError(
            f"{source}: 'distances' has an entry {distance[i, j]:.3g} at [{i}][{j}], above the sane "
            f"bound {MAX_DISTANCE:g} m"
        )
    return distance


def euclidean_distances(points: np.ndarray) -> np.ndarray:
    diff = points[:, None, :] - points[None, :, :]
    return np.sqrt((diff**2).sum(-1))


def instance_from_dict(d: Mapping[str, Any], source: str = "<dict>") -> RoutingInstance:
    """Validate and build an instance; ``UserError`` naming ``source`` and the key on any problem.

    Coordinates are numbers (not strings or booleans) with ``|x| <= MAX_COORDINATE``; a given
    ``distances`` matrix has finite entries in ``[0, MAX_DISTANCE]``; ``cap`` is an integer in
    ``[1, MAX_CAP]``; at most ``MAX_WASTES`` wastes and ``MAX_COLLECTORS`` collectors, checked before
    anything is allocated for them. So no route length can overflow.
    """
    if not isinstance(d, Mapping):
        raise UserError(f"{source}: an instance must be a JSON object, got {type(d).__name__}")
    for key in ("start", "wastes", "collectors", "cap"):
        if key not in d:
            raise UserError(
                f"{source}: missing key '{key}' (an instance has name, arena, start, wastes, collectors, cap)"
            )
    name = d.get("name", Path(source).stem)
    if not isinstance(name, str) or len(name) > 200 or not name.isprintable():
        raise UserError(f"{source}: 'name' must be a printable string of at most 200 characters, got {_show(name)}")
    for key, limit in (("wastes", MAX_WASTES), ("collectors", MAX_COLLECTORS)):
        if isinstance(d[key], (list, tuple)) and len(d[key]) > limit:  # before anything is converted
            raise UserError(f"{source}: {len(d[key])} {key}, more than the {limit} an instance may have")
    cap = _count(d["cap"], "cap", source, 1, MAX_CAP)
    start = _point(d["start"], "start", source)
    wastes = _points(d["wastes"], "wastes", source, MAX_WASTES)
    collectors = _points(d["collectors"], "collectors", source, MAX_COLLECTORS)
    if not wastes:
        raise UserError(f"{source}: no wastes: an instance needs at least one waste to collect")
    if not collectors:
        raise UserError(f"{source}: no collectors: the robot must empty and end at a collector")
    arena = d.get("arena")
    if arena is None:
        pts = np.array([start, *wastes, *collectors])
        arena = tuple(float(v) for v in pts.max(0))
    else:
        arena = _point(arena, "arena", source)
    n = 1 + len(wastes) + len(collectors)
    if d.get("distances") is not None:
        distance = _distances(d["distances"], n, f"start, {len(wastes)} wastes, {len(collectors)} collectors", source)
        geodesic = True
    else:
        distance = euclidean_distances(np.array([start, *wastes, *collectors], dtype=np.float64))
        geodesic = False
    distance.setflags(write=False)
    return RoutingInstance(
        name=name,
        arena=arena,
        start=start,
        wastes=wastes,
        collectors=collectors,
        cap=cap,
        distance=distance,
        geodesic=geodesic,
    )


def load_instance(path: str | Path) -> RoutingInstance:
    """Read an instance file; ``UserError`` naming the file on any problem (one line, no traceback)."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if not path.is_file():
            raise UserError(f"instance file '{path}' is not a file")
        if size > MAX_FILE_BYTES:
            raise UserError(
                f"instance file '{path}' is {size / 2**20:.1f} MB, more than the "
                f"{MAX_FILE_BYTES / 2**20:.0f} MB an instance may have"
            )
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UserError(f"instance file '{path}' does not exist") from None
    except UnicodeDecodeError as error:
        raise UserError(f"instance file '{path}' is not UTF-8 text ({error.reason} at byte {error.start})") from None
    except OSError as error:
        raise UserError(f"instance file '{path}': {error.strerror or error}") from None
    except json.JSONDecodeError as error:
        raise UserError(f"instance file '{path}' is not valid JSON: {error}") from None
    except RecursionError:
        raise UserError(f"instance file '{path}' is nested too deeply to be an instance") from None
    except ValueError as error:  # e.g. an integer literal with more digits than Python converts
        raise UserError(f"instance file '{path}' is not valid JSON: {str(error).splitlines()[0]}") from None
    return instance_from_dict(data, source=str(path))


def instance_to_dict(instance: RoutingInstance) -> dict[str, Any]:
    out = {
        "name": instance.name,
        "arena": list(instance.arena),
        "start": list(instance.start),
        "wastes": [list(p) for p in instance.wastes],
        "collectors": [list(p) for p in instance.collectors],
        "cap": instance.cap,
    }
    if instance.geodesic:
        out["distances"] = instance.distance.tolist()
    return out


def generate_instance(
    n_wastes: int, n_collectors: int, cap: int, seed: int, size: float = 10.0, name: str | None = None
) -> RoutingInstance:
    """Section 3.3: start and wastes uniform in a ``size`` square, collectors uniform along its boundary."""
    if isinstance(n_wastes, int) and isinstance(n_collectors, int) and (n_wastes < 0 or n_collectors < 0):
        raise UserError(f"cannot generate {n_wastes} wastes and {n_collectors} collectors: counts cannot be negative")
    source = "generated instance"
    n_wastes = _count(n_wastes, "n_wastes", source, 0, MAX_WASTES)  # before anything is allocated
    n_collectors = _count(n_collectors, "n_collectors", source, 0, MAX_COLLECTORS)
    rng = np.random.default_rng(seed)
    start = rng.uniform(0, size, 2)
    wastes = rng.uniform(0, size, (n_wastes, 2))
    s = rng.uniform(0, 4 * size, n_collectors)  # arc length along the perimeter
    side, t = np.floor(s / size), s % size
    collectors = np.stack(
        [
            np.select([side == 0, side == 1, side == 2], [t, size, size - t], 0.0),
            np.select([side == 0, side == 1, side == 2], [0.0, t, size], size - t),
        ],
        axis=1,
    )
    return instance_from_dict(
        {
            "name": name or f"w{n_wastes}_c{n_collectors}_cap{cap}_s{seed}",
            "arena": [size, size],
            "start": start.tolist(),
            "wastes": wastes.tolist(),
            "collectors": collectors.tolist(),
            "cap": cap,
        }
    )
