"""Counting pattern (7) on the hand-written fixture corpus, against counts worked out by hand.

The fixture (tests/data/corpus) with objects milk, juice, knife; locations fridge
(+ refrigerator), table, drawer. Line by line (w = total count; [y] = weight inside
1900-2008):

arcs-a.txt (plain, 16 lines)
   1 milk in the(det) refrigerator   10 [6]   milk-fridge "in" (determiner dropped, synonym)
   2 knives/NNS in drawer             7 [7]   only with plurals knives=knife
   3 milk on(advmod) table            5       middle label is not prep: no match
   4 juice on table/JJ                4       JJ location: no match
   5 milk fresh/JJ                  100       two tokens: no match
   6 put/VB milk in fridge           50       verb-rooted, four content tokens: no match
   7 juice/box on table               9 [9]   '/' inside the word: first word is "juice/box",
                                              not juice; counts for table "on" only
   8 fridge with milk                 8       location-first order: nothing
   9 Milk ON TABLE                    3 [2]   upper case: milk-table "on"
  10 milk with sugar                 20 [10]  N_milk only (sugar is not a location)
  11 (two fields)                             malformed, a candidate (mentions milk/NN/)
  12 bread in fridge                  6 [6]   fridge "in" only (bread is not an object)
  13 milk from john(poss) 's(possessive) refrigerator  2 [2]   milk-fridge "from"
  14 (one field, no object word)              malformed, never a candidate
  15 knife in a(det) drawer          12 [12]  knife-drawer "in"
  16 milk near a/c                    1 [1]   N_milk only ('/' inside the location word)
arcs-b.txt.gz (two gzip members, split inside line 3; 5 lines)
   1 juice in the fridge             30 [20]  juice-fridge "in"
   2 juice on table                  10 [10]  juice-table "on"
   3 juice in Refrigerator            5 [5]   juice-fridge "in"
   4 count "ten"                              malformed
   5 knife on table                   4 [0]   knife-table "on"
arcs-c.txt.gz (gzip, 7 lines, no newline at the end)
   1 milk in fridge                  40 [20]  (1800,15 1899,5 1900,7 2008,13)
   2 milk on table                    6 [0]   (2009,6)
   3 cup on table                    11 [11]  table "on" only
   4 milk in freezer                  3 [3]   N_milk only
   5 milk in fridge                   9 [0]   no year entries
   6 cup at the table                 7 [7]   table "at" only
   7 milk in fridge                   4       year entry "nineteen,4": malformed with --years

Totals: N_milk = 10+3+20+2+1 + 40+6+3+9+4 = 98; N_milk,fridge = 10+2+40+9+4 = 65;
N_milk,table = 3+6 = 9; N_juice = 45 (fridge 35, table 10); N_knife = 12+4 = 16 (drawer 12,
table 4). fridge: in 10+6+35+40+9+4 = 104, from 2; table: on 9+3+10+4+6+11 = 43, at 7;
drawer: in 12. Years 1900-2008: N_milk = 6+2+10+2+1 + 20+0+3+0 = 44; N_milk,fridge = 6+2+20
= 28; N_milk,table = 2; N_juice = 35 (fridge 25, table 10); N_knife = 12 (drawer 12, table 0);
fridge: in 6+6+25+20 = 57, from 2; table: on 9+2+10+0+0+11 = 32, at 7.
"""

from __future__ import annotations

import gzip
import re
import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from groundsym.corpus import (
    MAX_EXAMPLES,
    CountSpec,
    CountSpecError,
    Tally,
    count_file,
    count_file_reference,
    count_files,
    parse_synonyms,
    parse_years,
)

DATA = Path(__file__).resolve().parents[2] / "data" / "corpus"
FILES = [DATA / "arcs-a.txt", DATA / "arcs-b.txt.gz", DATA / "arcs-c.txt.gz"]


def spec(**kwargs: object) -> CountSpec:
    return CountSpec.build(
        ["milk", "juice", "knife"],
        ["fridge", "table", "drawer"],
        synonyms={"refrigerator": "fridge"},
        **kwargs,  # type: ignore[arg-type]
    )


