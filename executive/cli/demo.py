"""The whole pipeline, as ``groundsym demo`` runs it, in the PyBullet kitchen.

``run_demo`` starts from an empty memory in an output folder (default
``./groundsym-demo/``) and writes every stage's file there, so each can be inspected
and run again on its own with the stage's own command:

===================  ==================================  =============================
stage                what happens                        file
===================  ==================================  =============================
demonstrations       the operator commands the robot     ``observations.jsonl``,
                     through chores; it records what it   ``memory.db``
                     does and sees                        (``groundsym explore``)
grounding            clusters of support locations get   ``symbols.json``
                     names by common sense; uncertain    (``groundsym ground``,
                     ones are confirmed by a scripted    ``groundsym symbols confirm``)
                     teacher, whose answers are counted
domain extension     the symbols become PDDL constants   ``kitchen-extended.pddl``
                                                         (``groundsym extend``)
problems and plans   the world memory becomes a problem; ``set-table.pddl``,
                     Fast Downward plans it              ``set-table.plan``, ...
execution            set-table, then stow-away, with     ``set-table.jsonl``,
                     monitoring and replanning           ``stow-away.jsonl``
                                                         (``groundsym run``)
report               what happened, judged against the   ``report.txt``, pictures
                     simulator's ground truth            with ``--pictures``
===================  ==================================  =============================
"""

from __future__ import annotations

import importlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from groundsym.errors import InputError
from groundsym.files import write_text_atomic
from sim.kitchen import Kitchen
from sim.operator import explore

from ..execution.settings import ExecutiveSettings
from ..planning import Planner
from ..task import shipped_domain
from .judge import TaskResult, judged_task

#: The locations the demo grounds (the kitchen's places the knowledge base has words for).
DEMO_LOCATIONS = ("fridge", "table", "cupboard", "shelf", "counter", "drawer")
#: Demonstration episodes (breakfast, tidying, shopping each) before grounding.
DEMO_EPISODES = 6


Say = Callable[[str], None]


@dataclass(frozen=True, slots=True)
class DemoSettings:
    """What the demo does: output folder, seed, episodes of demonstration, pictures or not."""

    out: Path = Path("groundsym-demo")
    seed: int = 0
    episodes: int = DEMO_EPISODES
    pictures: bool = False
    locations: tuple[str, ...] = DEMO_LOCATIONS
    planner_timeout: float = 30.0

    def __post_init__(self) -> None:
        if not isinstance(self.episodes, int) or self.episodes < 1:
            raise InputError(f"--episodes must be a whole number ≥ 1, got {self.episodes!r}")


