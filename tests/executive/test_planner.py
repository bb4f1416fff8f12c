"""The planner: both backends, every outcome, original names, validation, the plan file.

Each Fast Downward call takes about 0.1-0.2 s, so the calls are few and shared.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from executive.planning import Planner, PlanResult, Status, plan
from executive.planning.unified import to_up_plan, validate_plan
from groundsym.errors import InputError, PlannerTimeoutError, PlanningError, UnsolvableError
from groundsym.pddl import Domain, Problem, for_planner, load_domain, load_problem
from groundsym.pddl.plan import PlanStep, read_plan
from groundsym.pddl.semantics import Semantics

ROOT = Path(__file__).parents[2]
DATA = ROOT / "tests" / "data" / "planning"


@pytest.fixture(scope="module")
def domain() -> Domain:
    return load_domain(ROOT / "domains" / "kitchen.pddl")


@pytest.fixture(scope="module")
def set_table(domain: Domain) -> Problem:
    return load_problem(ROOT / "problems" / "set-table-1.pddl", domain)


def achieves_goal(steps: tuple[PlanStep, ...], problem: Problem) -> bool:
    """Replay the kitchen's at-facts along the plan (pickup deletes, putdown adds)."""
    at = {a.args[0]: a.args[1] for a in problem.facts() if a.predicate == "at"}
    for step in steps:
        if step.action == "pickup":
            del at[step.args[0]]
        elif step.action == "putdown":
            at[step.args[0]] = step.args[1]
    return all(at.get(x) == "table" for x in ("cup-1", "plate-1", "knife-1", "milk-1"))


def test_both_backends_find_valid_plans_in_the_original_names(
    domain: Domain, set_table: Problem
) -> None:
    results = {}
    for backend in ("unified-planning", "direct"):
        with Planner(backend=backend) as planner:
            results[backend] = planner.solve(domain, set_table)
    for result in results.values():
        assert result.status == "solved" and not result.optimal
        # the planner got `open` and `hand` renamed; the plan speaks the file's names
        assert PlanStep("open", ("fridge", "hand")) in result.steps
        assert achieves_goal(result.steps, set_table)
        assert result.cost == len(result.steps)
        assert any("unified-planning refuses" in w for w in result.warnings)
    assert results["direct"].steps == results["unified-planning"].steps  # same search


def test_optimal_plans_report_optimality(domain: Domain) -> None:
    problem = load_problem(ROOT / "problems" / "stow-away-2.pddl", domain)
    satisficing = plan(domain, problem, backend="direct")
    for backend in ("unified-planning", "direct"):
        result = plan(domain, problem, optimal=True, backend=backend)  # type: ignore[arg-type]
        assert result.status == "solved" and result.optimal
        assert len(result.steps) <= len(satisficing.steps)
        assert result.engine.startswith("fast-downward-opt")


def test_unsolvable_problems_are_told_apart_from_errors(domain: Domain) -> None:
    problem = load_problem(DATA / "no-hand.pddl", domain)
    result = plan(domain, problem, backend="direct")
    assert result.status == "unsolvable" and result.steps == ()
    assert result.status is Status.UNSOLVABLE and f"{result.status}" == "unsolvable"
    with pytest.raises(UnsolvableError) as error:
        result.raise_for_status()
    assert str(error.value) == "the problem has no plan: Fast Downward proved the goal unreachable"
    assert error.value.exit_code == 3


def test_the_time_limit_holds_and_the_planner_recovers(domain: Domain, set_table: Problem) -> None:
    with Planner(backend="direct", timeout=30.0) as planner:
        late = planner.solve(domain, set_table, timeout=0.005)
        assert late.status == "timeout"
        assert late.message == (
            "no plan within the time limit of 0.005 s; "
            "raise the planner's time limit or simplify the problem"
        )
        with pytest.raises(PlannerTimeoutError):
            late.raise_for_status()
        # the translator that ran out of time was stopped; the next call starts another
        assert planner.solve(domain, set_table).status == "solved"


def test_a_planner_kept_for_replanning_follows_the_changed_state(domain: Domain) -> None:
    text = (ROOT / "problems" / "set-table-1.pddl").read_text()
    moved = text.replace("(at milk-1 fridge)", "(at milk-1 table)")
    with Planner(backend="direct") as planner:
        first = planner.solve(domain, load_problem(ROOT / "problems" / "set-table-1.pddl", domain))
        second = planner.solve_text(*texts(domain, moved))
    assert len(second.steps) == len(first.steps) - 3  # no open fridge, pickup and putdown milk
    assert second.status == "solved"


