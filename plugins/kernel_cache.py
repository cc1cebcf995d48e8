"""Numba's on-disk cache, dropped when the kernels' sources change.

Numba keys a cached function on its own file's modification time and size only. A kernel that calls
a helper from another module compiles the helper into its own machine code (``mlp_forward`` inlines
``networks.sigmoid_of``), so an edit of the helper's module left the old code running from the cache,
silently: a changed sigmoid measured as the old one until the cache was cleared by hand.

``refresh`` (run when ``plugins`` is imported, before any kernel compiles) keeps one stamp of every
source file under ``plugins/`` that uses numba (path, modification time, size). When the stamp differs
from the one written last, every cache file numba wrote for this tree is removed, and the kernels
compile again on first use. Editing a module without kernels costs nothing.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parent
STAMP = ROOT / "__pycache__" / "numba-sources.sha256"
CACHE_SUFFIXES = (".nbi", ".nbc")


def sources_stamp(root: Path = ROOT) -> str:
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        try:
            if "numba" not in path.read_text(errors="replace"):
                continue
            status = path.stat()
        except OSError:
            continue
        digest.update(f"{path.relative_to(root)}:{status.st_mtime_ns}:{status.st_size}\n".encode())
    return digest.hexdigest()


def cache_folders(root: Path = ROOT) -> list[Path]:
    """Where numba keeps this tree's caches: each package's ``__pycache__`` (the tree itself, searched
    through), and with ``NUMBA_CACHE_DIR`` set, that folder's subfolder for each of the tree's folders
    and for the generated blocks' (``<folder name>_<sha1 of its path>``, numba's
    ``_UserProvidedCacheLocator``), leaving other projects' caches there alone."""
    folders = [root]
    cache = os.environ.get("NUMBA_CACHE_DIR")
    if cache:
        sources = [folder for folder in root.rglob("*") if folder.is_dir() and "__pycache__" not in folder.parts]
        for folder in [root, *sources, Path(cache) / "embodied-blocks"]:
            path = os.path.abspath(folder)
            folders.append(Path(cache) / f"{os.path.basename(path)}_{hashlib.sha1(path.encode()).hexdigest()}")
    return [folder for folder in folders if folder.is_dir()]


def refresh(root: Path = ROOT, stamp_file: Path = STAMP) -> bool:
    """Remove numba's cache files when the kernels' sources changed since the last call; whether it did.
    The stamp is written first: where it cannot be (a read-only install), nothing is removed, so a
    writable ``NUMBA_CACHE_DIR`` is not emptied at every start."""
    stamp = sources_stamp(root)
    try:
        if stamp_file.read_text() == stamp:
            return False
    except OSError:
        pass
    try:
        stamp_file.parent.mkdir(exist_ok=True)
        partial = stamp_file.with_suffix(f".{os.getpid()}.tmp")
        partial.write_text(stamp)
        partial.replace(stamp_file)
    except OSError:
        return False
    for folder in cache_folders(root):
        for suffix in CACHE_SUFFIXES:
            for path in folder.rglob(f"*{suffix}"):
                try:
                    path.unlink()
                except OSError:
                    pass
    return True
