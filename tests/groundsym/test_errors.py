from groundsym.errors import ParseError, UnknownNameError, unknown_message


def test_source_error_shows_place_line_and_caret() -> None:
    error = ParseError("expected ')'", "domains/kitchen.pddl", 12, 5, "  (:action pick")
    assert str(error) == ("domains/kitchen.pddl:12:5: expected ')'\n      (:action pick\n        ^")
    assert error.exit_code == 2


def test_unknown_name_suggests_the_closest() -> None:
    error = UnknownNameError("location", "fridg", ["table", "fridge", "cupboard"])
    assert str(error) == (
        "unknown location 'fridg' (known: cupboard, fridge, table). Did you mean 'fridge'?"
    )
    assert unknown_message("class", "zzz", []) == "unknown class 'zzz'"
