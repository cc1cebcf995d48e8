"""The navigation stack of one robot (thesis 2.6's motion layer), shared by the ``navigate`` and
``waste_collection`` runners, as ROS navigation keeps its stack apart from the missions that use it:

- ``stack.NavigationStack``: the localizer, the motion planner, the layers (reactive avoidance over
  ``follow_plan``; a wandering avoider until the belief is localized), the recovery (``BackOff``) and the
  map updates, behind ``reset``, ``sense``, ``go_to``/``arrived``, ``step``, ``obstacles_in_the_way`` and
  ``add_obstacles``;
- ``recovery.BackOff``: reverse out of what the laser sees where the body is about to go;
- ``map_updates.MapUpdates``: laser hits the map does not explain, burnt into the planning grid when they
  block the path ahead or the robot is stuck (``plugins.waste.obstacles`` finds and burns them);
- ``layers.LASER_AVOIDANCE``: the Pioneer's laser avoidance layer, the runners' default.

A runner holds only its mission: what to go to next, and when.
"""

from plugins.navigation.layers import LASER_AVOIDANCE
from plugins.navigation.map_updates import MapUpdates
from plugins.navigation.recovery import BackOff, back_off_for
from plugins.navigation.stack import NavigationStack, one_robot, particles, position_std

__all__ = [
    "LASER_AVOIDANCE",
    "BackOff",
    "MapUpdates",
    "NavigationStack",
    "back_off_for",
    "one_robot",
    "particles",
    "position_std",
]
