"""The planner: one facade over Fast Downward, straight to its parts or through unified-planning.

Two backends run the same searches and check every plan:

``"direct"`` (the default)
    Fast Downward's own translator, imported once in a process that imports nothing
    else, pipes its SAS+ task to the search binary, with the search configurations of
    ``fast-downward`` (``lama-first``) and ``fast-downward-opt`` (A* with LM-cut). A
    :class:`Planner` keeps that process warm between calls, which is what replanning
    wants; a one-shot call starts it while the task is prepared. Translating and
    searching from scratch on every call keeps it sound: nothing of an earlier task is
    reused but the imported code. A translator that runs out of time is killed and
    restarted on the next call, so the time limit holds for translation as well as for
    search.

``"unified-planning"``
    ``OneshotPlanner(name="fast-downward")``, or ``fast-downward-opt`` with a
    plan-length metric when the problem has none, so that optimality is reported. Each
    call writes the task, starts Fast Downward's driver, which starts the translator and
    then the search.

Every plan is checked before it is returned. For STRIPS and ADL tasks (the kitchen's
fragment) the check runs on groundsym's planner-side trees with unified-planning's
``SequentialPlanValidator`` semantics (:class:`groundsym.pddl.semantics.Semantics`; a
test holds its verdicts to unified-planning's on many valid and invalid plans);
``validator="unified-planning"`` and every task outside that fragment use
unified-planning's ``PlanValidator`` on unified-planning's task, built straight from
groundsym's trees (the domain's part once per domain), or read by unified-planning's PDDL
reader where the trees are not covered. Outcomes are distinct: ``solved``,
``unsolvable``, ``timeout`` and ``error``, each with a message;
:meth:`PlanResult.raise_for_status` raises :class:`~groundsym.errors.UnsolvableError`,
:class:`~groundsym.errors.PlannerTimeoutError` or :class:`~groundsym.errors.PlanningError`
for the last three. Steps come back in the original names of the domain and problem
(through the PDDL layer's name map).
"""

from __future__ import annotations

import enum
import math
import tempfile
import time
from pathlib import Path
from typing import Any, Final, Literal

from groundsym.errors import (
    InputError,
    PlannerTimeoutError,
    PlanningError,
    UnsolvableError,
)
from groundsym.pddl import Domain, NameMap, Problem, for_planner, parse_domain, parse_problem
from groundsym.pddl.plan import PlanStep, read_plan
from groundsym.pddl.semantics import Semantics
from groundsym.records import field, record, replace

from . import fast_downward as fd
from .unified import SOLVED_STATUSES, NoEngineError, ReadError, Tasks


class Status(enum.StrEnum):
    """What became of a planner call."""

    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"
    ERROR = "error"


Backend = Literal["unified-planning", "direct"]
Validator = Literal["groundsym", "unified-planning"]

#: The backends a :class:`Planner` can use.
BACKENDS: Final = ("unified-planning", "direct")
#: The plan validators a :class:`Planner` can use.
VALIDATORS: Final = ("groundsym", "unified-planning")


@record
class PlanResult:
    """What the planner did: status, steps (original names), message, wall time (s), optimality.

    ``cost`` is the plan's cost (its length for unit-cost tasks) or None when unknown
    (the plan file then has no cost line);
    ``unit_cost`` says whether every action costs 1; ``engine`` names the planner used.
    """

    status: Status
    steps: tuple[PlanStep, ...] = ()
    message: str = ""
    seconds: float = 0.0
    optimal: bool = False
    cost: float | None = None
    unit_cost: bool = True
    engine: str = ""
    warnings: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        if self.status not in tuple(Status):
            raise ValueError(
                f"status must be solved, unsolvable, timeout or error, got {self.status!r}"
            )
        object.__setattr__(self, "status", Status(self.status))
        if self.status != Status.SOLVED and self.steps:
            raise ValueError(f"a {self.status} result has no steps")
        object.__setattr__(self, "steps", tuple(self.steps))
        object.__setattr__(self, "warnings", tuple(self.warnings))

    @property
    def solved(self) -> bool:
        """Return True when a valid plan was found."""
        return self.status == Status.SOLVED

    def raise_for_status(self) -> PlanResult:
        """Return self when solved; raise UnsolvableError, PlannerTimeoutError or PlanningError."""
        if self.status == Status.SOLVED:
            return self
        if self.status == Status.UNSOLVABLE:
            raise UnsolvableError(self.message)
        if self.status == Status.TIMEOUT:
            raise PlannerTimeoutError(self.message)
        raise PlanningError(self.message)

    def to_text(self) -> str:
        """Return the plan in the standard plan-file format: one ``(action arg ...)`` a line."""
        if self.status != Status.SOLVED:
            raise PlanningError(f"no plan to write: {self.message}")
        lines = [str(step) for step in self.steps]
        if self.cost is not None:  # no cost line rather than a wrong one
            shown = int(self.cost) if float(self.cost).is_integer() else self.cost
            lines.append(f"; cost = {shown} ({'unit' if self.unit_cost else 'general'} cost)")
        return "\n".join(lines) + "\n"


