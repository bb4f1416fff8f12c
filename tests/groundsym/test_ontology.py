from pathlib import Path

import pytest

from groundsym.errors import UnknownNameError
from groundsym.ontology import Ontology, OntologyError

# The objects of the paper's Table I (P(location | object)).
TABLE1 = ("beer", "bread", "cereal", "coffee", "cup", "dough", "juice", "knife", "meat", "milk")
TABLE1_MORE = ("pot", "wine")


def test_default_ontology_covers_the_kitchen_objects() -> None:
    ontology = Ontology.default()
    for name in ("plate", "bowl", "yoghurt", "food", "drink", "dairy", "tableware", "cookware"):
        assert name in ontology
    for name in TABLE1 + TABLE1_MORE:
        assert name in ontology
        assert ontology.parent(name) is not None


def test_relations() -> None:
    ontology = Ontology.default()
    assert ontology.parent("milk") == "dairy"
    assert ontology.ancestors("milk") == ("dairy", "food", "item")
    assert ontology.parent("item") is None
    assert "milk" in ontology.descendants("food")
    assert "food" not in ontology.descendants("food")
    assert ontology.leaves("dairy") == ("butter", "cheese", "milk", "yoghurt")
    assert ontology.leaves("milk") == ("milk",)
    assert "dairy" not in ontology.leaves("food")


def test_unknown_class_suggests_a_name() -> None:
    with pytest.raises(UnknownNameError, match="Did you mean 'milk'"):
        Ontology.default().parent("mlk")


def test_cycle_is_reported_with_its_line(tmp_path: Path) -> None:
    path = tmp_path / "o.toml"
    path.write_text('[parents]\na = "b"\nb = "a"\n')
    with pytest.raises(OntologyError) as error:
        Ontology.load(path)
    assert str(error.value) == (
        f"{path}:2: the parent relation has a cycle: 'a' -> 'b' -> 'a'; make one of them a root"
        '\n    a = "b"'
    )


def test_bad_toml_has_line_column_and_caret(tmp_path: Path) -> None:
    path = tmp_path / "o.toml"
    path.write_text("[parents]\na = \n")
    with pytest.raises(OntologyError) as error:
        Ontology.load(path)
    assert str(error.value) == f"{path}:2:5: invalid TOML: Invalid value\n    a = \n        ^"
