"""Frozen record classes whose methods are written on first use.

``@record`` gives a class with annotated fields what ``@dataclass(frozen=True,
slots=True)`` gives: ``__slots__``, an ``__init__`` over the fields (defaults, keyword-only
fields, ``__post_init__``), ``__eq__`` and ``__hash__`` over the fields that compare,
``__repr__`` over the fields shown, ``__match_args__``, instances that refuse assignment,
and pickling. The difference is when: :mod:`dataclasses` compiles five methods per class
at import, about a millisecond a class, which was most of the start-up of a command that
only reads a PDDL file. A record class compiles its ``__init__``, ``__eq__``, ``__hash__``
and ``__repr__`` together, in one go, the first time any of them is called, and then runs
as fast as a dataclass.

    @record
    class Atom:
        predicate: str
        args: tuple[str, ...] = ()
        pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)

:func:`replace` is :func:`dataclasses.replace` for records (and hands a dataclass to it).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any, TypeVar, dataclass_transform

    T = TypeVar("T")
else:  # typing's dataclass_transform only marks the decorator for type checkers

    def dataclass_transform(**_: object) -> object:
        return lambda decorated: decorated


__all__ = ["FrozenRecordError", "field", "record", "replace"]

_MISSING: Any = object()
_set = object.__setattr__
#: The methods compiled on first use.
_LAZY = ("__init__", "__eq__", "__hash__", "__repr__")


class FrozenRecordError(AttributeError):
    """A field of a record was assigned or deleted: records are frozen."""


class Field:
    """How one field of a record behaves (what :func:`field` returns)."""

    __slots__ = ("compare", "default", "default_factory", "kw_only", "name", "repr")

    def __init__(
        self,
        default: Any,
        compare: bool,
        repr: bool,
        kw_only: bool,
        default_factory: Callable[[], Any] | None = None,
    ) -> None:
        self.name = ""
        self.default = default
        self.default_factory = default_factory
        self.compare = compare
        self.repr = repr
        self.kw_only = kw_only


def field(
    *,
    default: Any = _MISSING,
    default_factory: Callable[[], Any] | None = None,
    compare: bool = True,
    repr: bool = True,
    kw_only: bool = False,
) -> Any:
    """Return a field's spec: its default (or a function that makes it, called per
    instance), whether it compares, shows, is keyword-only."""
    if default is not _MISSING and default_factory is not None:
        raise ValueError("a field takes a default or a default_factory, not both")
    return Field(default, compare, repr, kw_only, default_factory)


def _fields(cls: type) -> tuple[Field, ...]:
    specs = []
    # inspect.get_annotations would import inspect, the start-up this module saves
    for name, annotation in cls.__dict__.get("__annotations__", {}).items():  # noqa: RUF063
        if str(annotation).startswith(("ClassVar", "typing.ClassVar")):
            continue
        value = cls.__dict__.get(name, _MISSING)
        spec = value if isinstance(value, Field) else Field(value, True, True, False)
        spec.name = name
        specs.append(spec)
    positional = [f for f in specs if not f.kw_only]
    for before, after in itertools.pairwise(positional):
        if _has_default(before) and not _has_default(after):
            raise TypeError(
                f"{cls.__qualname__}: field {after.name!r} without a default follows "
                f"{before.name!r}, which has one"
            )
    return tuple(specs)


def _has_default(f: Field) -> bool:
    return f.default is not _MISSING or f.default_factory is not None


def _frozen_setattr(self: object, name: str, value: object) -> None:
    raise FrozenRecordError(f"cannot assign to field {name!r} of a frozen {type(self).__name__}")


def _frozen_delattr(self: object, name: str) -> None:
    raise FrozenRecordError(f"cannot delete field {name!r} of a frozen {type(self).__name__}")


def _getstate(self: Any) -> tuple[Any, ...]:
    return tuple(getattr(self, f.name) for f in type(self).__record_fields__)


def _setstate(self: Any, state: tuple[Any, ...]) -> None:
    for f, value in zip(type(self).__record_fields__, state, strict=True):
        _set(self, f.name, value)


def _write_methods(cls: Any) -> None:
    """Compile and set the class's ``__init__``, ``__eq__``, ``__hash__`` and ``__repr__``."""
    fields: tuple[Field, ...] = cls.__record_fields__
    scope: dict[str, Any] = {"_set": _set, "_MISSING": _MISSING}
    params: list[str] = []
    keyword: list[str] = []
    body = []
    for f in fields:
        shown = f.name
        if f.default_factory is not None:
            scope[f"_f_{f.name}"] = f.default_factory
            shown = f"{f.name}=_MISSING"
            body.append(f"    if {f.name} is _MISSING: {f.name} = _f_{f.name}()")
        elif f.default is not _MISSING:
            scope[f"_d_{f.name}"] = f.default
            shown = f"{f.name}=_d_{f.name}"
        (keyword if f.kw_only else params).append(shown)
    if keyword:
        params += ["*", *keyword]
    body += [f"    _set(self, {f.name!r}, {f.name})" for f in fields]
    if hasattr(cls, "__post_init__"):
        body.append("    self.__post_init__()")
    compared = [f"self.{f.name}," for f in fields if f.compare]
    other = [f"other.{f.name}," for f in fields if f.compare]
    shown_fields = ", ".join(f"{f.name}={{self.{f.name}!r}}" for f in fields if f.repr)
    source = "\n".join(
        [
            f"def __init__(self, {', '.join(params)}):",
            *(body or ["    pass"]),
            "def __eq__(self, other):",
            "    if other.__class__ is self.__class__:",
            f"        return ({' '.join(compared)}) == ({' '.join(other)})",
            "    return NotImplemented",
            "def __hash__(self):",
            f"    return hash(({' '.join(compared)}))",
            "def __repr__(self):",
            f'    return f"{{self.__class__.__qualname__}}({shown_fields})"',
        ]
    )
    exec(source, scope)
    for name in _LAZY:
        method = scope[name]
        method.__qualname__ = f"{cls.__qualname__}.{name}"
        setattr(cls, name, method)