#: The longest time limit (s) a planner call takes: a week. A larger limit (``1e10``, as
#: good as none) is held to it, since the operating system's timers cannot wait longer.
MAX_SECONDS: Final = 7 * 24 * 3600.0


def _seconds(timeout: object) -> float:
    """Return a time limit given by the user: a positive number of seconds, at most a week."""
    if not isinstance(timeout, int | float) or not math.isfinite(timeout) or timeout <= 0:
        raise InputError(f"timeout must be a positive number of seconds, got {timeout!r}")
    return min(float(timeout), MAX_SECONDS)


class Planner:
    """A reusable Fast Downward planner; keep one for replanning (see the module docstring).

    ``optimal`` asks for an optimal plan (A* with LM-cut; plan length unless the task
    has action costs); ``timeout`` (s) bounds each call, translation and search
    together; ``backend`` is ``"direct"`` (default) or ``"unified-planning"``;
    ``validate`` checks every plan (on by default), with ``validator`` ``"groundsym"``
    (default: unified-planning's semantics on the trees, where the task is STRIPS/ADL)
    or ``"unified-planning"`` (its PlanValidator on every plan). ``translator`` is the
    direct backend's translator process when the caller launched it already
    (:meth:`executive.planning.fast_downward.Translator.launch`); the planner closes it.
    """

    def __init__(
        self,
        *,
        optimal: bool = False,
        timeout: float = 30.0,
        backend: Backend = "direct",
        validate: bool = True,
        validator: Validator = "groundsym",
        translator: fd.Translator | None = None,
    ) -> None:
        if backend not in BACKENDS:
            raise InputError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
        if validator not in VALIDATORS:
            raise InputError(f"validator must be one of {', '.join(VALIDATORS)}, got {validator!r}")
        self.optimal = optimal
        self.timeout = _seconds(timeout)
        self.backend: Backend = backend
        self.validate = validate
        self.validator: Validator = validator
        self._semantics: Semantics | None = None
        self._tasks = Tasks()
        self._trees: tuple[Domain, Problem] | None = None
        self._translator: fd.Translator | None = translator

    @property
    def engine(self) -> str:
        """Return the name of the engine this planner runs."""
        name = "fast-downward-opt" if self.optimal else "fast-downward"
        return name if self.backend == "unified-planning" else f"{name} (direct)"

    def __enter__(self) -> Planner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the warm translator process, if any."""
        if self._translator is not None:
            self._translator.close()
            self._translator = None

    def unified_planning_problem(self, domain: Domain, problem: Problem) -> tuple[Any, NameMap]:
        """Return (unified-planning's problem, name map) for a domain and problem.

        The problem speaks the planner-side names (``NameMap`` maps them back); it is the
        task this planner validates against, built from the trees with the domain's part
        kept between calls, so a simulator for monitoring costs no parsing.
        """
        task = for_planner(domain, problem)
        self._trees = (
            None if task.domain is None or task.problem is None else (task.domain, task.problem)
        )
        try:
            up_problem = self._read(task.domain_text, task.problem_text)
        except ReadError as exc:
            raise PlanningError(_read_message(exc)) from None
        finally:
            self._trees = None
        return up_problem, task.names

    def warm_up(self) -> None:
        """Start what the backend keeps between calls (the translator process, the reader)."""
        self._tasks.warm_up()
        if self.backend == "direct":
            self._translator = self._translator or fd.Translator()
            if not self._translator.running:
                self._translator.start(time.monotonic() + max(self.timeout, 10.0))

    def solve(
        self, domain: Domain, problem: Problem, *, timeout: float | None = None
    ) -> PlanResult:
        """Return the result of planning for a parsed domain and problem (original names)."""
        start = time.monotonic()
        limit = self._limit(timeout)
        task = for_planner(domain, problem, inline_derived=self.backend != "direct")
        names = task.names
        said = tuple(str(w) for w in task.warnings)
        trees = None if task.domain is None or task.problem is None else (task.domain, task.problem)
        result = self._run(task.domain_text, task.problem_text, start, limit, trees)
        return replace(
            result,
            steps=tuple(PlanStep(*names.step(s.action, s.args)) for s in result.steps),
            warnings=said + result.warnings,
        )

    def solve_text(
        self, domain_text: str, problem_text: str, *, timeout: float | None = None
    ) -> PlanResult:
        """Return the result of planning for PDDL texts that unified-planning can read."""
        return self._run(domain_text, problem_text, time.monotonic(), self._limit(timeout))

    def _limit(self, timeout: float | None) -> float:
        return self.timeout if timeout is None else _seconds(timeout)

    def _run(
        self,
        domain_text: str,
        problem_text: str,
        start: float,
        limit: float,
        trees: tuple[Domain, Problem] | None = None,
    ) -> PlanResult:
        self._trees = trees
        deadline = start + limit
        try:
            if self.backend == "direct":
                result = self._solve_direct(domain_text, problem_text, deadline, limit)
            else:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError
                result = self._solve_up(domain_text, problem_text, left, limit)
        except TimeoutError:
            result = self._result(Status.TIMEOUT, _timeout_message(limit))
        return replace(result, seconds=time.monotonic() - start)

    def _result(self, status: Status, message: str) -> PlanResult:
        return PlanResult(status, message=message, engine=self.engine)

    def _read(self, domain_text: str, problem_text: str) -> Any:
        """Return unified-planning's problem for the texts (ReadError when it cannot be made)."""
        return self._tasks.read(domain_text, problem_text, self._trees)

    def _checker(
        self, domain_text: str, problem_text: str, *, fallback: bool = False
    ) -> tuple[Semantics, Problem] | None:
        """Return (semantics, planner-side problem) when groundsym's validator applies.

        ``fallback``: asked because unified-planning's validator cannot take the task.
        """
        if self.validator != "groundsym" and not fallback:
            return None
        trees = self._trees
        if trees is None:
            try:
                trees = (
                    parse_domain(domain_text, check=False),
                    parse_problem(problem_text, check=False),
                )
            except InputError:
                return None
            self._trees = trees
        domain, problem = trees
        kept = self._semantics
        if kept is None or (kept.domain is not domain and kept.domain != domain):
            kept = self._semantics = Semantics(domain)
        return (kept, problem) if kept.supports(problem) else None

    # -- unified-planning's OneshotPlanner ------------------------------------------------

    def _solve_up(
        self, domain_text: str, problem_text: str, left: float, limit: float
    ) -> PlanResult:
        from .unified import cost_of, has_action_costs, solve_oneshot, steps_of, validate_plan

        try:
            problem = self._read(domain_text, problem_text)
        except ReadError as exc:
            return self._result(Status.ERROR, _read_message(exc))
        try:
            answer = solve_oneshot(problem, optimal=self.optimal, left=left)
        except NoEngineError as exc:
            return self._result(Status.ERROR, _no_planner_message(str(exc)))
        status = answer.status
        if status in SOLVED_STATUSES:
            steps = steps_of(answer.plan)
            said: tuple[str, ...] = ()
            if self.validate:
                checker = self._checker(domain_text, problem_text)
                if checker is not None:
                    reason = checker[0].validate(checker[1], steps)
                else:
                    try:
                        reason = validate_plan(problem, answer.plan)
                    except NoEngineError as exc:
                        checker = self._checker(domain_text, problem_text, fallback=True)
                        if checker is None:
                            return self._result(Status.ERROR, _no_validator_message(str(exc)))
                        said = (_fallback_warning(str(exc)),)
                        reason = checker[0].validate(checker[1], steps)
                if reason is not None:
                    return self._result(Status.ERROR, _invalid_message(reason, checker is not None))
            return PlanResult(
                Status.SOLVED,
                steps,
                message=f"found a plan of {len(steps)} steps",
                optimal=status == "SOLVED_OPTIMALLY",
                cost=cost_of(problem, answer.plan),
                unit_cost=not has_action_costs(problem),
                engine=self.engine,
                warnings=answer.warnings + said,
            )
        if status == "UNSOLVABLE_PROVEN":
            return self._result(Status.UNSOLVABLE, _UNSOLVABLE)
        if status == "UNSOLVABLE_INCOMPLETELY":
            return self._result(Status.UNSOLVABLE, _INCOMPLETE)
        if status == "TIMEOUT":
            return self._result(Status.TIMEOUT, _timeout_message(limit))
        if status == "MEMOUT":
            return self._result(Status.ERROR, _MEMOUT)
        if status == "UNSUPPORTED_PROBLEM":
            return self._result(Status.ERROR, self._unsupported(answer.log))
        return self._result(Status.ERROR, _crash_message(status, answer.log))

    # -- the warm translator and the search binary ---------------------------------------

    def _solve_direct(
        self, domain_text: str, problem_text: str, deadline: float, limit: float
    ) -> PlanResult:
        self._translator = self._translator or fd.Translator()
        self._translator.send(domain_text, problem_text, deadline)
        # The validator gets ready while the translator works on the task: groundsym's
        # (on the trees), or unified-planning's task read for its PlanValidator.
        problem: Any = None
        read_error: ReadError | None = None
        said: tuple[str, ...] = ()
        checker = self._checker(domain_text, problem_text) if self.validate else None
        if self.validate and checker is None and self._trees and self._trees[0].derived:
            # unified-planning takes no derived predicates; Fast Downward got them as written
            checker = self._checker(domain_text, problem_text, fallback=True)
            if checker is not None:
                said = (_fallback_warning("it takes no derived predicates"),)
        if self.validate and checker is None:
            try:
                problem = self._read(domain_text, problem_text)
            except ReadError as exc:
                checker = self._checker(domain_text, problem_text, fallback=True)
                if checker is None:
                    read_error = exc
                else:
                    said = (_fallback_warning(f"it cannot read the task: {exc}"),)
        answer = self._translator.receive(deadline)
        if not answer["ok"]:
            lines = str(answer.get("message", "")).splitlines()
            message = "; ".join(line.strip(" \t->") for line in lines if line.strip(" \t->"))
            return self._result(
                Status.ERROR, f"Fast Downward's translator rejected the task: {message}"
            )
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError
        search = fd.OPTIMAL_SEARCH if self.optimal else fd.SATISFICING_SEARCH
        with tempfile.TemporaryDirectory(prefix="groundsym-plan-") as folder:
            plan_file = Path(folder) / "plan"
            command = [str(fd.search_binary()), "--search", search, "--internal-plan-file", "plan"]
            code, log = fd.run_search(command, answer["sas"], folder, left)
            plan_text = plan_file.read_text(encoding="utf-8") if plan_file.exists() else None
        if code in fd.SOLVED and plan_text is not None:
            steps = read_plan(plan_text)
            match = fd.COST_LINE.search(plan_text)
            cost = float(match.group(1)) if match else float(len(steps))
            unit = match.group(2) == "unit" if match else True
            if checker is not None:
                reason = checker[0].validate(checker[1], steps)
                if reason is not None:
                    return self._result(Status.ERROR, _invalid_message(reason, True))
            elif self.validate:
                if read_error is not None:
                    return self._result(Status.ERROR, _read_message(read_error))
                from .unified import to_up_plan, validate_plan

                ours = False
                try:
                    reason = validate_plan(problem, to_up_plan(problem, steps))
                except NoEngineError as exc:
                    fallback = self._checker(domain_text, problem_text, fallback=True)
                    if fallback is None:
                        return self._result(Status.ERROR, _no_validator_message(str(exc)))
                    said = (_fallback_warning(str(exc)),)
                    reason, ours = fallback[0].validate(fallback[1], steps), True
                if reason is not None:
                    return self._result(Status.ERROR, _invalid_message(reason, ours))
            return PlanResult(
                Status.SOLVED,
                steps,
                message=f"found a plan of {len(steps)} steps",
                optimal=self.optimal,
                cost=cost,
                unit_cost=unit,
                engine=self.engine,
                warnings=said,
            )
        if code in fd.UNSOLVABLE:
            return self._result(Status.UNSOLVABLE, _UNSOLVABLE)
        if code in fd.INCOMPLETE:
            return self._result(Status.UNSOLVABLE, _UNSOLVABLE if self.optimal else _INCOMPLETE)
        if code in fd.OUT_OF_TIME or code == -24:  # -24: killed by SIGXCPU
            return self._result(Status.TIMEOUT, _timeout_message(limit))
        if code in fd.OUT_OF_MEMORY:
            return self._result(Status.ERROR, _MEMOUT)
        if code == fd.UNSUPPORTED:
            return self._result(Status.ERROR, self._unsupported(log))
        return self._result(Status.ERROR, _crash_message(f"exit code {code}", log))

    def _unsupported(self, log: str) -> str:
        """Return the message for a task the chosen search cannot take."""
        said = [line.strip() for line in log.splitlines() if "not support" in line]
        reason = f" ({said[0].rstrip('!.')})" if said else ""
        if self.optimal:
            return (
                f"Fast Downward's optimal search (A* with LM-cut) cannot take this task{reason}; "
                "ask for a plan that need not be optimal"
            )
        return f"Fast Downward's search cannot take this task{reason}; simplify the domain"


_UNSOLVABLE = "the problem has no plan: Fast Downward proved the goal unreachable"
_INCOMPLETE = (
    "the problem has no plan: Fast Downward searched every reachable state it considers "
    "without reaching the goal (an optimal search is complete)"
)
_MEMOUT = "Fast Downward ran out of memory; simplify the problem or give it more memory"


def _timeout_message(limit: float) -> str:
    return (
        f"no plan within the time limit of {limit:g} s; "
        "raise the planner's time limit or simplify the problem"
    )


def _read_message(exc: Exception) -> str:
    return f"unified-planning cannot read the task: {exc}"


def _fallback_warning(reason: str) -> str:
    return (
        f"unified-planning's plan validator cannot take this task: {reason}; "
        "the plan was checked by groundsym's validator instead"
    )


def _no_validator_message(reason: str) -> str:
    return (
        "the plan cannot be checked: unified-planning's plan validator cannot take this "
        f"task ({reason}), nor can groundsym's"
    )


def _no_planner_message(reason: str) -> str:
    return (
        f"unified-planning has no planner for this task: {reason}; plan with Fast Downward directly"
    )


def _invalid_message(reason: str, ours: bool) -> str:
    who = "groundsym's" if ours else "unified-planning's"
    return f"Fast Downward returned a plan that {who} validator rejects ({reason})"


def _crash_message(what: str, log: str) -> str:
    lines = [line for line in log.strip().splitlines() if line.strip()]
    tail = "; ".join(lines[-3:]) if lines else "no output"
    return f"Fast Downward failed ({what}): {tail}"


def plan(
    domain: Domain,
    problem: Problem,
    *,
    optimal: bool = False,
    timeout: float = 30.0,
    backend: Backend = "direct",
) -> PlanResult:
    """Return the result of planning once for a parsed domain and problem (original names)."""
    with Planner(optimal=optimal, timeout=timeout, backend=backend) as planner:
        return planner.solve(domain, problem)


def plan_text(
    domain_text: str,
    problem_text: str,
    *,
    optimal: bool = False,
    timeout: float = 30.0,
    backend: Backend = "direct",
) -> PlanResult:
    """Return the result of planning once for PDDL texts unified-planning can read."""
    with Planner(optimal=optimal, timeout=timeout, backend=backend) as planner:
        return planner.solve_text(domain_text, problem_text)
