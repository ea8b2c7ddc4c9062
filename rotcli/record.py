"""Records: classes of named fields, as :mod:`dataclasses` makes them, built without
generating code.

Why not ``dataclasses``: it writes and compiles each class's ``__init__``,
``__repr__``, ``__eq__`` and ``__hash__`` when the class is defined.  rotcli
defines some forty record classes, ten of them on the way of a one-shot
``rotcli convert``; by callgrind those ten cost 42 M of the command's 480 M
instructions (numpy's whole import is 402 M), ~6 ms of its start-up.  Here the
methods are shared functions that read the class's field list, so defining a
record costs microseconds; creating one costs a few microseconds more than a
dataclass's would, which no record of rotcli does per row.  Standard library only.

Conventions
-----------
The subset of :func:`dataclasses.dataclass` that rotcli uses, with the same
behaviour (``tests/test_record.py`` checks each against dataclasses):

- fields: the class's own annotated attributes in order (after those of record
  base classes), a default from the attribute's value or from :func:`field`;
  a field without a default after one with a default is a TypeError, a mutable
  (unhashable) default a ValueError;
- ``__init__`` (positional or keyword arguments, then ``__post_init__()`` when
  the class has one), ``__repr__``, and with ``eq`` (default) ``__eq__``: the
  same class and equal field tuples; a method the class defines itself is kept;
- ``frozen``: assigning or deleting a field raises :class:`FrozenInstanceError`
  (an AttributeError); ``object.__setattr__`` still sets one (in ``__post_init__``);
- ``__hash__``: of the compared fields when ``eq`` and ``frozen``; none (unhashable)
  when ``eq`` and not ``frozen``; the inherited one when not ``eq``;
- :func:`replace` makes a copy with some fields changed (through ``__init__``).
- Not supported (a TypeError, not a silent difference): ``ClassVar``, ``InitVar`` and
  ``KW_ONLY`` annotations, and the options ``order``, ``slots``, ``kw_only``.

Glossary
--------
record
    A class made by :func:`record`.
field
    One named value of a record (:class:`Field` describes it).
"""

from __future__ import annotations

__all__ = ["record", "field", "fields", "replace", "Field", "FrozenInstanceError", "MISSING"]


class _Missing:
    def __repr__(self):
        return "MISSING"


#: No default given.
MISSING = _Missing()


class FrozenInstanceError(AttributeError):
    """A field of a frozen record was assigned or deleted."""


class Field:
    """One field of a record: its name, default (or default factory), and whether it
    shows in ``repr`` and takes part in ``==`` and ``hash``."""

    __slots__ = ("name", "default", "default_factory", "repr", "compare")

    def __init__(self, default=MISSING, default_factory=MISSING, repr=True, compare=True):
        if default is not MISSING and default_factory is not MISSING:
            raise ValueError("cannot specify both default and default_factory")
        self.name = None
        self.default, self.default_factory = default, default_factory
        self.repr, self.compare = repr, compare

    @property
    def required(self) -> bool:
        """Whether ``__init__`` must be given this field (it has no default)."""
        return self.default is MISSING and self.default_factory is MISSING

    def __repr__(self):
        return (f"Field(name={self.name!r}, default={self.default!r}, "
                f"default_factory={self.default_factory!r}, repr={self.repr}, "
                f"compare={self.compare})")


def field(*, default=MISSING, default_factory=MISSING, repr=True, compare=True) -> Field:
    """A field's options, as the value of its annotated class attribute.

    Examples
    --------
    >>> @record
    ... class Bag:
    ...     items: list = field(default_factory=list)
    >>> Bag().items is not Bag().items
    True
    """
    return Field(default, default_factory, repr, compare)


def fields(obj_or_class) -> tuple[Field, ...]:
    """The fields of a record (class or instance), in order."""
    try:
        return obj_or_class.__record_fields__
    except AttributeError:
        raise TypeError("fields() takes a record or a record class") from None


def replace(obj, **changes):
    """A copy of the record ``obj`` with the ``changes`` made (``__init__`` runs again,
    so ``__post_init__`` checks the new values).

    Examples
    --------
    >>> @record(frozen=True)
    ... class Point:
    ...     x: float
    ...     y: float = 0.0
    >>> replace(Point(1.0, 2.0), y=5.0)
    Point(x=1.0, y=5.0)
    """
    for name in changes:
        if name not in type(obj).__record_names__:
            raise TypeError(f"{type(obj).__qualname__} has no field {name!r}")
    values = {f.name: getattr(obj, f.name) for f in type(obj).__record_fields__}
    values.update(changes)
    return type(obj)(**values)


