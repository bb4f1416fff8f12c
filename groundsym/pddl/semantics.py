"""The ground action model of a STRIPS/ADL task: which steps apply, what they do, valid plans.

A state is a ``frozenset`` of true ground facts (:data:`~groundsym.pddl.plan.Fact`); every
other fact is false. The semantics are those of unified-planning's
``SequentialPlanValidator`` for this fragment: a step needs its action's precondition to
hold in the state before it; its effects (``when`` conditions and ``forall`` ranges
evaluated in that state too) delete, then add (a fact both deleted and added stays true);
after the last step of a plan the goal must hold. Quantifiers range over the objects and
constants of the variable's type and its subtypes; ``=`` compares objects;
``total-cost`` increases change no state. Derived predicates (recursive ones too) hold in
a state when Fast Downward's axioms make them: the least fixpoint of their definitions
over the state's facts, stratum by stratum, so that a derived predicate read under a
negation is complete before it is read.

:class:`Semantics` is built once per domain and checks plans (:meth:`Semantics.failure`);
:class:`GroundModel` is one problem's actions (:meth:`GroundModel.unsatisfied`,
:meth:`GroundModel.apply`), in the names of the trees it was given. Tasks outside the
fragment (numeric fluents, ``either`` types, derived predicates that are not
stratified) are not taken:
:meth:`Semantics.supports` says False.
"""

from __future__ import annotations

from collections.abc import Iterator

from groundsym.errors import PlanningError, UnknownNameError

from .ast import (
    OBJECT,
    Action,
    And,
    Atom,
    Derived,
    Domain,
    Exists,
    Forall,
    Formula,
    Imply,
    Increase,
    Not,
    Or,
    Problem,
    TypedName,
    When,
)
from .plan import Fact, PlanStep

#: A variable binding: variable (``?x``) -> object name.
Binding = dict[str, str]


class Semantics:
    """The actions of a domain over sets of true ground facts; checks sequential plans."""

    def __init__(self, domain: Domain) -> None:
        self.domain = domain
        self._actions = {a.name: a for a in domain.actions}
        self._supertypes: dict[str, frozenset[str]] = {
            t: frozenset(domain.supertypes(t)) for t in domain.type_names()
        }
        self.strata = _strata(domain.derived)
        self.supported = _in_fragment(domain) and self.strata is not None

    def supports(self, problem: Problem) -> bool:
        """Return True when the domain and problem are in the fragment these semantics take.

        Numeric initial values are allowed: in this fragment a function can only be read
        by a ``total-cost`` increase, which changes no state.
        """
        return (
            self.supported
            and not any(o.is_either for o in problem.objects)
            and _plain_formula(problem.goal)
        )

    def model(self, problem: Problem) -> GroundModel:
        """Return the ground action model of a problem of this domain."""
        return GroundModel(self, problem)

    def validate(self, problem: Problem, steps: tuple[PlanStep, ...]) -> str | None:
        """Return None when the steps are a valid plan for problem, else the reason."""
        failure = self.failure(problem, steps)
        return None if failure is None else failure[1]

    def failure(self, problem: Problem, steps: tuple[PlanStep, ...]) -> tuple[int, str] | None:
        """Return None for a valid plan, else (the failing step's number, the reason).

        The number is len(steps) + 1 when every step applies but the goal is false.
        """
        model = self.model(problem)
        state = set(model.initial_state())
        for number, step in enumerate(steps, start=1):
            ground = model.ground(step)
            if isinstance(ground, str):
                return number, f"step {number} {step}{ground}"
            action, binding = ground
            if action.precondition is not None and not model.holds(
                action.precondition, state, binding
            ):
                return number, f"step {number} {step} is not applicable (its precondition is false)"
            adds: set[Fact] = set()
            deletes: set[Fact] = set()
            model.effects(action.effect, state, binding, adds, deletes)
            state = (state - deletes) | adds
        if problem.goal is not None and not model.holds(problem.goal, state, {}):
            return len(steps) + 1, "the goal is false after the last step"
        return None


