"""Checkpoint files: a learner's state as data that cannot run code, bound to the run it belongs to.

A checkpoint is a ``.npz`` archive read with ``allow_pickle=False``: the member ``header`` (UTF-8 JSON
as ``uint8``), the members ``a0``, ``a1``, ... (the state's arrays, numeric or boolean dtypes only) and
``sha256`` (the hex digest, as ``uint8``, of the header and of every array's dtype, shape and bytes).
The header holds ``format``, ``version``, ``binding`` (what the checkpoint belongs to: for ``evolve``
the config hash, seed, variant, run index, learner plugin, population and parameter count) and
``state``, the state as JSON in which arrays, numpy scalars, tuples, non-finite floats and dicts with a
key starting with ``$`` are tagged (``{"$array": i}``, ``{"$scalar": i}``, ``{"$tuple": [...]}``,
``{"$float": "inf"}``, ``{"$dict": {...}}``).

A state may hold ``None``, ``bool``, ``int`` (any size: a bit generator's state), ``float``, ``str``,
numpy arrays and scalars, and lists, tuples and dicts with ``str`` keys of those; anything else is a
``TypeError`` naming its key path when written. Reading refuses, with one ``CheckpointError`` line
naming the file, anything that is not such an archive (a pickle included: it is never unpickled), whose
checksum does not match, or whose binding differs from the expected one in any field.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, ListConfig, OmegaConf

from framework.errors import UserError
from framework.results import atomic_write_bytes

FORMAT, VERSION = "embodied-agents checkpoint", 1
SUFFIX = ".npz"
ARRAY_KINDS = "biufc"  # bool, int, uint, float, complex: what np.load reads without pickles
PICKLE_MAGIC = (b"\x80",)  # protocol 2+ pickles start with PROTO


class CheckpointError(UserError):
    """A checkpoint that cannot be used: unreadable, tampered with, or another run's. One line, naming the file."""


# ------------------------------------------------------------------------------------------- state <-> JSON
def _encode(value: Any, arrays: list[np.ndarray], where: str) -> Any:
    if value is None or type(value) in (bool, str):
        return value
    if type(value) is int:
        return value
    if type(value) is float:
        return value if math.isfinite(value) else {"$float": repr(value)}
    if isinstance(value, (np.ndarray, np.generic)):
        array = np.asarray(value)
        if array.dtype.kind not in ARRAY_KINDS or array.dtype.fields is not None:
            raise TypeError(
                f"checkpoint: {where} is an array of dtype {array.dtype}; only numeric and boolean arrays are stored"
            )
        arrays.append(np.array(array, copy=True))
        return {"$array" if isinstance(value, np.ndarray) else "$scalar": len(arrays) - 1}
    if type(value) is list:
        return [_encode(v, arrays, f"{where}[{i}]") for i, v in enumerate(value)]
    if type(value) is tuple:
        return {"$tuple": [_encode(v, arrays, f"{where}[{i}]") for i, v in enumerate(value)]}
    if type(value) is dict:
        if not all(type(k) is str for k in value):
            raise TypeError(
                f"checkpoint: {where} has a key that is not a str ({next(k for k in value if type(k) is not str)!r})"
            )
        out = {k: _encode(v, arrays, f"{where}.{k}") for k, v in value.items()}
        return {"$dict": out} if any(k.startswith("$") for k in value) else out
    raise TypeError(
        f"checkpoint: {where} is a {type(value).__module__}.{type(value).__qualname__}; a checkpoint "
        "holds None, bool, int, float, str, numpy arrays and scalars, and lists, tuples and str-keyed dicts "
        "of those"
    )


