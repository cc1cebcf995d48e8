"""Result files: written atomically (a crash never leaves half a file), and aggregated across sweeps."""

from __future__ import annotations

import contextlib
import errno
import io
import json
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from framework import locks
from framework.errors import ComponentError, UserError

SAVED_CONFIG = "resume-config.yaml"  # in a run's .hydra folder: its config as it first ran

_UMASK = os.umask(0)
os.umask(_UMASK)


class OutputError(UserError):
    """Results cannot be written (a read-only or full file system, an immutable file, a run folder deleted
    during the run): one line that says what was written and what ``status.json`` holds."""


# What a file system says when it cannot take a result (rather than a path a runner got wrong).
_FILESYSTEM_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EFBIG, errno.EPERM, errno.EACCES, errno.EIO}


def is_filesystem_error(error: BaseException) -> bool:
    return isinstance(error, OSError) and error.errno in _FILESYSTEM_ERRNOS


def describe_os_error(error: OSError, where: str | os.PathLike | None = None) -> str:
    """``cannot write PATH: No space left on device``: the file the error names (a rename's target), else
    ``where``."""
    path = error.filename2 or error.filename or where
    return f"cannot write{f' {path}' if path else ''}: {error.strerror or error}"


class NonFiniteError(ComponentError, ValueError):
    """A result would hold NaN or Infinity, which is not JSON: the component that produced it has a bug
    (or must say explicitly what the number means, e.g. None for "unreachable")."""


def _jsonable(value: Any, where: str) -> Any:
    """``value`` as plain JSON data, or ``NonFiniteError`` naming the first NaN/Infinity's key path."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    elif isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        if not math.isfinite(value):
            raise NonFiniteError(f"{where} is {value}: result files hold only finite numbers")
        return value
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, dict):
        return {str(k): _jsonable(v, f"{where}.{k}") for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v, f"{where}[{i}]") for i, v in enumerate(value)]
    raise TypeError(f"{where}: cannot write {type(value).__name__} to JSON")


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write to a temporary file beside ``path`` and rename it into place."""
    path = Path(path)
    locks.check_writable(path)  # a held run folder that was deleted is not silently recreated
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes files private; results are ordinary files
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def overwrite_in_place(path: str | os.PathLike, data: bytes) -> Path:
    """Rewrite the existing file ``path`` in its own blocks (no temporary file): the last resort when the
    file system is full and a small file (a status) must still say the truth. Not atomic."""
    fd = os.open(path, os.O_WRONLY)
    try:
        os.ftruncate(fd, 0)
        if os.pwrite(fd, data, 0) != len(data):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        os.fsync(fd)
    finally:
        os.close(fd)
    return Path(path)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write_bytes(path, text.encode())


def atomic_write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Strict JSON (no NaN, no Infinity: ``NonFiniteError`` names the key), written atomically."""
    data = _jsonable(obj, Path(path).name)
    return atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n")


FIGURE_TEXT = "embodied:figure"  # the PNG text chunk that holds ``figure_text``


def save_figure(fig, path: str | os.PathLike, **savefig_kwargs) -> Path:
    """Save a matplotlib figure atomically (format from the suffix) and close it; a PNG keeps what the
    figure says in words (``figure_text``) in a text chunk, read back by ``read_figure_text``."""
    import matplotlib.pyplot as plt

    path = Path(path)
    form = path.suffix.lstrip(".").lower() or "png"
    options = {"dpi": 120, "bbox_inches": "tight", **savefig_kwargs}
    if form == "png":
        words = json.dumps(figure_text(fig), ensure_ascii=True, sort_keys=True)  # PNG text is latin-1
        options["metadata"] = {FIGURE_TEXT: words, **options.get("metadata", {})}
    buffer = io.BytesIO()
    fig.savefig(buffer, format=form, **options)
    plt.close(fig)
    return atomic_write_bytes(path, buffer.getvalue())


def figure_text(fig) -> dict[str, Any]:
    """A matplotlib figure in words: its title (``suptitle``) and legend, and per axes its titles, axis
    labels and legend entries; a colourbar is an axes with ``colorbar: true`` and its label."""
    axes = []
    for ax in fig.axes:
        titles = [ax.get_title(loc) for loc in ("left", "center", "right")]
        legend = ax.get_legend()
        axes.append(
            {
                "title": " ".join(t for t in titles if t),
                "xlabel": ax.get_xlabel(),
                "ylabel": ax.get_ylabel(),
                "legend": [t.get_text() for t in legend.get_texts()] if legend else [],
                "colorbar": ax.get_label() == "<colorbar>",  # matplotlib's label for a colourbar's axes
            }
        )
    legends = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    return {"title": fig.get_suptitle(), "legend": legends, "axes": axes}


def read_figure_text(path: str | os.PathLike) -> dict[str, Any] | None:
    """``figure_text`` of a PNG that ``save_figure`` wrote; None for any other picture, or one that cannot
    be read (truncated, not an image)."""
    from PIL import Image

    try:
        with Image.open(path) as image:
            words = getattr(image, "text", {}).get(FIGURE_TEXT)
        return json.loads(words) if words else None
    except (OSError, ValueError):  # PIL's UnidentifiedImageError is an OSError; bad JSON a ValueError
        return None


def read_json(path: str | os.PathLike, default: Any = None) -> Any:
    """The file's JSON, ``default`` when it does not exist; ``UserError`` naming it when it is corrupt."""
    path = Path(path)
    if not path.exists():
        return default
    try:
        return json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError) as error:
        raise UserError(f"{path}: not valid JSON ({error})") from None


