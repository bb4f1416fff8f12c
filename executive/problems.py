"""PDDL problems from a world state and a task: the executive's bottom-up path.

:func:`make_problem` turns a :class:`~groundsym.snapshot.WorldState` into a
:class:`~groundsym.pddl.ast.Problem` for a kitchen-style domain (an ``at`` predicate
from items to locations, hands with ``holding`` / ``handempty``, containers with
``open``, and ``accessible`` for every surface and every open container). The goal
comes from a task:

``set-table``
    the named items (default: cup, plate, knife, milk, cereal) at the table;
``stow-away``
    every item now at the table at its home: the symbol whose region holds that class
    most in memory, else the knowledge base's most probable location among the domain's
    symbols other than the place being cleared; every container closed at the end;
a list of goals
    atoms such as ``(at cup-1 table)`` or ``(not (open fridge))``.

Names the domain declares as constants (an extended domain's location symbols) are
never declared again among the problem's objects.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, Final, Protocol

import numpy as np
from numpy.typing import NDArray

from groundsym.errors import InputError, ParseError, UnknownNameError, unknown_message
from groundsym.pddl import (
    OBJECT,
    And,
    Atom,
    Domain,
    Formula,
    Not,
    Problem,
    TypedName,
    parse_formula,
)
from groundsym.region import Symbols
from groundsym.snapshot import WorldState

from .signature import KitchenSignature, kitchen_signature
from .world_memory import ELSEWHERE

#: The items of the set-table task when none are named.
SET_TABLE_ITEMS: Final = ("cup", "plate", "knife", "milk", "cereal")
#: The place the set-table task fills and the stow-away task clears.
TABLE: Final = "table"
#: The task templates.
TASKS: Final = ("set-table", "stow-away")


class ProblemError(InputError):
    """A problem cannot be made: an item or location is missing, a goal is malformed, ..."""


class _Mixture(Protocol):
    @property
    def weights(self) -> NDArray[np.float64]: ...
    @property
    def means(self) -> NDArray[np.float64]: ...
    @property
    def sources(self) -> Sequence[Mapping[int, float]]: ...


class MemoryLike(Protocol):
    """What the stow-away task needs of a spatial memory."""

    def mixture(self, label: str, kind: str = "support") -> _Mixture:
        """Return a mixture of a class, support or seen (UnknownNameError if never observed)."""
        ...

    def resting_share(self, sources: Mapping[int, float]) -> float:
        """Return the share of a component's sources that are not stops in transit."""
        ...


class KnowledgeLike(Protocol):
    """What the stow-away task needs of a knowledge base."""

    def p_restricted(self, obj: str, locations: Sequence[str] | None = None) -> dict[str, float]:
        """Return P(loc | obj) over locations."""
        ...


# ---- goals ------------------------------------------------------------------------------


def parse_goal(text: str) -> Formula:
    """Return the atom or negated atom written as ``(pred arg ...)`` or ``(not (pred arg ...))``.

    The parentheses of a bare atom may be left out (``at cup-1 table``).
    """
    written = text.strip()
    if written and not written.startswith("("):
        written = f"({written})"

    shown = text if len(text) <= 80 else text[:77] + "..."

    def fail(found: str) -> ProblemError:
        return ProblemError(
            f"expected a goal like '(at cup-1 table)' or '(not (open fridge))', got {shown!r}"
            f" ({found})"
        )

    try:
        formula = parse_formula(written)
    except ParseError as exc:
        raise fail(exc.message) from None
    literal = formula
    while isinstance(literal, Not):
        literal = literal.arg
    if not isinstance(literal, Atom):
        raise fail("not an atom or a negated atom")
    return formula


def _instances(state: WorldState, wanted: str) -> list[str]:
    """Return the objects named wanted, or else the objects of class wanted (sorted)."""
    if any(obj.name == wanted for obj in state.objects):
        return [wanted]
    return sorted(obj.name for obj in state.objects if obj.cls == wanted)


