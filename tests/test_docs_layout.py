"""docs/README.md's package layout is the package's: every module under cpptp/ is named in it,
and every module or folder it names exists.

To go in tests/ (ROOT is the repository root, one level above this file's folder).

How the section names modules, so that it reads as prose: a backticked path
that starts with ``cpptp/`` names that file (``cpptp/audit.py``) or package
folder (``cpptp/cp/``, which names its ``__init__.py``); a backticked bare name
(``solve.py``, ``models/``) is relative to the last folder named before it in
the section (``cpptp/cp/``: `solve.py`` is ``cpptp/cp/solve.py``).  Other
backticked words (class and function names, ``ur5.urdf``) are not paths.
"""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = Path("docs") / "README.md"
HEADING = "## How the package is laid out"
TICKED = re.compile(r"`([^`\n]+)`")
#: A path token: ``cpptp/...`` or a bare name, ending in ``.py`` (a module) or ``/`` (a folder).
PATH_TOKEN = re.compile(r"^(?:cpptp/(?:[A-Za-z_]\w*/)*(?:[A-Za-z_]\w*\.py)?|(?:[A-Za-z_]\w*/)+|[A-Za-z_]\w*\.py)$")


def layout_section(root: Path) -> str:
    """The text of the layout section of docs/README.md (up to the next ``## `` heading)."""
    text = (root / PAGE).read_text(encoding="utf-8")
    assert HEADING in text, f"{PAGE} has no section {HEADING!r}"
    section = text.split(HEADING, 1)[1]
    return re.split(r"^## ", section, maxsplit=1, flags=re.M)[0]


def named_paths(section: str) -> list[str]:
    """Every path the section names, relative to the repository root, in order (folders end in ``/``)."""
    folder, named = None, []
    for token in TICKED.findall(section):
        if not PATH_TOKEN.match(token):
            continue
        if token.startswith("cpptp/"):
            path = token
        elif folder is None:
            raise AssertionError(f"{PAGE}: `{token}` comes before any folder it could be relative to")
        else:
            path = folder + token
        if path.endswith("/"):
            folder = path
        named.append(path)
    return named


def package_modules(root: Path) -> set[str]:
    """Every module file under cpptp/, relative to the repository root."""
    return {p.relative_to(root).as_posix() for p in (root / "cpptp").rglob("*.py")
            if "__pycache__" not in p.parts}


def modules_named(named: list[str], root: Path) -> set[str]:
    """The module files the named paths stand for (a package folder stands for its ``__init__.py``)."""
    files = set()
    for path in named:
        if path.endswith("/"):
            if (root / path / "__init__.py").is_file():
                files.add(path + "__init__.py")
        else:
            files.add(path)
    return files


def test_layout_names_every_module():
    named = modules_named(named_paths(layout_section(ROOT)), ROOT)
    missing = sorted(package_modules(ROOT) - named)
    assert not missing, f"{PAGE}, {HEADING!r}, does not name: {missing}"


def test_layout_names_only_what_exists():
    wrong = [path for path in named_paths(layout_section(ROOT)) if not (ROOT / path).exists()]
    assert not wrong, f"{PAGE}, {HEADING!r}, names what does not exist: {wrong}"


def test_layout_names_each_module_once():
    named = [p for p in named_paths(layout_section(ROOT)) if p.endswith(".py")]
    twice = sorted({p for p in named if named.count(p) > 1})
    assert not twice, f"{PAGE}, {HEADING!r}, names more than once: {twice}"
