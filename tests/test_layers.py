"""The package's import graph: no circles, no import from a higher layer, no private names across packages.

The layers, bottom to top, are those of docs/README.md ("How the package is laid out"). A module may import
modules of its own layer or of lower layers only; the import graph (package ``__init__``
re-exports of their own submodules aside) has no circles.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "cpptp"

# Bottom to top.  The package itself (cpptp/__init__.py, which re-exports the names a newcomer
# starts from) stands above them all; only the command imports from it, for __version__.
# Each entry is a module or a package (which covers its submodules).
LAYERS: tuple[tuple[str, ...], ...] = (
    ("cpptp.status", "cpptp.errors", "cpptp.validation", "cpptp.memory", "cpptp.interrupts", "cpptp.keywords",
     "cpptp.result", "cpptp.rotations", "cpptp.runge_kutta", "cpptp.jit"),
    ("cpptp.robots",),
    ("cpptp.paths",),
    ("cpptp.viewer",),
    ("cpptp.sample_jumps", "cpptp.samplers", "cpptp.trajectory", "cpptp.trajectory_export", "cpptp.trajectory_files",
     "cpptp.trajectory_formats", "cpptp.file_writes", "cpptp.tool_audit", "cpptp.rate_audit", "cpptp.audit",
     "cpptp.simulate"),
    ("cpptp.scene",),
    ("cpptp.cp",),
    ("cpptp.reference",),
    ("cpptp.ptp", "cpptp.ocp"),
    ("cpptp.mpc",),
    ("cpptp.tasks",),
    ("cpptp.compare", "cpptp.plot"),
    ("cpptp.batch",),
    ("cpptp.cli", "cpptp.__main__"),
)


def _modules() -> dict[str, Path]:
    modules = {}
    for file in sorted(PACKAGE.rglob("*.py")):
        parts = list(file.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join(parts)] = file
    return modules


MODULES = _modules()


def _layer(module: str) -> int | None:
    if module == "cpptp":
        return len(LAYERS)
    best: tuple[int, int] | None = None
    for level, names in enumerate(LAYERS):
        for name in names:
            if module == name or module.startswith(name + "."):
                if best is None or len(name) > best[1]:
                    best = (level, len(name))
    return None if best is None else best[0]


def _runtime_nodes(tree: ast.AST):
    """Every node of ``tree`` but those under ``if TYPE_CHECKING:`` (annotations only, never run)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and ast.unparse(child.test) in ("TYPE_CHECKING", "typing.TYPE_CHECKING"):
                stack.extend(child.orelse)
                continue
            stack.append(child)


def _imports(module: str, file: Path) -> list[tuple[str, str | None, int]]:
    """(imported module, imported name or None, line) for every import of a cpptp module."""
    found = []
    is_package = file.name == "__init__.py"
    for node in _runtime_nodes(ast.parse(file.read_text(), str(file))):
        if isinstance(node, ast.Import):
            found += [(alias.name, None, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".") if is_package else module.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                if f"{target}.{alias.name}" in MODULES:
                    found.append((f"{target}.{alias.name}", None, node.lineno))
                else:
                    found.append((target, alias.name, node.lineno))
    return [(target, name, line) for target, name, line in found if target in MODULES]


EDGES = {
    (module, target, name, line)
    for module, file in MODULES.items()
    for target, name, line in _imports(module, file)
    if target != module
}


def _subpackage(module: str) -> str:
    """The top-level unit a module belongs to: cpptp.X for cpptp/X.py and cpptp/X/..."""
    parts = module.split(".")
    return ".".join(parts[:2])


def test_every_module_has_a_layer():
    assert [m for m in MODULES if m != "cpptp" and _layer(m) is None] == []


@pytest.mark.parametrize("module", sorted(set(MODULES) - {"cpptp.__main__"}))
def test_every_module_imports(module):
    importlib.import_module(module)


def test_no_module_imports_a_higher_layer():
    upward = sorted(
        f"{module}:{line} imports {target} (layer {_layer(target)} above {_layer(module)})"
        for module, target, name, line in EDGES
        if module != "cpptp" and _layer(target) > _layer(module)
        and not (target == "cpptp" and name == "__version__")
    )
    assert upward == []


def test_no_import_circles():
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for module, target, _, _ in EDGES:
        if not target.startswith(module + "."):  # a package re-exporting its own submodule
            graph[module].add(target)
    state: dict[str, int] = {}
    circles = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                circles.append(" -> ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = 2

    for module in sorted(graph):
        if module not in state:
            visit(module, [])
    assert circles == []


def test_no_private_name_crosses_a_package():
    crossings = sorted(
        f"{module}:{line} imports {target}{'.' + name if name else ''}"
        for module, target, name, line in EDGES
        if _subpackage(module) != _subpackage(target)
        and (any(part.startswith("_") and part != "__init__" for part in target.split("."))
             or (name is not None and name.startswith("_") and not name.startswith("__")))
    )
    assert crossings == []