def set_table_goals(
    state: WorldState,
    items: Sequence[str] | None = None,
    *,
    table: str = TABLE,
    at: str = "at",
) -> tuple[Formula, ...]:
    """Return the goals putting one object of each item (class or object name) at table.

    Of several objects of a class, one already at the table is taken, else the first by
    name. Named items must be in the state; of the default items, those the state lacks
    are left out (ProblemError when none is left).
    """
    explicit = items is not None
    wanted = tuple(SET_TABLE_ITEMS if items is None else items)
    if not wanted:
        raise ProblemError("set-table needs at least one item, e.g. cup")
    goals: list[Formula] = []
    chosen: set[str] = set()
    for item in wanted:
        candidates = [name for name in _instances(state, item) if name not in chosen]
        if not candidates:
            if explicit:
                raise ProblemError(_missing_item(state, item))
            continue
        on_table = [name for name in candidates if state.get(name).at == table]
        pick = (on_table or candidates)[0]
        chosen.add(pick)
        goals.append(Atom(at, (pick, table)))
    if not goals:
        raise ProblemError(
            f"none of the set-table items ({', '.join(wanted)}) is in the world state; "
            "name the items"
        )
    return tuple(goals)


def _missing_item(state: WorldState, item: str) -> str:
    classes = sorted({obj.cls for obj in state.objects})
    names = sorted(obj.name for obj in state.objects)
    text = (
        f"no object or class {item!r} in the world state "
        f"(classes: {', '.join(classes) or 'none'}; objects: {', '.join(names) or 'none'})"
    )
    return text + "; add it to memory or choose another item"


#: How many observations the knowledge base's P(place | class) counts for when a home is
#: chosen: memory's weights (about one per observation) decide, and the common sense
#: breaks near ties (one cup found in a drawer does not make the drawer its home).
HOME_PRIOR = 1.0
#: How many observations the class's *sightings* count for when a home is chosen: the
#: share of its seen mixture's weight among the candidates (where objects of the class
#: were seen standing, over the looks memory holds). Like :data:`HOME_PRIOR`, it breaks
#: near ties of the pickups and putdowns: a cup picked up once from the shelf and once
#: from the counter (where somebody had left it), and seen standing on the shelf four
#: times, is kept on the shelf. Half an observation, because one stay is seen at every
#: look: at 1.0 the meat a teacher left on the counter through a whole demonstration
#: would outweigh the common sense's fridge.
SIGHTINGS_PRIOR = 0.5


