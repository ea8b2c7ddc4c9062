"""rotcli.record against dataclasses: each class is made both ways from one body, and
every behaviour rotcli relies on must come out the same."""

from __future__ import annotations

import dataclasses
import pickle

import pytest

from rotcli import record as rec


def both(body, **options):
    """(the dataclass, the record) made from a fresh copy of ``body``'s namespace each
    (field() objects are given per maker, as they would be in the source)."""
    made = []
    for maker, fld in ((dataclasses.dataclass, dataclasses.field), (rec.record, rec.field)):
        ns = body(fld)
        cls = type(ns.pop("__name__", "Thing"), ns.pop("__bases__", (object,)), ns)
        made.append(maker(**options)(cls))
    return made


def point(fld):
    return {"__annotations__": {"x": "float", "y": "float", "tags": "list"},
            "y": 0.0, "tags": fld(default_factory=list), "__doc__": "a point"}


def secret(fld):
    return {"__annotations__": {"name": "str", "key": "str", "note": "str"},
            "key": fld(default="k", repr=False), "note": fld(default="", compare=False),
            "__doc__": "with a hidden and an uncompared field"}


def checked(fld):
    def __post_init__(self):
        if self.n < 0:
            raise ValueError("n < 0")
        object.__setattr__(self, "double", 2 * self.n)
    return {"__annotations__": {"n": "int"}, "__post_init__": __post_init__, "__doc__": "."}


@pytest.mark.parametrize("frozen", [False, True])
@pytest.mark.parametrize("eq", [True, False])
def test_init_repr_eq_hash_as_dataclasses(frozen, eq):
    dc, rc = both(point, frozen=frozen, eq=eq)
    for args, kwargs in [((1.0,), {}), ((1.0, 2.0), {}), ((), {"x": 3.0, "y": 4.0}),
                         ((1.0,), {"tags": ["a"]})]:
        d, r = dc(*args, **kwargs), rc(*args, **kwargs)
        assert repr(d) == repr(r)
        assert vars(d) == vars(r)
        assert (d == dc(*args, **kwargs)) == (r == rc(*args, **kwargs))
        assert (d == dc(9.0)) == (r == rc(9.0))
        assert (r == "text") is False and (r != "text") is True
        hashable_d = type(d).__hash__ is not None
        assert hashable_d == (type(r).__hash__ is not None)
        if frozen and eq:   # (a list is unhashable: a tuple in its place)
            assert hash(dc(1.0, 2.0, ())) == hash(rc(1.0, 2.0, ())) == hash((1.0, 2.0, ()))
        elif not eq:
            assert hash(r) == object.__hash__(r)
    assert dc(1.0).tags is not dc(1.0).tags and rc(1.0).tags is not rc(1.0).tags


@pytest.mark.parametrize("args, kwargs", [((), {}), ((1, 2, 3, 4), {}), ((1,), {"x": 2}),
                                          ((1,), {"z": 2})])
def test_bad_arguments_are_type_errors_as_with_dataclasses(args, kwargs):
    dc, rc = both(point)
    with pytest.raises(TypeError) as d:
        dc(*args, **kwargs)
    with pytest.raises(TypeError) as r:
        rc(*args, **kwargs)
    # the same complaint (the dataclass names the method by its qualified name too)
    assert str(d.value).split("()", 1)[1] == str(r.value).split("()", 1)[1]


def test_frozen_fields_cannot_be_set_or_deleted():
    dc, rc = both(point, frozen=True)
    for obj in (dc(1.0), rc(1.0)):
        with pytest.raises(AttributeError, match="cannot assign to field 'x'"):
            obj.x = 2.0
        with pytest.raises(AttributeError, match="cannot delete field 'y'"):
            del obj.y
        with pytest.raises(AttributeError):
            obj.other = 1
    assert issubclass(rec.FrozenInstanceError, AttributeError)


def test_repr_and_compare_options_and_post_init():
    dc, rc = both(secret, frozen=True)
    assert repr(dc("a", note="n")) == repr(rc("a", note="n")) == "Thing(name='a', note='n')"
    assert rc("a", note="n") == rc("a", note="other") and rc("a") != rc("a", key="z")
    assert hash(rc("a", note="n")) == hash(dc("a", note="n")) == hash(("a", "k"))
    dc, rc = both(checked, frozen=True)
    assert dc(3).double == rc(3).double == 6
    for cls in (dc, rc):
        with pytest.raises(ValueError, match="n < 0"):
            cls(-1)


def test_replace_pickle_and_fields():
    dc, rc = both(point, frozen=True)
    globals()["Thing"] = rc       # pickle finds a class by its module and name
    try:
        r = rc(1.0, 2.0, ["t"])
        assert rec.replace(r, y=5.0) == rc(1.0, 5.0, ["t"])
        assert repr(rec.replace(r, y=5.0)) == repr(dataclasses.replace(dc(1.0, 2.0, ["t"]), y=5.0))
        with pytest.raises(TypeError, match="no field 'z'"):
            rec.replace(r, z=1)
        rc.__module__, rc.__qualname__ = __name__, "Thing"
        assert pickle.loads(pickle.dumps(r)) == r
    finally:
        del globals()["Thing"]
    assert [f.name for f in rec.fields(r)] == [f.name for f in dataclasses.fields(dc)]
    with pytest.raises(TypeError):
        rec.fields(object())


def test_definition_errors_as_with_dataclasses():
    for maker, fld in ((dataclasses.dataclass, dataclasses.field), (rec.record, rec.field)):
        with pytest.raises(TypeError, match="non-default argument 'b' follows default"):
            maker(type("Bad", (), {"__annotations__": {"a": "int", "b": "int"}, "a": 1}))
        with pytest.raises(ValueError, match="mutable default"):
            maker(type("Bad", (), {"__annotations__": {"a": "list"}, "a": []}))
        with pytest.raises(ValueError, match="both default and default_factory"):
            fld(default=1, default_factory=list)


@pytest.mark.parametrize("kind", ["ClassVar[int]", "InitVar[int]", "KW_ONLY"])
def test_what_records_do_not_support_is_refused(kind):
    with pytest.raises(TypeError, match="not supported by rotcli.record"):
        rec.record(type("Odd", (), {"__annotations__": {"a": kind}}))
    with pytest.raises(TypeError):
        rec.record(order=True)


def test_inheritance_subclass_fields_and_plain_bases():
    class Plain:
        units = "m"          # a plain base's attributes are not fields
        dims: tuple = (3,)   # nor its annotations

    @rec.record(frozen=True)
    class Base(Plain):
        a: int
        b: int = 2

    @rec.record(frozen=True)
    class Child(Base):
        c: int = 3
        b: int = 20          # given again: keeps its place, new default

    assert [f.name for f in rec.fields(Child)] == ["a", "b", "c"]
    assert repr(Child(1)) == "test_inheritance_subclass_fields_and_plain_bases.<locals>.Child(a=1, b=20, c=3)"
    assert Child(1).units == "m" and Child(1) != Base(1, 20)

    class Sub(Base):          # not a record: may set its own attributes
        pass

    s = Sub(1)
    s.extra = 5
    with pytest.raises(AttributeError):
        s.a = 9


def test_a_method_the_class_defines_is_kept():
    @rec.record
    class Own:
        a: int

        def __repr__(self):
            return "mine"

        def __eq__(self, other):
            return True

        __hash__ = object.__hash__

    assert repr(Own(1)) == "mine" and Own(1) == Own(2)
    assert Own.__hash__ is object.__hash__   # kept, not made None (eq and not frozen)
