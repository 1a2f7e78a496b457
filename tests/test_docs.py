"""The docs' Python examples run, the docs site builds without a warning, and the
user pages hold no measurement history (that is benchmarks/RESULTS.md's).

Every ```python block of README.md and docs/**/*.md is executed in a fresh
namespace, except fragments whose first line is a ``# fragment`` comment
(signatures, or code that needs the reader's own robot or files). A block whose
first line is ``# continued`` runs after the blocks before it on the same page
(the chain back to the last block without that line), as a reader following a
tutorial runs them.
"""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FENCE = re.compile(r"^```python\s*\n(.*?)^```", re.S | re.M)


def _pages():
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def _blocks():
    for page in _pages():
        text = page.read_text()
        chain = []
        for match in FENCE.finditer(text):
            code = match.group(1)
            first = code.lstrip().split("\n", 1)[0]
            if first.startswith("# fragment"):
                continue
            chain = [*chain, code] if first.startswith("# continued") else [code]
            line = text[:match.start()].count("\n") + 1
            yield pytest.param("\n".join(chain), id=f"{page.relative_to(ROOT)}:{line}")


def test_docs_have_runnable_examples():
    assert len(list(_blocks())) >= 4


@pytest.mark.slow
@pytest.mark.parametrize("code", list(_blocks()))
def test_docs_example_runs(code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "<docs example>", "exec"), {"__name__": "__docs__"})


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("mkdocs") is None and not (Path(sys.executable).parent / "mkdocs").exists(),
                    reason="mkdocs not installed (the docs extra)")
def test_docs_site_builds_strict(tmp_path):
    out = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
                         cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    assert (tmp_path / "site" / "api" / "index.html").stat().st_size > 50_000


# -- user pages say what is; measurement history lives in benchmarks/RESULTS.md ------------

#: Lab-notebook marks that belong in benchmarks/RESULTS.md (or git), not in a user page.
HISTORY = {
    "a clock time": re.compile(r"\b\d{1,2}:\d{2}(?::\d{2})?\s*UTC\b"),
    "a temporary checkout": re.compile(r"/tmp/"),
    "a former value": re.compile(r"\(was \S"),
    "a round of work": re.compile(r"\b(?:First|Second|Third|Fourth) round\b"),
    "what was tried and removed": re.compile(r"\bTried and (?:removed|not kept)\b", re.I),
    "a run's load average": re.compile(r"\bload average\b"),
}


@pytest.mark.parametrize("page", [p for p in _pages() if p.parent != ROOT],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_pages_hold_no_measurement_history(page):
    text = page.read_text()
    found = [f"{what}: {m.group(0)!r} (line {text[:m.start()].count(chr(10)) + 1})"
             for what, pattern in HISTORY.items() for m in pattern.finditer(text)]
    assert not found, f"{page.relative_to(ROOT)} holds history for benchmarks/RESULTS.md: {found}"