def reference(s: CountSpec) -> Tally:
    total = Tally()
    for path in FILES:
        total.merge(count_file_reference(path, s))
    return total


def test_hand_worked_counts() -> None:
    t = count_files(FILES, spec())
    assert t.totals == {"milk": 98, "juice": 45, "knife": 16}
    assert t.pairs == {
        ("milk", "fridge"): 65,
        ("milk", "table"): 9,
        ("juice", "fridge"): 35,
        ("juice", "table"): 10,
        ("knife", "drawer"): 12,
        ("knife", "table"): 4,
    }
    assert t.prepositions == {
        "fridge": {b"in": 104, b"from": 2},
        "table": {b"on": 43, b"at": 7},
        "drawer": {b"in": 12},
    }
    assert t.pair_prepositions[("milk", "fridge")] == {b"in": 63, b"from": 2}
    assert t.pair_prepositions[("milk", "table")] == {b"on": 9}
    assert t.lines == 28
    assert [(s.path, s.lines) for s in t.sources] == [
        (str(p), n) for p, n in zip(FILES, (16, 5, 7), strict=True)
    ]


def test_malformed_candidate_lines_are_counted_and_located() -> None:
    t = count_files(FILES, spec())
    assert t.malformed == 2
    assert t.examples == [
        f"{FILES[0]}:11: expected at least 3 tab-separated fields (head word, n-gram, count), "
        "found 2",
        f"{FILES[1]}:4: expected an integer count in the third field, found 'ten'",
    ]


def test_reference_parses_every_line_and_agrees() -> None:
    fast, slow = count_files(FILES, spec()), reference(spec())
    assert (fast.pairs, fast.totals, fast.prepositions, fast.pair_prepositions) == (
        slow.pairs,
        slow.totals,
        slow.prepositions,
        slow.pair_prepositions,
    )
    assert fast.lines == slow.lines == 28
    # the reference also sees line 14 of arcs-a.txt, which names no word of interest
    assert slow.malformed == 3
    assert slow.examples[1] == (
        f"{FILES[0]}:14: expected at least 3 tab-separated fields (head word, n-gram, count), "
        "found 1"
    )


@pytest.mark.parametrize("years", [None, (1900, 2008)])
def test_every_line_mode_reports_what_the_reference_reports(years: tuple[int, int] | None) -> None:
    strict, slow = (
        count_files(FILES, spec(years=years, every_line=True)),
        reference(spec(years=years)),
    )
    assert (strict.pairs, strict.totals, strict.prepositions, strict.pair_prepositions) == (
        slow.pairs,
        slow.totals,
        slow.prepositions,
        slow.pair_prepositions,
    )
    assert (strict.lines, strict.malformed, strict.examples) == (
        slow.lines,
        slow.malformed,
        slow.examples,
    )


def test_years_restrict_the_weights() -> None:
    t = count_files(FILES, spec(years=(1900, 2008)))
    assert t.totals == {"milk": 44, "juice": 35, "knife": 12}
    assert t.pairs[("milk", "fridge")] == 28
    assert t.pairs[("milk", "table")] == 2
    assert t.pairs[("juice", "fridge")] == 25
    assert t.pairs[("knife", "table")] == 0
    assert t.prepositions["fridge"] == {b"in": 57, b"from": 2}
    assert t.prepositions["table"] == {b"on": 32, b"at": 7}
    assert t.malformed == 3
    assert t.examples[-1] == f"{FILES[2]}:7: expected a year entry year,count, found 'nineteen,4'"
    slow = reference(spec(years=(1900, 2008)))
    assert (t.pairs, t.totals, t.prepositions) == (slow.pairs, slow.totals, slow.prepositions)


def test_plurals_admit_nns() -> None:
    t = count_files(FILES, spec(plurals={"knives": "knife"}))
    assert t.totals["knife"] == 16 + 7
    assert t.pairs[("knife", "drawer")] == 12 + 7
    assert t.prepositions["drawer"] == {b"in": 19}
    slow = reference(spec(plurals={"knives": "knife"}))
    assert (t.pairs, t.totals, t.prepositions) == (slow.pairs, slow.totals, slow.prepositions)


