"""The package's shape, for a tree of cpptp: import circles, upward imports, the longest functions and files.

Usage: python benchmarks/code_shape.py [ROOT]   (ROOT: a checkout, default this one)

The layers are those of tests/test_layers.py (this checkout's), applied to
ROOT's modules by name, so that an older tree (``git worktree add /tmp/old
REV``) is measured against today's order; its modules of other names are
listed as without a layer.  Imports under ``if TYPE_CHECKING:`` do not run
and are left out, as in the test.  A function's length counts its lines from
``def`` to its end, docstring included, and without the docstring.
"""

from __future__ import annotations

import ast
import importlib.util
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("_test_layers", HERE / "tests" / "test_layers.py")
assert _spec is not None and _spec.loader is not None
layers = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(layers)
# the private helpers of the test are its parts here: this script measures what it checks
LEGACY = {"cpptp._validation": 0, "cpptp.integration": 0, "cpptp.continuity": 3, "cpptp._task_model": 8,
          "cpptp._comparison_table": 9, "cpptp._cli_tasks": 10}


def modules(root: Path) -> dict[str, Path]:
    found = {}
    for file in sorted((root / "cpptp").rglob("*.py")):
        parts = list(file.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = file
    return found


def layer(module: str) -> int | None:
    if module in LEGACY:
        return LEGACY[module]
    return layers._layer(module)


def edges(mods: dict[str, Path]) -> set[tuple[str, str]]:
    layers.MODULES = mods   # the test's resolver looks names up in its MODULES
    out = set()
    for module, file in mods.items():
        for target, _, _ in layers._imports(module, file):
            if target != module and not target.startswith(module + "."):
                out.add((module, target))
    return out


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    sys.setrecursionlimit(10_000)

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def functions(mods: dict[str, Path], root: Path) -> list[tuple[int, int, str]]:
    rows = []
    for file in mods.values():
        for node in ast.walk(ast.parse(file.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                first = node.body[0]
                has_doc = (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
                           and isinstance(first.value.value, str) and len(node.body) > 1)
                start = node.body[1].lineno if has_doc else first.lineno
                total = (node.end_lineno or node.lineno) - node.lineno + 1
                rows.append((total, (node.end_lineno or start) - start + 1,
                             f"{file.relative_to(root)}:{node.name}"))
    return sorted(rows, reverse=True)


def main() -> None:
    root = Path(sys.argv[1]).resolve() if len(sys.argv) > 1 else HERE
    mods = modules(root)
    links = edges(mods)
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for a, b in links:
        graph[a].add(b)
    found = circles(graph)
    upward = sorted((a, b) for a, b in links if a != "cpptp" and b != "cpptp" and layer(a) is not None
                    and layer(b) is not None and layer(b) > layer(a))  # type: ignore[operator]
    print(f"{root}: {len(mods)} modules, {len(links)} imports (run time)")
    print(f"import circles: {len(found)}")
    for c in found:
        print("   ", " <-> ".join(c))
    print(f"upward imports: {len(upward)}")
    for a, b in upward:
        print(f"    {a} -> {b}")
    print("without a layer:", sorted(m for m in mods if m != "cpptp" and layer(m) is None) or "none")
    rows = functions(mods, root)
    print("longest functions (lines with docstring, without; name):")
    for total, body, name in rows[:5]:
        print(f"    {total:4d} {body:4d}  {name}")
    by_body = max(rows, key=lambda r: r[1])
    print(f"longest without docstring: {by_body[1]} lines, {by_body[2]}")
    sizes = sorted(((len(f.read_text().splitlines()), str(f.relative_to(root))) for f in mods.values()), reverse=True)
    print("longest files:", ", ".join(f"{path} {n}" for n, path in sizes[:4]))


if __name__ == "__main__":
    main()