def _decode(node: Any, arrays: list[np.ndarray]) -> Any:
    if node is None or type(node) in (bool, int, float, str):
        return node
    if type(node) is list:
        return [_decode(v, arrays) for v in node]
    if type(node) is not dict:
        raise ValueError(f"unexpected {type(node).__name__} in the state")
    tags = [k for k in node if k.startswith("$")]
    if not tags:
        return {k: _decode(v, arrays) for k, v in node.items()}
    if len(node) != 1:
        raise ValueError(f"malformed tag {sorted(node)}")
    tag, inner = next(iter(node.items()))
    if tag in ("$array", "$scalar"):
        if type(inner) is not int or not 0 <= inner < len(arrays):
            raise ValueError(f"{tag} {inner!r} names no array")
        array = arrays[inner]
        if tag == "$scalar":
            if array.ndim != 0:
                raise ValueError(f"$scalar {inner} has shape {list(array.shape)}")
            return array[()]
        return np.array(array, copy=True)  # order K: a Fortran-ordered array stays one
    if tag == "$float" and inner in ("inf", "-inf", "nan"):
        return float(inner)
    if tag == "$tuple" and type(inner) is list:
        return tuple(_decode(v, arrays) for v in inner)
    if tag == "$dict" and type(inner) is dict:
        return {k: _decode(v, arrays) for k, v in inner.items()}
    raise ValueError(f"unknown tag {tag!r}")


def _digest(header: bytes, arrays: list[np.ndarray]) -> str:
    h = hashlib.sha256(header)
    for array in arrays:
        h.update(json.dumps([array.dtype.str, list(array.shape)]).encode())
        h.update(np.ascontiguousarray(array).tobytes())
    return h.hexdigest()


def dumps(state: Any, binding: dict[str, Any]) -> bytes:
    """The bytes of a checkpoint of ``state`` bound to ``binding`` (a JSON-able dict)."""
    arrays: list[np.ndarray] = []
    tree = _encode(state, arrays, "state")
    header = json.dumps(
        {"format": FORMAT, "version": VERSION, "binding": binding, "state": tree, "arrays": len(arrays)},
        sort_keys=True,
        allow_nan=False,
        separators=(",", ":"),
    ).encode()
    members = {f"a{i}": a for i, a in enumerate(arrays)}
    members["header"] = np.frombuffer(header, np.uint8)
    members["sha256"] = np.frombuffer(_digest(header, arrays).encode(), np.uint8)
    buffer = io.BytesIO()
    np.savez(buffer, allow_pickle=False, **members)
    return buffer.getvalue()


def write_checkpoint(path: str | Path, state: Any, binding: dict[str, Any]) -> Path:
    """``state`` bound to ``binding`` written atomically to ``path`` (a temporary file renamed into place)."""
    return atomic_write_bytes(path, dumps(state, binding))


def loads(data: bytes) -> tuple[dict[str, Any], Any]:
    """``(binding, state)`` of checkpoint bytes; ``ValueError`` (or another exception) for anything else."""
    if data[:1] in PICKLE_MAGIC:
        raise _Pickle()
    with np.load(io.BytesIO(data), allow_pickle=False) as archive:
        names = set(archive.files)
        if not {"header", "sha256"} <= names:
            raise ValueError(f"members {sorted(names)[:6]}, no header")
        header, digest = archive["header"], archive["sha256"]
        if header.dtype != np.uint8 or digest.dtype != np.uint8 or header.ndim != 1:
            raise ValueError("malformed header")
        header_bytes = header.tobytes()
        info = json.loads(header_bytes.decode("utf-8"))
        if not isinstance(info, dict) or info.get("format") != FORMAT:
            raise ValueError("not an embodied-agents checkpoint")
        if info.get("version") != VERSION:
            raise ValueError(f"format version {info.get('version')!r}, this version reads {VERSION}")
        n = info.get("arrays")
        if type(n) is not int or names != {"header", "sha256", *(f"a{i}" for i in range(n))}:
            raise ValueError("its members do not match its header")
        arrays = [archive[f"a{i}"] for i in range(n)]
    if any(a.dtype.kind not in ARRAY_KINDS for a in arrays):
        raise ValueError("an array of a dtype a checkpoint never holds")
    if digest.tobytes().decode("ascii", "replace") != _digest(header_bytes, arrays):
        raise ValueError("checksum mismatch: the file was changed after it was written")
    binding = info.get("binding")
    if not isinstance(binding, dict):
        raise ValueError("no binding")
    return binding, _decode(info.get("state"), arrays)