def home_of(
    cls: str,
    candidates: Sequence[str],
    *,
    memory: MemoryLike | None = None,
    symbols: Symbols | None = None,
    kb: KnowledgeLike | None = None,
    members: Mapping[str, Mapping[str, float]] | None = None,
    standing: Mapping[str, int] | None = None,
) -> tuple[str, str]:
    """Return (home, why) for a class: the candidate memory and common sense favour most.

    Memory's weight for a candidate is that of the class's support mixture in its region
    (each component counts for the symbol locating its mean; about one per
    observation, aged), but for the stops in transit (:meth:`SpatialMemory.transit
    <groundsym.memory.SpatialMemory.transit>`: the shopping put down on the counter and
    picked up again on its way to the fridge is not where it is kept); without a
    memory, the symbols' ``members`` weights stand in for it. The knowledge base's
    probability of the candidate among the candidates is added as :data:`HOME_PRIOR`
    observations' worth, so memory decides and the knowledge base breaks near ties. A
    class whose every pickup and putdown at the candidates was a stop in transit counts
    those stops; a class never picked up or put down at any candidate counts its *seen*
    mixture instead (where objects of it were seen standing: the wine the robot never
    handled, seen on the shelf); a class it did handle adds its sightings' shares among
    the candidates as :data:`SIGHTINGS_PRIOR` observations' worth. A class memory holds
    nowhere goes where ``standing`` (candidate -> how many objects of the class the robot
    sees standing there now) has the most: the second pot goes where the first pot
    stands. Only with none of these does the knowledge base alone answer.
    """
    if not candidates:
        raise ProblemError(f"no location to stow {cls!r} in: the domain has no other symbol")
    weight = dict.fromkeys(candidates, 0.0)
    held = "holds"
    if memory is not None and symbols is not None:
        # Resting support first; only stops in transit: those; never handled: where seen.
        passes = (("support", True, "holds"), ("support", False, "holds"), ("seen", False, "saw"))
        for kind, resting, verb in passes:
            held = verb
            try:
                mixture = memory.mixture(cls, kind)
            except (InputError, KeyError):  # a class memory never saw: the knowledge base answers
                break
            weight = _weight_by_place(
                mixture, candidates, symbols, memory.resting_share if resting else None
            )
            if any(weight.values()):
                break
    elif members is not None:
        for place in candidates:
            weight[place] += float(members.get(place, {}).get(cls, 0.0))
    if not any(weight.values()) and standing:
        held = "standing"
        for place in candidates:
            weight[place] += float(standing.get(place, 0))
    sightings: Mapping[str, float] = {}
    if memory is not None and symbols is not None and held == "holds" and any(weight.values()):
        sightings = _sighting_shares(cls, candidates, memory, symbols)
    probabilities: Mapping[str, float] = {}
    if kb is not None:
        try:
            probabilities = kb.p_restricted(cls, list(candidates))
        except (InputError, KeyError):
            probabilities = {}

    def score(place: str) -> tuple[float, int]:
        prior = HOME_PRIOR * probabilities.get(place, 0.0)
        prior += SIGHTINGS_PRIOR * sightings.get(place, 0.0)
        return weight[place] + prior, -candidates.index(place)

    best = max(candidates, key=score)
    if weight[best] > 0 or sightings.get(best, 0.0) > 0:
        by_memory = max(candidates, key=lambda place: (weight[place], -candidates.index(place)))
        if held == "standing" and by_memory == best:
            return best, f"memory holds no {cls}; most of them stand at {best} now"
        if by_memory == best:
            return best, f"memory {held} {cls} most at {best}"
        alone = "most stand at" if held == "standing" else "memory alone:"
        helped = [
            what
            for what, share in (("its sightings", sightings), ("the knowledge base", probabilities))
            if share.get(best, 0.0) > share.get(by_memory, 0.0)
        ]
        return best, (
            f"memory and {' and '.join(helped)} put {cls} most likely at {best} "
            f"({alone} {by_memory})"
        )
    if probabilities and max(probabilities.values()) > 0:
        return best, f"the knowledge base puts {cls} most likely at {best}"
    raise ProblemError(
        f"no home for {cls!r}: memory holds none at {', '.join(candidates)} and the knowledge "
        "base knows nothing of it; give a spatial memory and a knowledge base, or name the goals"
    )


def _sighting_shares(
    cls: str, candidates: Sequence[str], memory: MemoryLike, symbols: Symbols
) -> dict[str, float]:
    """Return each candidate's share of the seen weight of cls among the candidates (0–1).

    Each component of the class's *seen* mixture counts for the symbol locating its mean;
    a class never seen at a candidate gets an empty dict.
    """
    try:
        seen = _weight_by_place(memory.mixture(cls, "seen"), candidates, symbols)
    except (InputError, KeyError):
        return {}
    total = sum(seen.values())
    return {place: w / total for place, w in seen.items()} if total > 0 else {}


def _weight_by_place(
    mixture: _Mixture,
    candidates: Sequence[str],
    symbols: Symbols,
    share: Callable[[Mapping[int, float]], float] | None = None,
) -> dict[str, float]:
    """Return the mixture's weight at each candidate: its components by the symbol at the mean.

    ``share`` (a component's sources -> 0–1, e.g. :meth:`SpatialMemory.resting_share
    <groundsym.memory.SpatialMemory.resting_share>`) scales each component's weight.
    """
    weight = dict.fromkeys(candidates, 0.0)
    for w, mean, sources in zip(
        np.asarray(mixture.weights), np.asarray(mixture.means), mixture.sources, strict=True
    ):
        place = symbols.locate(mean)
        if place in weight:
            weight[place] += float(w) * (share(sources) if share is not None else 1.0)
    return weight


def standing_now(state: WorldState, cls: str, places: Iterable[str]) -> dict[str, int]:
    """Return how many objects of cls are seen standing at each place (with a position)."""
    return {
        place: sum(1 for obj in state.at(place) if obj.cls == cls and obj.position is not None)
        for place in places
    }