@dataclass(slots=True)
class DemoReport:
    """What the demo did: each stage's time and outcome, the files, the teacher's answers."""

    stages: list[dict[str, Any]] = field(default_factory=list)
    files: list[str] = field(default_factory=list)
    questions: int = 0
    tasks: dict[str, TaskResult] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Return True when every task reached its goals by the ground truth."""
        return bool(self.tasks) and all(t.success for t in self.tasks.values())

    def text(self) -> str:
        """Return the report as text."""
        lines = ["groundsym demo report", ""]
        for stage in self.stages:
            lines.append(f"{stage['stage']:<16} {stage['seconds']:6.1f} s  {stage['summary']}")
        lines.append("")
        verdicts = ", ".join(
            f"{name} {'succeeded' if result.success else 'FAILED'}"
            for name, result in self.tasks.items()
        )
        lines.append(f"by the simulator's ground truth: {verdicts or 'no task ran'}")
        lines.append(f"teacher's answers: {self.questions}")
        lines.append("files: " + ", ".join(self.files))
        return "\n".join(lines) + "\n"


def _remove_memory(path: Path) -> None:
    for suffix in ("", "-wal", "-shm", "-journal"):
        target = Path(str(path) + suffix)
        if target.exists():
            target.unlink()


def run_demo(settings: DemoSettings, say: Say = print) -> DemoReport:
    """Return the report of the whole pipeline run from an empty memory in settings.out."""
    from groundsym.grounding import ground
    from groundsym.grounding.teacher import OracleTeacher, confirm
    from groundsym.knowledge import KnowledgeBase
    from groundsym.pddl import extend_domain, load_domain, write_domain
    from groundsym.store import open_memory

    out = settings.out
    out.mkdir(parents=True, exist_ok=True)
    report = DemoReport()

    def stage(name: str, started: float, summary: str, *files: str) -> None:
        report.stages.append(
            {"stage": name, "seconds": time.monotonic() - started, "summary": summary}
        )
        report.files.extend(files)
        say(f"[{name}] {summary}")

    kb = KnowledgeBase.default()
    started = time.monotonic()
    say(f"groundsym demo: seed {settings.seed}, output in {out}/")
    say("[kitchen] building the PyBullet kitchen ...")
    with Kitchen(seed=settings.seed) as kitchen:
        stage(
            "kitchen",
            started,
            f"{len(kitchen.stands())} stands, {len(kitchen.articulations())} doors and drawers",
        )

        started = time.monotonic()
        say(f"[demonstrations] the operator commands {settings.episodes} episodes of chores ...")
        observations = explore(
            kitchen,
            settings.episodes,
            np.random.default_rng([settings.seed, 11]),
            progress=lambda n, rec: say(
                f"  episode {n}: {len(rec.observations)} observations so far"
            ),
        )
        write_text_atomic(
            out / "observations.jsonl",
            "".join(json.dumps(o.to_json()) + "\n" for o in observations),
        )
        memory_path = out / "memory.db"
        _remove_memory(memory_path)
        store = open_memory(memory_path, create=True)
        try:
            store.add(observations)
            support = sum(1 for o in observations if o.is_support)
            stage(
                "demonstrations",
                started,
                f"{len(observations)} observations ({support} pickups/putdowns) in memory",
                "observations.jsonl",
                "memory.db",
            )

            started = time.monotonic()
            table = ground(store.memory, kb, settings.locations)
            prior = {s.name: round(float(s.probability), 2) for s in table.symbols}
            truth = kitchen.truth
            oracle = OracleTeacher(dict(truth.places))
            table = confirm(table, oracle, everything=True)
            report.questions = oracle.questions
            table.save(out / "symbols.json")
            bound = ", ".join(
                f"{s.name} ({s.function}, P={s.probability:.2f})" for s in table.symbols
            )
            stage(
                "grounding",
                started,
                f"{len(table.symbols)} symbols: {bound}; prior {prior}; the teacher answered "
                f"{oracle.questions} question(s)",
                "symbols.json",
            )

            started = time.monotonic()
            domain = extend_domain(load_domain(shipped_domain()), table.symbols)
            write_text_atomic(out / "kitchen-extended.pddl", write_domain(domain))
            stage(
                "domain",
                started,
                f"kitchen.pddl extended with {len(table.symbols)} location constants",
                "kitchen-extended.pddl",
            )

            settings_x = ExecutiveSettings(planner_timeout=settings.planner_timeout)
            with Planner(backend="direct") as planner:
                for task in ("set-table", "stow-away"):
                    started = time.monotonic()
                    say(f"[{task}] planning from the world memory and executing ...")
                    result = judged_task(
                        kitchen,
                        domain,
                        table,
                        task,
                        spatial=store.memory,
                        learn=store.add,
                        kb=kb,
                        settings=settings_x,
                        seed=settings.seed,
                        say=lambda text: say("  " + text),
                        planner=planner,
                    )
                    report.tasks[task] = result
                    files = [f"{task}.jsonl"]
                    result.log.save(out / f"{task}.jsonl")
                    if result.problem_text is not None:
                        write_text_atomic(out / f"{task}.pddl", result.problem_text)
                        files.append(f"{task}.pddl")
                    if result.plan_text is not None:
                        write_text_atomic(out / f"{task}.plan", result.plan_text)
                        files.append(f"{task}.plan")
                    if settings.pictures:
                        files += _render(kitchen, out, f"after-{task}.png")
                    stage(task, started, result.summary(), *files)
            if settings.pictures:
                started = time.monotonic()
                drawn = pictures(out, store.memory, table, kitchen)
                stage("pictures", started, ", ".join(drawn) or "none drawn", *drawn)
        finally:
            store.close()
    write_text_atomic(out / "report.txt", report.text())
    report.files.append("report.txt")
    say("")
    say(report.text().rstrip())
    return report


def _render(kitchen: Any, out: Path, name: str) -> list[str]:
    """Draw the kitchen into out/name if it can draw; return the files drawn."""
    render = getattr(kitchen, "render", None)
    if not callable(render):
        return []
    render(out / name)
    return [name]


def pictures(out: Path, memory: Any, table: Any, kitchen: Any) -> list[str]:
    """Draw the memory, the symbols and the kitchen into out; return the files drawn."""
    drawn = []
    try:
        from groundsym.plotting import plot_table

        plot_table(table, out / "symbols.png", title="grounded location symbols")
        drawn.append("symbols.png")
    except ImportError:  # pragma: no cover - plotting not available
        pass
    try:
        plotting: Any = importlib.import_module("groundsym.plotting")
        plotting.plot_memory(memory, out / "memory.png")
        drawn.append("memory.png")
    except (ImportError, AttributeError, TypeError):
        pass
    return drawn
