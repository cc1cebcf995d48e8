"""Built-in plugins. Each module named in the ``embodied.plugins`` entry points of ``pyproject.toml``
has a ``register_components`` hook, exactly like a third-party plugin's."""