def claim_folder(path: str | os.PathLike) -> Path:
    """Create ``path`` and return it, or ``path-2``, ``path-3``, ... when it exists: ``mkdir`` is atomic,
    so two runs started in the same second never share a folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    for n in range(1, 10_000):
        candidate = path if n == 1 else path.with_name(f"{path.name}-{n}")
        try:
            candidate.mkdir()
        except FileExistsError:
            continue
        return candidate
    raise UserError(f"{path}: could not claim a free folder name")


class ResultFolder:
    """Atomic writers relative to one folder (``self.dir``): a run's or a sweep's."""

    dir: Path

    def path(self, relpath: str) -> Path:
        return Path(self.dir) / relpath

    def write_json(self, relpath: str, obj: Any) -> Path:
        return atomic_write_json(self.path(relpath), obj)

    def write_text(self, relpath: str, text: str) -> Path:
        return atomic_write_text(self.path(relpath), text)

    def save_figure(self, fig, relpath: str, **kwargs) -> Path:
        return save_figure(fig, self.path(relpath), **kwargs)

    def write_npy(self, relpath: str, array: np.ndarray) -> Path:
        """``array`` as a ``.npy`` file (no pickles), written atomically."""
        buffer = io.BytesIO()
        np.save(buffer, np.asarray(array), allow_pickle=False)
        return atomic_write_bytes(self.path(relpath), buffer.getvalue())


def _reportable(error: BaseException) -> str | None:
    """The one line for an error Hydra met before the run started: a ``UserError`` or a file system
    error anywhere in its chain (an interpolation such as ``unique_dir`` wraps it); None for others."""
    seen = set()
    while error is not None and id(error) not in seen:
        seen.add(id(error))
        if isinstance(error, UserError):
            return str(error)
        if is_filesystem_error(error):
            return f"the run's folder: {describe_os_error(error)}"
        error = error.__cause__ or error.__context__
    return None


def _hydra_output_dir(error: BaseException) -> str:
    """The folder Hydra's ``run_job`` was preparing when ``error`` rose (from its frame)."""
    tb = error.__traceback__
    while tb is not None:
        if tb.tb_frame.f_code.co_name == "run_job" and "output_dir" in tb.tb_frame.f_locals:
            return os.path.abspath(str(tb.tb_frame.f_locals["output_dir"]))
        tb = tb.tb_next
    return "its folder"


@contextlib.contextmanager
def hydra_errors_in_one_line():
    """Within it, an output folder Hydra cannot create or write (read-only, full) before the run starts,
    or a ``UserError`` from a resolver, is one line ``error: ...`` and Hydra's exit 1 (the CLI's 2),
    instead of a traceback (or "An error occurred during Hydra's exception formatting").
    HYDRA_FULL_ERROR=1 still shows the traceback."""
    from framework.hydra_private import wrapped_run_and_report

    def one_line(func):
        def guarded():
            try:
                return func()
            except Exception as error:
                line = _reportable(error)
                if line is None or os.environ.get("HYDRA_FULL_ERROR") == "1":
                    raise
                if " cannot write:" in line:  # the error names no file: name the folder
                    line = line.replace(" cannot write:", f" cannot write {_hydra_output_dir(error)}:")
                print(f"error: {line}", file=sys.stderr)
                sys.exit(1)  # not an Exception: Hydra adds no "Set the environment variable ..." line

        return guarded

    with wrapped_run_and_report(one_line):
        yield


FIGURE_SUFFIXES = (".png", ".gif", ".svg")


AGREEMENT = "Agreement:"  # starts a table.md's sentence on agreement with the thesis


def agreement_sentence(table_md: str) -> str | None:
    """A ``table.md``'s sentence on agreement with the thesis: its paragraph that starts with
    ``AGREEMENT`` (``Runner``'s docstring); None when it has none."""
    paragraphs = [" ".join(p.split()) for p in table_md.split("\n\n")]
    return next((p for p in paragraphs if p.startswith(AGREEMENT)), None)


def produced(folder: str | os.PathLike) -> list[str]:
    """What a run or sweep folder holds for a person to read, in lines for the end of the run: its
    ``table.md`` with the sentence on agreement, its other reports (``*.md``) and its figures (in the
    folder itself or under ``figures/``; a sweep's jobs are not listed)."""
    folder = Path(folder)
    lines = []
    table = folder / "table.md"
    if table.is_file():
        lines.append(f"table: {table}")
        sentence = agreement_sentence(table.read_text())
        if sentence:
            lines.append(f"  {sentence}")
    reports = sorted(p for p in folder.glob("*.md") if p.name not in ("table.md", "summary.md"))
    lines += [f"report: {p}" for p in reports]
    figures = [p for p in folder.iterdir() if p.suffix in FIGURE_SUFFIXES] if folder.is_dir() else []
    figures += list((folder / "figures").rglob("*"))
    figures = sorted(p for p in figures if p.is_file() and p.suffix in FIGURE_SUFFIXES)
    return lines + [f"figure: {p}" for p in figures]
