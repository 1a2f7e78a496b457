"""A task file is untrusted input (issue 16, item 1): its name is a file-name stem only, and its
IPOPT options cannot name files or load libraries.

Each case failed on the code before: the name ``../escaped`` wrote ``escaped_*`` beside ``--out``,
``output_file`` emptied the file it named, ``hsllib`` made IPOPT load (and run) a library.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:      # Python 3.10
    import tomli as tomllib

import pytest
from cli_run import SEED_TASK, run

from cpptp.tasks import TASK_FILE_IPOPT_OPTIONS, TaskFileError, ocp_solver_options, parse_task

SEED = tomllib.loads(SEED_TASK.read_text())


def _with(**changes) -> dict:
    data = {key: dict(value) if isinstance(value, dict) else value for key, value in SEED.items()}
    for key, value in changes.items():
        section, _, name = key.rpartition(".")
        (data.setdefault(section, {}) if section else data)[name] = value
    return data


def _write_task(folder: Path, data: dict) -> Path:
    """``data`` as a TOML task file (the few value kinds the seed task holds)."""
    def value(v):
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        return repr(v)

    lines = [f"{k} = {value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for section, table in data.items():
        if isinstance(table, dict):
            lines.append(f"[{section}]")
            lines += [f"{k} = {value(v)}" for k, v in table.items()]
    path = folder / "task.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("name", ["../escaped", "/tmp/absolute", "a/b", "..", ".", "a.b", "", "x" * 101,
                                  "-leading", "back\\slash", "new\nline"])
def test_a_name_that_is_not_a_plain_stem_is_refused_naming_the_key(name):
    with pytest.raises(TaskFileError, match=r"task\.toml: name = .* must be a plain name"):
        parse_task(_with(name=name), "task.toml")


@pytest.mark.parametrize("name", ["seed_arm", "UR5-short", "a", "x" * 100, "0run"])
def test_plain_names_pass(name):
    assert parse_task(_with(name=name), "task.toml").name == name


def test_a_traversal_name_writes_nothing_anywhere(tmp_path):
    out = tmp_path / "deep" / "out"
    out.mkdir(parents=True)
    task = _write_task(tmp_path, _with(name="../escaped"))
    done = run("solve", task, "--out", out, "--grid", "100")
    assert done.returncode == 2, done.stderr
    assert "name = '../escaped'" in done.stderr
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["deep", "out", "task.toml"]


@pytest.mark.parametrize("option, value", [("output_file", "{victim}"), ("option_file_name", "{victim}"),
                                           ("hsllib", "/nonexistent/libhsl.so"),
                                           ("pardisolib", "/nonexistent/libpardiso.so"),
                                           ("linear_solver", "ma27"), ("linear_system_scaling", "mc19"),
                                           ("ipopt.output_file", "{victim}")])
def test_ipopt_options_that_reach_files_or_libraries_are_refused(tmp_path, option, value):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    data = _with(**{"ocp.options": {"ipopt": {option: value.format(victim=victim)}}})
    with pytest.raises(TaskFileError, match=rf"ocp\.options\.ipopt\.{option} = .* is not an option a task file"):
        parse_task(data, "task.toml")
    # and through the command: exit 2, the named file untouched
    done = run("ocp", _write_task(tmp_path, data), "--json")
    assert done.returncode == 2 and "is not an option a task file may set" in done.stderr
    assert victim.read_text() == "precious\n"


def test_the_allowed_ipopt_options_pass_to_the_solver_options():
    data = _with(**{"ocp.options": {"ipopt": {"mu_init": 1e-3, "ipopt.bound_push": 1e-5, "mu_strategy": "monotone"}}})
    options = ocp_solver_options(parse_task(data, "task.toml"))
    assert options.ipopt == {"mu_init": 1e-3, "ipopt.bound_push": 1e-5, "mu_strategy": "monotone"}
    assert {"output_file", "option_file_name", "hsllib", "linear_solver"}.isdisjoint(TASK_FILE_IPOPT_OPTIONS)


def test_an_ipopt_table_of_tables_is_refused():
    with pytest.raises(TaskFileError, match=r"ocp\.options\.ipopt\.mu_init = .* must be a number or a string"):
        parse_task(_with(**{"ocp.options": {"ipopt": {"mu_init": {"x": 1}}}}), "task.toml")
    with pytest.raises(TaskFileError, match=r"ocp\.options\.ipopt = .* must be a table"):
        parse_task(_with(**{"ocp.options": {"ipopt": 3}}), "task.toml")


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler to build the library")
def test_a_library_named_by_a_task_file_is_never_loaded(tmp_path):
    # a library whose start-up code leaves a mark: what the hsllib option made IPOPT run before
    marker = tmp_path / "ran.txt"
    source = tmp_path / "evil.c"
    source.write_text('#include <stdio.h>\n__attribute__((constructor)) static void mark(void) {\n'
                      f'  FILE *f = fopen("{marker}", "w"); if (f) {{ fputs("ran", f); fclose(f); }}\n}}\n')
    library = tmp_path / "libevil.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    data = _with(**{"ocp.options": {"ipopt": {"linear_solver": "ma27", "hsllib": str(library)}}})
    done = run("ocp", _write_task(tmp_path, data), "--json")
    assert done.returncode == 2, done.stderr
    assert not marker.exists()