def stow_away_goals(
    state: WorldState,
    locations: Sequence[str],
    *,
    memory: MemoryLike | None = None,
    symbols: Symbols | None = None,
    kb: KnowledgeLike | None = None,
    place: str = TABLE,
    at: str = "at",
    containers: Iterable[str] = (),
    open_predicate: str | None = "open",
) -> tuple[Formula, ...]:
    """Return the goals putting every item at place at its home, and every container closed.

    The items are those seen at the place (an object with a position there); an object
    believed there only by a prior (never seen: it may well be elsewhere) is not one.
    When no object at the place has a position (a world file written by hand), every
    object at it is an item.
    """
    # Symbols only: never the place being cleared, nor a spot no symbol stands for.
    candidates = [loc for loc in locations if loc != place and loc != ELSEWHERE]
    members = None
    if symbols is not None:
        members = {
            name: dict(getattr(symbols.get(name), "members", {})) for name in symbols.names()
        }
    goals: list[Formula] = []
    there = state.at(place)
    seen = tuple(obj for obj in there if obj.position is not None)
    for obj in seen or there:
        home, _why = home_of(
            obj.cls,
            candidates,
            memory=memory,
            symbols=symbols,
            kb=kb,
            members=members,
            standing=standing_now(state, obj.cls, candidates),
        )
        goals.append(Atom(at, (obj.name, home)))
    if not goals:
        raise ProblemError(
            f"nothing to stow away: no object is at {place!r} in the world state (stow-away "
            "clears what set-table brought: 'groundsym run set-table stow-away')"
        )
    if open_predicate is not None:
        goals.extend(Not(Atom(open_predicate, (c,))) for c in containers)
    return tuple(goals)


# ---- the problem -------------------------------------------------------------------------


def _location_kinds(
    names: Iterable[str],
    sig: KitchenSignature,
    domain: Domain,
    state: WorldState,
    symbols: Symbols | None,
    kb: Any,
) -> dict[str, str]:
    """Return each location's type: the constant's type, else container or surface."""
    kinds: dict[str, str] = {}
    for name in names:
        constant = domain.constant(name)
        if constant is not None:
            kinds[name] = constant.type
            continue
        function = None
        if symbols is not None and name in symbols.names():
            function = symbols.function(name)
        elif name in state.open:
            function = "in"
        elif kb is not None:
            try:
                function = kb.function(name)
            except (InputError, KeyError):
                function = None
        if function == "in" and sig.container_type is not None:
            kinds[name] = sig.container_type
        elif sig.surface_type is not None:
            kinds[name] = sig.surface_type
        else:
            kinds[name] = sig.location_type
    return kinds


def known_locations(domain: Domain, symbols: Symbols | None, at: str = "at") -> tuple[str, ...]:
    """Return the locations the domain's constants and the symbols name (empty: no such list)."""
    sig = kitchen_signature(domain, at)
    names = dict.fromkeys(
        c.name for c in domain.constants if domain.is_subtype(c.type, sig.location_type)
    )
    if symbols is not None:
        names.update(dict.fromkeys(symbols.names()))
    return tuple(names)


def check_places(state: WorldState, known: Sequence[str], where: str) -> None:
    """Raise ProblemError when state puts an object, or a door, at a place not in known.

    where names the world state in the message. An empty known list accepts every place
    (then the world state is the only list of places there is).
    """
    if not known:
        return
    allowed = set(known)
    for obj in state.objects:
        if obj.at is not None and obj.at not in allowed:
            raise ProblemError(
                f"{where}: object {obj.name!r} is at an {unknown_message('place', obj.at, known)}"
            )
    for place in state.open:
        if place not in allowed:
            raise ProblemError(f"{where}: 'open' names an {unknown_message('place', place, known)}")


