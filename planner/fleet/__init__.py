"""Many robots on one floor (:mod:`planner.fleet.sipp`: conflict-free line–arc
trajectories in space and time) and, for a shift, transport tasks that arrive
while the fleet drives (:mod:`planner.fleet.shift`)."""

from .sipp import *  # noqa: F403  (the package's names are sipp's, listed once in its __all__)
from .sipp import __all__ as __all__
