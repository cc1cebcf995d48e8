"""embodied-agents: the core. Nothing here knows a concrete robot or algorithm; those are plugins."""

__version__ = "0.1.0"
