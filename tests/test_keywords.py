"""Every public constructor and entry point names an unknown keyword (issue 16, item 5).

The public names are those of each package's ``__all__``; each is called with
one keyword it does not take and must raise a CpptpValueError that names the
keyword and its value and lists the keywords it takes, before it does any
work.  Abstract classes and protocols cannot be called and are listed apart.
"""

from __future__ import annotations

import enum
import importlib
import inspect

import pytest

from cpptp.errors import CpptpValueError
from cpptp.keywords import checked_keywords

pytest.importorskip("cpptp.ocp")

PACKAGES = ("cpptp", "cpptp.robots", "cpptp.paths", "cpptp.cp", "cpptp.reference", "cpptp.ptp", "cpptp.ocp",
            "cpptp.mpc", "cpptp.tasks", "cpptp.compare", "cpptp.batch", "cpptp.plot", "cpptp.audit",
            "cpptp.simulate", "cpptp.trajectory", "cpptp.scene", "cpptp.viewer")
#: Public names that cannot be called with keywords at all: abstract bases and protocols.
NOT_CALLABLE = {"cpptp.Result", "cpptp.robots.Robot", "cpptp.paths.Path", "cpptp.paths.ContinuationScheme",
                "cpptp.ptp.PathVariables", "cpptp.ocp.Problem", "cpptp.mpc.Controller"}
NOT_CALLABLE |= {"cpptp.paths.Redundancy"}      # issue 20: the base of NullSpace and HeldJoint
#: The positionals that come before the keywords where the call needs them first: the lazy
#: wrappers of cpptp.robots pass their keywords on (``**kwargs``) to the function that checks them.
POSITIONALS = {"cpptp.robots.from_urdf": ("robot.urdf", "tool0"), "cpptp.robots.load": ("ur5",)}


def _public_callables() -> dict[str, object]:
    found: dict[int, tuple[str, object]] = {}
    for package in PACKAGES:
        module = importlib.import_module(package)
        for name in getattr(module, "__all__", []):
            obj = getattr(module, name)
            if inspect.isclass(obj) and issubclass(obj, (BaseException, enum.Enum)):
                continue
            if inspect.isclass(obj) or inspect.isfunction(obj):
                found.setdefault(id(obj), (f"{package}.{name}", obj))
    return dict(found.values())


PUBLIC = _public_callables()


def test_the_table_covers_the_public_names():
    assert len(PUBLIC) >= 100
    assert NOT_CALLABLE <= set(PUBLIC)


@pytest.mark.parametrize("qualified", sorted(set(PUBLIC) - NOT_CALLABLE))
def test_an_unknown_keyword_is_a_named_error(qualified):
    obj = PUBLIC[qualified]
    with pytest.raises(CpptpValueError) as exc:
        obj(*POSITIONALS.get(qualified, ()), bogus_keyword=17)
    message = str(exc.value)
    assert "bogus_keyword = 17" in message and "it takes" in message, message
    signature = inspect.signature(obj)
    if any(p.kind is p.VAR_KEYWORD for p in signature.parameters.values()):
        assert "tool_frame" in message          # the keywords of the function it passes them to
        return
    takes = [p.name for p in signature.parameters.values()
             if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name != "self"]
    for name in takes:
        assert name in message, (name, message)


@pytest.mark.parametrize("qualified", sorted(NOT_CALLABLE))
def test_abstract_names_refuse_calls_as_python_does(qualified):
    obj = PUBLIC[qualified]
    assert inspect.isabstract(obj) or getattr(obj, "_is_protocol", False) or not inspect.signature(obj).parameters


def test_a_near_miss_is_suggested():
    from cpptp.robots import Planar2DoF

    with pytest.raises(CpptpValueError, match=r"max_torgue = 1\.0 is not a keyword it takes \(did you mean "
                                              r"'max_torque'\?\)"):
        Planar2DoF(max_torgue=1.0)


def test_known_keywords_and_positionals_pass_through():
    @checked_keywords
    def f(a, b=2, *, c=3):
        return a + b + c

    assert f(1, 2, c=4) == 7 and f(a=1) == 6
    assert inspect.signature(f) == inspect.signature(f.__wrapped__)
    with pytest.raises(CpptpValueError, match="d = 'x' is not a keyword it takes; it takes a, b, c"):
        f(1, d="x")


def test_positional_only_names_are_not_keywords():
    @checked_keywords
    def g(name, /, other=0):
        return name

    with pytest.raises(CpptpValueError, match="it takes other"):
        g(name="x")
