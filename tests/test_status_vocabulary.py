"""One outcome vocabulary: every result's ``status`` is a :class:`cpptp.Status`."""

from __future__ import annotations

import ast
import dataclasses
import enum
import importlib
import inspect
from pathlib import Path

import pytest

import cpptp

PACKAGE = Path(cpptp.__file__).parent
MODULE_NAMES = sorted(
    ".".join(f.relative_to(PACKAGE.parent).with_suffix("").parts).removesuffix(".__init__")
    for f in PACKAGE.rglob("*.py")
    if f.name != "__main__.py"
)


def _classes_with_status():
    found = {}
    for name in MODULE_NAMES:
        module = importlib.import_module(name)
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if cls.__module__.startswith("cpptp") and dataclasses.is_dataclass(cls):
                if any(field.name == "status" for field in dataclasses.fields(cls)):
                    found[f"{cls.__module__}.{cls.__qualname__}"] = cls
    return found


CLASSES = _classes_with_status()


def test_the_results_are_found():
    # The scan must see the results of every job; a broken scan would pass vacuously.
    names = set(CLASSES)
    for expected in ("cpptp.cp", "cpptp.ptp", "cpptp.ocp", "cpptp.mpc", "cpptp.simulate", "cpptp.reference"):
        assert any(n.startswith(expected) for n in names), (expected, sorted(names))


@pytest.mark.parametrize("qualified", sorted(CLASSES))
def test_status_field_is_cpptp_status(qualified):
    cls = CLASSES[qualified]
    # Resolve the one annotation (the others may name types imported for type checking only).
    annotation = next(f.type for f in dataclasses.fields(cls) if f.name == "status")
    if isinstance(annotation, str):
        annotation = eval(annotation, vars(importlib.import_module(cls.__module__)))  # noqa: S307
    assert annotation is cpptp.Status, f"{qualified}.status is {annotation!r}"


def test_no_other_status_enum():
    others = []
    for file in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(file.read_text())):
            if isinstance(node, ast.ClassDef) and node.name.endswith("Status"):
                bases = {ast.unparse(base) for base in node.bases}
                if any("Enum" in base for base in bases) and file.name != "status.py":
                    others.append(f"{file.relative_to(PACKAGE)}:{node.lineno} {node.name}")
    assert others == []


def test_status_is_an_enum_with_ok():
    assert issubclass(cpptp.Status, enum.Enum)
    assert cpptp.Status.OK in cpptp.Status