class GroundModel:
    """One problem's actions over sets of true ground facts (the names of its trees)."""

    def __init__(self, semantics: Semantics, problem: Problem) -> None:
        self._semantics = semantics
        self.problem = problem
        types: dict[str, str] = {c.name: c.type for c in semantics.domain.constants}
        types.update((o.name, o.type) for o in problem.objects)
        self._types = types
        self._members: dict[str, tuple[str, ...]] = {}
        self._signatures = {
            p.name: tuple(t.type for t in p.parameters) for p in semantics.domain.predicates
        }
        self._derived_names = frozenset(d.head.name for d in semantics.domain.derived)
        self._closed: tuple[frozenset[Fact], frozenset[Fact]] | None = None

    def initial_state(self) -> frozenset[Fact]:
        """Return the problem's initial state: its true atoms."""
        return frozenset((a.predicate, *a.args) for a in self.problem.init if isinstance(a, Atom))

    def ground(self, step: PlanStep) -> tuple[Action, Binding] | str:
        """Return the step's action and binding, or why it is no ground action of the task.

        The reason follows the step's text: `` names an unknown action``, ``: x is not of
        type item``.
        """
        action = self._semantics._actions.get(step.action)
        if action is None:
            return " names an unknown action"
        if len(step.args) != len(action.parameters):
            return f" has {len(step.args)} arguments; {action.name} takes {len(action.parameters)}"
        binding: Binding = {}
        supertypes = self._semantics._supertypes
        for parameter, arg in zip(action.parameters, step.args, strict=True):
            if arg not in self._types:
                return f" names an unknown object {arg!r}"
            if parameter.type not in supertypes.get(self._types[arg], ()):
                return f": {arg} is not of type {parameter.type}"
            binding[parameter.name] = arg
        return action, binding

    def _ground_or_raise(self, step: PlanStep) -> tuple[Action, Binding]:
        ground = self.ground(step)
        if not isinstance(ground, str):
            return ground
        if step.action not in self._semantics._actions:
            raise UnknownNameError("action", step.action, self._semantics._actions)
        unknown = [a for a in step.args if a not in self._types]
        if unknown:
            raise UnknownNameError("object", unknown[0], self._types)
        raise PlanningError(f"{step}{ground}")

    def unsatisfied(
        self, state: frozenset[Fact], step: PlanStep
    ) -> tuple[frozenset[Fact], frozenset[Fact]]:
        """Return (positive preconditions that fail, negative preconditions that fail).

        The literals are those of the precondition's conjunctions (as unified-planning's
        simulator reports them); both sets are empty when the step applies.
        """
        action, binding = self._ground_or_raise(step)
        condition = action.precondition
        if condition is None or self.holds(condition, state, binding):
            return frozenset(), frozenset()
        missing: set[Fact] = set()
        unexpected: set[Fact] = set()
        for positive, atom in _literals(condition):
            fact = (atom.predicate, *(binding.get(a, a) for a in atom.args))
            holds = fact in state
            if positive and not holds:
                missing.add(fact)
            elif not positive and holds:
                unexpected.add(fact)
        return frozenset(missing), frozenset(unexpected)

    def apply(self, state: frozenset[Fact], step: PlanStep) -> frozenset[Fact]:
        """Return the state after the step (its preconditions are not checked).

        Like unified-planning's simulator, the state after holds only facts of the task:
        a fact of an undeclared predicate, or of an object the task does not have or of
        the wrong type, is dropped.
        """
        action, binding = self._ground_or_raise(step)
        adds: set[Fact] = set()
        deletes: set[Fact] = set()
        self.effects(action.effect, state, binding, adds, deletes)
        return frozenset(f for f in (state - deletes) | adds if self.is_fact(f))

    def is_fact(self, fact: Fact) -> bool:
        """Return True when fact is a ground atom of the task: declared predicate, typed objects."""
        signature = self._signatures.get(fact[0])
        if signature is None or len(signature) != len(fact) - 1:
            return False
        supertypes = self._semantics._supertypes
        return all(
            arg in self._types and wanted in supertypes.get(self._types[arg], ())
            for wanted, arg in zip(signature, fact[1:], strict=True)
        )

    def members(self, type_name: str) -> tuple[str, ...]:
        """Return the objects of type_name or one of its subtypes."""
        found = self._members.get(type_name)
        if found is None:
            supertypes = self._semantics._supertypes
            found = tuple(
                name
                for name, own in self._types.items()
                if type_name in supertypes.get(own, (own, OBJECT))
            )
            self._members[type_name] = found
        return found

    def _bindings(self, variables: tuple[TypedName, ...], binding: Binding) -> list[Binding]:
        out = [binding]
        for v in variables:
            out = [{**b, v.name: o} for b in out for o in self.members(v.type)]
        return out

    def derived_facts(self, state: set[Fact] | frozenset[Fact]) -> frozenset[Fact]:
        """Return the derived facts that hold in state (the axioms' least fixpoint)."""
        key = frozenset(state)
        if self._closed is not None and self._closed[0] == key:
            return self._closed[1]
        full = set(key)
        for stratum in self._semantics.strata or ():
            changed = True
            while changed:
                changed = False
                for rule in stratum:
                    for b in self._bindings(rule.head.parameters, {}):
                        fact = (rule.head.name, *(b[x.name] for x in rule.head.parameters))
                        if fact not in full and self._truth(rule.body, full, b):
                            full.add(fact)
                            changed = True
        derived = frozenset(f for f in full if f[0] in self._derived_names)
        self._closed = (key, derived)
        return derived

    def holds(self, f: Formula, state: set[Fact] | frozenset[Fact], binding: Binding) -> bool:
        """Return the truth of f in state under binding (variable -> object).

        state holds the facts actions make; derived facts follow from them.
        """
        if self._derived_names:
            state = set(state) | self.derived_facts(state)
        return self._truth(f, state, binding)

    def _truth(self, f: Formula, state: set[Fact] | frozenset[Fact], binding: Binding) -> bool:
        if isinstance(f, Atom):
            args = tuple(binding.get(a, a) for a in f.args)
            if f.predicate == "=":
                return args[0] == args[1]
            return (f.predicate, *args) in state
        if isinstance(f, Not):
            return not self._truth(f.arg, state, binding)
        if isinstance(f, And):
            return all(self._truth(p, state, binding) for p in f.parts)
        if isinstance(f, Or):
            return any(self._truth(p, state, binding) for p in f.parts)
        if isinstance(f, Imply):
            return not self._truth(f.condition, state, binding) or self._truth(
                f.consequence, state, binding
            )
        if isinstance(f, Exists):
            return any(self._truth(f.body, state, b) for b in self._bindings(f.variables, binding))
        if isinstance(f, Forall):
            return all(self._truth(f.body, state, b) for b in self._bindings(f.variables, binding))
        raise PlanningError(f"cannot evaluate {type(f).__name__} in a plan check")

    def effects(
        self,
        f: Formula | None,
        state: set[Fact] | frozenset[Fact],
        binding: Binding,
        adds: set[Fact],
        deletes: set[Fact],
    ) -> None:
        """Collect the facts f adds and deletes in state (conditions read in state)."""
        if f is None or isinstance(f, Increase):
            return
        if isinstance(f, Atom):
            adds.add((f.predicate, *(binding.get(a, a) for a in f.args)))
        elif isinstance(f, Not):
            atom = f.arg
            if not isinstance(atom, Atom):
                raise PlanningError(f"cannot apply the negation of {type(atom).__name__}")
            deletes.add((atom.predicate, *(binding.get(a, a) for a in atom.args)))
        elif isinstance(f, And):
            for part in f.parts:
                self.effects(part, state, binding, adds, deletes)
        elif isinstance(f, When):
            if self.holds(f.condition, state, binding):
                self.effects(f.effect, state, binding, adds, deletes)
        elif isinstance(f, Forall):
            for b in self._bindings(f.variables, binding):
                self.effects(f.body, state, b, adds, deletes)
        else:
            raise PlanningError(f"cannot apply {type(f).__name__} in a plan check")


