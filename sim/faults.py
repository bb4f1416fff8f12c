"""Fault injection: things that go wrong in a real kitchen, seeded and named on the command line.

``--faults slip=0.2,displace=0.1,door=0.1,clutter=3,missing=0.1,miss=0.1`` means:

slip=P
    grasp slip: with probability P per transport (one pick and the put-down that follows)
    the object drops out of the hand on the way — at the next base motion or put-down,
    which then fails with ``SLIPPED``; it falls back onto the place it was taken from.
displace=P
    displacement: with probability P per action, a person moves one object the robot
    does not hold, and that is not behind a closed door or drawer, to another free,
    supported spot on an accessible place.
door=P
    a door closed behind the robot: with probability P per action, one open door or drawer
    other than the one at the robot's stand is closed.
clutter=N
    a cluttered target surface: N extra objects stand on the clutter place (default the
    table) when the episode starts.
missing=P
    an object missing from where it was believed: with probability P per object, before
    the episode it is moved elsewhere (another free spot on another place; never removed,
    so every goal stays reachable).
miss=P
    a missed detection: in each :meth:`Kitchen.perceive`, each object the detector found
    goes unreported with probability P (a draw per object from a stream of its own).
    ``miss=1`` hides every object; the doors and drawers in view are still reported.

Every draw comes from a numpy Generator seeded from the kitchen's seed, so a fault fires
the same way on every run with that seed.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from groundsym.errors import InputError


class FaultSpecError(InputError, ValueError):
    """A --faults specification names an unknown fault or gives a bad value."""


_PROBABILITIES = ("slip", "displace", "door", "missing", "miss")


@dataclass(frozen=True, slots=True)
class FaultSettings:
    """Fault rates: probabilities slip, displace, door, missing, miss in [0, 1]; clutter ≥ 0."""

    slip: float = 0.0
    displace: float = 0.0
    door: float = 0.0
    clutter: int = 0
    missing: float = 0.0
    clutter_place: str = "table"
    miss: float = 0.0

    def __post_init__(self) -> None:
        for name in _PROBABILITIES:
            value = getattr(self, name)
            if not isinstance(value, int | float) or not 0.0 <= float(value) <= 1.0:
                raise FaultSpecError(
                    f"fault {name} must be a probability between 0 and 1, got {value!r}"
                )
        if (
            isinstance(self.clutter, bool)
            or not isinstance(self.clutter, int)
            or not (0 <= self.clutter <= 20)
        ):
            raise FaultSpecError(
                f"fault clutter must be a whole number of objects from 0 to 20, "
                f"got {self.clutter!r}"
            )

    @property
    def any(self) -> bool:
        """Return True when some fault can fire."""
        return any(getattr(self, n) > 0 for n in (*_PROBABILITIES, "clutter"))

    @classmethod
    def parse(cls, text: str) -> FaultSettings:
        """Return the settings of "slip=0.2,displace=0.1,door=0.1,clutter=3,missing=0.1,miss=0.1".

        An empty text or "none" means no faults; a name may appear once.
        """
        known = [f.name for f in fields(cls)]
        names = ", ".join(known)
        values: dict[str, float | int | str] = {}
        text = text.strip()
        if text.lower() in ("", "none"):
            return cls()
        for item in text.split(","):
            item = item.strip()
            if not item:
                continue
            if "=" not in item:
                raise FaultSpecError(
                    f"expected NAME=VALUE in the fault specification, got {item!r} (names: {names})"
                )
            name, _, raw = (s.strip() for s in item.partition("="))
            if name not in known:
                from groundsym.errors import unknown_message

                raise FaultSpecError(unknown_message("fault", name, known))
            if name in values:
                raise FaultSpecError(f"fault {name} is given twice in the fault specification")
            if name == "clutter_place":
                values[name] = raw
                continue
            try:
                number = float(raw)
            except ValueError:
                raise FaultSpecError(
                    f"fault {name} must be a number, got {raw!r} (e.g. {name}="
                    f"{'3' if name == 'clutter' else '0.1'})"
                ) from None
            if name == "clutter":
                if number != int(number):
                    raise FaultSpecError(
                        f"fault clutter must be a whole number of objects, got {raw!r}"
                    )
                values[name] = int(number)
            else:
                values[name] = number
        return cls(**values)  # type: ignore[arg-type]

    def __str__(self) -> str:
        parts = [f"{n}={getattr(self, n):g}" for n in _PROBABILITIES if getattr(self, n) > 0]
        if self.clutter:
            parts.append(f"clutter={self.clutter}")
        return ",".join(parts) or "none"
