"""An example plugin package for embodied-agents."""