def _first_use(cls: Any, name: str) -> Any:
    def method(self: Any, *args: Any, **kwargs: Any) -> Any:
        if cls.__dict__[name] is method:
            _write_methods(cls)
        return cls.__dict__[name](self, *args, **kwargs)

    method.__name__ = name
    method.__qualname__ = f"{cls.__qualname__}.{name}"
    return method


@dataclass_transform(frozen_default=True, field_specifiers=(field,))
def record(cls: type[T]) -> type[T]:
    """Return the frozen record class of cls (see the module's docstring)."""
    fields = _fields(cls)
    names = tuple(f.name for f in fields)
    namespace = {
        key: value
        for key, value in cls.__dict__.items()
        if key not in names and key not in ("__dict__", "__weakref__")
    }
    namespace["__slots__"] = names
    namespace["__match_args__"] = tuple(f.name for f in fields if not f.kw_only)
    namespace["__record_fields__"] = fields
    namespace["__setattr__"] = _frozen_setattr
    namespace["__delattr__"] = _frozen_delattr
    namespace["__getstate__"] = _getstate
    namespace["__setstate__"] = _setstate
    metaclass: Any = type(cls)
    made: Any = metaclass(cls.__name__, cls.__bases__, namespace)
    for name in _LAZY:
        setattr(made, name, _first_use(made, name))
    return made


def replace(obj: T, /, **changes: Any) -> T:
    """Return a copy of the record obj with the given fields changed (a dataclass too)."""
    fields = getattr(type(obj), "__record_fields__", None)
    if fields is None:
        import dataclasses

        return dataclasses.replace(obj, **changes)  # type: ignore[type-var]
    for f in fields:
        if f.name not in changes:
            changes[f.name] = getattr(obj, f.name)
    return type(obj)(**changes)
