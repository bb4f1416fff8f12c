"""Hostile inputs never make a traceback (issue 15): one clear message, exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from executive.cli import main
from groundsym.nesting import MAX_JSON_DEPTH, MAX_PDDL_DEPTH
from groundsym.observation import Observation
from groundsym.store import open_memory
from sim.scene import DEFAULT_SCENE

ROOT = Path(__file__).resolve().parents[2]
KITCHEN = ROOT / "domains" / "kitchen.pddl"
PROBLEM = ROOT / "problems" / "set-table-1.pddl"
SYMBOLS = ROOT / "tests" / "data" / "pddl" / "symbols.json"
DEEP = 100_000
DEEP_JSON = "[" * DEEP + "]" * DEEP


def run(capsys: pytest.CaptureFixture[str], *argv: str | Path) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


# -- finding 8: nesting depth ----------------------------------------------------------------


def test_nesting_depth_of_100000_in_a_problem_is_refused_by_check(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = PROBLEM.read_text()
    head = text[: text.index("(:goal")]
    problem = tmp_path / "deep.pddl"
    problem.write_text(head + "(:goal " + "(and " * DEEP + "(at cup-1 table)" + ")" * DEEP + "))")
    line = head.count("\n") + 1
    code, _, err = run(capsys, "check", KITCHEN, problem)
    assert code == 2
    # (define and (:goal hold the first two levels
    column = len(head) - head.rindex("\n") - 1 + len("(:goal ") + 5 * (MAX_PDDL_DEPTH - 2) + 1
    assert err.splitlines()[-3] == (
        f"groundsym check: {problem}:{line}:{column}: parentheses nested deeper than "
        f"{MAX_PDDL_DEPTH} levels: expected a flatter formula (one (and ...) or (or ...) "
        "holds any number of parts)"
    )
    assert "Traceback" not in err and len(err) < 1000


def test_nesting_depth_of_100000_in_a_domain_is_refused_by_check(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    domain = tmp_path / "deep.pddl"
    domain.write_text("(define (domain d)\n" + "(" * DEEP)
    code, _, err = run(capsys, "check", domain)
    assert code == 2
    assert err.startswith(f"groundsym check: {domain}:2:{MAX_PDDL_DEPTH}: parentheses nested")


def test_nesting_depth_of_100000_in_a_goal_is_refused_by_problem(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = tmp_path / "world.json"
    world.write_text(json.dumps({"objects": [{"name": "cup-1", "class": "cup", "at": "table"}]}))
    out = tmp_path / "p.pddl"
    goal = "(not " * DEEP + "(at cup-1 table)" + ")" * DEEP
    code, _, err = run(
        capsys, "problem", "--goal", goal, "--world", world, "--domain", KITCHEN, "-o", out
    )
    assert code == 2
    assert err == (
        "groundsym problem: expected a goal like '(at cup-1 table)' or '(not (open fridge))', "
        f"got '{goal[:77]}...' (parentheses nested deeper than {MAX_PDDL_DEPTH} levels: "
        "expected a flatter formula (one (and ...) or (or ...) holds any number of parts))\n"
    )
    assert not out.exists()


def test_nesting_depth_of_100000_in_observations_adds_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = tmp_path / "m.db"
    observations = tmp_path / "obs.jsonl"
    good = '{"label": "cup", "mean": [0, 0, 0], "sigma": 0.01, "action": "putdown"}'
    observations.write_text(good + "\n" + '{"mean": ' + DEEP_JSON + "}\n")
    code, _, err = run(capsys, "memory", "add", "--memory", db, observations)
    assert code == 2
    assert err.splitlines()[0] == (
        f"groundsym memory: {observations}:2:{MAX_JSON_DEPTH + 9}: not a JSON object: arrays "
        f"and objects nested deeper than {MAX_JSON_DEPTH} levels"
    )
    assert not db.exists()


@pytest.mark.parametrize(
    "argv",
    [
        ("symbols", "show", "--symbols", "{file}"),
        ("extend", str(KITCHEN), "--symbols", "{file}", "-o", "{out}"),
        ("world", "snapshot", "--memory", "{memory}", "--symbols", "{file}", "-o", "{out}"),
        ("symbols", "confirm", "--symbols", str(SYMBOLS), "--oracle", "{file}", "-o", "{out}"),
        ("corpus", "show", "{file}"),
    ],
    ids=["symbols-show", "extend", "world-snapshot", "oracle", "kb"],
)
def test_nesting_depth_of_100000_in_a_json_file_is_refused(
    argv: tuple[str, ...], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    deep = tmp_path / "deep.json"
    deep.write_text('{"symbols":\n' + DEEP_JSON + "}")
    out = tmp_path / "out"
    memory = tmp_path / "m.db"
    open_memory(memory, create=True).close()
    filled = [a.format(file=deep, out=out, memory=memory) for a in argv]
    code, _, err = run(capsys, *filled)
    assert code == 2
    assert f"{deep}:2:{MAX_JSON_DEPTH}: " in err
    assert f"nested deeper than {MAX_JSON_DEPTH} levels" in err.splitlines()[0]
    assert "Traceback" not in err and len(err) < 1000
    assert not out.exists()


def test_nesting_depth_of_100000_in_a_world_file_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = tmp_path / "world.json"
    world.write_text(DEEP_JSON)
    out = tmp_path / "p.pddl"
    code, _, err = run(
        capsys, "problem", "--task", "set-table", "--world", world, "--domain", KITCHEN, "-o", out
    )
    assert code == 2
    assert err.splitlines()[0].startswith(f"groundsym problem: {world}:1:{MAX_JSON_DEPTH + 1}: ")
    assert not out.exists()


# -- finding 10: accepted silently, or with the wrong code ------------------------------------

CYCLIC = """(define (domain cyc)
  (:requirements :typing)
  (:types a - b b - a)
  (:predicates (p ?x - a))
  (:action noop :parameters (?x - a) :precondition (p ?x) :effect (not (p ?x))))
