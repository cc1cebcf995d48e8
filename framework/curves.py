"""The learning curves a run folder holds, as plain series: what the tracker logs as metric histories.

Read from what the runners already write: ``evolve``'s checkpoints (``checkpoints/[<variant>/]run<r>.npz``,
whose learner state keeps a ``history`` entry per generation: best, mean, min and best-ever fitness) and
``q_learning``'s ``episodes.npz`` (``lengths`` and ``returns`` ``[runs, episodes]``: the mean over the runs
per episode).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from framework.checkpoints import read_checkpoint

GENERATION_STATS = ("best", "mean", "min", "best_ever")
EPISODE_ARRAYS = {"lengths": "episode_length", "returns": "episode_return"}


@dataclass
class Curve:
    """One series: ``values[i]`` at generation or episode ``steps[i]``."""

    name: str  # e.g. "fitness_best.run0", "mlp5.fitness_mean.run3", "episode_length.mean"
    steps: list[int]
    values: list[float]


def generation_histories(folder: str | Path) -> dict[str, list[tuple[str, list[dict]]]]:
    """``evolve``'s per-generation history of every run, by variant ("" where it has none): ``[(run, history)]``."""
    checkpoints = Path(folder) / "checkpoints"
    histories: dict[str, list[tuple[str, list[dict]]]] = {}
    for path in sorted(checkpoints.rglob("run*.npz")) if checkpoints.is_dir() else []:
        state = read_checkpoint(path)
        history = state.get("history") if isinstance(state, dict) else None
        if history:
            variant = path.parent.relative_to(checkpoints).as_posix()
            histories.setdefault("" if variant == "." else variant, []).append((path.stem, history))
    return histories


def learning_curves(folder: str | Path) -> list[Curve]:
    folder = Path(folder)
    curves = []
    for variant, runs in generation_histories(folder).items():
        prefix = variant.replace("/", ".") + "." if variant else ""
        for run, history in runs:
            steps = [int(entry["generation"]) for entry in history]
            for stat in GENERATION_STATS:
                if all(stat in entry for entry in history):
                    values = [float(entry[stat]) for entry in history]
                    curves.append(Curve(f"{prefix}fitness_{stat}.{run}", steps, values))
    episodes = folder / "episodes.npz"
    if episodes.is_file():
        with np.load(episodes, allow_pickle=False) as archive:
            for key, name in EPISODE_ARRAYS.items():
                if key in archive.files and archive[key].ndim == 2:
                    mean = archive[key].mean(axis=0)
                    curves.append(Curve(f"{name}.mean", list(range(len(mean))), mean.tolist()))
    return curves
