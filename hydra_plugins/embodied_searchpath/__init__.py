"""Puts the YAML config groups of installed plugin packages on Hydra's search path.

A distribution declares ``[project.entry-points."embodied.conf"] name = "package.with.yaml"``; that
package's folders (``controller/``, ``experiment/``, ...) then extend the config groups of ``conf/``.
"""

from importlib.metadata import entry_points

from hydra.core.config_search_path import ConfigSearchPath
from hydra.plugins.search_path_plugin import SearchPathPlugin

ENTRY_POINT_GROUP = "embodied.conf"


class EmbodiedSearchPathPlugin(SearchPathPlugin):
    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            search_path.append(provider=f"embodied.conf:{ep.name}", path=f"pkg://{ep.value}")