def _strata(rules: tuple[Derived, ...]) -> tuple[tuple[Derived, ...], ...] | None:
    """Return the derived predicates' rules by stratum, or None when they are not stratified.

    A predicate's stratum is at least that of every derived predicate its definition reads,
    and above that of every one it reads under a negation (or as an implication's condition).
    """
    heads = {d.head.name for d in rules}
    reads: dict[str, set[tuple[str, bool]]] = {name: set() for name in heads}
    for d in rules:
        stack: list[tuple[Formula, bool]] = [(d.body, True)]
        while stack:
            node, positive = stack.pop()
            if isinstance(node, Atom):
                if node.predicate in heads:
                    reads[d.head.name].add((node.predicate, positive))
            elif isinstance(node, Not):
                stack.append((node.arg, not positive))
            elif isinstance(node, And | Or):
                stack.extend((p, positive) for p in node.parts)
            elif isinstance(node, Imply):
                stack.extend(((node.condition, not positive), (node.consequence, positive)))
            elif isinstance(node, Exists | Forall):
                stack.append((node.body, positive))
    level = dict.fromkeys(heads, 0)
    for _ in range(len(heads) + 1):
        changed = False
        for name, read in reads.items():
            for other, positive in read:
                need = level[other] + (0 if positive else 1)
                if level[name] < need:
                    level[name] = need
                    changed = True
        if not changed:
            return tuple(
                tuple(d for d in rules if level[d.head.name] == n)
                for n in sorted(set(level.values()))
            )
    return None