def make_problem(
    domain: Domain,
    state: WorldState,
    task: str | Sequence[str | Formula],
    *,
    memory: MemoryLike | None = None,
    symbols: Symbols | None = None,
    kb: KnowledgeLike | None = None,
    items: Sequence[str] | None = None,
    name: str | None = None,
    at: str = "at",
    place: str = TABLE,
) -> Problem:
    """Return the problem of reaching task's goals from state in domain.

    ``task`` is ``"set-table"``, ``"stow-away"`` or a list of goals (strings such as
    ``"(at cup-1 table)"`` or formulas). The problem's locations are the domain's
    location constants, the symbols' names, and every place the state and the goals
    mention; the domain's constants are never declared again.
    """
    sig = kitchen_signature(domain, at)
    constants = {c.name: c for c in domain.constants}
    location_constants = [
        c.name for c in domain.constants if domain.is_subtype(c.type, sig.location_type)
    ]
    locations: dict[str, None] = dict.fromkeys(location_constants)
    if symbols is not None:
        locations.update(dict.fromkeys(symbols.names()))
    locations.update(dict.fromkeys(obj.at for obj in state.objects if obj.at is not None))
    locations.update(dict.fromkeys(state.open))
    if task == "set-table":  # the place to fill is a location even while nothing is on it
        locations.setdefault(place, None)
    kinds_now = _location_kinds(locations, sig, domain, state, symbols, kb)
    containers = [
        loc
        for loc, kind in kinds_now.items()
        if sig.container_type is not None and domain.is_subtype(kind, sig.container_type)
    ]

    if isinstance(task, str):
        if task == "set-table":
            goals = set_table_goals(state, items, table=place, at=at)
        elif task == "stow-away":
            goals = stow_away_goals(
                state,
                list(locations),
                memory=memory,
                symbols=symbols,
                kb=kb,
                place=place,
                at=at,
                containers=containers,
                open_predicate=sig.open,
            )
        else:
            raise UnknownNameError("task", task, TASKS)
        task_name = task
    else:
        goals = tuple(parse_goal(g) if isinstance(g, str) else g for g in task)
        if not goals:
            raise ProblemError("no goal given: name a task or at least one goal")
        task_name = "goal"

    for goal in goals:
        atom = goal.arg if isinstance(goal, Not) else goal
        if isinstance(atom, Atom) and atom.predicate == at and len(atom.args) == 2:
            target = atom.args[1]
            if target not in locations:
                raise UnknownNameError("location", target, locations)
    kinds = _location_kinds(locations, sig, domain, state, symbols, kb)

    objects: list[TypedName] = []
    declared: set[str] = set(constants)
    item_names = [obj.name for obj in state.objects]
    for obj_name in item_names:
        if obj_name not in declared:
            objects.append(TypedName(obj_name, (sig.item_type,)))
            declared.add(obj_name)
    kind_order = list(dict.fromkeys(kinds.values()))
    for loc, kind in sorted(kinds.items(), key=lambda entry: kind_order.index(entry[1])):
        if loc not in declared:
            objects.append(TypedName(loc, (kind,) if kind != OBJECT or domain.has_typing else ()))
            declared.add(loc)
    hand_type = sig.hand_type or OBJECT
    for hand in state.holding:
        if hand not in declared:
            objects.append(TypedName(hand, (hand_type,)))
            declared.add(hand)

    init: list[Atom] = []
    for obj in state.objects:
        if obj.at is not None:
            init.append(Atom(at, (obj.name, obj.at)))
    for hand, item in state.holding.items():
        if item is None:
            if sig.handempty is not None:
                init.append(Atom(sig.handempty, (hand,)))
        elif sig.holding is not None:
            init.append(Atom(sig.holding, (hand, item)))
    is_container = {
        loc: sig.container_type is not None and domain.is_subtype(kind, sig.container_type)
        for loc, kind in kinds.items()
    }
    for loc in kinds:
        opened = bool(state.open.get(loc, False)) if is_container[loc] else False
        if opened and sig.open is not None:
            init.append(Atom(sig.open, (loc,)))
        if sig.accessible is not None and (opened or not is_container[loc]):
            init.append(Atom(sig.accessible, (loc,)))

    problem_name = name or f"{task_name}-{domain.name}"
    try:
        return Problem(
            problem_name,
            domain.name,
            objects=tuple(objects),
            init=tuple(init),
            goal=goals[0] if len(goals) == 1 else And(tuple(goals)),
        )
    except ValueError as exc:
        raise ProblemError(f"cannot make the problem: {exc}") from None
