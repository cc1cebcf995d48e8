"""Gymnasium environments of thesis chapter 1's single-robot tasks, registered when this package is
imported:

- ``embodied/ObstacleAvoidance-v0``: experiment ``obstacle_avoidance_rbf`` (E-puck maze, 1.4.1);
- ``embodied/Exploration-v0``: experiment ``exploration_nn_comparison`` (Khepera maze, 1.4.4);
- ``embodied/WallCylinder-v0``: experiment ``wall_cylinder`` (Khepera arena with a cylinder, 1.6).

Gymnasium imports the module named before a colon in an id, so nothing of ours needs importing
(Gymnasium 1.x reads no ``gymnasium.envs`` entry points: without the prefix, ``import plugins.gym``
comes first)::

    import gymnasium
    env = gymnasium.make("plugins.gym:embodied/ObstacleAvoidance-v0")
    env = gymnasium.make("plugins.gym:embodied/ObstacleAvoidance-v0", overrides=["task.steps=200"])
    envs = gymnasium.make_vec("plugins.gym:embodied/ObstacleAvoidance-v0", num_envs=8,
                              vectorization_mode="vector_entry_point")

``overrides`` are the ``embodied`` command's Hydra overrides of the experiment. ``EmbodiedEnv``
(``plugins.gym.env``) is one robot's episode, ``EmbodiedVectorEnv`` (``plugins.gym.vector``) many in
one batched world.
"""

import gymnasium

from plugins.tasks.exploration import ExplorationConfig
from plugins.tasks.obstacle_avoidance import ObstacleAvoidanceConfig
from plugins.tasks.wall_cylinder import WallCylinderConfig

# id -> (experiment, max_episode_steps): the task schema's steps, which these experiments keep
# (tests/learning/test_gym.py compares them with the built tasks).
ENVIRONMENTS = {
    "embodied/ObstacleAvoidance-v0": ("obstacle_avoidance_rbf", ObstacleAvoidanceConfig.steps),
    "embodied/Exploration-v0": ("exploration_nn_comparison", ExplorationConfig.steps),
    "embodied/WallCylinder-v0": ("wall_cylinder", WallCylinderConfig.steps),
}

for env_id, (experiment, steps) in ENVIRONMENTS.items():
    gymnasium.register(
        env_id,
        entry_point="plugins.gym.env:EmbodiedEnv",
        vector_entry_point="plugins.gym.vector:EmbodiedVectorEnv",
        max_episode_steps=steps,
        kwargs={"experiment": experiment},
    )
