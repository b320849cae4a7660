"""fgw-service: rate-adaptation-aware positioning of Flying Gateway relay drones.

Rooms (see ``docs/`` and the design notes): ``config`` (scenario YAML), ``radio`` (802.11n links
with Minstrel-HT), ``flight`` (JSBSim multirotors), ``policy``, ``service`` and ``report``.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("fgw-service")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
