"""Small seeded instances shared by the task-planner tests, and their DP optima."""

import shutil

import pytest

from plugins.task_planners.instances import generate_instance, instance_from_dict

# (wastes, collectors, cap, seed): every exact planner meets the DP oracle on each of these.
SMALL = [(1, 1, 1, 0), (2, 3, 1, 1), (4, 2, 2, 2), (5, 1, 3, 3), (6, 3, 2, 4), (6, 2, 6, 5)]
# Larger ones, for the exact planners that prove them in well under a second.
MEDIUM = [(9, 3, 3, 6), (12, 3, 3, 7), (12, 5, 4, 8)]

needs_minizinc = pytest.mark.skipif(
    shutil.which("minizinc") is None, reason="MiniZinc is not installed (`sudo apt-get install minizinc`)"
)


def make(spec):
    k, n_col, cap, seed = spec
    return generate_instance(k, n_col, cap, seed=seed)


def geodesic_instance():
    """A non-Euclidean (detour) metric given as a distance matrix, as the path planner would."""
    import numpy as np

    base = generate_instance(5, 2, 2, seed=11)
    d = base.distance * 1.0
    d[1:3, :] *= 1.7  # wastes w0, w1 are behind an obstacle: everything from them is longer
    d[:, 1:3] *= 1.7
    np.fill_diagonal(d, 0.0)
    spec = {
        "name": "detour",
        "arena": list(base.arena),
        "start": list(base.start),
        "wastes": [list(p) for p in base.wastes],
        "collectors": [list(p) for p in base.collectors],
        "cap": 2,
        "distances": d.tolist(),
    }
    return instance_from_dict(spec)
