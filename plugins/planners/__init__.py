"""Motion planners (kind ``planner``): value iteration on an occupancy grid (``value_iteration``, thesis
Algorithm 6 and section 2.4), and the ``plan`` runner that plans one path and writes what it computed.

``grid.py`` turns a map or an arena into the grid planned on (clearance by inflation), ``kernels.py`` is the
numba sweep, ``value_iteration.py`` the planner and its value function; the runner is
``plugins/runners/plan.py``.
"""

from framework.hookspecs import hookimpl
from plugins.planners.value_iteration import ValueIterationConfig, ValueIterationPlanner


@hookimpl
def register_components(register):
    register(
        "planner",
        "value_iteration",
        ValueIterationPlanner,
        ValueIterationConfig,
        "value iteration (thesis Alg. 6) on an 8-connected occupancy grid: metres x (1 + w P(occupied)), "
        "clearance by inflation; numba Gauss-Seidel sweeps or plain numpy, anytime",
    )
