"""``(either a b)`` types compiled away for the planner.

An either type becomes the nearest common supertype of a and b where that is sound
(every object of that supertype is an a or a b); otherwise an action gets one copy per
type (``take-cup``, ``take-plate``, mapped back to ``take``) and a quantifier one per
type (exists: or, forall: and). Predicates simply take the supertype: their types only
say which atoms can hold. Either constants and objects are refused.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from itertools import product
from types import MappingProxyType

from groundsym.records import field, record, replace

from ..ast import (
    OBJECT,
    Action,
    And,
    Atom,
    Domain,
    Exists,
    Forall,
    Formula,
    FunctionTerm,
    Imply,
    Not,
    Or,
    Problem,
    TypedName,
    When,
)
from .hierarchy import TypeTree
from .names import fresh_name
from .rewrite import map_formula
from .unsupported import refuse

#: At most this many copies of one action for its either parameters.
MAX_COPIES = 16


@record
class EitherCompiled:
    """A task without either types, what each either became, and each action copy's original."""

    domain: Domain
    problem: Problem
    #: each either type met (its types) and the common supertype it became, in order met
    supertypes: tuple[tuple[tuple[str, ...], str], ...] = ()
    #: planner-side copy of an action with either parameters -> the original action
    copies: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))


def compile_either(domain: Domain, problem: Problem, taken: Iterable[str]) -> EitherCompiled:
    """Return domain and problem without either types; action copies get names not in taken."""
    compiler = _Compiler(domain, problem, set(taken))
    new_domain = compiler.run_domain()
    new_problem = compiler.run_problem()
    return EitherCompiled(
        new_domain,
        new_problem,
        tuple(compiler.compiled.items()),
        MappingProxyType(dict(compiler.copies)),
    )


def _same(a: Atom) -> Atom:
    return a


def _same_term(e: FunctionTerm) -> FunctionTerm:
    return e


class _Compiler:
    """One pass over a domain and problem; records what it compiled, in order."""

    def __init__(self, domain: Domain, problem: Problem, taken: set[str]) -> None:
        self.domain = domain
        self.problem = problem
        self.taken = taken
        self.tree = TypeTree.of(domain)
        declared = [*domain.constants, *problem.objects]
        self.object_types = {o.name: o.types for o in declared}
        self.compiled: dict[tuple[str, ...], str] = {}
        self.copies: dict[str, str] = {}

    def _outside(self, key: tuple[str, ...]) -> tuple[str, list[str]]:
        """The common supertype of key, and the objects of it that are of none of key."""
        ancestors = self.tree.ancestors
        lca = self.tree.common(key)
        outside = [
            name
            for name, types in self.object_types.items()
            if lca in ancestors(types[0] if types else OBJECT)
            and not any(m in ancestors(types[0] if types else OBJECT) for m in key)
        ]
        return lca, outside

    def _needs_split(self, tn: TypedName) -> bool:
        return tn.is_either and bool(self._outside(tn.types)[1])

    def _split_quantifiers(self, f: Formula) -> Formula:
        """An either variable whose supertype is unsound becomes one quantifier per type."""
        if isinstance(f, Exists | Forall):
            body = self._split_quantifiers(f.body)
            for i, v in enumerate(f.variables):
                if not self._needs_split(v):
                    continue
                copies = tuple(
                    self._split_quantifiers(
                        replace(
                            f,
                            variables=(
                                *f.variables[:i],
                                replace(v, types=(t,)),
                                *f.variables[i + 1 :],
                            ),
                            body=body,
                        )
                    )
                    for t in v.types
                )
                return Or(copies, pos=f.pos) if isinstance(f, Exists) else And(copies, pos=f.pos)
            return replace(f, body=body)
        if isinstance(f, Not):
            return replace(f, arg=self._split_quantifiers(f.arg))
        if isinstance(f, And | Or):
            return replace(f, parts=tuple(self._split_quantifiers(p) for p in f.parts))
        if isinstance(f, Imply):
            return replace(
                f,
                condition=self._split_quantifiers(f.condition),
                consequence=self._split_quantifiers(f.consequence),
            )
        if isinstance(f, When):
            return replace(
                f,
                condition=self._split_quantifiers(f.condition),
                effect=self._split_quantifiers(f.effect),
            )
        return f

    def split_action(self, a: Action) -> list[Action]:
        """One copy of a per combination of the types of its unsound either parameters."""
        split = [i for i, x in enumerate(a.parameters) if self._needs_split(x)]
        if not split:
            return [a]
        combinations = list(product(*(a.parameters[i].types for i in split)))
        if len(combinations) > MAX_COPIES:
            x = a.parameters[split[0]]
            raise refuse(
                self.domain,
                f"action {a.name!r} would need {len(combinations)} copies to give its either "
                f"parameters to the planner (at most {MAX_COPIES}); declare common types "
                "for them",
                x.pos,
            )
        copies = []
        for combination in combinations:
            params = list(a.parameters)
            for i, t in zip(split, combination, strict=True):
                params[i] = replace(params[i], types=(t,))
            name = fresh_name(a.name, "-".join(combination), self.taken)
            self.copies[name] = a.name
            copies.append(replace(a, name=name, parameters=tuple(params)))
        return copies

    def _either(self, tn: TypedName, tree: Domain | Problem) -> str:
        key = tn.types
        lca, outside = self._outside(key)
        if outside:
            raise refuse(
                tree,
                f"cannot compile (either {' '.join(key)}) of {tn.name!r} for the planner: "
                f"their common supertype {lca!r} also has {outside[0]!r}, which is none of "
                f"them; declare a type for {' and '.join(key)} alone and use it instead",
                tn.pos,
            )
        self.compiled[key] = lca
        return lca

    def typed(self, tn: TypedName, tree: Domain | Problem) -> TypedName:
        if len(tn.types) > 1:
            return replace(tn, types=(self._either(tn, tree),))
        return tn

    def formula(self, f: Formula | None, tree: Domain | Problem) -> Formula | None:
        if f is None:
            return None
        f = self._split_quantifiers(f)
        return map_formula(f, _same, lambda tn: self.typed(tn, tree), _same_term)

    def _predicate_parameter(self, x: TypedName) -> TypedName:
        if not x.is_either:
            return x
        # a predicate's types only say which atoms can hold: the common supertype keeps
        # the same atoms true, sound or not
        base = self.tree.common(x.types)
        self.compiled[x.types] = base
        return replace(x, types=(base,))

    def run_domain(self) -> Domain:
        d = self.domain
        predicates = tuple(
            replace(p, parameters=tuple(self._predicate_parameter(x) for x in p.parameters))
            for p in d.predicates
        )
        functions = tuple(
            replace(f, parameters=tuple(self.typed(x, d) for x in f.parameters))
            for f in d.functions
        )
        actions = tuple(
            replace(
                a,
                parameters=tuple(self.typed(x, d) for x in a.parameters),
                precondition=self.formula(a.precondition, d),
                effect=self.formula(a.effect, d),
            )
            for original in d.actions
            for a in self.split_action(original)
        )
        for c in d.constants:
            if c.is_either:
                raise refuse(
                    d, f"constant {c.name!r} has an either type: give it a single type", c.pos
                )
        return replace(d, predicates=predicates, functions=functions, actions=actions)

    def run_problem(self) -> Problem:
        p = self.problem
        for o in p.objects:
            if o.is_either:
                raise refuse(
                    p, f"object {o.name!r} has an either type: give it a single type", o.pos
                )
        return replace(p, goal=self.formula(p.goal, p))
