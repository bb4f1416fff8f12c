"""groundsym: grounded spatial symbols for task planning based on experience.

Layers are one-way: ``groundsym`` (this package: value types, spatial memory,
common sense, grounding, PDDL) <- ``sim`` (the PyBullet kitchen) <- ``executive``
(the central executive and the command line). Importing ``groundsym`` loads
neither ``pybullet`` nor ``unified_planning``, nor numpy: the observation names are
loaded on first use, so a command that only reads PDDL starts without numpy.
"""

from groundsym.errors import GroundsymError

TYPE_CHECKING = False
if TYPE_CHECKING:
    from groundsym.observation import ACTIONS, SUPPORT_ACTIONS, Observation

__all__ = ["ACTIONS", "SUPPORT_ACTIONS", "GroundsymError", "Observation"]
__version__ = "0.1.0"

#: The public names of groundsym.observation, imported on first use (it imports numpy).
_OBSERVATION_NAMES = frozenset({"ACTIONS", "SUPPORT_ACTIONS", "Observation"})


def __getattr__(name: str) -> object:
    """Return a public name of groundsym.observation, importing it on first use."""
    if name not in _OBSERVATION_NAMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from groundsym import observation

    value = getattr(observation, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """Return the module's names, the lazily loaded ones included."""
    return sorted({*globals(), *__all__})