def texts(domain: Domain, problem_text: str) -> tuple[str, str]:
    from groundsym.pddl import parse_problem

    task = for_planner(domain, parse_problem(problem_text, domain=domain))
    return task.domain_text, task.problem_text


def test_the_validator_rejects_a_plan_that_does_not_reach_the_goal(
    domain: Domain, set_table: Problem
) -> None:
    planner = Planner()
    task = for_planner(domain, set_table)
    problem = planner._read(task.domain_text, task.problem_text)
    names = {o.name for o in problem.all_objects}
    hand = next(n for n in names if n.startswith("hand"))
    short = (PlanStep("pickup", ("cereal-1", "shelf", hand)),)
    assert validate_plan(problem, to_up_plan(problem, short)) is not None
    with pytest.raises(PlanningError) as error:
        to_up_plan(problem, (PlanStep("fly", ("cup-1",)),))
    assert str(error.value) == "the plan names an unknown action 'fly'"


def test_a_task_the_translator_rejects_is_an_error_with_its_reason(domain: Domain) -> None:
    with Planner(backend="direct", validate=False) as planner:
        result = planner.solve_text(
            "(define (domain d) (:predicates (p)))", "(define (problem q) (:domain d) (:goal (r)))"
        )
    assert result.status == "error"
    assert result.message == (
        "Fast Downward's translator rejected the task: Parsing problem; Expected a non-empty "
        "block starting with any of the following words: :requirements, :objects, :init; "
        "Got: (:goal (r))"
    )
    with pytest.raises(PlanningError) as error:
        result.raise_for_status()
    assert error.value.exit_code == 5


def test_plan_files_are_written_and_read_in_the_standard_format() -> None:
    steps = (PlanStep("open", ("fridge", "hand")), PlanStep("pickup", ("milk-1", "fridge", "hand")))
    result = PlanResult("solved", steps, cost=2.0)
    text = result.to_text()
    assert text == "(open fridge hand)\n(pickup milk-1 fridge hand)\n; cost = 2 (unit cost)\n"
    assert read_plan(text) == steps
    with pytest.raises(PlanningError) as error:
        read_plan("(open fridge hand)\nopen fridge\n")
    assert str(error.value) == "plan line 2: expected '(action arg ...)', got 'open fridge'"
    with pytest.raises(ValueError, match="a timeout result has no steps"):
        PlanResult("timeout", steps)
    with pytest.raises(InputError, match="backend must be one of unified-planning, direct"):
        Planner(backend="lama")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="timeout must be a positive number of seconds, got 0"):
        Planner(timeout=0)
    with pytest.raises(ValueError, match="status must be solved, unsolvable, timeout or error"):
        PlanResult("done")  # type: ignore[arg-type]


PDDL_DATA = ROOT / "tests" / "data" / "pddl"
PAIRS = [
    *((ROOT / "domains" / "kitchen.pddl", p) for p in sorted((ROOT / "problems").glob("*.pddl"))),
    *(
        (PDDL_DATA / f"{name}-domain.pddl", PDDL_DATA / f"{name}-problem.pddl")
        for name in ("adl", "constants", "regions", "untyped")
    ),
]


@pytest.mark.parametrize(("domain_path", "problem_path"), PAIRS, ids=lambda p: p.stem)
def test_the_task_built_from_the_trees_is_the_one_unified_planning_reads(
    domain_path: Path, problem_path: Path
) -> None:
    from executive.planning.unified import Tasks
    from executive.planning.unified_compiler import Compiler

    domain = load_domain(domain_path)
    task = for_planner(domain, load_problem(problem_path, domain))
    assert task.domain is not None and task.problem is not None
    built = Compiler().problem(task.domain, task.problem)
    read = Tasks().read_text(task.domain_text, task.problem_text)

    def described(problem: object) -> dict[str, object]:
        return {
            "types": sorted(f"{t} < {t.father}" for t in problem.user_types),  # type: ignore[attr-defined]
            "fluents": [str(f) for f in problem.fluents],  # type: ignore[attr-defined]
            "actions": [str(a) for a in problem.actions],  # type: ignore[attr-defined]
            "objects": sorted(str(o) for o in problem.all_objects),  # type: ignore[attr-defined]
            "init": {str(k): str(v) for k, v in problem.initial_values.items()},  # type: ignore[attr-defined]
            "goals": [str(g) for g in problem.goals],  # type: ignore[attr-defined]
            "metrics": [str(m) for m in problem.quality_metrics],  # type: ignore[attr-defined]
            "kind": problem.kind,  # type: ignore[attr-defined]
        }

    assert described(built) == described(read)