def _own_fields(cls) -> list[Field]:
    found = []
    for name, kind in cls.__dict__.get("__annotations__", {}).items():
        if any(word in str(kind) for word in ("ClassVar", "InitVar", "KW_ONLY")):
            # dataclasses would not make these fields; records do not know them at all
            raise TypeError(f"{cls.__name__}.{name}: ClassVar, InitVar and KW_ONLY are not "
                            "supported by rotcli.record (a plain class attribute, without "
                            "an annotation, is not a field)")
        value = cls.__dict__.get(name, MISSING)
        f = value if isinstance(value, Field) else Field(default=value)
        f.name = name
        if f.default is not MISSING and type(f.default).__hash__ is None:
            raise ValueError(f"mutable default {type(f.default)} for field {name} is not "
                             "allowed: use default_factory")
        if isinstance(value, Field):   # the class attribute becomes the plain default
            if f.default is MISSING:
                delattr(cls, name)
            else:
                setattr(cls, name, f.default)
        found.append(f)
    return found


def _init(self, *args, **kwargs):
    cls = type(self)
    flds = cls.__record_fields__
    if len(args) > len(flds):   # Python's own words, counting self
        least = 1 + sum(f.required for f in flds)
        takes = f"from {least} to {len(flds) + 1}" if least <= len(flds) else f"{least}"
        raise TypeError(f"{cls.__qualname__}.__init__() takes {takes} positional "
                        f"arguments but {len(args) + 1} were given")
    values = {f.name: value for f, value in zip(flds, args)}
    for name, value in kwargs.items():
        if name not in cls.__record_names__:
            raise TypeError(f"{cls.__qualname__}.__init__() got an unexpected keyword "
                            f"argument {name!r}")
        if name in values:
            raise TypeError(f"{cls.__qualname__}.__init__() got multiple values for "
                            f"argument {name!r}")
        values[name] = value
    state = self.__dict__   # not setattr: a frozen record's fields are set here only
    for f in flds:
        if f.name in values:
            state[f.name] = values[f.name]
        elif f.default is not MISSING:
            state[f.name] = f.default
        elif f.default_factory is not MISSING:
            state[f.name] = f.default_factory()
        else:
            raise TypeError(f"{cls.__qualname__}.__init__() missing 1 required positional "
                            f"argument: {f.name!r}")
    post = getattr(self, "__post_init__", None)
    if post is not None:
        post()


def _repr(self):
    shown = ", ".join(f"{f.name}={getattr(self, f.name)!r}"
                      for f in type(self).__record_fields__ if f.repr)
    return f"{type(self).__qualname__}({shown})"


def _compared(self) -> tuple:
    return tuple(getattr(self, f.name) for f in type(self).__record_fields__ if f.compare)


def _eq(self, other):
    if other.__class__ is self.__class__:
        return _compared(self) == _compared(other)
    return NotImplemented


def _hash(self):
    return hash(_compared(self))


def _frozen_methods(cls):
    def __setattr__(self, name, value):
        if type(self) is cls or name in cls.__record_names__:
            raise FrozenInstanceError(f"cannot assign to field {name!r}")
        super(cls, self).__setattr__(name, value)

    def __delattr__(self, name):
        if type(self) is cls or name in cls.__record_names__:
            raise FrozenInstanceError(f"cannot delete field {name!r}")
        super(cls, self).__delattr__(name)

    return __setattr__, __delattr__


def _make(cls, frozen: bool, eq: bool):
    inherited: dict[str, Field] = {}
    for base in reversed(cls.__mro__[1:]):
        for f in base.__dict__.get("__record_fields__", ()):
            inherited[f.name] = f
    for f in _own_fields(cls):
        inherited[f.name] = f   # a field given again keeps its place, takes the new options
    flds = tuple(inherited.values())
    defaulted = False
    for f in flds:
        if defaulted and f.required:
            raise TypeError(f"non-default argument {f.name!r} follows default argument")
        defaulted = defaulted or not f.required
    cls.__record_fields__ = flds
    cls.__record_names__ = frozenset(f.name for f in flds)   # for lookups; order: the fields
    own = cls.__dict__
    for name, method in (("__init__", _init), ("__repr__", _repr)):
        if name not in own:
            setattr(cls, name, method)
    if eq and "__eq__" not in own:
        cls.__eq__ = _eq
    if frozen:
        if "__setattr__" in own or "__delattr__" in own:
            raise TypeError(f"cannot overwrite __setattr__ or __delattr__ of frozen {cls.__name__}")
        cls.__setattr__, cls.__delattr__ = _frozen_methods(cls)
    explicit_hash = "__hash__" in own and own["__hash__"] is not None
    if eq and not explicit_hash:
        cls.__hash__ = _hash if frozen else None
    return cls


def record(cls=None, /, *, frozen: bool = False, eq: bool = True):
    """Make ``cls`` a record (see the module docstring); as ``@record`` or
    ``@record(frozen=True, eq=False)``.

    Examples
    --------
    >>> @record(frozen=True)
    ... class Pair:
    ...     a: int
    ...     b: str = "x"
    >>> p = Pair(1)
    >>> p, p == Pair(1, "x"), hash(p) == hash((1, "x"))
    (Pair(a=1, b='x'), True, True)
    >>> p.a = 2
    Traceback (most recent call last):
    ...
    rotcli.record.FrozenInstanceError: cannot assign to field 'a'
    """
    def wrap(klass):
        return _make(klass, frozen, eq)

    return wrap if cls is None else wrap(cls)
