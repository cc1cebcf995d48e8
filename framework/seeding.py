"""Seeds by name: every component's generator is derived from the run's one ``seed`` and its config path.

``component_rng(seed, "task_planner.inner")`` is the same stream in every process and does not depend on
which other components the run has; ``child(rng, "sensors.ir")`` derives a named sub-stream from a
generator (a robot gives each mounted sensor its own, so removing one sensor changes no other's noise).
"""

from __future__ import annotations

import hashlib

import numpy as np


def name_key(name: str) -> int:
    """A stable 64-bit key of a name (Python's ``hash`` is salted per process)."""
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "little")


def component_rng(seed: int, name: str) -> np.random.Generator:
    """The generator of the component at config path ``name`` for the run seed ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(entropy=int(seed), spawn_key=(name_key(name),)))


def child(rng: np.random.Generator, name: str) -> np.random.Generator:
    """A named sub-stream of ``rng``: the same name always gives the same stream, other names others."""
    parent = rng.bit_generator.seed_seq
    return np.random.default_rng(
        np.random.SeedSequence(
            entropy=parent.entropy, spawn_key=(*parent.spawn_key, name_key(name)), pool_size=parent.pool_size
        )
    )