class _Pickle(Exception):
    pass


def read_checkpoint(path: str | Path, binding: dict[str, Any] | None = None) -> Any:
    """The state in the checkpoint ``path``, or a one-line ``CheckpointError`` naming it: unreadable (a
    pickle, another format, truncated, changed since written) or, when ``binding`` is given, bound to
    anything else (the first field that differs is named)."""
    path = Path(path)
    fix = "delete it to rerun that run from the start"
    try:
        stored, state = loads(path.read_bytes())
    except _Pickle:
        raise CheckpointError(
            f"checkpoint {path} is a pickle (an old format, or not a checkpoint): pickles are never "
            f"loaded, since loading one can run any code; {fix}"
        ) from None
    except Exception as error:  # noqa: BLE001 - whatever is wrong with the bytes, it is the same refusal
        detail = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise CheckpointError(f"corrupt checkpoint {path} ({detail}); {fix}") from None
    for key, expected in sorted((binding or {}).items(), key=lambda item: item[0] == "config"):  # the hash last
        if stored.get(key) != expected:
            what = (
                f"it was written under another config (hash {str(stored.get(key))[:12]}, this run's {str(expected)[:12]})"
                if key == "config"
                else f"its {key} is {stored.get(key)!r}, this run's {expected!r}"
            )
            raise CheckpointError(
                f"checkpoint {path} belongs to another run: {what}; nothing was changed: rerun with "
                f"the config it was written for, choose another hydra.run.dir, or {fix}"
            )
    return state


def check_old_pickle(path: str | Path) -> None:
    """A ``CheckpointError`` when ``path`` (a checkpoint of the pickle format of old versions) exists."""
    path = Path(path)
    if path.exists():
        raise CheckpointError(
            f"checkpoint {path} is a pickle of an older version: pickles are never loaded, since "
            f"loading one can run any code; delete it to rerun that run from the start"
        )


def clean_stale(folder: str | Path) -> list[Path]:
    """Remove the temporary files (``.<name>.<random>.tmp``) an atomic write killed midway left under
    ``folder``; the ones removed. Only while nothing else writes there (the run holds its folder)."""
    folder = Path(folder)
    removed = []
    if folder.is_dir():
        for tmp in sorted(folder.rglob(".*.tmp")):
            if tmp.is_file() and not tmp.is_symlink():
                tmp.unlink(missing_ok=True)
                removed.append(tmp)
    return removed


# Keys that do not change a run's results: a checkpoint written under one value continues under another.
UNBOUND_KEYS = ("hydra", "runner.workers", "runner.ray_address", "runner.figure", "report", "tracker")


def config_hash(cfg: DictConfig | dict) -> str:
    """sha256 (hex) of the resolved config less ``UNBOUND_KEYS``: equal exactly when the runs compute the same."""
    plain: dict[str, Any] = {}
    for key in cfg:
        if key == "hydra":
            continue
        value = cfg[key]
        plain[str(key)] = (
            OmegaConf.to_container(value, resolve=True) if isinstance(value, (DictConfig, ListConfig)) else value
        )
    for dotted in UNBOUND_KEYS:
        *parents, last = dotted.split(".")
        node = plain
        for part in parents:
            node = node.get(part) if isinstance(node, dict) else None
        if isinstance(node, dict):
            node.pop(last, None)
    text = json.dumps(plain, sort_keys=True, default=repr, allow_nan=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


__all__ = [
    "CheckpointError",
    "SUFFIX",
    "check_old_pickle",
    "clean_stale",
    "config_hash",
    "dumps",
    "loads",
    "read_checkpoint",
    "write_checkpoint",
]
