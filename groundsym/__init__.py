"""groundsym: grounded spatial symbols for task planning based on experience.

Layers are one-way: ``groundsym`` (this package: value types, spatial memory,
common sense, grounding, PDDL) <- ``sim`` (the PyBullet kitchen) <- ``executive``
(the central executive and the command line). Importing ``groundsym`` loads
neither ``pybullet`` nor ``unified_planning``.
"""

from groundsym.errors import GroundsymError
from groundsym.observation import ACTIONS, SUPPORT_ACTIONS, Observation

__all__ = ["ACTIONS", "SUPPORT_ACTIONS", "GroundsymError", "Observation"]
__version__ = "0.1.0"
