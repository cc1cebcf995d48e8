"""Progress bars on a terminal, silence elsewhere (CI logs, sweeps run by joblib)."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable

from tqdm.auto import tqdm


def interactive() -> bool:
    return sys.stderr.isatty() and not os.environ.get("EMBODIED_NO_PROGRESS")


def progress(iterable: Iterable | None = None, total: int | None = None, desc: str | None = None, **kwargs):
    """A tqdm bar on stderr when it is a terminal; a plain pass-through iterator otherwise."""
    return tqdm(iterable, total=total, desc=desc, disable=not interactive(), leave=False, dynamic_ncols=True, **kwargs)
