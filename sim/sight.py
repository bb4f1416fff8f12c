"""What the robot has perceived, and messages that name nothing else.

The kitchen computes with the true poses of every object, but it tells the robot only
what a robot could know: a failure's message and :attr:`groundsym.world.Outcome.obstacle`
name an object only when it is *in view* (detected by a :meth:`Kitchen.perceive` since
the base last moved) or in the hand; any other object is "an object". Furniture, places
and articulations are the map's and may always be named.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

#: What an object the robot has not perceived is called in a message.
UNSEEN = "an object"


def redact(message: str, hidden: Iterable[str]) -> str:
    """Return message with every whole-word occurrence of a hidden name replaced by UNSEEN."""
    names = sorted({n for n in hidden if n}, key=len, reverse=True)
    if not names or not message:
        return message
    # Instance names hold letters, digits and hyphens: "cup-1" must not match in "cup-10".
    pattern = re.compile(r"(?<![\w-])(?:" + "|".join(map(re.escape, names)) + r")(?![\w-])")
    return pattern.sub(UNSEEN, message)


class Sight:
    """The objects in view since the base last moved, and every object ever perceived."""

    def __init__(self) -> None:
        self.in_view: set[str] = set()
        self.perceived: set[str] = set()  # detected or grasped at some time

    def saw(self, names: Iterable[str]) -> None:
        """Add detected (or grasped, or just put down) objects to the view."""
        seen = set(names)
        self.in_view |= seen
        self.perceived |= seen

    def moved(self) -> None:
        """Forget the view: the base moved, what was in sight is out of it."""
        self.in_view.clear()

    def known(self, held: Iterable[str | None] = ()) -> set[str]:
        """Return the names a message may use: the view and the held object(s) given."""
        return self.in_view | {h for h in held if h is not None}
