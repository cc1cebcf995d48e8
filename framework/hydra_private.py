"""Every use of Hydra's private modules (``hydra._internal``), in one place, for the versions the project
supports (``hydra-core>=1.3.8,<1.4``, pinned in pyproject.toml; ``tests/core/test_hydra_private.py``
checks each function against the installed Hydra). Hydra offers no public API for these needs, nor
its Optuna sweeper for the search space it parses."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

SUPPORTED = ((1, 3, 8), (1, 4, 0))  # [lowest, highest): Hydra versions these functions were checked on


def split_sweep(overrides: Sequence[Any], max_batch_size: int | None = None) -> list[list[list[str]]]:
    """The basic sweeper's jobs of parsed ``overrides``: batches of jobs, each job its override strings."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    return BasicSweeper.split_arguments(list(overrides), max_batch_size=max_batch_size)


def command_line_parser():
    """Hydra's own ``argparse`` parser of the app's command line (``--cfg``, ``-m``, overrides, ...)."""
    from hydra._internal.utils import get_args_parser

    return get_args_parser()


@contextmanager
def wrapped_run_and_report(wrap: Callable[[Callable[[], Any]], Callable[[], Any]]) -> Iterator[None]:
    """Within it, Hydra runs the app's body as ``wrap(body)``: the one place to turn errors Hydra raises
    before the task function runs (its output folder, its resolvers) into the project's own messages."""
    import hydra._internal.utils as hydra_utils

    original = hydra_utils.run_and_report
    hydra_utils.run_and_report = lambda func: original(wrap(func))
    try:
        yield
    finally:
        hydra_utils.run_and_report = original


def optuna_search_space(arguments: Sequence[str]) -> dict[str, Any]:
    """The Optuna distributions the Optuna sweeper draws from for these overrides (``key=interval(...)``,
    ``choice(...)``, ``range(...)``), by its own parsing; fixed overrides are left out."""
    from hydra_plugins.hydra_optuna_sweeper._impl import create_params_from_overrides

    return create_params_from_overrides(list(arguments))[0]
