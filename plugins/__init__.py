"""Built-in plugins. Each module below has a ``register_components`` hook, exactly like a third-party
plugin's; ``framework.registry`` registers them first."""

DEFAULT_PLUGINS = (
    "plugins.robots",
    "plugins.sensors",
    "plugins.worlds",
    "plugins.controllers.braitenberg",
    "plugins.runners.simulate",
    "plugins.task_planners",
)
