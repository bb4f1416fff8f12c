"""Scene files: the default kitchen, the geometry of each kind of furniture, clear errors."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from groundsym.errors import InputError
from sim.furniture import layout, urdf
from sim.objects import HAND_OPENING, OBJECT_CLASSES, object_class
from sim.scene import (
    DEFAULT_SCENE,
    Door,
    Drawer,
    Furniture,
    SceneError,
    load_scene,
    parse_scene,
)

MINIMAL = """\
[kitchen]
name = "tiny"
room = [-2.0, -2.0, 2.0, 2.0]
start = "table"

[[furniture]]
name = "table"
kind = "table"
position = [0.0, 0.0]
size = [1.0, 0.6, 0.75]
"""


def test_the_default_kitchen_has_every_kind_of_furniture_and_every_object() -> None:
    scene = load_scene()
    kinds = {f.name: f.kind for f in scene.furniture}
    assert kinds == {
        "fridge": "cabinet",
        "counter": "counter",
        "cupboard": "cabinet",
        "shelf": "shelf",
        "shelf2": "shelf",
        "table": "table",
    }
    fridge = scene.get("fridge")
    assert fridge.door is not None and len(fridge.boards) >= 2
    assert scene.get("cupboard").door is not None
    assert scene.get("counter").drawer is not None
    assert sorted(o.cls for o in scene.objects) == sorted(OBJECT_CLASSES)
    assert scene.places() == ("fridge", "counter", "drawer", "cupboard", "shelf", "shelf2", "table")
    assert scene.path == str(DEFAULT_SCENE)


def test_every_object_fits_the_hand_and_has_a_label() -> None:
    for label, cls in OBJECT_CLASSES.items():
        assert cls.label == label
        assert 0 < cls.grasp_width < HAND_OPENING
        assert cls.mass > 0 and 0 < cls.friction <= 2
    assert object_class("pot").handle is not None


def test_objects_are_named_per_class() -> None:
    scene = parse_scene(
        MINIMAL + '[[objects]]\nclass = "cup"\nplace = "table"\n'
        '[[objects]]\nclass = "cup"\nplace = "table"\n'
        '[[objects]]\nclass = "milk"\nname = "my-milk"\nposition = [0.1, 0.1, 0.85]\n'
    )
    assert [o.name for o in scene.objects] == ["cup-1", "cup-2", "my-milk"]
    assert scene.objects[2].position == (0.1, 0.1, 0.85)


def test_a_cabinet_has_its_interior_as_place_and_its_door_as_joint() -> None:
    fridge = load_scene().get("fridge")
    geometry = layout(fridge)
    (place,) = geometry.places
    assert place.name == "fridge" and place.articulation == "fridge-door"
    assert place.lo[2] == fridge.bottom and place.hi[2] < fridge.size[2]
    assert geometry.joint is not None and geometry.joint.kind == "revolute"
    assert geometry.front < -fridge.size[1] / 2  # the closed door stands proud of the carcass


def test_the_drawer_slides_out_of_the_counter_front() -> None:
    counter = load_scene().get("counter")
    geometry = layout(counter)
    assert [p.name for p in geometry.places] == ["counter", "drawer"]
    assert geometry.joint is not None
    assert geometry.joint.kind == "prismatic" and geometry.joint.axis == (0.0, -1.0, 0.0)
    assert geometry.joint.upper == pytest.approx(0.26)


def test_the_generated_urdf_is_xml_with_limits() -> None:
    fridge = load_scene().get("fridge")
    geometry = layout(fridge)
    root = ET.fromstring(urdf("fridge", geometry.parts, geometry.joint))
    (joint,) = root.findall("joint")
    limit = joint.find("limit")
    assert limit is not None and float(limit.get("upper", "0")) == pytest.approx(fridge.door.angle)  # type: ignore[union-attr]
    assert len(root.find("link").findall("collision")) == len(geometry.parts)  # type: ignore[union-attr]


def test_a_toml_syntax_error_names_line_and_column() -> None:
    with pytest.raises(SceneError) as err:
        parse_scene("[kitchen]\nname = \n", "k.toml")
    assert str(err.value) == "k.toml:2:8: Invalid value\n    name = \n           ^"


def test_an_unknown_key_is_located() -> None:
    text = MINIMAL.replace('kind = "table"', 'kind = "table"\ncolor = [1, 0, 0]')
    with pytest.raises(SceneError) as err:
        parse_scene(text, "k.toml")
    assert str(err.value).startswith(
        "k.toml:9:1: unknown furniture key 'color' (known: boards, bottom, colour,"
    )


def test_a_bad_drawer_value_is_located_at_its_key_inside_the_inline_table() -> None:
    counter = (
        '[kitchen]\nstart = "counter"\n\n[[furniture]]\nname = "counter"\nkind = "counter"\n'
        "position = [0.0, 0.0]\nsize = [1.2, 0.6, 0.9]\n"
        'drawer = { name = "drawer", bottom = 0.68, depth = 0.45, travel = TRAVEL }\n'
    )
    cases = {
        "0.5": ("k.toml:9:58: furniture #1: drawer travel must be less than its depth 0.45,", 57),
        "-1": ("k.toml:9:58: furniture #1: drawer travel must be positive, got -1.0", 57),
        '"far"': ("k.toml:9:58: furniture #1: travel must be a number, got 'far'", 57),
        "0.2, colour = 3": ("k.toml:9:72: furniture #1: unknown drawer key 'colour'", 71),
    }
    for travel, (start, column) in cases.items():
        with pytest.raises(SceneError) as err:
            parse_scene(counter.replace("TRAVEL", travel), "k.toml")
        message = str(err.value)
        assert message.startswith(start), message
        assert message.endswith("\n    " + " " * column + "^"), message


def test_an_unknown_object_class_says_which_are_known() -> None:
    with pytest.raises(SceneError) as err:
        parse_scene(MINIMAL + '[[objects]]\nclass = "spoon"\nplace = "table"\n', "k.toml")
    message = str(err.value)
    assert message.startswith("k.toml:12:1: object #1: unknown object class 'spoon' (known: beer,")
    assert '\n    class = "spoon"\n    ^' in message


def test_an_object_at_an_unknown_place_is_refused() -> None:
    with pytest.raises(SceneError, match="starts at unknown place 'fridge' \\(known: table\\)"):
        parse_scene(MINIMAL + '[[objects]]\nclass = "milk"\nplace = "fridge"\n')


def test_a_missing_file_says_where_the_default_is(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"cannot read scene file .*the default is"):
        load_scene(tmp_path / "nope.toml")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"kind": "sofa"}, "furniture kind must be one of table, counter, cabinet, shelf"),
        ({"yaw": 45.0}, "furniture yaw must be a multiple of 90 degrees, got 45.0"),
        ({"size": (1.0, 0.0, 1.0)}, "furniture size must be positive"),
        ({"kind": "cabinet", "boards": (2.0,)}, "boards of 'x' must rise from bottom"),
        ({"door": Door("d")}, "only a cabinet has a door, 'x' is a table"),
        ({"drawer": Drawer("d")}, "only a counter has a drawer, 'x' is a table"),
    ],
)
def test_furniture_is_validated(kwargs: dict[str, object], message: str) -> None:
    base: dict[str, object] = {
        "name": "x", "kind": "table", "position": (0.0, 0.0), "size": (1.0, 0.6, 0.75)
    }  # fmt: skip
    base.update(kwargs)
    with pytest.raises(ValueError, match=message):
        Furniture(**base)  # type: ignore[arg-type]


def test_doors_and_drawers_are_validated() -> None:
    with pytest.raises(ValueError, match="door hinge must be 'left' or 'right'"):
        Door("d", hinge="top")
    with pytest.raises(ValueError, match="drawer travel must be less than its depth"):
        Drawer("d", depth=0.3, travel=0.3)


def test_nesting_depth_of_100000_in_a_scene_is_a_located_error() -> None:
    from groundsym.nesting import MAX_TOML_DEPTH

    deep = 100_000
    with pytest.raises(SceneError) as err:
        parse_scene("[kitchen]\nroom = " + "[" * deep + "]" * deep + "\n", "deep.toml")
    assert (err.value.line, err.value.column) == (2, 8 + MAX_TOML_DEPTH)
    assert f"nested deeper than {MAX_TOML_DEPTH} levels" in err.value.message


def test_the_household_homes_are_read_from_the_scene_and_shared_with_the_operator() -> None:
    from sim.operator import HOMES

    scene = load_scene()
    assert scene.homes == HOMES  # one source: the shipped kitchen's [homes]
    assert dict(scene.homes["cup"]) == {"shelf": 2.0, "table": 1.0}
    assert scene.home("cup") == "shelf"  # the heaviest home other than the table
    assert scene.home("knife") == "drawer" and scene.home("milk") == "fridge"
    # the judge's homes: all but the table, heaviest first, ties in the order listed
    assert scene.stow_homes("cup") == ("shelf",)
    assert scene.stow_homes("coffee") == ("shelf", "cupboard")
    assert scene.stow_homes("plate") == ("counter", "shelf")
    tied = dataclasses.replace(scene, homes={"cup": {"table": 3, "shelf": 1, "counter": 1}})
    assert tied.stow_homes("cup") == ("shelf", "counter")
    own = parse_scene(MINIMAL + '\n[homes]\ncup = "table"\nplate = { table = 1 }\n')
    assert own.home("cup") is None and own.stow_homes("cup") == ()
    assert dict(own.homes) == {
        "cup": {"table": 1.0},
        "plate": {"table": 1.0},
    }
    assert parse_scene(MINIMAL).homes == HOMES  # no [homes]: the shipped kitchen's


@pytest.mark.parametrize(
    ("homes", "message", "where"),
    [
        ('cup = "sofa"', "cup has a home at unknown place 'sofa'", "13:1"),
        ("cup = { table = 0 }", "the weight of cup at table must be positive", "13:1"),
        ('cup = { table = "x" }', "must be a number", "13:1"),
        ('spoon = "table"', "unknown object class 'spoon'", "13:1"),
        ("cup = 3", "cup must be a place or a table", "13:1"),
    ],
)
def test_a_bad_home_is_located_at_its_class(homes: str, message: str, where: str) -> None:
    with pytest.raises(SceneError, match=message) as info:
        parse_scene(MINIMAL + "\n[homes]\n" + homes + "\n", "k.toml")
    assert str(info.value).startswith(f"k.toml:{where}:")
