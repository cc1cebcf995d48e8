"""Mapping and dead reckoning (thesis sections 2.2-2.3, 2.5-2.6): the ``occupancy`` mapper (log-odds
occupancy grids from IR or laser readings at known poses), the ``build_map`` runner (a random walk
that builds and saves a map; Figs. 2.6 left, 2.8, 2.9 left) and the ``dead_reckoning`` runner (the
drift of odometry over scripted squares, Fig. 2.2)."""

from framework.hookspecs import hookimpl
from plugins.mapping.occupancy import Mapper, OccupancyMapper, OccupancyMapperConfig


@hookimpl
def register_kinds(register):
    register("mapper", Mapper)


@hookimpl
def register_components(register):
    register(
        "mapper",
        "occupancy",
        OccupancyMapper,
        OccupancyMapperConfig,
        "log-odds occupancy grid of one range sensor (IR or laser) at known poses (thesis 2.2)",
    )