"""
NO_GOAL = """(define (problem ng) (:domain kitchen)
  (:objects cup-1 - item hand - hand)
  (:init (handempty hand)))
"""


@pytest.mark.parametrize("command", ["check", "plan"])
def test_accepted_silently_a_cyclic_types_section_exits_2(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    domain = tmp_path / "cyc.pddl"
    domain.write_text(CYCLIC)
    problem = tmp_path / "p.pddl"
    problem.write_text("(define (problem p) (:domain cyc) (:objects x - a) (:init) (:goal (p x)))")
    argv = [domain, problem] + (["--backend", "direct"] if command == "plan" else [])
    code, _, err = run(capsys, command, *argv)
    assert code == 2
    assert err.splitlines()[0] == (
        f"groundsym {command}: {domain}:3:11: type 'a' is its own ancestor: the type hierarchy "
        "has a cycle"
    )


@pytest.mark.parametrize("command", ["check", "plan"])
def test_accepted_silently_a_problem_without_goal_exits_2(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    problem = tmp_path / "ng.pddl"
    problem.write_text(NO_GOAL)
    argv = [KITCHEN, problem] + (["--backend", "direct"] if command == "plan" else [])
    code, _, err = run(capsys, command, *argv)
    assert code == 2
    assert err.splitlines()[-3:] == [
        f"groundsym {command}: {problem}:1:18: problem 'ng' has no :goal: expected "
        "(:goal FORMULA) after its :init (the planner needs a goal to plan for)",
        "    (define (problem ng) (:domain kitchen)",
        "                     ^",
    ]


def test_accepted_silently_an_oracle_naming_no_symbol_changes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    symbols = tmp_path / "symbols.json"
    symbols.write_bytes(SYMBOLS.read_bytes())
    oracle = tmp_path / "places.json"
    oracle.write_text(json.dumps({"Fridge": {"min": [0, 0, 0], "max": [1, 1, 1]}}))
    code, _, err = run(
        capsys, "symbols", "confirm", "--all", "--symbols", symbols, "--oracle", oracle
    )
    assert code == 2
    assert err == (
        f"groundsym symbols: {oracle}: none of the ground-truth places (Fridge) is a location "
        "of the symbols (fridge, table): give the places of this kitchen, named as its "
        "locations\n"
    )
    assert symbols.read_bytes() == SYMBOLS.read_bytes()


def test_accepted_silently_an_unknown_place_in_world_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = tmp_path / "world.json"
    world.write_text(json.dumps({"objects": [{"name": "cup-1", "class": "cup", "at": "fridg"}]}))
    out = tmp_path / "p.pddl"
    code, _, err = run(
        capsys, "problem", "--task", "stow-away", "--world", world, "--symbols", SYMBOLS,
        "--domain", KITCHEN, "-o", out,
    )  # fmt: skip
    assert code == 2
    assert err == (
        f"groundsym problem: {world}: object 'cup-1' is at an unknown place 'fridg' "
        "(known: fridge, table). Did you mean 'fridge'?\n"
    )
    assert not out.exists()


def test_accepted_silently_locations_as_a_string(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = json.loads(SYMBOLS.read_text())
    data["locations"] = "fridge"
    symbols = tmp_path / "symbols.json"
    symbols.write_text(json.dumps(data))
    code, _, err = run(capsys, "symbols", "show", "--symbols", symbols)
    assert code == 2
    assert err == (
        f'groundsym symbols: {symbols}: expected "locations" to be a list of names '
        "[\"fridge\", ...], got 'fridge'\n"
    )


def test_accepted_silently_a_random_binary_corpus(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    corpus = tmp_path / "random.bin"
    corpus.write_bytes(bytes(range(256)) * 64)
    out = tmp_path / "kb.json"
    code, _, err = run(
        capsys, "corpus", "count", corpus, "--objects", "milk", "--locations", "fridge", "-o", out
    )
    assert code == 2
    assert err == (
        f"groundsym corpus: {corpus}:1: binary data (a NUL byte) in a corpus file: expected "
        "lines of syntactic n-grams (gzip or text); is this the right file?\n"
    )
    assert not out.exists()


def test_accepted_silently_a_count_of_1e26(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    corpus = tmp_path / "big.txt"
    corpus.write_text(f"milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t{10**26}\n")
    out = tmp_path / "kb.json"
    args = ("corpus", "count", corpus, "--objects", "milk", "--locations", "fridge", "-o", out)
    code, _, err = run(capsys, *args)
    assert code == 0  # a malformed line: skipped and reported, like every other
    assert err.splitlines()[-1] == (
        f"  {corpus}:1: count 100000000000000000000000... is beyond any corpus "
        "(expected below 10^18)"
    )
    assert json.loads(out.read_text())["counts"] == {"milk": {"fridge": 0}}
    kb = json.loads(out.read_text())
    kb["counts"]["milk"]["fridge"] = 10**26
    out.write_text(json.dumps(kb))
    code, _, err = run(capsys, "corpus", "show", out)
    assert code == 2
    assert "counts['milk']['fridge']: expected a non-negative integer below 10^18, got " in err


# -- finding 9: tracebacks where a clear message is due ---------------------------------------

TINY = (
    '{"label": "cup", "mean": [0, 0, 0], "cov": [[1e-300, 0, 0], [0, 1e-300, 0], [0, 0, 1e-300]]}'
)


def test_tracebacks_two_observations_of_covariance_1e300_leave_no_memory(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = tmp_path / "m.db"
    observations = tmp_path / "tiny.jsonl"
    observations.write_text(TINY + "\n" + TINY + "\n")
    code, _, err = run(capsys, "memory", "add", "--memory", db, observations)
    assert code == 2
    assert err.splitlines()[0] == (
        f"groundsym memory: {observations}:1: cov states a variance of 1e-300 m²: expected at "
        "least 1e-12 m² (a standard deviation of 1 µm; no sensor is surer)"
    )
    assert list(tmp_path.iterdir()) == [observations]


def test_tracebacks_a_sigma_whose_square_is_1e300_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    observations = tmp_path / "tiny.jsonl"
    observations.write_text('{"label": "cup", "mean": [0, 0, 0], "sigma": 1e-150}\n')
    code, _, err = run(capsys, "memory", "add", "--memory", tmp_path / "m.db", observations)
    assert code == 2 and "cov states a variance of 1e-300 m²" in err


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "[kitchen]\nname = 'k'\n\x00\xff\n",
            "3:2: not a text file: byte 0xff is not UTF-8; expected a TOML scene",
        ),
        (
            DEFAULT_SCENE.read_text().replace("bottom = 0.3", "bottom = nan", 1),
            "16:1: furniture #1: bottom must be a finite number, got nan",
        ),
        (
            DEFAULT_SCENE.read_text().replace("stand_distance = 0.63", "stand_distance = inf"),
            "27:1: furniture #2: stand_distance must be a finite number, got inf",
        ),
    ],
    ids=["binary", "nan", "inf"],
)
def test_tracebacks_a_binary_or_nan_scene_is_refused(
    text: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scene = tmp_path / "scene.toml"
    scene.write_bytes(text.encode("latin-1") if "\xff" in text else text.encode("utf-8"))
    code, _, err = run(capsys, "sim", "places", "--scene", scene, "-o", tmp_path / "p.json")
    assert code == 2
    assert err.splitlines()[0] == f"groundsym sim: {scene}:{message}"
    assert not (tmp_path / "p.json").exists()


def test_tracebacks_a_binary_ontology_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ontology = tmp_path / "ontology.toml"
    ontology.write_bytes(b"[classes]\n\x89PNG\r\n")
    memory = tmp_path / "m.db"
    open_memory(memory, create=True).close()
    code, _, err = run(
        capsys, "memory", "query", "--memory", memory, "--ontology", ontology, "--clusters", "1"
    )
    assert code == 2
    assert err.splitlines()[0] == (
        f"groundsym memory: {ontology}:2:1: not a text file: byte 0x89 is not UTF-8; "
        "expected a TOML ontology"
    )


def test_tracebacks_a_matrix_row_that_is_not_an_object(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = json.loads(SYMBOLS.read_text())
    data["matrix"] = {"c0": [0.5, 0.5]}
    symbols = tmp_path / "symbols.json"
    symbols.write_text(json.dumps(data))
    code, _, err = run(capsys, "symbols", "show", "--symbols", symbols)
    assert code == 2
    assert err == (
        f"groundsym symbols: {symbols}: expected matrix row 'c0' to be an object of "
        'probabilities {"fridge": 0.7, ...}, got [0.5, 0.5]\n'
    )


@pytest.mark.parametrize(
    "argv",
    [
        ("extend", str(KITCHEN), "--symbols", str(SYMBOLS)),
        ("memory", "plot", "--memory", "{memory}", "--max-deviation", "0.4"),
        ("ground", "--memory", "{memory}", "--locations", "fridge,table"),
        ("sim", "places"),
    ],
    ids=["extend", "memory-plot", "ground", "sim-places"],
)
@pytest.mark.parametrize("target", ["folder", "proc"])
def test_tracebacks_an_output_that_cannot_be_written(
    argv: tuple[str, ...], target: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    memory = tmp_path / "m.db"
    with open_memory(memory, create=True) as opened:
        opened.add([Observation.isotropic("cup", (0.0, 0.0, 0.8), 0.01, "putdown")])
    if target == "proc" and not Path("/proc/self").is_dir():
        pytest.skip("needs /proc, a folder that takes no new files")
    out = tmp_path if target == "folder" else Path("/proc/groundsym-out")
    filled = [a.format(memory=memory) for a in argv]
    code, _, err = run(capsys, *filled, "-o", out)
    assert code == 2
    expected = (
        f"{out}: is a folder; name a file to write"
        if target == "folder"
        else f"{out}: cannot write in the folder /proc: "
    )
    assert expected in err.splitlines()[-1]
    assert "Traceback" not in err


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_tracebacks_stdout_on_a_full_device() -> None:
    import subprocess
    import sys

    with open("/dev/full", "w") as full:
        done = subprocess.run(
            [sys.executable, "-m", "executive", "symbols", "show", "--symbols", str(SYMBOLS)],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            check=False,
        )
    assert done.returncode == 2
    assert done.stderr == (
        "groundsym symbols: standard output: cannot write: No space left on device\n"
    )


# -- finding 12: messages ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("old", "new", "where"),
    [
        ("size = [0.7, 0.5, 1.5]", "size = [0.7, -0.5, 1.5]", "33:1: furniture #3: furniture size"),
        ("travel = 0.26", "travel = 0.5", "26:86: furniture #2: drawer travel must be less"),
        ('class = "milk"', 'class = "mlk"', 'class = "mlk"'),
    ],
    ids=["size", "drawer-travel", "object-class"],
)
def test_messages_scene_errors_point_at_their_own_line(
    old: str, new: str, where: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = DEFAULT_SCENE.read_text()
    assert old in text
    scene = tmp_path / "scene.toml"
    scene.write_text(text.replace(old, new, 1))
    code, _, err = run(capsys, "sim", "places", "--scene", scene, "-o", tmp_path / "p.json")
    assert code == 2
    lines = err.splitlines()
    if where.startswith("class"):
        line = text[: text.index(old)].count("\n") + 1
        assert lines[0].startswith(f"groundsym sim: {scene}:{line}:1: object #")
        assert lines[1].strip() == where
    else:
        assert lines[0].startswith(f"groundsym sim: {scene}:{where}")
    assert "line 6" not in err


@pytest.mark.parametrize(
    ("patch", "message"),
    [
        (
            {"teacher": {"answers": [{"cluster": "c0", "answer": True}]}},
            'expected the teacher\'s answer 1 to be {"cluster": "c0", "symbol": "fridge", '
            '"answer": true}, got {"cluster": "c0", "answer": true}',
        ),
        (
            {"functions": ["in"]},
            'expected "functions" to be an object of names {"fridge": "in", ...}, got ["in"]',
        ),
    ],
    ids=["answer-without-symbol", "functions-as-a-list"],
)
def test_messages_symbols_json_errors_show_no_python_internals(
    patch: dict[str, object], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = json.loads(SYMBOLS.read_text()) | patch
    symbols = tmp_path / "symbols.json"
    symbols.write_text(json.dumps(data))
    code, _, err = run(capsys, "symbols", "show", "--symbols", symbols)
    assert code == 2
    assert err == f"groundsym symbols: {symbols}: {message}\n"


def test_messages_a_gzip_damaged_mid_stream_is_not_called_truncated(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import gzip

    line = b"milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t%d\n"
    whole = gzip.compress(b"".join(line % (i * 7919 % 1000) for i in range(20_000)), mtime=0)
    corpus = tmp_path / "damaged.gz"
    ends_inside = []
    # one byte zeroed near the end of the deflate data, the file's length unchanged: some
    # such damage hides the member's end, and the stream ends inside it as a cut one does
    for back in range(95, 75, -1):
        damaged = bytearray(whole)
        damaged[len(whole) - back] = 0
        corpus.write_bytes(bytes(damaged))
        args = ("corpus", "count", corpus, "--objects", "milk", "--locations", "fridge")
        code, _, err = run(capsys, *args, "-o", tmp_path / "kb.json")
        assert code == 2 and "truncated" not in err
        if "ends inside member 1" in err:
            ends_inside.append(err)
    assert ends_inside
    assert all(
        m.endswith("cut short or damaged before its end; download it again\n") for m in ends_inside
    )


@pytest.mark.parametrize("command", [("sim", "places"), ("explore", "--memory", "m.db")])
def test_messages_a_scene_folder_is_not_called_missing(
    command: tuple[str, ...], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(capsys, *command, "--scene", tmp_path)
    assert code == 2
    assert err.endswith(
        f"--scene {tmp_path}: is a folder; give a scene file (TOML), such as "
        "sim/scenes/default/kitchen.toml\n"
    )


def test_messages_control_characters_are_escaped_when_quoted(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    domain = tmp_path / "esc.pddl"
    domain.write_text("(define (domain d)\n  (:requirements \x1b[31m:strips))\n")
    code, _, err = run(capsys, "check", domain)
    assert code == 2
    assert "\x1b" not in err
    assert err.splitlines()[1:] == [
        "      (:requirements \\x1b[31m:strips))",
        "                     ^",
    ]


def test_messages_a_nul_file_is_not_printed_raw(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    nul = tmp_path / "nul.jsonl"
    nul.write_bytes(b"\x00" * 100_000)
    code, _, err = run(capsys, "memory", "add", "--memory", tmp_path / "m.db", nul)
    assert code == 2
    assert err == (
        f"groundsym memory: {nul}:1:1: binary data (a NUL byte): expected a JSON object a "
        "line; is this the right file?\n"
    )
    assert not (tmp_path / "m.db").exists()


class _AnswersThenStops:
    """A terminal that answers y, then reaches end of input or the user presses Ctrl-C."""

    def __init__(self, stop: str) -> None:
        self.lines = ["y\n"]
        self.stop = stop

    def readline(self) -> str:
        if self.lines:
            return self.lines.pop(0)
        if self.stop == "ctrl-c":
            raise KeyboardInterrupt
        return ""


@pytest.mark.parametrize(("stop", "code"), [("eof", 2), ("ctrl-c", 130)])
def test_messages_interactive_confirm_keeps_the_answers_given(
    stop: str,
    code: int,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    symbols = tmp_path / "symbols.json"
    symbols.write_bytes(SYMBOLS.read_bytes())
    monkeypatch.setattr("sys.stdin", _AnswersThenStops(stop))
    returned, _, err = run(capsys, "symbols", "confirm", "--all", "-s", symbols)
    assert returned == code
    assert err.endswith(f"; kept the 1 answer given before it in {symbols}\n")
    kept = json.loads(symbols.read_text())["teacher"]
    assert kept["answers"] == [{"cluster": "c0", "symbol": "fridge", "answer": True}]
    assert kept["questions"] == 1
