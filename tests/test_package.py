"""The package's front door: ``help(cpptp)`` names the four jobs, and its example runs as shown."""

from __future__ import annotations

import re
import subprocess
import sys

import cpptp


def test_the_docstring_names_the_four_jobs_and_their_entry_points():
    doc = cpptp.__doc__
    for entry in ("cp.solve", "ptp.solve", "ptp.multistart", "ocp.solve", "mpc.simulate_closed_loop",
                  "cpptp.compare", "cpptp.robots", "cpptp.paths"):
        assert entry in doc, entry


def test_the_docstring_example_prints_what_it_says(capsys):
    block = cpptp.__doc__.split("A first motion::", 1)[1].split("\n\n")[1]
    code = "\n".join(line[4:] for line in block.splitlines())
    exec(compile(code, "cpptp.__doc__", "exec"), {})          # noqa: S102 (the package's own text)
    printed = capsys.readouterr().out.splitlines()
    expected = [m.group(1).strip() for m in re.finditer(r"# (.*)$", code, flags=re.M)]
    assert printed == expected


def test_subpackages_load_when_first_named():
    code = ("import sys, cpptp; assert 'numba' not in sys.modules and 'casadi' not in sys.modules; "
            "cpptp.cp.solve; assert 'numba' in sys.modules; print(sorted(set(dir(cpptp)) & {'cp', 'ocp', 'mpc'}))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "['cp', 'mpc', 'ocp']"


def test_an_unknown_attribute_is_an_attribute_error():
    try:
        cpptp.nonexistent  # noqa: B018
    except AttributeError as exc:
        assert "nonexistent" in str(exc)
    else:
        raise AssertionError("cpptp.nonexistent did not raise")
