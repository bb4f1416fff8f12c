"""Tokens, lines and pattern (7) of the syntactic n-grams."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from groundsym.corpus.ngrams import (
    LineFormatError,
    PatternMatch,
    Token,
    line_weight,
    match_pattern,
    parse_line,
    parse_token,
)


def tokens(text: str) -> list[Token]:
    return [parse_token(t.encode()) for t in text.split(" ")]


def test_token_is_split_from_the_right() -> None:
    assert parse_token(b"a/c/NN/pobj/2") == Token(b"a/c", b"NN", b"pobj", 2)
    assert parse_token(b"milk/NN/dobj/0") == Token(b"milk", b"NN", b"dobj", 0)


@given(
    word=st.text(alphabet="abc/XY'", min_size=1).filter(lambda w: not w.startswith("/")),
    pos=st.sampled_from(["NN", "IN", "DT", "NNS"]),
    label=st.sampled_from(["dobj", "prep", "pobj", "det"]),
    head=st.integers(0, 9),
)
def test_any_word_survives_the_split(word: str, pos: str, label: str, head: int) -> None:
    token = parse_token(f"{word}/{pos}/{label}/{head}".encode())
    assert token == Token(word.encode(), pos.encode(), label.encode(), head)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (b"milk/NN/dobj", "expected a token word/POS/label/head, found 'milk/NN/dobj'"),
        (b"/NN/dobj/0", "expected a token word/POS/label/head, found '/NN/dobj/0'"),
        (
            b"milk/NN/dobj/x",
            "expected a head index (a number) at the end of the token 'milk/NN/dobj/x', found 'x'",
        ),
    ],
)
def test_bad_tokens(text: bytes, message: str) -> None:
    with pytest.raises(LineFormatError) as err:
        parse_token(text)
    assert str(err.value) == message


def test_parse_line_fields() -> None:
    toks, total, years = parse_line(
        b"milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t160\t1900,60\t2000,100\n"
    )
    assert [t.word for t in toks] == [b"milk", b"in", b"fridge"]
    assert total == 160
    assert years == [b"1900,60", b"2000,100"]


@pytest.mark.parametrize(
    ("line", "message"),
    [
        (
            b"milk\tmilk/NN/dobj/0",
            "expected at least 3 tab-separated fields (head word, n-gram, count), found 2",
        ),
        (
            b"milk\tmilk/NN/dobj/0\t1.5",
            "expected an integer count in the third field, found '1.5'",
        ),
        (b"milk\tmilk/NN/dobj/0\t-3", "expected an integer count in the third field, found '-3'"),
        (b"milk\tmilk/NN 5/IN/prep/1\t3", "expected a token word/POS/label/head, found 'milk/NN'"),
    ],
)
def test_bad_lines(line: bytes, message: str) -> None:
    with pytest.raises(LineFormatError) as err:
        parse_line(line)
    assert str(err.value) == message


def test_line_weight_counts_years_inside_the_span() -> None:
    years = [b"1899,5", b"1900,7", b"2008,13", b"2009,1"]
    assert line_weight(26, years, None) == 26
    assert line_weight(26, years, (1900, 2008)) == 20
    assert line_weight(26, years, (1800, 1850)) == 0
    with pytest.raises(LineFormatError, match="expected a year entry year,count, found '19x,3'"):
        line_weight(3, [b"19x,3"], (1900, 2000))


def test_pattern_matches_noun_prep_noun() -> None:
    found = match_pattern(tokens("Milk/NN/dobj/0 IN/IN/prep/1 Fridge/NN/pobj/2"))
    assert found == PatternMatch(b"milk", b"NN", b"in", b"fridge", b"NN")


def test_pattern_drops_functional_markers_anywhere() -> None:
    text = "all/PDT/predet/3 milk/NN/dobj/0 from/IN/prep/1 his/PRP$/poss/5 's/POS/possessive/3 "
    found = match_pattern(tokens(text + "the/DT/det/6 fridge/NN/pobj/2"))
    assert found is not None
    assert (found.first, found.preposition, found.third) == (b"milk", b"from", b"fridge")


@pytest.mark.parametrize(
    "text",
    [
        "milk/NN/dobj/0 fresh/JJ/amod/1",  # two tokens
        "put/VB/ROOT/0 milk/NN/dobj/1 in/IN/prep/1 fridge/NN/pobj/3",  # four content tokens
        "milk/NN/nsubj/0 on/IN/advmod/1 table/NN/pobj/2",  # the middle is not prep
        "milk/NN/dobj/0 on/IN/prep/1 table/JJ/pobj/2",  # a JJ location
        "milks/NNS/dobj/0 in/IN/prep/1 fridge/NN/pobj/2",  # NNS without plurals
        "milk/NNP/dobj/0 in/IN/prep/1 fridge/NN/pobj/2",  # NNP is not NN
        "milk/NN/dobj/0 in/IN/Prep/1 fridge/NN/pobj/2",  # the label is exactly prep
    ],
)
def test_pattern_rejects(text: str) -> None:
    assert match_pattern(tokens(text)) is None


def test_pattern_admits_nns_only_with_plurals() -> None:
    toks = tokens("knives/NNS/nsubj/0 in/IN/prep/1 drawers/NNS/pobj/2")
    assert match_pattern(toks) is None
    found = match_pattern(toks, plurals=True)
    assert found is not None
    assert (found.first_pos, found.third_pos) == (b"NNS", b"NNS")
