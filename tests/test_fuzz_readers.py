"""Every file reader, fed hostile input: a located GroundsymError or a value, never a traceback.

Issue 15's fuzz suite. Each reader gets random text, random bytes, and random edits of a
valid file (characters deleted, inserted or replaced; brackets piled up), and must either
return or raise a :class:`~groundsym.errors.GroundsymError` (which the command line
prints as one message with the exit code of its kind). The commands built on the readers
are checked once each for no partial output: a refused input leaves no output file.

``GROUNDSYM_FUZZ_EXAMPLES`` sets the examples per reader (default 300, so the suite stays
fast) and ``GROUNDSYM_FUZZ_SEED`` the seed (default 0: every run of CI tries the same
inputs). A nightly-size run::

    GROUNDSYM_FUZZ_EXAMPLES=10000 GROUNDSYM_FUZZ_SEED=$RANDOM pytest -q tests/test_fuzz_readers.py
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from executive.cli import main
from groundsym.corpus import CountSpec, count_file
from groundsym.errors import GroundsymError
from groundsym.grounding.teacher import OracleTeacher
from groundsym.knowledge import KnowledgeBase
from groundsym.pddl import load_domain, parse_domain, parse_formula, parse_problem
from groundsym.snapshot import WorldState
from groundsym.store import read_observations
from groundsym.symbols import SymbolTable
from sim.scene import DEFAULT_SCENE, load_scene

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = int(os.environ.get("GROUNDSYM_FUZZ_EXAMPLES", "300"))
SEED = int(os.environ.get("GROUNDSYM_FUZZ_SEED", "0"))

KITCHEN = ROOT / "domains" / "kitchen.pddl"
SAMPLES: dict[str, str] = {
    "observations": (ROOT / "tests/data/memory/kitchen.jsonl").read_text()[:2000],
    "symbols": (ROOT / "tests/data/pddl/symbols.json").read_text(),
    "world": '{"objects": [{"name": "cup-1", "class": "cup", "at": "table", '
    '"position": [2.0, 1.0, 0.78]}], "open": {"fridge": false}, "holding": {"hand": null}}',
    "kb": (ROOT / "groundsym/data/default_kb.json").read_text()[:4000],
    "places": (ROOT / "tests/data/grounding/truth.json").read_text(),
    "scene": DEFAULT_SCENE.read_text(),
    "domain": KITCHEN.read_text(),
    "problem": (ROOT / "problems/set-table-1.pddl").read_text(),
    "corpus": (ROOT / "tests/data/corpus/arcs-a.txt").read_text(),
}

fuzz = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

_PIECES = st.sampled_from(
    ["(", ")", "[", "]", "{", "}", '"', ",", ":", "\n", "\t", " ", "-", "=", "\x00", "\x1b",
     "nan", "inf", "1e999", "1e-300", "true", "null", "?x", "(and ", "[[", "\ufeff", "é"]
)  # fmt: skip


@st.composite
def _edited(draw: st.DrawFn, base: str) -> str:
    """Return base after a few random edits: deletions, insertions, replacements, piles."""
    text = base
    for _ in range(draw(st.integers(1, 6))):
        at = draw(st.integers(0, len(text)))
        kind = draw(st.sampled_from(["delete", "insert", "replace", "pile", "cut"]))
        if kind == "delete":
            text = text[:at] + text[at + draw(st.integers(1, 40)) :]
        elif kind == "insert":
            text = text[:at] + draw(st.one_of(_PIECES, st.text(max_size=8))) + text[at:]
        elif kind == "replace":
            text = text[:at] + draw(_PIECES) + text[at + 1 :]
        elif kind == "pile":
            text = text[:at] + draw(st.sampled_from("([{")) * draw(st.integers(1, 3000)) + text[at:]
        else:
            text = text[:at]
    return text


def inputs(name: str) -> st.SearchStrategy[bytes]:
    """Return hostile contents for the reader of name: edits of its sample, text, bytes."""
    base = SAMPLES[name]
    return st.one_of(
        _edited(base).map(lambda t: t.encode("utf-8", "surrogatepass")),
        _edited(base).map(lambda t: t.encode("utf-8", "surrogatepass")),
        st.text(max_size=300).map(lambda t: t.encode("utf-8", "surrogatepass")),
        st.binary(max_size=300),
    )


@contextmanager
def _file(data: bytes, suffix: str) -> Iterator[Path]:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"input{suffix}"
        path.write_bytes(data)
        yield path


def _survives(read: Callable[[Path], Any], data: bytes, suffix: str = ".txt") -> None:
    """Run read on a file of data: it returns, or raises a GroundsymError."""
    with _file(data, suffix) as path:
        try:
            read(path)
        except GroundsymError as exc:
            assert str(exc)  # a message to print, never empty


_SPEC = CountSpec.build(["milk", "knife"], ["fridge", "table", "drawer"])
_DOMAIN = load_domain(KITCHEN)


def _problem(path: Path) -> None:
    from groundsym.pddl import read_text

    parse_problem(read_text(path), path, domain=_DOMAIN)


def _domain(path: Path) -> None:
    from groundsym.pddl import read_text

    parse_domain(read_text(path), path)


READERS: dict[str, tuple[Callable[[Path], Any], str]] = {
    "observations": (read_observations, ".jsonl"),
    "symbols": (SymbolTable.load, ".json"),
    "world": (WorldState.load, ".json"),
    "kb": (KnowledgeBase.load, ".json"),
    "places": (OracleTeacher.load, ".json"),
    "scene": (load_scene, ".toml"),
    "domain": (_domain, ".pddl"),
    "problem": (_problem, ".pddl"),
    "corpus": (lambda path: count_file(path, _SPEC), ".txt"),
}


def _reader_test(name: str) -> Callable[[], None]:
    read, suffix = READERS[name]

    @seed(SEED)
    @fuzz
    @given(data=inputs(name))
    def test(data: bytes) -> None:
        _survives(read, data, suffix)

    test.__name__ = f"test_fuzz_{name}_reader_never_makes_a_traceback"
    return test


test_fuzz_observations_reader_never_makes_a_traceback = _reader_test("observations")
test_fuzz_symbols_reader_never_makes_a_traceback = _reader_test("symbols")
test_fuzz_world_reader_never_makes_a_traceback = _reader_test("world")
test_fuzz_kb_reader_never_makes_a_traceback = _reader_test("kb")
test_fuzz_places_reader_never_makes_a_traceback = _reader_test("places")
test_fuzz_scene_reader_never_makes_a_traceback = _reader_test("scene")
test_fuzz_domain_reader_never_makes_a_traceback = _reader_test("domain")
test_fuzz_problem_reader_never_makes_a_traceback = _reader_test("problem")
test_fuzz_corpus_reader_never_makes_a_traceback = _reader_test("corpus")


@seed(SEED)
@fuzz
@given(text=_edited("(and (at cup-1 table) (not (open fridge)))"))
def test_fuzz_goal_formulas_never_make_a_traceback(text: str) -> None:
    try:
        parse_formula(text)
    except GroundsymError as exc:
        assert str(exc)


# -- no partial output: a refused input leaves nothing behind ----------------------------------


@pytest.mark.parametrize(
    ("name", "argv"),
    [
        ("observations", ["memory", "add", "--memory", "{out}", "{input}"]),
        ("symbols", ["extend", str(KITCHEN), "--symbols", "{input}", "-o", "{out}"]),
        ("kb", ["corpus", "show", "{input}"]),
        ("corpus", ["corpus", "count", "{input}", "--objects", "milk", "--locations",
                    "fridge", "-o", "{out}"]),
        ("domain", ["extend", "{input}", "--symbols", str(ROOT / "tests/data/pddl/symbols.json"),
                    "-o", "{out}"]),
    ],
)  # fmt: skip
def test_fuzz_a_refused_input_leaves_no_output(
    name: str, argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    @seed(SEED)
    @settings(max_examples=max(EXAMPLES // 10, 10), deadline=None)
    @given(data=inputs(name))
    def run(data: bytes) -> None:
        suffix = READERS[name][1]
        with _file(data, suffix) as path:
            out = path.with_name("out")
            code = main([a.format(input=path, out=out) for a in argv])
            err = capsys.readouterr().err
            assert code in (0, 2), err
            if code == 2:
                assert not out.exists()
                assert "Traceback" not in err

    run()