def test_without_the_synonym_refrigerator_is_just_a_noun() -> None:
    s = CountSpec.build(["milk", "juice", "knife"], ["fridge", "table", "drawer"])
    t = count_files(FILES, s)
    assert t.totals["milk"] == 98  # refrigerator is still an NN third token
    assert t.pairs[("milk", "fridge")] == 65 - 10 - 2
    assert t.pairs[("juice", "fridge")] == 30


@pytest.mark.parametrize("read_size", [1, 5, 33, 4096])
def test_result_does_not_depend_on_the_read_size(read_size: int) -> None:
    base = count_file(FILES[1], spec())
    other = count_file(FILES[1], spec(), read_size=read_size)
    assert (other.pairs, other.totals, other.prepositions, other.lines, other.examples) == (
        base.pairs,
        base.totals,
        base.prepositions,
        base.lines,
        base.examples,
    )


def test_knowledge_base_from_the_tally_follows_eq5_and_eq6() -> None:
    kb = count_files(FILES, spec()).to_knowledge_base(spec())
    assert kb.location_names() == ("fridge", "table", "drawer")
    assert kb.locations["fridge"] == ("fridge", "refrigerator")
    assert kb.p_loc_given_obj("milk") == {"fridge": 65 / 98, "table": 9 / 98, "drawer": 0.0}
    assert kb.p_restricted("milk") == {"fridge": 65 / 74, "table": 9 / 74, "drawer": 0.0}
    assert kb.p_restricted("knife", ["fridge", "drawer"]) == {"fridge": 0.0, "drawer": 1.0}
    assert kb.prepositions("fridge") == {"in": 104 / 106, "from": 2 / 106}
    assert kb.prepositions("table") == {"on": 43 / 50, "at": 7 / 50}
    assert kb.pair_prepositions("milk", "fridge") == {"in": 63 / 65, "from": 2 / 65}
    assert kb.function("table") == "on"
    assert kb.function("drawer") == "in"
    assert (kb.lines_read, kb.malformed_lines, kb.malformed_checked) == (28, 2, "candidate lines")
    strict = count_files(FILES, spec(every_line=True)).to_knowledge_base(spec(every_line=True))
    assert (strict.malformed_lines, strict.malformed_checked) == (3, "every line")


def test_merging_is_order_independent_for_counts() -> None:
    s = spec()
    forward, backward = Tally(), Tally()
    for p in FILES:
        forward.merge(count_file(p, s))
    for p in reversed(FILES):
        backward.merge(count_file(p, s))
    assert forward.pairs == backward.pairs
    assert forward.prepositions == backward.prepositions