def test_action_costs_are_summed_from_static_fluents(domain: Domain) -> None:
    costs = load_domain(PDDL_DATA / "costs-domain.pddl")
    problem = load_problem(PDDL_DATA / "costs-problem.pddl", costs)
    result = plan(costs, problem, optimal=True)  # the cost comes from the plan file
    assert result.status == "solved" and result.optimal and not result.unit_cost
    assert result.to_text().endswith("; cost = 5 (general cost)\n")


def test_every_shipped_problem_solves(domain: Domain) -> None:
    problems = sorted((ROOT / "problems").glob("*.pddl"))
    assert {p.stem.rsplit("-", 1)[0] for p in problems} == {"set-table", "stow-away"}
    with Planner(backend="direct") as planner:  # one warm planner for all of them
        for path in problems:
            result = planner.solve(domain, load_problem(path, domain))
            assert result.status == "solved", (path.name, result.message)
            assert result.cost == len(result.steps)


def test_the_validated_task_is_offered_for_simulation(domain: Domain, set_table: Problem) -> None:
    from unified_planning.shortcuts import SequentialSimulator

    with Planner(backend="direct") as planner:
        result = planner.solve(domain, set_table)
        problem, names = planner.unified_planning_problem(domain, set_table)
    first = result.steps[0]  # (open cupboard hand) in the file's names
    action = names.to_planner("actions", first.action)
    args = [problem.object(names.to_planner("objects", a)) for a in first.args]
    with SequentialSimulator(problem) as simulator:
        state = simulator.apply(simulator.get_initial_state(), problem.action(action), args)
    assert state is not None  # the step applies in the task unified-planning validated


def test_a_task_the_optimal_search_cannot_take_says_so() -> None:
    adl = load_domain(PDDL_DATA / "adl-domain.pddl")
    problem = load_problem(PDDL_DATA / "adl-problem.pddl", adl)
    result = plan(adl, problem, optimal=True, backend="direct")
    assert result.status == "error"
    assert result.message == (
        "Fast Downward's optimal search (A* with LM-cut) cannot take this task "
        "(This configuration does not support axioms); ask for a plan that need not be optimal"
    )


def _up_failure(problem: object, steps: tuple[PlanStep, ...]) -> int | None:
    """Return None when unified-planning's PlanValidator accepts steps, else the failing step.

    The number is len(steps) + 1 when every step applies but the goal is not reached.
    """
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.shortcuts import PlanValidator

    plan = to_up_plan(problem, steps)
    with PlanValidator(problem_kind=problem.kind, plan_kind=plan.kind) as validator:  # type: ignore[attr-defined]
        result = validator.validate(problem, plan)
    if result.status == ValidationResultStatus.VALID:
        return None
    if result.inapplicable_action is not None:
        return len(result.trace)  # the trace holds the initial state and one per applied step
    return len(steps) + 1


def _random_step(
    rng: np.random.Generator, domain: Domain, members: dict[str, list[str]]
) -> PlanStep:
    """Return a well-typed ground step of a random action (what a planner could return)."""
    actions = [a for a in domain.actions if all(members[p.type] for p in a.parameters)]
    action = actions[int(rng.integers(len(actions)))]
    args = [members[p.type][int(rng.integers(len(members[p.type])))] for p in action.parameters]
    return PlanStep(action.name, tuple(args))


