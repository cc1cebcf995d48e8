"""Built-in plugins. Each module named in the ``embodied.plugins`` entry points of ``pyproject.toml``
has a ``register_components`` hook, exactly like a third-party plugin's.

Importing the package first drops numba's cache of its kernels if their sources changed since it was
written (``plugins.kernel_cache``): numba alone would keep running a kernel compiled with an old helper."""

from plugins.kernel_cache import refresh as _refresh_kernel_cache

_refresh_kernel_cache()
