"""Controller parameters read from a file: what the ``simulate`` and ``evolve`` runners and the
``avoid_obstacles`` layer load (``.npy`` or ``.json`` of ``[n_params]`` or ``[rows, n_params]``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from framework.errors import UserError


def load_params(path: str, n_params: int, where: str = "runner.params", rows: str = "rows") -> np.ndarray:
    """``float[rows, n_params]`` from a ``.npy`` or ``.json`` file of ``[n_params]`` or ``[rows, n_params]``;
    a file that does not fit is a one-line ``UserError`` naming it."""
    file = Path(path).expanduser()
    if not file.is_file():
        raise UserError(f"{where}: no file {file}")
    try:
        if file.suffix == ".npy":
            values = np.load(file, allow_pickle=False)
        elif file.suffix == ".json":
            values = json.loads(file.read_text())
        else:
            raise UserError(f"{where}: {file} must be a .npy or .json file")
        values = np.asarray(values, dtype=np.float64)
    except UserError:
        raise
    except (OSError, ValueError, TypeError) as error:
        raise UserError(f"{where}: cannot read parameters from {file}: {str(error).splitlines()[0]}") from None
    if values.ndim == 1:
        values = values[None, :]
    if values.ndim != 2 or values.shape[1] != n_params:
        raise UserError(
            f"{where}: {file} holds parameters of shape {list(values.shape)}; the controller takes "
            f"{n_params} per policy ([{n_params}] or [{rows}, {n_params}])"
        )
    if not np.isfinite(values).all():
        raise UserError(f"{where}: {file} holds NaN or infinite parameters")
    return values
