"""The planner's task: the compilers composed, in the order that keeps plans readable back.

Fast Downward reads files that unified-planning's PDDL reader rejects. :func:`for_planner`
rewrites a checked domain and problem so that both read them, and says how to read the
plan back: derived predicates inlined (:mod:`.derived`), repeated declarations given once
(:mod:`.repeats`), either types compiled away (:mod:`.either`), predicate types widened to
their uses (:mod:`.widen`), what the planner needs no more of dropped (:mod:`.tidy`), and
names unified-planning cannot take together renamed (:mod:`.names`). Fast Downward reads
derived predicates itself, recursive ones too: with ``inline_derived=False`` (the direct
backend's task) a domain with derived predicates is given to it as written, with only
repeats and requirements it does not know dropped, in its own names.
"""

from __future__ import annotations

from groundsym.records import field, record

from ..ast import Diagnostic, Domain, Problem
from ..writer import write_domain, write_problem
from . import derived as _derived
from .either import compile_either
from .names import NameMap, choose_names, frozen_names, rename, renaming_warnings
from .repeats import drop_repeats
from .tidy import tidy
from .widen import widen_predicates


@record
class PlannerTask:
    """The texts to give the planner, the trees they were written from, and the name map."""

    domain_text: str
    problem_text: str
    names: NameMap
    warnings: tuple[Diagnostic, ...] = ()
    domain: Domain | None = field(default=None, compare=False, repr=False)
    problem: Problem | None = field(default=None, compare=False, repr=False)


def for_planner(domain: Domain, problem: Problem, *, inline_derived: bool = True) -> PlannerTask:
    """Return the planner's texts for domain and problem, with the names to map plans back.

    ``inline_derived`` (for unified-planning, which takes no ``:derived``) replaces
    derived predicates by their definitions and refuses recursive ones; without it they
    stay for Fast Downward, which reads them.
    """
    warnings = [*domain.warnings, *problem.warnings]
    if domain.derived and not inline_derived:
        kept_domain, kept_problem = tidy(*drop_repeats(domain, problem))
        return PlannerTask(
            write_domain(kept_domain),
            write_problem(kept_problem),
            NameMap(),
            tuple(warnings),
            kept_domain,
            kept_problem,
        )
    if domain.derived:
        warnings.append(_derived.inlined_warning(domain))
        domain, problem = _derived.inline_derived(domain, problem)
    domain, problem = drop_repeats(domain, problem)
    # names are chosen before either copies are made, so that copies avoid them
    renaming = choose_names(domain, problem)
    warnings.extend(renaming_warnings(renaming, warnings, domain.path))
    either = compile_either(domain, problem, renaming.taken)
    widened = widen_predicates(either.domain, either.problem)
    warnings.extend(widened.warnings)
    for key, lca in either.supertypes:
        warnings.append(
            Diagnostic(
                f"(either {' '.join(key)}) is given to the planner as its common supertype {lca!r}",
                domain.path,
            )
        )
    for copy, original in either.copies.items():
        warnings.append(
            Diagnostic(
                f"action {original!r} is given to the planner as {copy!r} (one copy per type "
                "of its either parameters)",
                domain.path,
            )
        )
    new_domain, new_problem = rename(*tidy(widened.domain, either.problem), renaming)
    back = renaming.names()
    names = NameMap(
        actions=frozen_names({**back.actions, **either.copies}),
        predicates=back.predicates,
        types=back.types,
        objects=back.objects,
    )
    return PlannerTask(
        write_domain(new_domain),
        write_problem(new_problem),
        names,
        tuple(warnings),
        new_domain,
        new_problem,
    )