@pytest.mark.parametrize(
    ("domain_path", "problem_path"),
    [
        *(pair for pair in PAIRS if pair[1].stem not in ("set-table-2", "stow-away-1")),
        (PDDL_DATA / "costs-domain.pddl", PDDL_DATA / "costs-problem.pddl"),
    ],
    ids=lambda p: p.stem,
)
def test_the_tree_validator_agrees_with_unified_planning_on_valid_and_invalid_plans(
    domain_path: Path, problem_path: Path
) -> None:
    rng = np.random.default_rng(7)
    domain = load_domain(domain_path)
    problem = load_problem(problem_path, domain)
    task = for_planner(domain, problem)
    assert task.domain is not None and task.problem is not None
    side_domain, side_problem = task.domain, task.problem  # the planner-side names
    checker = Semantics(side_domain)
    assert checker.supports(side_problem)
    with Planner(validate=False) as planner:
        up_problem, _ = planner.unified_planning_problem(domain, problem)
        found = planner.solve_text(task.domain_text, task.problem_text).raise_for_status().steps
    typed = {c.name: c.type for c in side_domain.constants}
    typed.update((o.name, o.type) for o in side_problem.objects)
    members = {
        t: [o for o, own in typed.items() if side_domain.is_subtype(own, t)]
        for t in side_domain.type_names()
    }

    def applies(walk: tuple[PlanStep, ...], step: PlanStep) -> bool:
        failure = checker.failure(side_problem, (*walk, step))
        return failure is None or failure[0] > len(walk) + 1

    plans: list[tuple[PlanStep, ...]] = [found, ()]
    plans += [found[:cut] for cut in range(1, len(found))]  # the goal is not reached
    plans += [found[:i] + found[i + 1 :] for i in range(len(found))]  # a step left out
    plans += [  # two neighbouring steps swapped
        (*found[:i], found[i + 1], found[i], *found[i + 2 :]) for i in range(len(found) - 1)
    ]
    plans += [(*found[:-1], _random_step(rng, side_domain, members)) for _ in range(10)]
    for _ in range(40):  # random walks, mostly through steps that apply
        walk: tuple[PlanStep, ...] = ()
        for _ in range(int(rng.integers(1, 9))):
            candidates = [_random_step(rng, side_domain, members) for _ in range(30)]
            if rng.random() < 0.8:
                candidates = [c for c in candidates if applies(walk, c)] or candidates
            walk = (*walk, candidates[0])
        plans.append(walk)
    verdicts = []
    for steps in plans:
        ours = checker.failure(side_problem, steps)
        theirs = _up_failure(up_problem, steps)
        assert (None if ours is None else ours[0]) == theirs, (steps, ours, theirs)
        verdicts.append(theirs)
    # both kinds of plan were among them: valid ones, steps that do not apply, goals missed
    assert verdicts.count(None) >= 1
    assert sum(v is not None and v <= len(p) for v, p in zip(verdicts, plans, strict=True)) >= 5
    assert sum(v == len(p) + 1 for v, p in zip(verdicts, plans, strict=True)) >= 5


def test_the_tree_validator_says_which_step_fails_and_why(
    domain: Domain, set_table: Problem
) -> None:
    task = for_planner(domain, set_table)
    assert task.domain is not None and task.problem is not None
    checker = Semantics(task.domain)
    hand = next(o.name for o in task.problem.objects if o.name.startswith("hand"))
    pickup = PlanStep("pickup", ("cereal-1", "shelf", hand))
    cases = {
        (PlanStep("fly", ("cup-1",)),): "step 1 (fly cup-1) names an unknown action",
        (PlanStep("pickup", ("cereal-1",)),): (
            "step 1 (pickup cereal-1) has 1 arguments; pickup takes 3"
        ),
        (PlanStep("pickup", ("cereal-1", "attic", hand)),): (
            f"step 1 (pickup cereal-1 attic {hand}) names an unknown object 'attic'"
        ),
        (PlanStep("pickup", ("shelf", "shelf", hand)),): (
            f"step 1 (pickup shelf shelf {hand}): shelf is not of type item"
        ),
        (pickup, pickup): (
            f"step 2 (pickup cereal-1 shelf {hand}) is not applicable (its precondition is false)"
        ),
        (pickup,): "the goal is false after the last step",
    }
    for steps, reason in cases.items():
        assert checker.validate(task.problem, steps) == reason
    with Planner() as planner:
        found = planner.solve_text(task.domain_text, task.problem_text).steps
    assert checker.validate(task.problem, found) is None


def test_both_validators_pass_the_plans_of_either_backend(
    domain: Domain, set_table: Problem
) -> None:
    results = []
    for backend in ("direct", "unified-planning"):
        with Planner(backend=backend, validator="unified-planning") as planner:  # type: ignore[arg-type]
            results.append(planner.solve(domain, set_table))
    assert [r.status for r in results] == ["solved", "solved"]
    assert results[0].steps == results[1].steps
    with pytest.raises(InputError, match="validator must be one of groundsym, unified-planning"):
        Planner(validator="val")  # type: ignore[arg-type]