def _in_fragment(domain: Domain) -> bool:
    """Return True when the domain's actions and derived predicates are in the fragment."""
    derived = [x for d in domain.derived for x in d.head.parameters]
    if any(x.is_either for x in derived) or not all(_plain_formula(d.body) for d in domain.derived):
        return False
    names = [*domain.constants, *(p for a in domain.actions for p in a.parameters)]
    names += [p for pred in domain.predicates for p in pred.parameters]
    if any(n.is_either for n in names):
        return False
    return all(_plain_formula(a.precondition) and _plain_effect(a.effect) for a in domain.actions)


def _literals(f: Formula) -> Iterator[tuple[bool, Atom]]:
    """Yield the (positive, atom) literals of f's conjunctions (no '=', nothing nested deeper)."""
    if isinstance(f, Atom):
        if f.predicate != "=":
            yield True, f
    elif isinstance(f, Not):
        if isinstance(f.arg, Atom) and f.arg.predicate != "=":
            yield False, f.arg
    elif isinstance(f, And):
        for part in f.parts:
            yield from _literals(part)


def _plain_formula(f: Formula | None) -> bool:
    """Return True when f uses only atoms, =, not, and, or, imply, exists and forall."""
    if f is None or isinstance(f, Atom):
        return True
    if isinstance(f, Not):
        return _plain_formula(f.arg)
    if isinstance(f, And | Or):
        return all(_plain_formula(p) for p in f.parts)
    if isinstance(f, Imply):
        return _plain_formula(f.condition) and _plain_formula(f.consequence)
    if isinstance(f, Exists | Forall):
        return not any(v.is_either for v in f.variables) and _plain_formula(f.body)
    return False


def _plain_effect(f: Formula | None) -> bool:
    """Return True when f is made of literals, when, forall and total-cost increases."""
    if f is None:
        return True
    if isinstance(f, Atom):
        return f.predicate != "="
    if isinstance(f, Not):
        return isinstance(f.arg, Atom) and f.arg.predicate != "="
    if isinstance(f, And):
        return all(_plain_effect(p) for p in f.parts)
    if isinstance(f, When):
        return _plain_formula(f.condition) and _plain_effect(f.effect)
    if isinstance(f, Forall):
        return not any(v.is_either for v in f.variables) and _plain_effect(f.body)
    if isinstance(f, Increase):
        return f.target.name == "total-cost"
    return False