@pytest.mark.parametrize(
    ("line", "plurals", "candidate"),
    [
        ("x\tMiLk/NN/dobj/0 in/IN/prep/1 y/JJ/pobj/2\tten", False, True),
        ("x\ty/JJ/dobj/0 in/IN/prep/1 REFRIGERATOR/NN/pobj/2\tten", False, True),
        ("x\tbuttermilk/NN/dobj/0 in/IN/prep/1 y/JJ/pobj/2\tten", False, True),  # ends so
        ("x\tmilk/NNP/dobj/0 in/IN/prep/1 fridg/NN/pobj/2\tten", False, False),
        ("x\tmilk/NN/dobj/0 in/IN/advmod/1 fridge/NN/pobj/2\tten", False, False),  # no prep
        ("x\tKnives/NNS/dobj/0 in/IN/prep/1 y/JJ/pobj/2\tten", False, False),
        ("x\tKnives/NNS/dobj/0 in/IN/prep/1 y/JJ/pobj/2\tten", True, True),
    ],
)
def test_only_candidate_lines_are_checked(
    tmp_path: Path, line: str, plurals: bool, candidate: bool
) -> None:
    # A candidate: /prep/ and a word of interest right before /NN/ (a plural before /NNS/),
    # ASCII case-insensitive; a malformed line is counted only when it is one.
    path = tmp_path / "one.txt"
    path.write_text(line + "\n")
    t = count_file(path, spec(plurals={"knives": "knife"} if plurals else None))
    assert t.malformed == int(candidate)
    assert count_file(path, spec(every_line=True)).malformed == 1


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"objects": [], "locations": ["fridge"]},
            "expected at least one object to count, got none",
        ),
        (
            {"objects": ["milk"], "locations": ["fridge"], "synonyms": {"fridge": "table"}},
            "the synonym fridge=table names 'table', which is neither an object (milk) nor a "
            "location (fridge)",
        ),
        (
            {
                "objects": ["milk"],
                "locations": ["fridge", "table"],
                "synonyms": {"fridge": "table"},
            },
            "the surface word 'fridge' is given to two locations, 'fridge' and 'table'; give "
            "each word to one location",
        ),
        (
            {"objects": ["ice cream"], "locations": ["fridge"]},
            "expected a symbol to be one word without spaces or tabs, got 'ice cream'",
        ),
        (
            {"objects": ["milk"], "locations": ["fridge"], "plurals": {"cups": "cup"}},
            "the plural cups=cup names 'cup', which is not a surface word of an object or a "
            "location",
        ),
    ],
)
def test_spec_errors(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(CountSpecError) as err:
        CountSpec.build(**kwargs)  # type: ignore[arg-type]
    assert str(err.value) == message


def test_option_parsers() -> None:
    assert parse_years("1900-2008") == (1900, 2008)
    assert parse_years("1950") == (1950, 1950)
    with pytest.raises(CountSpecError, match=r"expected years as FROM-TO \(e.g. 1900-2008\), got"):
        parse_years("1900-now")
    with pytest.raises(CountSpecError, match="with FROM <= TO, got '2008-1900'"):
        parse_years("2008-1900")
    assert parse_synonyms("refrigerator=fridge, fridges = fridge") == {
        "refrigerator": "fridge",
        "fridges": "fridge",
    }
    with pytest.raises(CountSpecError, match="expected word=symbol pairs"):
        parse_synonyms("refrigerator")


WORDS = ["milk", "MILK", "Juice", "knife", "fridge", "Refrigerator", "table", "drawer", "sugar"]
WORDS += ["a/c", "milky", "buttermilk", "knives", "the", "in", "on", "x"]
POS = ["NN", "NN", "NNS", "NNP", "JJ", "IN", "DT", "VB"]
LABELS = ["prep", "prep", "det", "poss", "pobj", "dobj", "nsubj", "amod", "ROOT", "possessive"]

token = st.builds(
    lambda w, p, lab, h: f"{w}/{p}/{lab}/{h}",
    st.sampled_from(WORDS),
    st.sampled_from(POS),
    st.sampled_from(LABELS),
    st.integers(0, 4),
)
good_line = st.builds(
    lambda head, toks, years: "\t".join(
        [head, " ".join(toks), str(sum(c for _, c in years)), *(f"{y},{c}" for y, c in years)]
    ),
    st.sampled_from(WORDS),
    st.lists(token, min_size=1, max_size=5),
    st.lists(st.tuples(st.integers(1850, 2010), st.integers(1, 50)), max_size=4),
)
shaped_line = st.builds(
    lambda a, pa, p, det, b, pb, n: (
        f"{a}\t{a}/{pa}/dobj/0 {p}/IN/prep/1 {det}{b}/{pb}/pobj/2\t{n}\t1950,{n}"
    ),
    st.sampled_from(WORDS),
    st.sampled_from(["NN", "NN", "NNS"]),
    st.sampled_from(["in", "On", "from"]),
    st.sampled_from(["", "the/DT/det/4 ", "his/PRP$/poss/4 "]),
    st.sampled_from(WORDS),
    st.sampled_from(["NN", "NN", "NNS", "JJ"]),
    st.integers(0, 30),
)
bad_line = st.sampled_from(
    [
        "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2",
        "milk\tmilk/NN/dobj in/IN/prep/1 table/NN/pobj/2\t3",
        "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\tmany",
        "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t3\t19x,3",
        "just words",
        "",
    ]
)


@settings(max_examples=60, deadline=None)
@given(
    lines=st.lists(st.one_of(good_line, shaped_line, shaped_line, bad_line), max_size=40),
    years=st.sampled_from([None, (1900, 2000)]),
    plurals=st.booleans(),
    read_size=st.sampled_from([7, 64, 1 << 18]),
)
def test_the_prefilter_never_loses_a_matching_line(
    lines: list[str], years: tuple[int, int] | None, plurals: bool, read_size: int
) -> None:
    s = spec(years=years, plurals={"knives": "knife"} if plurals else None)
    strict_spec = spec(
        years=years, plurals={"knives": "knife"} if plurals else None, every_line=True
    )
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "random.txt"
        path.write_text("\n".join(lines) + "\n")
        fast = count_file(path, s, read_size=read_size)
        slow = count_file_reference(path, s)
        strict = count_file(path, strict_spec, read_size=read_size)
    assert (strict.pairs, strict.totals, strict.prepositions) == (
        slow.pairs,
        slow.totals,
        slow.prepositions,
    )
    assert (strict.lines, strict.malformed, strict.examples) == (
        slow.lines,
        slow.malformed,
        slow.examples,
    )
    assert fast.pairs == slow.pairs
    assert fast.totals == slow.totals
    assert fast.prepositions == slow.prepositions
    assert fast.pair_prepositions == slow.pair_prepositions
    assert fast.lines == slow.lines
    # the fast path sees only candidate lines: a subset of the reference's malformed lines
    assert fast.malformed <= slow.malformed
    if slow.malformed <= MAX_EXAMPLES:
        assert set(fast.examples) <= set(slow.examples)


@pytest.mark.parametrize("read_size", [1 << 12, 1 << 18])
def test_quadratic_corpus_path_many_malformed_lines_in_gzip_keep_their_numbers(
    tmp_path: Path, read_size: int
) -> None:
    """Issue 15, finding 11: 20,000 bad lines of a gzip stream, each at its own line number.

    The stream inflates into a few big blocks; line numbers are counted on from the last
    bad line (linear), not from the block's start for each bad line (quadratic).
    """
    good = b"milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t3\n"
    bad = b"milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\n"  # no count
    lines = []
    for i in range(20_000):
        lines.extend([good] * (i % 3))
        lines.append(bad)
    path = tmp_path / "bad.txt.gz"
    path.write_bytes(gzip.compress(b"".join(lines)))
    tally = count_file(path, spec(), read_size=read_size)
    bad_numbers = [n for n, line in enumerate(lines, 1) if line is bad]
    assert tally.malformed == 20_000 and tally.lines == len(lines)
    assert tally.examples == [
        f"{path}:{n}: expected at least 3 tab-separated fields (head word, n-gram, count), found 2"
        for n in bad_numbers[:MAX_EXAMPLES]
    ]
    assert tally.pairs == {("milk", "fridge"): 3 * sum(i % 3 for i in range(20_000))}
    # the numbers of later blocks too: the same lines after a long good start
    late = [good] * 50_000 + lines
    path.write_bytes(gzip.compress(b"".join(late)))
    tally = count_file(path, spec(), read_size=read_size)
    assert tally.examples[0].startswith(f"{path}:{50_000 + bad_numbers[0]}: ")
    assert tally.examples[-1].startswith(f"{path}:{50_000 + bad_numbers[MAX_EXAMPLES - 1]}: ")


# -- the fast expression against the exact check ---------------------------------------
#
# count_file takes well-formed lines of the pattern-(7) shape with one regular expression
# and hands every other candidate line to the exact check. The oracle below is the
# reference run on the candidate lines only (a candidate: a word of interest right before
# /NN/, or /NNS/ for a plural when plurals are admitted, and /prep/ in the line), with its
# line numbers mapped back: it must give the same Tally, malformed lines and examples too.


def _is_candidate(line: bytes, s: CountSpec) -> bool:
    singular = {*s.object_words, *s.location_words}
    plural = {*s.plural_objects, *s.plural_locations}
    hit = any(re.search(b"(?i:" + re.escape(w) + b")/NN/", line) for w in singular) or any(
        re.search(b"(?i:" + re.escape(w) + b")/NNS/", line) for w in plural
    )
    return hit and b"/prep/" in line


def _oracle(path: Path, s: CountSpec) -> Tally:
    raw = path.read_bytes().split(b"\n")
    if raw and raw[-1] == b"":
        raw.pop()
    kept = [(n, line) for n, line in enumerate(raw, 1) if _is_candidate(line, s)]
    sub = path.with_name("candidates-" + path.name)
    sub.write_bytes(b"".join(line + b"\n" for _, line in kept))
    t = count_file_reference(sub, s)
    examples = []
    for example in t.examples:
        number, reason = example.removeprefix(f"{sub}:").split(":", 1)
        examples.append(f"{path}:{kept[int(number) - 1][0]}:{reason}")
    t.examples = examples
    t.lines = len(raw)
    return t


def _same(a: Tally, b: Tally) -> None:
    assert (a.pairs, a.totals) == (b.pairs, b.totals)
    assert (a.prepositions, a.pair_prepositions) == (b.prepositions, b.pair_prepositions)
    assert (a.lines, a.malformed, a.examples) == (b.lines, b.malformed, b.examples)


FAST_WORDS = ["milk", "MiLk", "Juice", "knife", "knives", "fridge", "FRIDGE", "refrigerator"]
FAST_WORDS += ["table", "drawer", "sugar", "buttermilk", "milky", "a/c", "juice/box", "x", "in"]
marker = st.builds(
    lambda w, p, lab, h: f"{w}/{p}/{lab}/{h}",
    st.sampled_from(["the", "a", "his", "john", "'s", "a/b"]),
    st.sampled_from(["DT", "PRP$", "NNP", "POS", ""]),
    st.sampled_from(["det", "predet", "poss", "possessive"]),
    st.sampled_from(["0", "3", "12"]),
)
noun = st.builds(
    lambda w, p, lab, h: f"{w}/{p}/{lab}/{h}",
    st.sampled_from(FAST_WORDS),
    st.sampled_from(["NN", "NN", "NN", "NNS", "NNS", "NNP", ""]),
    st.sampled_from(["dobj", "pobj", "pobj", "nsubj", "dets", "prep", ""]),
    st.sampled_from(["0", "2", "2", "10", "x"]),
)
prep = st.builds(
    lambda w, p, lab: f"{w}/{p}/{lab}/1",
    st.sampled_from(["in", "On", "FROM", "a/b", "at"]),
    st.sampled_from(["IN", "", "TO"]),
    st.sampled_from(["prep", "prep", "prep", "advmod", "det"]),
)
markers = st.lists(marker, max_size=2)
ngram = st.builds(
    lambda m0, a, m1, p, m2, b, m3, extra: " ".join([*m0, a, *m1, p, *m2, b, *m3, *extra]),
    markers, noun, markers, prep, markers, noun, markers,
    st.lists(noun, max_size=1),
)  # fmt: skip
year_entry = st.one_of(
    st.builds(lambda y, c: f"{y},{c}", st.integers(1850, 2010), st.integers(0, 60)),
    st.sampled_from(["01950,3", "1950,0003", "nineteen,4", "1950", "1950,3,4", "", "1999,x"]),
)
count_field = st.one_of(
    st.integers(0, 10**6).map(str),
    st.integers(0, 10**6).map(str),
    st.sampled_from(["007", "9" * 18, "1" * 19, "ten", ""]),
)
fast_line = st.builds(
    lambda head, ng, count, years, cr: "\t".join([head, ng, count, *years]) + cr,
    st.sampled_from(["milk", "x", "", "a b"]),
    ngram,
    count_field,
    st.lists(year_entry, max_size=4),
    st.sampled_from(["", "", "", "\r", "\r\r"]),
)
good_noun = st.builds(
    lambda w, p, h: f"{w}/{p}/pobj/{h}",
    st.sampled_from(FAST_WORDS),
    st.sampled_from(["NN", "NN", "NNS"]),
    st.sampled_from(["0", "2", "13"]),
)
good_line = st.builds(
    lambda head, m0, a, m1, p, m2, b, count, years, cr: (
        "\t".join([head, " ".join([*m0, a, *m1, f"{p}/IN/prep/1", *m2, b]), count, *years]) + cr
    ),
    st.sampled_from(["milk", "x"]),
    markers, good_noun, markers, st.sampled_from(["in", "On", "FROM", "at"]), markers, good_noun,
    st.integers(0, 10**6).map(str),
    st.lists(year_entry, max_size=3),
    st.sampled_from(["", "", "\r", "\r\r"]),
)  # fmt: skip
other_line = st.sampled_from(
    [
        "milk\tmilk/NN/dobj/0  in/IN/prep/1 fridge/NN/pobj/2\t3",
        "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2",
        "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\r\t3",
        "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2 \t3",
        "milk\tmilk/NN/dobj/0 in/IN/prep/1 table/NN/pobj/2\t3\r\r\t1950,3",
        "fridge\tfridge/NN/ROOT/0 milk/NN/nn/1\t5",
        "just words",
        "",
        "\r",
    ]
)


def _mixed_spec(
    plurals: bool, years: tuple[int, int] | None, every_line: bool = False
) -> CountSpec:
    """Return the spec of the fast-path tests: a synonym, a word with '/', plurals or not."""
    return CountSpec.build(
        ["milk", "juice", "knife"],
        ["fridge", "table", "drawer", "a/c"],
        synonyms={"refrigerator": "fridge"},
        plurals={"knives": "knife", "tables": "table"} if plurals else None,
        years=years,
        every_line=every_line,
    )


@settings(max_examples=300, deadline=None)
@given(
    lines=st.lists(st.one_of(good_line, good_line, fast_line, other_line), min_size=5, max_size=30),
    years=st.sampled_from([None, (1900, 2000), (1950, 1950)]),
    plurals=st.booleans(),
    read_size=st.sampled_from([16, 1 << 18]),
    cut=st.booleans(),
)
def test_fast_expression_counts_what_the_exact_check_counts(
    lines: list[str],
    years: tuple[int, int] | None,
    plurals: bool,
    read_size: int,
    cut: bool,
) -> None:
    s = _mixed_spec(plurals, years)
    strict = _mixed_spec(plurals, years, every_line=True)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "lines.txt"
        path.write_bytes(("\n".join(lines) + ("" if cut else "\n")).encode())
        fast = count_file(path, s, read_size=read_size)
        _same(fast, _oracle(path, s))
        every = count_file(path, strict, read_size=read_size)
        _same(every, count_file_reference(path, s))


HANDED_OVER = [
    # each line goes to the exact check (or is taken): count_file must agree with the oracle
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 a/c/NN/pobj/2\t5",  # a location word with '/'
    "milk\tjuice/box/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t5",  # a first word with '/'
    "milk\tmilk/NN/dobj/0 in/x/IN/prep/1 fridge/NN/pobj/2\t5",  # a preposition with '/'
    "milk\tthe/DT/det/2 milk/NN/nsubj/0 in/IN/prep/2 fridge/NN/pobj/3\t6",  # marker first
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 john/NNP/poss/4 's/POS/possessive/4 fridge/NN/pobj/2\t7",
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t8\r\r",  # \r twice: stripped
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t9\r\t1950,3\r",  # \r in the count
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t" + "1" * 19,  # count too long
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t" + "9" * 18,  # longest count
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/x\t3",  # head index not a number
    "milk\tmilk/NN/dobj/0  in/IN/prep/1 fridge/NN/pobj/2\t3",  # two spaces: empty token
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 fresh/JJ/amod/3 fridge/NN/pobj/2\t3",  # 4 content
    "milk\tmilk/NN/det/0 in/IN/prep/1 fridge/NN/pobj/2\t3",  # the object is a marker
    "milk\tmilk/NNS/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t3",  # NNS: plurals only
    "milk\tknives/NNS/dobj/0 in/IN/prep/1 tables/NNS/pobj/2\t4",  # plurals both sides
    "milk\tMILK/NN/dobj/0 ON/IN/prep/1 Refrigerator/NN/pobj/2\t3",  # upper case
    "milk\tbuttermilk/NN/dobj/0 in/IN/prep/1 fridges/NN/pobj/2\t3",  # no word of interest
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t3\t01950,4\t1950,0005\t2001,6",
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t3\t1950,4\tnineteen,4",
    "x\tsugar/NN/dobj/0 in/IN/prep/1 jar/NN/pobj/2\t3\tnineteen,4",  # bad years, no match
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t3\t1950,4\t",  # empty entry
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2",  # two fields
    "milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t3",  # last line, no newline
]


@pytest.mark.parametrize("years", [None, (1900, 2000)])
@pytest.mark.parametrize("plurals", [False, True])
def test_lines_the_fast_expression_hands_over_are_counted_exactly(
    tmp_path: Path, years: tuple[int, int] | None, plurals: bool
) -> None:
    s = _mixed_spec(plurals, years)
    path = tmp_path / "handed.txt"
    path.write_bytes("\n".join(HANDED_OVER).encode())
    fast = count_file(path, s)
    _same(fast, _oracle(path, s))
    assert fast.lines == len(HANDED_OVER)
    # the cases that count are counted: the '/' words, the markers, \r\r, upper case
    assert fast.pairs[("milk", "a/c")] == (5 if years is None else 0)
    assert fast.prepositions["fridge"][b"in"] >= (6 + 7 + 8 if years is None else 0)
    assert fast.prepositions["fridge"][b"on"] == (3 if years is None else 0)
    assert fast.malformed >= 4
    each_alone = Tally()
    for i, line in enumerate(HANDED_OVER):
        one = tmp_path / f"line{i}.txt"
        one.write_bytes(line.encode() + b"\n")
        t = count_file(one, s)
        _same(t, _oracle(one, s))
        each_alone.merge(t)
    assert (each_alone.pairs, each_alone.totals) == (fast.pairs, fast.totals)


@settings(max_examples=200, deadline=None)
@given(
    low=st.one_of(st.integers(0, 3000), st.integers(0, 10**20)),
    width=st.one_of(st.integers(0, 3000), st.integers(0, 10**20)),
    entries=st.lists(
        st.tuples(
            st.one_of(st.integers(0, 3000), st.integers(0, 10**21)),
            st.integers(0, 10**18 - 1),
            st.integers(0, 2),
        ),
        max_size=6,
    ),
)
def test_year_entries_inside_the_span_are_summed_exactly(
    low: int, width: int, entries: list[tuple[int, int, int]]
) -> None:
    # Years past what an int64 holds, spans reaching that far, leading zeros, counts near
    # 10^18: the compiled sums agree with the reference's Python integers.
    s = _mixed_spec(False, (low, low + width))
    years = "".join(f"\t{'0' * zeros}{year},{count}" for year, count, zeros in entries)
    line = f"milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t3{years}\n"
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "years.txt"
        path.write_text(line * 3)
        t = count_file(path, s)
        _same(t, count_file_reference(path, s))
    inside = sum(c for y, c, _ in entries if low <= y <= low + width)
    assert t.totals.get("milk", 0) == 3 * inside


def test_sums_past_an_int64_are_exact(tmp_path: Path) -> None:
    # 40 lines of the largest count: 4 * 10^19 is past 2^63, and stays exact.
    path = tmp_path / "big.txt"
    big = 10**18 - 1
    path.write_text(f"milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t{big}\n" * 40)
    t = count_file(path, spec())
    assert t.pairs[("milk", "fridge")] == 40 * big > 2**63
    assert t.prepositions["fridge"] == {b"in": 40 * big}


def test_many_prepositions_and_more_keys_than_the_table_holds(tmp_path: Path) -> None:
    # 40,000 prepositions, each first met (handed back, summed in Python), then met again
    # once known: more distinct keys than half the compiled table, so it is drained
    # midway; the counts are the reference's.
    lines = [
        f"milk\tmilk/NN/dobj/0 p{i}/IN/prep/1 fridge/NN/pobj/2\t{i + 1}" for i in range(40_000)
    ]
    path = tmp_path / "preps.txt"
    path.write_text("\n".join(lines + lines) + "\n")
    s = spec()
    t = count_file(path, s)
    _same(t, count_file_reference(path, s))
    assert len(t.prepositions["fridge"]) == 40_000
    assert t.prepositions["fridge"][b"p39999"] == 2 * 40_000
    # the whole file in one block of 80,000 lines: a bigger table for it
    _same(count_file(path, s, read_size=1 << 23), t)
