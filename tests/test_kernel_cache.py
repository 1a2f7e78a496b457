"""The Numba kernels' cache on a read-only install (issue 16, item 4): never an import error.

Each case runs a fresh interpreter, with ``NUMBA_CACHE_DIR`` unset and ``HOME``,
``XDG_CACHE_HOME`` and ``TMPDIR`` inside the test's folder, in which Numba's
own check of a cache folder (``_CacheLocator.ensure_cache_path``, which every
locator calls before it accepts its folder) fails as an unwritable folder
does: with ``PermissionError``.  Numba's locators then go through their own code
and find no folder, as on a read-only install (we run as root, for whom
``chmod`` would not make a folder read-only).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cpptp import jit

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, math, os, sys, warnings
from numba.core import caching

writable = sys.argv[1]           # the one folder (and those below it) left writable, or ""
real_ensure = caching._CacheLocator.ensure_cache_path

def ensure_cache_path(self):
    path = self.get_cache_path()
    if not writable or not os.path.abspath(path).startswith(writable + os.sep):
        raise PermissionError(13, "Permission denied (read-only in this test)", path)
    return real_ensure(self)

caching._CacheLocator.ensure_cache_path = ensure_cache_path
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    from cpptp import jit
    from cpptp.cp import DPOptions, solve
    from cpptp.paths import JointPath
    from cpptp.robots import Planar2DoF
    res = solve(Planar2DoF(), JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]]), DPOptions(grid=50))
print(json.dumps({"ok": res.ok, "fallback": jit.fallback_cache_dir(),
                  "warnings": [[w.category.__name__, str(w.message)] for w in caught]}))
"""


def _run_child(tmp_path, writable):
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(HOME=str(tmp_path / "home"), XDG_CACHE_HOME=str(tmp_path / "home" / ".cache"),
               TMPDIR=str(tmp_path / "tmp"), PYTHONPATH=str(ROOT))
    for folder in ("home", "tmp"):
        (tmp_path / folder).mkdir()
    out = subprocess.run([sys.executable, "-c", CHILD, writable], env=env, capture_output=True, text=True,
                         cwd=tmp_path, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_read_only_install_caches_in_cpptps_own_folder(tmp_path):
    fallback = tmp_path / "tmp" / f"cpptp-numba-{os.getuid()}"
    doc = _run_child(tmp_path, str(fallback))
    assert doc["ok"]
    assert doc["fallback"] == str(fallback)
    assert doc["warnings"] == []
    assert os.stat(fallback).st_mode & 0o777 == 0o700
    cached = [p.name for p in fallback.rglob("*") if p.suffix in (".nbi", ".nbc")]
    assert any(name.startswith("kernels.transition_interval") for name in cached), cached
    assert any(name.startswith("controllable_sets.") for name in cached), cached
    assert not list((tmp_path / "home").rglob("*.nbi"))


@pytest.mark.slow
def test_no_writable_folder_runs_uncached_with_one_warning(tmp_path):
    doc = _run_child(tmp_path, "")
    assert doc["ok"]
    assert len(doc["warnings"]) == 1, doc["warnings"]
    category, message = doc["warnings"][0]
    assert category == "KernelCacheWarning"
    assert "NUMBA_CACHE_DIR" in message and "cpptp-numba-" in message
    assert not list(tmp_path.rglob("*.nbi"))


def test_a_cache_folder_of_another_user_is_not_used(tmp_path):
    # Numba loads its cache files as pickles: someone else's folder in a shared /tmp could run their code.
    planted = tmp_path / "planted"
    planted.mkdir(mode=0o700)
    os.chown(planted, os.getuid() + 1, -1)
    assert "belongs to another user" in jit._private_folder(str(planted))
    link = tmp_path / "link"
    link.symlink_to(tmp_path)
    assert "is not a folder" in jit._private_folder(str(link))


def test_own_cache_folder_open_to_others_is_closed(tmp_path):
    folder = tmp_path / "open"
    folder.mkdir()
    os.chmod(folder, 0o777)
    assert jit._private_folder(str(folder)) is None
    assert os.stat(folder).st_mode & 0o777 == 0o700
    assert jit._private_folder(str(tmp_path / "new" / "cache")) is None
    assert os.stat(tmp_path / "new" / "cache").st_mode & 0o777 == 0o700
