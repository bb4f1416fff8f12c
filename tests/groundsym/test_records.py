"""Record classes behave as frozen, slotted dataclasses do, with their methods made on first use."""

from __future__ import annotations

import copy
import dataclasses
import pickle
import subprocess
import sys
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from groundsym.records import FrozenRecordError, field, record, replace


@record
class Point:
    """A point with a hidden, non-comparing label."""

    x: int
    y: int = 0
    tags: tuple[str, ...] = ()
    label: str = field(default="", compare=False, repr=False, kw_only=True)
    seen: list[int] = field(default_factory=list, compare=False, kw_only=True)

    def __post_init__(self) -> None:
        if type(self.tags) is not tuple:
            object.__setattr__(self, "tags", tuple(self.tags))
        if self.x < 0:
            raise ValueError("x must not be negative")


@dataclasses.dataclass(frozen=True, slots=True)
class PointDC:
    """The same class as a dataclass, the reference."""

    x: int
    y: int = 0
    tags: tuple[str, ...] = ()
    label: str = dataclasses.field(default="", compare=False, repr=False, kw_only=True)
    seen: list[int] = dataclasses.field(default_factory=list, compare=False, kw_only=True)

    def __post_init__(self) -> None:
        if type(self.tags) is not tuple:
            object.__setattr__(self, "tags", tuple(self.tags))
        if self.x < 0:
            raise ValueError("x must not be negative")


values = st.tuples(
    st.integers(0, 5),
    st.integers(-2, 2),
    st.lists(st.sampled_from("ab"), max_size=2),
    st.text("xy", max_size=2),
)


@given(values, values)
def test_equality_hashing_and_repr_are_those_of_the_dataclass(a: Any, b: Any) -> None:
    ra, rb = Point(a[0], a[1], a[2], label=a[3]), Point(b[0], b[1], b[2], label=b[3])
    da, db = PointDC(a[0], a[1], a[2], label=a[3]), PointDC(b[0], b[1], b[2], label=b[3])
    assert (ra == rb) == (da == db)
    assert (hash(ra) == hash(rb)) == (hash(da) == hash(db)) or (ra != rb)
    assert repr(ra).replace("Point(", "PointDC(") == repr(da)
    assert ra.tags == da.tags and type(ra.tags) is tuple


def test_defaults_keyword_only_fields_and_post_init() -> None:
    p = Point(1)
    assert (p.x, p.y, p.tags, p.label, p.seen) == (1, 0, (), "", [])
    assert Point(1).seen is not Point(1).seen  # a default factory is called per instance
    with pytest.raises(TypeError):
        Point(1, 2, (), "label")  # type: ignore[misc]  # label is keyword-only
    with pytest.raises(ValueError, match="negative"):
        Point(-1)
    with pytest.raises(TypeError):
        Point()  # type: ignore[call-arg]
    assert Point.__match_args__ == ("x", "y", "tags")
    assert Point(1, label="a") == Point(1, label="b")
    assert Point(1) != (1, 0, ())  # only a record of the same class compares equal


def test_records_are_frozen_and_slotted() -> None:
    p = Point(1)
    with pytest.raises(FrozenRecordError):
        p.x = 2  # type: ignore[misc]
    with pytest.raises(AttributeError):
        del p.y  # type: ignore[misc]
    assert not hasattr(p, "__dict__")
    assert Point.__slots__ == ("x", "y", "tags", "label", "seen")


def test_pickling_and_copying_keep_every_field() -> None:
    p = Point(3, 4, ("a",), label="kept", seen=[1])
    for q in (pickle.loads(pickle.dumps(p)), copy.copy(p), copy.deepcopy(p)):
        assert q == p and q.label == "kept" and q.seen == [1]


def test_replace_changes_fields_and_runs_post_init() -> None:
    p = Point(1, 2, label="a")
    q = replace(p, y=5)
    assert (q.x, q.y, q.label) == (1, 5, "a")
    with pytest.raises(ValueError, match="negative"):
        replace(p, x=-1)
    with pytest.raises(TypeError):
        replace(p, z=1)
    assert replace(PointDC(1), y=2) == PointDC(1, 2)  # a dataclass is handed to dataclasses


def test_a_field_without_a_default_after_one_with_is_refused() -> None:
    with pytest.raises(TypeError, match="'b' without a default follows 'a'"):

        @record
        class Bad:
            a: int = 0
            b: int  # type: ignore[misc]

    with pytest.raises(ValueError, match="not both"):
        field(default=1, default_factory=int)


def test_methods_are_compiled_on_first_use_not_when_the_class_is_made() -> None:
    code = (
        "from groundsym.records import record\n"
        "@record\n"
        "class A:\n"
        "    x: int\n"
        "before = A.__init__.__code__.co_varnames[:2]\n"
        "a = A(1)\n"
        "after = A.__init__.__code__.co_varnames[:2]\n"
        "print(before, after, a == A(1), hash(a) == hash(A(1)), repr(a))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "('self', 'args') ('self', 'x') True True A(x=1)"