def test_the_default_planner_runs_fast_downward_without_importing_unified_planning() -> None:
    import subprocess
    import sys

    program = (
        "import sys\n"
        "from executive.planning import Planner, plan\n"
        "from groundsym.pddl import load_domain, load_problem\n"
        f"domain = load_domain({str(ROOT / 'domains' / 'kitchen.pddl')!r})\n"
        f"problem = load_problem({str(ROOT / 'problems' / 'set-table-1.pddl')!r}, domain)\n"
        "result = plan(domain, problem)\n"
        "print(result.status, result.engine, Planner().backend)\n"
        "print(sorted(m for m in ('unified_planning', 'up_fast_downward') if m in sys.modules))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", program], capture_output=True, text=True, check=True, timeout=60
    )
    # the plan was checked on the trees; finding the binary imported nothing else
    assert done.stdout == "solved fast-downward (direct) direct\n[]\n"


def test_the_translator_process_imports_only_fast_downward_s_translator() -> None:
    import subprocess
    import sys

    process = subprocess.Popen(
        [sys.executable, "-X", "importtime", "-m", "executive.planning.translate_worker"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert process.stdout is not None
    assert process.stdout.readline() == '{"ready": true}\n'
    _, err = process.communicate("", timeout=60)
    imported = {line.rsplit("|", 1)[-1].strip() for line in err.splitlines() if "|" in line}
    assert "fast_downward.translate.main" in imported
    heavy = ("groundsym", "numpy", "unified_planning", "up_fast_downward", "lark")
    assert not {m for m in imported if m.split(".")[0] in heavy}
    # its parent packages, which import nothing; the worker itself runs as __main__
    assert {m for m in imported if m.startswith("executive")} == {"executive", "executive.planning"}


def test_a_task_unified_planning_s_validator_cannot_take_is_told_not_raised() -> None:
    from executive.planning.unified import NoEngineError

    pddl = ROOT / "tests" / "data" / "pddl"
    domain = load_domain(pddl / "costs-domain.pddl")
    problem = load_problem(pddl / "undefined-cost-problem.pddl", domain)
    with Planner(validator="unified-planning") as planner:
        up_problem, _ = planner.unified_planning_problem(domain, problem)
        steps = (PlanStep("grab", ("r1", "milk", "fridge")),)
        with pytest.raises(NoEngineError) as caught:
            validate_plan(up_problem, to_up_plan(up_problem, steps))
        assert str(caught.value) == (
            "none of its engines takes all of the task's features (here: numeric values the "
            "problem's :init leaves undefined)"
        )
        result = planner.solve(domain, problem)
    assert result.solved and [str(s) for s in result.steps] == [
        "(grab r1 milk fridge)",
        "(go r1 fridge table)",
        "(drop r1 milk table)",
    ]
    assert any("checked by groundsym's validator instead" in w for w in result.warnings)


def test_recursive_derived_predicates_are_planned_directly_and_checked(tmp_path: Path) -> None:
    pddl = ROOT / "tests" / "data" / "pddl"
    domain = load_domain(pddl / "recursive-domain.pddl")
    problem = load_problem(pddl / "recursive-problem.pddl", domain)
    with Planner(validator="groundsym") as planner:
        result = planner.solve(domain, problem)
    assert result.solved and [str(s) for s in result.steps] == ["(go hall pantry)"]
    assert result.warnings == ()


def test_a_translator_launched_early_is_the_one_the_planner_uses_and_closes(
    domain: Domain, set_table: Problem
) -> None:
    from executive.planning.fast_downward import Translator

    translator = Translator()
    translator.launch()  # returns before the process is ready
    process = translator._process
    assert process is not None and process.poll() is None
    translator.launch()  # a second launch keeps the process that runs
    assert translator._process is process
    with Planner(translator=translator) as planner:
        first = planner.solve(domain, set_table)
        again = planner.solve(domain, set_table)
        assert translator._process is process  # no second process was started
    assert first.solved and again.solved and first.steps == again.steps
    assert not translator.running and process.poll() is not None  # closed with the planner


def test_a_launched_translator_that_is_never_used_is_stopped_by_close() -> None:
    from executive.planning.fast_downward import Translator

    translator = Translator()
    translator.launch()
    process = translator._process
    assert process is not None
    translator.close()
    assert process.poll() is not None and not translator.running
